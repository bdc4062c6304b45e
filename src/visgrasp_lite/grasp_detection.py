"""Grasp detection with belief maps and the multi-hypothesis FCRN (thesis 4.3 to 4.5).

Steps, one function each: find the object from depth and crop around it (never from the
ground-truth rectangles, so a test image's crop does not leak its answer); augment image and
rectangles together (4.4.2); train the FCRN with the L2 map loss (M = 1: the largest-area
ground truth, or a random one as in 4.5.3) or the soft hindsight meta-loss (M > 1, one ground
truth drawn at random per sample and step); rank the M maps by a Gaussian-mixture fit and
decode the best into a rectangle; score with the Cornell metric (top-ranked, and the lower and
upper limits of Table 4.2).
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import cv2
import numpy as np
import torch
from tqdm.auto import tqdm

from . import splits as splitting
from .beliefmap import BeliefMapCodec
from .config import Config, FCRNConfig
from .data import load_dataset
from .data.base import GraspDataset
from .experiments import Outcome, experiment
from .grasp import GraspRectangle, cornell_match, rectangles_from_array
from .models.fcrn import FCRN, meta_loss
from .models.pretrained import LITE_MEAN, LITE_STD
from .ranking import rank_by_consistency, rank_hypotheses

CROP_FRACTION = 350 / 640  # the thesis crops 350 x 350 of Cornell's 640 x 480 around the object

THESIS_T41 = {"image": {"M1": 83.3, "M5": 91.1, "M10": 91.5}, "object": {"M1": 81.0, "M5": 90.6, "M10": 90.1},
              "shape": {"M1": 73.7, "M5": 85.3, "M10": 86.2}}
THESIS_T42 = {"lower": {"image": {"M5": 80.0, "M10": 76.5}, "object": {"M5": 77.4, "M10": 73.3}, "shape": {"M5": 75.0, "M10": 72.1}},
              "upper": {"image": {"M5": 98.0, "M10": 99.2}, "object": {"M5": 98.5, "M10": 98.4}, "shape": {"M5": 96.3, "M10": 99.1}}}
PEERS_T41 = {"Jiang et al. 2011": (60.5, 58.3), "Lenz et al. 2015": (73.9, 75.6), "Wang et al. 2016": (85.3, None),
             "Redmon and Angelova 2015": (88.0, 87.1), "Asif et al. 2017": (88.2, 87.5), "Kumra and Kanan 2017 (RGB-D)": (89.2, 89.0),
             "Guo et al. 2017": (93.2, 89.1), "Kumra and Kanan 2017 (RGB)": (88.8, 87.7)}


def _as_bool(v: Any) -> bool:
    """A flag from Python or from ``--param k=v`` text."""
    if isinstance(v, str):
        if v.strip().lower() not in ("1", "0", "true", "false", "yes", "no"):
            raise ValueError(f"expected a true/false flag, got {v!r}")
        return v.strip().lower() in ("1", "true", "yes")
    return bool(v)


def object_centre(depth: np.ndarray | None, shape: tuple[int, int]) -> tuple[float, float]:
    """The object's centre from depth alone: pixels at least 1 cm nearer than their row's median
    (the table) are the object.  Falls back to the image centre without depth or object."""
    h, w = shape
    if depth is None or not (depth > 0).any():
        return w / 2, h / 2
    d = np.where(depth > 0, depth, np.nan)
    table = np.nanmedian(d, axis=1, keepdims=True)
    obj = (d < table - 0.01) & np.isfinite(d)
    n, lab, stats, cents = cv2.connectedComponentsWithStats(obj.astype(np.uint8))
    if n <= 1:
        return w / 2, h / 2
    big = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return float(cents[big][0]), float(cents[big][1])


def crop(image: np.ndarray, rects: np.ndarray, centre: tuple[float, float], out: int) -> tuple[np.ndarray, np.ndarray]:
    """A square of ``CROP_FRACTION`` of the image width around ``centre``, resized to ``out``;
    rectangles (k, 4, 2) moved into the crop's pixel coordinates."""
    side = CROP_FRACTION * image.shape[1]
    s = out / side
    M = np.array([[s, 0, out / 2 - s * centre[0]], [0, s, out / 2 - s * centre[1]]], np.float32)
    img = cv2.warpAffine(image, M, (out, out), flags=cv2.INTER_AREA, borderMode=cv2.BORDER_REPLICATE)
    return img, transform_rects(rects, M)


def transform_rects(rects: np.ndarray, M: np.ndarray) -> np.ndarray:
    r = np.asarray(rects, np.float32).reshape(-1, 4, 2)
    return (r @ M[:, :2].T + M[:, 2]).astype(np.float32)


def augment(image: np.ndarray, rects: np.ndarray, rng: np.random.Generator, translate_px: float) -> tuple[np.ndarray, np.ndarray]:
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


def to_tensor(images: np.ndarray) -> torch.Tensor:
    x = (np.asarray(images, np.float32) - LITE_MEAN) / LITE_STD
    return torch.from_numpy(x.transpose(0, 3, 1, 2).copy())


@dataclass
class Prepared:
    """Crops (N, S, S, 3) and their rectangles in crop pixels, per image."""

    images: np.ndarray
    rects: list[np.ndarray]
    ids: np.ndarray


def prepare(ds: GraspDataset, size: int) -> Prepared:
    imgs, rects = [], []
    for i in range(len(ds)):
        c = object_centre(None if ds.depth is None else ds.depth[i], ds.images.shape[1:3])
        im, r = crop(ds.images[i], ds.rectangles[i], c, size)
        imgs.append(im)
        rects.append(r)
    return Prepared(np.stack(imgs), rects, ds.image_ids)


def largest(rects: np.ndarray) -> int:
    return int(np.argmax([GraspRectangle.from_corners(r).area for r in rects]))


def map_codec(cfg: FCRNConfig) -> BeliefMapCodec:
    """The belief-map codec of a config: maps at half the crop's resolution."""
    return BeliefMapCodec((cfg.input_size // 2, cfg.input_size // 2))


def build_fcrn(cfg: FCRNConfig, hypotheses: int, pretrained: bool = True) -> FCRN:
    """The FCRN a config describes, with M = ``hypotheses`` output maps."""
    return FCRN(hypotheses, cfg.encoder, pretrained=pretrained, skips=cfg.skips, width=cfg.decoder_width)


def train_fcrn(data: Prepared, idx: np.ndarray, cfg: FCRNConfig, hypotheses: int, seed: int, progress: bool = True,
               random_gt: bool = False, pretrained: bool = True) -> FCRN:
    """Train one FCRN on the images ``idx`` with Adam (the thesis used SGD; Adam needs far fewer steps).

    Each step draws, per sample, the largest-area ground truth (M = 1) or a random one (M > 1,
    or ``random_gt``), augments image and rectangles together when ``cfg.augment``, and
    minimises the meta-loss (Eq 4.4, the L2 loss of Eq 4.2 for M = 1)."""
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    model = build_fcrn(cfg, hypotheses, pretrained)
    if cfg.freeze_encoder:
        model.encoder.requires_grad_(False)
    codec = map_codec(cfg)
    opt = torch.optim.Adam([q for q in model.parameters() if q.requires_grad], lr=cfg.lr)
    translate = 20 * cfg.input_size / 350
    idx = np.array([i for i in idx if len(data.rects[i])])
    bar = tqdm(range(cfg.epochs), desc=f"FCRN M={hypotheses}", disable=not progress, leave=False)
    for _ in bar:
        model.train()
        if cfg.freeze_encoder:
            model.encoder.eval()  # frozen batch-norm statistics too
        order = rng.permutation(idx)
        losses = []
        for s in range(0, len(order), cfg.batch_size):
            batch, targets = [], []
            for i in order[s:s + cfg.batch_size]:
                img, r = data.images[i], data.rects[i]
                if cfg.augment:
                    img2, r2 = augment(img, r, rng, translate)
                    if len(r2):
                        img, r = img2, r2
                k = int(rng.integers(len(r))) if (hypotheses > 1 or random_gt) else largest(r)
                batch.append(img)
                targets.append(codec.encode(GraspRectangle.from_corners(r[k] / 2)))  # maps at half resolution
            pred = model(to_tensor(np.stack(batch)))
            loss = meta_loss(pred, torch.from_numpy(np.stack(targets)), fg_weight=cfg.fg_weight)
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(loss.item())
        bar.set_postfix(loss=f"{np.mean(losses):.2f}")
    model.eval()
    return model


@torch.no_grad()
def predict(model: FCRN, images: np.ndarray) -> tuple[np.ndarray, float]:
    """Maps (N, M, S/2, S/2) and the network's ms per image."""
    model.eval()
    t = time.perf_counter()
    out = torch.cat([model(to_tensor(images[i:i + 8])) for i in range(0, len(images), 8)]).numpy()
    return out, 1000 * (time.perf_counter() - t) / max(1, len(images))


def evaluate(model: FCRN, data: Prepared, idx: np.ndarray, codec: BeliefMapCodec) -> dict[str, Any]:
    """Cornell metric on the top-ranked hypothesis, and the lower (all) and upper (any) limits.

    ``accuracy_top_consistency`` scores the top hypothesis of :func:`rank_by_consistency`, this
    book's alternative ranking.  ``accuracy_ceiling`` is the share of images with a ground truth that survives its own round
    trip through a belief map of this size: no network can beat it."""
    maps, net_ms = predict(model, data.images[idx])
    top, lower, upper, ceiling, consistent, t_rank, t_conv, per = [], [], [], [], [], 0.0, 0.0, []
    for k, i in enumerate(idx):
        truths = rectangles_from_array(data.rects[i] / 2)
        ceiling.append(any((d := codec.decode(codec.encode(t))) is not None and cornell_match(d, truths) for t in truths))
        t0 = time.perf_counter()
        decoded = [codec.decode(m) for m in maps[k]]
        t1 = time.perf_counter()
        order, _ = rank_hypotheses(maps[k], [d is not None for d in decoded])
        t2 = time.perf_counter()
        t_conv += t1 - t0
        t_rank += t2 - t1
        ok = [d is not None and cornell_match(d, truths) for d in decoded]
        top.append(ok[order[0]]); lower.append(all(ok)); upper.append(any(ok))
        consistent.append(ok[rank_by_consistency(maps[k], codec, decoded)[0]])
        per.append({"image": str(data.ids[i]), "order": order.tolist(), "ok": ok,
                    "rects": [None if d is None else d.points.tolist() for d in decoded]})
    n = max(1, len(idx))
    return {"accuracy_top": 100 * float(np.mean(top)), "accuracy_lower": 100 * float(np.mean(lower)),
            "accuracy_upper": 100 * float(np.mean(upper)), "images": len(idx),
            "accuracy_ceiling": 100 * float(np.mean(ceiling)),
            "accuracy_top_consistency": 100 * float(np.mean(consistent)),
            "ms_per_image": {"network": net_ms, "ranking": 1000 * t_rank / n, "conversion": 1000 * t_conv / n,
                             "total": net_ms + 1000 * (t_rank + t_conv) / n}, "_per_image": per, "_maps": maps}


def grasp_splits(ds: GraspDataset, kind: str, cfg: FCRNConfig, seed: int) -> splitting.Splits:
    """Image-wise and object-wise 5-fold, or the two between-shape folds (4.4.3); ``cfg.folds`` are evaluated."""
    if kind == "shape":
        s = splitting.between_shape(ds, seed=seed)
    else:
        s = splitting.make_splits(ds, "image" if kind == "image" else "object", k=5, seed=seed)
    return splitting.Splits(s.kind, s.seed, s.folds[:max(1, cfg.folds)], s.dataset_fingerprint)


def save_model(model: FCRN, path: str | os.PathLike, cfg: FCRNConfig) -> Path:
    """State dict plus the config that built it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": model.state_dict(), "hypotheses": model.hypotheses, "fcrn": asdict(cfg)}, path)
    return path


def load_model(path: str | os.PathLike) -> tuple[FCRN, FCRNConfig]:
    """The network and the config it was built with, from :func:`save_model`'s file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such model file")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=False)
        cfg = FCRNConfig(**{**blob["fcrn"], "hypotheses": tuple(blob["fcrn"]["hypotheses"])})
    except Exception as exc:  # any failure means the file is not one of ours
        raise ValueError(f"{path}: not an FCRN model saved by visgrasp_lite ({exc})") from exc
    model = build_fcrn(cfg, blob["hypotheses"], pretrained=False)
    model.load_state_dict(blob["state_dict"])
    return model.eval(), cfg


def predict_grasps(model: FCRN, cfg: FCRNConfig, image: np.ndarray, depth: np.ndarray | None = None) -> list[dict]:
    """Ranked rectangles (best first) in the original image's pixels for one RGB image."""
    centre = object_centre(depth, image.shape[:2])
    img, _ = crop(image, np.zeros((0, 4, 2)), centre, cfg.input_size)
    maps, _ = predict(model, img[None])
    codec = map_codec(cfg)
    decoded = [codec.decode(m) for m in maps[0]]
    order, fits = rank_hypotheses(maps[0], [d is not None for d in decoded])
    side = CROP_FRACTION * image.shape[1]
    s = cfg.input_size / side
    out = []
    for rank, m in enumerate(order):
        r = decoded[m]
        pts = None
        if r is not None:  # map pixels -> crop pixels (x2) -> image pixels
            crop_pts = r.points * 2
            pts = ((crop_pts - np.array([cfg.input_size / 2, cfg.input_size / 2])) / s + np.array(centre)).tolist()
        out.append({"rank": rank, "hypothesis": int(m), "log_likelihood": fits[m].log_likelihood, "corners": pts})
    return out


@experiment("fcrn", "grasp belief maps with the multi-hypothesis FCRN: Tables 4.1 and 4.2",
            datasets=("synthetic", "cornell"))
def fcrn(config: Config, dataset: str, data: Mapping[str, Any], progress: bool = True,
         hypotheses: Any = None, split: Any = None, random_gt: bool = False, skips: bool | None = None,
         save_model_to: str | None = None) -> Outcome:
    """Metrics per split and M: ``accuracy_top``, ``accuracy_lower``, ``accuracy_upper``, ``ms_per_image``.

    ``skips`` overrides the profile's choice of long skip connections (the 4.5.4 ablation)."""
    fc = config.fcrn if skips is None else replace(config.fcrn, skips=_as_bool(skips))
    ds = load_dataset("synthetic-scenes" if dataset == "synthetic" else "cornell", config, data, progress=progress)
    hyps = [int(h) for h in (hypotheses if isinstance(hypotheses, (list, tuple)) else [hypotheses])] if hypotheses else list(fc.hypotheses)
    kinds = split if isinstance(split, (list, tuple)) else [split] if split else (["image", "shape"] if dataset == "synthetic" else ["image"])
    prep = prepare(ds, fc.input_size)
    codec = map_codec(fc)
    metrics: dict[str, Any] = {}
    artifacts: dict[str, Any] = {"dataset": ds, "prepared": prep, "cells": {}}
    for kind in kinds:
        folds = grasp_splits(ds, kind, fc, config.seed)
        metrics[kind] = {}
        for m in hyps:
            cells = []
            for f in folds:
                model = train_fcrn(prep, f.train, fc, m, config.seed + f.index, progress, random_gt=_as_bool(random_gt))
                cells.append(evaluate(model, prep, f.test, codec))
                artifacts["cells"][(kind, m, f.index)] = {"model": model, "test": f.test, **cells[-1]}
                if save_model_to and kind == kinds[0] and f.index == 0 and m == hyps[-1]:
                    save_model(model, save_model_to, fc)
            keys = ("accuracy_top", "accuracy_lower", "accuracy_upper", "accuracy_ceiling", "accuracy_top_consistency")
            agg = {k: float(np.mean([c[k] for c in cells])) for k in keys}
            agg["ms_per_image"] = {k: float(np.mean([c["ms_per_image"][k] for c in cells])) for k in cells[0]["ms_per_image"]}
            agg["folds"] = len(cells)
            agg["test_images"] = int(sum(c["images"] for c in cells))
            metrics[kind][f"M{m}"] = agg
    metrics["protocol"] = {**asdict(fc), "map_size": fc.input_size // 2, "optimiser": f"Adam lr {fc.lr}",
                           "random_gt": _as_bool(random_gt), "images": len(ds)}
    thesis = {kind: {f"M{m}": {"accuracy_top": THESIS_T41[kind].get(f"M{m}"),
                               **({"accuracy_lower": THESIS_T42["lower"][kind][f"M{m}"],
                                   "accuracy_upper": THESIS_T42["upper"][kind][f"M{m}"]} if m > 1 and f"M{m}" in THESIS_T42["lower"][kind] else {})}
                      for m in hyps} for kind in kinds}
    for kind in kinds:
        for m in hyps:
            thesis[kind][f"M{m}"]["ms_per_image"] = {"total": 56.0}
    return Outcome(metrics=metrics, thesis=thesis, data_fingerprint=ds.fingerprint(), artifacts=artifacts)
