"""Depth for the multi-task FCRN (5.2.1): the ground truth cropped like the image, its
per-crop normalisation with an exact inverse, and the errors of Eqs 5.2 and 5.3.

The thesis normalises depth per crop for training (l.1933) and computes errors on real
depths.  Here each crop's valid depths (> 0; 0 means no reading) are mapped to [0, 1] by
their own minimum and maximum, which :class:`DepthScale` keeps so that a prediction maps
back to metres.  Predictions are thus relative depth; their scale comes from the crop's
ground truth (what "the actual depth values were investigated" can mean for a per-crop
normalisation)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..data.base import GraspDataset


def crop_depths(ds: GraspDataset, crops: list, size: int) -> np.ndarray:
    """Depth (N, size, size) in metres of each image's crop (the grasp detector's
    :class:`~visgrasp_lite.grasp.crop.Crop`), at the maps' resolution; 0 where there is none.
    Nearest-neighbour sampling, so no invented depth between an object and a hole."""
    if ds.depth is None:
        raise ValueError(f"{ds.name}: the multi-task FCRN needs depth images")
    out = np.zeros((len(crops), size, size), np.float32)
    for i, c in enumerate(crops):
        full = cv2.warpAffine(ds.depth[i].astype(np.float32), c.matrix, (c.size, c.size), flags=cv2.INTER_NEAREST,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        d = cv2.resize(full, (size, size), interpolation=cv2.INTER_NEAREST)
        d[~np.isfinite(d)] = 0
        out[i] = d
    return out


@dataclass(frozen=True)
class DepthScale:
    """One crop's depth range: ``lo`` and ``hi`` metres of its valid pixels."""

    lo: float
    hi: float

    @classmethod
    def of(cls, depth: np.ndarray) -> "DepthScale":
        """The range of the valid (> 0, finite) depths of a crop; (0, 1) when there are none."""
        valid = depth[np.isfinite(depth) & (depth > 0)]
        if valid.size == 0:
            return cls(0.0, 1.0)
        lo, hi = float(valid.min()), float(valid.max())
        return cls(lo, hi if hi > lo else lo + 1e-3)

    def normalise(self, depth: np.ndarray) -> np.ndarray:
        """Metres to [0, 1] (invalid pixels stay 0)."""
        d = np.asarray(depth, np.float32)
        valid = np.isfinite(d) & (d > 0)
        return np.where(valid, (d - self.lo) / (self.hi - self.lo), 0.0).astype(np.float32)

    def metres(self, normalised: np.ndarray) -> np.ndarray:
        """The exact inverse of :meth:`normalise` on valid pixels."""
        return (np.asarray(normalised, np.float64) * (self.hi - self.lo) + self.lo).astype(np.float32)


def depth_errors(pred_m: np.ndarray, truth_m: np.ndarray) -> dict[str, float]:
    """RMSE in cm (Eq 5.2) and mean absolute relative error (Eq 5.3), both over the pixels
    with a ground truth (> 0), pooled over all images given."""
    truth = np.asarray(truth_m, np.float64)
    pred = np.asarray(pred_m, np.float64)
    valid = np.isfinite(truth) & (truth > 0)
    if not valid.any():
        return {"rmse_cm": float("nan"), "mare": float("nan"), "pixels": 0}
    err = pred[valid] - truth[valid]
    return {"rmse_cm": float(100 * np.sqrt(np.mean(err ** 2))), "mare": float(np.mean(np.abs(err) / truth[valid])),
            "pixels": int(valid.sum())}
