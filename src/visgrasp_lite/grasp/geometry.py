"""Grasp-rectangle geometry and the Cornell rectangle metric.

A rectangle is stored as its four corners (x, y) in image pixels, in the Cornell order: the
first edge (corner 0 to corner 1) spans the gripper opening (the thesis's width ``w``), the
second edge (corner 1 to 2) is a gripper plate (the height ``h``).  The angle ``theta`` is the
direction of the first edge, counter-clockwise on screen (y points down), normalised to
[-90, 90) degrees, since a parallel gripper turned by 180 degrees is the same grasp.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np
import shapely
from shapely.geometry import MultiPoint, Polygon

from ..data.rectangles import RectangleError, check_corners

__all__ = ["GraspRectangle", "RectangleError", "angle_difference", "cornell_match", "iou", "normalize_angle",
           "rectangles_from_array", "IOU_THRESHOLD", "ANGLE_THRESHOLD_DEG"]

IOU_THRESHOLD = 0.25
ANGLE_THRESHOLD_DEG = 30.0


def normalize_angle(deg: float | np.ndarray) -> float | np.ndarray:
    """An angle in degrees brought into [-90, 90) (grasps are symmetric under 180 degrees)."""
    return (np.asarray(deg, float) + 90.0) % 180.0 - 90.0 if np.ndim(deg) else float((deg + 90.0) % 180.0 - 90.0)


def angle_difference(a: float, b: float) -> float:
    """The difference of two grasp angles modulo 180 degrees, in [0, 90]."""
    d = abs(normalize_angle(a) - normalize_angle(b)) % 180.0
    return float(min(d, 180.0 - d))


@dataclass(frozen=True, eq=False)
class GraspRectangle:
    """A parallel-jaw grasp rectangle; build it with :meth:`from_corners` or :meth:`from_params`."""

    points: np.ndarray  # (4, 2) float, x then y

    @classmethod
    def from_corners(cls, corners: Sequence[Sequence[float]] | np.ndarray) -> "GraspRectangle":
        """From four (x, y) corners in Cornell order; raise :class:`RectangleError` if unusable."""
        return cls(check_corners(corners))

    @classmethod
    def from_params(cls, x: float, y: float, theta_deg: float, width: float, height: float) -> "GraspRectangle":
        """From centre (x, y), angle (degrees, counter-clockwise on screen), opening ``width``
        and plate ``height`` in pixels."""
        vals = np.array([x, y, theta_deg, width, height], float)
        if not np.isfinite(vals).all():
            raise RectangleError(f"rectangle parameters must be finite, got {vals.tolist()}")
        if width <= 0 or height <= 0:
            raise RectangleError(f"width and height must be positive, got {width}, {height}")
        t = math.radians(theta_deg)
        u = np.array([math.cos(t), -math.sin(t)])  # y points down on screen
        v = np.array([-u[1], u[0]])
        c = np.array([x, y])
        hw, hh = u * width / 2, v * height / 2
        return cls(np.array([c - hw - hh, c + hw - hh, c + hw + hh, c - hw + hh]))

    @property
    def center(self) -> np.ndarray:
        return self.points.mean(axis=0)

    @property
    def angle(self) -> float:
        """Direction of the opening edge in degrees, in [-90, 90)."""
        dx, dy = self.points[1] - self.points[0]
        return normalize_angle(math.degrees(math.atan2(-dy, dx)))

    @property
    def width(self) -> float:
        """Gripper opening: the length of edge 0 -> 1."""
        return float(np.linalg.norm(self.points[1] - self.points[0]))

    @property
    def height(self) -> float:
        """Gripper plate size: the length of edge 1 -> 2."""
        return float(np.linalg.norm(self.points[2] - self.points[1]))

    @property
    def polygon(self) -> Polygon:
        """The rectangle as a shapely polygon (the convex hull, so any corner order works)."""
        return MultiPoint([tuple(q) for q in self.points]).convex_hull

    @property
    def area(self) -> float:
        return float(self.polygon.area)

    def as_params(self) -> tuple[float, float, float, float, float]:
        """(x, y, theta_deg, width, height)."""
        cx, cy = self.center
        return float(cx), float(cy), self.angle, self.width, self.height

    def iou(self, other: "GraspRectangle") -> float:
        """Intersection over union of the two rectangles' areas."""
        return iou(self, other)

    def translated(self, dx: float, dy: float) -> "GraspRectangle":
        return GraspRectangle(self.points + np.array([dx, dy]))

    def __repr__(self) -> str:
        x, y, t, w, h = self.as_params()
        return f"GraspRectangle(x={x:.1f}, y={y:.1f}, theta={t:.1f}, w={w:.1f}, h={h:.1f})"


IOU_GRID_PX = 1e-6  # the grid (px) the overlap is computed on: far below any rectangle's precision


def iou(a: GraspRectangle, b: GraspRectangle) -> float:
    """Intersection over union of two rotated rectangles.  The overlap is computed on a grid of
    :data:`IOU_GRID_PX` (GEOS's fixed-precision overlay): in floating point, two rectangles whose
    edges nearly coincide (a rectangle and its half turn, corners a few ulp apart) overlapped in
    a few points, IoU 0 (found by hypothesis, a test keeps the case); both rectangles are snapped to
    the grid, so the overlap never exceeds either area, and the areas move by about 1e-8 of their size."""
    pa, pb = (shapely.set_precision(r.polygon, IOU_GRID_PX) for r in (a, b))  # the areas on the same grid
    inter = shapely.intersection(pa, pb, grid_size=IOU_GRID_PX).area
    union = pa.area + pb.area - inter
    return float(inter / union) if union > 0 else 0.0


def cornell_match(pred: GraspRectangle, truths: Iterable[GraspRectangle],
                  iou_threshold: float = IOU_THRESHOLD, angle_threshold: float = ANGLE_THRESHOLD_DEG) -> bool:
    """The Cornell rectangle metric: ``pred`` is correct when some ground-truth rectangle has
    IoU above ``iou_threshold`` (25 %) and an angle within ``angle_threshold`` (30 degrees,
    modulo 180)."""
    return any(angle_difference(pred.angle, t.angle) < angle_threshold and iou(pred, t) > iou_threshold
               for t in truths)


def rectangles_from_array(corners: np.ndarray) -> list[GraspRectangle]:
    """A (k, 4, 2) array to rectangles."""
    return [GraspRectangle.from_corners(c) for c in np.asarray(corners).reshape(-1, 4, 2)]
