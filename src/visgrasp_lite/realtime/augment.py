"""Domain randomisation for the real-time network: turntable images made to look like what a
camera on a hand sees, then put through the same snapshot pipeline as a webcam frame.

The thesis trained its real-time network on ALOI photographs, whose variety a webcam frame
falls inside; the synthetic turntable images are one object on black under studio light.
Each augmentation here is a step of its own, written from what a camera does (not from the
webcam frames' generator, whose rendering code it never calls, so that the real-time test
measures transfer to a camera and not recall of the generator):

``background``  a table and a wall behind the object: procedural textures (plain, value
                noise, grain stripes, tiles) in random colours, a random horizon;
``clutter``     other training objects cut off at the frame's left or right edge;
``lighting``    brightness, white balance, gamma and a light gradient across the frame;
``blur``        Gaussian defocus;
``noise``       Gaussian sensor noise;
``jitter``      distance (scale) and aim (position) off by a random amount.

:func:`training_inputs` makes ``copies`` frames of every turntable image, each from its own
random stream (so the set does not depend on the worker count), passes each through the
snapshot pipeline and the network's preprocessing, and caches the network inputs on disk.
Where the pipeline loses the object (its box overlaps the object's by less than half) the
object's own mask is used instead and counted, so no label is attached to the wrong blob; a
frame whose object jitter moved out of view is dropped.  The ranges are wider than one camera
varies (randomising more widely than the test is the point of domain randomisation); clutter
comes only from library objects that are not among the test objects.
"""

from __future__ import annotations

import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..data.base import GraspDataset
from ..grip.preprocess import Preprocess
from ..hashing import fingerprint
from ..parallel import pool_map, workers
from ..paths import cache_dir, save_npz_atomic
from ..timing import opencv_one_thread
from .snapshot import SnapshotPipeline, SnapshotResult, mask_box  # noqa: F401  (mask_box: part of this module's API)

AUGMENTATIONS = ("background", "clutter", "lighting", "blur", "noise", "jitter")
AUGMENT_VERSION = "1"
_TEXTURES = ("plain", "noise", "grain", "tiles")


def _check(names: tuple[str, ...]) -> tuple[str, ...]:
    bad = [n for n in names if n not in AUGMENTATIONS]
    if bad:
        raise ValueError(f"unknown augmentation(s) {bad}; choose from {', '.join(AUGMENTATIONS)}")
    return tuple(n for n in AUGMENTATIONS if n in names)  # canonical order


def parse_augmentations(spec: str | tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """``"all"``, ``"none"``, ``"all-clutter"`` (all but one), or a comma list of names."""
    if not isinstance(spec, str):
        return _check(tuple(spec))
    spec = spec.strip()
    if spec in ("", "none"):
        return ()
    if spec == "all":
        return AUGMENTATIONS
    if spec.startswith("all-"):
        drop = set(_check(tuple(spec[4:].split("-"))))
        return tuple(n for n in AUGMENTATIONS if n not in drop)
    return _check(tuple(s.strip() for s in spec.split(",") if s.strip()))


def texture(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """A (h, w, 3) float surface in [0, 1]: one of plain, value noise, grain stripes or tiles,
    between two random colours (drawn at half resolution and enlarged: a camera's surfaces are
    smooth at the pixel scale, and it is four times cheaper)."""
    full = (w, h)
    h, w = max(1, (h + 1) // 2), max(1, (w + 1) // 2)
    kind = _TEXTURES[int(rng.integers(len(_TEXTURES)))]
    c1 = rng.uniform(0.1, 0.95, 3)
    c2 = np.clip(c1 * rng.uniform(0.55, 0.95) + rng.normal(0, 0.05, 3), 0, 1)
    yy = np.arange(h, dtype=np.float32)[:, None]
    xx = np.arange(w, dtype=np.float32)[None, :]
    if kind == "plain":
        t = np.zeros((h, w), np.float32)
    elif kind == "noise":
        g = int(rng.integers(3, 24))
        t = cv2.resize(rng.random((g, max(2, g * w // max(h, 1)))).astype(np.float32), (w, h),
                       interpolation=cv2.INTER_CUBIC)
    elif kind == "grain":
        a = rng.uniform(0, np.pi)
        period = rng.uniform(1.5, 12.5)
        warp = cv2.resize(rng.normal(0, 1, (6, 8)).astype(np.float32), (w, h), interpolation=cv2.INTER_CUBIC)
        phase = (xx * np.float32(np.cos(a)) + yy * np.float32(np.sin(a))) * np.float32(2 * np.pi / period)
        t = 0.5 + 0.5 * np.sin(phase + np.float32(rng.uniform(1, 4)) * warp)
    else:  # tiles
        s = rng.uniform(3, 20)
        t = ((np.floor(xx / s) + np.floor(yy / s)) % 2).astype(np.float32)
    t = np.clip(t, 0, 1).astype(np.float32)[..., None]
    c1, c2 = c1.astype(np.float32), c2.astype(np.float32)
    return cv2.resize(c1 + (c2 - c1) * t, full, interpolation=cv2.INTER_LINEAR)


def background(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """A wall above a random horizon and a table below it (sometimes table only)."""
    table = texture(rng, h, w)
    if rng.uniform() < 0.15:
        return table
    row = int(rng.uniform(0.15, 0.65) * h)
    out = table
    out[:row] = texture(rng, row, w) if row > 0 else out[:row]
    return out


def _paste(dst: np.ndarray, src: np.ndarray, mask: np.ndarray, cx: float, cy: float,
           dst_mask: np.ndarray | None = None) -> None:
    """Put ``src`` where ``mask`` is set into ``dst`` with its centre at (cx, cy), clipped."""
    H, W = dst.shape[:2]
    h, w = src.shape[:2]
    x0, y0 = int(round(cx - w / 2)), int(round(cy - h / 2))
    sx0, sy0 = max(0, -x0), max(0, -y0)
    dx0, dy0 = max(0, x0), max(0, y0)
    dx1, dy1 = min(W, x0 + w), min(H, y0 + h)
    if dx1 <= dx0 or dy1 <= dy0:
        return
    m = mask[sy0:sy0 + dy1 - dy0, sx0:sx0 + dx1 - dx0]
    region = dst[dy0:dy1, dx0:dx1]
    region[m] = src[sy0:sy0 + dy1 - dy0, sx0:sx0 + dx1 - dx0][m]
    if dst_mask is not None:
        dst_mask[dy0:dy1, dx0:dx1] |= m


def _zoomed(img: np.ndarray, mask: np.ndarray, z: float) -> tuple[np.ndarray, np.ndarray]:
    size = (max(1, int(round(img.shape[1] * z))), max(1, int(round(img.shape[0] * z))))
    im = cv2.resize(img, size, interpolation=cv2.INTER_AREA if z < 1 else cv2.INTER_LINEAR)
    m = cv2.resize(mask.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0
    return im, m


@dataclass(frozen=True)
class DomainRandomiser:
    """Makes camera-like frames of ``frame_size`` (rows, cols) from turntable images.

    ``zoom`` is how many frame pixels one turntable pixel covers at the nominal distance (the
    inverse of the snapshot pipeline's scaling, so the object keeps its apparent size)."""

    frame_size: tuple[int, int]
    zoom: float
    augmentations: tuple[str, ...] = AUGMENTATIONS
    scale_range: tuple[float, float] = (0.6, 1.6)  # jitter: apparent size, log-uniform (a hand 60 % to 160 %
    #                                                of the nominal distance away: wider than any one camera)
    shift_fraction: float = 0.1  # jitter: aim off by up to this fraction of the frame
    clutter_probability: float = 0.5
    max_clutter: int = 3  # clutter: up to this many other objects, cut off by the frame's left or right edge

    def __post_init__(self) -> None:
        object.__setattr__(self, "augmentations", _check(tuple(self.augmentations)))

    def frame(self, image: np.ndarray, mask: np.ndarray, key: tuple[int, ...],
              clutter: list[tuple[np.ndarray, np.ndarray]] = ()) -> tuple[np.ndarray, np.ndarray]:
        """One frame (uint8 RGB) and the object's mask in it.  Each augmentation draws from its
        own random stream ``key + (its index,)``, so switching one off leaves the others' draws
        as they were (the ablation compares like with like)."""
        aug = set(self.augmentations)
        rng = {name: np.random.default_rng([*key, j]) for j, name in enumerate(AUGMENTATIONS)}
        H, W = self.frame_size
        canvas = background(rng["background"], H, W) if "background" in aug else np.zeros((H, W, 3), np.float32)
        z = self.zoom
        dx = dy = 0.0
        if "jitter" in aug:
            r = rng["jitter"]
            lo, hi = np.log(self.scale_range)
            z *= float(np.exp(r.uniform(lo, hi)))
            dx, dy = r.uniform(-1, 1, 2) * self.shift_fraction * np.array([W, H])
        r = rng["clutter"]
        if "clutter" in aug and len(clutter) and r.uniform() < self.clutter_probability:
            for _ in range(int(r.integers(1, self.max_clutter + 1))):
                cimg, cmask = clutter[int(r.integers(len(clutter)))]
                ci, cm = _zoomed(cimg.astype(np.float32) / 255, cmask, self.zoom * r.uniform(0.5, 1.1))
                x = r.uniform(0.3, 0.6) * W  # its centre this far from the frame's centre, left or right
                _paste(canvas, ci, cm, W / 2 + (x if r.uniform() < 0.5 else -x), H / 2 + r.uniform(-0.25, 0.15) * H)
        oi, om = _zoomed(image.astype(np.float32) / 255, mask, z)
        obj_mask = np.zeros((H, W), bool)
        _paste(canvas, oi, om, W / 2 + dx, H / 2 + dy, obj_mask)
        gamma = 1.0
        if "lighting" in aug:  # brightness and white balance, a light gradient; gamma below
            r = rng["lighting"]
            gain = (r.uniform(0.5, 1.4) * np.exp(r.uniform(-0.15, 0.15, 3))).astype(np.float32)  # exposure, white balance
            a, slope = r.uniform(0, 2 * np.pi), r.uniform(-0.5, 0.5)
            ramp = (1 + slope * ((np.arange(W, dtype=np.float32)[None, :] - W / 2) * np.cos(a)
                                 + (np.arange(H, dtype=np.float32)[:, None] - H / 2) * np.sin(a)) / W).astype(np.float32)
            canvas = canvas * ramp[..., None]  # two steps, the second in place: the same products, 2.5 times faster
            canvas *= gain
            gamma = float(np.exp(r.uniform(-0.3, 0.3)))
        if "blur" in aug and rng["blur"].uniform() < 0.8:  # defocus or motion: up to 2.5 px
            canvas = cv2.GaussianBlur(canvas.astype(np.float32), (0, 0), float(rng["blur"].uniform(0.3, 2.5)))
        if "noise" in aug:  # sensor noise up to 5 % of the range
            r = rng["noise"]
            canvas = canvas + r.standard_normal(canvas.shape, dtype=np.float32) * np.float32(r.uniform(0.0, 0.05))
        out = np.clip(canvas * 255 + 0.5, 0, 255).astype(np.uint8)
        if gamma != 1.0:
            out = cv2.LUT(out, np.clip(255 * (np.arange(256) / 255) ** gamma + 0.5, 0, 255).astype(np.uint8))
        return out, obj_mask


def box_overlap(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> float:
    """Intersection over union of two (x, y, w, h) boxes."""
    ix = max(0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def box_found(snap: SnapshotResult, mask: np.ndarray, overlap: float = 0.5) -> bool:
    """Whether a snapshot's box overlaps the object's own (``mask``) by at least ``overlap`` (IoU)."""
    box = mask_box(mask)
    return bool(snap.found and box is not None and box_overlap(snap.bbox, box) >= overlap)


def snapshot_input(frame: np.ndarray, mask: np.ndarray, pipeline: SnapshotPipeline,
                   prep: Preprocess) -> tuple[np.ndarray | None, bool]:
    """The network's input for a frame with a known object mask: the pipeline's snapshot when its
    box overlaps the object's by at least half, else the object cut out by its own mask; and
    whether the pipeline's snapshot was used.  None when the object is not in the frame at all
    (jitter moved it out): such a frame carries no label and is dropped."""
    if not mask.any():
        return None, False
    snap = pipeline(frame)
    if box_found(snap, mask):
        return prep(snap.image)[0], True
    return prep(pipeline.cut_out(frame, mask))[0], False


@dataclass
class AugmentedInputs:
    """Network inputs made by domain randomisation: ``X`` (N, 1, rows, cols) float16,
    ``source`` the turntable image each came from, ``by_pipeline`` whether the snapshot
    pipeline found the object (else its own mask was used)."""

    X: np.ndarray
    source: np.ndarray
    by_pipeline: np.ndarray
    augmentations: tuple[str, ...]
    copies: int
    meta: dict[str, Any] = field(default_factory=dict)

    def of(self, images: np.ndarray) -> np.ndarray:
        """Rows whose source is among turntable ``images`` (indices)."""
        return np.flatnonzero(np.isin(self.source, images))


@dataclass(frozen=True)
class _Chunk:
    """One worker's share: the copies of some turntable images."""

    randomiser: DomainRandomiser
    pipeline: SnapshotPipeline
    prep: Preprocess
    images: np.ndarray
    masks: np.ndarray
    index: np.ndarray  # the images' indices in the turntable set (their random streams)
    clutter_images: np.ndarray
    clutter_masks: np.ndarray
    seed: int
    copies: int


def _make_chunk(job: _Chunk) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Worker: inputs, pipeline-found flags and source indices of a chunk's frames."""
    clutter = list(zip(job.clutter_images, job.clutter_masks))
    rows, cols = job.prep.size
    xs, used, src = [], [], []
    with opencv_one_thread():  # the same frames on every run (the workers give the parallelism)
        for img, m, i in zip(job.images, job.masks, job.index):
            for c in range(job.copies):
                frame, fm = job.randomiser.frame(img, m, (job.seed, 4242, int(i), c), clutter)
                x, ok = snapshot_input(frame, fm, job.pipeline, job.prep)
                if x is None:
                    continue
                xs.append(x.astype(np.float16))
                used.append(ok)
                src.append(int(i))
    X = np.stack(xs) if xs else np.zeros((0, 1, rows, cols), np.float16)
    return X, np.array(used, bool), np.array(src, int)


def training_inputs(tt: GraspDataset, randomiser: DomainRandomiser, pipeline: SnapshotPipeline, prep: Preprocess,
                    copies: int, seed: int, progress: bool = True, n_jobs: int | None = None,
                    cache: bool = True, view_step: int = 1, clutter: np.ndarray | None = None) -> AugmentedInputs:
    """``copies`` randomised frames of every ``view_step``-th image of ``tt`` through the pipeline
    and ``prep``, with clutter cut from the images ``clutter`` (indices; default all), cached
    under the cache folder by a hash of the data, the settings, the seed and the code of this
    module, the pipeline and the preprocessing.  Frames whose object jitter moved out of view
    are dropped (counted in ``meta["dropped"]``)."""
    if tt.masks is None:
        raise ValueError(f"{tt.name} has no object masks: domain randomisation needs them to cut the objects out")
    # the images and masks, not the labels: a set relabelled with five grips reuses the frames
    code = [Path(sys.modules[m].__file__).read_bytes()
            for m in (__name__, SnapshotPipeline.__module__, Preprocess.__module__)]
    clutter = np.arange(len(tt)) if clutter is None else np.asarray(clutter, int)
    # the images and masks, not the labels: a set relabelled with five grips reuses the frames
    key = fingerprint("augment", tt.name, tt.images.tobytes(), tt.masks.tobytes(), list(map(str, tt.image_ids)),
                      asdict(randomiser), asdict(pipeline), asdict(prep), copies, int(view_step), clutter.tobytes(),
                      int(seed), AUGMENT_VERSION, *code)
    path = Path(cache_dir()) / f"augmented-{key}.npz"
    names = randomiser.augmentations
    if cache and path.exists():
        try:
            with np.load(path, allow_pickle=False) as z:
                return AugmentedInputs(z["X"], z["source"], z["by_pipeline"], names, copies,
                                       {"cache": str(path), "dropped": int(z["dropped"])})
        except Exception:  # a damaged cache file is rebuilt
            pass
    index = np.arange(0, len(tt), max(1, int(view_step)))
    n = len(index)
    if copies <= 0 or n == 0:
        rows, cols = prep.size
        return AugmentedInputs(np.zeros((0, 1, rows, cols), np.float16), np.zeros(0, int), np.zeros(0, bool),
                               names, copies)
    rng = np.random.default_rng([seed, 4243])
    pool = rng.choice(clutter, size=min(len(clutter), 64), replace=False) if len(clutter) else clutter
    chunk = 64
    jobs = [_Chunk(randomiser, pipeline, prep, tt.images[index[s:s + chunk]], tt.masks[index[s:s + chunk]],
                   index[s:s + chunk], tt.images[pool], tt.masks[pool], int(seed), int(copies))
            for s in range(0, n, chunk)]
    parts = pool_map(_make_chunk, jobs, workers(n_jobs) if n * copies >= 500 else 1, progress, "domain-randomised frames")
    X = np.concatenate([p[0] for p in parts])
    used = np.concatenate([p[1] for p in parts])
    source = np.concatenate([p[2] for p in parts])
    dropped = n * copies - len(X)
    out = AugmentedInputs(X, source, used, names, copies, {"dropped": dropped})
    if cache:
        save_npz_atomic(path, {"X": X, "source": source, "by_pipeline": used, "dropped": np.array(dropped)})
        out.meta["cache"] = str(path)
    return out
