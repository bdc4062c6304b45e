"""Grasp rectangles as stored data: four corners (x, y) per rectangle in the Cornell order
(the first edge spans the gripper opening), their validation, and the Cornell text files.

The geometry (angles, IoU, the Cornell metric) is in :mod:`visgrasp_lite.grasp.geometry`;
this module is what the loaders need to read and check rectangles.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Sequence

import numpy as np
from shapely.geometry import MultiPoint

from .io import DataError


class RectangleError(DataError):
    """A rectangle that cannot be built (NaN corners, wrong shape, no area)."""


def check_corners(corners: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """The (4, 2) float corners, or :class:`RectangleError` saying why they are not a rectangle."""
    p = np.asarray(corners, dtype=float)
    if p.shape != (4, 2):
        raise RectangleError(f"a rectangle needs 4 corners of (x, y), got shape {p.shape}")
    if not np.isfinite(p).all():
        raise RectangleError(f"rectangle has non-finite corners: {p.tolist()}")
    if MultiPoint([tuple(q) for q in p]).convex_hull.area <= 1e-9:
        raise RectangleError(f"rectangle has no area: {p.tolist()}")
    return p


class RectangleFileError(DataError):
    """A Cornell rectangle file that cannot be parsed; the message names file and line."""


def read_cornell_rectangles(path: str | os.PathLike, warn: bool = True
                            ) -> tuple[np.ndarray, list[tuple[int, str]]]:
    """Read a Cornell ``cpos.txt`` / ``cneg.txt``: four lines of ``x y`` per rectangle.

    Returns the (k, 4, 2) corners and the skipped rectangles as (first line number, reason).
    A rectangle with a NaN corner is skipped with a warning that names file and line; a line
    that is not two numbers, or a corner count that is not a multiple of four, raises
    :class:`RectangleFileError`."""
    path = Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise RectangleFileError(f"{path}: not a text file of 'x y' corner lines") from None
    except OSError as e:
        raise RectangleFileError(f"{path}: cannot read the rectangle file ({e.strerror or e})") from None
    corners, lines = [], []
    for no, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != 2:
            raise RectangleFileError(f"{path}:{no}: expected 'x y', got {line.strip()!r}")
        try:
            corners.append((float(parts[0]), float(parts[1])))
        except ValueError:
            raise RectangleFileError(f"{path}:{no}: corner is not two numbers: {line.strip()!r}") from None
        lines.append(no)
    if len(corners) % 4:
        raise RectangleFileError(f"{path}: {len(corners)} corner lines, not a multiple of 4 (4 per rectangle)")
    good, skipped = [], []
    arr = np.array(corners, float).reshape(-1, 4, 2)
    for k, rect in enumerate(arr):
        first = lines[4 * k]
        try:
            check_corners(rect)
        except RectangleError as e:
            reason = "NaN corner" if np.isnan(rect).any() else str(e)
            skipped.append((first, reason))
            if warn:
                warnings.warn(f"{path}:{first}: skipping rectangle {k + 1} ({reason})", stacklevel=2)
            continue
        good.append(rect)
    return np.array(good, float).reshape(-1, 4, 2), skipped


def write_cornell_rectangles(path: str | os.PathLike, corners: np.ndarray) -> None:
    """Write (k, 4, 2) corners in the Cornell text format."""
    lines = [f"{x:g} {y:g}" for rect in np.asarray(corners).reshape(-1, 4, 2) for x, y in rect]
    Path(path).write_text("\n".join(lines) + ("\n" if lines else ""))
