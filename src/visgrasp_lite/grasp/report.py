"""Tables and verdicts of the grasp-detection chapter, built from ``fcrn`` and ``fcrn-recipe``
records."""

from __future__ import annotations

import pandas as pd

from ..results import ResultRecord
from ..verdicts import Verdict, fmt, higher
from . import thesis


def _cells(rec: ResultRecord) -> dict[str, dict]:
    return {k: v for k, v in rec.metrics.items() if k != "protocol"}


def fcrn_table(rec: ResultRecord) -> pd.DataFrame:
    """Tables 4.1 and 4.2 side by side with the thesis (its numbers are for Cornell): the
    top-ranked hypothesis, the lower (all right) and upper (any right) limits, the mean success
    of one hypothesis, this book's consistency ranking, the round-trip ceiling, and the time."""
    rows = []
    for kind, cells in _cells(rec).items():
        for mm, v in cells.items():
            th = rec.thesis.get(kind, {}).get(mm, {})
            rows.append({"split": kind, "M": int(mm[1:]), "folds": v["folds"], "top (thesis)": th.get("accuracy_top"),
                         "top": v["accuracy_top"], "top s.d. over folds": v.get("accuracy_top_std"),
                         "lower (thesis)": th.get("accuracy_lower"), "lower: all right": v["accuracy_lower"],
                         "mean of one hypothesis": v["accuracy_mean_hypothesis"],
                         "mean of a decodable one": v["accuracy_mean_decodable"],
                         "upper (thesis)": th.get("accuracy_upper"), "upper: any right": v["accuracy_upper"],
                         "top, consistency ranking": v["accuracy_top_consistency"], "ceiling": v["accuracy_ceiling"],
                         "ms/image (one image)": v["ms_per_image"]["total"], "test images": v["test_images"]})
    return pd.DataFrame(rows).set_index(["split", "M"]).round(1)


def timing_table(rec: ResultRecord) -> pd.DataFrame:
    """Milliseconds per image: the network one image at a time (the headline), batched by 8
    (labelled), the ranking and the conversion of maps to rectangles."""
    return pd.DataFrame({f"{k} M={mm[1:]}": v["ms_per_image"] for k, c in _cells(rec).items()
                         for mm, v in c.items()}).T.round(1)


def peers_table() -> pd.DataFrame:
    """Table 4.1's other methods on Cornell, quoted from the thesis (not rerun)."""
    return pd.DataFrame([{"method (quoted, not rerun)": k, "image-wise (%)": v[0], "object-wise (%)": v[1]}
                         for k, v in thesis.PEERS_T41.items()]).set_index("method (quoted, not rerun)")


def fcrn_verdicts(rec: ResultRecord, random_gt: ResultRecord | None = None) -> list[Verdict]:
    """The thesis's claims about Tables 4.1 and 4.2 (and 4.5.3 with a ``random_gt`` record),
    decided by this run: several hypotheses ranked beat one; the ranking beats a random pick
    among its own hypotheses; any-right rises above one hypothesis; unseen shapes are harder;
    a random ground truth is worse."""
    out = []
    cells = _cells(rec)
    for kind, c in cells.items():
        if "M1" not in c or len(c) < 2:
            continue
        mk = max((k for k in c if k != "M1"), key=lambda k: int(k[1:]))
        v = c[mk]
        out.append(higher(f"{kind}-wise: the ranked choice of M = {mk[1:]} above one hypothesis (Table 4.1)",
                          f"M = {mk[1:]}", v["accuracy_top"], "M = 1", c["M1"]["accuracy_top"]))
        out.append(higher(f"{kind}-wise: the mixture-fit ranking picks better than chance among its {mk[1:]} hypotheses",
                          "the ranked choice", v["accuracy_top"], "a random pick among the maps that decode",
                          v["accuracy_mean_decodable"], ours=True))
        out.append(higher(f"{kind}-wise: at least one of {mk[1:]} hypotheses right more often than one network "
                          "(Table 4.2's upper limit)", "any right", v["accuracy_upper"], "M = 1", c["M1"]["accuracy_top"]))
    if "M1" in cells.get("image", {}) and "M1" in cells.get("shape", {}):
        t41 = thesis.T41
        out.append(higher(f"Unseen shapes are harder (Table 4.1: {t41['shape']['M1']} against {t41['image']['M1']} % "
                          "for M = 1)", "image-wise", cells["image"]["M1"]["accuracy_top"], "between-shape",
                          cells["shape"]["M1"]["accuracy_top"]))
    if random_gt is not None and "M1" in cells.get("image", {}):
        out.append(higher(f"A random ground truth each step is worse (4.5.3: {thesis.RANDOM_GT['random']:.0f} against "
                          f"{thesis.RANDOM_GT['largest']:.0f} %)", "largest-area ground truth",
                          cells["image"]["M1"]["accuracy_top"], "random ground truth",
                          random_gt.metrics["image"]["M1"]["accuracy_top"]))
    return out


def recipe_table(rec: ResultRecord) -> pd.DataFrame:
    """``fcrn-recipe``: how many of the 8 crops each variant fits after each number of steps,
    the first step count at which it fits them all, its maps' median peak and its loss."""
    rows = {}
    for name, v in rec.metrics["variants"].items():
        rows[name] = {"skips": v["settings"]["skips"], "foreground weight": v["settings"]["fg_weight"],
                      **{f"fitted after {s} steps": n for s, n in v["fitted_by_step"].items()},
                      "steps to fit all": v["steps_to_fit_all"], "median map peak": round(v["map_peak_median"], 2),
                      "first loss": round(v["first_loss"], 2), "last loss": round(v["final_loss"], 2),
                      "seconds": round(v["seconds"], 1)}
    return pd.DataFrame(rows).T


def _fitting_score(v: dict) -> int:
    """Crops fitted, summed over the checkpoints: higher for a variant that fits more, sooner."""
    return int(sum(v["fitted_by_step"].values()))


def recipe_verdicts(rec: ResultRecord) -> list[Verdict]:
    """What the CPU profiles' choices buy, on this run's 8 crops: the skip connections and the
    foreground weight each make the network fit them sooner (more crops fitted, summed over the
    checkpoints) than the recipe without them; freezing the encoder makes a step faster."""
    v = rec.metrics["variants"]
    base = _fitting_score(v["profile recipe"])
    ms = rec.metrics["step_ms"]
    marks = ", ".join(v["profile recipe"]["fitted_by_step"])
    return [higher(f"Skip connections make 8 crops fit sooner (crops fitted after {marks} steps, summed)",
                   "with skips", base, "without", _fitting_score(v["without skip connections"]), unit=" crops",
                   ours=True),
            higher(f"The foreground weight makes 8 crops fit sooner (crops fitted after {marks} steps, summed)",
                   "with the weight", base, "plain L2", _fitting_score(v["plain L2 (no foreground weight)"]),
                   unit=" crops", ours=True),
            Verdict("Freezing the encoder makes training faster", ms["ratio"] > 1,
                    f"one step takes {ms['encoder trained']:.0f} ms with the encoder trained and "
                    f"{ms['encoder frozen']:.0f} ms frozen ({ms['ratio']:.1f} times).", dict(ms))]


def peak_sentence(rec: ResultRecord) -> str:
    """The median peak of the maps of each variant, from the record."""
    v = rec.metrics["variants"]
    return "; ".join(f"{name}: {fmt(x['map_peak_median'], '', 2)}" for name, x in v.items())


def scale_sentence(rec: ResultRecord) -> str:
    """How much data this run had, and how much one test image moves a number."""
    p = rec.metrics["protocol"]
    first = next(iter(_cells(rec).values()))
    cell = next(iter(first.values()))
    per_fold = cell["test_images"] / max(1, cell["folds"])
    return (f"This run: {p['images']} images of {rec.dataset}, {cell['folds']} fold(s) evaluated with about "
            f"{per_fold:.0f} test images each, so one test image moves an accuracy by {100 / max(1, per_fold):.1f} "
            f"points; {p['epochs']} epochs at {p['input_size']} px.")
