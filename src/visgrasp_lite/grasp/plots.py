"""Figures of the grasp-detection chapter: the ranked hypotheses of test images (Fig 4.6)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..plots import draw_rectangles
from .beliefmap import BeliefMapCodec
from .detector import Prepared
from .evaluation import CellResult


def hypotheses_figure(cell: CellResult, prep: Prepared, n: int = 5):
    """For ``n`` test images picked evenly through the test set: the crop with its ground-truth
    rectangles (yellow), and below it the M maps in ranked order with the rectangle each decodes
    to, green when it passes the metric and red when not (no rectangle: a deformed map)."""
    m = cell.maps.shape[1]
    codec = cell.detector.codec if cell.detector is not None else BeliefMapCodec.for_crop(prep.images.shape[1])
    picks = np.unique(np.linspace(0, len(cell.test) - 1, n).astype(int))
    fig, axes = plt.subplots(m + 1, len(picks), figsize=(2.1 * len(picks), 2.1 * (m + 1)), squeeze=False)
    for j, k in enumerate(picks):
        i = cell.test[k]
        ax = axes[0, j]
        ax.imshow(prep.images[i])
        draw_rectangles(ax, prep.rects[i], color="yellow", jaw_color=None, lw=0.8)
        ax.set_title(str(prep.ids[i]), fontsize=7)
        ax.axis("off")
        res = cell.per_image[k]
        for r, h in enumerate(res.order):
            ax = axes[r + 1, j]
            ax.imshow(cell.maps[k][h], cmap="magma", vmin=0, vmax=1)
            ax.axis("off")
            rect = res.rects[h]
            if rect is not None and codec is not None:
                draw_rectangles(ax, codec.to_map(rect).points[None], color="lime" if res.ok[h] else "red", jaw_color=None)
            ax.set_title(f"rank {r + 1}" + (" (chosen)" if r == 0 else ""), fontsize=7)
    fig.tight_layout()
    return fig
