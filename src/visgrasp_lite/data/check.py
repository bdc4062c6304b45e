"""``visgrasp data check``: what a dataset folder holds, or what is wrong with its layout."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from .base import GraspDataset


def check_dataset(kind: str, path: str | os.PathLike, progress: bool = False) -> dict[str, Any]:
    """Load a real dataset and report counts: objects, views, images, rectangles, NaN
    rectangles skipped, missing views, label coverage.  Raises the loader's error on a bad layout."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = _load(kind, Path(path), progress)
    rep = dict(ds.meta.get("report", {}))
    out: dict[str, Any] = {"kind": kind, "path": str(path), "images": len(ds), "objects": int(len(ds.objects)),
                           "image_shape": list(ds.images.shape[1:]), "classes": list(ds.classes),
                           "images_per_class": ds.class_counts("image"),
                           "labelled_images": int((ds.labels >= 0).sum())}
    if kind in ("coil100", "aloi"):
        views = {int(o): int((ds.object_ids == o).sum()) for o in ds.objects}
        out["views_per_object"] = {"min": min(views.values()), "max": max(views.values())}
        out["missing_views"] = rep.get("missing_views", {})
        out["missing_views_total"] = sum(len(v) for v in out["missing_views"].values())
        out["resized_objects"] = rep.get("resized_objects", {})
        out["image_sizes"] = rep.get("image_sizes", {})
        out["objects_per_class"] = ds.class_counts("object")
        if rep.get("other_files"):
            out["other_files"] = rep["other_files"]
        if rep.get("skipped_unlabelled_objects"):
            out["skipped_unlabelled_objects"] = rep["skipped_unlabelled_objects"]
    else:
        out["rectangles"] = rep.get("rectangles")
        out["negatives"] = rep.get("negatives")
        out["nan_rectangles_skipped"] = rep.get("nan_rectangles_skipped", 0)
        out["nan_rectangles"] = rep.get("nan_rectangles", {})
        out["objects_known"] = bool((ds.object_ids >= 0).all())
        for key in ("dropped_key", "unlabelled", "missing_cneg", "depth_from_pcd", "missing_depth", "not_in_object_table"):
            out[key] = len(rep.get(key, []))
        out["labels_file"] = rep.get("labels")
        out["object_table"] = rep.get("object_table")
    out["warnings"] = [str(w.message) for w in caught]
    return out


def _load(kind: str, path: Path, progress: bool) -> GraspDataset:
    if kind == "coil100":
        from .turntable_sets import load_coil100
        return load_coil100(path, progress=progress, on_missing_label="skip")
    if kind == "aloi":
        from .turntable_sets import load_aloi
        return load_aloi(path, progress=progress, on_missing_label="skip")
    if kind == "cornell":
        from .cornell import load_cornell
        return load_cornell(path, progress=progress, on_missing_label="skip")
    raise ValueError(f"unknown dataset kind {kind!r}; choose coil100, aloi or cornell")


def format_report(rep: dict[str, Any]) -> str:
    """The report as indented text lines."""
    lines = []
    for k, v in rep.items():
        if k == "warnings":
            continue
        if isinstance(v, dict) and len(v) > 12:
            v = dict(list(v.items())[:12]) | {"...": f"{len(v) - 12} more"}
        lines.append(f"  {k}: {v}")
    for w in rep.get("warnings", []):
        lines.append(f"  warning: {w}")
    return "\n".join(lines)
