"""The real-time experiments: the computer-based snapshot test (3.4.6, 3.5.2, Fig 3.14) and the
simulated user-in-the-loop protocol (3.4.9, 3.5.3, Fig 3.16, Table 3.7), plus the automatic
error correction that the thesis discussed but never tested (3.7.4).

A two-layer CNN is trained between-object style on the turntable library with 16 of the 24
test objects held out (novel), then fed webcam frames through the snapshot pipeline.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
import torch

from .config import Config
from .control import (Calibration, Controller, ControllerConfig, EMGSimulator, activation_profile,
                      control_signal, run_controller)
from .data import load_dataset
from .data.base import GraspDataset
from .data.labels import GRIPS4
from .data.synthetic import turntable_camera
from .experiments import Outcome, experiment
from .grip_cv import preprocess_for
from .models.cnn import GripCNN
from .preprocess import Preprocess
from .snapshot import SnapshotPipeline
from .training import TrainSettings, fit

N_OBJECTS, N_NOVEL = 24, 16
THESIS_REALTIME = {"accuracy": 84.0, "latency_ms": {"preprocess": 110.0, "classify": 40.0}}
THESIS_CONTROL = {
    "success_rate_blocks_1_5": 73.0, "success_rate_block_6": {"M": 79.0, "D": 86.0},
    "success_with_acceptable_errors": {"M": 88.0, "D": 87.0},
    "trial_time_s": {"M": {"block_1": 21.4, "block_6": 16.7}, "D": {"block_1": 30.7, "block_6": 19.3}},
    "table_3_7": {"M": {"seen": [75, 75, 62.5, 37.5, 75, 63], "unseen": [75, 75, 75, 87.5, 62.5, 75]},
                  "D": {"seen": [50, 75, 50, 87.5, 62.5, 87.5], "unseen": [81.2, 93.7, 56.2, 81.2, 62.5, 75]}},
}


def pipeline_for(config: Config) -> SnapshotPipeline:
    """The snapshot pipeline scaled so that objects keep the turntable images' apparent size."""
    tt, wc = config.turntable, config.webcam
    web_px_per_rad = (wc.height / 2) / np.tan(np.deg2rad(tt.fov_deg * 1.4) / 2)
    tt_px_per_rad = (tt.image_size / 2) / np.tan(np.deg2rad(tt.fov_deg) / 2)
    cam = turntable_camera(tt)
    base_row = float(cam.project(np.zeros((1, 3)))[0][0, 1] / tt.image_size)
    return SnapshotPipeline(out_size=tt.image_size, scale=web_px_per_rad / tt_px_per_rad, base_row=base_row)


@dataclass
class RealtimeSetup:
    """A trained network, the 24 test objects' webcam frames and the pieces to classify a frame."""

    model: GripCNN
    prep: Preprocess
    pipeline: SnapshotPipeline
    webcam: GraspDataset
    objects: list[int]
    novel: set[int]
    frames: dict[int, np.ndarray] = field(default_factory=dict)  # object -> webcam frame indices
    train_objects: set[int] = field(default_factory=set)  # objects whose turntable views trained the network

    def classify(self, frame: np.ndarray) -> tuple[np.ndarray | None, dict[str, float], Any]:
        """Grip probabilities of one frame (None when no object is found), timings in ms, and the snapshot."""
        t0 = time.perf_counter()
        snap = self.pipeline(frame)
        if not snap.found:
            return None, {"preprocess": 1000 * (time.perf_counter() - t0), "classify": 0.0}, snap
        x = torch.from_numpy(self.prep(snap.image))
        t1 = time.perf_counter()
        with torch.no_grad():
            p = torch.softmax(self.model.eval()(x), 1)[0].numpy()
        t2 = time.perf_counter()
        return p, {"preprocess": 1000 * (t1 - t0), "classify": 1000 * (t2 - t1)}, snap


def choose_objects(webcam: GraspDataset, seed: int, n: int = N_OBJECTS, n_novel: int = N_NOVEL) -> tuple[list[int], set[int]]:
    """Six objects per grip where the webcam set has them (24 in all), 16 of them novel (4 per grip)."""
    rng = np.random.default_rng(seed)
    labels = webcam.object_labels()
    per = n // len(GRIPS4)
    chosen, novel = [], set()
    for g in range(len(GRIPS4)):
        objs = list(rng.permutation([o for o, lab in labels.items() if lab == g]))[:per]
        chosen += objs
        novel |= set(objs[: max(0, min(len(objs) - 1, n_novel // len(GRIPS4)))])
    rest = [o for o in rng.permutation(list(labels)) if o not in chosen]
    chosen += rest[: max(0, n - len(chosen))]
    # top up the novel objects to n_novel, keeping at least one seen object of every grip
    for o in chosen:
        if len(novel) >= n_novel:
            break
        g = labels[o]
        seen_same = [q for q in chosen if labels[q] == g and q not in novel and q != o]
        if o not in novel and seen_same:
            novel.add(o)
    return [int(o) for o in chosen], {int(o) for o in novel}


def prepare_realtime(config: Config, progress: bool = True) -> RealtimeSetup:
    """Train the between-object two-layer CNN without the novel objects and collect the test frames."""
    tt = load_dataset("synthetic", config, progress=progress)
    webcam = load_dataset("synthetic-webcam", config, progress=progress)
    objects, novel = choose_objects(webcam, config.seed)
    train = np.flatnonzero(~np.isin(tt.object_ids, list(novel)))
    prep = preprocess_for("synthetic")
    X = prep(tt.images[train])
    torch.manual_seed(config.seed)
    model = GripCNN("21RMN", in_shape=prep.size, n_classes=len(GRIPS4))
    fit(model, X, tt.labels[train], TrainSettings.from_config(config.cnn), seed=config.seed, progress=progress,
        desc="two-layer CNN for the real-time tests")
    frames = {o: np.flatnonzero(webcam.object_ids == o) for o in objects}
    return RealtimeSetup(model, prep, pipeline_for(config), webcam, objects, novel, frames,
                         {int(o) for o in np.unique(tt.object_ids[train])})


@experiment("realtime", "computer-based real-time test: 24 objects x views of webcam frames through the snapshot pipeline",
            datasets=("synthetic",))
def realtime(config: Config, dataset: str, data: Mapping[str, Any], progress: bool = True) -> Outcome:
    setup = prepare_realtime(config, progress)
    wc = setup.webcam
    rows, t_pre, t_cls = [], [], []
    for o in setup.objects:
        for i in setup.frames[o]:
            p, t, snap = setup.classify(wc.images[i])
            t_pre.append(t["preprocess"]); t_cls.append(t["classify"])
            pred = int(np.argmax(p)) if p is not None else -1
            rows.append({"object": o, "frame": int(i), "grip": int(wc.labels[i]), "pred": pred, "found": p is not None,
                         "novel": o in setup.novel, "family": wc.families[i]})
    grips = np.array([r["grip"] for r in rows]); preds = np.array([r["pred"] for r in rows])
    novel = np.array([r["novel"] for r in rows])
    acc = lambda m: float(100 * (grips[m] == preds[m]).mean()) if m.any() else float("nan")  # noqa: E731
    per_object = {str(o): {"grip": GRIPS4[int(wc.labels[setup.frames[o][0]])], "novel": o in setup.novel,
                           "predictions": {g: int(sum(1 for r in rows if r["object"] == o and r["pred"] == k))
                                           for k, g in enumerate(GRIPS4)},
                           "no_object": int(sum(1 for r in rows if r["object"] == o and not r["found"]))}
                  for o in setup.objects}
    metrics = {"accuracy": acc(np.ones(len(rows), bool)), "accuracy_seen": acc(~novel), "accuracy_novel": acc(novel),
               "per_grip": {g: acc(grips == k) for k, g in enumerate(GRIPS4)},
               "latency_ms": {"preprocess": float(np.median(t_pre)), "classify": float(np.median(t_cls))},
               "frames": len(rows), "objects": len(setup.objects), "novel_objects": len(setup.novel),
               "no_object_found": int(sum(not r["found"] for r in rows)), "per_object": per_object}
    return Outcome(metrics=metrics, thesis=THESIS_REALTIME, data_fingerprint=wc.fingerprint(),
                   artifacts={"setup": setup, "rows": rows})


# ----------------------------------------------------------------------------- simulated user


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
    acceptable: tuple[tuple[int, int], ...] = ((2, 3), (3, 2), (0, 1), (1, 0))  # neutral<->pronated, pinch<->tripod


FEEDBACK = {1: ("camera", "emg"), 2: ("camera", "emg"), 3: ("emg",), 4: ("emg",), 5: (), 6: ()}


def _misaim(frame: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The object half out of view: the frame shifted by half its width or height."""
    h, w = frame.shape[:2]
    dx, dy = int(rng.choice([-1, 1]) * w * rng.uniform(0.35, 0.5)), int(rng.uniform(-0.3, 0.1) * h)
    out = np.zeros_like(frame)
    xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))
    out[yd, xd] = frame[ys, xs]
    return out


def simulate_trial(setup: RealtimeSetup, obj: int, block: int, user: SimulatedUser, calib: Calibration,
                   emg: EMGSimulator, rng: np.random.Generator, correction: str | None = None) -> dict:
    """One pick-and-place trial, through simulated EMG, the controller and the real classifier.

    ``correction``: None (blocks 1 to 5), ``manual`` (a long flexion re-opens and takes a new
    snapshot, block 6) or ``automatic`` (the long flexion takes the second most probable grip)."""
    wc = setup.webcam
    truth = int(wc.labels[setup.frames[obj][0]])
    practice = user.learning ** (block - 1)
    fb = FEEDBACK[block]
    p_aim = min(0.9, user.aim_error * practice * (1 if "camera" in fb else user.no_camera_penalty))
    slow = 1.0 if "emg" in fb else user.no_emg_penalty
    lognorm = lambda mean: float(mean * np.exp(rng.normal(0, 0.3)))  # noqa: E731
    taken: list[dict] = []

    def classify():
        frame = wc.images[rng.choice(setup.frames[obj])]
        if rng.uniform() < p_aim:
            frame = _misaim(frame, rng)
        p, _, _ = setup.classify(frame)
        p = np.full(len(GRIPS4), 1 / len(GRIPS4)) if p is None else p
        taken.append({"probs": p, "grip": int(np.argmax(p))})
        return p

    ctrl = Controller(tuple(calib.thresholds), ControllerConfig(error_correction=correction is not None,
                                                                automatic_correction=correction == "automatic"),
                      classify=classify)
    # the command timeline: aim, short flexion (snapshot), wait for the preshape, then decide
    t = lognorm(user.aim_s * practice) + 0.5
    events = [("flexor", t, t + 0.45 * slow, 0.9)]
    t += 0.45 * slow
    corrections = 0
    duration = t + 3.0
    act = activation_profile(events, duration)
    times, c = control_signal(emg.simulate(act), calib.alpha)
    run_controller(ctrl, times, c)
    snap_t = next((tt for tt, e in ctrl.events if e == "snapshot"), None)
    if snap_t is None:  # the pulse did not reach the threshold: the user tries again, longer
        events.append(("flexor", duration, duration + 0.8, 1.0))
        duration += 3.8
        times, c = control_signal(emg.simulate(activation_profile(events, duration)), calib.alpha)
        ctrl = Controller(ctrl.thresholds, ctrl.config, classify=classify)
        run_controller(ctrl, times, c)
        snap_t = next((tt for tt, e in ctrl.events if e == "snapshot"), duration)
    preshape = user.preshape_s + (user.wrist_s if ctrl.grip == 3 else 0.0)
    t_pre = snap_t + preshape
    # error correction: the user sees the preshape and rejects a wrong grip
    while (correction is not None and ctrl.grip is not None and ctrl.grip != truth and corrections < user.max_corrections
           and rng.uniform() < user.p_detect):
        start = t_pre + 0.5
        hold = 2.3 * slow
        extra = lognorm(user.aim_s * practice * 0.6) if correction == "manual" else 0.0  # re-aiming
        ev = [("flexor", start + extra, start + extra + hold, 1.0)]
        tl, cl = control_signal(emg.simulate(activation_profile(ev, start + extra + hold + 0.6)), calib.alpha)
        before = len(ctrl.events)
        ctrl.time = 0.0
        for tk, (f, e) in zip(tl, cl.T):
            if tk < start:
                continue
            ctrl.update(float(f), float(e), STEP)
        fired = [e for e in ctrl.events[before:] if e[1] == "correction"]
        corrections += 1
        t_pre = start + (fired[0][0] if fired else extra + hold) + (user.preshape_s if correction == "manual" else 0.5)
    final = ctrl.grip if ctrl.grip is not None else -1
    correct = final == truth
    first_correct = taken[0]["grip"] == truth if taken else False
    if correct:
        success, subtype = True, 0
    elif (final, truth) in user.acceptable and rng.uniform() < user.p_accept:
        success, subtype = True, 1
    else:
        success, subtype = False, 2
    end = t_pre + lognorm(user.close_s * practice * slow) + lognorm(user.transport_s * practice) + 1.0
    return {"object": obj, "block": block, "grip": truth, "first_grip": taken[0]["grip"] if taken else -1,
            "final_grip": final, "correct": correct, "first_correct": first_correct, "success": success,
            "subtype": subtype, "corrections": corrections, "snapshots": len(taken), "novel": obj in setup.novel,
            "t_snapshot": float(snap_t), "t_preshape": float(t_pre), "t_end": float(end)}


STEP = 0.1  # s between control values


def run_protocol(setup: RealtimeSetup, user: SimulatedUser, seed: int, blocks: int = 6, block6: str = "manual",
                 emg: EMGSimulator | None = None) -> list[dict]:
    """6 blocks x 24 objects in a fixed pseudo-random order; block 6 with ``block6`` correction."""
    rng = np.random.default_rng(seed)
    emg = emg or EMGSimulator(seed=seed)
    calib = Calibration.from_block(emg)
    order = list(rng.permutation(setup.objects))
    trials = []
    for b in range(1, blocks + 1):
        for o in order:
            trials.append(simulate_trial(setup, int(o), b, user, calib, emg, rng, block6 if b == 6 else None))
    return trials


def summarise(trials: list[dict]) -> dict[str, Any]:
    """Per-block metrics as the thesis reports them (Fig 3.16, Table 3.7)."""
    out: dict[str, Any] = {"per_block": {}}
    for b in sorted({t["block"] for t in trials}):
        ts = [t for t in trials if t["block"] == b]
        pct = lambda xs: float(100 * np.mean(xs)) if len(xs) else float("nan")  # noqa: E731
        out["per_block"][str(b)] = {
            "accuracy": pct([t["correct"] for t in ts]),
            "accuracy_per_grip": {g: pct([t["correct"] for t in ts if t["grip"] == k]) for k, g in enumerate(GRIPS4)},
            "success_rate": pct([t["success"] and t["subtype"] == 0 for t in ts]),
            "success_with_acceptable": pct([t["success"] for t in ts]),
            "error_subtype_1": pct([t["subtype"] == 1 for t in ts]), "error_subtype_2": pct([t["subtype"] == 2 for t in ts]),
            "trial_time_s": float(np.mean([t["t_end"] for t in ts])), "trial_time_sd": float(np.std([t["t_end"] for t in ts])),
            "snapshot_s": float(np.mean([t["t_snapshot"] for t in ts])), "preshape_s": float(np.mean([t["t_preshape"] for t in ts])),
            "success_seen": pct([t["success"] and t["subtype"] == 0 for t in ts if not t["novel"]]),
            "success_unseen": pct([t["success"] and t["subtype"] == 0 for t in ts if t["novel"]]),
            "corrections": float(np.mean([t["corrections"] for t in ts])),
        }
    blocks = out["per_block"]
    out["success_rate"] = {b: v["success_rate"] for b, v in blocks.items()}
    out["trial_time_s"] = {b: v["trial_time_s"] for b, v in blocks.items()}
    out["error_subtype_1"] = {b: v["error_subtype_1"] for b, v in blocks.items()}
    out["error_subtype_2"] = {b: v["error_subtype_2"] for b, v in blocks.items()}
    return out


@experiment("control", "simulated user in the loop: 6 blocks x 24 objects, EMG, controller, manual vs automatic correction",
            datasets=("synthetic",))
def control(config: Config, dataset: str, data: Mapping[str, Any], progress: bool = True) -> Outcome:
    from scipy.stats import ttest_rel

    setup = prepare_realtime(config, progress)
    user = SimulatedUser()
    manual = run_protocol(setup, user, config.seed, block6="manual")
    auto = run_protocol(setup, user, config.seed, block6="automatic")
    s = summarise(manual)
    b6m = [t for t in manual if t["block"] == 6]
    b6a = [t for t in auto if t["block"] == 6]
    comp = {name: {"success_rate": float(100 * np.mean([t["success"] and t["subtype"] == 0 for t in ts])),
                   "trial_time_s": float(np.mean([t["t_end"] for t in ts])),
                   "corrections": float(np.mean([t["corrections"] for t in ts])),
                   "snapshots": float(np.mean([t["snapshots"] for t in ts]))} for name, ts in (("manual", b6m), ("automatic", b6a))}
    t1 = [t["t_end"] for t in manual if t["block"] == 1]
    t6 = [t["t_end"] for t in manual if t["block"] == 6]
    tt = ttest_rel(t1, t6)
    s["block1_vs_block6_time"] = {"t": float(tt.statistic), "df": len(t1) - 1, "p": float(tt.pvalue)}
    s["success_rate_blocks_1_5"] = float(np.mean([s["per_block"][str(b)]["success_rate"] for b in range(1, 6)]))
    s["success_rate_block_6"] = s["per_block"]["6"]["success_rate"]
    s["correction"] = comp
    s["user"] = {k: v for k, v in vars(user).items() if not k.startswith("_")}
    return Outcome(metrics=s, thesis=THESIS_CONTROL, data_fingerprint=setup.webcam.fingerprint(),
                   artifacts={"setup": setup, "manual": manual, "automatic": auto})
