"""Figures of the grip-classification chapters: fold means (Fig 3.13), per-grip accuracy
against chance, confusion matrices and the feature maps of Fig 3.17."""

from __future__ import annotations

from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np

from ..data.labels import SHORT
from ..plots import montage


def cv_boxplot(results: dict, codes: Sequence[str] = ("11RMN", "21RMN"), labels: Sequence[str] = ("CNN(1)", "CNN(2)")):
    """Fold-mean accuracies of WOC and BOC for the 1- and 2-layer CNNs, like Fig 3.13 A-C.

    ``results`` is the ``results`` artifact of ``cnn-cv``: {"woc": {code: CVResult}, "boc": ...}."""
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    means = {}
    for ax, cv, title in ((axes[0], "woc", "within-object (WOC)"), (axes[1], "boc", "between-object (BOC)")):
        data = [results[cv][c].frame().groupby("fold")["accuracy"].mean().values for c in codes]
        ax.boxplot(data, tick_labels=list(labels))
        ax.set_title(title)
        ax.set_ylabel("accuracy (%)")
        means[cv] = [np.concatenate([results[cv][c].frame()["accuracy"].values for c in codes])]
    ax = axes[2]
    vals = [np.mean(means[cv][0]) for cv in ("woc", "boc")]
    errs = [np.std(means[cv][0]) for cv in ("woc", "boc")]
    ax.bar(["WOC", "BOC"], vals, yerr=errs, color=["tab:blue", "tab:orange"], capsize=6)
    ax.set_ylabel("accuracy (%)")
    ax.set_title("overall (mean and s.d.)")
    fig.tight_layout()
    return fig


def per_class_bars(summaries: dict, classes: Sequence[str], chance: dict | None = None, title: str = ""):
    """Per-grip accuracy of several runs as grouped bars, with chance levels as black ticks."""
    fig, ax = plt.subplots(figsize=(7.5, 3.2))
    width = 0.8 / max(1, len(summaries))
    x = np.arange(len(classes))
    for k, (name, s) in enumerate(summaries.items()):
        ax.bar(x + k * width - 0.4 + width / 2, [s["per_class"].get(c, np.nan) for c in classes], width, label=name)
    if chance:
        ax.scatter(x, [chance.get(c, np.nan) for c in classes], marker="_", s=900, color="black", label="chance", zorder=3)
    ax.set_xticks(x, [SHORT.get(c, c) for c in classes])
    ax.set_ylabel("accuracy (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=8, ncol=3)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def confusion_plots(matrices: dict, classes: Sequence[str]):
    """Row-normalised confusion matrices side by side."""
    fig, axes = plt.subplots(1, len(matrices), figsize=(3.6 * len(matrices), 3.3), squeeze=False)
    names = [SHORT.get(c, c) for c in classes]
    for ax, (title, m) in zip(axes.flat, matrices.items()):
        rows = m / np.maximum(1, m.sum(1, keepdims=True))
        ax.imshow(rows, cmap="Blues", vmin=0, vmax=1)
        for (r, c), v in np.ndenumerate(rows):
            ax.text(c, r, f"{100 * v:.0f}", ha="center", va="center", fontsize=8, color="white" if v > 0.6 else "black")
        ax.set_xticks(range(len(names)), names, rotation=45, fontsize=8)
        ax.set_yticks(range(len(names)), names, fontsize=8)
        ax.set_xlabel("predicted")
        ax.set_title(title, fontsize=9)
    axes[0, 0].set_ylabel("true")
    fig.tight_layout()
    return fig


def feature_map_grid(maps: np.ndarray, image: np.ndarray | None = None, title: str = ""):
    """The maps of one image (C, H, W) in a grid (25 maps: 5 x 5, like Fig 3.17), after the
    input ``image`` if given."""
    items = ([image] if image is not None else []) + [m for m in maps]
    cols = int(np.ceil(np.sqrt(len(maps)))) + (1 if image is not None else 0)
    titles = (["input"] if image is not None else []) + [f"map {k + 1}" for k in range(len(maps))]
    return montage(items, ncols=cols, titles=titles, size=0.85, cmap="gray", suptitle=title)
