"""Reading image files with errors that name the file and say what is wrong."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np


class DataError(ValueError):
    """Bad input data: the message names the file or folder and what is wrong with it."""


class LayoutError(DataError):
    """A folder that is not in the layout a loader expects; the message says which layout."""


def read_rgb(path: str | os.PathLike) -> np.ndarray:
    """An 8-bit RGB image (H, W, 3); :class:`DataError` for a missing, corrupt or truncated file."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: image file not found")
    data = np.fromfile(path, dtype=np.uint8)
    if data.size == 0:
        raise DataError(f"{path}: image file is empty")
    img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise DataError(f"{path}: not a readable image (corrupt or truncated file)")
    if path.suffix.lower() == ".png" and not _png_complete(data):
        raise DataError(f"{path}: truncated PNG (no IEND chunk at the end of the file)")
    if img.dtype != np.uint8:
        img = cv2.normalize(img, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    if img.ndim == 2:
        return cv2.cvtColor(img, cv2.COLOR_GRAY2RGB)
    if img.shape[2] == 4:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2RGB)
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def _png_complete(data: np.ndarray) -> bool:
    return data.size >= 12 and bytes(data[-12:-4]) == b"\x00\x00\x00\x00IEND"


def read_depth_tiff(path: str | os.PathLike) -> np.ndarray:
    """A float32 depth image in metres from a TIFF; :class:`DataError` if unreadable."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: depth file not found")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise DataError(f"{path}: not a readable TIFF depth image (corrupt or truncated file)")
    if img.ndim != 2:
        raise DataError(f"{path}: depth image should have one channel, has shape {img.shape}")
    return np.nan_to_num(img.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
