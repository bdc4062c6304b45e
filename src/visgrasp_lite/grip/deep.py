"""Deep networks for the grips (thesis 3.6, 3.7.10): frozen ImageNet features for a linear
probe, and a deep network trained on each fold.

An ImageNet-pretrained EfficientNet-Lite0 stands in for the thesis's ResNet-50 (see
:mod:`visgrasp_lite.models.pretrained` for why); a ResNet-18 from random weights is the control
that separates "deep" from "pretrained"."""

from __future__ import annotations

from functools import partial
from typing import Callable

import numpy as np
import torch
from tqdm.auto import tqdm

from ..data.base import GraspDataset
from ..data.splits import Splits
from ..devices import to_device
from ..models.pretrained import LiteClassifier, to_input
from ..timing import median_ms, single_thread
from ..training import TrainSettings, fit_classifier, init_seed, predict_proba
from .protocol import CVResult, evaluate_folds


@torch.no_grad()
def lite_features(images: np.ndarray, size: int, batch: int = 64, progress: bool = True) -> np.ndarray:
    """1280-d pooled EfficientNet-Lite0 features (ImageNet weights, frozen) of every image."""
    model = to_device(LiteClassifier(pretrained=True)).eval()
    chunks = [model.forward_features(to_device(to_input(images[i:i + batch], size))).cpu().numpy()
              for i in tqdm(range(0, len(images), batch), desc="EfficientNet-Lite0 features", disable=not progress,
                            leave=False)]
    return np.concatenate(chunks)


def deep_cv(ds: GraspDataset, folds: Splits, make_model: Callable[[], torch.nn.Module], size: int,
            settings: TrainSettings, view_step: int, seed: int, name: str,
            progress: bool) -> tuple[CVResult, torch.nn.Module | None]:
    """Train a deep network on each fold (training views thinned by ``view_step``) and test it
    on all the fold's test images; returns the scores and the last fold's network."""
    transform = partial(to_input, size=size)
    last: dict[str, torch.nn.Module] = {}

    def thinned(train: np.ndarray) -> np.ndarray:
        return train[np.arange(len(train)) % view_step == 0]

    def fit_predict(train, _y, test, fold, _init):
        tr = thinned(train)
        s = init_seed(seed, fold, 0)
        torch.manual_seed(s)
        model = make_model()
        fit_classifier(model, ds.images[tr], ds.labels[tr], settings, seed=s, progress=progress,
                       desc=f"{name} {folds.kind} fold {fold + 1}/{len(folds)}", transform=transform)
        last["model"] = model
        return predict_proba(model, ds.images[test], batch_size=64, transform=transform).argmax(1)

    res = evaluate_folds(ds, fit_predict, folds, name, progress=False, extra=lambda f: {"train_images": len(thinned(f.train))})
    return res, last.get("model")


def ms_per_image(model: torch.nn.Module, image: np.ndarray, size: int, repeats: int = 10) -> float:
    """Median milliseconds to resize, normalise and classify one image (batch of one), on one
    thread like every method's time."""
    model.cpu().eval()  # one CPU thread, wherever it was trained
    with single_thread(), torch.no_grad():
        return median_ms(lambda: model(to_input(image[None], size)).argmax(1), repeats, warmup=1)
