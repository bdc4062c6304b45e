"""The peer rerun beside the FCRN: GG-CNN (Morrison et al., RSS 2018), trained and scored here on
the same crops, folds and metric (:mod:`visgrasp_lite.models.ggcnn` has the network).

Training targets follow GG-CNN: grasp quality 1 on the central third (along the opening) of
every ground-truth rectangle, the angle as cos 2 theta and sin 2 theta and the opening on the
same pixels, zero elsewhere; the loss is the mean squared error of the four maps.  A prediction
is GG-CNN's: the quality map smoothed by a Gaussian (sigma 2 px), its peak is the grasp centre,
the angle and opening are read there, and the rectangle's plate size is half its opening (GG-CNN's
own rule, as it predicts no plate size).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
import torch
from scipy import ndimage

from ..models.ggcnn import GGCNN
from ..models.pretrained import normalize
from ..timing import median_ms
from ..training import TrainSettings, fit, predict
from .crop import dihedral, dihedral_rects
from .detector import Prepared
from .geometry import GraspRectangle, cornell_match, rectangles_from_array


def ggcnn_targets(rects: np.ndarray, size: int) -> np.ndarray:
    """The four target maps (4, size, size) of one crop's ground-truth rectangles (k, 4, 2)."""
    out = np.zeros((4, size, size), np.float32)
    for corners in rects:
        x, y, theta, w, h = GraspRectangle.from_corners(corners).as_params()
        inner = GraspRectangle.from_params(x, y, theta, w / 3, h).points
        mask = np.zeros((size, size), np.uint8)
        cv2.fillPoly(mask, [np.round(inner).astype(np.int32)], 1)
        on = mask.astype(bool)
        t = np.deg2rad(theta)
        out[0][on] = 1.0
        out[1][on], out[2][on] = np.cos(2 * t), np.sin(2 * t)
        out[3][on] = w / GGCNN.width_scale
    return out


def decode_ggcnn(maps: np.ndarray) -> GraspRectangle:
    """GG-CNN's grasp from its four maps (4, H, W): the peak of the smoothed quality."""
    q = ndimage.gaussian_filter(maps[0], 2.0)
    ang = 0.5 * np.arctan2(ndimage.gaussian_filter(maps[2], 2.0), ndimage.gaussian_filter(maps[1], 2.0))
    width = ndimage.gaussian_filter(maps[3], 1.0) * GGCNN.width_scale
    y, x = np.unravel_index(int(np.argmax(q)), q.shape)
    w = max(float(width[y, x]), 1.0)
    return GraspRectangle.from_params(float(x), float(y), float(np.degrees(ang[y, x])), w, w / 2)


@dataclass
class GGCNNDetector:
    """GG-CNN on the FCRN's crops: ``fit(prepared, idx, seed)``, then :meth:`predict_rects`."""

    epochs: int
    batch_size: int = 16
    lr: float = 1e-3
    views: int = 1  # dihedral views drawn per step, as the FCRN's cached features (1: none, 2: mirrored)
    model: GGCNN | None = None
    history: dict[str, list[float]] = field(default_factory=dict)

    def fit(self, data: Prepared, idx: np.ndarray, seed: int, progress: bool = False) -> "GGCNNDetector":
        """Train a fresh GG-CNN (Adam, as the paper) on the crops ``idx`` with a rectangle."""
        rng = np.random.default_rng(seed)
        torch.manual_seed(seed)
        self.model = GGCNN(3)
        size = data.images.shape[1]
        idx = np.array([i for i in idx if len(data.rects[i])])
        views = max(1, min(8, self.views))
        targets = {(int(i), k): ggcnn_targets(dihedral_rects(data.rects[i], size, k), size)
                   for i in idx for k in range(views)}

        def batches(_epoch: int):
            order = rng.permutation(idx)
            for s in range(0, len(order), self.batch_size):
                b = order[s:s + self.batch_size]
                view = rng.integers(views, size=len(b))
                images = np.stack([dihedral(data.images[i], np.zeros((0, 4, 2)), k)[0] for i, k in zip(b, view)])
                yield normalize(images), torch.from_numpy(np.stack([targets[(int(i), int(k))] for i, k in zip(b, view)]))

        settings = TrainSettings(self.epochs, self.batch_size, self.lr, 0.9, 0.0, "adam", "cosine")
        self.history = fit(self.model, batches, lambda p, t: ((p - t) ** 2).mean(), settings, progress, desc="GG-CNN")
        return self

    def predict_maps(self, crops: np.ndarray) -> np.ndarray:
        """The four maps (N, 4, S, S) of crops (N, S, S, 3)."""
        if self.model is None:
            raise RuntimeError("GG-CNN has no network yet: fit it first")
        return predict(self.model, crops, 16, transform=normalize, channels_last=False).numpy()

    def predict_rects(self, crops: np.ndarray) -> list[GraspRectangle]:
        """One rectangle (crop pixels) per crop."""
        return [decode_ggcnn(m) for m in self.predict_maps(crops)]

    def evaluate(self, data: Prepared, idx: np.ndarray, timing_images: int) -> dict[str, float]:
        """The Cornell metric of its one grasp per crop, and the ms of one image (network, then
        the smoothing and peak; the network's median over the first ``timing_images`` test crops)."""
        rects = self.predict_rects(data.images[idx])
        ok = [cornell_match(r, rectangles_from_array(data.rects[i])) for r, i in zip(rects, idx)]
        probe = data.images[idx[:max(1, timing_images)]]
        net = float(np.median([median_ms(lambda im=im: self.predict_maps(im[None]), repeats=3, warmup=1) for im in probe]))
        maps = self.predict_maps(probe[:1])[0]
        post = median_ms(lambda: decode_ggcnn(maps), repeats=5, warmup=1)
        return {"accuracy_top": 100 * float(np.mean(ok)) if ok else 0.0, "images": len(idx),
                "ms_per_image": {"network": net, "conversion": post, "total": net + post},
                "parameters": int(sum(p.numel() for p in self.model.parameters()))}


def aggregate_peer(scored: list[dict]) -> dict:
    """GG-CNN's metrics over folds: the mean top accuracy, its spread, each fold's, and the times."""
    tops = [c["accuracy_top"] for c in scored]
    return {"accuracy_top": float(np.mean(tops)), "accuracy_top_std": float(np.std(tops, ddof=1)) if len(tops) > 1 else None,
            "accuracy_top_folds": tops, "folds": len(scored), "test_images": int(sum(c["images"] for c in scored)),
            "parameters": scored[0]["parameters"],
            "ms_per_image": {k: float(np.mean([c["ms_per_image"][k] for c in scored])) for k in scored[0]["ms_per_image"]}}
