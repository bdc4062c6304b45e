"""The thesis's numbers for grip classification (chapter 3), in %, in one place.

COIL-100: Table 3.3 and 3.3.4.  ALOI + Newcastle: 3.5.1 and Fig 3.13.  Transfer: Table 3.9.
"""

from __future__ import annotations

from typing import Any

from ..models.cnn import TABLE33_CODES

MAIN_ARCHS = {"1-layer": "11RMN", "2-layer": "21RMN"}
# the methods of the sift-vs-cnn (2.3) and transfer (3.6) comparisons, in their tables' order
SIFT_METHODS = ("SIFT-BoVW", "HOG", "CNN 1-layer", "CNN 2-layer")
TRANSFER_METHODS = ("EfficientNet-Lite0 probe", "EfficientNet-Lite0 fine-tuned", "ResNet-18 from scratch", "CNN 2-layer")
LATENCY_MS = {"features": 78.0, "classify": 3.0}  # 3.5.2: the two-layer CNN on ALOI, MATLAB on a desktop CPU

T33_OBJECT_RECOGNITION = {"11TAN": 83.1, "11RMN": 99.062, "22TAN": 55.23, "22RMN": 97.65, "21RMN": 99.06,
                          "22RML": 95.24}
T33_ORDER = ("pinch", "palmar_wrist_pronated", "tripod", "palmar_wrist_neutral")  # the table's column order
T33_WOC = {"11TAN": (79.43, 81.54, 76.15, 75.07), "11RMN": (92.06, 99.42, 91.8, 95.3),
           "22TAN": (75.43, 70.52, 69.36, 67.39), "22RMN": (90.54, 93.88, 89.21, 90.05),
           "21RMN": (96.84, 97.9, 96.6, 97.9), "22RML": (90.99, 98.18, 89.76, 94.03)}
T33_BOC = {"11TAN": (71.22, 21.79, 48.28, 47.01), "11RMN": (89.38, 18.78, 53.04, 54.99),
           "22TAN": (61.59, 46.25, 51.59, 51.7), "22RMN": (80.00, 28.00, 57.13, 45.84),
           "21RMN": (82.72, 32.66, 54.45, 53.17), "22RML": (87.11, 16.87, 53.99, 54.89)}
COIL_CHANCE = {"woc": {"pinch": 25.0, "tripod": 19.0, "palmar_wrist_neutral": 45.0, "palmar_wrist_pronated": 11.0},
               "boc": {"pinch": 22.0, "tripod": 22.0, "palmar_wrist_neutral": 44.0, "palmar_wrist_pronated": 11.0}}

# Table 3.9: a fine-tuned ResNet-50 on ALOI + Newcastle, tested on a mix of seen and unseen objects
T39 = {"accuracy_mean": 71.55, "per_class": {"pinch": 71.0, "palmar_wrist_neutral": 86.0, "tripod": 69.5,
                                             "palmar_wrist_pronated": 64.0}}


def cnn_numbers(dataset: str) -> dict[str, Any]:
    """The thesis's cells for the ``cnn-cv`` record: Table 3.3 for COIL-100, 3.5.1 otherwise.

    On ALOI + Newcastle (3.5.1) the thesis writes "the average grasp identification accuracy in
    WOC setting was 80.0 % and 79.9 % for one- and two-layer CNN", but WOC overall was 85.29 %
    and BOC 74.38 / 75.10 %: 80.0 and 79.9 are the means of WOC and BOC of each network (the
    layers factor's marginal means in its ANOVA), and are stored as such (``mean_woc_boc``).
    Its 78 ms is the CNN's feature extraction (3.5.2), 3 ms the classification."""
    if dataset == "coil100":
        out: dict[str, Any] = {}
        for code in TABLE33_CODES:
            out[code] = {"object_recognition": {"accuracy_mean": T33_OBJECT_RECOGNITION[code]},
                         "woc": {"per_class": dict(zip(T33_ORDER, T33_WOC[code]))},
                         "boc": {"per_class": dict(zip(T33_ORDER, T33_BOC[code]))}}
        out["11RMN"]["woc"]["accuracy_mean"] = 94.0
        out["21RMN"]["woc"]["accuracy_mean"] = 97.32
        out["11RMN"]["boc"]["accuracy_mean"] = 54.05
        out["21RMN"]["boc"]["accuracy_mean"] = 55.75
        out["chance"] = {cv: dict(v) for cv, v in COIL_CHANCE.items()}
        return out
    return {"11RMN": {"boc": {"accuracy_mean": 74.38}, "mean_woc_boc": 80.0},
            "21RMN": {"boc": {"accuracy_mean": 75.10}, "mean_woc_boc": 79.9, "latency_ms": dict(LATENCY_MS)},
            "pooled": {"woc": {"accuracy_mean": 85.29}, "boc": {"accuracy_mean": 74.74}},
            "anova": {"cv": {"F": 32.08, "df_num": 1, "df_den": 9, "p": 0.001},
                      "layers": {"F": 0.001, "df_num": 1, "df_den": 9, "p": 0.98}},
            "paired_t_boc": {"t": 0.28, "df": 9, "p": 0.78}}


def coverage(config) -> list:
    """What the grip chapters reproduce in ``config``'s profile."""
    from ..coverage import ThesisItem

    c, t = config.cnn, config.transfer
    main = f"{c.folds} folds x {c.inits} initialisations, {c.epochs} epochs"
    return [
        ThesisItem("2.3 SIFT claim, Figs 2.13, 2.14", "2.3", "reproduced", "03_sift_vs_cnn",
                   "dense SIFT bag of words and HOG with linear SVMs against the CNNs on the same folds, ms per image"),
        ThesisItem("Table 3.2", "3.3.3", "reproduced", "02_cnn", "chance levels from each test fold's objects"),
        ThesisItem("Table 3.3", "3.3.4", "partly", "02_cnn",
                   f"11RMN and 21RMN: {main}; the four other variants: {c.table33_folds} fold(s) x 1 initialisation, "
                   f"{c.table33_epochs} epochs (thesis: 10 x 10); on COIL-100 when found (the test subset has 50 of "
                   "its 100 objects)"),
        ThesisItem("Fig 3.13 A-C", "3.5.1", "reproduced", "02_cnn", f"WOC and BOC fold means, {main} (thesis: 10 x 10)"),
        ThesisItem("3.5.1 ANOVA and t-test", "3.5.1", "reproduced", "02_cnn",
                   f"two-way RM-ANOVA and paired t over {c.folds} folds (thesis: F(1,9), t(9))"),
        ThesisItem("Fig 3.17", "3.7", "reproduced", "02_cnn", "the 25 maps after the second convolution"),
        ThesisItem("3.5.2 timing", "3.5.2", "reproduced", "02_cnn", "one image on one CPU thread; the thesis used MATLAB"),
        ThesisItem("Tables 3.8, 3.9", "3.6", "partly", "04_transfer",
                   f"EfficientNet-Lite0 instead of ResNet-50; fine-tuned {t.finetune_epochs} epochs at {t.image_size} px "
                   f"on {t.finetune_folds} BOC fold(s) (thesis: 30 epochs at 224 px); plus a linear probe and a "
                   "ResNet-18 from scratch"),
    ]


def claims() -> list:
    """The checkable claims of the grip chapters (2.3, 3.3.4, 3.5, 3.6), for the claims registry."""
    from ..claims import Claim, Quantity as Q, Rule, Source

    cnn, ch2 = Source("cnn-cv"), "02_cnn"
    verdicts2 = (ch2, "Where this run agrees with the thesis, and where not")
    coil = cnn_numbers("coil100")
    pooled = {cv: ("11RMN." + cv + ".accuracy_mean", "21RMN." + cv + ".accuracy_mean") for cv in ("woc", "boc")}
    aloi = cnn_numbers("aloi")["pooled"]
    sd = {cv: ("11RMN." + cv + ".std_across_selection", "21RMN." + cv + ".std_across_selection") for cv in ("woc", "boc")}
    t33 = {c: Q(c, (f"{c}.table33.boc.accuracy_mean",),
                thesis={"coil100": coil[c]["boc"].get("accuracy_mean")} if "accuracy_mean" in coil[c]["boc"] else None)
           for c in TABLE33_CODES}
    sift, transfer = Source("sift-vs-cnn"), Source("transfer")
    cnn_boc = ("CNN 1-layer.boc.accuracy_mean", "CNN 2-layer.boc.accuracy_mean")
    hand_boc = ("SIFT-BoVW.boc.accuracy_mean", "HOG.boc.accuracy_mean")
    boc_sd = tuple(f"{m}.boc.std_across_selection" for m in SIFT_METHODS)
    ms = {short: Q(f"{short} ms/image", (f"{method}.ms_per_image.total",), unit=" ms")
          for short, method in (("SIFT", "SIFT-BoVW"), ("HOG", "HOG"), ("CNN", "CNN 2-layer"))}
    answered = ("03_sift_vs_cnn", "The claim, answered from the numbers")
    ft = TRANSFER_METHODS[1]
    return [
        Claim("sift-weaker", "2.3", "Hand-made features (SIFT bag of words, HOG) are weaker than a CNN on novel objects",
              sift, (Q("best CNN BOC", cnn_boc, "max", spread=boc_sd, thesis_keys=()),
               Q("best hand-made BOC", hand_boc, "max", thesis_keys=())),
              Rule("above", "best CNN BOC", "best hand-made BOC"), answered,
              note="the thesis states it without numbers"),
        Claim("sift-slower", "2.3", "SIFT with its bag of words is slower than the CNN", sift,
              (ms["SIFT"], ms["CNN"]), Rule("above", ms["SIFT"].name, ms["CNN"].name), answered),
        Claim("hog-faster-than-sift", "2.3", "HOG is faster than SIFT", sift,
              (ms["SIFT"], ms["HOG"]), Rule("above", ms["SIFT"].name, ms["HOG"].name), answered,
              note="the thesis: HoG and SURF are less computationally burdensome than SIFT"),
        Claim("hog-slower", "2.3", "HOG is still slower than the CNN", sift,
              (ms["HOG"], ms["CNN"]), Rule("above", ms["HOG"].name, ms["CNN"].name), answered,
              note="the thesis: HoG and SURF are still not as efficient as learning-based methods in real-time tasks"),
        Claim("best-coil-architecture", "3.3.4",
              "Two convolutions, one max pooling, ReLU and no normalisation (21RMN) is the best COIL-100 architecture "
              "(here: within 2 points of the best between objects, all variants under one protocol)",
              cnn, tuple(t33.values()), Rule("among_best", "21RMN", among=tuple(TABLE33_CODES), margin=2.0),
              (ch2, "Table 3.3: the architecture variants")),
        Claim("woc-above-boc", "3.5.1", "Within-object accuracy is far above between-object accuracy (by at least "
              "5 points)", cnn,
              (Q("WOC", pooled["woc"], "mean", thesis={"coil100": (94.0 + 97.32) / 2, "aloi": aloi["woc"]["accuracy_mean"],
                                                       "synthetic-turntable": aloi["woc"]["accuracy_mean"]}, spread=sd["woc"]),
               Q("BOC", pooled["boc"], "mean", thesis={"coil100": (54.05 + 55.75) / 2, "aloi": aloi["boc"]["accuracy_mean"],
                                                       "synthetic-turntable": aloi["boc"]["accuracy_mean"]}, spread=sd["boc"])),
              Rule("above", "WOC", "BOC", margin=5.0), verdicts2,
              note="mean of the one- and two-layer networks; on the synthetic library against ALOI's numbers"),
        Claim("cv-type-anova", "3.5.1", "Within- against between-object cross-validation: significant in the two-way "
              "RM-ANOVA", cnn, (Q("p (cross-validation type)", ("anova.cv.p",), unit="p"),),
              Rule("significant", "p (cross-validation type)", expect=True), verdicts2),
        Claim("layers-anova", "3.5.1", "One against two convolution layers: not significant in the two-way RM-ANOVA",
              cnn, (Q("p (layers)", ("anova.layers.p",), unit="p"),), Rule("significant", "p (layers)", expect=False),
              verdicts2),
        Claim("layers-t-test", "3.5.1", "One against two layers between objects: not significant in the paired t-test",
              cnn, (Q("p (paired t, BOC)", ("paired_t_boc.p",), unit="p"),),
              Rule("significant", "p (paired t, BOC)", expect=False), verdicts2),
        Claim("cnn-time", "3.5.2", "The two-layer CNN classifies an image in the thesis's time or less (78 ms of "
              "features and 3 ms of classification in MATLAB)", cnn,
              (Q("features + classify", ("21RMN.latency_ms.features", "21RMN.latency_ms.classify"), "sum",
                 thesis=LATENCY_MS["features"] + LATENCY_MS["classify"], unit=" ms"),
               Q("features", ("21RMN.latency_ms.features",), thesis=LATENCY_MS["features"], unit=" ms"),
               Q("classify", ("21RMN.latency_ms.classify",), thesis=LATENCY_MS["classify"], unit=" ms")),
              Rule("at_most", "features + classify", value=LATENCY_MS["features"] + LATENCY_MS["classify"]), verdicts2,
              note="one image on one thread of this CPU against the thesis's desktop CPU"),
        Claim("pretrained-not-better", "3.6.2", "The ImageNet-pretrained network, fine-tuned (here EfficientNet-Lite0 "
              "for ResNet-50), does not beat the small CNN between objects", transfer,
              (Q("fine-tuned BOC", (f"{ft}.boc.accuracy_mean",)),
               Q("two-layer CNN BOC", ("CNN 2-layer.boc_on_finetune_folds",), thesis_keys=("CNN 2-layer.boc.accuracy_mean",),
                 spread="CNN 2-layer.boc.std_across_selection")),
              Rule("above", "fine-tuned BOC", "two-layer CNN BOC", expect=False),
              ("04_transfer", "The thesis's conclusion, checked"),
              note="on the folds the network was fine-tuned on; the thesis's numbers are the record's (Table 3.9 "
                   "and 3.5.1 on ALOI + Newcastle, Table 3.3 on COIL-100)"),
    ]


def tables() -> list:
    """The thesis's tables of the grip chapters, for the dot plots of the results page."""
    from ..claims import Source, ThesisTable

    coil = cnn_numbers("coil100")
    t33 = [(f"{c} object rec.", f"{c}.table33.object_recognition.accuracy_mean", T33_OBJECT_RECOGNITION[c])
           for c in TABLE33_CODES]
    t33 += [(f"{c} {cv.upper()}", f"{c}.{cv}.accuracy_mean", coil[c][cv]["accuracy_mean"])
            for c in ("11RMN", "21RMN") for cv in ("woc", "boc")]
    aloi = cnn_numbers("aloi")
    f313 = [("WOC (both networks)", "pooled.woc.accuracy_mean", aloi["pooled"]["woc"]["accuracy_mean"]),
            ("BOC (both networks)", "pooled.boc.accuracy_mean", aloi["pooled"]["boc"]["accuracy_mean"]),
            ("BOC 1-layer", "11RMN.boc.accuracy_mean", aloi["11RMN"]["boc"]["accuracy_mean"]),
            ("BOC 2-layer", "21RMN.boc.accuracy_mean", aloi["21RMN"]["boc"]["accuracy_mean"])]
    ft = TRANSFER_METHODS[1]
    t39 = [("fine-tuned, all grips (the thesis: 3.6.2, seen and unseen test objects; here BOC)", f"{ft}.boc.accuracy_mean",
            T39["accuracy_mean"])]
    t39 += [(f"fine-tuned, {g.replace('_', ' ')}", f"{ft}.per_class.{g}", v) for g, v in T39["per_class"].items()]
    return [ThesisTable("Table 3.3 (COIL-100)", Source("cnn-cv"), tuple(t33)),
            ThesisTable("3.5.1 and Fig 3.13 (ALOI + Newcastle)", Source("cnn-cv"), tuple(f313)),
            ThesisTable("Table 3.9", Source("transfer"), tuple(t39))]
