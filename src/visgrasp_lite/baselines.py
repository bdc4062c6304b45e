"""The SIFT-versus-CNN experiment (thesis 2.3): hand-made features with a linear SVM against
the small CNNs, on the CNN chapter's splits, for accuracy and milliseconds per image."""

from __future__ import annotations

import time
from typing import Any, Callable, Mapping

import numpy as np

from .config import Config
from .data.base import GraspDataset
from .experiments import Outcome, experiment
from .features import BagOfVisualWords, hog_features, linear_svm
from .grip_cv import (CVResult, cv_splits, grip_row, latency_ms, load_grip_data, preprocess_for, run_cv,
                      stored_cnn_metrics, targets, thesis_numbers)
from .models.cnn import GripCNN
from .metrics import accuracy
from .splits import Splits
from .training import TrainSettings
from tqdm.auto import tqdm

METHODS = ("SIFT-BoVW", "HOG", "CNN 1-layer", "CNN 2-layer")


def run_classical(ds: GraspDataset, fit_predict: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
                  folds: Splits, name: str, target: str = "grip", progress: bool = True) -> CVResult:
    """Evaluate a ``fit_predict(train_idx, y_train, test_idx) -> predictions`` method on ``folds``."""
    y, classes = targets(ds, target)
    res = CVResult(name, folds.kind if target == "grip" else "object_recognition", classes)
    for f in tqdm(folds.folds, desc=f"{name} {res.cv}", disable=not progress, leave=False):
        pred = fit_predict(f.train, y[f.train], f.test)
        if target == "grip":
            row = grip_row(ds, name, res.cv, f.index, 0, f.test, pred)
        else:
            row = {"code": name, "cv": res.cv, "fold": f.index, "init": 0,
                   "accuracy": 100 * accuracy(y[f.test], pred), "per_class": {}}
        res.rows.append(row)
    return res


@experiment("sift-vs-cnn", "dense-SIFT bag of words and HOG with linear SVMs against the 1- and 2-layer CNNs",
            datasets=("synthetic", "coil100", "aloi"))
def sift_vs_cnn(config: Config, dataset: str, data: Mapping[str, Any], progress: bool = True,
                reuse_cnn: bool = True) -> Outcome:
    """Metrics per method: ``woc`` / ``boc`` / ``object_recognition`` summaries, ``per_class``
    (between-object) and ``ms_per_image`` (features, classify, total; one image).

    With ``reuse_cnn`` the CNN accuracies come from the ``cnn-cv`` record of the same profile,
    seed and data when there is one (same folds); the CNN timing is always measured here."""
    cc = config.classical
    ds = load_grip_data(config, dataset, data, progress)
    woc, boc = cv_splits(ds, config)
    n_or = max(1, config.cnn.table33_folds)
    orf = Splits(woc.kind, woc.seed, woc.folds[:n_or], woc.dataset_fingerprint)
    t0 = time.perf_counter()
    bovw = BagOfVisualWords(cc.n_words, cc.sift_step, cc.sift_size, cc.max_descriptors, config.seed)
    descs = bovw.descriptors(tqdm(ds.images, desc="dense SIFT", disable=not progress, leave=False))
    sift_ms = 1000 * (time.perf_counter() - t0) / len(ds)
    t0 = time.perf_counter()
    hogs = np.stack([hog_features(im) for im in tqdm(ds.images, desc="HOG", disable=not progress, leave=False)])
    hog_ms = 1000 * (time.perf_counter() - t0) / len(ds)

    def sift_fp(tr, ytr, te):
        book = BagOfVisualWords(cc.n_words, cc.sift_step, cc.sift_size, cc.max_descriptors, config.seed)
        book.fit([descs[i] for i in tr])  # the codebook sees training images only
        svm = linear_svm(cc.svm_c, config.seed).fit(book.transform([descs[i] for i in tr]), ytr)
        sift_fp.last = (book, svm)
        return svm.predict(book.transform([descs[i] for i in te]))

    def hog_fp(tr, ytr, te):
        svm = linear_svm(cc.svm_c, config.seed).fit(hogs[tr], ytr)
        hog_fp.last = svm
        return svm.predict(hogs[te])

    results: dict[str, dict[str, CVResult]] = {}
    for name, fp in (("SIFT-BoVW", sift_fp), ("HOG", hog_fp)):
        results[name] = {"woc": run_classical(ds, fp, woc, name, progress=progress),
                         "object_recognition": run_classical(ds, fp, orf, name, "object", progress)}
        results[name]["boc"] = run_classical(ds, fp, boc, name, progress=progress)  # leaves the BOC model in .last
    # per-image time of classification (codebook and SVM; HOG: SVM), one image at a time
    probe = np.arange(min(30, len(ds)))
    book, svm = sift_fp.last
    t0 = time.perf_counter()
    for i in probe:
        svm.predict(book.transform([descs[i]]))
    sift_cls = 1000 * (time.perf_counter() - t0) / len(probe)
    t0 = time.perf_counter()
    for i in probe:
        hog_fp.last.predict(hogs[i][None])
    hog_cls = 1000 * (time.perf_counter() - t0) / len(probe)
    timing = {"SIFT-BoVW": {"features": sift_ms, "classify": sift_cls, "total": sift_ms + sift_cls},
              "HOG": {"features": hog_ms, "classify": hog_cls, "total": hog_ms + hog_cls}}
    prep = preprocess_for(dataset)
    settings = TrainSettings.from_config(config.cnn)
    stored = stored_cnn_metrics(config, dataset, ds) if reuse_cnn else None
    cnn_metrics: dict[str, dict] = {}
    X = None
    for name, code in (("CNN 1-layer", "11RMN"), ("CNN 2-layer", "21RMN")):
        if stored is not None:  # the same folds, already trained and tested in cnn-cv
            m = stored[0][code]
            cnn_metrics[name] = {cv: dict(m[cv]) for cv in ("woc", "boc", "object_recognition")}
            model = GripCNN(code, prep.size, len(ds.classes))
        else:
            if X is None:
                X = prep(ds.images)
            r = {"woc": run_cv(X, ds, code, woc, 1, settings, config.seed, progress=progress),
                 "boc": run_cv(X, ds, code, boc, 1, settings, config.seed, progress=progress, keep_model=True),
                 "object_recognition": run_cv(X, ds, code, orf, 1, settings, config.seed, target="object", progress=progress)}
            results[name] = r
            cnn_metrics[name] = {cv: r[cv].summary() for cv in r}
            model = r["boc"].model
        lat = latency_ms(model, prep, ds.images[0], repeats=30)
        timing[name] = {"features": lat["preprocess"], "classify": lat["classify"], "total": lat["preprocess"] + lat["classify"]}
    metrics: dict[str, Any] = {}
    for name in METHODS:
        s = cnn_metrics[name] if name in cnn_metrics else {cv: results[name][cv].summary()
                                                           for cv in ("woc", "boc", "object_recognition")}
        s["object_recognition"].pop("per_class", None)
        metrics[name] = {**s, "per_class": s["boc"]["per_class"], "ms_per_image": timing[name]}
    metrics["protocol"] = {"woc_folds": len(woc), "boc_folds": len(boc), "cnn_epochs": settings.epochs,
                           "cnn_inits": config.cnn.inits if stored else 1, "n_words": cc.n_words, "images": len(ds),
                           "cnn_source": stored[1] if stored else "trained in this run"}
    th = thesis_numbers(dataset)
    thesis = {"CNN 1-layer": {k: v for k, v in th.get("11RMN", {}).items() if k in ("woc", "boc")},
              "CNN 2-layer": {k: v for k, v in th.get("21RMN", {}).items() if k in ("woc", "boc")}}
    if "latency_ms" in th:
        thesis["CNN 2-layer"]["ms_per_image"] = {"features": th["latency_ms"]["preprocess"], "classify": th["latency_ms"]["classify"]}
    return Outcome(metrics=metrics, thesis=thesis, data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds, "results": results})
