"""Figures the chapters share: image montages and grasp rectangles drawn on images."""

from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np

from .data.base import GraspDataset
from .data.labels import SHORT


def montage(images: Sequence[np.ndarray], ncols: int, titles: Sequence[str] | None = None,
            size: float = 1.4, cmap: str | None = None, suptitle: str | None = None):
    """A grid of images; returns the figure."""
    n = len(images)
    nrows = max(1, int(np.ceil(n / ncols)))
    fig, axes = plt.subplots(nrows, ncols, figsize=(ncols * size, nrows * size), squeeze=False)
    for i, ax in enumerate(axes.flat):
        ax.axis("off")
        if i < n:
            ax.imshow(images[i], cmap=cmap)
            if titles is not None:
                ax.set_title(titles[i], fontsize=7)
    if suptitle:
        fig.suptitle(suptitle)
    fig.tight_layout()
    return fig


def class_montage(ds: GraspDataset, per_class: int = 8, seed: int = 0, size: float = 1.3):
    """``per_class`` images of distinct objects for each grip, one row per grip."""
    rng = np.random.default_rng(seed)
    imgs, titles = [], []
    for c, name in enumerate(ds.classes):
        objs = np.unique(ds.object_ids[ds.labels == c])
        pick = rng.permutation(objs)[:per_class]
        for k in range(per_class):
            if k < len(pick):
                idx = rng.choice(np.flatnonzero(ds.object_ids == pick[k]))
                imgs.append(ds.images[idx])
            else:
                imgs.append(np.zeros_like(ds.images[0]))
            titles.append(SHORT.get(name, name) if k == 0 else "")
    return montage(imgs, per_class, titles, size=size)


def draw_rectangles(ax, rects: np.ndarray, color: str = "lime", lw: float = 1.2, jaw_color: str | None = "red"):
    """Draw Cornell-style rectangles (k, 4, 2); the opening edges (0-1, 2-3) in ``jaw_color``."""
    for r in np.asarray(rects).reshape(-1, 4, 2):
        closed = np.vstack([r, r[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color=color, lw=lw)
        if jaw_color:
            ax.plot(r[[1, 2], 0], r[[1, 2], 1], color=jaw_color, lw=lw * 1.5)
            ax.plot(r[[3, 0], 0], r[[3, 0], 1], color=jaw_color, lw=lw * 1.5)


def show_grasps(ds: GraspDataset, index: Sequence[int], ncols: int = 4, size: float = 3.0, negatives: bool = True):
    """Images with their positive (green, plates red) and negative (blue) rectangles."""
    nrows = int(np.ceil(len(index) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(ncols * size, nrows * size * 0.8), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, i in zip(axes.flat, index):
        ax.imshow(ds.images[i])
        if negatives and ds.negatives is not None:
            draw_rectangles(ax, ds.negatives[i], color="deepskyblue", jaw_color=None, lw=0.8)
        draw_rectangles(ax, ds.rectangles[i])
        ax.set_title(f"{ds.image_ids[i]} ({len(ds.rectangles[i])} grasps)", fontsize=8)
    fig.tight_layout()
    return fig
