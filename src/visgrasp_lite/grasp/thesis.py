"""The thesis's numbers for grasp detection (chapter 4), in %, in one place."""

T41 = {"image": {"M1": 83.3, "M5": 91.1, "M10": 91.5}, "object": {"M1": 81.0, "M5": 90.6, "M10": 90.1},
       "shape": {"M1": 73.7, "M5": 85.3, "M10": 86.2}}
T42 = {"lower": {"image": {"M5": 80.0, "M10": 76.5}, "object": {"M5": 77.4, "M10": 73.3},
                 "shape": {"M5": 75.0, "M10": 72.1}},
       "upper": {"image": {"M5": 98.0, "M10": 99.2}, "object": {"M5": 98.5, "M10": 98.4},
                 "shape": {"M5": 96.3, "M10": 99.1}}}
# Table 4.1's other methods on Cornell, image-wise and object-wise (quoted, not rerun)
PEERS_T41 = {"Jiang et al. 2011": (60.5, 58.3), "Lenz et al. 2015": (73.9, 75.6), "Wang et al. 2016": (85.3, None),
             "Redmon and Angelova 2015": (88.0, 87.1), "Asif et al. 2017": (88.2, 87.5),
             "Kumra and Kanan 2017 (RGB-D)": (89.2, 89.0), "Guo et al. 2017": (93.2, 89.1),
             "Kumra and Kanan 2017 (RGB)": (88.8, 87.7)}
RUNTIME_MS = 56.0  # per image on a Titan Xp, independent of M (4.5.1)
RANDOM_GT = {"largest": 82.0, "random": 68.0}  # 4.5.3: single-grasp model, largest against a random ground truth


def cells(kinds, hypotheses) -> dict:
    """The thesis's top / lower / upper and time for each (split, M) cell of a run."""
    out: dict = {}
    for kind in kinds:
        out[kind] = {}
        for m in hypotheses:
            key = f"M{m}"
            cell = {"accuracy_top": T41[kind].get(key), "ms_per_image": {"total": RUNTIME_MS}}
            if m > 1 and key in T42["lower"][kind]:
                cell.update(accuracy_lower=T42["lower"][kind][key], accuracy_upper=T42["upper"][kind][key])
            out[kind][key] = cell
    return out


def coverage(config) -> list:
    """What the grasp chapters reproduce in ``config``'s profile."""
    from ..coverage import ThesisItem

    f = config.fcrn
    hyps = ", ".join(map(str, f.hypotheses))
    return [
        ThesisItem("Figs 4.2, 4.3", "4.3.1", "reproduced", "06_beliefmaps", "belief maps (Eq 4.1) and the round trip"),
        ThesisItem("4.4.4 metric", "4.4.4", "reproduced", "06_beliefmaps", "the Cornell rectangle metric, case by case"),
        ThesisItem("Table 4.1", "4.5.1", "reproduced" if 10 in f.hypotheses else "partly", "07_fcrn",
                   f"image-wise, object-wise and between-shape columns with M = {hyps}"
                   + ("" if 10 in f.hypotheses else " (M = 10 image-wise in a named fast-size run committed in "
                                                     "book/records, and in the full profile)")
                   + f", {f.folds} fold(s) of each evaluated with the spread, on synthetic scenes and the Cornell "
                   "subset (real only and sim-to-real); GG-CNN rerun on the same folds; the other peers quoted"),
        ThesisItem("Table 4.2", "4.5.2", "reproduced", "07_fcrn",
                   "the same cells; lower limit read both as all hypotheses right and as the mean over hypotheses"),
        ThesisItem("Fig 4.6", "4.5.1", "reproduced", "07_fcrn", "ranked hypotheses of test images"),
        ThesisItem("Fig 4.7", "4.5.1", "not reproduced", "-", "household objects in real time: no camera here"),
        ThesisItem("Fig 4.8, 4.5.3", "4.5.3", "reproduced", "07_fcrn", "random ground truth, object-wise as the thesis"),
        ThesisItem("4.5.4 skip connections", "4.5.4", "reproduced", "07_fcrn",
                   "with and without long skip connections, image-wise, M = 1, same budget"),
        ThesisItem("4.5.1 run time", "4.5.1", "reproduced", "07_fcrn", "one image on this CPU against 56 ms on a Titan Xp"),
    ]
