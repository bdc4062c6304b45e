"""The grip-classification protocol of thesis 3.3 to 3.5: object recognition as the baseline,
grip classification under within- and between-object cross-validation with k folds x r weight
initialisations, per-grip accuracy beside chance levels, the stability analysis, and the
one-image latency.  Every method of chapters 2.3 and 3.6 (hand-made features, pretrained
networks) is scored by the same functions on the same folds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd
import torch

from ..config import CNNConfig, Config
from ..data import load_dataset
from ..data import splits as splitting
from ..data.base import GraspDataset
from ..models.cnn import GripCNN
from ..timing import median_ms, single_thread
from ..training import TrainSettings, fit_classifier, init_seed, predict_proba
from .metrics import accuracy, chance_levels, confusion, per_class_accuracy
from .preprocess import Preprocess

WOC_TEST_FRACTION = 0.1  # 65 of 72 views train (3.3.3)
BOC_TEST_FRACTION = 0.1  # about 10 % of each grip's objects test (Table 3.4)


def cv_splits(ds: GraspDataset, config: Config) -> tuple[splitting.Splits, splitting.Splits]:
    """The WOC and BOC folds of a profile: every chapter comparing methods uses these."""
    k, seed = config.cnn.folds, config.seed
    return (splitting.within_object(ds, k=k, seed=seed, test_fraction=WOC_TEST_FRACTION),
            splitting.between_object(ds, k=k, seed=seed + 1, test_fraction=BOC_TEST_FRACTION))


def load_grip_data(config: Config, dataset: str, data: Mapping[str, Any], progress: bool = True) -> GraspDataset:
    """A labelled turntable dataset for grip classification; on real sets the profile's
    ``real_view_step`` keeps every n-th view."""
    steps = {} if dataset.startswith("synthetic") else {"view_step": max(1, int(config.cnn.real_view_step))}
    ds = load_dataset(dataset, config, data, progress=progress, **steps)
    if (ds.labels < 0).any():
        raise ValueError(f"{dataset}: grip labels are needed (pass a labels CSV for ALOI)")
    return ds


def network(code: str, dataset: str, cnn: CNNConfig, in_shape: tuple[int, int], n_classes: int) -> GripCNN:
    """The grip CNN ``code`` as the thesis built it for ``dataset``: five 5 x 5 filters (3.4.1),
    except COIL-100's one-layer network, which has 15 (Fig 3.4)."""
    one_layer = code.startswith("1")
    filters = cnn.coil100_one_layer_filters if (dataset == "coil100" and one_layer) else cnn.filters
    return GripCNN(code, in_shape=in_shape, n_classes=n_classes, filters=filters)


@dataclass
class CVResult:
    """Every (fold, initialisation) run of one method under one split kind."""

    code: str
    cv: str
    classes: tuple[str, ...]
    rows: list[dict] = field(default_factory=list)
    confusion: np.ndarray | None = None
    model: torch.nn.Module | None = None  # the fold-0, init-0 model, for feature maps

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame([{k: v for k, v in r.items() if k not in ("per_class", "chance")} for r in self.rows])

    def fold_means(self) -> pd.Series:
        """Mean accuracy of each fold over its initialisations."""
        return self.frame().groupby("fold")["accuracy"].mean()

    def summary(self) -> dict[str, Any]:
        """Mean accuracy (%), per class, chance, and the stability analysis (3.3.3)."""
        df = self.frame()
        fold_means = self.fold_means()
        per_class = pd.DataFrame([r["per_class"] for r in self.rows]).mean().to_dict()
        chance = pd.DataFrame([r["chance"] for r in self.rows]).mean().to_dict() if "chance" in self.rows[0] else {}
        sizes = df.groupby("fold").size()
        init_std = df.groupby("fold")["accuracy"].std(ddof=1).mean() if sizes.min() > 1 else float("nan")
        out = {"accuracy_mean": float(df["accuracy"].mean()), "fold_means": [float(v) for v in fold_means],
               "accuracy_std": float(df["accuracy"].std(ddof=1)) if len(df) > 1 else float("nan"),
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


def score_row(ds: GraspDataset, name: str, cv: str, fold: int, init: int, test: np.ndarray, pred: np.ndarray,
              target: str = "grip") -> dict:
    """One run's accuracy (%); for grips also per-grip accuracy and chance levels."""
    y, _ = targets(ds, target)
    row = {"code": name, "cv": cv, "fold": fold, "init": init, "accuracy": 100 * accuracy(y[test], pred)}
    if target == "grip":
        row["per_class"] = {k: 100 * v for k, v in per_class_accuracy(y[test], pred, ds.classes).items()}
        row["chance"] = chance_of(ds, test)
    else:
        row["per_class"] = {}
    return row


FitPredict = Callable[[np.ndarray, np.ndarray, np.ndarray, int, int], np.ndarray]


def evaluate_folds(ds: GraspDataset, fit_predict: FitPredict, folds: splitting.Splits, name: str,
                   target: str = "grip", inits: int = 1, progress: bool = True,
                   extra: Callable[[Any], dict] | None = None) -> CVResult:
    """Score a method on ``folds``: ``fit_predict(train_idx, y_train, test_idx, fold, init) ->
    predictions`` is called for every fold and initialisation.  The confusion matrix is summed
    over all runs; ``extra(fold)`` adds columns to each row."""
    from tqdm.auto import tqdm

    y, classes = targets(ds, target)
    res = CVResult(name, folds.kind if target == "grip" else "object_recognition", classes)
    total = np.zeros((len(classes), len(classes)), int)
    cells = [(f, r) for f in folds for r in range(inits)]
    for f, r in tqdm(cells, desc=f"{name} {res.cv}", disable=not progress or len(cells) < 2, leave=False):
        pred = fit_predict(f.train, y[f.train], f.test, f.index, r)
        row = score_row(ds, name, res.cv, f.index, r, f.test, pred, target)
        if extra is not None:
            row.update(extra(f))
        res.rows.append(row)
        if target == "grip":
            total += confusion(y[f.test], pred, len(classes))
    res.confusion = total if target == "grip" else None
    return res


@dataclass(frozen=True)
class CVPlan:
    """One method's cross-validation in a grid: the CNN ``code`` trained with ``settings`` on
    every fold of ``folds``, ``inits`` initialisations each, for ``target``; ``name`` tells
    plans of the same code apart (say the main budget and Table 3.3's); ``keep`` returns the
    fold-0, init-0 network."""

    name: str
    code: str
    folds: splitting.Splits
    inits: int
    settings: TrainSettings
    target: str = "grip"
    keep: bool = False

    def cells(self) -> list[tuple[tuple, dict]]:
        """(coordinates, job) of every (fold, initialisation) cell."""
        first = self.folds.folds[0].index
        return [((self.name, self.code, self.target, self.folds.kind, f.index, r),
                 {"code": self.code, "settings": self.settings, "target": self.target, "fold": f.index, "init": r,
                  "train": f.train, "test": f.test, "keep": self.keep and f.index == first and r == 0})
                for f in self.folds for r in range(self.inits)]


def cnn_cell(shared: dict, job: dict, threads: int) -> dict:
    """One cell of the CNN grid, wherever it runs: the network ``job["code"]`` seeded by
    :func:`~visgrasp_lite.training.init_seed` of the run's seed, fold and initialisation,
    trained on the fold's training images and run on its test images.  Returns the test
    predictions and, when ``job["keep"]``, the network's weights."""
    X, y = shared["X"], shared["targets"][job["target"]]
    s = init_seed(shared["seed"], job["fold"], job["init"])
    torch.manual_seed(s)
    model = network(job["code"], shared["dataset"], shared["cnn"], X.shape[2:], shared["n_classes"][job["target"]])
    fit_classifier(model, X[job["train"]], y[job["train"]], job["settings"], seed=s)
    out: dict[str, Any] = {"pred": predict_proba(model, X[job["test"]]).argmax(1), "threads": threads}
    if job["keep"]:
        out["state"] = {k: v.detach().cpu() for k, v in model.state_dict().items()}
    return out


def cnn_shared(X: np.ndarray, ds: GraspDataset, seed: int, dataset: str, cnn: CNNConfig) -> dict:
    """What every cell of a CNN grid reads: the inputs, both kinds of labels and the settings."""
    targets_ = {t: targets(ds, t) for t in ("grip", "object")}
    return {"X": X, "targets": {t: v[0] for t, v in targets_.items()},
            "n_classes": {t: len(v[1]) for t, v in targets_.items()}, "seed": seed, "dataset": dataset, "cnn": cnn}


RunCells = Callable[..., list]


def run_cv(plans: list[CVPlan], X: np.ndarray, ds: GraspDataset, seed: int, dataset: str, cnn: CNNConfig,
           run_cells: RunCells) -> dict[str, CVResult]:
    """Every plan's cells as one grid, run by ``run_cells`` (:meth:`Context.run_cells
    <visgrasp_lite.registry.Context.run_cells>`), scored per plan: ``{plan.name: CVResult}``,
    with the kept network of the plans that ask for one."""
    cells = [c for p in plans for c in p.cells()]
    coords, jobs = [c for c, _ in cells], [j for _, j in cells]
    shared = cnn_shared(X, ds, seed, dataset, cnn)
    # one cell at a time on all the threads unless the user asks for workers: these small
    # networks use two threads well, and two one-thread workers trained fewer cells per minute
    # (benchmarks/bench_grid.py on the fast profile: 0.88 to 0.96 times one worker's rate)
    outs = run_cells(cnn_cell, jobs, coords, tag="cnn", fingerprint=ds.fingerprint(), shared=shared,
                     desc="CNN cells", default_workers=1)
    done = dict(zip(coords, outs))
    results = {}
    for p in plans:
        def fit_predict(_train, _y, _test, fold, init, p=p):
            return np.asarray(done[(p.name, p.code, p.target, p.folds.kind, fold, init)]["pred"])

        res = evaluate_folds(ds, fit_predict, p.folds, p.code, p.target, p.inits, progress=False)
        kept = [done[c] for c, j in zip(coords, jobs) if c[0] == p.name and j["keep"]]
        if kept:
            res.model = network(p.code, dataset, cnn, X.shape[2:], len(targets(ds, p.target)[1]))
            res.model.load_state_dict(kept[0]["state"])
            res.model.eval()
        results[p.name] = res
    return results


def latency_ms(model: GripCNN, prep: Preprocess, image: np.ndarray, repeats: int = 200) -> dict[str, float]:
    """Median milliseconds, on one CPU thread, to preprocess one raw image, to extract the
    CNN's features (its convolutions; the thesis's 78 ms, 3.5.2) and to classify them (the
    linear layer and softmax; the thesis's 3 ms)."""
    from ..training import probabilities

    model.cpu().eval()  # one CPU thread, wherever it was trained
    x = torch.from_numpy(prep(image))
    with single_thread(), torch.no_grad():
        feats = model.features(x)
        out = {"preprocess": median_ms(lambda: prep(image), repeats),
               "features": median_ms(lambda: model.features(x), repeats),
               "classify": median_ms(lambda: probabilities(model.classifier(feats.flatten(1))).argmax(1), repeats)}
    out["total"] = out["preprocess"] + out["features"] + out["classify"]
    return out
