"""The fusion chapter's figures: training curves (Fig 5.9), Table 5.2 as a dot plot beside the
thesis, and "what the hand would do": one test image through the whole chain."""

from __future__ import annotations

from typing import Any, Sequence

import matplotlib.pyplot as plt
import numpy as np

from ..plots import draw_rectangles
from ..results import ResultRecord
from . import thesis


def curves_figure(rec: ResultRecord):
    """Fig 5.9: mean training loss per epoch of the grasp maps, single-task against the
    multi-task network's grasp term, and the multi-task depth term; each fold a line."""
    kinds = [k for k in ("woc", "boc") if k in rec.metrics]
    fig, axes = plt.subplots(1, len(kinds), figsize=(4.6 * len(kinds), 3.2), squeeze=False)
    for ax, k in zip(axes.flat, kinds):
        for i, (s, m) in enumerate(zip(rec.metrics[k]["single"]["curves"], rec.metrics[k]["multi"]["curves"])):
            ep = np.arange(1, len(s["loss"]) + 1)
            ax.plot(ep, s["loss"], "C0-", alpha=0.8, label="grasp, single-task" if i == 0 else None)
            ax.plot(ep, m["grasp"], "C1-", alpha=0.8, label="grasp, multi-task" if i == 0 else None)
            ax2 = ax.twinx() if i == 0 else ax2  # noqa: F821
            ax2.plot(ep, m["depth"], "C2--", alpha=0.6, label="depth, multi-task" if i == 0 else None)
        ax.set_xlabel("epoch")
        ax.set_ylabel("grasp loss (Eq 4.4)")
        ax2.set_ylabel("depth loss (Eq 4.2)", color="C2")
        ax.set_title(k.upper())
        lines = ax.get_legend_handles_labels()
        extra = ax2.get_legend_handles_labels()
        ax.legend(lines[0] + extra[0], lines[1] + extra[1], fontsize=7)
    fig.tight_layout()
    return fig


def table52_figure(recs: dict[str, ResultRecord]):
    """Table 5.2 as dots: the thesis's accuracy of each design (black) against this run's on
    each dataset given (mean and each fold), WOC and BOC side by side."""
    kinds = ("woc", "boc")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), sharey=True)
    first = next(iter(recs.values()))
    names = first.metrics["protocol"]["designs"]
    y = np.arange(len(names))
    for ax, k in zip(axes, kinds):
        th = [thesis.T52.get(n, (None, None))[0 if k == "woc" else 1] for n in names]
        ax.scatter([t if t is not None else np.nan for t in th], y, c="k", marker="D",
                   label="thesis (Cornell; two-layer CNN: ALOI + Newcastle)")
        for j, (label, rec) in enumerate(recs.items()):
            if k not in rec.metrics:
                continue
            c = f"C{j}"
            for i, n in enumerate(names):
                ax.scatter(rec.metrics[k][n]["accuracy_folds"], [i + 0.15 * (j + 1)] * len(rec.metrics[k][n]["accuracy_folds"]),
                           c=c, s=10, alpha=0.5)
            ax.scatter([rec.metrics[k][n]["accuracy"] for n in names], y + 0.15 * (j + 1), c=c, label=f"this run: {label}")
            ax.axvline(rec.metrics[k]["majority"]["accuracy"], color=c, ls=":", lw=1)
        ax.set_yticks(y, names)
        ax.set_xlabel("grip accuracy, % (dotted: majority grip)")
        ax.set_title(k.upper())
        ax.invert_yaxis()
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


def hand_figure(examples: dict[str, Any], classes: Sequence[str], labels: np.ndarray, design: str,
                crop_size: int, n: int = 4):
    """What the hand would do, for ``n`` test images: the crop with the top-ranked grasp
    rectangle, the predicted depth, the M grasp maps (ranked, best first) and ``design``'s
    grip probabilities (the true grip in bold)."""
    x = examples["inputs"]
    probas = examples["probas"][design]
    m = x.maps.shape[1]
    n = min(n, len(x))
    fig, axes = plt.subplots(n, m + 3, figsize=(1.6 * (m + 3), 1.75 * n), squeeze=False,
                             gridspec_kw={"width_ratios": [1.0] * (m + 2) + [1.3]})
    s = x.rgb.shape[1]
    for row in range(n):
        ax = axes[row]
        ax[0].imshow(x.rgb[row])
        rect = examples["top_rects"][row]
        if rect is not None:
            draw_rectangles(ax[0], np.asarray(rect) * s / crop_size)
        ax[1].imshow(x.depth[row], cmap="viridis")
        for j, h in enumerate(x.order[row]):
            ax[2 + j].imshow(x.maps[row, h], cmap="magma", vmin=0, vmax=1)
            ax[2 + j].set_title(f"#{j + 1} (h{h})", fontsize=7)
        for a in ax[:-1]:
            a.set_xticks([]); a.set_yticks([])
        p = probas[row]
        pred = int(np.argmax(p))
        colors = ["tab:green" if (i == pred and pred == labels[row]) else "tab:red" if i == pred else "0.7"
                  for i in range(len(classes))]
        ax[-1].barh(range(len(classes)), p, color=colors)
        ax[-1].set_yticks(range(len(classes)), classes, fontsize=7)
        for t, lab in zip(ax[-1].get_yticklabels(), range(len(classes))):
            t.set_fontweight("bold" if lab == labels[row] else "normal")
        ax[-1].set_xlim(0, 1)
        ax[-1].invert_yaxis()
        ax[-1].tick_params(axis="x", labelsize=6)
    axes[0, 0].set_title("crop, top grasp", fontsize=7)
    axes[0, 1].set_title("depth (normalised)", fontsize=7)
    axes[0, -1].set_title(f"{design}: grip", fontsize=7)
    fig.tight_layout()
    return fig
