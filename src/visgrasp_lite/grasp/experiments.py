"""The grasp-detection experiments: ``fcrn`` (Tables 4.1 and 4.2, 4.5.3) and ``fcrn-recipe``
(what the CPU profiles' training recipe buys, measured)."""

from __future__ import annotations

import time
from dataclasses import asdict, replace
from typing import Any

import numpy as np
import torch

from ..data import load_dataset
from ..models.pretrained import normalize
from ..registry import Context, Outcome, Param, experiment
from ..timing import median_ms
from ..training import make_optimizer, step
from . import thesis
from .detector import GraspDetector, build_fcrn, largest, prepare, train_settings
from .evaluation import CellResult, aggregate, evaluate, grasp_splits
from .geometry import GraspRectangle, cornell_match, rectangles_from_array
from .loss import meta_loss

SPLITS = ("image", "object", "shape")


@experiment("fcrn", "grasp belief maps with the multi-hypothesis FCRN: Tables 4.1 and 4.2",
            datasets=("synthetic-scenes", "cornell"),
            params=(Param("hypotheses", "ints", None, "number(s) of hypotheses M (default: the profile's)"),
                    Param("split", "strs", None, "folds: image, object and/or shape (default: image and shape on "
                                                 "synthetic scenes, image on Cornell)", choices=SPLITS),
                    Param("random_gt", bool, False, "train M = 1 on a random ground truth each step (4.5.3)"),
                    Param("skips", bool, None, "override the profile's long skip connections (4.5.4)"),
                    Param("save_model_to", str, None, "save the network of the first split's first fold and "
                                                      "largest M to this file", affects_results=False)))
def fcrn(ctx: Context, hypotheses: tuple[int, ...] | None = None, split: tuple[str, ...] | None = None,
         random_gt: bool = False, skips: bool | None = None, save_model_to: str | None = None) -> Outcome:
    """Metrics per split and M: ``accuracy_top``, ``accuracy_lower``, ``accuracy_upper``,
    ``accuracy_mean_hypothesis``, ``accuracy_ceiling``, ``accuracy_top_consistency`` and
    ``ms_per_image``, each the mean over the evaluated folds."""
    fc = ctx.config.fcrn if skips is None else replace(ctx.config.fcrn, skips=skips)
    ds = load_dataset(ctx.dataset, ctx.config, ctx.data, progress=ctx.progress)
    hyps = list(hypotheses or fc.hypotheses)
    kinds = list(split or (("image", "shape") if ctx.dataset.startswith("synthetic") else ("image",)))
    prep = prepare(ds, fc.input_size)
    metrics: dict[str, Any] = {}
    cells: dict[tuple[str, int, int], CellResult] = {}
    for kind in kinds:
        folds = grasp_splits(ds, kind, fc, ctx.config.seed)
        metrics[kind] = {}
        for m in hyps:
            done = []
            for f in folds:
                # the run's seed plus the fold, as before this layout (so its numbers did not move); it
                # collides across seeds (seed 1 fold 0 = seed 0 fold 1): per-cell init_seed is due
                seed = ctx.config.seed + f.index
                det = GraspDetector(fc, m).fit(prep, f.train, seed, ctx.progress, random_gt=random_gt)
                done.append(evaluate(det, prep, f.test))
                cells[(kind, m, f.index)] = done[-1]
                if save_model_to and kind == kinds[0] and f.index == 0 and m == hyps[-1]:
                    det.save(save_model_to)
            metrics[kind][f"M{m}"] = aggregate(done)
    metrics["protocol"] = {**asdict(fc), "map_size": fc.input_size // 2, "random_gt": random_gt, "images": len(ds),
                           "optimiser": f"{fc.optimizer} lr {fc.lr}"}
    return Outcome(metrics=metrics, thesis=thesis.cells(kinds, hyps), data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds, "prepared": prep, "cells": cells})


def checkpoints(steps: int) -> list[int]:
    """The steps at which fcrn-recipe looks at its networks: 10, 25, 50, 100, 200 ... up to ``steps``."""
    return sorted({s for s in (10, 25, 50, 100, 200, 400, 800) if s < steps} | {steps})


def _fitted(det: GraspDetector, prep, idx: np.ndarray) -> tuple[int, float]:
    """How many of the crops ``idx`` the detector's single map fits (Cornell metric), and the
    median peak of its maps."""
    maps = det.predict_maps(prep.images[idx])
    fitted = [(d := det.codec.decode_crop(mp[0])) is not None and cornell_match(d, rectangles_from_array(prep.rects[i]))
              for mp, i in zip(maps, idx)]
    return int(sum(fitted)), float(np.median(maps.max(axis=(1, 2, 3))))


def _memorise(prep, idx: np.ndarray, cfg, steps: int, seed: int) -> dict[str, Any]:
    """Train M = 1 on the crops ``idx`` (one batch) for ``steps`` steps, looking at how many of
    them it fits at each of :func:`checkpoints`."""
    det = GraspDetector(replace(cfg, batch_size=len(idx), augment=False), 1)
    marks, curve = set(checkpoints(steps)), {}

    def look(epoch: int, d: GraspDetector) -> None:
        if epoch + 1 in marks:
            curve[epoch + 1] = _fitted(d, prep, idx)

    t0 = time.perf_counter()
    det.fit(prep, idx, seed, progress=False, epochs=steps, after_epoch=look)
    seconds = time.perf_counter() - t0
    fitted, peak = curve[steps]
    all_at = next((s for s in sorted(curve) if curve[s][0] == len(idx)), None)
    return {"fitted": fitted, "of": len(idx), "fitted_by_step": {str(s): curve[s][0] for s in sorted(curve)},
            "steps_to_fit_all": all_at, "map_peak_median": peak, "final_loss": det.history["loss"][-1],
            "first_loss": det.history["loss"][0], "seconds": seconds}


def _step_ms(cfg, prep, idx: np.ndarray, frozen: bool, seed: int, repeats: int = 5) -> float:
    """Median milliseconds of one training step on a batch of the crops ``idx``."""
    torch.manual_seed(seed)
    net = build_fcrn(replace(cfg, freeze_encoder=frozen), 1)
    opt = make_optimizer(net.parameters(), train_settings(cfg))
    x = normalize(prep.images[idx])
    codec = GraspDetector(cfg, 1).codec
    t = torch.from_numpy(np.stack([codec.encode_crop(GraspRectangle.from_corners(prep.rects[i][largest(prep.rects[i])]))
                                   for i in idx]))
    net.train()

    def loss(p: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        return meta_loss(p, y, fg_weight=cfg.fg_weight)

    return median_ms(lambda: step(net, opt, loss, x, t), repeats, warmup=1)


@experiment("fcrn-recipe", "what the CPU profiles' FCRN recipe buys: fitting 8 crops with and without skips and the "
                           "foreground weight, and the time of a step with the encoder frozen or trained",
            datasets=("synthetic-scenes",))
def fcrn_recipe(ctx: Context) -> Outcome:
    """Each variant trains M = 1 for ``fcrn.recipe_steps`` steps on the same 8 training crops
    (one batch, no augmentation) and reports how many of them it then fits (Cornell metric), the
    median peak of its maps and its loss; and the milliseconds of one training step with the
    encoder frozen and trained.  A network that cannot fit 8 images cannot learn the task."""
    cfg = ctx.config.fcrn
    ds = load_dataset(ctx.dataset, ctx.config, ctx.data, progress=ctx.progress)
    prep = prepare(ds, cfg.input_size)
    train = grasp_splits(ds, "image", cfg, ctx.config.seed).folds[0].train
    idx = np.array([i for i in train if len(prep.rects[i])])[:8]
    steps = cfg.recipe_steps
    variants = {"profile recipe": cfg, "without skip connections": replace(cfg, skips=False),
                "plain L2 (no foreground weight)": replace(cfg, fg_weight=0.0),
                "plain L2, no skips": replace(cfg, skips=False, fg_weight=0.0)}
    metrics: dict[str, Any] = {"steps": steps, "crops": len(idx), "variants": {}}
    for name, vcfg in variants.items():
        metrics["variants"][name] = {"settings": {"skips": vcfg.skips, "fg_weight": vcfg.fg_weight},
                                     **_memorise(prep, idx, vcfg, steps, ctx.config.seed)}
    metrics["step_ms"] = {"encoder frozen": _step_ms(cfg, prep, idx, True, ctx.config.seed),
                          "encoder trained": _step_ms(cfg, prep, idx, False, ctx.config.seed)}
    metrics["step_ms"]["ratio"] = metrics["step_ms"]["encoder trained"] / metrics["step_ms"]["encoder frozen"]
    return Outcome(metrics=metrics, data_fingerprint=ds.fingerprint(), artifacts={"dataset": ds, "prepared": prep})
