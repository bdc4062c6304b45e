"""Loaders for the real turntable datasets: COIL-100 and ALOI.

Both return :class:`~visgrasp_lite.data.base.GraspDataset`, like the synthetic generator.
Grip labels are per object: COIL-100's ship with the package (``resources/coil100_grasp.csv``,
made for this project by looking at the objects, since the thesis did not publish its labels);
ALOI's grip labels are private to the thesis, so the user passes a CSV of the same format.
"""

from __future__ import annotations

import csv
import os
import re
import warnings
from collections import Counter, defaultdict
from importlib import resources
from pathlib import Path
from typing import Iterable

import cv2
import numpy as np
from tqdm.auto import tqdm

from .base import GraspDataset
from .io import DataError, LayoutError, read_rgb, read_text
from .labels import GRIPS4

COIL_PATTERN = re.compile(r"^obj(\d+)__(\d+)\.png$", re.IGNORECASE)
ALOI_PATTERN = re.compile(r"^(\d+)_r(\d+)\.png$", re.IGNORECASE)
ALOI_VARIANTS = ("png", "png2", "png4", "png8", "grey", "grey2", "grey4", "grey8")
FULL_ANGLES = tuple(range(0, 360, 5))


def read_grip_csv(path: str | os.PathLike | None = None) -> dict[int, str]:
    """Object -> grip from a CSV with columns ``object,grasp`` (default: the shipped COIL-100 labels)."""
    if path is None:
        ref = resources.files("visgrasp_lite.data").joinpath("resources/coil100_grasp.csv")
        text, where = ref.read_text(), "visgrasp_lite/data/resources/coil100_grasp.csv"
    else:
        where = str(path)
        text = read_text(path, "grip labels as CSV 'object,grasp'")
    rows = list(csv.DictReader(text.splitlines()))
    if not rows or not {"object", "grasp"} <= set(rows[0]):
        raise DataError(f"{where}: grip label CSV needs the columns 'object,grasp'")
    out: dict[int, str] = {}
    for no, row in enumerate(rows, start=2):
        if row.get("grasp") is None or row.get("object") is None:
            raise DataError(f"{where}:{no}: a row without both 'object' and 'grasp'")
        grip = row["grasp"].strip()
        if grip not in GRIPS4:
            raise DataError(f"{where}:{no}: unknown grip {grip!r}; expected one of {', '.join(GRIPS4)}")
        try:
            out[int(row["object"])] = grip
        except ValueError:
            raise DataError(f"{where}:{no}: object id {row['object']!r} is not an integer") from None
    return out


def _assemble(name: str, root: Path, files: list[tuple[Path, int, int]], size: int | None,
              grips: dict[int, str] | None, on_missing_label: str, progress: bool,
              report: dict, view_step: int = 1) -> GraspDataset:
    """Read (path, object, angle) files into a dataset; resize to ``size`` if given; with
    ``view_step`` > 1 only the views at multiples of ``5 * view_step`` degrees are read."""
    if on_missing_label not in ("error", "skip"):
        raise ValueError("on_missing_label must be 'error' or 'skip'")
    if int(view_step) < 1:
        raise ValueError(f"view_step must be 1 or more, got {view_step}")
    files = sorted(files, key=lambda f: (f[1], f[2]))
    if view_step > 1:  # left out before decoding: reading the files is most of a load's time
        files = [f for f in files if f[2] % (5 * int(view_step)) == 0]
        report["view_step"] = int(view_step)
    if grips is not None:
        unlabelled = sorted({o for _, o, _ in files if o not in grips})
        if unlabelled and on_missing_label == "error":
            raise DataError(f"{root}: no grip label for object(s) {unlabelled[:20]}"
                            f"{' ...' if len(unlabelled) > 20 else ''}; pass on_missing_label='skip' to leave them out")
        report["skipped_unlabelled_objects"] = unlabelled
        report["skipped_unlabelled_images"] = sum(1 for _, o, _ in files if o not in grips)
        files = [f for f in files if f[1] in grips]
    if not files:
        raise DataError(f"{root}: no images left to load")
    images, shapes_seen, resized, modes = [], Counter(), defaultdict(int), {}
    for path, obj, _ in tqdm(files, desc=f"reading {name}", disable=not progress, leave=False):
        img = read_rgb(path, modes)
        shapes_seen[img.shape[:2]] += 1
        if size is not None and img.shape[:2] != (size, size):
            resized[obj] += 1
            interp = cv2.INTER_CUBIC if img.shape[0] < size else cv2.INTER_AREA
            img = cv2.resize(img, (size, size), interpolation=interp)
        images.append(img)
    if size is None and len(shapes_seen) > 1:
        raise DataError(f"{root}: images of several sizes {dict(shapes_seen)}; pass size= to resize them")
    report["image_sizes"] = {f"{h}x{w}": n for (h, w), n in shapes_seen.items()}
    report["resized_objects"] = {int(o): n for o, n in sorted(resized.items())}
    report["image_modes"] = modes  # grey / rgb / rgba files, all read as RGB
    if len(modes) > 1:
        warnings.warn(f"{root}: images stored in several modes {modes}: all read as 8-bit RGB", stacklevel=3)
    labels = np.array([GRIPS4.index(grips[o]) if grips is not None else -1 for _, o, _ in files], int)
    return GraspDataset(
        name=name, images=np.stack(images), labels=labels, classes=GRIPS4,
        object_ids=np.array([o for _, o, _ in files], int),
        view_angles=np.array([a for _, _, a in files], float),
        image_ids=np.array([p.name for p, _, _ in files], dtype=object), meta={"root": str(root), "report": report})


def _missing_views(files: Iterable[tuple[Path, int, int]]) -> dict[int, list[int]]:
    per_obj: dict[int, set[int]] = defaultdict(set)
    for _, o, a in files:
        per_obj[o].add(a)
    return {o: sorted(set(FULL_ANGLES) - got) for o, got in sorted(per_obj.items()) if set(FULL_ANGLES) - got}


def scan_coil100(root: str | os.PathLike) -> tuple[list[tuple[Path, int, int]], dict]:
    """Find COIL-100 files ``obj{N}__{angle}.png`` in ``root``; :class:`LayoutError` if none."""
    root = Path(root)
    if not root.is_dir():
        raise LayoutError(f"{root}: not a folder (COIL-100 expects a folder of obj{{N}}__{{angle}}.png files)")
    files, other = [], []
    for p in sorted(root.iterdir()):
        m = COIL_PATTERN.match(p.name)
        if m:
            files.append((p, int(m.group(1)), int(m.group(2))))
        elif p.is_file() and not p.name.startswith("."):
            other.append(p.name)
    if not files:
        sub = [p.name for p in root.iterdir() if p.is_dir()][:5]
        raise LayoutError(f"{root}: no COIL-100 images found; expected files named obj{{N}}__{{angle}}.png "
                          f"(e.g. obj1__0.png) directly in this folder" + (f"; it has sub-folders {sub}" if sub else ""))
    bad_angles = [p.name for p, _, a in files if a not in FULL_ANGLES]
    if bad_angles:
        raise DataError(f"{root}: view angles not on the 5-degree grid 0..355: {bad_angles[:5]}")
    report = {"layout": "coil100", "objects": len({o for _, o, _ in files}), "images": len(files),
              "missing_views": _missing_views(files), "other_files": other}
    return files, report


def load_coil100(root: str | os.PathLike, size: int = 128, labels: str | os.PathLike | None = None,
                 on_missing_label: str = "error", progress: bool = True, view_step: int = 1) -> GraspDataset:
    """COIL-100 from ``root`` with grip labels (default: the shipped CSV); ``view_step``: read
    only every n-th 5-degree view.

    Missing views are tolerated and reported in ``meta['report']['missing_views']``; images of
    another size (a downsized copy) are resized to ``size`` and listed in ``resized_objects``."""
    root = Path(root)
    files, report = scan_coil100(root)
    return _assemble("coil100", root, files, size, read_grip_csv(labels), on_missing_label, progress, report,
                     view_step)


def _aloi_root(root: Path) -> tuple[Path, str]:
    """The folder holding ALOI's numbered object folders, and the variant name."""
    if not root.is_dir():
        raise LayoutError(f"{root}: not a folder (ALOI expects {{obj}}/{{obj}}_r{{angle}}.png)")
    def numbered(p: Path) -> list[Path]:
        return [d for d in p.iterdir() if d.is_dir() and d.name.isdigit()]
    if numbered(root):
        return root, root.name
    for v in ALOI_VARIANTS:
        if (root / v).is_dir() and numbered(root / v):
            return root / v, v
    raise LayoutError(f"{root}: no ALOI object folders found; expected numbered folders {{obj}}/ holding "
                      f"{{obj}}_r{{angle}}.png (e.g. 1/1_r0.png), directly or under one of {', '.join(ALOI_VARIANTS)}")


def scan_aloi(root: str | os.PathLike) -> tuple[list[tuple[Path, int, int]], dict]:
    """Find ALOI view files; :class:`LayoutError` when the layout is wrong."""
    base, variant = _aloi_root(Path(root))
    files, misplaced = [], []
    for d in sorted((d for d in base.iterdir() if d.is_dir() and d.name.isdigit()), key=lambda d: int(d.name)):
        for p in sorted(d.iterdir()):
            m = ALOI_PATTERN.match(p.name)
            if m and int(m.group(1)) == int(d.name):
                files.append((p, int(d.name), int(m.group(2))))
            elif p.suffix.lower() == ".png":
                misplaced.append(str(p.relative_to(base)))
    if misplaced:
        raise LayoutError(f"{base}: files that do not follow {{obj}}/{{obj}}_r{{angle}}.png: {misplaced[:5]}")
    if not files:
        raise LayoutError(f"{base}: object folders hold no {{obj}}_r{{angle}}.png files")
    report = {"layout": f"aloi ({variant})", "objects": len({o for _, o, _ in files}), "images": len(files),
              "missing_views": _missing_views(files)}
    return files, report


def load_aloi(root: str | os.PathLike, labels: str | os.PathLike | None = None, size: int | None = None,
              on_missing_label: str = "error", progress: bool = True, view_step: int = 1) -> GraspDataset:
    """ALOI (full, reduced or grey variants) from ``root``.  ``labels`` is a CSV ``object,grasp``
    (the thesis's ALOI grip labels are private); without it images are unlabelled (-1);
    ``view_step``: read only every n-th 5-degree view."""
    files, report = scan_aloi(root)
    grips = read_grip_csv(labels) if labels is not None else None
    if grips is None:
        report["note"] = "no grip labels given: usable for object recognition only"
    return _assemble("aloi", Path(root), files, size, grips, on_missing_label, progress, report, view_step)


def dark_background_masks(images: np.ndarray, threshold: int = 40, name: str = "images") -> np.ndarray:
    """Object masks of turntable photographs on a dark background (COIL-100, ALOI): pixels whose
    brightest channel is over ``threshold`` (the backgrounds' is about 25 to 30), opened to drop
    sensor specks, closed and hole-filled so that dark print on a label stays inside, and the
    largest blob kept.  (N, H, W) bool; :class:`DataError` naming the images where none is found."""
    images = np.asarray(images)
    if images.ndim != 4 or images.shape[-1] != 3:
        raise DataError(f"{name}: expected (N, H, W, 3) RGB images, got shape {images.shape}")
    out = np.zeros(images.shape[:3], bool)
    empty = []
    k3, k5 = np.ones((3, 3), np.uint8), np.ones((5, 5), np.uint8)
    for i, img in enumerate(images):
        m = (img.max(axis=2) > threshold).astype(np.uint8)
        m = cv2.morphologyEx(cv2.morphologyEx(m, cv2.MORPH_OPEN, k3), cv2.MORPH_CLOSE, k5)
        n, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        if n < 2:
            empty.append(i)
            continue
        blob = (lab == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))).astype(np.uint8)
        h, w = blob.shape  # fill holes: what a flood from the border cannot reach is inside
        flood = np.pad(blob, 1) * 255
        cv2.floodFill(flood, None, (0, 0), 255)
        out[i] = (blob > 0) | (flood[1:-1, 1:-1] == 0)
    if empty:
        raise DataError(f"{name}: no object brighter than the background ({threshold}) in image(s) {empty[:10]}"
                        f"{' ...' if len(empty) > 10 else ''}")
    return out
