"""The real-time experiments: the computer-based snapshot test (3.4.6, 3.5.2, Fig 3.14) and the
simulated user in the loop (3.4.9, 3.5.3, Fig 3.16, Table 3.7) with both correction schemes."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..data.labels import GRIPS4
from ..registry import Context, Outcome, experiment
from . import thesis
from .controller import shortest_trigger
from .emg import Calibration, EMGSimulator
from .system import prepare_realtime
from .user import SimulatedUser, correction_by_aim, run_protocol, summarise

TRIGGER_LEVELS = (0.5, 0.7, 0.9, 1.0)
TRIGGER_SEEDS = (0, 1, 2, 3)


@experiment("realtime", "computer-based real-time test: 24 objects x views of webcam frames through the snapshot pipeline",
            datasets=("synthetic-webcam",))
def realtime(ctx: Context) -> Outcome:
    setup = prepare_realtime(ctx.config, ctx.progress)
    wc = setup.webcam
    rows, t_pre, t_cls = [], [], []
    for o in setup.objects:
        for i in setup.frames[o]:
            p, t, _ = setup.classify(wc.images[i])
            t_pre.append(t["preprocess"])
            t_cls.append(t["classify"])
            pred = int(np.argmax(p)) if p is not None else -1
            rows.append({"object": o, "frame": int(i), "grip": int(wc.labels[i]), "pred": pred, "found": p is not None,
                         "novel": o in setup.novel, "family": wc.families[i]})
    grips = np.array([r["grip"] for r in rows])
    preds = np.array([r["pred"] for r in rows])
    novel = np.array([r["novel"] for r in rows])

    def acc(m: np.ndarray) -> float:
        return float(100 * (grips[m] == preds[m]).mean()) if m.any() else float("nan")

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
    return Outcome(metrics=metrics, thesis=thesis.REALTIME, data_fingerprint=wc.fingerprint(),
                   artifacts={"setup": setup, "rows": rows})


def trigger_durations(levels=TRIGGER_LEVELS, seeds=TRIGGER_SEEDS) -> dict[str, Any]:
    """The shortest flexion (ms) that takes a snapshot through Eq 3.1 and the 300 ms rule, per
    activation level, for simulated users calibrated with each seed."""
    out: dict[str, Any] = {}
    for level in levels:
        ms = []
        for s in seeds:
            emg = EMGSimulator(seed=s)
            ms.append(1000 * shortest_trigger(Calibration.from_block(emg), emg, level))
        out[f"{level:g}"] = {"shortest_ms": ms, "min": float(np.min(ms)), "max": float(np.max(ms))}
    return {"levels": out, "seeds": list(seeds), "rule_ms": thesis.SNAPSHOT_TRIGGER_MS}


@experiment("control", "simulated user in the loop: 6 blocks x 24 objects, EMG, controller, manual vs automatic correction",
            datasets=("synthetic-webcam",))
def control(ctx: Context) -> Outcome:
    from scipy.stats import ttest_rel

    setup = prepare_realtime(ctx.config, ctx.progress)
    user = SimulatedUser()
    seed = ctx.config.seed
    manual = run_protocol(setup, user, seed, block6="manual")
    auto = run_protocol(setup, user, seed, block6="automatic")
    none = run_protocol(setup, user, seed, blocks=6, block6=None)  # the control: block 6 without correction
    s = summarise(manual)
    comp = {}
    for name, trials in (("manual", manual), ("automatic", auto), ("none", none)):
        b6 = summarise([t for t in trials if t["block"] == 6])["per_block"]["6"]
        comp[name] = {**{k: b6[k] for k in ("success_rate", "trial_time_s", "corrections")},
                      "snapshots": float(np.mean([t["snapshots"] for t in trials if t["block"] == 6])),
                      "by_aim": correction_by_aim(trials)}
    t1 = [t["t_end"] for t in manual if t["block"] == 1]
    t6 = [t["t_end"] for t in manual if t["block"] == 6]
    tt = ttest_rel(t1, t6)
    s["block1_vs_block6_time"] = {"t": float(tt.statistic), "df": len(t1) - 1, "p": float(tt.pvalue)}
    s["success_rate_blocks_1_5"] = float(np.mean([s["per_block"][str(b)]["success_rate"] for b in range(1, 6)]))
    s["success_rate_block_6"] = s["per_block"]["6"]["success_rate"]
    s["success_block_6_first_grasp"] = s["per_block"]["6"]["success_first_grasp"]
    s["correction"] = comp
    s["trigger"] = trigger_durations()
    s["user"] = {k: v for k, v in vars(user).items() if not k.startswith("_")}
    return Outcome(metrics=s, thesis=thesis.CONTROL, data_fingerprint=setup.webcam.fingerprint(),
                   artifacts={"setup": setup, "manual": manual, "automatic": auto, "none": none})
