"""Parametric 3-D objects in the shape families a prosthesis user meets.

Each family draws physical dimensions (cm) from its own ranges and builds the object from
render primitives, standing on the plane z = 0 and centred on the z axis.  It also returns
the *body* dimensions that the grip rule reads (a mug's handle is not part of its body) and
parallel-jaw grasp candidates computed from the geometry (across the narrow dimension at
positions along the main axis, rims and handles where the family has them).

The candidates are every grasp the geometry admits, sampled as Cornell's annotators label
(several good grasps per object): the directions of a round body :data:`ANGLE_STEP_DEG`
apart, so that any grasp across it is within half the Cornell metric's 30-degree tolerance
of a labelled one; positions along a body, a rim or a ring at most one plate apart, so that a
grasp between two of them still overlaps one by over the metric's 25 %.  Without that, a
network's correct grasp of a cup at an angle nobody labelled would be scored a miss.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .render import Box, Ellipsoid, Frustum, Material, Primitive, frame_from_axis, matmul, norm, rotation


@dataclass
class GraspCandidate:
    """A parallel-jaw grasp in object coordinates: centre, jaw axis (unit), opening and plate size, cm."""

    center: np.ndarray
    axis: np.ndarray
    opening: float
    plate: float

    def transformed(self, rot: np.ndarray, pos: np.ndarray) -> "GraspCandidate":
        return GraspCandidate(matmul(rot, self.center) + pos, matmul(rot, self.axis), self.opening, self.plate)


@dataclass
class ObjectSpec:
    """One synthetic object: what it is, how it looks and where it can be grasped."""

    family: str
    dims: tuple[float, float, float]  # body width (x), depth (y), height (z), cm
    primitives: list[Primitive]
    grasps: list[GraspCandidate]
    params: dict = field(default_factory=dict)
    lying_pose: np.ndarray | None = None  # rotation that lays it down in a grasp scene, if it may lie

    def placed(self, rot: np.ndarray, pos: np.ndarray) -> tuple[list[Primitive], list[GraspCandidate]]:
        """Primitives and grasps moved by ``x -> rot @ x + pos``."""
        return ([p.transformed(rot, pos) for p in self.primitives],
                [g.transformed(rot, pos) for g in self.grasps])


def _loguniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return math.exp(rng.uniform(math.log(lo), math.log(hi)))


def _color(rng: np.random.Generator, hue: float | None = None, sat=(0.45, 0.95), val=(0.55, 1.0)):
    h = rng.uniform() if hue is None else hue
    return tuple(colorsys.hsv_to_rgb(h % 1.0, rng.uniform(*sat), rng.uniform(*val)))


def _mat(rng, **kw) -> Material:
    return Material(color=_color(rng), **kw)


def _zcyl(r: float, h: float, z0: float, mat: Material, r1: float | None = None,
          x: float = 0.0, y: float = 0.0) -> Frustum:
    return Frustum(material=mat, r0=r, r1=r if r1 is None else r1, height=h, pos=np.array([x, y, z0]))


def _axis_cyl(r: float, length: float, center: np.ndarray, axis: np.ndarray, mat: Material) -> Frustum:
    rot = frame_from_axis(axis)
    start = np.asarray(center, float) - rot[:, 2] * length / 2
    return Frustum(material=mat, r0=r, r1=r, height=length, rot=rot, pos=start)


def _dirs(n: int, offset: float = 0.0) -> list[np.ndarray]:
    """n horizontal unit vectors spread over 180 degrees."""
    return [np.array([math.cos(a), math.sin(a), 0.0]) for a in offset + np.arange(n) * np.pi / n]


ANGLE_STEP_DEG = 30.0  # between the labelled directions of a grasp across a round body


def _round_dirs(offset: float) -> list[np.ndarray]:
    """The directions of a grasp across a round body, :data:`ANGLE_STEP_DEG` apart from ``offset``."""
    return _dirs(int(round(180.0 / ANGLE_STEP_DEG)), offset)


def _spaced(lo: float, hi: float, plate: float, n_min: int = 3) -> np.ndarray:
    """Positions from ``lo`` to ``hi`` at most one ``plate`` apart (at least ``n_min``)."""
    return np.linspace(lo, hi, max(n_min, int(np.ceil(abs(hi - lo) / plate)) + 1))


def _around(radius: float, plate: float, start: float, stop: float, n_min: int = 8) -> np.ndarray:
    """Angles from ``start`` to ``stop`` (radians) whose points on a circle of ``radius`` are at
    most one ``plate`` apart: a full circle when ``stop - start`` is 2 pi (the end left out)."""
    full = np.isclose(stop - start, 2 * np.pi)
    n = max(n_min, int(np.ceil(radius * (stop - start) / plate)) + (0 if full else 1))
    return start + np.arange(n) * (stop - start) / (n if full else max(1, n - 1))


_X = np.array([1.0, 0, 0])
_Y = np.array([0, 1.0, 0])
LAY_X = rotation("y", 90)  # lays an upright object along the x axis


def ball(rng):
    r = _loguniform(rng, 1.5, 11.0)
    mat = _mat(rng, pattern=rng.choice(["plain", "checker"]), color2=_color(rng), scale=r * 0.9)
    prims = [Ellipsoid(material=mat, radii=(r, r, r), pos=np.array([0, 0, r]))]
    grasps = [GraspCandidate(np.array([0, 0, r]), a, 2 * r, min(2.0, r)) for a in _round_dirs(rng.uniform(0, np.pi))]
    return ObjectSpec("ball", (2 * r, 2 * r, 2 * r), prims, grasps, {"radius": r})


def fruit(rng):
    rx = rng.uniform(2.2, 5.5)
    ry = rx * rng.uniform(0.9, 1.1)
    rz = rx * rng.uniform(0.75, 1.1)
    hue = rng.choice([0.0, 0.05, 0.1, 0.16, 0.28])
    mat = Material(color=_color(rng, hue, sat=(0.6, 1.0)), specular=0.4, shininess=40)
    stem = Material(color=(0.35, 0.22, 0.1))
    prims = [Ellipsoid(material=mat, radii=(rx, ry, rz), pos=np.array([0, 0, rz])),
             _zcyl(0.25, 1.2, 2 * rz - 0.4, stem)]
    grasps = [GraspCandidate(np.array([0, 0, rz]), a, 2 * max(rx, ry), 1.5) for a in _round_dirs(rng.uniform(0, np.pi))]
    return ObjectSpec("fruit", (2 * rx, 2 * ry, 2 * rz), prims, grasps, {"radii": (rx, ry, rz)})


def can(rng):
    r = rng.uniform(2.2, 5.0)
    h = rng.uniform(4.5, 16.0)
    mat = _mat(rng, pattern="band", color2=_color(rng), band=(0.25 * h, 0.75 * h))
    lid = Material(color=(0.75, 0.75, 0.78), specular=0.6, shininess=60)
    prims = [_zcyl(r, h, 0.0, mat), _zcyl(r * 0.92, 0.2, h, lid)]
    dirs = _round_dirs(rng.uniform(0, np.pi))
    grasps = [GraspCandidate(np.array([0, 0, z]), a, 2 * r, 2.0) for z in _spaced(0.3 * h, 0.8 * h, 2.0) for a in dirs]
    return ObjectSpec("can", (2 * r, 2 * r, h), prims, grasps, {"radius": r, "height": h}, lying_pose=LAY_X)


def bottle(rng):
    r = rng.uniform(2.0, 4.5)
    hb = rng.uniform(9.0, 17.0)
    hs = r * rng.uniform(0.6, 1.2)
    rn = r * rng.uniform(0.3, 0.45)
    hn = rng.uniform(2.0, 5.0)
    mat = _mat(rng, pattern="band", color2=_color(rng), band=(0.3 * hb, 0.7 * hb), specular=0.5, shininess=50)
    cap = _mat(rng)
    prims = [_zcyl(r, hb, 0.0, mat), _zcyl(r, hs, hb, mat, r1=rn), _zcyl(rn, hn, hb + hs, mat),
             _zcyl(rn * 1.1, 1.2, hb + hs + hn, cap)]
    htot = hb + hs + hn + 1.2
    dirs = _round_dirs(rng.uniform(0, np.pi))
    grasps = [GraspCandidate(np.array([0, 0, z]), a, 2 * r, 2.0) for z in _spaced(0.3 * hb, 0.8 * hb, 2.0) for a in dirs]
    neck = _round_dirs(rng.uniform(0, np.pi))
    grasps += [GraspCandidate(np.array([0, 0, hb + hs + hn / 2]), a, 2 * rn, 1.0) for a in neck]
    return ObjectSpec("bottle", (2 * r, 2 * r, htot), prims, grasps,
                      {"radius": r, "height": htot, "neck_radius": rn}, lying_pose=LAY_X)


def _handle(center: np.ndarray, radius: float, tube: float, mat: Material, n: int = 7,
            axis_out=_X, start=-90.0, stop=90.0) -> list[Primitive]:
    """A half ring (mug handle) in the x-z plane, as short cylinders with round joints."""
    prims: list[Primitive] = []
    angles = np.deg2rad(np.linspace(start, stop, n))
    pts = [center + radius * (math.cos(a) * axis_out + math.sin(a) * np.array([0, 0, 1.0])) for a in angles]
    for p, q in zip(pts[:-1], pts[1:]):
        seg = q - p
        prims.append(_axis_cyl(tube, norm(seg), (p + q) / 2, seg, mat))
    prims += [Ellipsoid(material=mat, radii=(tube,) * 3, pos=p) for p in pts]
    return prims


def _ring_prims(R: float, tube: float, z: float, mat: Material, n: int = 12) -> list[Primitive]:
    prims: list[Primitive] = []
    angles = np.arange(n) * 2 * np.pi / n
    pts = [np.array([R * math.cos(a), R * math.sin(a), z]) for a in angles]
    for p, q in zip(pts, pts[1:] + pts[:1]):
        seg = q - p
        prims.append(_axis_cyl(tube, norm(seg), (p + q) / 2, seg, mat))
    prims += [Ellipsoid(material=mat, radii=(tube,) * 3, pos=p) for p in pts]
    return prims


def mug(rng):
    r = rng.uniform(3.0, 5.0)
    h = rng.uniform(6.5, 12.0)
    mat = _mat(rng, pattern=rng.choice(["plain", "band"]), color2=_color(rng), band=(0.4 * h, 0.6 * h))
    inside = Material(color=mat.color, pattern="dark")
    hr = h * 0.3
    tube = rng.uniform(0.45, 0.8)
    prims = [_zcyl(r, h, 0.0, mat), _zcyl(r - 0.35, 0.05, h, inside)]
    prims += _handle(np.array([r, 0, h * 0.55]), hr, tube, mat)
    # across the body, the jaws clear of the handle (+x); on the rim away from the handle
    grasps = [GraspCandidate(np.array([0, 0, h * 0.5]), np.array([math.cos(a), math.sin(a), 0.0]), 2 * r, 2.0)
              for a in np.deg2rad(np.arange(60.0, 121.0, ANGLE_STEP_DEG))]
    for a in _around(r, 1.2, np.pi * 0.75, np.pi * 1.25, n_min=2):
        radial = np.array([math.cos(a), math.sin(a), 0.0])
        grasps.append(GraspCandidate(radial * r + np.array([0, 0, h]), radial, 1.6, 1.2))
    grasps.append(GraspCandidate(np.array([r + 0.7 * hr, 0, h * 0.55 + 0.7 * hr]), _Y, 2 * tube + 0.6, 1.2))  # handle
    return ObjectSpec("mug", (2 * r, 2 * r, h), prims, grasps, {"radius": r, "height": h})


def cup(rng):
    r0 = rng.uniform(2.0, 4.0)
    r1 = r0 * rng.uniform(1.15, 1.5)
    h = rng.uniform(5.0, 14.0)
    mat = _mat(rng, pattern=rng.choice(["plain", "stripes"]), color2=_color(rng), scale=h / 5)
    inside = Material(color=mat.color, pattern="dark")
    prims = [_zcyl(r0, h, 0.0, mat, r1=r1), _zcyl(r1 - 0.25, 0.05, h, inside)]
    grasps = [GraspCandidate(np.array([0, 0, h * 0.5]), a, r0 + r1, 2.0) for a in _round_dirs(rng.uniform(0, np.pi))]
    start = rng.uniform(0, 2 * np.pi)
    grasps += [GraspCandidate(np.array([r1 * math.cos(a), r1 * math.sin(a), h]), np.array([math.cos(a), math.sin(a), 0]), 1.4, 1.2)
               for a in _around(r1, 1.2, start, start + 2 * np.pi)]
    return ObjectSpec("cup", (2 * r1, 2 * r1, h), prims, grasps, {"r_bottom": r0, "r_top": r1, "height": h})


def _box_grasps(w: float, d: float, zc: float, n: int = 3) -> list[GraspCandidate]:
    """Grasps across the narrower horizontal side at positions along the longer one."""
    long_axis, short_axis = (_X, _Y) if w >= d else (_Y, _X)
    L, S = max(w, d), min(w, d)
    plate = min(2.0, L / 3)
    return [GraspCandidate(long_axis * t + np.array([0, 0, zc]), short_axis, S, plate)
            for t in _spaced(-L / 4, L / 4, plate, n)]


def upright_box(rng):
    h = rng.uniform(7.0, 24.0)
    w = rng.uniform(3.5, min(16.0, h * 0.9))
    d = rng.uniform(2.0, min(w, 9.0))
    mat = _mat(rng, pattern="stripes", color2=_color(rng), scale=h / rng.integers(3, 8))
    prims = [Box(material=mat, half=(w / 2, d / 2, h / 2), pos=np.array([0, 0, h / 2]))]
    return ObjectSpec("upright_box", (w, d, h), prims, _box_grasps(w, d, h * 0.6),
                      {"w": w, "d": d, "h": h}, lying_pose=LAY_X)


def lying_box(rng):
    w = rng.uniform(6.0, 25.0)
    d = rng.uniform(4.0, min(w, 18.0))
    h = rng.uniform(1.5, min(d, 8.0))
    mat = _mat(rng, pattern=rng.choice(["checker", "plain"]), color2=_color(rng), scale=w / 4)
    prims = [Box(material=mat, half=(w / 2, d / 2, h / 2), pos=np.array([0, 0, h / 2]))]
    return ObjectSpec("lying_box", (w, d, h), prims, _box_grasps(w, d, h * 0.6), {"w": w, "d": d, "h": h})


def card(rng):
    w = rng.uniform(4.5, 20.0)
    d = rng.uniform(3.0, w * 0.8)
    h = rng.uniform(0.1, 0.8)
    mat = _mat(rng, pattern=rng.choice(["checker", "plain"]), color2=_color(rng), scale=w / 3)
    prims = [Box(material=mat, half=(w / 2, d / 2, h / 2), pos=np.array([0, 0, h / 2]))]
    return ObjectSpec("card", (w, d, h), prims, _box_grasps(w, d, h / 2), {"w": w, "d": d, "h": h})


def pen(rng):
    r = rng.uniform(0.3, 1.1)
    L = rng.uniform(8.0, 24.0)
    mat = _mat(rng, pattern="stripes", color2=_color(rng), scale=L / rng.integers(2, 5))
    tip = Material(color=(0.2, 0.2, 0.2))
    prims = [_axis_cyl(r, L, np.array([0, 0, r]), _X, mat),
             Ellipsoid(material=tip, radii=(r * 1.5, r, r), pos=np.array([L / 2, 0, r]))]
    grasps = [GraspCandidate(np.array([t, 0, r]), _Y, 2 * r, 1.5) for t in _spaced(-L / 4, L / 4, 1.5)]
    return ObjectSpec("pen", (L, 2 * r, 2 * r), prims, grasps, {"radius": r, "length": L})


def coin(rng):
    r = rng.uniform(0.8, 5.0)
    h = rng.uniform(0.15, 1.0)
    mat = Material(color=_color(rng, sat=(0.1, 0.5), val=(0.6, 0.95)), specular=0.7, shininess=60)
    prims = [_zcyl(r, h, 0.0, mat)]
    grasps = [GraspCandidate(np.array([0, 0, h / 2]), a, 2 * r, min(1.5, r)) for a in _round_dirs(rng.uniform(0, np.pi))]
    return ObjectSpec("coin", (2 * r, 2 * r, h), prims, grasps, {"radius": r, "thickness": h})


def ring(rng):
    R = rng.uniform(1.5, 6.0)
    tube = rng.uniform(0.3, min(1.3, R * 0.45))
    mat = _mat(rng, specular=0.5, shininess=50)
    prims = _ring_prims(R, tube, tube, mat)
    grasps = []
    start = rng.uniform(0, 2 * np.pi, 2)[0]  # two draws, as before the band was labelled all round
    for a in _around(R, 1.0, start, start + 2 * np.pi):
        radial = np.array([math.cos(a), math.sin(a), 0.0])
        grasps.append(GraspCandidate(radial * R + np.array([0, 0, tube]), radial, 2 * tube + 0.4, 1.0))
    return ObjectSpec("ring", (2 * (R + tube), 2 * (R + tube), 2 * tube), prims, grasps, {"R": R, "tube": tube})


def toy_car(rng):
    L = rng.uniform(3.5, 13.0)
    W = L * rng.uniform(0.38, 0.5)
    H = L * rng.uniform(0.18, 0.25)
    wr = H * 0.55
    body = _mat(rng, specular=0.5, shininess=50)
    dark = Material(color=(0.08, 0.08, 0.08))
    glass = Material(color=(0.6, 0.75, 0.85), specular=0.8, shininess=80)
    prims = [Box(material=body, half=(L / 2, W / 2, H / 2), pos=np.array([0, 0, wr + H / 2 - 0.2 * wr])),
             Box(material=glass, half=(L * 0.25, W * 0.42, H * 0.35), pos=np.array([-L * 0.05, 0, wr + H * 1.1]))]
    for sx in (-0.32, 0.32):
        for sy in (-1, 1):
            prims.append(_axis_cyl(wr, W * 0.18, np.array([sx * L, sy * W * 0.45, wr]), _Y, dark))
    plate = min(2.0, L / 4)
    grasps = [GraspCandidate(np.array([t, 0, wr + H * 0.6]), _Y, W, plate) for t in _spaced(-L / 4, L / 4, plate)]
    return ObjectSpec("toy_car", (L, W, wr + H * 1.45), prims, grasps, {"length": L})


def figurine(rng):
    hb = rng.uniform(0.5, 2.0)
    rb = rng.uniform(1.2, 4.0)
    hbody = rng.uniform(2.5, 13.0)
    rbody = rb * rng.uniform(0.5, 0.9)
    rhead = rbody * rng.uniform(0.7, 1.1)
    base, skin, cloth = _mat(rng), _mat(rng), _mat(rng)
    prims = [_zcyl(rb, hb, 0.0, base), _zcyl(rbody, hbody, hb, cloth, r1=rbody * 0.8),
             Ellipsoid(material=skin, radii=(rhead,) * 3, pos=np.array([0, 0, hb + hbody + rhead * 0.8]))]
    h = hb + hbody + rhead * 1.8
    dirs = _round_dirs(rng.uniform(0, np.pi))
    grasps = [GraspCandidate(np.array([0, 0, z]), a, 2 * rbody, 1.5)
              for z in _spaced(hb + 0.3 * hbody, hb + 0.7 * hbody, 1.5) for a in dirs]
    return ObjectSpec("figurine", (2 * rb, 2 * rb, h), prims, grasps, {"height": h}, lying_pose=LAY_X)


def cube(rng):
    s = _loguniform(rng, 1.2, 7.0)
    mat = _mat(rng, pattern=rng.choice(["plain", "checker"]), color2=_color(rng), scale=s / 2)
    prims = [Box(material=mat, half=(s / 2,) * 3, pos=np.array([0, 0, s / 2]))]
    grasps = [GraspCandidate(np.array([0, 0, s / 2]), a, s, min(2.0, s / 2)) for a in (_X, _Y)]
    return ObjectSpec("cube", (s, s, s), prims, grasps, {"side": s})


FAMILIES: dict[str, Callable[[np.random.Generator], ObjectSpec]] = {
    "ball": ball, "fruit": fruit, "can": can, "bottle": bottle, "mug": mug, "cup": cup,
    "upright_box": upright_box, "lying_box": lying_box, "card": card, "pen": pen, "coin": coin,
    "ring": ring, "toy_car": toy_car, "figurine": figurine, "cube": cube,
}


def make_object(family: str, rng: np.random.Generator) -> ObjectSpec:
    """Draw one object of ``family``."""
    try:
        return FAMILIES[family](rng)
    except KeyError:
        raise ValueError(f"unknown shape family {family!r}; known: {', '.join(FAMILIES)}") from None
