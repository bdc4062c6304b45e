"""The grip-classification protocol of thesis 3.3 to 3.5: object recognition as the baseline,
grip classification under within- and between-object cross-validation with k folds x r weight
initialisations, per-class accuracy beside chance levels, the stability analysis, and the
two-way repeated-measures ANOVA with its post-hoc paired t-test.

``visgrasp run cnn-cv`` and the CNN chapter both call :func:`cnn_cv`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd
import torch

from . import splits as splitting
from .config import Config
from .data import load_dataset
from .data.base import GraspDataset
from .experiments import Outcome, experiment
from .metrics import accuracy, chance_levels, confusion, per_class_accuracy
from .models.cnn import TABLE33_CODES, GripCNN
from .preprocess import Preprocess
from .training import TrainSettings, fit, init_seed, predict_proba

MAIN_ARCHS = {"1-layer": "11RMN", "2-layer": "21RMN"}
WOC_TEST_FRACTION = 0.1  # 65 of 72 views train (3.3.3)
BOC_TEST_FRACTION = 0.1  # about 10 % of each grip's objects test (Table 3.4)

# Thesis numbers, in %.  COIL-100: Table 3.3 and 3.3.4.  ALOI + Newcastle: 3.5.1 and Fig 3.13.
_T33_OR = {"11TAN": 83.1, "11RMN": 99.062, "22TAN": 55.23, "22RMN": 97.65, "21RMN": 99.06, "22RML": 95.24}
_T33_WOC = {"11TAN": (79.43, 81.54, 76.15, 75.07), "11RMN": (92.06, 99.42, 91.8, 95.3),
            "22TAN": (75.43, 70.52, 69.36, 67.39), "22RMN": (90.54, 93.88, 89.21, 90.05),
            "21RMN": (96.84, 97.9, 96.6, 97.9), "22RML": (90.99, 98.18, 89.76, 94.03)}
_T33_BOC = {"11TAN": (71.22, 21.79, 48.28, 47.01), "11RMN": (89.38, 18.78, 53.04, 54.99),
            "22TAN": (61.59, 46.25, 51.59, 51.7), "22RMN": (80.00, 28.00, 57.13, 45.84),
            "21RMN": (82.72, 32.66, 54.45, 53.17), "22RML": (87.11, 16.87, 53.99, 54.89)}
_T33_ORDER = ("pinch", "palmar_wrist_pronated", "tripod", "palmar_wrist_neutral")  # the table's column order


def thesis_numbers(dataset: str) -> dict[str, Any]:
    """The thesis's cells for a dataset: Table 3.3 for COIL-100, 3.5.1 for the ALOI-like data."""
    if dataset == "coil100":
        out: dict[str, Any] = {}
        for code in TABLE33_CODES:
            out[code] = {"object_recognition": {"accuracy_mean": _T33_OR[code]},
                         "woc": {"per_class": dict(zip(_T33_ORDER, _T33_WOC[code]))},
                         "boc": {"per_class": dict(zip(_T33_ORDER, _T33_BOC[code]))}}
        out["11RMN"]["woc"]["accuracy_mean"] = 94.0
        out["21RMN"]["woc"]["accuracy_mean"] = 97.32
        out["11RMN"]["boc"]["accuracy_mean"] = 54.05
        out["21RMN"]["boc"]["accuracy_mean"] = 55.75
        out["chance"] = {"woc": {"pinch": 25.0, "tripod": 19.0, "palmar_wrist_neutral": 45.0, "palmar_wrist_pronated": 11.0},
                         "boc": {"pinch": 22.0, "tripod": 22.0, "palmar_wrist_neutral": 44.0, "palmar_wrist_pronated": 11.0}}
        return out
    return {"11RMN": {"woc": {"accuracy_mean": 80.0}, "boc": {"accuracy_mean": 74.38}},
            "21RMN": {"woc": {"accuracy_mean": 79.9}, "boc": {"accuracy_mean": 75.10}},
            "pooled": {"woc": {"accuracy_mean": 85.29}, "boc": {"accuracy_mean": 74.74}},
            "anova": {"cv": {"F": 32.08, "df_num": 1, "df_den": 9, "p": 0.001},
                      "layers": {"F": 0.001, "df_num": 1, "df_den": 9, "p": 0.98}},
            "paired_t_boc": {"t": 0.28, "df": 9, "p": 0.78},
            "latency_ms": {"preprocess": 78.0, "classify": 3.0}}


def cv_splits(ds: GraspDataset, config: Config) -> tuple[splitting.Splits, splitting.Splits]:
    """The WOC and BOC folds of a profile: every chapter comparing methods uses these."""
    k, seed = config.cnn.folds, config.seed
    return (splitting.within_object(ds, k=k, seed=seed, test_fraction=WOC_TEST_FRACTION),
            splitting.between_object(ds, k=k, seed=seed + 1, test_fraction=BOC_TEST_FRACTION))


def load_grip_data(config: Config, dataset: str, data: Mapping[str, Any], progress: bool = True) -> GraspDataset:
    """A labelled turntable dataset for grip classification; on real sets the profile's
    ``real_view_step`` keeps every n-th view."""
    ds = load_dataset(dataset, config, data, progress=progress)
    if (ds.labels < 0).any():
        raise ValueError(f"{dataset}: grip labels are needed (pass a labels CSV for ALOI)")
    step = config.cnn.real_view_step
    if dataset != "synthetic" and step > 1:
        ds = ds.subset(np.flatnonzero(np.round(ds.view_angles) % (5 * step) == 0))
    return ds


def stored_cnn_metrics(config: Config, dataset: str, ds: GraspDataset) -> tuple[dict, str] | None:
    """The ``cnn-cv`` record of the same profile, seed, sizes and data, if one was written:
    (its metrics, a line saying where and when).  Other chapters reuse its CNN accuracies,
    which were computed on the same folds, instead of training the networks again."""
    from .results import load_record

    try:
        rec = load_record("cnn-cv", dataset, config.profile)
    except (OSError, ValueError):
        return None
    same = (rec.data_fingerprint == ds.fingerprint() and rec.seed == config.seed
            and rec.config.get("cnn") == config.to_dict()["cnn"] and "21RMN" in rec.metrics)
    return (rec.metrics, f"cnn-cv record of {rec.created} (commit {rec.commit})") if same else None


def preprocess_for(dataset: str) -> Preprocess:
    """32 x 32 for COIL-100 (3.3.1), 36 x 48 for the ALOI-like data (3.4.1)."""
    return Preprocess(size=(32, 32)) if dataset == "coil100" else Preprocess(size=(36, 48))


@dataclass
class CVResult:
    """Every (fold, initialisation) run of one architecture under one split kind."""

    code: str
    cv: str
    classes: tuple[str, ...]
    rows: list[dict] = field(default_factory=list)
    confusion: np.ndarray | None = None
    model: GripCNN | None = None  # the fold-0, init-0 model, for feature maps

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame([{k: v for k, v in r.items() if k != "per_class"} for r in self.rows])

    def summary(self) -> dict[str, Any]:
        """Mean accuracy (%), per class, chance, and the stability analysis (3.3.3)."""
        df = self.frame()
        fold_means = df.groupby("fold")["accuracy"].mean()
        per_class = pd.DataFrame([r["per_class"] for r in self.rows]).mean().to_dict()
        chance = pd.DataFrame([r["chance"] for r in self.rows]).mean().to_dict() if "chance" in self.rows[0] else {}
        init_std = df.groupby("fold")["accuracy"].std(ddof=1).mean() if df.groupby("fold").size().min() > 1 else float("nan")
        out = {"accuracy_mean": float(df["accuracy"].mean()), "accuracy_std": float(df["accuracy"].std(ddof=1)) if len(df) > 1 else float("nan"),
               "per_class": {k: float(v) for k, v in per_class.items()},
               "std_across_selection": float(fold_means.std(ddof=1)) if len(fold_means) > 1 else float("nan"),
               "std_across_init": float(init_std), "runs": int(len(df)), "folds": int(df["fold"].nunique())}
        if chance:
            out["chance"] = {k: float(v) for k, v in chance.items()}
        return out


def targets(ds: GraspDataset, target: str = "grip") -> tuple[np.ndarray, tuple[str, ...]]:
    """Labels and class names for ``target``: the grips, or (object recognition) the object index."""
    if target == "object":
        index = {o: i for i, o in enumerate(ds.objects)}
        return np.array([index[o] for o in ds.object_ids]), tuple(str(o) for o in ds.objects)
    return ds.labels, ds.classes


def chance_of(ds: GraspDataset, test: np.ndarray) -> dict[str, float]:
    """Chance level (%) of each grip from the test set's objects, as Table 3.2."""
    objs = np.unique(ds.object_ids[test])
    labs = np.array([ds.labels[np.flatnonzero(ds.object_ids == o)[0]] for o in objs])
    return {k: 100 * v for k, v in chance_levels(labs, ds.classes).items()}


def grip_row(ds: GraspDataset, name: str, cv: str, fold: int, init: int, test: np.ndarray, pred: np.ndarray) -> dict:
    """One run's accuracy, per-grip accuracy and chance levels, in %."""
    y = ds.labels[test]
    return {"code": name, "cv": cv, "fold": fold, "init": init, "accuracy": 100 * accuracy(y, pred),
            "per_class": {k: 100 * v for k, v in per_class_accuracy(y, pred, ds.classes).items()},
            "chance": chance_of(ds, test)}


def run_cv(X: np.ndarray, ds: GraspDataset, code: str, folds: splitting.Splits, inits: int,
           settings: TrainSettings, seed: int, target: str = "grip", progress: bool = True,
           keep_model: bool = False) -> CVResult:
    """Train and test ``code`` on every fold, ``inits`` weight initialisations each."""
    y, classes = targets(ds, target)
    res = CVResult(code, folds.kind if target == "grip" else "object_recognition", classes)
    total = np.zeros((len(classes), len(classes)), int)
    for f in folds:
        for r in range(inits):
            s = init_seed(seed, f.index, r)
            torch.manual_seed(s)
            model = GripCNN(code, in_shape=X.shape[2:], n_classes=len(classes))
            fit(model, X[f.train], y[f.train], settings, seed=s, progress=progress,
                desc=f"{code} {res.cv} fold {f.index + 1}/{len(folds)} init {r + 1}/{inits}")
            pred = predict_proba(model, X[f.test]).argmax(1)
            if target == "grip":
                row = grip_row(ds, code, res.cv, f.index, r, f.test, pred)
                total += confusion(y[f.test], pred, len(classes))
            else:
                row = {"code": code, "cv": res.cv, "fold": f.index, "init": r,
                       "accuracy": 100 * accuracy(y[f.test], pred), "per_class": {}}
            res.rows.append(row)
            if keep_model and f.index == 0 and r == 0:
                res.model = model
    res.confusion = total if target == "grip" else None
    return res


def rm_anova(woc: dict[str, CVResult], boc: dict[str, CVResult]) -> dict[str, Any]:
    """Two-way repeated-measures ANOVA (cross-validation type x number of layers) over fold
    means, each fold index a subject, as 3.4.5; with statsmodels' AnovaRM."""
    from statsmodels.stats.anova import AnovaRM

    rows = []
    for cv, results in (("WOC", woc), ("BOC", boc)):
        for layers, res in results.items():
            for fold, acc in res.frame().groupby("fold")["accuracy"].mean().items():
                rows.append({"fold": fold, "cv": cv, "layers": layers, "accuracy": acc})
    df = pd.DataFrame(rows)
    if df["fold"].nunique() < 2:
        return {"note": "needs at least two folds"}
    table = AnovaRM(df, "accuracy", "fold", within=["cv", "layers"]).fit().anova_table
    name = {"cv": "cv", "layers": "layers", "cv:layers": "interaction"}
    return {name[k]: {"F": float(r["F Value"]), "df_num": float(r["Num DF"]), "df_den": float(r["Den DF"]),
                      "p": float(r["Pr > F"])} for k, r in table.iterrows()}


def paired_t(a: CVResult, b: CVResult) -> dict[str, float]:
    """Paired t-test of two architectures' fold means (the thesis's post-hoc test)."""
    from scipy.stats import ttest_rel

    ma = a.frame().groupby("fold")["accuracy"].mean()
    mb = b.frame().groupby("fold")["accuracy"].mean()
    if len(ma) < 2:
        return {"t": float("nan"), "df": float(len(ma) - 1), "p": float("nan")}
    t = ttest_rel(mb.values, ma.values)
    return {"t": float(t.statistic), "df": float(len(ma) - 1), "p": float(t.pvalue)}


def latency_ms(model: GripCNN, prep: Preprocess, image: np.ndarray, repeats: int = 200) -> dict[str, float]:
    """Median milliseconds to preprocess one raw image and to classify it, on one CPU thread."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        model.eval()
        t_pre, t_cls = [], []
        x = None
        with torch.no_grad():
            for _ in range(repeats):
                t0 = time.perf_counter()
                x = torch.from_numpy(prep(image))
                t1 = time.perf_counter()
                model(x).argmax(1)
                t2 = time.perf_counter()
                t_pre.append(t1 - t0)
                t_cls.append(t2 - t1)
    finally:
        torch.set_num_threads(threads)
    return {"preprocess": 1000 * float(np.median(t_pre)), "classify": 1000 * float(np.median(t_cls))}


@experiment("cnn-cv", "the 1- and 2-layer CNN grip classifiers: object recognition, WOC and BOC, Table 3.3, ANOVA",
            datasets=("synthetic", "coil100", "aloi"))
def cnn_cv(config: Config, dataset: str, data: Mapping[str, Any], progress: bool = True,
           table33: bool = True, codes: Sequence[str] | None = None) -> Outcome:
    """Run the protocol.  Metrics per architecture code: ``woc``, ``boc``, ``object_recognition``
    (each with ``accuracy_mean``, ``per_class`` ...) and ``latency_ms``; plus ``anova`` and
    ``paired_t_boc`` over the two main networks (11RMN and 21RMN)."""
    ds = load_grip_data(config, dataset, data, progress)
    cnn = config.cnn
    prep = preprocess_for(dataset)
    X = prep(ds.images)
    settings = TrainSettings.from_config(cnn)
    seed = config.seed
    woc_split, boc_split = cv_splits(ds, config)
    main = list(MAIN_ARCHS.values())
    extra = [c for c in (codes or (TABLE33_CODES if table33 else ())) if c not in main]
    small = TrainSettings(cnn.table33_epochs, settings.batch_size, settings.lr, settings.momentum, settings.weight_decay)
    woc_small = splitting.Splits(woc_split.kind, seed, woc_split.folds[:cnn.table33_folds], woc_split.dataset_fingerprint)
    boc_small = splitting.Splits(boc_split.kind, seed, boc_split.folds[:cnn.table33_folds], boc_split.dataset_fingerprint)
    metrics: dict[str, Any] = {}
    results: dict[str, dict[str, CVResult]] = {"woc": {}, "boc": {}, "object_recognition": {}}
    for code in main + extra:
        is_main = code in main
        st, inits = (settings, cnn.inits) if is_main else (small, 1)
        wf, bf = (woc_split, boc_split) if is_main else (woc_small, boc_small)
        woc = run_cv(X, ds, code, wf, inits, st, seed, progress=progress)
        boc = run_cv(X, ds, code, bf, inits, st, seed, progress=progress, keep_model=is_main)
        orec = run_cv(X, ds, code, woc_small, 1, st, seed, target="object", progress=progress)
        results["woc"][code], results["boc"][code], results["object_recognition"][code] = woc, boc, orec
        m = {"woc": woc.summary(), "boc": boc.summary(), "object_recognition": orec.summary(),
             "latency_ms": latency_ms(boc.model or GripCNN(code, X.shape[2:], len(ds.classes)), prep, ds.images[0],
                                      repeats=50 if is_main else 10),
             "protocol": {"folds": len(wf), "inits": inits, "epochs": st.epochs}}
        m["object_recognition"].pop("per_class", None)
        metrics[code] = m
    layer_of = {v: k for k, v in MAIN_ARCHS.items()}
    metrics["anova"] = rm_anova({layer_of[c]: results["woc"][c] for c in main}, {layer_of[c]: results["boc"][c] for c in main})
    metrics["paired_t_boc"] = paired_t(results["boc"]["11RMN"], results["boc"]["21RMN"])
    metrics["pooled"] = {cv: {"accuracy_mean": float(np.mean([metrics[c][cv]["accuracy_mean"] for c in main]))}
                         for cv in ("woc", "boc")}
    metrics["chance"] = {"woc": metrics["21RMN"]["woc"].get("chance", {}), "boc": metrics["21RMN"]["boc"].get("chance", {})}
    metrics["data"] = {"images": len(ds), "objects": int(len(ds.objects)), "objects_per_class": ds.class_counts("object"),
                       "input_size": list(prep.size), "view_step": cnn.real_view_step if dataset != "synthetic" else 1}
    return Outcome(metrics=metrics, thesis=thesis_numbers(dataset), data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds, "X": X, "results": results, "preprocess": prep,
                              "splits": {"woc": woc_split, "boc": boc_split}})
