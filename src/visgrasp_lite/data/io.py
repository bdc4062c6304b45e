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


def image_mode(img: np.ndarray) -> str:
    """How an image was stored: ``grey``, ``rgb`` or ``rgba``, with ``16-bit`` for 16-bit files."""
    chans = 1 if img.ndim == 2 else img.shape[2]
    mode = {1: "grey", 3: "rgb", 4: "rgba"}.get(chans, f"{chans} channels")
    return mode + (" 16-bit" if img.dtype == np.uint16 else "")


def read_rgb(path: str | os.PathLike, modes: dict[str, int] | None = None) -> np.ndarray:
    """An 8-bit RGB image (H, W, 3) from a grey, RGB or RGBA file of 8 or 16 bits, turned as its
    EXIF orientation says (a phone's portrait JPEG stands upright);
    :class:`DataError` for a missing, corrupt or truncated file.  ``modes`` counts how the
    images read were stored (:func:`image_mode`), so a loader can report mixed channels."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: image file not found")
    data = np.fromfile(path, dtype=np.uint8)
    if data.size == 0:
        raise DataError(f"{path}: image file is empty")
    try:
        img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    except cv2.error:
        img = None
    if img is None:
        raise DataError(f"{path}: not a readable image (corrupt or truncated file)")
    if modes is not None:
        key = image_mode(img)
        modes[key] = modes.get(key, 0) + 1
    if (img.ndim == 2 or img.shape[2] in (1, 3, 4)) and not _is_tiff(data):
        # decoded again, as OpenCV turns a file by its EXIF orientation (IMREAD_UNCHANGED leaves PNGs and
        # JPEGs as stored, and turns TIFFs): its bit depth kept, an alpha channel dropped (as it is below)
        grey = img.ndim == 2 or img.shape[2] == 1
        turned = cv2.imdecode(data, cv2.IMREAD_ANYDEPTH | (cv2.IMREAD_GRAYSCALE if grey else cv2.IMREAD_COLOR))
        if turned is not None:
            img = turned
    if img.dtype == np.uint16:
        img = (img.astype(np.uint32) * 255 // 65535).astype(np.uint8)  # 16-bit: the same brightness in 8 bits
    elif img.dtype != np.uint8:
        img = cv2.normalize(img, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    if img.ndim == 3 and img.shape[2] == 1:
        img = img[:, :, 0]
    if img.ndim == 2:
        return cv2.cvtColor(img, cv2.COLOR_GRAY2RGB)
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        raise DataError(f"{path}: an image of shape {img.shape} is neither grey, RGB nor RGBA")
    if img.shape[2] == 4:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2RGB)
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def read_text(path: str | os.PathLike, what: str) -> str:
    """A text file's contents; :class:`DataError` naming the file if it is missing, unreadable
    or not text (``what`` says what the file should hold)."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8-sig")  # UTF-8, with or without the byte-order mark spreadsheets write
    except UnicodeDecodeError:
        raise DataError(f"{path}: not a text file ({what})") from None
    except OSError as e:
        raise DataError(f"{path}: cannot read {what} ({e.strerror or e})") from None


def _is_tiff(data: np.ndarray) -> bool:
    """Whether a file's bytes start as a TIFF's (little- or big-endian, classic or BigTIFF)."""
    return bytes(data[:4]) in (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")


def read_depth_tiff(path: str | os.PathLike) -> np.ndarray:
    """A float32 depth image in metres from a TIFF (non-finite values read as 0, no reading): a
    float TIFF is read as metres (Cornell's), an integer one as millimetres (as Kinect, RealSense
    and OpenNI cameras write 16-bit depth); :class:`DataError` if unreadable."""
    return read_depth_tiff_checked(path)[0]


def read_depth_tiff_checked(path: str | os.PathLike) -> tuple[np.ndarray, int]:
    """:func:`read_depth_tiff` and the number of non-finite values it set to 0."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: depth file not found")
    try:
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    except cv2.error:
        img = None
    if img is None:
        raise DataError(f"{path}: not a readable TIFF depth image (corrupt or truncated file)")
    if img.ndim != 2:
        raise DataError(f"{path}: depth image should have one channel, has shape {img.shape}")
    d = img.astype(np.float32)
    if np.issubdtype(img.dtype, np.integer):
        d /= 1000.0  # millimetres
    bad = int((~np.isfinite(d)).sum())
    return np.nan_to_num(d, nan=0.0, posinf=0.0, neginf=0.0), bad
