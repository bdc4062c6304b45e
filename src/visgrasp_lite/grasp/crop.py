"""What the grasp network sees: a square crop around the object, found from depth alone (never
from the ground-truth rectangles, so a test image's crop does not leak its answer), with the
exact inverse of its transform; and 4.4.2's augmentation, applied with one matrix to an image
and its rectangles."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

THESIS_CROP_PX = 350  # the thesis crops 350 x 350 of Cornell's 640 x 480 around the object (4.4.2)
CROP_FRACTION = THESIS_CROP_PX / 640


def row_nanmedian(values: np.ndarray) -> np.ndarray:
    """Each row's median over its non-NaN values, as a column (R, 1) of ``values``' dtype (NaN for
    a row with none): ``np.nanmedian(values, axis=1, keepdims=True)``, bit for bit, without its
    per-row Python loop (about 15 times faster on a 640 x 480 depth image)."""
    v = np.asarray(values)
    if v.ndim != 2:
        raise ValueError(f"row_nanmedian takes a 2-D array, got shape {v.shape}")
    s = np.sort(v, axis=1)  # NaN sort last
    n = (~np.isnan(v)).sum(1)
    rows = np.arange(v.shape[0])
    hi = s[rows, np.minimum(n // 2, v.shape[1] - 1)]
    lo = s[rows, np.maximum((n - 1) // 2, 0)]
    med = np.where(n % 2 == 1, hi, (lo + hi) / 2).astype(v.dtype, copy=False)  # even: the mean of the middle two
    med[n == 0] = np.nan
    return med[:, None]


def object_centre(depth: np.ndarray | None, shape: tuple[int, int]) -> tuple[float, float]:
    """The object's centre from depth alone: pixels at least 1 cm nearer than their row's median
    (the table) are the object.  Falls back to the image centre without depth or object."""
    h, w = shape
    if depth is None or not (depth > 0).any():
        return w / 2, h / 2
    d = np.where(depth > 0, depth, np.nan)
    table = row_nanmedian(d)
    obj = (d < table - 0.01) & np.isfinite(d)
    n, lab, stats, cents = cv2.connectedComponentsWithStats(obj.astype(np.uint8))
    if n <= 1:
        return w / 2, h / 2
    big = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return float(cents[big][0]), float(cents[big][1])


def transform_points(points: np.ndarray, M: np.ndarray, dtype=np.float64) -> np.ndarray:
    """Points (..., 2) through a 2 x 3 affine matrix, computed in ``dtype``."""
    p, M = np.asarray(points, dtype), np.asarray(M, dtype)
    return p @ M[:, :2].T + M[:, 2]


def transform_rects(rects: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Rectangles (k, 4, 2) through a 2 x 3 affine matrix, in float32 (as the crops' rectangles)."""
    return transform_points(np.asarray(rects, np.float32).reshape(-1, 4, 2), M, np.float32)


@dataclass(frozen=True)
class Crop:
    """A square of ``CROP_FRACTION`` of the image width around ``centre``, resized to ``size``
    pixels: ``matrix`` maps image pixels to crop pixels, :meth:`to_image` is its exact inverse."""

    centre: tuple[float, float]
    size: int
    image_width: int

    @property
    def scale(self) -> float:
        """Crop pixels per image pixel."""
        return self.size / (CROP_FRACTION * self.image_width)

    @property
    def matrix(self) -> np.ndarray:
        s, (cx, cy), half = self.scale, self.centre, self.size / 2
        return np.array([[s, 0, half - s * cx], [0, s, half - s * cy]], np.float32)

    @property
    def inverse(self) -> np.ndarray:
        """The 2 x 3 matrix from crop pixels back to image pixels."""
        return cv2.invertAffineTransform(self.matrix.astype(np.float64))

    def apply(self, image: np.ndarray, rects: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The cropped image and ``rects`` (k, 4, 2) in crop pixels."""
        M = self.matrix
        img = cv2.warpAffine(image, M, (self.size, self.size), flags=cv2.INTER_AREA, borderMode=cv2.BORDER_REPLICATE)
        return img, transform_rects(np.zeros((0, 4, 2)) if rects is None else rects, M)

    def to_image(self, points: np.ndarray) -> np.ndarray:
        """Points (..., 2) in crop pixels, in the original image's pixels."""
        return transform_points(points, self.inverse)


def crop(image: np.ndarray, rects: np.ndarray, centre: tuple[float, float], out: int) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Crop.apply` of the crop of ``out`` pixels around ``centre``."""
    return Crop(centre, out, image.shape[1]).apply(image, rects)


def augment(image: np.ndarray, rects: np.ndarray, rng: np.random.Generator,
            translate_px: float) -> tuple[np.ndarray, np.ndarray]:
    """4.4.2: rotation in [-60, 60] degrees, translation in [-20, 20] px (at the thesis's scale),
    scale in [0.9, 1.1], applied with one matrix to the image and its rectangles; rectangles
    whose centre leaves the image are dropped."""
    h, w = image.shape[:2]
    M = cv2.getRotationMatrix2D((w / 2, h / 2), float(rng.uniform(-60, 60)), float(rng.uniform(0.9, 1.1)))
    M[:, 2] += rng.uniform(-translate_px, translate_px, 2)
    img = cv2.warpAffine(image, M, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    out = transform_rects(rects, M.astype(np.float32))
    c = out.mean(1)
    keep = (c[:, 0] >= 0) & (c[:, 0] < w) & (c[:, 1] >= 0) & (c[:, 1] < h)
    return img, out[keep]


def dihedral_rects(rects: np.ndarray, size: int, k: int) -> np.ndarray:
    """Rectangles (m, 4, 2) of a ``size`` square crop in its dihedral view ``k`` (see :func:`dihedral`)."""
    if not 0 <= k < 8:
        raise ValueError(f"dihedral view {k}: choose 0 to 7")
    r = np.array(rects, np.float32).reshape(-1, 4, 2)
    if k % 2:
        r = np.stack([size - 1 - r[..., 0], r[..., 1]], -1)
    for _ in range(k // 2):  # np.rot90 sends pixel (x, y) to (y, size - 1 - x)
        r = np.stack([r[..., 1], size - 1 - r[..., 0]], -1)
    return r.astype(np.float32)


def dihedral(image: np.ndarray, rects: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """View ``k`` (0 to 7) of a square crop and its rectangles (m, 4, 2): mirrored left to right
    when ``k`` is odd, then turned ``k // 2`` right angles counter-clockwise (so views 0 and 1
    are the crop and its mirror image).  Exact on the pixel
    grid (no interpolation), so encoder features of each view can be computed once."""
    size = image.shape[0]
    if image.shape[1] != size:
        raise ValueError(f"dihedral views need a square crop, got {image.shape[1]} x {size}")
    r = dihedral_rects(rects, size, k)
    img = image[:, ::-1] if k % 2 else image
    return np.ascontiguousarray(np.rot90(img, k // 2)), r
