"""Figures of datasets: one row of objects per grip, and scenes with their grasp rectangles."""

from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np

from ..plots import draw_rectangles, montage
from .base import GraspDataset
from .labels import SHORT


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
