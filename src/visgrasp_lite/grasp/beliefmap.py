"""Grasp belief maps (thesis 4.3.1, Eq 4.1): a grasp rectangle as a 2-D Gaussian mixture, one
elliptical Gaussian per gripper plate, and back.

The plates sit at the ends of the opening edge's centre line, ``w`` apart.  Each Gaussian is
rotated by the grasp angle; its spread along the plate is proportional to the grip height
``h`` (``sigma_plate = h * plate_factor``) and across the plate a chosen constant
(``sigma_across``), as the thesis prescribes.  Maps are scaled to a peak of 1, where Eq 4.1's
normalising constant, which holds the plates' spreads, makes a taller rectangle's map fainter:
every map here has the same height, whatever the rectangle.  Where the two plates overlap the
map keeps the larger Gaussian rather than their sum.

Decoding finds the two plate modes, takes ``w`` as their distance and ``theta`` as the
direction between them, and ``h`` from the extent of the half-maximum contour along the plate
(for a Gaussian the full width at half maximum is 2.355 sigma).  A map without two clear,
similar, well-separated modes is "deformed" and yields no rectangle (a miss).

The thesis extracts a rectangle unless the map is deformed "under high uncertainty" and says
no more.  This codec reads a map as two plates whenever its weaker plate mode reaches
``second_mode_ratio`` (10 %) of the stronger, and calls the map *clear* when that mode reaches
``clear_ratio`` (35 %) and the peak ``clear_peak``: :meth:`read` gives both, and the ranking
puts clear maps before the others (:func:`~visgrasp_lite.grasp.ranking.rank_hypotheses`).
An M = 1 network trained with L2 on several valid grasps is often sure of one plate and
unsure of the other; a stricter reading would call those maps deformed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import GraspRectangle

FWHM_PER_SIGMA = 2.0 * np.sqrt(2.0 * np.log(2.0))


@dataclass(frozen=True)
class BeliefMapCodec:
    """Encode rectangles as belief maps of ``shape`` (rows, cols) and decode them back.

    ``scale`` is the number of map pixels per pixel of the image the rectangles live in (the
    network's input crop): the thesis's maps have half the input's resolution (4.3.2), so
    :meth:`for_crop` uses 0.5.  :meth:`encode_crop` and :meth:`decode_crop` take and give
    rectangles in crop pixels; :meth:`encode` and :meth:`decode` work in map pixels."""

    shape: tuple[int, int] = (64, 64)
    plate_factor: float = 0.25  # sigma along the plate = h / 4: the plate spans about +-2 sigma
    sigma_across: float = 1.5  # px
    min_peak: float = 0.05  # fainter maps are empty
    second_mode_ratio: float = 0.1  # the weaker plate must reach this fraction of the stronger
    clear_ratio: float = 0.35  # a clear map's weaker plate reaches this fraction of the stronger ...
    clear_peak: float = 0.2  # ... and this value
    only_clear: bool = False  # True: only clear maps decode (this book's earlier, stricter reading)
    min_separation: float = 1.5  # plate modes at least this many sigma_across apart
    scale: float = 1.0  # map pixels per crop pixel

    @classmethod
    def for_crop(cls, input_size: int, **kwargs) -> "BeliefMapCodec":
        """The codec of a network whose input is an ``input_size`` square crop: maps at half
        its resolution (4.3.2)."""
        return cls((input_size // 2, input_size // 2), scale=0.5, **kwargs)

    def to_map(self, rect: GraspRectangle) -> GraspRectangle:
        """A rectangle in crop pixels, in map pixels."""
        return GraspRectangle(rect.points * self.scale)

    def to_crop(self, rect: GraspRectangle) -> GraspRectangle:
        """A rectangle in map pixels, in crop pixels."""
        return GraspRectangle(rect.points / self.scale)

    def encode_crop(self, rect: GraspRectangle) -> np.ndarray:
        """The belief map of a rectangle given in crop pixels."""
        return self.encode(self.to_map(rect))

    def decode_crop(self, m: np.ndarray) -> GraspRectangle | None:
        """The rectangle (in crop pixels) a map encodes, or None for a deformed or empty map."""
        return self.read_crop(m)[0]

    def read_crop(self, m: np.ndarray) -> tuple[GraspRectangle | None, bool]:
        """:meth:`read` with the rectangle in crop pixels."""
        r, clear = self.read(m)
        return (None if r is None else self.to_crop(r)), clear

    def encode(self, rect: GraspRectangle) -> np.ndarray:
        """Eq 4.1 for a parallel gripper (N = 2 plates), scaled to a peak of 1."""
        h, w = self.shape
        x, y, theta, width, height = rect.as_params()
        t = np.deg2rad(theta)
        u = np.array([np.cos(t), -np.sin(t)])  # opening direction on screen (y down)
        v = np.array([-u[1], u[0]])  # along the plate
        ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
        s_plate = max(0.5, self.plate_factor * height)
        out = np.zeros((h, w), np.float32)
        for sign in (-1.0, 1.0):
            cx, cy = x + sign * u[0] * width / 2, y + sign * u[1] * width / 2
            du = (xs - cx) * u[0] + (ys - cy) * u[1]
            dv = (xs - cx) * v[0] + (ys - cy) * v[1]
            out = np.maximum(out, np.exp(-0.5 * ((du / self.sigma_across) ** 2 + (dv / s_plate) ** 2)))
        return out

    def modes(self, m: np.ndarray) -> list[tuple[float, float, float]] | None:
        """The two plate modes (x, y, value), or None.

        The modes are the two strongest local maxima (3 x 3) at least ``min_separation`` apart;
        each is refined to sub-pixel by a weighted centroid over the pixels nearer to it than to
        the other mode and within ``2.5 sigma_across``, so that close plates (small maps) do not
        swallow each other."""
        from scipy import ndimage

        m = np.asarray(m, np.float32)
        peak = float(m.max())
        if not np.isfinite(peak) or peak < self.min_peak:
            return None
        floor = max(self.min_peak, self.second_mode_ratio * peak)
        is_max = (m == ndimage.maximum_filter(m, size=3, mode="constant", cval=-np.inf)) & (m >= floor)
        py, px = np.nonzero(is_max)
        if len(px) < 2:
            return None
        order = np.argsort(-m[py, px], kind="stable")
        first = (px[order[0]], py[order[0]])
        sep = self.min_separation * self.sigma_across
        second = next(((px[j], py[j]) for j in order[1:]
                       if (px[j] - first[0]) ** 2 + (py[j] - first[1]) ** 2 >= sep ** 2), None)
        if second is None:
            return None
        ys, xs = np.mgrid[0:m.shape[0], 0:m.shape[1]]
        radius = max(2.0, 2.5 * self.sigma_across)
        found = []
        for (ix, iy), (ox, oy) in ((first, second), (second, first)):
            d_own = (xs - ix) ** 2 + (ys - iy) ** 2
            near = (d_own <= radius ** 2) & (d_own < (xs - ox) ** 2 + (ys - oy) ** 2)
            wts = np.where(near, np.clip(m, 0, None), 0)
            found.append((float((wts * xs).sum() / wts.sum()), float((wts * ys).sum() / wts.sum()), float(m[iy, ix])))
        return found

    def decode(self, m: np.ndarray) -> GraspRectangle | None:
        """The rectangle a map encodes, or None for a deformed or empty map."""
        return self.read(m)[0]

    def read(self, m: np.ndarray) -> tuple[GraspRectangle | None, bool]:
        """The rectangle a map encodes (None for a deformed or empty map, and with ``only_clear``
        for a map that is not clear) and whether the map is clear: its weaker plate mode reaches
        ``clear_ratio`` of the stronger and ``clear_peak``."""
        md = self.modes(m)
        if md is None:
            return None, False
        rect = self._rectangle(np.asarray(m, np.float32), md)
        weak, strong = sorted((md[0][2], md[1][2]))
        clear = rect is not None and weak >= max(self.clear_peak, self.clear_ratio * strong)
        return (rect if clear or not self.only_clear else None), clear

    def _rectangle(self, m: np.ndarray, md: list[tuple[float, float, float]]) -> GraspRectangle | None:
        """The rectangle of a map's two plate modes, or None where the plates disagree."""
        (x1, y1, v1), (x2, y2, v2) = md
        d = np.array([x2 - x1, y2 - y1])
        width = float(np.linalg.norm(d))
        if width < self.min_separation * self.sigma_across:
            return None
        u = d / width
        v = np.array([-u[1], u[0]])
        heights = []
        for (cx, cy, val) in md:  # extent of the half-maximum contour along the plate
            s = np.arange(-self.shape[0], self.shape[0] + 1) * 0.5
            px, py = cx + s * v[0], cy + s * v[1]
            ok = (px >= 0) & (px <= self.shape[1] - 1) & (py >= 0) & (py <= self.shape[0] - 1)
            vals = np.zeros_like(s)
            vals[ok] = _bilinear(m, px[ok], py[ok])
            above = s[vals >= 0.5 * val]
            if len(above) < 2:
                return None
            heights.append((above.max() - above.min()) / FWHM_PER_SIGMA / self.plate_factor)
        height = float(np.mean(heights))
        if height <= 0 or max(heights) > 3 * min(heights):
            return None  # the two plates disagree: a deformed map
        theta = float(np.degrees(np.arctan2(-u[1], u[0])))
        return GraspRectangle.from_params((x1 + x2) / 2, (y1 + y2) / 2, theta, width, height)


def _bilinear(img: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, img.shape[1] - 1), np.minimum(y0 + 1, img.shape[0] - 1)
    fx, fy = x - x0, y - y0
    return (img[y0, x0] * (1 - fx) * (1 - fy) + img[y0, x1] * fx * (1 - fy) +
            img[y1, x0] * (1 - fx) * fy + img[y1, x1] * fx * fy)
