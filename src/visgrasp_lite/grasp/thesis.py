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
COPIES = 6  # 4.4.2: each training image augmented six times, the copies drawn once
RUNTIME_MS = 56.0  # per image on a Titan Xp, independent of M (4.4.5)
RANDOM_GT = {"largest": 82.0, "random": 68.0}  # 4.5.3: single-grasp model, largest against a random ground truth


def cells(kinds, hypotheses, random_gt: bool = False) -> dict:
    """The thesis's top / lower / upper and time for each (split, M) cell of a run.  With
    ``random_gt`` (4.5.3) the M = 1 cell's top is the thesis's random-ground-truth network's
    (68 %, in one of its object-wise folds; none for the other splits), not Table 4.1's
    largest-rectangle one; M > 1 draws its ground truth at random either way, so Table 4.1 holds."""
    out: dict = {}
    for kind in kinds:
        out[kind] = {}
        for m in hypotheses:
            key = f"M{m}"
            if random_gt and m == 1:
                top = RANDOM_GT["random"] if kind == "object" else None
                out[kind][key] = {"accuracy_top": top, "ms_per_image": {"total": RUNTIME_MS}}
                continue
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
        ThesisItem("Table 4.1", "4.4.5", "reproduced" if 10 in f.hypotheses else "partly", "07_fcrn",
                   f"image-wise, object-wise and between-shape columns with M = {hyps}"
                   + ("" if 10 in f.hypotheses else " (M = 10 image-wise in a named fast-size run committed in "
                                                     "book/records, and in the full profile)")
                   + f", {f.folds} fold(s) of each evaluated with the spread on synthetic scenes and "
                   f"{f.real_folds or f.folds} on the Cornell subset (real only and sim-to-real); GG-CNN rerun on the same folds; the other peers quoted; "
                   "named fast-size runs on four and sixteen times the scenes (book/records) beside the grid, "
                   "with the accuracy against the number of scenes"),
        ThesisItem("Table 4.2", "4.4.6", "reproduced", "07_fcrn",
                   "the same cells; lower limit read both as all hypotheses right and as the mean over hypotheses"),
        ThesisItem("Fig 4.6", "4.4.5", "reproduced", "07_fcrn", "ranked hypotheses of test images"),
        ThesisItem("Fig 4.7", "4.4.7", "not reproduced", "-", "household objects in real time: no camera here"),
        ThesisItem("Fig 4.8, 4.5.3", "4.5.3", "reproduced", "07_fcrn", "random ground truth, object-wise as the thesis"),
        ThesisItem("4.5.4 skip connections", "4.5.4", "reproduced", "07_fcrn",
                   "with and without long skip connections, image-wise, M = 1, same budget"),
        ThesisItem("4.4.5 run time", "4.4.5", "reproduced", "07_fcrn", "one image on this CPU against 56 ms on a Titan Xp"),
    ]


SPLITS = {"image": "image-wise", "object": "object-wise", "shape": "between-shape"}


def claims() -> list:
    """The checkable claims of the grasp chapters (4.5), for the claims registry."""
    from ..claims import Claim, Quantity as Q, Rule, Source

    fcrn, ch7 = Source("fcrn"), "07_fcrn"
    t41 = (ch7, "Table 4.1 on synthetic scenes: image-wise, object-wise and between-shape")
    out = []
    for kind, name in SPLITS.items():
        out.append(Claim(f"m5-above-m1-{kind}", "4.5.1", f"{name.capitalize()}: the top-ranked of M = 5 hypotheses "
                         "beats one hypothesis (Table 4.1)", fcrn,
                         (Q("M = 5", (f"{kind}.M5.accuracy_top",), spread=f"{kind}.M5.accuracy_top_std"),
                          Q("M = 1", (f"{kind}.M1.accuracy_top",), spread=f"{kind}.M1.accuracy_top_std")),
                         Rule("above", "M = 5", "M = 1"), t41,
                         datasets=("synthetic-scenes",) if kind == "shape" else None))
    gains = ("image.M5.accuracy_top", "image.M1.accuracy_top", "object.M5.accuracy_top", "object.M1.accuracy_top")
    out.append(Claim("largest-gain-between-shapes", "4.5.1", "The gain of M = 5 over M = 1 is largest between "
                     "shapes (Table 4.1)", fcrn,
                     (Q("gain between shapes", ("shape.M5.accuracy_top", "shape.M1.accuracy_top"), "diff",
                        thesis=T41["shape"]["M5"] - T41["shape"]["M1"],
                        spread=("shape.M5.accuracy_top_std", "shape.M1.accuracy_top_std")),
                      Q("largest other gain", gains, "max_diff",
                        thesis=max(T41[k]["M5"] - T41[k]["M1"] for k in ("image", "object")))),
                     Rule("above", "gain between shapes", "largest other gain"), t41, datasets=("synthetic-scenes",)))
    out.append(Claim("upper-limit-98", "4.4.6", "At least one of M = 5 hypotheses is right for nearly every image "
                     "(image-wise; Table 4.2: 98 %; here at least 90 %)", fcrn,
                     (Q("any of 5 right", ("image.M5.accuracy_upper",)),), Rule("at_least", "any of 5 right", value=90.0),
                     (ch7, "Table 4.2: the limits of M hypotheses")))
    out.append(Claim("random-ground-truth-worse", "4.5.3", "A random ground truth each step is worse than the "
                     "largest rectangle (object-wise, M = 1)", fcrn,
                     (Q("largest rectangle", ("object.M1.accuracy_top",), thesis=RANDOM_GT["largest"],
                        spread="object.M1.accuracy_top_std"),
                      Q("random rectangle", ("object.M1.accuracy_top",), thesis=RANDOM_GT["random"],
                        spread="object.M1.accuracy_top_std",
                        source=Source("fcrn", {"hypotheses": [1], "split": ["object"], "random_gt": True, "peer": False}))),
                     Rule("above", "largest rectangle", "random rectangle"),
                     (ch7, "The random-ground-truth baseline (4.5.3, Fig 4.8)"), datasets=("synthetic-scenes",)))
    # the chapter runs the profile's network and one with the skips switched (4.5.4): fast and smoke
    # train with skips by default, full without, so each side is whichever record has it.  The thesis
    # gives no accuracies for it, only "about 3 %" worse with the skips.
    m1 = {"hypotheses": [1], "split": ["image"], "peer": False}
    side = {flag: (Source("fcrn", {**m1, "skips": flag}, {"protocol.skips": flag}),
                   Source("fcrn", {}, {"protocol.skips": flag})) for flag in (False, True)}
    out.append(Claim("skips-cost", "4.5.4", "Long skip connections do not help (the thesis: about 3 % worse with "
                     "them; image-wise, M = 1)", fcrn,
                     (Q("without skips", ("image.M1.accuracy_top",), spread="image.M1.accuracy_top_std",
                        source=side[False], thesis_keys=()),
                      Q("with skips", ("image.M1.accuracy_top",), spread="image.M1.accuracy_top_std",
                        source=side[True], thesis_keys=())),
                     Rule("at_least", "without skips", "with skips"), (ch7, "Skip connections (4.5.4)"),
                     datasets=("synthetic-scenes",)))
    out.append(Claim("fcrn-time", "4.4.5", "The FCRN takes the thesis's 56 ms per image or less (Titan Xp; here "
                     "this CPU, M = 5)", fcrn,
                     (Q("ms per image", ("image.M5.ms_per_image.total",), thesis=RUNTIME_MS, unit=" ms"),),
                     Rule("at_most", "ms per image", value=RUNTIME_MS), (ch7, "The two networks' speed")))
    return out


def tables() -> list:
    """Tables 4.1 and 4.2, for the dot plots of the results page."""
    from ..claims import Source, ThesisTable

    t41 = tuple((f"{SPLITS[k]} M = {m[1:]}", f"{k}.{m}.accuracy_top", v) for k in SPLITS for m, v in T41[k].items())
    t42 = tuple((f"{SPLITS[k]} M = {m[1:]} {lim}", f"{k}.{m}.accuracy_{lim}", T42[lim][k][m])
                for k in SPLITS for m in ("M5", "M10") for lim in ("lower", "upper"))
    return [ThesisTable("Table 4.1", Source("fcrn"), t41), ThesisTable("Table 4.2", Source("fcrn"), t42)]
