"""Loader for the Cornell grasp detection dataset.

Layout: ``pcdXXXXr.png`` images with ``pcdXXXXcpos.txt`` / ``pcdXXXXcneg.txt`` rectangles,
directly in the root or in its numbered sub-folders (``01/`` ... ``10/``), as released.  Depth
is read from ``pcdXXXXd.tiff`` (float32 metres) or, when only the original point cloud
``pcdXXXX.txt`` is there, computed from it.  Optional beside the images: DeGol et al.'s
grasp-type labels (``degol_grasp_types.json``) and an object-id table (CSV ``sample,object``)
for object-wise splits.
"""

from __future__ import annotations

import csv
import json
import os
import re
import warnings
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from .rectangles import read_cornell_rectangles
from .base import GraspDataset
from .io import DataError, LayoutError, read_depth_tiff_checked, read_rgb, read_text
from .labels import GRIPS3, GRIPS_DEGOL, degol_to_grip3, normalize_degol

SAMPLE_PATTERN = re.compile(r"^pcd(\d{4})r\.png$")
DEGOL_FILE = "degol_grasp_types.json"
CORNELL_SHAPE = (480, 640)


def depth_from_pcd(path: str | os.PathLike, shape: tuple[int, int] = CORNELL_SHAPE) -> np.ndarray:
    """Depth in metres from a Cornell point cloud ``pcdXXXX.txt``.

    Each data line is ``x y z rgb index`` in millimetres, ``index`` = row * width + column; the
    depth of a pixel is the point's distance from the camera (as in the GG-CNN tooling).
    Pixels without a point are 0."""
    path = Path(path)
    img = np.zeros(shape, np.float32)
    rows = []
    with open(path) as fh:
        for no, line in enumerate(fh, start=1):
            parts = line.split()
            if len(parts) != 5 or not _is_float(parts[0]):
                continue  # header lines (VERSION, FIELDS, ...)
            try:
                rows.append((float(parts[0]), float(parts[1]), float(parts[2]), int(parts[4])))
            except ValueError:
                raise DataError(f"{path}:{no}: point line is not 'x y z rgb index': {line.strip()!r}") from None
    if not rows:
        raise DataError(f"{path}: no point lines ('x y z rgb index') found")
    a = np.array(rows, float)
    idx = a[:, 3].astype(int)
    if (idx < 0).any() or (idx >= shape[0] * shape[1]).any():
        raise DataError(f"{path}: point index outside a {shape[1]}x{shape[0]} image")
    img.reshape(-1)[idx] = np.sqrt((a[:, :3] ** 2).sum(1)) / 1000.0
    return img


def _is_float(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def scan_cornell(root: str | os.PathLike) -> list[tuple[str, Path]]:
    """(sample id, folder) of every ``pcdXXXXr.png`` in ``root`` or its sub-folders."""
    root = Path(root)
    if not root.is_dir():
        raise LayoutError(f"{root}: not a folder (Cornell expects pcdXXXXr.png with pcdXXXXcpos.txt)")
    found = []
    for folder in [root] + sorted(d for d in root.iterdir() if d.is_dir()):
        for p in sorted(folder.glob("pcd*r.png")):
            m = SAMPLE_PATTERN.match(p.name)
            if m:
                found.append((f"pcd{m.group(1)}", folder))
    if not found:
        raise LayoutError(f"{root}: no Cornell samples found; expected pcdXXXXr.png files (with pcdXXXXcpos.txt) "
                          f"in this folder or its numbered sub-folders (01/ ... 10/)")
    dup = {s for s, _ in found if [t for t, _ in found].count(s) > 1}
    if dup:
        raise DataError(f"{root}: samples found twice: {sorted(dup)[:5]}")
    return found


def read_object_table(path: str | os.PathLike) -> dict[str, int]:
    """Sample -> object id from a CSV with columns ``sample,object``."""
    path = Path(path)
    rows = list(csv.DictReader(read_text(path, "a CSV object table 'sample,object'").splitlines()))
    if not rows or not {"sample", "object"} <= set(rows[0]):
        raise DataError(f"{path}: object table needs the columns 'sample,object'")
    out = {}
    for no, row in enumerate(rows, start=2):
        sample, obj = row.get("sample"), row.get("object")
        if sample is None or obj is None:
            raise DataError(f"{path}:{no}: a row without both 'sample' and 'object'")
        try:
            out[sample.strip()] = int(obj)
        except ValueError:
            raise DataError(f"{path}:{no}: object id {obj!r} is not an integer") from None
    return out


def read_degol_labels(path: str | os.PathLike) -> dict[str, str]:
    """Sample -> DeGol grasp type (``power``, ``3 jaw chuck``, ``pinch``, ``tool``, ``key``)."""
    path = Path(path)
    try:
        data = json.loads(read_text(path, "DeGol grasp-type labels as JSON"))
    except json.JSONDecodeError as e:
        raise DataError(f"{path}: not valid JSON ({e})") from None
    if not isinstance(data, dict):
        raise DataError(f"{path}: expected {{'pcdXXXXr.png': {{'grip': ...}}}}, got a JSON {type(data).__name__}")
    out = {}
    for key, val in data.items():
        m = re.match(r"^(pcd\d{4})", key)
        if not m or not isinstance(val, dict) or "grip" not in val:
            raise DataError(f"{path}: entry {key!r} is not {{'pcdXXXXr.png': {{'grip': ...}}}}")
        try:
            normalize_degol(str(val["grip"]))
        except ValueError as e:
            raise DataError(f"{path}: entry {key!r}: {e}") from None
        out[m.group(1)] = str(val["grip"])
    return out


def _find_beside(root: Path, name_glob: str) -> Path | None:
    for folder in (root, root.parent):
        hits = sorted(folder.glob(name_glob))
        if hits:
            return hits[0]
    return None


def split_outside(rects: np.ndarray, shape: tuple[int, int]) -> tuple[np.ndarray, int, int]:
    """The rectangles (k, 4, 2) that reach into an image of ``shape`` (rows, cols); the number
    lying wholly outside it (dropped: no pixel of theirs is in the image) and the number
    crossing its border (kept as they are: the metric and the maps take them)."""
    h, w = shape
    r = np.asarray(rects, float).reshape(-1, 4, 2)
    if not len(r):
        return r, 0, 0
    lo, hi = r.min(1), r.max(1)
    out = (hi[:, 0] < 0) | (lo[:, 0] > w - 1) | (hi[:, 1] < 0) | (lo[:, 1] > h - 1)
    inside = (lo[:, 0] >= 0) & (hi[:, 0] <= w - 1) & (lo[:, 1] >= 0) & (hi[:, 1] <= h - 1)
    return r[~out], int(out.sum()), int((~out & ~inside).sum())


def load_cornell(root: str | os.PathLike, scheme: str = "grip3", labels: str | os.PathLike | None = None,
                 objects: str | os.PathLike | None = None, with_depth: bool = True,
                 on_missing_label: str = "error", progress: bool = True) -> GraspDataset:
    """The Cornell grasp dataset at ``root``.

    ``scheme``: ``grip3`` maps DeGol's labels to the thesis's pinch / power / tripod (tool ->
    power, three-jaw chuck -> tripod, key dropped); ``degol5`` keeps DeGol's five.  ``labels``
    and ``objects`` default to ``degol_grasp_types.json`` and ``objects_*.csv`` in or beside
    the root; without labels the images are unlabelled (-1), without an object table the
    object ids are -1 (image-wise splits only).  A rectangle with a NaN corner is skipped with
    a warning and counted in ``meta['report']['nan_rectangles']``."""
    if scheme not in ("grip3", "degol5"):
        raise ValueError("scheme must be 'grip3' or 'degol5'")
    if on_missing_label not in ("error", "skip"):
        raise ValueError("on_missing_label must be 'error' or 'skip'")
    root = Path(root)
    samples = scan_cornell(root)
    label_path = Path(labels) if labels else _find_beside(root, DEGOL_FILE)
    object_path = Path(objects) if objects else _find_beside(root, "objects_*.csv")
    degol = read_degol_labels(label_path) if label_path else None
    table = read_object_table(object_path) if object_path else None
    classes = GRIPS3 if scheme == "grip3" else GRIPS_DEGOL
    report: dict = {"layout": "cornell", "samples": len(samples), "labels": str(label_path) if label_path else None,
                    "object_table": str(object_path) if object_path else None, "nan_rectangles": {},
                    "dropped_key": [], "unlabelled": [], "missing_cneg": [], "depth_from_pcd": [],
                    "missing_depth": [], "not_in_object_table": [], "no_positive_rectangles": [],
                    "rectangles_outside": {}, "rectangles_partly_outside": {}, "nonfinite_depth": {},
                    "all_zero_depth": [], "labels_without_image": []}
    if degol is not None:
        present = {sid for sid, _ in samples}
        report["labels_without_image"] = sorted(set(degol) - present)
        if report["labels_without_image"]:
            warnings.warn(f"{label_path}: labels for {len(report['labels_without_image'])} image(s) that are not in "
                          f"{root}: {report['labels_without_image'][:5]}", stacklevel=2)
    images, depths, pos, neg, labs, oids, ids = [], [], [], [], [], [], []
    for sid, folder in tqdm(samples, desc="reading cornell", disable=not progress, leave=False):
        label = -1
        if degol is not None:
            raw = degol.get(sid)
            if raw is None:
                if on_missing_label == "error":
                    raise DataError(f"{label_path}: no grasp-type label for {sid}r.png "
                                    f"(pass on_missing_label='skip' to leave such images out)")
                report["unlabelled"].append(sid)
                continue
            if scheme == "grip3":
                g = degol_to_grip3(raw)
                if g is None:
                    report["dropped_key"].append(sid)
                    continue
                label = GRIPS3.index(g)
            else:
                label = GRIPS_DEGOL.index(normalize_degol(raw))
        img = read_rgb(folder / f"{sid}r.png")
        cpos = folder / f"{sid}cpos.txt"
        if not cpos.is_file():
            raise DataError(f"{folder}: {sid}r.png has no rectangle file {cpos.name}")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            rects, skipped = read_cornell_rectangles(cpos)
        for w in caught:
            warnings.warn(str(w.message), stacklevel=2)
        if skipped:
            report["nan_rectangles"][f"{sid}cpos.txt"] = [line for line, _ in skipped]
        rects, outside, partly = split_outside(rects, img.shape[:2])
        if outside:
            report["rectangles_outside"][f"{sid}cpos.txt"] = outside
            warnings.warn(f"{cpos}: dropping {outside} rectangle(s) lying wholly outside the "
                          f"{img.shape[1]} x {img.shape[0]} image", stacklevel=2)
        if partly:
            report["rectangles_partly_outside"][f"{sid}cpos.txt"] = partly  # kept as they are
        if len(rects) == 0:
            report["no_positive_rectangles"].append(sid)
            warnings.warn(f"{cpos}: no positive grasp rectangle left: image {sid}r.png left out", stacklevel=2)
            continue
        cneg = folder / f"{sid}cneg.txt"
        if cneg.is_file():
            nrects, nskipped = read_cornell_rectangles(cneg)
            if nskipped:
                report["nan_rectangles"][f"{sid}cneg.txt"] = [line for line, _ in nskipped]
        else:
            nrects = np.zeros((0, 4, 2))
            report["missing_cneg"].append(sid)
        if with_depth:
            tiff, cloud = folder / f"{sid}d.tiff", folder / f"{sid}.txt"
            if tiff.is_file():
                d, bad = read_depth_tiff_checked(tiff)
                if bad:
                    report["nonfinite_depth"][tiff.name] = bad
                    warnings.warn(f"{tiff}: {bad} non-finite depth value(s) read as 0 (no reading)", stacklevel=2)
            elif cloud.is_file():
                d = depth_from_pcd(cloud, img.shape[:2])
                report["depth_from_pcd"].append(sid)
            else:
                d = np.zeros(img.shape[:2], np.float32)
                report["missing_depth"].append(sid)
            if d.shape != img.shape[:2]:
                raise DataError(f"{folder}: depth of {sid} is {d.shape}, image is {img.shape[:2]}")
            if sid not in report["missing_depth"] and not (d > 0).any():
                report["all_zero_depth"].append(sid)
                warnings.warn(f"{folder / (sid + 'd.tiff')}: depth has no reading (all zero): the crop of {sid} is "
                              f"centred on the image", stacklevel=2)
            depths.append(d)
        oid = -1
        if table is not None:
            if sid in table:
                oid = table[sid]
            else:
                report["not_in_object_table"].append(sid)
        images.append(img); pos.append(rects.astype(np.float32)); neg.append(nrects.astype(np.float32))
        labs.append(label); oids.append(oid); ids.append(sid)
    if not images:
        raise DataError(f"{root}: no Cornell samples left after labelling")
    shapes_ = {im.shape for im in images}
    if len(shapes_) > 1:
        raise DataError(f"{root}: Cornell images of several sizes {sorted(shapes_)}")
    report["rectangles"] = int(sum(len(r) for r in pos))
    report["negatives"] = int(sum(len(r) for r in neg))
    report["nan_rectangles_skipped"] = int(sum(len(v) for v in report["nan_rectangles"].values()))
    return GraspDataset(
        name="cornell", images=np.stack(images), labels=np.array(labs, int), classes=classes,
        object_ids=np.array(oids, int), view_angles=np.full(len(images), np.nan),
        image_ids=np.array(ids, dtype=object), depth=np.stack(depths) if with_depth else None,
        rectangles=pos, negatives=neg, meta={"root": str(root), "report": report})
