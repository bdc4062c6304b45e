# Draft of the multi-hypothesis FCRN chapter (issue 8): not in the table of contents yet, because
# training does not converge within the fast profile's CPU budget (predicted maps collapse to ~0.07).
# Cells are separated by "# %%" markers; build a notebook from it once training works.
# %% [markdown]
# # The multi-hypothesis FCRN and its ranking
#
# *Thesis 4.3.2 to 4.5, Tables 4.1 and 4.2.* Most objects can be grasped in many ways. A
# network trained to output *one* grasp is punished for predicting a valid grasp that is not
# the annotated one, and for a new object it hedges: its map blurs over all the places it might
# be asked for. The thesis's answer is to let a fully convolutional residual network
# {cite}`laina2016deeper` predict **M maps at once** and train it with a soft hindsight
# meta-loss {cite}`rupprecht2017learning` (Eq 4.4):
#
# $$\mathcal{M} = (1-\epsilon)\min_m \mathcal{L}_m + \frac{\epsilon}{M-1}\sum_{m' \ne \arg\min} \mathcal{L}_{m'}, \quad \epsilon = 0.05,$$
#
# with one ground-truth map drawn at random for each sample at each step, so that the
# hypotheses spread over the valid grasps. A Gaussian-mixture fit then ranks the M maps and the
# best one becomes the prediction {cite}`ghazaei2018dealing`.
#
# **The encoder** is EfficientNet-Lite0 with ImageNet weights (the thesis used ResNet-50; its
# ImageNet weights cannot be installed offline, see the transfer chapter); ResNet-18 and
# ResNet-50 encoders are in the package too. The decoder is Laina et al.'s up-projection
# blocks back to half the input resolution. **Training** uses Adam rather than the thesis's SGD
# (momentum 0.9, learning rate 5e-4, 50 epochs), because the `fast` profile trains for a few
# epochs on a CPU, where Adam converges in far fewer steps; the augmentation is the thesis's
# (rotation within 60 degrees, translation within 20 px, scale 0.9 to 1.1), applied to image and
# rectangles together.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from visgrasp_lite import experiments
from visgrasp_lite.config import get_config
from visgrasp_lite.grasp_detection import PEERS_T41
from visgrasp_lite.paths import locate
from visgrasp_lite.plots import draw_rectangles
from visgrasp_lite.results import describe, side_by_side

cfg = get_config()
print(cfg.fcrn)

# %% [markdown]
# ## Synthetic scenes: image-wise and between-shape splits, M = 1 and M = 5

# %%
record, outcome = experiments.run("fcrn", config=cfg, dataset="synthetic")
print(describe(record))

def tables(rec):
    rows = []
    for kind, cells in rec.metrics.items():
        if kind == "protocol":
            continue
        for mm, v in cells.items():
            th = rec.thesis.get(kind, {}).get(mm, {})
            rows.append({"split": kind, "M": mm[1:], "top (thesis)": th.get("accuracy_top"), "top": v["accuracy_top"],
                         "lower (thesis)": th.get("accuracy_lower"), "lower": v["accuracy_lower"],
                         "upper (thesis)": th.get("accuracy_upper"), "upper": v["accuracy_upper"],
                         "ms/image": v["ms_per_image"]["total"], "test images": v["test_images"]})
    return pd.DataFrame(rows).set_index(["split", "M"]).round(1)

tables(record)

# %% [markdown]
# Hypotheses, the chosen one and the ground truth (like Fig 4.6): each column is a test image;
# the rows are the M maps in ranked order, with the decoded rectangle in green when it passes
# the metric and red when not; the ground truth is drawn on the image.

# %%
def show(outcome, kind, m, n=4):
    cell = outcome.artifacts["cells"][(kind, m, 0)]
    prep = outcome.artifacts["prepared"]
    test = cell["test"][:n]
    fig, axes = plt.subplots(m + 1, len(test), figsize=(2.3 * len(test), 2.2 * (m + 1)), squeeze=False)
    for j, i in enumerate(test):
        ax = axes[0, j]
        ax.imshow(prep.images[i]); draw_rectangles(ax, prep.rects[i], color="yellow", jaw_color=None, lw=0.8)
        ax.set_title(str(prep.ids[i]), fontsize=7); ax.axis("off")
        per = cell["_per_image"][j]
        for r, h in enumerate(per["order"]):
            ax = axes[r + 1, j]
            ax.imshow(cell["_maps"][j][h], cmap="magma"); ax.axis("off")
            if per["rects"][h] is not None:
                draw_rectangles(ax, np.array(per["rects"][h])[None], color="lime" if per["ok"][h] else "red", jaw_color=None)
            ax.set_title(f"rank {r + 1}" + (" (chosen)" if r == 0 else ""), fontsize=7)
    fig.tight_layout()
    return fig

fig = show(outcome, "image", max(cfg.fcrn.hypotheses))

# %% [markdown]
# ## The random-ground-truth baseline (4.5.3, Fig 4.8)
#
# A single-hypothesis network trained on a *random* ground truth each step, instead of the
# largest one, is asked to predict the average of all grasps: its maps blur.

# %%
rg_record, rg = experiments.run("fcrn", config=cfg, dataset="synthetic", hypotheses=1, split="image", random_gt=True, save=False)
display(tables(rg_record))
fig = show(rg, "image", 1)

# %% [markdown]
# ## Cornell, image-wise, when it is found

# %%
cornell_record = None
if locate("cornell").found:
    cornell_record, cornell = experiments.run("fcrn", config=cfg, dataset="cornell")
    print(describe(cornell_record))
    display(tables(cornell_record))
    fig = show(cornell, "image", max(cfg.fcrn.hypotheses))
else:
    print("Cornell not found: set VISGRASP_CORNELL=/path/to/cornell to run this section")

# %% [markdown]
# The thesis's Table 4.1 also lists other methods on Cornell. They are **quoted from the
# thesis, not rerun here**:

# %%
pd.DataFrame([{"method (quoted)": k, "image-wise (%)": v[0], "object-wise (%)": v[1]} for k, v in PEERS_T41.items()]).set_index("method (quoted)")

# %% [markdown]
# ## Agreement and disagreement with the thesis

# %%
from IPython.display import Markdown

def verdict(rec, name):
    out = []
    for kind, cells in rec.metrics.items():
        if kind == "protocol" or "M1" not in cells or len(cells) < 2:
            continue
        m1 = cells["M1"]["accuracy_top"]
        mk, best = max(((k, v["accuracy_top"]) for k, v in cells.items() if k != "M1"), key=lambda kv: kv[1])
        lo, up = cells[mk]["accuracy_lower"], cells[mk]["accuracy_upper"]
        out.append(f"{kind}-wise: single hypothesis {m1:.1f} %, {mk[1:]} hypotheses {best:.1f} % "
                   f"({'more, as in the thesis' if best > m1 else 'not more, unlike the thesis'}); "
                   f"lower and upper limits {lo:.1f} / {up:.1f} % (the ranking's choice lies between them).")
    return f"**{name}.** " + " ".join(out)

text = verdict(record, "Synthetic scenes")
if cornell_record is not None:
    text += "\n\n" + verdict(cornell_record, "Cornell subset")
Markdown(text)

# %% [markdown]
# What to take from these numbers: the `fast` profile trains each network for a few epochs at
# a quarter of the thesis's resolution on a CPU, on a few hundred synthetic scenes or 75 real
# images instead of 5310 augmented Cornell images for 50 epochs; absolute accuracies are far
# below the thesis's and noisy, since a single fold is evaluated. The *structure* of the
# result is what the chapter can show at this size: the upper limit (any hypothesis right)
# rises with M, the lower limit (all right) falls, and the ranked choice sits between them,
# which is the thesis's argument for ranking. The `full` profile (256-pixel inputs, 50 epochs,
# 5 folds, M = 1, 5, 10) is the reproduction proper; the time per image here is for a CPU,
# against the thesis's 56 ms on a Titan Xp GPU.
