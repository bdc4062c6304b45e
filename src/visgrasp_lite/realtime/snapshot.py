"""The real-time snapshot pipeline of thesis Fig 3.11, in OpenCV.

grey -> Sobel edges -> dilation -> hole filling -> erosion and noise filtering -> the mask
applied to the image -> the object moved to the lower centre -> downsampling.  With several
blobs the **largest that does not touch the frame's edge** is kept (the object the user aims
at is inside the view; a table edge or horizon crosses it), or the largest of all when every
blob touches the edge; an empty frame gives ``found = False`` and no image.
"""

from __future__ import annotations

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


@dataclass(frozen=True)
class SnapshotPipeline:
    """Parameters of the Fig 3.11 pipeline.

    ``edge_threshold`` is a fraction of the frame's largest Sobel magnitude; ``scale`` is how
    many frame pixels make one output pixel before the final resize (so that objects keep the
    apparent size of the training images); ``base_row`` is where the object's bottom goes in
    the output, as a fraction of its height (the lower centre)."""

    edge_threshold: float = 0.18
    blur_sigma: float = 1.5  # smooths table texture before the edges
    line_fraction: float = 0.5  # edge rows or columns longer than this fraction of the frame (a horizon) are dropped
    dilate: int = 5
    erode: int = 5
    min_area_fraction: float = 0.002
    out_size: int = 128
    scale: float = 1.0
    base_row: float = 0.73

    def __call__(self, frame: np.ndarray) -> SnapshotResult:
        if frame is None or frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(f"expected an RGB frame (H, W, 3), got {None if frame is None else frame.shape}")
        st: dict[str, np.ndarray] = {"original": frame}
        grey = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
        st["grey"] = grey
        smooth = cv2.GaussianBlur(grey, (0, 0), self.blur_sigma) if self.blur_sigma > 0 else grey
        gx = cv2.Sobel(smooth, cv2.CV_32F, 1, 0, ksize=3)
        gy = cv2.Sobel(smooth, cv2.CV_32F, 0, 1, ksize=3)
        mag = cv2.magnitude(gx, gy)
        peak = float(mag.max())
        if peak <= 1e-6:
            return SnapshotResult(False, st, reason="empty frame: no edges")
        edges = (mag > self.edge_threshold * peak).astype(np.uint8) * 255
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
        H, W = er.shape
        inside = [i for i in blobs if stats[i, 0] > 0 and stats[i, 1] > 0 and stats[i, 0] + stats[i, 2] < W
                  and stats[i, 1] + stats[i, 3] < H]
        keep = max(inside or blobs, key=lambda i: stats[i, cv2.CC_STAT_AREA])
        mask = lab == keep
        st["eroded"] = (mask * 255).astype(np.uint8)
        masked = frame * mask[..., None]
        st["masked"] = masked
        x, y, w, h = (int(v) for v in stats[keep, :4])
        out = self._recentre(masked, (x, y, w, h))
        st["recentred"] = out
        return SnapshotResult(True, st, mask, (x, y, w, h), out)

    def _recentre(self, masked: np.ndarray, bbox: tuple[int, int, int, int]) -> np.ndarray:
        """Cut a window of ``out_size * scale`` frame pixels that puts the object's bottom centre
        at the lower centre, and resize it to ``out_size``."""
        x, y, w, h = bbox
        win = int(round(self.out_size * self.scale))
        cx, bottom = x + w / 2, y + h
        x0 = int(round(cx - win / 2))
        y0 = int(round(bottom - self.base_row * win))
        canvas = np.zeros((win, win, 3), masked.dtype)
        H, W = masked.shape[:2]
        sx0, sy0, sx1, sy1 = max(0, x0), max(0, y0), min(W, x0 + win), min(H, y0 + win)
        if sx1 > sx0 and sy1 > sy0:
            canvas[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0] = masked[sy0:sy1, sx0:sx1]
        return cv2.resize(canvas, (self.out_size, self.out_size), interpolation=cv2.INTER_AREA)


def _fill_holes(binary: np.ndarray) -> np.ndarray:
    """Fill closed regions: flood the background from the border, what it cannot reach is inside."""
    h, w = binary.shape
    padded = np.zeros((h + 2, w + 2), np.uint8)
    padded[1:-1, 1:-1] = binary
    flood = padded.copy()
    cv2.floodFill(flood, np.zeros((h + 4, w + 4), np.uint8), (0, 0), 255)
    inside = cv2.bitwise_not(flood)[1:-1, 1:-1]
    return cv2.bitwise_or(binary, inside)
