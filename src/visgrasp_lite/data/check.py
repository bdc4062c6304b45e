"""``visgrasp data check``: what a dataset folder holds, or what is wrong with its layout."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..paths import IMAGE_SUFFIXES, is_cornell_depth_name
from .base import GraspDataset
from .io import DataError


def check_dataset(kind: str, path: str | os.PathLike, progress: bool = False) -> dict[str, Any]:
    """Load a real dataset and report counts: objects, views, images, rectangles, NaN
    rectangles skipped, missing views, label coverage.  Raises the loader's error on a bad layout."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            ds = _load(kind, Path(path), progress)
        except DataError:  # the loader stops at the first bad file: name every unreadable one at once
            bad = unreadable_files(Path(path))
            if len(bad) <= 1:
                raise
            raise DataError(f"{path}: {len(bad)} unreadable files (the loader stopped at the first):\n  "
                            + "\n  ".join(bad)) from None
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
        for key in ("dropped_key", "unlabelled", "missing_cneg", "depth_from_pcd", "missing_depth", "not_in_object_table",
                    "no_positive_rectangles", "all_zero_depth", "labels_without_image"):
            out[key] = len(rep.get(key, []))
        for key in ("rectangles_outside", "rectangles_partly_outside", "nonfinite_depth"):
            out[key] = int(sum(rep.get(key, {}).values()))
        out["labels_file"] = rep.get("labels")
        out["object_table"] = rep.get("object_table")
    out["problems"] = problems(kind, Path(path), rep)
    out["problem_count"] = len(out["problems"])
    out["warnings"] = [str(w.message) for w in caught]
    return out


def problems(kind: str, root: Path, rep: dict[str, Any]) -> list[dict[str, str]]:
    """Each bad input a loader met (and what it did with it), as ``{"file", "problem"}``: what
    ``visgrasp data check`` lists and ``--strict`` fails on."""
    out: list[dict[str, str]] = []

    def add(file: str | Path, problem: str) -> None:
        out.append({"file": str(file), "problem": problem})

    if kind == "cornell":
        for f, lines in rep.get("nan_rectangles", {}).items():
            add(f, f"rectangle(s) with a NaN corner at line(s) {lines}: skipped")
        for f, n in rep.get("rectangles_outside", {}).items():
            add(f, f"{n} rectangle(s) wholly outside the image: dropped")
        for sid in rep.get("no_positive_rectangles", []):
            add(f"{sid}cpos.txt", "no positive grasp rectangle: image left out")
        for f, n in rep.get("nonfinite_depth", {}).items():
            add(f, f"{n} non-finite depth value(s): read as 0 (no reading)")
        for sid in rep.get("all_zero_depth", []):
            add(f"{sid}d.tiff", "depth is all zero (no reading): the crop is centred on the image")
        for sid in rep.get("missing_depth", []):
            add(f"{sid}r.png", "no depth (pcdXXXXd.tiff or pcdXXXX.txt): read as 0")
        gone = rep.get("labels_without_image", [])
        if gone:
            add(rep.get("labels") or "labels", f"grasp-type labels for {len(gone)} image(s) not in the folder "
                                               f"(a subset of the dataset?): {', '.join(g + 'r.png' for g in gone[:5])}"
                                               + (" ..." if len(gone) > 5 else ""))
        for sid in rep.get("unlabelled", []):
            add(f"{sid}r.png", "no grasp-type label: image left out")
        for sid in rep.get("not_in_object_table", []):
            add(f"{sid}r.png", f"not in the object table {rep.get('object_table')}: object id -1")
    else:
        for obj, size in rep.get("resized_objects", {}).items():
            add(f"object {obj}", f"{size} image(s) of another size than the rest: resized")
        modes = rep.get("image_modes", {})
        if len(modes) > 1:
            add(root, f"images stored in several modes {modes}: all read as 8-bit RGB")
        for obj in rep.get("skipped_unlabelled_objects", []):
            add(f"object {obj}", "no grip label: left out")
        for f in rep.get("other_files", [])[:50] if isinstance(rep.get("other_files"), list) else []:
            add(f, "not an image of this layout: ignored")
    return out


def unreadable_files(root: Path) -> list[str]:
    """Every image or depth file under ``root`` that cannot be read, each as the reader's one-line
    error (a depth TIFF is read as depth when its name is Cornell's ``*d.tiff``)."""
    from .io import read_depth_tiff, read_rgb

    out = []
    for p in sorted(q for q in root.rglob("*") if q.is_file() and q.suffix.lower() in IMAGE_SUFFIXES):
        try:
            (read_depth_tiff if is_cornell_depth_name(p) else read_rgb)(p)
        except DataError as e:
            out.append(str(e))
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
        if k in ("warnings", "problems"):
            continue
        if isinstance(v, dict) and len(v) > 12:
            v = dict(list(v.items())[:12]) | {"...": f"{len(v) - 12} more"}
        lines.append(f"  {k}: {v}")
    probs = rep.get("problems", [])
    if probs:
        lines.append(f"  {len(probs)} problem(s):")
        lines += [f"    {p['file']}: {p['problem']}" for p in probs]
    return "\n".join(lines)
