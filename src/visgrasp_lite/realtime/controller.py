"""The controller of the semi-autonomous hand (thesis 3.4.7, 3.4.9) and the one loop that
drives it from muscle activations: simulated EMG, Eq 3.1, then the state machine.

:class:`MuscleLoop` is that loop.  The real-time experiments (a simulated user's trials), the
widget panel and the tests all go through it, so the controller only ever sees control values
that came through the thesis's processing, never ideal ones.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .emg import FS, STEP_S, Calibration, EMGSimulator, activation_profile, control_signal


@dataclass
class ControllerConfig:
    """The thesis's timings (3.4.7)."""

    snapshot_s: float = 0.3  # short flexion, extensor quiet: take a snapshot and preshape
    reset_s: float = 3.0  # long extension: reset and open
    correction_s: float = 2.0  # long flexion (error correction on, block 6): re-open and new snapshot
    closing_rate: float = 1.0  # hand closure per second at full differential activation
    error_correction: bool = False
    automatic_correction: bool = False  # 3.7.4: take the second most probable grip instead of a new snapshot


@dataclass
class Controller:
    """The state machine driven by the two control signals.

    States: ``open`` (waiting for a snapshot) and ``preshaped`` (a grip chosen; proportional
    closing and opening).  Events it emits: ``snapshot``, ``reset``, ``correction``.  The
    ``classify`` callback returns grip probabilities for a new snapshot."""

    thresholds: tuple[float, float]
    config: ControllerConfig = field(default_factory=ControllerConfig)
    classify: object = None  # callable () -> np.ndarray of grip probabilities
    state: str = "open"
    grip: int | None = None
    probs: np.ndarray | None = None
    closure: float = 0.0
    flex_only_s: float = 0.0
    ext_only_s: float = 0.0
    snapshot_armed: bool = True
    events: list[tuple[float, str]] = field(default_factory=list)
    time: float = 0.0
    rejected: list[int] = field(default_factory=list)

    def update(self, flex: float, ext: float, dt: float) -> str | None:
        """Advance by ``dt`` seconds with control values ``flex``, ``ext`` in [0, 1]; return an event or None."""
        self.time += dt
        f_on, e_on = flex > self.thresholds[0], ext > self.thresholds[1]
        self.flex_only_s = self.flex_only_s + dt if (f_on and not e_on) else 0.0
        self.ext_only_s = self.ext_only_s + dt if (e_on and not f_on) else 0.0
        if not f_on:
            self.snapshot_armed = True
        event = None
        cfg = self.config
        if self.ext_only_s >= cfg.reset_s and (self.state != "open" or self.closure > 0):
            self._open()
            event = "reset"
        elif self.state == "open":
            if self.snapshot_armed and self.flex_only_s >= cfg.snapshot_s - 1e-9:
                self._snapshot()
                self.snapshot_armed = False
                event = "snapshot"
        else:
            if cfg.error_correction and self.flex_only_s >= cfg.correction_s - 1e-9:
                self._correct()
                self.flex_only_s = 0.0
                event = "correction"
            else:
                diff = (flex - self.thresholds[0] if f_on else 0.0) - (ext - self.thresholds[1] if e_on else 0.0)
                self.closure = float(np.clip(self.closure + cfg.closing_rate * diff * dt, 0, 1))
        if event:
            self.events.append((round(self.time, 4), event))
        return event

    def _open(self) -> None:
        self.state, self.grip, self.probs, self.closure = "open", None, None, 0.0
        self.rejected = []

    def _snapshot(self) -> None:
        probs = np.asarray(self.classify() if self.classify is not None else [1.0, 0, 0, 0], float)
        self.probs = probs
        self.grip = int(np.argmax(probs))
        self.state = "preshaped"
        self.closure = 0.0

    def _correct(self) -> None:
        """Re-open and choose again: a new snapshot, or (automatic) the next most probable grip."""
        self.closure = 0.0
        if self.config.automatic_correction and self.probs is not None:
            self.rejected.append(self.grip)
            order = [int(g) for g in np.argsort(self.probs)[::-1] if int(g) not in self.rejected]
            self.grip = order[0] if order else int(np.argmax(self.probs))
        else:
            self._snapshot()


def drive(controller: Controller, times: np.ndarray, c: np.ndarray) -> list[tuple[float, str]]:
    """Feed ``controller`` the control values ``c`` (2, m) at ``times`` (s) that lie after its
    own clock, each with the time step since the previous value; return the events they caused.
    The controller's clock thus follows the signal's."""
    before = len(controller.events)
    for t, (f, e) in zip(times, c.T):
        if t <= controller.time + 1e-9:
            continue
        dt = float(t - controller.time) if controller.time > 0 else STEP_S
        controller.update(float(f), float(e), dt)
        controller.time = float(t)  # no drift between the two clocks
    return controller.events[before:]


@dataclass
class MuscleLoop:
    """Muscle activations -> simulated EMG -> Eq 3.1 -> the controller, as a trial goes on.

    :meth:`hold` appends a constant activation of both muscles; :meth:`contract` appends
    activation events with ramps (``(channel, start_s, stop_s, level)``, times from the end of
    what came before).  After each, the whole signal so far is simulated and processed, and the
    control values the controller has not yet seen are fed to it (the simulator's noise is
    prefix-stable, so earlier values do not change).  Both return the controller's new events."""

    controller: Controller
    calib: Calibration
    emg: EMGSimulator
    chunks: list[np.ndarray] = field(default_factory=list)  # activations (2, n) in order

    @property
    def duration(self) -> float:
        return sum(c.shape[1] for c in self.chunks) / FS

    def activation(self) -> np.ndarray:
        return np.concatenate(self.chunks, axis=1) if self.chunks else np.zeros((2, 0))

    def hold(self, flex: float, ext: float, seconds: float) -> list[tuple[float, str]]:
        n = int(round(seconds * FS))
        self.chunks.append(np.tile(np.array([[flex], [ext]], float), (1, n)))
        return self._advance()

    def contract(self, events: list[tuple[str, float, float, float]], seconds: float) -> list[tuple[float, str]]:
        self.chunks.append(activation_profile(events, seconds))
        return self._advance()

    def signals(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Raw EMG (2, n), control times (m,) and control values (2, m) of the whole trial."""
        raw = self.emg.simulate(self.activation())
        times, c = control_signal(raw, self.calib.alpha)
        return raw, times, c

    def _advance(self) -> list[tuple[float, str]]:
        _, times, c = self.signals()
        return drive(self.controller, times, c)


def new_loop(calib: Calibration, emg: EMGSimulator, config: ControllerConfig | None = None,
             classify: Callable[[], np.ndarray] | None = None) -> MuscleLoop:
    """A loop with a fresh controller using ``calib``'s thresholds."""
    return MuscleLoop(Controller(tuple(calib.thresholds), config or ControllerConfig(), classify=classify), calib, emg)


def fires(calib: Calibration, emg: EMGSimulator, flex_s: float, level: float, rest_s: float = 1.0) -> bool:
    """Does a flexion of ``flex_s`` seconds at ``level`` (extensor at rest), after ``rest_s`` of
    rest, take a snapshot once it has gone through Eq 3.1?"""
    loop = new_loop(calib, emg)
    loop.contract([("flexor", rest_s, rest_s + flex_s, level)], rest_s + flex_s + 1.5)
    return any(e == "snapshot" for _, e in loop.controller.events)


def shortest_trigger(calib: Calibration, emg: EMGSimulator, level: float, longest_s: float = 2.0,
                     resolution_s: float = 0.01) -> float:
    """The shortest flexion (seconds, to ``resolution_s``) at ``level`` that takes a snapshot
    through Eq 3.1 and the controller's 300 ms rule, by bisection; ``inf`` if even
    ``longest_s`` does not.  The 500 ms window spreads a contraction over time, so a flexion
    shorter than 300 ms can keep the processed signal over the threshold for 300 ms."""
    lo, hi = 0.0, longest_s
    if not fires(calib, emg, hi, level):
        return float("inf")
    while hi - lo > resolution_s:
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if fires(calib, emg, mid, level) else (mid, hi)
    return hi

