"""A simulated prosthesis user doing the thesis's 6-block protocol (3.4.9, 3.5.3, Fig 3.16,
Table 3.7), with the automatic error correction that the thesis discussed but never tested
(3.7.4).

Every trial is one continuous timeline through the real parts: the user's muscle commands
become simulated EMG, Eq 3.1 and the controller (:class:`~visgrasp_lite.realtime.controller.MuscleLoop`),
and each snapshot is a webcam frame of the object through the snapshot pipeline and the CNN.
Each trial draws from its own random stream (seeded by the protocol's seed, the block and the
trial), so two correction schemes see the same aiming and frames until they differ.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..data.labels import GRIPS4
from ..training import init_seed
from .controller import ControllerConfig, new_loop
from .emg import Calibration, EMGSimulator
from .system import RealtimeSetup, uniform_if_missing


@dataclass
class SimulatedUser:
    """A prosthesis user who improves with practice.  Assumptions, all stated as parameters:

    - aiming: the chance of a bad snapshot (object half out of view) starts at ``aim_error``
      and shrinks by ``learning`` per block; without the camera view (blocks 3 to 6) it is
      ``no_camera_penalty`` times higher;
    - timing: aiming, closing, transport and release times (seconds, log-normal) shrink by
      ``learning`` per block; without EMG feedback (blocks 5 and 6) the muscle commands take
      ``no_emg_penalty`` times longer;
    - decisions: a wrong grip among the ``acceptable`` pairs is accepted and the trial still
      succeeds with ``p_accept`` (error subtype 1), otherwise it fails (subtype 2); with error
      correction the user notices a wrong grip with ``p_detect`` and corrects it, up to
      ``max_corrections`` times."""

    aim_error: float = 0.3
    learning: float = 0.88
    no_camera_penalty: float = 1.4
    no_emg_penalty: float = 1.25
    aim_s: float = 4.0
    close_s: float = 1.5
    transport_s: float = 6.0
    preshape_s: float = 1.6
    wrist_s: float = 1.0
    p_accept: float = 0.8
    p_detect: float = 0.9
    max_corrections: int = 3
    # neutral<->pronated, pinch<->tripod, and with five grips pinch<->lateral
    acceptable: tuple[tuple[int, int], ...] = ((2, 3), (3, 2), (0, 1), (1, 0), (0, 4), (4, 0))


FEEDBACK = {1: ("camera", "emg"), 2: ("camera", "emg"), 3: ("emg",), 4: ("emg",), 5: (), 6: ()}


def misaim(frame: np.ndarray, rng: np.random.Generator,
           depth: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """The object half out of view: the frame (and its depth channel, when given) shifted by
    half its width or height."""
    h, w = frame.shape[:2]
    dx, dy = int(rng.choice([-1, 1]) * w * rng.uniform(0.35, 0.5)), int(rng.uniform(-0.3, 0.1) * h)
    xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))

    def shifted(a: np.ndarray) -> np.ndarray:
        out = np.zeros_like(a)
        out[yd, xd] = a[ys, xs]
        return out

    return shifted(frame), None if depth is None else shifted(depth)


def _first(events: list[tuple[float, str]], name: str) -> float | None:
    return next((t for t, e in events if e == name), None)


def simulate_trial(setup: RealtimeSetup, obj: int, block: int, user: SimulatedUser, calib: Calibration,
                   emg: EMGSimulator, rng: np.random.Generator, correction: str | None = None) -> dict[str, Any]:
    """One pick-and-place trial on one timeline: aim, a short flexion (snapshot, preshape), and,
    with ``correction``, long flexions that reject a wrong grip: ``manual`` re-aims and takes a
    new snapshot (block 6), ``automatic`` takes the next most probable grip (3.7.4)."""
    wc = setup.webcam
    truth = int(wc.labels[setup.frames[obj][0]])
    practice = user.learning ** (block - 1)
    fb = FEEDBACK[block]
    p_aim = min(0.9, user.aim_error * practice * (1 if "camera" in fb else user.no_camera_penalty))
    slow = 1.0 if "emg" in fb else user.no_emg_penalty
    taken: list[dict[str, Any]] = []

    def lognorm(mean: float) -> float:
        return float(mean * np.exp(rng.normal(0, 0.3)))

    def classify() -> np.ndarray:
        frame, depth = setup.view(rng.choice(setup.frames[obj]))
        bad = bool(rng.uniform() < p_aim)
        if bad:
            frame, depth = misaim(frame, rng, depth)
        p, _, _ = setup.classify(frame, depth)
        p = uniform_if_missing(p, len(wc.classes))
        taken.append({"probs": p, "grip": int(np.argmax(p)), "misaimed": bad})
        return p

    cfg = ControllerConfig(error_correction=correction is not None, automatic_correction=correction == "automatic")
    loop = new_loop(calib, emg, cfg, classify)
    ctrl = loop.controller
    # aim, then a short flexion to take the snapshot
    aim = lognorm(user.aim_s * practice) + 0.5
    loop.contract([("flexor", aim, aim + 0.45 * slow, 0.9)], aim + 0.45 * slow + 1.5)
    snap_t = _first(ctrl.events, "snapshot")
    if snap_t is None:  # the pulse did not reach the threshold: the user tries again, longer
        loop.contract([("flexor", 0.0, 0.8, 1.0)], 2.3)
        snap_t = _first(ctrl.events, "snapshot")
    if snap_t is None:
        snap_t = loop.duration
    t_pre = snap_t + user.preshape_s + (user.wrist_s if ctrl.grip == 3 else 0.0)
    loop.hold(0.0, 0.0, max(0.0, t_pre - loop.duration))
    corrections = 0
    # error correction: the user sees the preshape and rejects a wrong grip with a long flexion
    while (correction is not None and ctrl.grip is not None and ctrl.grip != truth
           and corrections < user.max_corrections and rng.uniform() < user.p_detect):
        reaim = lognorm(user.aim_s * practice * 0.6) if correction == "manual" else 0.0
        hold = 2.3 * slow
        start = loop.duration + 0.5 + reaim
        new = loop.contract([("flexor", 0.5 + reaim, 0.5 + reaim + hold, 1.0)], 0.5 + reaim + hold + 0.6)
        fired = _first(new, "correction")
        corrections += 1
        t_pre = (fired if fired is not None else start + hold) + (user.preshape_s if correction == "manual" else 0.5)
        loop.hold(0.0, 0.0, max(0.0, t_pre - loop.duration))
    final = ctrl.grip if ctrl.grip is not None else -1
    correct = final == truth
    first = taken[0] if taken else {"grip": -1, "misaimed": False}
    if correct:
        success, subtype = True, 0
    elif (final, truth) in user.acceptable and rng.uniform() < user.p_accept:
        success, subtype = True, 1
    else:
        success, subtype = False, 2
    end = t_pre + lognorm(user.close_s * practice * slow) + lognorm(user.transport_s * practice) + 1.0
    return {"object": obj, "block": block, "grip": truth, "first_grip": first["grip"], "final_grip": final,
            "correct": correct, "first_correct": first["grip"] == truth, "first_misaimed": first["misaimed"],
            "success": success, "subtype": subtype, "corrections": corrections, "snapshots": len(taken),
            "novel": obj in setup.novel, "t_snapshot": float(snap_t), "t_preshape": float(t_pre), "t_end": float(end)}


def run_protocol(setup: RealtimeSetup, user: SimulatedUser, seed: int, blocks: int = 6, block6: str = "manual",
                 emg: EMGSimulator | None = None) -> list[dict[str, Any]]:
    """6 blocks x 24 objects in a fixed pseudo-random order; block 6 with ``block6`` correction.
    Calibration is done once, on ``emg``; each trial has its own EMG noise and random stream."""
    emg = emg or EMGSimulator(seed=seed)
    calib = Calibration.from_block(emg)
    order = list(np.random.default_rng(seed).permutation(setup.objects))
    trials = []
    for b in range(1, blocks + 1):
        for k, o in enumerate(order):
            rng = np.random.default_rng([seed, b, k])
            trial_emg = replace(emg, seed=init_seed(seed, b, k))
            trials.append(simulate_trial(setup, int(o), b, user, calib, trial_emg, rng, block6 if b == 6 else None))
    return trials


def _pct(xs) -> float:
    return float(100 * np.mean(xs)) if len(xs) else float("nan")


def summarise(trials: list[dict[str, Any]], classes: tuple[str, ...] = GRIPS4) -> dict[str, Any]:
    """Per-block metrics as the thesis reports them (Fig 3.16 on the final grasp; Table 3.7 on
    the final and, as the thesis did for subject M in block 6, on the first grasp)."""
    out: dict[str, Any] = {"per_block": {}}
    for b in sorted({t["block"] for t in trials}):
        ts = [t for t in trials if t["block"] == b]
        ok = [t["success"] and t["subtype"] == 0 for t in ts]
        out["per_block"][str(b)] = {
            "accuracy": _pct([t["correct"] for t in ts]),
            "accuracy_per_grip": {g: _pct([t["correct"] for t in ts if t["grip"] == k]) for k, g in enumerate(classes)},
            "success_rate": _pct(ok),
            "success_first_grasp": _pct([t["first_correct"] for t in ts]),
            "success_with_acceptable": _pct([t["success"] for t in ts]),
            "error_subtype_1": _pct([t["subtype"] == 1 for t in ts]), "error_subtype_2": _pct([t["subtype"] == 2 for t in ts]),
            "trial_time_s": float(np.mean([t["t_end"] for t in ts])), "trial_time_sd": float(np.std([t["t_end"] for t in ts])),
            "snapshot_s": float(np.mean([t["t_snapshot"] for t in ts])), "preshape_s": float(np.mean([t["t_preshape"] for t in ts])),
            "success_seen": _pct([o for o, t in zip(ok, ts) if not t["novel"]]),
            "success_unseen": _pct([o for o, t in zip(ok, ts) if t["novel"]]),
            "success_seen_first": _pct([t["first_correct"] for t in ts if not t["novel"]]),
            "success_unseen_first": _pct([t["first_correct"] for t in ts if t["novel"]]),
            "corrections": float(np.mean([t["corrections"] for t in ts])),
        }
    blocks = out["per_block"]
    for key in ("success_rate", "trial_time_s", "error_subtype_1", "error_subtype_2"):
        out[key] = {b: v[key] for b, v in blocks.items()}
    return out


def correction_by_aim(trials: list[dict[str, Any]], block: int = 6) -> dict[str, Any]:
    """Among the trials of ``block`` whose first grip was wrong, how many first snapshots were
    badly aimed, and how often the final grip was right, for badly and well aimed ones."""
    wrong = [t for t in trials if t["block"] == block and not t["first_correct"]]
    out: dict[str, Any] = {"first_wrong": len(wrong)}
    for name, group in (("misaimed", [t for t in wrong if t["first_misaimed"]]),
                        ("well_aimed", [t for t in wrong if not t["first_misaimed"]])):
        out[name] = {"trials": len(group), "fixed": int(sum(t["correct"] for t in group)),
                     "fixed_pct": _pct([t["correct"] for t in group])}
    return out
