"""The real-time snapshot pipeline of thesis Fig 3.11, in OpenCV.

grey -> Sobel edges -> dilation -> hole filling -> erosion and noise filtering -> the mask
applied to the image -> the object moved to the lower centre -> downsampling.

Choices the thesis does not state, made here so that thin objects (pens, coins, cards) and
textured tables do not defeat it:

* edge lines across most of the frame (a wall-table horizon) are dropped first, so they do not
  set the scale the object's edges are measured on;
* edges by hysteresis: weak edges (over ``edge_threshold`` of the frame's strongest) are kept
  only where they join a strong one (over ``strong_threshold``), so table grain, which is
  weak everywhere, drops out while a low-contrast object's outline stays whole;
* the noise threshold is small (0.1 % of the frame), so a pen seen side-on survives;
* the kept blob is the one **nearest the frame's centre**, where the user points the hand,
  among those that do not touch the frame's edge (a table edge or horizon crosses it);
* an outline the edges did not close (the blob fills under half its convex hull) is filled
  by its hull;
* optionally (``depth_margin`` > 0, a frame with a depth channel: beyond the thesis), the
  object's pixels are read from the depth instead of the kept blob's (:func:`depth_mask`: those
  nearer than the table's plane, near the kept blob), since an object standing on the table
  stands out of it in depth whatever its colours (a flat card or coin, within the sensor's
  noise of the table, keeps the blob's mask);
* optionally (``refine_iters`` > 0; the real-time system's test pipeline, see
  :func:`refine_mask`), that mask (the blob's or the depth's) is refined by GrabCut inside its
  box, since dilation and erosion leave a thin object's mask a blob around its edges;
* optionally (``reference_depth`` > 0, a frame with a depth channel: beyond the thesis, whose
  5.4.2 proposes it), the object's distance read from the depth under its mask sets the
  window's size, so that an object keeps the apparent size of the training images however
  far the hand is (:func:`object_distance`).

An empty frame gives ``found = False`` and no image.  :meth:`SnapshotPipeline.first_version`
is the pipeline before these choices, kept for the chapter's before / after table.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import cv2
import numpy as np


@dataclass
class SnapshotResult:
    """What the pipeline made of one frame: each stage, the mask, and the network's input."""

    found: bool
    stages: dict[str, np.ndarray] = field(default_factory=dict)
    mask: np.ndarray | None = None
    bbox: tuple[int, int, int, int] | None = None  # x, y, w, h of the kept blob
    image: np.ndarray | None = None  # the masked object on black, recentred, (out_size, out_size, 3)
    reason: str = ""
    distance: float | None = None  # the object's distance (m) read from the depth channel, when used
    scale: float | None = None  # frame pixels per output pixel the window was cut with


@dataclass(frozen=True)
class SnapshotPipeline:
    """Parameters of the Fig 3.11 pipeline.

    ``edge_threshold`` is a fraction of the frame's largest Sobel magnitude; ``scale`` is how
    many frame pixels make one output pixel before the final resize (so that objects keep the
    apparent size of the training images); ``base_row`` is where the object's bottom goes in
    the output, as a fraction of its height (the lower centre)."""

    edge_threshold: float = 0.25
    strong_threshold: float | None = 0.4  # hysteresis: keep weak edges only where they touch one over this fraction
    blur_sigma: float = 1.0  # smooths table texture before the edges
    line_fraction: float = 0.5  # edge rows or columns longer than this fraction of the frame (a horizon) are dropped
    dilate: int = 5
    erode: int = 5
    min_area_fraction: float = 0.001
    out_size: int = 128
    scale: float = 1.0
    base_row: float = 0.73
    lines_first: bool = True  # drop edge lines across the frame before taking the strongest edge as the scale
    open_outline: float = 0.5  # a kept blob filling less of its convex hull than this is an outline the
    #                            edges did not close (a thin or low-contrast object): its hull is filled
    select: str = "aim"  # which blob: "aim" (nearest the frame's centre, where the user points) or "largest"
    refine_iters: int = 0  # GrabCut iterations refining the kept blob's mask inside its box (0: no refinement)
    refine_pad: int = 8  # frame pixels around the blob's box that GrabCut may take as object or background
    refine_max_side: int = 64  # GrabCut runs on the window shrunk to this longest side (0: full size), so a
    #                            large object costs no more than a small one
    reference_depth: float = 0.0  # metres: the training images' object distance; with a depth channel the
    #                               window is scaled by reference_depth / the object's distance (0: never)
    depth_margin: float = 0.0  # metres: with a depth channel, the object's mask is the pixels nearer than the
    #                            table's plane by more than this, near the kept blob (0: never; see depth_mask)
    depth_band: float = 0.25  # metres: ... and within this of the kept blob's distance (the wall behind drops out)

    @classmethod
    def first_version(cls, like: "SnapshotPipeline") -> "SnapshotPipeline":
        """The pipeline as this book first built it (``like``'s scaling): one edge threshold, the
        largest blob off the frame's edge, a larger noise threshold, no hull; kept to show what
        the present one changed (it lost most thin objects)."""
        return dataclasses.replace(like, edge_threshold=0.18, strong_threshold=None, blur_sigma=1.5,
                                   min_area_fraction=0.002, select="largest", open_outline=0.0, lines_first=False,
                                   refine_iters=0, reference_depth=0.0, depth_margin=0.0)

    def __call__(self, frame: np.ndarray, depth: np.ndarray | None = None) -> SnapshotResult:
        """The snapshot of ``frame`` (H, W, 3); ``depth`` (H, W) metres, 0 where there is no
        reading, is used only when ``depth_margin`` (the mask) or ``reference_depth`` (the
        window's size) is set."""
        if frame is None or frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(f"expected an RGB frame (H, W, 3), got {None if frame is None else frame.shape}")
        check_depth(frame, depth)
        st: dict[str, np.ndarray] = {"original": frame}
        grey = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
        st["grey"] = grey
        mag = edge_magnitude(grey, self.blur_sigma)
        peak = float(mag.max())
        if peak <= 1e-6:
            return SnapshotResult(False, st, reason="empty frame: no edges")
        if self.lines_first:  # a horizon must not set the scale the object's edges are measured on
            first = mag > self.edge_threshold * peak
            mag = mag.copy()
            mag[first.mean(axis=1) > self.line_fraction] = 0
            mag[:, first.mean(axis=0) > self.line_fraction] = 0
            peak = float(mag.max())
            if peak <= 1e-6:
                return SnapshotResult(False, st, reason="no object found: only lines across the frame")
        weak = (mag > self.edge_threshold * peak).astype(np.uint8)
        if self.strong_threshold is not None:  # hysteresis: weak edge chains that reach a strong edge
            n_e, lab_e = cv2.connectedComponents(weak, connectivity=8)
            keep_e = np.zeros(n_e, np.uint8)  # a look-up table: 1 for the chains with a strong edge
            keep_e[lab_e[mag > self.strong_threshold * peak]] = 1
            keep_e[0] = 0
            weak = keep_e[lab_e]
        edges = weak * 255
        long_rows = (edges > 0).mean(axis=1) > self.line_fraction
        long_cols = (edges > 0).mean(axis=0) > self.line_fraction
        edges[long_rows] = 0  # a wall-table horizon or a table edge, not the object
        edges[:, long_cols] = 0
        st["edges"] = edges
        dil = cv2.dilate(edges, np.ones((self.dilate, self.dilate), np.uint8))
        st["dilated"] = dil
        filled = _fill_holes(dil)
        st["filled"] = filled
        er = cv2.erode(filled, np.ones((self.erode, self.erode), np.uint8))
        n, lab, stats, _ = cv2.connectedComponentsWithStats((er > 0).astype(np.uint8), connectivity=8)
        min_area = self.min_area_fraction * frame.shape[0] * frame.shape[1]
        blobs = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= min_area]
        if not blobs:
            st["eroded"] = er
            return SnapshotResult(False, st, reason="no object found: no blob larger than the noise threshold")
        keep = self._choose(blobs, lab, stats)
        mask = lab == keep
        if self.open_outline > 0:
            hull = np.zeros(mask.shape, np.uint8)
            cv2.fillConvexPoly(hull, cv2.convexHull(cv2.findNonZero(mask.astype(np.uint8))), 1)
            if mask.sum() < self.open_outline * hull.sum():
                mask = hull > 0
                st["hull filled"] = hull * 255
        st["eroded"] = (mask * 255).astype(np.uint8)
        x, y, w, h = (int(v) for v in stats[keep, :4])
        if self.depth_margin > 0 and depth is not None:
            from_depth = depth_mask(depth, mask, self.depth_margin, self.depth_band)
            if from_depth is not None:
                mask = from_depth
                st["depth mask"] = (mask * 255).astype(np.uint8)
                x, y, w, h = mask_box(mask)
        if self.refine_iters > 0:
            mask = refine_mask(frame, mask, (x, y, w, h), self.refine_iters, self.refine_pad, self.refine_max_side)
            st["refined"] = (mask * 255).astype(np.uint8)
            x, y, w, h = mask_box(mask)
        masked = apply_mask(frame, mask)
        st["masked"] = masked
        distance, scale = self.window_scale(mask, depth)
        out = self._recentre(masked, (x, y, w, h), scale)
        st["recentred"] = out
        return SnapshotResult(True, st, mask, (x, y, w, h), out, distance=distance, scale=scale)

    def window_scale(self, mask: np.ndarray, depth: np.ndarray | None) -> tuple[float | None, float]:
        """The object's distance (None when not used or not readable) and the frame pixels per
        output pixel: ``scale``, times ``reference_depth`` / the distance when both are known."""
        if self.reference_depth <= 0 or depth is None:
            return None, self.scale
        d = object_distance(depth, mask)
        return (None, self.scale) if d is None else (d, self.scale * self.reference_depth / d)

    def _choose(self, blobs: list[int], lab: np.ndarray, stats: np.ndarray) -> int:
        """The kept blob.  ``largest``: the largest that does not touch the frame's edge (or the
        largest of all).  ``aim``: the one nearest the frame's centre, where the user points the
        hand (distance from the centre to the blob's nearest pixel, 0 when it covers the centre),
        among those that do not touch the edge when there are any; ties go to the larger, then to
        the one further left, then higher (so the choice never depends on label numbering)."""
        H, W = lab.shape
        inside = [i for i in blobs if stats[i, 0] > 0 and stats[i, 1] > 0 and stats[i, 0] + stats[i, 2] < W
                  and stats[i, 1] + stats[i, 3] < H]
        pool = inside or blobs

        def place(i: int) -> tuple[int, int, int, int]:  # ties broken by position, not by OpenCV's label numbers,
            return tuple(int(v) for v in stats[i, :4])  # which its parallel labelling may assign in another order

        if self.select == "largest":
            return min(pool, key=lambda i: (-stats[i, cv2.CC_STAT_AREA], *place(i)))
        if self.select != "aim":
            raise ValueError(f"select must be 'aim' or 'largest', got {self.select!r}")
        cy, cx = (H - 1) / 2, (W - 1) / 2

        def distance(i: int) -> float:
            x, y, w, h = stats[i, :4]
            ys, xs = np.nonzero(lab[y:y + h, x:x + w] == i)
            return float(np.min(np.hypot(xs + x - cx, ys + y - cy)))

        return min(pool, key=lambda i: (round(distance(i)), -stats[i, cv2.CC_STAT_AREA], *place(i)))

    def cut_out(self, frame: np.ndarray, mask: np.ndarray, depth: np.ndarray | None = None) -> np.ndarray:
        """The network's image of an object whose mask is known: the mask applied and the object
        moved to the lower centre, as the pipeline's last stages do (an empty mask: black)."""
        check_depth(frame, depth)
        box = mask_box(mask)
        if box is None:
            return np.zeros((self.out_size, self.out_size, 3), frame.dtype)
        return self._recentre(apply_mask(frame, mask), box, self.window_scale(mask > 0, depth)[1])

    def _recentre(self, masked: np.ndarray, bbox: tuple[int, int, int, int], scale: float | None = None) -> np.ndarray:
        """Cut a window of ``out_size * scale`` frame pixels (default: the ``scale`` field) that
        puts the object's bottom centre at the lower centre, and resize it to ``out_size``."""
        x, y, w, h = bbox
        win = max(1, int(round(self.out_size * (self.scale if scale is None else scale))))
        cx, bottom = x + w / 2, y + h
        x0 = int(round(cx - win / 2))
        y0 = int(round(bottom - self.base_row * win))
        canvas = np.zeros((win, win, 3), masked.dtype)
        H, W = masked.shape[:2]
        sx0, sy0, sx1, sy1 = max(0, x0), max(0, y0), min(W, x0 + win), min(H, y0 + win)
        if sx1 > sx0 and sy1 > sy0:
            canvas[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0] = masked[sy0:sy1, sx0:sx1]
        return cv2.resize(canvas, (self.out_size, self.out_size), interpolation=cv2.INTER_AREA)


def object_distance(depth: np.ndarray, mask: np.ndarray, min_readings: int = 10) -> float | None:
    """The object's distance (m): the median depth reading under its mask, readings of 0 (none)
    left out; None when fewer than ``min_readings`` pixels have one.  The median, so that the
    sensor's per-pixel noise and a mask that spills onto the table move it little."""
    z = depth[mask > 0]
    z = z[np.isfinite(z) & (z > 0)]
    return float(np.median(z)) if len(z) >= min_readings else None


def table_plane(depth: np.ndarray, exclude: np.ndarray | None = None, step: int = 5, iters: int = 3) -> np.ndarray:
    """The table's plane in a depth frame (H, W metres, 0 = no reading) as the coefficients
    (a, b, c) of 1 / z = a u + b v + c over pixel columns u and rows v (a plane seen through a
    pinhole camera is linear in inverse depth).  Fitted by least squares to every ``step``-th
    pixel of the frame's lower half (the table in front of the hand: the wall is higher up) outside
    ``exclude`` (the object's surroundings), then ``iters`` times more on those within four
    robust standard deviations (1.4826 MAD) of the last fit, so that other objects drop out."""
    H, W = depth.shape
    top = (H + 1) // 2
    top += (-top) % step  # rows top, top + step, ...: on the frame's step grid
    z = depth[top::step, ::step].astype(np.float64)
    valid = z > 0
    if exclude is not None:
        valid &= ~(np.asarray(exclude)[top::step, ::step] > 0)
    vv, uu = np.nonzero(valid)
    u, v = uu * float(step) - W / 2, vv * float(step) + top - H / 2  # centred: a well-conditioned system
    inv = 1.0 / z[valid]
    ok = np.ones(len(inv), bool)
    coef = np.zeros(3)
    for it in range(iters + 1):
        n = int(ok.sum())
        if n < 3:
            raise ValueError(f"{n} depth readings to fit the table's plane to: too few")
        A = np.stack([u[ok], v[ok], np.ones(n)], 1)
        try:
            coef = np.linalg.solve(A.T @ A, A.T @ inv[ok])
        except np.linalg.LinAlgError:  # the readings on one line: no plane through them
            raise ValueError(f"{n} depth readings on one line: no table plane fits them") from None
        if it == iters:
            break
        res = np.abs(inv - (coef[0] * u + coef[1] * v + coef[2]))
        mad = float(np.median(res[ok])) + 1e-12
        ok = res < 4 * 1.4826 * mad
    a, b, c = coef
    return np.array([a, b, c - a * W / 2 - b * H / 2])


def depth_mask(depth: np.ndarray, rough: np.ndarray, margin: float = 0.02, band: float = 0.25, pad: float = 1.0,
               min_share: float = 0.3) -> np.ndarray | None:
    """The object's mask read from the depth channel (H, W metres, 0 = no reading): within the
    rough mask's box grown on every side by ``pad`` times its longer side, the pixels (the depth
    median-filtered 5 x 5) nearer than the table's plane (:func:`table_plane`, fitted outside
    that window) by over ``margin`` metres and within ``band`` of the rough mask's distance (the
    wall behind is further), the connected parts that touch the rough mask, holes filled.  None when there is no such part, or
    when it is under ``min_share`` of the rough mask (a flat object: a card within the sensor's
    noise of the table): the caller keeps the rough mask then."""
    check_depth(rough, depth)
    rough = np.asarray(rough) > 0
    box = mask_box(rough)
    d0 = object_distance(depth, rough)
    if box is None or d0 is None:
        return None
    H, W = depth.shape
    x, y, w, h = box
    p = int(pad * max(w, h)) + 4  # the rough mask may be a part of the object only (a cup's rim)
    x0, y0, x1, y1 = max(0, x - p), max(0, y - p), min(W, x + w + p), min(H, y + h + p)
    window = np.zeros((H, W), bool)
    window[y0:y1, x0:x1] = True
    try:
        a, b, c = table_plane(depth, window)
    except ValueError:
        return None
    z = cv2.medianBlur(np.ascontiguousarray(depth[y0:y1, x0:x1], np.float32), 5)
    uu, vv = np.arange(x0, x1)[None, :], np.arange(y0, y1)[:, None]
    table = 1.0 / np.maximum(a * uu + b * vv + c, 1e-6)  # the table's depth behind each pixel
    near = (z > 0) & (table - z > margin) & (np.abs(z - d0) < band)
    near = cv2.morphologyEx(near.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, lab = cv2.connectedComponents(near, connectivity=8)
    touch = np.zeros(n, np.uint8)  # a look-up table: 255 for the parts that touch the rough mask
    touch[lab[rough[y0:y1, x0:x1]]] = 255
    touch[0] = 0
    if not touch.any():
        return None
    out = np.zeros((H, W), bool)
    out[y0:y1, x0:x1] = _fill_holes(touch[lab]) > 0
    return out if out.sum() >= min_share * rough.sum() else None


def check_depth(frame: np.ndarray, depth: np.ndarray | None) -> None:
    """A ``ValueError`` naming both shapes unless ``depth`` is None or matches ``frame``'s rows
    and columns."""
    if depth is not None and np.shape(depth) != frame.shape[:2]:
        raise ValueError(f"the depth channel is {np.shape(depth)}, the frame {frame.shape[:2]}: they must match "
                         f"pixel for pixel (rows, columns)")


def mask_iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two boolean masks (0 when both are empty)."""
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 0.0


def apply_mask(frame: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``frame`` (H, W, C) with the pixels off ``mask`` (H, W) black: ``frame * mask[..., None]``,
    by OpenCV in a tenth of NumPy's time."""
    m = np.ascontiguousarray(np.asarray(mask) != 0).view(np.uint8)
    f = np.ascontiguousarray(frame)
    return cv2.bitwise_and(f, f, mask=m)


def mask_box(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """The (x, y, w, h) box of a mask's set pixels, or None when it is empty."""
    x, y, w, h = cv2.boundingRect((np.asarray(mask) != 0).view(np.uint8))  # the set pixels' box
    return None if w == 0 else (int(x), int(y), int(w), int(h))


def edge_magnitude(grey: np.ndarray, blur_sigma: float = 1.0) -> np.ndarray:
    """Sobel gradient magnitude (float32) of a grey image smoothed by a Gaussian of
    ``blur_sigma`` (0: none).  The magnitude is NumPy's ``hypot``: ``cv2.magnitude`` differs
    from call to call in the last bit on the same input, which flipped a few snapshots'
    thresholds between runs."""
    smooth = cv2.GaussianBlur(grey, (0, 0), blur_sigma) if blur_sigma > 0 else grey
    gx = cv2.Sobel(smooth, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(smooth, cv2.CV_32F, 0, 1, ksize=3)
    return np.hypot(gx, gy)


def refine_mask(frame: np.ndarray, mask: np.ndarray, bbox: tuple[int, int, int, int], iters: int = 2,
                pad: int = 8, max_side: int = 0, keep_share: float = 0.3) -> np.ndarray:
    """The object's mask (H, W) bool refined by OpenCV's GrabCut inside its box padded by
    ``pad`` pixels: the rough mask's eroded core is taken as object, the rest of the mask as
    probably object, the padding as probably background and the window's outer two pixels as
    background; colour models of the two then decide each pixel (``iters`` rounds).  Only the
    window is segmented, shrunk to ``max_side`` pixels on its longest side when it is larger
    (0: never), so it costs a few milliseconds on one core.  The rough mask comes back
    unchanged when GrabCut keeps less than ``keep_share`` of its pixels (it lost the object)
    or fails.  OpenCV's global random generator is reseeded (0) first, so that the result does
    not depend on what ran before."""
    H, W = mask.shape
    x, y, w, h = bbox
    x0, y0, x1, y1 = max(0, x - pad), max(0, y - pad), min(W, x + w + pad), min(H, y + h + pad)
    rough = mask[y0:y1, x0:x1] > 0
    if not rough.any():
        return mask > 0
    labels = np.full(rough.shape, cv2.GC_PR_BGD, np.uint8)
    labels[rough] = cv2.GC_PR_FGD
    labels[cv2.erode(rough.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0] = cv2.GC_FGD
    labels[:2, :] = labels[-2:, :] = cv2.GC_BGD
    labels[:, :2] = labels[:, -2:] = cv2.GC_BGD
    window = cv2.cvtColor(np.ascontiguousarray(frame[y0:y1, x0:x1]), cv2.COLOR_RGB2BGR)
    wh = (x1 - x0, y1 - y0)
    if max_side and max(wh) > max_side:
        f = max_side / max(wh)
        small = (max(4, round(wh[0] * f)), max(4, round(wh[1] * f)))
        window = cv2.resize(window, small, interpolation=cv2.INTER_AREA)
        labels = cv2.resize(labels, small, interpolation=cv2.INTER_NEAREST)
        labels[:1, :] = labels[-1:, :] = cv2.GC_BGD
        labels[:, :1] = labels[:, -1:] = cv2.GC_BGD
    cv2.setRNGSeed(0)  # GrabCut seeds its colour models by k-means++ on OpenCV's global RNG: the same mask every call
    try:
        cv2.grabCut(window, labels, None, np.zeros((1, 65)), np.zeros((1, 65)), int(iters), cv2.GC_INIT_WITH_MASK)
    except cv2.error:  # e.g. a window with no background pixel left to model
        return mask > 0
    fg = ((labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)).astype(np.uint8)
    if fg.shape != rough.shape:
        fg = cv2.resize(fg, wh, interpolation=cv2.INTER_NEAREST)
    out = np.zeros((H, W), bool)
    out[y0:y1, x0:x1] = fg > 0
    return out if out.sum() >= keep_share * rough.sum() else mask > 0


def _fill_holes(binary: np.ndarray) -> np.ndarray:
    """Fill closed regions: flood the background from the border, what it cannot reach is inside."""
    h, w = binary.shape
    padded = np.zeros((h + 2, w + 2), np.uint8)
    padded[1:-1, 1:-1] = binary
    flood = padded.copy()
    cv2.floodFill(flood, np.zeros((h + 4, w + 4), np.uint8), (0, 0), 255)
    inside = cv2.bitwise_not(flood)[1:-1, 1:-1]
    return cv2.bitwise_or(binary, inside)
