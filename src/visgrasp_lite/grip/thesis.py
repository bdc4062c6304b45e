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
