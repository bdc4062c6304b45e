"""Chapter 5's grip labels and folds: three grips (pinch, power, tripod) from DeGol et al.'s
labels, key dropped and tool merged into power (5.3.1); WOC = image-wise folds (an object may
have images on both sides), BOC = object-wise folds (5.3.2), stratified by grip so every grip
has test objects (this book's choice: the thesis does not say)."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import replace
from typing import Any

import numpy as np

from ..data import splits as splitting
from ..data.base import GraspDataset
from ..data.labels import GRIPS3, degol_from_dimensions, degol_to_grip3

KINDS = ("woc", "boc")


def grip_dataset(ds: GraspDataset) -> GraspDataset:
    """``ds`` with three-grip labels, images of the key grip (and unlabelled ones) left out.

    Cornell comes labelled this way by its loader; the synthetic scenes are relabelled from
    each object's dimensions with the generator's DeGol rule (cards and coins are key)."""
    if tuple(ds.classes) == GRIPS3:
        keep = ds.labels >= 0
        out = ds.subset(keep)
        out.meta = {**ds.meta, "grip_labels": "dataset's own three-grip labels",
                    "dropped_unlabelled": int((~keep).sum())}
        return out
    table = ds.meta.get("objects")
    if not table:
        raise ValueError(f"{ds.name}: no three-grip labels and no object table to derive them from")
    grip = {}
    for o in table:
        g = degol_to_grip3(degol_from_dimensions(o["width_cm"], o["depth_cm"], o["height_cm"]))
        grip[int(o["object_id"])] = -1 if g is None else GRIPS3.index(g)
    labels = np.array([grip[int(o)] for o in ds.object_ids], int)
    keep = labels >= 0
    out = replace(ds, labels=labels, classes=GRIPS3).subset(keep)
    out.meta = {**ds.meta, "grip_labels": "generator's DeGol rule, key dropped, tool -> power",
                "dropped_key": int((~keep).sum())}
    return out


def label_noise(ds: GraspDataset) -> dict[int, list[str]]:
    """Objects whose images carry more than one grip label (Cornell's label noise, l.2019)."""
    seen: dict[int, set[int]] = defaultdict(set)
    for o, lab in zip(ds.object_ids, ds.labels):
        seen[int(o)].add(int(lab))
    return {o: [ds.classes[g] for g in sorted(s)] for o, s in seen.items() if len(s) > 1}


def grip_splits(ds: GraspDataset, kind: str, folds: int, total: int, seed: int) -> splitting.Splits:
    """WOC (image-wise ``total``-fold) or BOC (objects of each grip cut into ``total`` parts,
    so each fold tests objects of every grip); the first ``folds`` are kept.  Where a grip has
    fewer objects than ``total``, BOC uses as many folds as the rarest grip allows (at least 2)."""
    if kind == "woc":
        return splitting.image_wise(ds, k=total, seed=seed).head(folds)
    if kind != "boc":
        raise ValueError(f"unknown fold kind {kind!r}; choose woc or boc")
    per_grip = np.bincount(list(ds.object_labels().values()), minlength=len(ds.classes))
    rarest = int(per_grip[per_grip > 0].min())
    k = max(2, min(total, rarest))
    if rarest < 2:
        raise ValueError(f"{ds.name}: a grip has only {rarest} object: BOC cannot test it and still train on it")
    return splitting.between_object(ds, k=k, seed=seed).head(folds)


def describe(ds: GraspDataset) -> dict[str, Any]:
    """Counts for records: images and objects per grip, label noise."""
    objs = ds.object_labels()
    return {"images": int(len(ds)), "objects": int(len(objs)),
            "images_per_grip": {c: int((ds.labels == i).sum()) for i, c in enumerate(ds.classes)},
            "objects_per_grip": {c: int(sum(v == i for v in objs.values())) for i, c in enumerate(ds.classes)},
            "objects_with_two_labels": {str(k): v for k, v in label_noise(ds).items()},
            "majority_share": float(100 * np.bincount(ds.labels).max() / max(1, len(ds)))}
