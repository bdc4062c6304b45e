"""Scoring a grasp detector (thesis 4.4.3 to 4.5): the folds, the Cornell metric on the
top-ranked hypothesis, the lower and upper limits of Table 4.2, and the time per image."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import FCRNConfig
from ..data import splits as splitting
from ..data.base import GraspDataset
from ..timing import Stopwatch, median_ms
from .detector import GraspDetector, Prepared, largest
from .geometry import GraspRectangle, cornell_match, rectangles_from_array
from .ranking import rank_by_consistency

METRIC_KEYS = ("accuracy_top", "accuracy_lower", "accuracy_upper", "accuracy_mean_hypothesis",
               "accuracy_mean_decodable", "accuracy_ceiling", "accuracy_top_consistency")


def grasp_splits(ds: GraspDataset, kind: str, cfg: FCRNConfig, seed: int) -> splitting.Splits:
    """Image-wise and object-wise 5-fold, or the two between-shape folds (4.4.3); the first
    ``cfg.folds`` are evaluated."""
    if kind == "shape":
        s = splitting.between_shape(ds, seed=seed)
    else:
        s = splitting.make_splits(ds, "image" if kind == "image" else "object", k=5, seed=seed)
    return s.head(cfg.folds)


@dataclass
class ImageResult:
    """One test image: the ranking of its M maps (best first), whether each map's rectangle
    passes the metric, and the rectangles (crop pixels; None for a deformed map)."""

    image: str
    order: list[int]
    ok: list[bool]
    rects: list[GraspRectangle | None]


@dataclass
class CellResult:
    """One (split, M, fold) cell: its metrics, per-image results, the maps and the test indices."""

    metrics: dict[str, Any]
    per_image: list[ImageResult]
    maps: np.ndarray
    test: np.ndarray
    detector: GraspDetector | None = field(default=None, repr=False)


def evaluate(detector: GraspDetector, data: Prepared, idx: np.ndarray, timing_images: int) -> CellResult:
    """The Cornell metric on the top-ranked hypothesis (Table 4.1), and, over the M hypotheses:
    all right (``accuracy_lower``), any right (``accuracy_upper``), and the mean success of a
    hypothesis (``accuracy_mean_hypothesis``: what picking one at random would score; deformed
    maps count as misses); ``accuracy_mean_decodable`` is the same over the maps that decode to
    a rectangle (what picking one of those at random would score: the baseline of the ranking,
    which already puts deformed maps last).

    ``accuracy_top_consistency`` scores the top hypothesis of
    :func:`~visgrasp_lite.grasp.ranking.rank_by_consistency`, this book's alternative ranking.
    ``accuracy_ceiling`` is the share of images with a ground truth that survives its own round
    trip through a belief map of this size: no network can beat it.

    ``ms_per_image``: ``network`` is one image at a time (a user's snapshot; median over the
    first ``timing_images`` test crops, the profile's ``fcrn.timing_images``), ``network_batched`` the per-image time in batches of 8,
    then the ranking and the conversion to rectangles; ``total`` adds the first three.  With
    ``timing_images=0`` (a scoring that reads only accuracies: the training crops', the recipe
    rows') no image is timed alone, and ``network`` and ``total`` are None; nor is the batch
    (``network_batched`` is None): the maps come from :meth:`GraspDetector.scoring_maps`, which
    decodes the encoder's features of these crops kept in ``data``, and a single map's (M = 1)
    mixture is not fitted, as it has nothing to be ranked against (a timed scoring fits it, as
    :meth:`GraspDetector.predict` does, so that the ranking time is what a user's image costs)."""
    codec = detector.codec
    sw = Stopwatch()
    if timing_images > 0:
        with sw("network_batched"):
            maps = detector.predict_maps(data.images[idx])
    else:  # accuracies only: the encoder's features of these crops computed once for every network scored on them
        maps = detector.scoring_maps(data, idx)
    probe = data.images[idx[:max(0, timing_images)]]
    single = [median_ms(lambda im=im: detector.predict_maps(im[None]), repeats=3, warmup=1) for im in probe]
    top, lower, upper, mean_h, mean_d, ceiling, consistent, per = [], [], [], [], [], [], [], []
    for k, i in enumerate(idx):
        truths = rectangles_from_array(data.rects[i])
        ceiling.append(any((d := codec.decode_crop(codec.encode_crop(t))) is not None and cornell_match(d, truths)
                           for t in truths))
        order, _, decoded = detector.rank(maps[k], sw, fit_single=timing_images > 0)
        ok = [d is not None and cornell_match(d, truths) for d in decoded]
        top.append(ok[order[0]])
        lower.append(all(ok))
        upper.append(any(ok))
        mean_h.append(np.mean(ok))
        usable = [o for o, d in zip(ok, decoded) if d is not None]
        mean_d.append(np.mean(usable) if usable else 0.0)
        consistent.append(ok[rank_by_consistency(maps[k], codec, [None if d is None else codec.to_map(d) for d in decoded])[0]])
        per.append(ImageResult(str(data.ids[i]), order.tolist(), ok, decoded))
    n = max(1, len(idx))
    ms = sw.per(n)
    net = float(np.median(single)) if single else None
    metrics = {"accuracy_top": 100 * float(np.mean(top)), "accuracy_lower": 100 * float(np.mean(lower)),
               "accuracy_upper": 100 * float(np.mean(upper)), "accuracy_mean_hypothesis": 100 * float(np.mean(mean_h)),
               "accuracy_mean_decodable": 100 * float(np.mean(mean_d)),
               "images": len(idx), "accuracy_ceiling": 100 * float(np.mean(ceiling)),
               "accuracy_top_consistency": 100 * float(np.mean(consistent)),
               "ms_per_image": {"network": net, "network_batched": ms.get("network_batched"), "ranking": ms["ranking"],
                                "conversion": ms["conversion"],
                                "total": None if net is None else net + ms["ranking"] + ms["conversion"]}}
    return CellResult(metrics, per, maps, np.asarray(idx), detector)


def aggregate(cells: list[CellResult]) -> dict[str, Any]:
    """Mean of each metric over folds, with the spread (standard deviation) of the top accuracy."""
    agg: dict[str, Any] = {k: float(np.mean([c.metrics[k] for c in cells])) for k in METRIC_KEYS}
    agg["accuracy_top_std"] = float(np.std([c.metrics["accuracy_top"] for c in cells], ddof=1)) if len(cells) > 1 else None
    agg["ms_per_image"] = {k: _mean_of_timed([c.metrics["ms_per_image"][k] for c in cells])
                           for k in cells[0].metrics["ms_per_image"]}
    agg["accuracy_top_folds"] = [c.metrics["accuracy_top"] for c in cells]
    agg["folds"] = len(cells)
    agg["test_images"] = int(sum(c.metrics["images"] for c in cells))
    return agg


def _mean_of_timed(values: list[float | None]) -> float | None:
    """The mean of the folds' times, over the folds that timed it (``evaluate(...,
    timing_images=0)`` leaves the one-image times None); None when no fold did."""
    timed = [v for v in values if v is not None]
    return float(np.mean(timed)) if timed else None


def per_family(cells: list[CellResult], families: np.ndarray | None,
               rects: list[np.ndarray]) -> dict[str, dict[str, float]] | None:
    """Where the accuracy of one (split, M) is lost: per shape family, pooled over the cells'
    test images, the top-ranked hypothesis's accuracy (``accuracy_top``), any hypothesis right
    (``accuracy_upper``), the share whose top map decodes to no rectangle (``top_deformed``),
    the test images, the mean ground truths per image, and the largest ground truth's median
    opening and plate in crop pixels (``rects``: the crops' rectangles, as ``Prepared.rects``):
    the rectangle the M = 1 network is trained on (4.4.2).  None without families, or with one."""
    if families is None or len(set(families.tolist())) < 2:
        return None
    rows: dict[str, list[tuple[bool, bool, bool, int, float, float]]] = {}
    for cell in cells:
        for k, i in enumerate(cell.test):
            res = cell.per_image[k]
            top = res.order[0]
            gts = rects[int(i)]
            big = GraspRectangle.from_corners(gts[largest(gts)]) if len(gts) else None
            rows.setdefault(str(families[int(i)]), []).append(
                (bool(res.ok[top]), bool(any(res.ok)), res.rects[top] is None, len(gts),
                 big.width if big else np.nan, big.height if big else np.nan))
    out = {}
    for fam, v in sorted(rows.items()):
        a = np.array(v, float)
        out[fam] = {"accuracy_top": float(100 * a[:, 0].mean()), "accuracy_upper": float(100 * a[:, 1].mean()),
                    "top_deformed": float(100 * a[:, 2].mean()), "images": int(len(a)),
                    "ground_truths": float(a[:, 3].mean()), "opening_px": float(np.nanmedian(a[:, 4])),
                    "plate_px": float(np.nanmedian(a[:, 5]))}
    return out
