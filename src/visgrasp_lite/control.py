"""Semi-autonomous prosthesis control (thesis 3.4.7 to 3.4.9): a two-channel EMG simulator,
the thesis's EMG processing (Eq 3.1), threshold calibration and the controller's state machine.

Muscle activations in [0, 1] (0 rest, 1 the comfortable contraction level, about 10 to 15 % of
the maximum voluntary contraction) drive band-limited noise whose amplitude follows them, as
surface EMG does.  Processing follows 3.4.7: band-pass 20 to 450 Hz, sampled at 2 kHz,
rectified, a 500 ms rectangular window every 100 ms, normalised by the comfortable level.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal

FS = 2000.0  # Hz, Trigno sampling rate
WINDOW_S = 0.5  # Eq 3.1: 500 ms rectangular window
STEP_S = 0.1  # a control value every 100 ms
CHANNELS = ("flexor", "extensor")


@dataclass
class EMGSimulator:
    """Two surface-EMG channels (wrist flexor, extensor) from muscle activations.

    Each channel is Gaussian noise band-limited to 30-300 Hz (the bulk of surface EMG power),
    scaled by ``rest + gain * activation``; ``crosstalk`` mixes a fraction of each channel
    into the other; ``fatigue`` (per second of activity) lowers the amplitude over a trial;
    ``electrode_shift`` multiplies a channel's gain (a displaced electrode)."""

    fs: float = FS
    gain: tuple[float, float] = (1.0, 0.8)  # mV at the comfortable level
    rest: float = 0.03
    crosstalk: float = 0.08
    fatigue: float = 0.0
    electrode_shift: tuple[float, float] = (1.0, 1.0)
    seed: int = 0

    def simulate(self, activation: np.ndarray) -> np.ndarray:
        """Raw EMG (2, n) in mV for activations (2, n) sampled at ``fs``."""
        a = np.clip(np.asarray(activation, float), 0, None)
        if a.ndim != 2 or a.shape[0] != 2:
            raise ValueError(f"activation must be (2, n) for flexor and extensor, got {a.shape}")
        rng = np.random.default_rng(self.seed)
        sos = signal.butter(4, [30, 300], btype="bandpass", fs=self.fs, output="sos")
        noise = signal.sosfilt(sos, rng.normal(size=a.shape), axis=1)
        noise /= noise.std(axis=1, keepdims=True) + 1e-12
        effort = np.cumsum(a, axis=1) / self.fs
        fatigue = 1.0 / (1.0 + self.fatigue * effort)
        g = np.asarray(self.gain)[:, None] * np.asarray(self.electrode_shift)[:, None]
        amp = (self.rest + g * a) * fatigue
        emg = noise * amp
        mixed = emg + self.crosstalk * emg[::-1]
        return mixed


def activation_profile(events: list[tuple[str, float, float, float]], duration: float, fs: float = FS) -> np.ndarray:
    """Activations (2, n) from ``(channel, start_s, stop_s, level)`` events, with 50 ms ramps."""
    n = int(round(duration * fs))
    t = np.arange(n) / fs
    a = np.zeros((2, n))
    for ch, start, stop, level in events:
        k = CHANNELS.index(ch)
        ramp = 0.05
        up = np.clip((t - start) / ramp, 0, 1)
        down = np.clip((stop - t) / ramp, 0, 1)
        a[k] = np.maximum(a[k], level * np.minimum(up, down))
    return a


def preprocess_emg(emg: np.ndarray, fs: float = FS) -> np.ndarray:
    """Band-pass 20-450 Hz (4th-order Butterworth, causal as in real time) and rectify."""
    sos = signal.butter(4, [20, 450], btype="bandpass", fs=fs, output="sos")
    return np.abs(signal.sosfilt(sos, np.asarray(emg, float), axis=-1))


def control_signal(emg: np.ndarray, alpha: np.ndarray | float = 1.0, fs: float = FS,
                   window_s: float = WINDOW_S, step_s: float = STEP_S) -> tuple[np.ndarray, np.ndarray]:
    """Eq 3.1: ``c_k = alpha_k * mean |EMG_k|`` over the last 500 ms, every 100 ms, clipped
    to [0, 1].  Returns the times (s) and the control values (2, m).  (The mean is Eq 3.1's
    sum divided by the window length, folded into ``alpha``.)"""
    rect = preprocess_emg(emg, fs)
    w, s = int(round(window_s * fs)), int(round(step_s * fs))
    csum = np.concatenate([np.zeros((rect.shape[0], 1)), np.cumsum(rect, axis=1)], axis=1)
    ends = np.arange(w, rect.shape[1] + 1, s)
    means = (csum[:, ends] - csum[:, ends - w]) / w
    c = np.clip(np.asarray(alpha, float).reshape(-1, 1) * means, 0, 1)
    return ends / fs, c


@dataclass
class Calibration:
    """Per-channel normalisation ``alpha`` (1 / comfortable level) and thresholds in [0, 1]."""

    alpha: np.ndarray
    thresholds: np.ndarray

    @classmethod
    def from_block(cls, sim: EMGSimulator, rest_s: float = 3.0, contract_s: float = 3.0,
                   threshold_fraction: float = 0.3, fs: float = FS) -> "Calibration":
        """Rest, then a comfortable contraction of each muscle in turn, as in 3.4.8: alpha puts
        the contraction at 1, each threshold sits ``threshold_fraction`` of the way from rest to it."""
        total = rest_s + 2 * contract_s + 1.0
        events = [("flexor", rest_s, rest_s + contract_s, 1.0),
                  ("extensor", rest_s + contract_s + 0.5, rest_s + 2 * contract_s + 0.5, 1.0)]
        emg = sim.simulate(activation_profile(events, total, fs))
        t, c = control_signal(emg, 1.0, fs)
        rest = c[:, (t > 0.6) & (t < rest_s)].mean(axis=1)
        level = np.array([c[0, (t > rest_s + 0.7) & (t < rest_s + contract_s)].mean(),
                          c[1, (t > rest_s + contract_s + 1.2) & (t < rest_s + 2 * contract_s + 0.5)].mean()])
        alpha = 1.0 / level
        thresholds = np.clip(alpha * (rest + threshold_fraction * (level - rest)), 0.05, 0.95)
        return cls(alpha=alpha, thresholds=thresholds)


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


def run_controller(controller: Controller, times: np.ndarray, c: np.ndarray) -> list[tuple[float, str]]:
    """Drive ``controller`` with control values ``c`` (2, m) at ``times``; return its events."""
    prev = 0.0
    for t, (f, e) in zip(times, c.T):
        controller.update(float(f), float(e), float(t - prev))
        prev = t
    return controller.events
