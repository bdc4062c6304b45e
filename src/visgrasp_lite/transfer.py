"""Transfer learning against the small CNN (thesis 3.6, 3.7.10, Tables 3.8 and 3.9).

An ImageNet-pretrained EfficientNet-Lite0 (the thesis used ResNet-50; see
:mod:`visgrasp_lite.models.pretrained` for why) gets a new four-grip head, as a **linear
probe** (frozen features, logistic regression) and **fine-tuned** end to end.  A ResNet-18
trained from random weights is the control that separates "deep" from "pretrained".  The
two-layer CNN runs on the same between-object folds."""

from __future__ import annotations

import time
from functools import partial
from typing import Any, Mapping

import numpy as np
import torch
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from tqdm.auto import tqdm

from .baselines import run_classical
from .config import Config
from .experiments import Outcome, experiment
from .grip_cv import (CVResult, cv_splits, grip_row, latency_ms, load_grip_data, preprocess_for, run_cv,
                      stored_cnn_metrics, thesis_numbers)
from .models.cnn import GripCNN
from .models.pretrained import LiteClassifier, to_input
from .models.resnet import ResNet18
from .splits import Splits
from .training import TrainSettings, fit, init_seed, predict_proba

METHODS = ("EfficientNet-Lite0 probe", "EfficientNet-Lite0 fine-tuned", "ResNet-18 from scratch", "CNN 2-layer")
# Table 3.9 (fine-tuned ResNet-50 on ALOI + Newcastle, a mix of seen and unseen objects) and 3.5.1 (the CNN)
THESIS_T39 = {"accuracy_mean": 71.55, "per_class": {"pinch": 71.0, "palmar_wrist_neutral": 86.0, "tripod": 69.5,
                                                     "palmar_wrist_pronated": 64.0}}


@torch.no_grad()
def lite_features(images: np.ndarray, size: int, batch: int = 64, progress: bool = True) -> np.ndarray:
    """1280-d pooled EfficientNet-Lite0 features (ImageNet weights, frozen) of every image."""
    model = LiteClassifier(pretrained=True).eval()
    chunks = [model.forward_features(to_input(images[i:i + batch], size)).numpy()
              for i in tqdm(range(0, len(images), batch), desc="EfficientNet-Lite0 features", disable=not progress, leave=False)]
    return np.concatenate(chunks)


def _deep_cv(ds, folds: Splits, make_model, size: int, settings: TrainSettings, view_step: int, seed: int,
             name: str, progress: bool) -> tuple[CVResult, torch.nn.Module | None]:
    """Train a deep network on each fold (training views thinned by ``view_step``), test on all test images."""
    res = CVResult(name, folds.kind, ds.classes)
    transform = partial(to_input, size=size)
    model = None
    for f in folds:
        tr = f.train[np.arange(len(f.train)) % view_step == 0]
        s = init_seed(seed, f.index, 0)
        torch.manual_seed(s)
        model = make_model()
        fit(model, ds.images[tr], ds.labels[tr], settings, seed=s, progress=progress,
            desc=f"{name} {folds.kind} fold {f.index + 1}/{len(folds)}", transform=transform)
        pred = predict_proba(model, ds.images[f.test], batch_size=64, transform=transform).argmax(1)
        res.rows.append({**grip_row(ds, name, folds.kind, f.index, 0, f.test, pred), "train_images": len(tr)})
    return res, model


def _ms_per_image(model, images: np.ndarray, size: int, repeats: int = 10) -> float:
    model.eval()
    with torch.no_grad():
        model(to_input(images[:1], size))
        t = time.perf_counter()
        for i in range(repeats):
            model(to_input(images[i % len(images)][None], size))
    return 1000 * (time.perf_counter() - t) / repeats


@experiment("transfer", "ImageNet EfficientNet-Lite0 (probe, fine-tuned) and ResNet-18 from scratch against the 2-layer CNN",
            datasets=("synthetic", "coil100", "aloi"))
def transfer(config: Config, dataset: str, data: Mapping[str, Any], progress: bool = True,
             reuse_cnn: bool = True) -> Outcome:
    """Metrics per method: ``woc`` and ``boc`` summaries, ``per_class`` (between-object) and ``ms_per_image``."""
    tc = config.transfer
    ds = load_grip_data(config, dataset, data, progress)
    woc, boc = cv_splits(ds, config)
    nf = max(1, min(tc.finetune_folds, len(boc)))
    woc_ft = Splits(woc.kind, woc.seed, woc.folds[:nf], woc.dataset_fingerprint)
    boc_ft = Splits(boc.kind, boc.seed, boc.folds[:nf], boc.dataset_fingerprint)
    results: dict[str, dict[str, CVResult]] = {}
    timing: dict[str, float] = {}
    # 1. linear probe on frozen ImageNet features
    t0 = time.perf_counter()
    feats = lite_features(ds.images, tc.image_size, progress=progress)
    feat_ms = 1000 * (time.perf_counter() - t0) / len(ds)

    def probe_fp(tr, ytr, te):
        clf = make_pipeline(StandardScaler(), LogisticRegression(C=0.5, max_iter=2000))
        return clf.fit(feats[tr], ytr).predict(feats[te])

    name = METHODS[0]
    results[name] = {"woc": run_classical(ds, probe_fp, woc, name, progress=progress),
                     "boc": run_classical(ds, probe_fp, boc, name, progress=progress)}
    timing[name] = feat_ms
    # 2. fine-tuned, 3. from scratch: fewer folds, thinned training views (profile)
    ft = TrainSettings(tc.finetune_epochs, tc.batch_size, tc.lr, 0.9, 1e-4)
    sc = TrainSettings(tc.finetune_epochs, tc.batch_size, tc.scratch_lr, 0.9, 5e-4)
    scratch_size = max(32, tc.image_size // 2)
    for name, make, size, st in ((METHODS[1], lambda: LiteClassifier(len(ds.classes), pretrained=True), tc.image_size, ft),
                                 (METHODS[2], lambda: ResNet18(len(ds.classes)), scratch_size, sc)):
        b, model = _deep_cv(ds, boc_ft, make, size, st, tc.view_step, config.seed + 1, name, progress)
        results[name] = {"boc": b}
        if tc.finetune_woc:
            results[name]["woc"] = _deep_cv(ds, woc_ft, make, size, st, tc.view_step, config.seed, name, progress)[0]
        timing[name] = _ms_per_image(model, ds.images, size)
    # 4. the two-layer CNN on the same folds: from the cnn-cv record when there is one
    prep = preprocess_for(dataset)
    cs = TrainSettings.from_config(config.cnn)
    name = METHODS[3]
    stored = stored_cnn_metrics(config, dataset, ds) if reuse_cnn else None
    if stored is None:
        X = prep(ds.images)
        results[name] = {"woc": run_cv(X, ds, "21RMN", woc, 1, cs, config.seed, progress=progress),
                         "boc": run_cv(X, ds, "21RMN", boc, 1, cs, config.seed, progress=progress, keep_model=True)}
        model = results[name]["boc"].model
    else:
        model = GripCNN("21RMN", prep.size, len(ds.classes))
    lat = latency_ms(model, prep, ds.images[0], repeats=30)
    timing[name] = lat["preprocess"] + lat["classify"]
    metrics: dict[str, Any] = {}
    for name in METHODS:
        if name == METHODS[3] and stored is not None:
            s = {cv: dict(stored[0]["21RMN"][cv]) for cv in ("woc", "boc")}
            metrics[name] = {**s, "per_class": s["boc"]["per_class"], "ms_per_image": timing[name]}
            continue
        s = {cv: results[name][cv].summary() if cv in results[name] else
             {"accuracy_mean": None, "note": "not run in this profile (transfer.finetune_woc is off)"}
             for cv in ("woc", "boc")}
        metrics[name] = {**s, "per_class": s["boc"]["per_class"], "ms_per_image": timing[name]}
    metrics["protocol"] = {"image_size": tc.image_size, "scratch_size": scratch_size, "probe_folds": len(boc),
                           "finetune_folds": nf, "finetune_epochs": tc.finetune_epochs, "view_step": tc.view_step,
                           "finetune_woc": tc.finetune_woc, "lr": tc.lr, "batch_size": tc.batch_size,
                           "cnn_epochs": cs.epochs, "images": len(ds), "backbone": "EfficientNet-Lite0, ImageNet weights",
                           "cnn_source": stored[1] if stored else "trained in this run"}
    th = thesis_numbers(dataset)
    thesis: dict[str, Any] = {"CNN 2-layer": {k: v for k, v in th.get("21RMN", {}).items() if k == "boc"}}
    if dataset != "coil100":
        thesis["EfficientNet-Lite0 fine-tuned"] = {"boc": dict(THESIS_T39), "per_class": dict(THESIS_T39["per_class"])}
    return Outcome(metrics=metrics, thesis=thesis, data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds, "results": results})
