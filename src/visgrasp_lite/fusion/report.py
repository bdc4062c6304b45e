"""The fusion chapter's tables and verdicts, computed from the ``multitask`` and ``fusion``
records (Tables 5.1 and 5.2 beside the thesis, and the claims of 5.3.4 and 5.4.2)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..results import ResultRecord
from ..verdicts import Verdict, fmt, higher, within
from . import thesis
from .designs import BASELINE

COST_RANGE = (0.0, 5.0)  # "about 2 %" (5.3.4) read as a drop of 0 to 5 points
KIND_NAMES = {"woc": "WOC (image-wise)", "boc": "BOC (object-wise)"}


def _kinds(rec: ResultRecord) -> list[str]:
    return [k for k in ("woc", "boc") if k in rec.metrics]


def _pm(mean: float | None, std: float | None) -> str:
    return fmt(mean, "") + ("" if std is None else f" ± {std:.1f}")


def table51(rec: ResultRecord):
    """Table 5.1: grasp accuracy of the multi-task and single-task FCRN, the depth errors,
    and times (ms per image one at a time; training seconds per fold), beside the thesis.
    The network predicts depth normalised per crop; the errors (RMSE in centimetres, MARE a
    ratio) are taken after undoing that with each test crop's own ground-truth range (a shift and scale taken from the
    truth), and, the second pair, with one range for every crop (the training crops' mean)."""
    import pandas as pd

    t = thesis.T51
    rows = []
    for net, key in (("multi", "grasp concurrent"), ("single", "grasp single-task")):
        row = {"row": f"grasp top-ranked % ({'multi-task' if net == 'multi' else 'single-task'})"}
        for k in _kinds(rec):
            c = rec.metrics[k][net]
            row[f"{k.upper()} (this run)"] = _pm(c["accuracy_top"], c["accuracy_top_std"])
            row[f"{k.upper()} (thesis)"] = t[key][k]
        first = rec.metrics[_kinds(rec)[0]][net]
        total = first["ms_per_image"]["total"]
        row["ms per image (this run, CPU)"] = None if total is None else round(total, 1)
        row["s per image (thesis, GPU)"] = t[key]["seconds"]
        row["training s per fold (this run)"] = round(first["train_seconds"], 1)
        rows.append(row)
    for key, name, unit in (("depth_mare", "depth MARE, each crop's own range (multi-task)", "depth MARE"),
                            ("depth_rmse_cm", "depth RMSE cm, each crop's own range (multi-task)", "depth RMSE cm"),
                            ("depth_mare_fixed_range", "depth MARE, the training crops' mean range", "depth MARE"),
                            ("depth_rmse_cm_fixed_range", "depth RMSE cm, the training crops' mean range",
                             "depth RMSE cm")):
        if f"{key}_folds" not in rec.metrics[_kinds(rec)[0]]["multi"]:
            continue
        row = {"row": name}
        for k in _kinds(rec):
            vals = rec.metrics[k]["multi"][f"{key}_folds"]
            row[f"{k.upper()} (this run)"] = " / ".join(f"{v:.2f}" for v in vals)
            row[f"{k.upper()} (thesis)"] = t[unit][k]
        rows.append(row)
    return pd.DataFrame(rows).set_index("row")


def table52(rec: ResultRecord):
    """Table 5.2: grip accuracy (%, mean ± s.d. over folds) WOC and BOC, and seconds per image
    (one image at a time, with the FCRN where a design reads its maps), beside the thesis's;
    then the training images' majority grip scored on the test images and DeGol et al.'s
    quoted 20 %."""
    import pandas as pd

    kinds = _kinds(rec)
    names = rec.metrics["protocol"]["designs"]
    rows = []
    for name in names:
        row = {"design": name if name != BASELINE else f"{name} (thesis: ALOI, CPU time, quoted)"}
        th = thesis.T52.get(name)
        for i, k in enumerate(kinds):
            c = rec.metrics[k][name]
            row[f"{k.upper()} (this run)"] = _pm(c["accuracy"], c["accuracy_std"])
            row[f"{k.upper()} (thesis)"] = None if th is None else th[0 if k == "woc" else 1]
        row["s per image (this run, CPU)"] = round(rec.metrics[kinds[0]][name]["seconds_per_image"], 3)
        row["s per image (thesis)"] = None if th is None else th[2]
        rows.append(row)
    maj = {"design": "majority grip of the training images, on the test images"}
    for k in kinds:
        maj[f"{k.upper()} (this run)"] = fmt(rec.metrics[k]["majority"]["accuracy"], "")
    rows.append(maj)
    rows.append({"design": "DeGol et al. 2016, unseen objects (quoted)", "BOC (thesis)": thesis.DEGOL_UNSEEN})
    return pd.DataFrame(rows).set_index("design")


def best_design(rec: ResultRecord, kind: str = "boc") -> str:
    """The design (of A1-1 to A6) with the highest accuracy on ``kind`` (WOC if BOC was not run)."""
    kind = kind if kind in rec.metrics else _kinds(rec)[0]
    names = [n for n in rec.metrics["protocol"]["designs"] if n != BASELINE]
    return max(names, key=lambda n: rec.metrics[kind][n]["accuracy"])


def per_grip_table(rec: ResultRecord, design: str):
    """Per-grip accuracy (%) of one design on each fold kind, with the images per grip."""
    import pandas as pd

    rows = []
    for k in _kinds(rec):
        c = rec.metrics[k][design]
        rows.append({"folds": KIND_NAMES[k], **{g: fmt(v, "") for g, v in c["per_grip"].items()},
                     "test images per grip": ", ".join(str(sum(r)) for r in c["confusion"])})
    return pd.DataFrame(rows).set_index("folds")


def _acc(rec: ResultRecord, kind: str, name: str) -> float | None:
    c = rec.metrics.get(kind, {}).get(name)
    return None if c is None else c["accuracy"]


def fusion_verdicts(rec: ResultRecord, mt: ResultRecord | None = None) -> list[Verdict]:
    """The chapter's claims decided by this run's numbers, per fold kind: grasp maps add at
    least 2 points (A5 and A6 each against A1-1, 5.4.2: "at least 2-3%"); depth does not help (A3
    and A2 not above A1-1, the thesis's own comparison, which changes more than depth); and,
    with the ``multitask`` record, multi-task learning costs grasp accuracy (single-task above
    multi-task), the cost is small (0 to 5 points), and the multi-task network takes about
    twice the training time (at least 1.5 times)."""
    out = []
    lo, _hi = thesis.MAPS_GAIN
    for k in _kinds(rec):
        name = KIND_NAMES[k]
        a11 = _acc(rec, k, "A1-1")
        t52, col = thesis.T52, 0 if k == "woc" else 1
        for n in ("A5", "A6"):
            v = _acc(rec, k, n)
            if v is not None and a11 is not None:
                out.append(higher(f"{name}: grasp maps add at least {lo:g} points ({n}; Table 5.2: {t52[n][col]} against "
                                  f"A1-1 {t52['A1-1'][col]} %)", n, v, "A1-1", a11, margin=lo - 1e-9))  # at least lo
        for n in ("A3", "A2"):
            v = _acc(rec, k, n)
            if v is not None and a11 is not None:
                what = "RGB, maps and depth stacked" if n == "A3" else "depth and maps learnt beside the grip"
                out.append(higher(f"{name}: depth does not help the grip ({n}, {what}, not above A1-1; Table 5.2: "
                                  f"{thesis.T52[n][0 if k == 'woc' else 1]} against {thesis.T52['A1-1'][0 if k == 'woc' else 1]} %)",
                                  n, v, "A1-1", a11, expect=False))
    if mt is not None:
        for k in _kinds(mt):
            s, m = mt.metrics[k]["single"], mt.metrics[k]["multi"]
            t51 = thesis.T51
            out.append(higher(f"{KIND_NAMES[k]}: learning depth beside the grasp maps costs grasp accuracy (Table 5.1: "
                              f"{t51['grasp single-task'][k]} single-task, {t51['grasp concurrent'][k]} multi-task)",
                              "single-task", s["accuracy_top"], "multi-task", m["accuracy_top"]))
            drop = t51["grasp single-task"][k] - t51["grasp concurrent"][k]
            out.append(within(f"{KIND_NAMES[k]}: the cost is small (Table 5.1: {drop:.1f} points; 5.3.4: about "
                              f"{thesis.MULTITASK_COST:g} % between objects; taken here as 0 to {COST_RANGE[1]:g} "
                              "points)", "single-task minus multi-task",
                              s["accuracy_top"] - m["accuracy_top"], *COST_RANGE))
            out.append(higher(f"{KIND_NAMES[k]}: the multi-task network takes about twice the training time (5.3.4; "
                              "taken here as at least 1.5 times)", "multi-task / single-task training time",
                              mt.metrics[k]["train_time_ratio"], "the threshold", 1.5, unit=" x", margin=-1e-9))
    return out


def disagreements(by_dataset: dict[str, list[Verdict]]) -> list[str]:
    """Claims decided differently on two datasets: one sentence each, naming both outcomes."""
    names = list(by_dataset)
    out = []
    if len(names) < 2:
        return out
    a, b = names[:2]
    verdicts_b = {v.claim: v for v in by_dataset[b]}
    for v in by_dataset[a]:
        w = verdicts_b.get(v.claim)
        if w is not None and v.holds is not None and w.holds is not None and v.holds != w.holds:
            out.append(f"{v.claim}: {v.label} on {a}, {w.label} on {b}.")
    return out


def summary(rec: ResultRecord) -> dict[str, Any]:
    """Accuracy of every design per fold kind (for quick reading and the closing note)."""
    return {k: {n: round(rec.metrics[k][n]["accuracy"], 1) for n in rec.metrics["protocol"]["designs"]}
            for k in _kinds(rec)}


def term_ratios(rec: ResultRecord, depth_weight: float) -> dict[str, tuple[float, float]]:
    """Per fold kind of a ``multitask`` record: the weighted depth term over the grasp term of
    the multi-task network's training loss, in its first and last epoch (mean over folds)."""
    out = {}
    for k in _kinds(rec):
        curves = rec.metrics[k]["multi"]["curves"]
        out[k] = tuple(float(np.mean([h["depth"][e] * depth_weight / h["grasp"][e] for h in curves])) for e in (0, -1))
    return out


def depth_weight_table(runs: dict[str, ResultRecord], kind: str = "woc"):
    """The first fold of ``kind`` of several ``multitask`` records (say the thesis's depth weight
    and a smaller one): grasp accuracy of both networks and the multi-task depth RMSE."""
    import pandas as pd

    rows = [{"first " + kind.upper() + " fold": name, "grasp % single-task": r.metrics[kind]["single"]["accuracy_top_folds"][0],
             "grasp % multi-task": r.metrics[kind]["multi"]["accuracy_top_folds"][0],
             "depth RMSE cm": r.metrics[kind]["multi"]["depth_rmse_cm_folds"][0]} for name, r in runs.items()]
    return pd.DataFrame(rows).set_index("first " + kind.upper() + " fold").round(2)


def majority_sentence(label: str, rec: ResultRecord) -> str:
    """Which designs are at or below always choosing the training fold's most common grip."""
    kinds = _kinds(rec)
    below = [f"{n} ({k.upper()} {rec.metrics[k][n]['accuracy']:.1f} %)" for k in kinds
             for n in rec.metrics["protocol"]["designs"]
             if rec.metrics[k][n]["accuracy"] <= rec.metrics[k]["majority"]["accuracy"]]
    maj = ", ".join(f"{k.upper()} {rec.metrics[k]['majority']['accuracy']:.1f} %" for k in kinds)
    return (f"**Against always choosing the training images' most common grip** on {label} ({maj}): "
            + ("every design is above it." if not below else "at or below it: " + ", ".join(below) + "."))
