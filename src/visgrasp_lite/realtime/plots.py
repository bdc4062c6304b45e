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
