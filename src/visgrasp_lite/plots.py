"""Figures that every part uses: image montages and grasp rectangles drawn on images."""

from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np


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


def draw_rectangles(ax, rects: np.ndarray, color: str = "lime", lw: float = 1.2, jaw_color: str | None = "red"):
    """Draw Cornell-style rectangles (k, 4, 2); the opening edges (0-1, 2-3) in ``jaw_color``."""
    for r in np.asarray(rects).reshape(-1, 4, 2):
        closed = np.vstack([r, r[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color=color, lw=lw)
        if jaw_color:
            ax.plot(r[[1, 2], 0], r[[1, 2], 1], color=jaw_color, lw=lw * 1.5)
            ax.plot(r[[3, 0], 0], r[[3, 0], 1], color=jaw_color, lw=lw * 1.5)
