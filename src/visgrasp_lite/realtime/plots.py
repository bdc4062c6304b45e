"""Figures of the real-time chapter: predictions per object and view (Fig 3.14), the 6-block
protocol (Fig 3.16 A to D, with the thesis's numbers where it gives them), from the ``realtime``
and ``control`` records."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from ..data.labels import GRIPS4, SHORT
from ..results import ResultRecord

GRIP_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:olive")


def _classes(rec: ResultRecord) -> tuple[str, ...]:
    return tuple(rec.metrics.get("classes") or GRIPS4)


def predictions_figure(rec: ResultRecord):
    """One stacked bar per test object: how many of its views were given each grip; the true
    grip is written under the bar, novel objects have a black edge and a ``*``."""
    po = rec.metrics["per_object"]
    classes = _classes(rec)
    objs = sorted(po, key=lambda o: (classes.index(po[o]["grip"]), po[o]["novel"]))
    fig, ax = plt.subplots(figsize=(11, 3.2))
    bottom = np.zeros(len(objs))
    for k, g in enumerate(classes):
        vals = np.array([po[o]["predictions"][g] for o in objs])
        ax.bar(range(len(objs)), vals, bottom=bottom, color=GRIP_COLOURS[k], label=f"predicted {SHORT[g]}",
               edgecolor=["black" if po[o]["novel"] else "none" for o in objs], linewidth=0.8)
        bottom += vals
    ax.set_xticks(range(len(objs)), [f"{SHORT[po[o]['grip']][:5]}{'*' if po[o]['novel'] else ''}" for o in objs],
                  rotation=90, fontsize=7)
    ax.set_ylabel("views")
    ax.legend(fontsize=7, ncol=len(classes), loc="upper center", bbox_to_anchor=(0.5, 1.2))
    ax.set_title("true grip under each bar; * novel object", fontsize=9, y=1.2)
    fig.tight_layout()
    return fig


def protocol_figure(rec: ResultRecord, trials: list[dict[str, Any]]):
    """Fig 3.16 A to D for the simulated user: accuracy per grip and block, the trials'
    outcomes (success, accepted error, failure), the trial times per block, and D, every
    trial's snapshot, preshape and end times in order."""
    blocks = rec.metrics["per_block"]
    b = sorted(int(k) for k in blocks)
    fig, ax = plt.subplots(1, 4, figsize=(15, 3.3), gridspec_kw={"width_ratios": [1, 1, 1, 1.6]})
    for g in _classes(rec):
        ax[0].plot(b, [blocks[str(k)]["accuracy_per_grip"][g] for k in b], "o-", label=SHORT[g])
    ax[0].plot(b, [blocks[str(k)]["accuracy"] for k in b], "k-", lw=2, label="all")
    t37 = rec.thesis.get("table_3_7", {})
    for subject, style in (("M", "k--"), ("D", "k:")):  # the thesis: Table 3.7's seen (8) and unseen (16) objects
        if subject in t37:
            seen, unseen = np.array(t37[subject]["seen"], float), np.array(t37[subject]["unseen"], float)
            ax[0].plot(b, ((8 * seen + 16 * unseen) / 24)[: len(b)], style, lw=1.2, label=f"thesis {subject}")
    ax[0].set_title("A) accuracy (%); thesis: Table 3.7", fontsize=10)
    ax[0].legend(fontsize=6, ncol=2)
    ok = np.array([blocks[str(k)]["success_rate"] for k in b])
    e1 = np.array([blocks[str(k)]["error_subtype_1"] for k in b])
    e2 = np.array([blocks[str(k)]["error_subtype_2"] for k in b])
    ax[1].bar(b, ok, label="success")
    ax[1].bar(b, e1, bottom=ok, label="error subtype 1 (accepted)")
    ax[1].bar(b, e2, bottom=ok + e1, label="subtype 2 (failure)")
    ax[1].set_title("B) trials (%)", fontsize=10)
    ax[1].legend(fontsize=7)
    ax[2].boxplot([[t["t_end"] for t in trials if t["block"] == k] for k in b], positions=b, tick_labels=b)
    for subject, marker in (("M", "v"), ("D", "^")):  # the thesis's mean trial times, blocks 1 and 6 (3.5.3)
        tt = rec.thesis.get("trial_time_s", {}).get(subject)
        if tt:
            ax[2].plot([1, 6], [tt["block_1"], tt["block_6"]], marker, color="tab:red", label=f"thesis {subject}")
    if rec.thesis.get("trial_time_s"):
        ax[2].legend(fontsize=7)
    ax[2].set_title("C) trial time (s)", fontsize=10)
    for a in ax[:3]:
        a.set_xlabel("block")
    order = sorted(trials, key=lambda t: t["block"])
    x = np.arange(1, len(order) + 1)
    for key, name, col in (("t_end", "end of trial", "tab:gray"), ("t_preshape", "preshape", "tab:orange"),
                           ("t_snapshot", "snapshot", "tab:blue")):
        ax[3].bar(x, [t[key] for t in order], width=1.0, color=col, label=name)
    for k in b[1:]:
        ax[3].axvline(sum(t["block"] < k for t in order) + 0.5, color="k", lw=0.6)
    ax[3].set_xlabel("trial (blocks 1 to 6 in order)")
    ax[3].set_title("D) times of each trial (s)")
    ax[3].legend(fontsize=7)
    fig.tight_layout()
    return fig


def photo_confusion_figure(recs: dict[str, ResultRecord]):
    """One confusion matrix per training variant on the real photographs: rows the label,
    columns the prediction (and photos with no object found), counts written in."""
    fig, axes = plt.subplots(1, len(recs), figsize=(3.6 * len(recs), 3.3), squeeze=False)
    for ax, (name, r) in zip(axes[0], recs.items()):
        c = r.metrics["photos"]["confusion"]
        cm = np.array(c["counts"])
        ax.imshow(cm, cmap="Blues", vmin=0)
        for (i, j), v in np.ndenumerate(cm):
            ax.text(j, i, str(v), ha="center", va="center", color="white" if v > cm.max() / 2 else "black", fontsize=9)
        ax.set_xticks(range(len(c["columns"])), [s.replace("no object", "none") for s in c["columns"]], fontsize=8)
        ax.set_yticks(range(len(c["rows"])), c["rows"], fontsize=8)
        ax.set_xlabel("predicted", fontsize=8)
        ax.set_title(f"{name}: {r.metrics['photos']['accuracy']:.1f} %", fontsize=9)
    axes[0][0].set_ylabel("label", fontsize=8)
    fig.tight_layout()
    return fig


def photo_montage(images: np.ndarray, rows: list[dict[str, Any]], n: int = 24, cols: int = 6, title: str = ""):
    """``n`` photographs (evenly spread over ``rows``), each cut around the snapshot's box (three
    times its size, at least a third of the photo) with the box drawn and the predicted grip
    written in green where it matches the label and in red where not (the label in brackets)."""
    pick = np.unique(np.linspace(0, len(rows) - 1, min(n, len(rows))).round().astype(int))
    r_ = int(np.ceil(len(pick) / cols))
    fig, axes = plt.subplots(r_, cols, figsize=(2.2 * cols, 2.0 * r_), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, k in zip(axes.flat, pick):
        img, row = images[k], rows[k]
        H, W = img.shape[:2]
        ok = row["pred"] == row["truth"]
        colour = "tab:green" if ok else "tab:red"
        if row["box"] is not None:
            x, y, w, h = row["box"]
            side = max(3 * max(w, h), H / 3)
            cx, cy = x + w / 2, y + h / 2
            x0, y0 = int(np.clip(cx - side / 2, 0, max(0, W - side))), int(np.clip(cy - side / 2, 0, max(0, H - side)))
            ax.imshow(img[y0:int(y0 + side), x0:int(x0 + side)])
            ax.add_patch(plt.Rectangle((x - x0, y - y0), w, h, fill=False, edgecolor=colour, linewidth=1.5))
        else:
            ax.imshow(img)
        ax.set_title(f"{row['pred']} ({row['truth']})", fontsize=8, color=colour)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def depth_mask_figure(setup: Any, n: int = 4):
    """The ``n`` test frames where reading the mask from the depth channel changed the mask's
    overlap with the object's own the most (either way), one row each: the frame, the mask from
    the edges and GrabCut alone (the system's pipeline without the depth channel's mask), the
    mask read from the depth, the system's final mask (GrabCut after the depth) and the object's
    true mask, with each mask's IoU."""
    import dataclasses

    from ..plots import montage
    from ..timing import opencv_one_thread
    from .snapshot import mask_iou

    wc, pipe = setup.webcam, setup.pipeline
    if pipe.depth_margin <= 0 or wc.depth is None:
        raise ValueError("this system's pipeline does not read masks from depth (realtime.depth_segment_m is 0, or the "
                         "webcam frames have no depth channel): there is nothing to compare")
    rgb_only = dataclasses.replace(pipe, depth_margin=0.0)
    idx = [int(i) for i in np.concatenate([setup.frames[o] for o in setup.objects])]

    def iou(snap: Any, i: int) -> float:
        return mask_iou(snap.mask, wc.masks[i]) if snap.found else 0.0

    with opencv_one_thread():
        rough = {i: rgb_only(*setup.view(i)) for i in idx}
        final = {i: pipe(*setup.view(i)) for i in idx}
    change = {i: iou(final[i], i) - iou(rough[i], i) for i in idx}
    shown = sorted(idx, key=lambda i: (-abs(change[i]), i))[:n]
    imgs, titles = [], []
    empty = np.zeros(wc.masks.shape[1:], bool)
    for i in shown:
        r, f = rough[i], final[i]
        depth = f.stages.get("depth mask")
        masks = [("edges + GrabCut" if pipe.refine_iters > 0 else "edges", r.mask if r.found else empty),
                 ("depth mask", empty if depth is None else depth > 0), ("final", f.mask if f.found else empty)]
        imgs.append(wc.images[i])
        titles.append(f"{wc.families[i]} ({SHORT[wc.classes[wc.labels[i]]]})")
        for name, m in masks:
            imgs.append(m)
            titles.append(f"{name}: IoU {mask_iou(m, wc.masks[i]):.2f}" + (" (none)" if name == "depth mask"
                                                                            and depth is None else ""))
        imgs.append(wc.masks[i])
        titles.append("true mask")
    return montage(imgs, ncols=5, titles=titles, size=2.2, cmap="gray")


def finetune_figure(metrics: dict[str, Any], margin: float | None = None):
    """The ``realtime-finetune`` record's fine-tuned backbone epoch by epoch: its accuracy on the
    photos and its training loss, with the majority class, the book's goal (the majority +
    ``margin``, default :data:`~visgrasp_lite.realtime.report.PHOTO_MARGIN`) and the small CNN
    trained on the same library as lines; None when it was not trained (no photo had a box)."""
    from .report import PHOTO_MARGIN

    ref, cnn = metrics["finetuned"], metrics["small_cnn"]
    if "final" not in ref:
        return None
    margin = PHOTO_MARGIN if margin is None else margin
    fig, (ax, lx) = plt.subplots(1, 2, figsize=(9, 3.2))
    epochs = [c["epoch"] for c in ref.get("curve", [])]
    ax.plot(epochs, [c["accuracy"] for c in ref.get("curve", [])], "o-", color="tab:blue", label="fine-tuned Lite0")
    for y, name, style in ((ref["majority"], "majority class", ":"), (ref["majority"] + margin, "goal", "--"),
                           (cnn["accuracy"], "small CNN, same library", "-.")):
        ax.axhline(y, color="grey" if name != "goal" else "tab:green", ls=style, label=f"{name} ({y:.1f} %)")
    ax.set_xlabel("epoch")
    ax.set_ylabel("accuracy on the photos (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=7, loc="lower right")
    lx.plot(epochs, ref.get("loss", []), "o-", color="tab:red")
    lx.set_xlabel("epoch")
    lx.set_ylabel("training loss (cross-entropy)")
    lx.set_yscale("log")
    fig.tight_layout()
    return fig
