"""A small analytic ray caster for the synthetic data (NumPy only).

Objects are unions of primitives (ellipsoids, frusta / cylinders, boxes, planes) placed by a
rigid transform.  Every ray is intersected in closed form with each primitive whose bounding
sphere it passes; the nearest hit is shaded with Lambertian plus Blinn-Phong specular light.
Analytic intersection was measured faster here than sphere tracing a signed distance field and
needs no compiled ray-tracing engine; units are centimetres throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

INF = np.inf


def matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` for the renderer's products, whose inner dimension is 3 (``a`` 1-D or 2-D, ``b``
    1-D or 2-D), summed term by term in index order from NumPy's elementwise products and sums,
    in float64.  ``@`` calls BLAS, whose kernel (and with it the order and fusing of the sums)
    is chosen by the CPU, so the synthetic images differed from one machine to another
    (``OPENBLAS_CORETYPE`` shows it on one machine; ``tests/test_synthetic.py`` checks it)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if b.ndim not in (1, 2) or a.ndim not in (1, 2) or a.shape[-1] != b.shape[0] or not a.shape[-1]:
        raise ValueError(f"matmul: shapes {a.shape} and {b.shape} (1-D or 2-D, a non-empty inner dimension)")
    term = (lambda i: a[..., i, None] * b[i]) if a.ndim == 2 and b.ndim == 2 else (lambda i: a[..., i] * b[i])
    out = term(0)
    for i in range(1, a.shape[-1]):
        out = out + term(i)
    return out


def norm(v: np.ndarray) -> float:
    """The length of one vector, summed in a fixed order (``np.linalg.norm`` of a vector calls BLAS's
    dot, whose kernel depends on the CPU: see :func:`matmul`)."""
    v = np.asarray(v, float)
    return float(np.sqrt(np.sum(v * v)))


def power(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``x ** p`` element by element (``p`` broadcast to ``x``'s shape), where an exponent is a
    non-negative whole number (every material's shininess here) by repeated squaring: products
    only, so the same bits whatever the CPU (NumPy's float64 power takes a vector library's
    routine on CPUs with AVX-512).  Not bit-equal to ``**`` (tens of ulp apart at ``p = 80``);
    other exponents go to ``**``."""
    x = np.asarray(x, float)
    p = np.broadcast_to(np.asarray(p, float), x.shape)
    out = np.empty_like(x)
    for e in np.unique(p):
        m = p == e
        if not (np.isfinite(e) and e >= 0 and e == int(e)):
            out[m] = x[m] ** e
            continue
        base, k, acc = x[m], int(e), np.ones(int(m.sum()))
        while k:
            if k & 1:
                acc = acc * base
            k >>= 1
            if k:
                base = base * base
        out[m] = acc
    return out


# sin r = r (1 - r^2/3! + r^4/5! - ...) to the r^15 term: within 1e-11 of sin on [-pi/2, pi/2]
_SIN_TAYLOR = tuple((-1.0) ** j / math.factorial(2 * j + 1) for j in range(8))


def sine(x: np.ndarray) -> np.ndarray:
    """sin ``x`` from additions, multiplications and exact roundings only (``x`` less a whole
    number of pi, then a polynomial), for the tables' wood grain: NumPy's float64 ``sin`` takes a
    vector library's routine on CPUs with AVX-512 and the C library's elsewhere, whose last bits
    differ; within 1e-9 of ``np.sin`` for |x| up to 1e4 (a test checks it)."""
    x = np.asarray(x, float)
    k = np.rint(x / np.pi)
    r = x - k * np.pi
    r2 = r * r
    acc = np.full_like(r, _SIN_TAYLOR[-1])
    for c in _SIN_TAYLOR[-2::-1]:
        acc = acc * r2 + c
    s = r * acc
    return np.where(np.remainder(k, 2) == 0, s, -s)


def _rowdot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The dot product of each row of ``a`` with the same row of ``b``, (n, 3) -> (n,)."""
    return (a * b).sum(1)


def rotation(axis: str, deg: float) -> np.ndarray:
    """A 3x3 rotation about ``x``, ``y`` or ``z`` by ``deg`` degrees."""
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)  # the C library's (its FMA variant on every CPU with FMA), not NumPy's loops
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    if axis == "z":
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    raise ValueError(f"axis must be x, y or z, not {axis!r}")


def frame_from_axis(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is ``axis``: maps a local z-axis onto ``axis``."""
    z = np.asarray(axis, float)
    z = z / norm(z)
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


@dataclass
class Material:
    """Surface colour (RGB in [0, 1]) with an optional pattern in local coordinates."""

    color: tuple[float, float, float]
    pattern: str = "plain"  # plain | band | stripes | checker | grain | dark
    color2: tuple[float, float, float] = (1.0, 1.0, 1.0)
    scale: float = 1.0  # pattern period or band limits, cm
    band: tuple[float, float] = (0.0, 0.0)
    shininess: float = 24.0
    specular: float = 0.25

    def albedo(self, p_local: np.ndarray) -> np.ndarray:
        """Colour at local points ``p_local`` (n, 3) -> (n, 3)."""
        c1 = np.asarray(self.color, float)
        c2 = np.asarray(self.color2, float)
        n = len(p_local)
        if self.pattern == "plain" or n == 0:
            return np.broadcast_to(c1, (n, 3))
        if self.pattern == "band":
            inside = (p_local[:, 2] >= self.band[0]) & (p_local[:, 2] <= self.band[1])
        elif self.pattern == "stripes":
            inside = np.floor(p_local[:, 2] / self.scale).astype(int) % 2 == 0
        elif self.pattern == "checker":
            k = np.floor(p_local / self.scale).astype(int).sum(axis=1)
            inside = k % 2 == 0
        elif self.pattern == "grain":  # wood-like table grain in the local x-y plane
            x, y = p_local[:, 0], p_local[:, 1]
            w = 0.5 + 0.5 * sine(x * 2 * np.pi / self.scale + 2.5 * sine(y * 0.21) + 1.3 * sine(x * 0.05 + y * 0.13))
            return c1 * (1 - w[:, None]) + c2 * w[:, None]
        elif self.pattern == "dark":
            return np.broadcast_to(c1 * 0.25, (n, 3))
        else:
            raise ValueError(f"unknown pattern {self.pattern!r}")
        return np.where(inside[:, None], c2, c1)


@dataclass
class Primitive:
    """Base class: a shape in its own frame, placed by ``rot`` (local->world) and ``pos``."""

    material: Material
    rot: np.ndarray = field(default_factory=lambda: np.eye(3))
    pos: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def transformed(self, rot: np.ndarray, pos: np.ndarray) -> "Primitive":
        """A copy moved by the rigid transform ``x -> rot @ x + pos``."""
        import copy

        out = copy.copy(self)
        out.rot = matmul(rot, self.rot)
        out.pos = matmul(rot, self.pos) + pos
        return out

    # local bounding sphere: centre and radius
    def local_bound(self) -> tuple[np.ndarray, float]:
        raise NotImplementedError

    def world_bound(self) -> tuple[np.ndarray, float]:
        c, r = self.local_bound()
        return matmul(self.rot, c) + self.pos, r

    def intersect_local(self, o: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nearest positive hit distance (inf on a miss) and local normals of rays o + t d."""
        raise NotImplementedError


@dataclass
class Ellipsoid(Primitive):
    radii: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def local_bound(self):
        return np.zeros(3), float(max(self.radii))

    def intersect_local(self, o, d):
        r = np.asarray(self.radii, float)
        os_, ds = o / r, d / r
        a = _rowdot(ds, ds)
        b = 2 * _rowdot(os_, ds)
        c = _rowdot(os_, os_) - 1
        disc = b * b - 4 * a * c
        t = np.full(len(o), INF)
        ok = disc >= 0
        sq = np.sqrt(np.where(ok, disc, 0))
        t0 = (-b - sq) / (2 * a)
        t1 = (-b + sq) / (2 * a)
        tt = np.where(t0 > 1e-6, t0, t1)
        ok &= tt > 1e-6
        t[ok] = tt[ok]
        p = o + t[:, None] * d
        n = p / (r * r)
        return t, n


@dataclass
class Frustum(Primitive):
    """A capped cone frustum along local z from 0 to ``height``; r0 = r1 makes a cylinder."""

    r0: float = 1.0
    r1: float = 1.0
    height: float = 1.0

    def local_bound(self):
        return np.array([0, 0, self.height / 2]), math.hypot(max(self.r0, self.r1), self.height / 2)

    def intersect_local(self, o, d):
        h, r0 = self.height, self.r0
        k = (self.r1 - self.r0) / h
        ox, oy, oz = o[:, 0], o[:, 1], o[:, 2]
        dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
        rz = r0 + k * oz
        a = dx * dx + dy * dy - k * k * dz * dz
        b = 2 * (ox * dx + oy * dy - k * dz * rz)
        c = ox * ox + oy * oy - rz * rz
        n_rays = len(o)
        best = np.full(n_rays, INF)
        normal = np.zeros((n_rays, 3))
        disc = b * b - 4 * a * c
        good = (disc >= 0) & (np.abs(a) > 1e-12)
        sq = np.sqrt(np.where(good, disc, 0))
        safe_a = np.where(np.abs(a) > 1e-12, a, 1.0)
        for sign in (-1.0, 1.0):
            t = (-b + sign * sq) / (2 * safe_a)
            z = oz + t * dz
            ok = good & (t > 1e-6) & (z >= 0) & (z <= h) & (t < best)
            best = np.where(ok, t, best)
            px, py = ox + t * dx, oy + t * dy
            n = np.stack([px, py, -k * (r0 + k * z)], axis=1)
            normal = np.where(ok[:, None], n, normal)
        with np.errstate(divide="ignore", invalid="ignore"):
            for zc, rc, nz in ((0.0, r0, -1.0), (h, self.r1, 1.0)):
                t = (zc - oz) / dz
                px, py = ox + t * dx, oy + t * dy
                ok = (t > 1e-6) & (px * px + py * py <= rc * rc) & (t < best)
                best = np.where(ok, t, best)
                normal = np.where(ok[:, None], np.array([0.0, 0.0, nz]), normal)
        return best, normal


@dataclass
class Box(Primitive):
    """An axis-aligned box in its frame, centred at the local origin with half extents."""

    half: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def local_bound(self):
        return np.zeros(3), norm(self.half)

    def intersect_local(self, o, d):
        hb = np.asarray(self.half, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1 = (-hb - o) * inv
            t2 = (hb - o) * inv
        tmin = np.minimum(t1, t2)
        tmax = np.maximum(t1, t2)
        tmin = np.where(np.isnan(tmin), -INF, tmin)
        tmax = np.where(np.isnan(tmax), INF, tmax)
        t_near = tmin.max(axis=1)
        t_far = tmax.min(axis=1)
        ok = (t_near <= t_far) & (t_near > 1e-6)
        t = np.where(ok, t_near, INF)
        axis = tmin.argmax(axis=1)
        n = np.zeros_like(o)
        rows = np.arange(len(o))
        n[rows, axis] = -np.sign(d[rows, axis])
        return t, n


@dataclass
class Plane(Primitive):
    """The local plane z = 0 (a table), limited to |x|, |y| <= ``extent``."""

    extent: float = 1e4

    def local_bound(self):
        return np.zeros(3), float(self.extent * 1.5)

    def intersect_local(self, o, d):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -o[:, 2] / d[:, 2]
        p = o + np.nan_to_num(t, nan=0.0, posinf=0.0, neginf=0.0)[:, None] * d
        ok = (t > 1e-6) & (np.abs(p[:, 0]) <= self.extent) & (np.abs(p[:, 1]) <= self.extent)
        t = np.where(ok, t, INF)
        n = np.zeros_like(o)
        n[:, 2] = 1.0
        return t, n


@dataclass
class Camera:
    """A pinhole camera at ``eye`` looking at ``target`` with a vertical field of view."""

    eye: np.ndarray
    target: np.ndarray
    fov_deg: float
    width: int
    height: int
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def basis(self) -> np.ndarray:
        """Rows: right, down, forward (image x, image y, optical axis) in world coordinates."""
        f = np.asarray(self.target, float) - np.asarray(self.eye, float)
        f /= norm(f)
        r = np.cross(f, self.up)
        if norm(r) < 1e-9:  # looking straight down: pick a stable right vector
            r = np.array([1.0, 0.0, 0.0])
        r /= norm(r)
        dn = np.cross(f, r)
        return np.stack([r, dn, f])

    @property
    def focal_px(self) -> float:
        return 0.5 * self.height / math.tan(math.radians(self.fov_deg) / 2)

    def rays(self) -> tuple[np.ndarray, np.ndarray]:
        """The origin and unit ray directions (H*W, 3) through pixel centres (computed once per pose)."""
        key = (tuple(np.asarray(self.eye, float)), tuple(np.asarray(self.target, float)), self.fov_deg,
               self.width, self.height)
        cached = self.__dict__.get("_rays")
        if cached is not None and cached[0] == key:
            return cached[1], cached[2]
        b = self.basis()
        xs = (np.arange(self.width) + 0.5 - self.width / 2) / self.focal_px
        ys = (np.arange(self.height) + 0.5 - self.height / 2) / self.focal_px
        gx, gy = np.meshgrid(xs, ys)
        d = gx.reshape(-1, 1) * b[0] + gy.reshape(-1, 1) * b[1] + b[2]
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        d.setflags(write=False)
        self.__dict__["_rays"] = (key, np.asarray(self.eye, float), d)
        return np.asarray(self.eye, float), d

    def project(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (n, 2 as x, y) and optical-axis depth (n,) of world points."""
        b = self.basis()
        rel = np.atleast_2d(pts) - np.asarray(self.eye, float)
        cam = matmul(rel, b.T)
        z = cam[:, 2]
        uv = cam[:, :2] / z[:, None] * self.focal_px + np.array([self.width / 2, self.height / 2])
        return uv, z


@dataclass
class Light:
    direction: np.ndarray  # towards the light, world coordinates
    intensity: float = 1.0
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)


def render(primitives: list[Primitive], camera: Camera, lights: list[Light], ambient: float = 0.12,
           object_mask_ids: set[int] | None = None) -> dict[str, np.ndarray]:
    """Ray-cast ``primitives``; return ``rgb`` (H, W, 3) float in [0, 1], ``depth`` (H, W) cm
    along the optical axis (0 on a miss), ``mask`` (object pixels: hits on primitives whose
    index is in ``object_mask_ids``, default all) and ``hit`` (any primitive)."""
    origin, d = camera.rays()
    n_rays = len(d)
    best = np.full(n_rays, INF)
    owner = np.full(n_rays, -1)
    normal = np.zeros((n_rays, 3))
    # bounding-sphere culling for all primitives at once
    to_c = np.array([p.world_bound()[0] for p in primitives]) - origin
    radii = np.array([p.world_bound()[1] for p in primitives])
    tc = matmul(d, to_c.T)  # (n_rays, P)
    dist2 = (to_c * to_c).sum(1)[None, :] - tc * tc
    near = dist2 <= (radii * radii)[None, :]
    for i, prim in enumerate(primitives):
        idx = np.flatnonzero(near[:, i])
        if idx.size == 0:
            continue
        o_l = matmul(origin - prim.pos, prim.rot)  # world -> local: R^T (x - pos)
        d_l = matmul(d[idx], prim.rot)
        t, n_l = prim.intersect_local(np.broadcast_to(o_l, d_l.shape).copy(), d_l)
        closer = t < best[idx]
        sel = idx[closer]
        best[sel] = t[closer]
        owner[sel] = i
        normal[sel] = matmul(n_l[closer], prim.rot.T)
    hit = owner >= 0
    rgb = np.zeros((n_rays, 3))
    if hit.any():
        hidx = np.flatnonzero(hit)
        p = origin + best[hidx, None] * d[hidx]
        n = normal[hidx]
        n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-12
        flip = (n * d[hidx]).sum(1) > 0
        n[flip] *= -1
        albedo = np.empty((len(hidx), 3))
        spec_k = np.empty(len(hidx))
        shin = np.empty(len(hidx))
        for i in np.unique(owner[hidx]):
            m = owner[hidx] == i
            prim = primitives[i]
            albedo[m] = prim.material.albedo(matmul(p[m] - prim.pos, prim.rot))
            spec_k[m] = prim.material.specular
            shin[m] = prim.material.shininess
        view = -d[hidx]
        col = ambient * albedo
        for light in lights:
            ldir = np.asarray(light.direction, float)
            ldir = ldir / norm(ldir)
            lam = np.clip(matmul(n, ldir), 0, None)
            hv = view + ldir
            hv /= np.linalg.norm(hv, axis=1, keepdims=True)
            spec = power(np.clip((n * hv).sum(1), 0, None), shin) * spec_k * (lam > 0)
            lc = np.asarray(light.color) * light.intensity
            col += (albedo * lam[:, None] + spec[:, None]) * lc
        rgb[hidx] = col
    fwd = camera.basis()[2]
    depth = np.where(hit, best * matmul(d, fwd), 0.0)
    if object_mask_ids is None:
        mask = hit
    else:
        mask = np.isin(owner, list(object_mask_ids))
    H, W = camera.height, camera.width
    return {"rgb": np.clip(rgb, 0, 1).reshape(H, W, 3), "depth": depth.reshape(H, W),
            "mask": mask.reshape(H, W), "hit": hit.reshape(H, W), "owner": owner.reshape(H, W)}
