"""Figures of the grasp-detection chapter: the ranked hypotheses of test images (Fig 4.6) and the
accuracy against the number of training scenes."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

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


def scaling_figure(curve: pd.DataFrame, thesis_m1: float, goal: float):
    """The rows of :func:`~visgrasp_lite.grasp.report.scaling_curve` on a log axis of scenes:
    M = 1 and M = 5 top-ranked with their fold spread, M = 5's any-right, and two lines, the
    thesis's M = 1 (Table 4.1) and this book's ``goal``.  Returns the figure."""
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for col, style in (("M = 1", "o-"), ("M = 5", "s-")):
        ax.errorbar(curve.index, curve[f"{col} top"], yerr=curve[f"{col} s.d."], fmt=style, capsize=3,
                    label=f"{col}, top-ranked")
    ax.plot(curve.index, curve["M = 5 any right"], "^--", label="M = 5, any right")
    right = curve.index.max()
    for y, colour, text in ((thesis_m1, "grey", "thesis, M = 1 (Cornell, image-wise)"),
                            (goal, "tab:red", "this book's goal for M = 1")):
        ax.axhline(y, color=colour, lw=0.8, ls=":")
        ax.text(right, y - 1.7, text, fontsize=8, color=colour, ha="right")
    ax.set_xscale("log")
    ax.set_xticks(curve.index, [str(n) for n in curve.index])
    ax.minorticks_off()
    ax.set_xlabel("synthetic scenes (4/5 of them train each fold)")
    ax.set_ylabel("image-wise success (%)")
    ax.set_ylim(40, 100)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("The frozen-encoder recipe against the amount of data")
    return fig
