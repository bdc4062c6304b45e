"""The thesis's image preprocessing (3.3.1, 3.4.1) as one reusable transform."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Preprocess:
    """Grey, crop to the target aspect (centred), resize to ``size`` (rows, cols), Gaussian
    then median filter, z-score per image.  ``__call__`` maps (N, H, W, 3) uint8 RGB (or one
    image) to (N, 1, rows, cols) float32.

    COIL-100 in 3.3 uses 32 x 32, ALOI in 3.4 uses 36 x 48 (rows x columns).  The thesis names
    the filters but not their sizes; 3 x 3 kernels (Gaussian sigma 0.5) are used here."""

    size: tuple[int, int] = (36, 48)
    gaussian_sigma: float = 0.5
    median_ksize: int = 3
    crop_to_aspect: bool = True

    def one(self, img: np.ndarray) -> np.ndarray:
        if img.ndim != 3 or img.shape[2] != 3:
            raise ValueError(f"expected an RGB image (H, W, 3), got shape {img.shape}")
        grey = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
        rows, cols = self.size
        if self.crop_to_aspect:
            h, w = grey.shape
            target = cols / rows
            if w / h > target + 1e-6:  # too wide: crop columns
                nw = int(round(h * target))
                x0 = (w - nw) // 2
                grey = grey[:, x0:x0 + nw]
            elif w / h < target - 1e-6:  # too tall: crop rows
                nh = int(round(w / target))
                y0 = (h - nh) // 2
                grey = grey[y0:y0 + nh]
        small = cv2.resize(grey, (cols, rows), interpolation=cv2.INTER_AREA)
        if self.gaussian_sigma > 0:
            small = cv2.GaussianBlur(small, (3, 3), self.gaussian_sigma)
        if self.median_ksize > 1:
            small = cv2.medianBlur(small, self.median_ksize)
        x = small.astype(np.float32)
        return (x - x.mean()) / (x.std() + 1e-6)

    def __call__(self, images: np.ndarray) -> np.ndarray:
        images = np.asarray(images)
        if images.ndim == 3:
            images = images[None]
        return np.stack([self.one(im) for im in images])[:, None]


def preprocess_for(dataset: str) -> Preprocess:
    """32 x 32 for COIL-100 (3.3.1), 36 x 48 for the ALOI-like data (3.4.1)."""
    return Preprocess(size=(32, 32)) if dataset == "coil100" else Preprocess(size=(36, 48))
