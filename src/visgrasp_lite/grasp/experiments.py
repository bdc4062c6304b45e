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
from ..registry import Context, Outcome, Param, ParamError, experiment
from ..results import check_model_path
from ..timing import median_ms
from ..training import init_seed, make_optimizer, step
from . import thesis
from .detector import (FeatureDecoder, GraspDetector, build_fcrn, caches_features, fold_epochs, for_set, largest,
                       precompute_features, precompute_scoring, prepare, train_settings)
from .evaluation import CellResult, aggregate, evaluate, grasp_splits, per_family
from .geometry import GraspRectangle
from .loss import meta_loss
from .peer import GGCNNDetector, aggregate_peer

SPLITS = ("image", "object", "shape")
PEER_SPLITS = ("image", "object")  # GG-CNN is scored where Table 4.1's peers are: image- and object-wise


@experiment("fcrn", "grasp belief maps with the multi-hypothesis FCRN: Tables 4.1 and 4.2, with GG-CNN rerun beside it",
            datasets=("synthetic-scenes", "cornell"),
            params=(Param("hypotheses", "ints", None, "number(s) of hypotheses M (default: the profile's)"),
                    Param("split", "strs", None, "folds: image, object and/or shape (default: all three on "
                                                 "synthetic scenes, image and object on Cornell)", choices=SPLITS),
                    Param("random_gt", bool, False, "train M = 1 on a random ground truth each step (4.5.3)"),
                    Param("skips", bool, None, "override the profile's long skip connections (4.5.4)"),
                    Param("peer", bool, True, "also train and score GG-CNN on the same crops and folds (image- and "
                                              "object-wise, the columns of Table 4.1's peers)"),
                    Param("pretrain", str, None, "pretrain each network on every image of this dataset, then "
                                                 "fine-tune it on each fold (sim-to-real)", choices=("synthetic-scenes",)),
                    Param("folds", int, None, "evaluate only the first N folds of each split (default: the "
                                              "profile's fcrn.folds, fcrn.real_folds on a real dataset)"),
                    Param("train_on", str, "folds", "folds: train and score every fold; all: train on every image "
                                                    "(nothing scored) and save the network", choices=("folds", "all")),
                    Param("save_model_to", str, None, "save a network to this file: with train_on=all the one of "
                                                      "the largest M, else the first split's first fold's",
                          affects_results=False),
                    Param("scene_views", int, None, "views of each object in the synthetic scenes trained or "
                                                    "pretrained on (default: the profile's): more images of the same "
                                                    "objects"),
                    Param("epochs", int, None, "override the profile's training epochs (every network of the run: "
                                               "the FCRNs, their pretraining and GG-CNN)"),
                    Param("batch_size", int, None, "override the profile's batch size (the FCRNs of every M and their "
                                                   "pretraining; GG-CNN keeps its own)"),
                    Param("lr", float, None, "override the profile's (peak) learning rate (the FCRNs and their "
                                             "pretraining; GG-CNN keeps its own)")))
def fcrn(ctx: Context, hypotheses: tuple[int, ...] | None = None, split: tuple[str, ...] | None = None,
         random_gt: bool = False, skips: bool | None = None, peer: bool = True, pretrain: str | None = None,
         folds: int | None = None, train_on: str = "folds", save_model_to: str | None = None,
         scene_views: int | None = None, epochs: int | None = None, batch_size: int | None = None,
         lr: float | None = None) -> Outcome:
    """Metrics per split and M: ``accuracy_top``, ``accuracy_lower``, ``accuracy_upper``,
    ``accuracy_mean_hypothesis``, ``accuracy_ceiling``, ``accuracy_top_consistency`` and
    ``ms_per_image``, each the mean over the evaluated folds (with the top accuracy of every
    fold); ``GG-CNN`` the peer's on the same folds.  Every network of a fold starts from the
    seed of (run seed, fold).  ``scene_views``, ``epochs``, ``batch_size`` and ``lr`` change
    the data or the recipe of a run away from its profile (the protocol records them)."""
    if save_model_to:
        check_model_path(save_model_to)
    config, fc = scaled(ctx, scene_views, pretrain, epochs=epochs, batch_size=batch_size, lr=lr)
    note = scaled_note(scene_views, epochs=epochs, batch_size=batch_size, lr=lr)
    fc = fc if skips is None else replace(fc, skips=skips)
    ds = load_dataset(ctx.dataset, config, ctx.data, progress=ctx.progress)
    hyps = sorted(set(hypotheses or fc.hypotheses))
    prep = prepare(ds, fc.input_size)
    base: dict[int, GraspDetector] = {}
    pre_info: dict[str, Any] = {}
    if pretrain:
        src = load_dataset(pretrain, config, ctx.data, progress=ctx.progress)
        base, pre_info = pretrained_detectors(src, fc, hyps, ctx.config.seed, ctx.progress)
    protocol = {**asdict(fc), "map_size": fc.input_size // 2, "random_gt": random_gt, "images": len(ds),
                "optimiser": f"{fc.optimizer} lr {fc.lr} ({fc.schedule})", "pretrain": pre_info or None,
                "train_on": train_on, "features_cached": caches_features(fc),
                "scenes": asdict(config.scenes) if ctx.dataset == "synthetic-scenes" or pretrain else None}
    if train_on == "all":
        if not save_model_to:
            raise ParamError("train_on=all trains on every image and scores nothing: give save_model_to=PATH")
        trained = {}
        n = _with_rects(prep, range(len(ds)))
        fc = for_set(fc, [n])
        fc = replace(fc, epochs=fold_epochs(fc, n))
        protocol.update(epochs_trained=[fc.epochs], dihedral=fc.dihedral)
        for m in hyps:
            det = GraspDetector(fc, m).fit(prep, np.arange(len(ds)), init_seed(ctx.config.seed, 0, m), ctx.progress,
                                           random_gt=random_gt, init_from=base.get(m))
            trained[f"M{m}"] = {"images": n, "final_loss": det.history["loss"][-1]}
        det.save(save_model_to)
        return Outcome(metrics={"trained": trained, "model": str(save_model_to), "protocol": protocol},
                       data_fingerprint=ds.fingerprint(), artifacts={"dataset": ds, "prepared": prep, "detector": det},
                       notes=note)
    kinds = list(split or (SPLITS if ctx.dataset.startswith("synthetic") else ("image", "object")))
    if folds is not None:
        fc = replace(fc, folds=folds)
    elif not ctx.dataset.startswith("synthetic") and fc.real_folds:  # a real set's folds (Cornell's subset: all
        fc = replace(fc, folds=fc.real_folds)                          # five in fast, each image tested once)
    splits = {kind: list(grasp_splits(ds, kind, fc, ctx.config.seed)) for kind in kinds}
    fc = for_set(fc, [_with_rects(prep, f.train) for fs in splits.values() for f in fs])
    protocol.update(dihedral=fc.dihedral, folds=fc.folds)  # the folds evaluated (a parameter or fcrn.real_folds)
    precompute_features(prep, fc)  # computed once here, sent to every worker with the crops
    jobs, where = [], []
    for kind in kinds:
        for f in splits[kind]:
            seed = init_seed(ctx.config.seed, f.index)
            keep = hyps[-1] if (save_model_to and kind == kinds[0] and f.index == 0) else None
            init = {m: d._net().state_dict() for m, d in base.items()} or None
            jobs.append(("fcrn", fc, tuple(hyps), f.train, f.test, seed, random_gt, init, keep))
            where.append((kind, "FCRN", f.index))
            if peer and kind in PEER_SPLITS:
                jobs.append(("ggcnn", fc, (), f.train, f.test, seed, False, None, None))
                where.append((kind, "GG-CNN", f.index))
    protocol["epochs_trained"] = sorted({fold_epochs(fc, _with_rects(prep, j[3])) for j in jobs})
    # the FCRNs two folds at a time with one thread each (faster in all on this CPU); GG-CNN, whose
    # full-resolution transposed convolutions run three times slower on one thread, here with all
    nets = [k for k, j in enumerate(jobs) if j[0] == "fcrn"]
    peers = [k for k, j in enumerate(jobs) if j[0] != "fcrn"]
    done: list[Any] = [None] * len(jobs)
    for ks, n_jobs, desc in ((nets, fc.workers or None, "FCRN folds"), (peers, 1, "GG-CNN folds")):
        for k, r in zip(ks, ctx.run_cells(_fit_and_score, [jobs[k] for k in ks], [where[k] for k in ks], tag=desc,
                                          fingerprint=ds.fingerprint(), shared=prep, workers=n_jobs)):
            done[k] = r
    metrics: dict[str, Any] = {kind: {} for kind in kinds}
    cells: dict[tuple[str, int, int], CellResult] = {}
    for (kind, key, fold), (result, state, threads_used) in zip(where, done):
        if key == "GG-CNN":
            metrics[kind].setdefault(key, []).append(result)
            continue
        for m, cell in result.items():
            cells[(kind, m, fold)] = cell
        if state is not None:
            det = GraspDetector(fc, hyps[-1], build_fcrn(fc, hyps[-1], pretrained=False))
            det.model.load_state_dict(state)
            det.save(save_model_to)
    for kind in kinds:
        for m in hyps:
            those = [c for (k, mm, _), c in sorted(cells.items()) if k == kind and mm == m]
            metrics[kind][f"M{m}"] = aggregate(those)
            fam = per_family(those, ds.families, prep.rects)
            if fam is not None:
                metrics[kind][f"M{m}"]["per_family"] = fam
        if peer and kind in PEER_SPLITS:
            metrics[kind]["GG-CNN"] = aggregate_peer(metrics[kind]["GG-CNN"])
    protocol["threads_per_network"] = {"FCRN": done[nets[0]][2] if nets else None,
                                       "GG-CNN": done[peers[0]][2] if peers else None}
    metrics["protocol"] = protocol
    return Outcome(metrics=metrics, thesis=thesis.cells(kinds, hyps, random_gt), data_fingerprint=ds.fingerprint(),
                   notes=note,
                   artifacts={"dataset": ds, "prepared": prep, "cells": cells})


def scaled(ctx: Context, scene_views: int | None = None, pretrain: str | None = None,
           **recipe: Any) -> tuple[Any, Any]:
    """The run's config and FCRN config with ``scene_views`` views per object in the synthetic
    scenes (trained on, or pretrained on) and the recipe's settings given (``None``: the
    profile's); a clear error for values that cannot be, or for scene views where no synthetic
    scenes are used."""
    config = ctx.config
    for name, value in {"scene_views": scene_views, **recipe}.items():
        if value is not None and not value > 0:
            raise ParamError(f"fcrn: {name} must be above 0, not {value}")
    if scene_views is not None:
        if not (ctx.dataset.startswith("synthetic") or pretrain):
            raise ParamError(f"fcrn: scene_views sets the synthetic scenes' views; {ctx.dataset} has its own images "
                             "(with pretrain=synthetic-scenes it sets the scenes pretrained on)")
        config = replace(config, scenes=replace(config.scenes, views_per_object=scene_views))
    given = {k: v for k, v in recipe.items() if v is not None}
    if "batch_size" in given:  # one batch size for every M (the profile's M = 1 size would ignore it)
        given["batch_size_single"] = 0
    return config, replace(config.fcrn, **given)


def scaled_note(scene_views: int | None, **recipe: Any) -> str:
    """The record's note on what :func:`scaled` changed (its config is the profile's)."""
    parts = ([f"scenes with {scene_views} views per object"] if scene_views is not None else []) + \
        [f"{k} {v}" for k, v in recipe.items() if v is not None]
    return ("run away from its profile: " + ", ".join(parts) + " (the protocol has the settings used)") if parts else ""


def pretrained_detectors(src, fc, hyps: list[int], seed: int, progress: bool) -> tuple[dict[int, GraspDetector], dict]:
    """Networks trained on every image of ``src`` (one per M), for sim-to-real fine-tuning.
    They are kept as model files in the results folder, named by the data's and the config's
    fingerprints, the seed and the threads, and reused when they exist."""
    from ..hashing import fingerprint, source_fingerprint
    from ..results import results_dir

    prep = prepare(src, fc.input_size)
    out, files = {}, {}
    threads = torch.get_num_threads()
    for m in hyps:
        key = fingerprint({"data": src.fingerprint(), "fcrn": asdict(fc), "m": m, "seed": seed, "threads": threads,
                           "code": source_fingerprint()})[:12]
        path = results_dir() / "models" / f"pretrain-{src.name}-M{m}-{key}.pt"
        if path.is_file():
            out[m] = GraspDetector.load(path)
        else:
            out[m] = GraspDetector(fc, m).fit(prep, np.arange(len(src)), init_seed(seed, 99, m), progress)
            out[m].save(path)
        files[f"M{m}"] = str(path)
    return out, {"dataset": src.name, "images": len(src), "data_fingerprint": src.fingerprint(), "models": files}


def _with_rects(prep: Any, idx: Any) -> int:
    """How many of the crops ``idx`` have a rectangle (the ones a network trains on)."""
    return int(sum(len(prep.rects[i]) > 0 for i in idx))


def _fit_and_score(prep: Any, job: tuple, threads: int) -> tuple[Any, dict | None, int]:
    """One fold of the grid (a cell): train the FCRN of each M (or GG-CNN) on the fold's
    training crops of ``prep`` and score it on its test crops, each from ImageNet weights or, with ``init``,
    from ``init[m]`` (pretrained weights).  Returns the
    results ({M: cell} for the FCRN), the weights of the network of M = ``keep`` (or None) and
    the torch threads it ran with."""
    kind, fc, hyps, train, test, seed, random_gt, init, keep, *rest = job
    fc = replace(fc, epochs=fold_epochs(fc, _with_rects(prep, train)))
    score_train = int(rest[0]) if rest else 0
    if kind == "ggcnn":
        peer = GGCNNDetector(fc.epochs, views=fc.dihedral).fit(prep, train, seed)
        return peer.evaluate(prep, test, fc.timing_images), None, threads
    cells, state = {}, None
    for m in hyps:
        start = None
        if init is not None and m in init:
            start = GraspDetector(fc, m, build_fcrn(fc, m, pretrained=False))
            start.model.load_state_dict(init[m])
        det = GraspDetector(fc, m).fit(prep, train, init_seed(seed, m), False, random_gt=random_gt, init_from=start)
        cell = evaluate(det, prep, test, fc.timing_images)
        if score_train:  # how well it fits its own training crops: short of data, or of capacity?
            cell.metrics["accuracy_top_train"] = evaluate(det, prep, np.asarray(train)[:score_train], 0).metrics["accuracy_top"]
        cell.detector = None  # the cell travels back without its network
        cells[m] = cell
        if m == keep:
            state = det.model.state_dict()
    return cells, state, threads


# fcrn-recipe: the profile's recipe on fewer scenes, then as it is, then with each of its choices
# undone, all on the same image-wise fold, at M = 1 and at the profile's largest M.
FEWER_OBJECTS = 6  # objects per family of the smaller set (the book's first fast profile had 6)
SCORED_TRAIN_CROPS = 150  # training crops each row's networks are also scored on (the train column)
EARLIER_FG_WEIGHT = 20.0  # the per-pixel foreground weight of this book's earlier CPU recipe


def recipe_variants(cfg) -> list[tuple[str, Any, int | None, bool]]:
    """(name, FCRN config, objects per family to train on or None for all, whether the largest M
    is trained beside M = 1) of each fcrn-recipe row: the largest M where the choice is about
    the hypotheses (the profile's recipe, the loss, the epochs, the augmentation), to keep the
    chapter's time.  Where the profile caches the encoder's features without augmentation, the
    last row adds the thesis's augmented copies (as cached views)."""
    fewer = max(1, cfg.epochs // 2)
    # (in smoke, with 1 epoch, the epochs row is the profile's recipe again: its verdict is left out)
    return [(f"the profile's recipe on the scenes of {FEWER_OBJECTS} objects per family", cfg, FEWER_OBJECTS, False),
            ("the profile's recipe", cfg, None, True),
            ("constant learning rate 1e-3 instead of one-cycle", replace(cfg, lr=1e-3, schedule="constant"), None,
             False),
            ("without long skip connections", replace(cfg, skips=False), None, False),
            (f"foreground weight {EARLIER_FG_WEIGHT:g} instead of plain L2", replace(cfg, fg_weight=EARLIER_FG_WEIGHT),
             None, True),
            (f"{fewer} epochs instead of {cfg.epochs}",  # (and min_image_steps in proportion: fewer steps)
             replace(cfg, epochs=fewer, min_image_steps=cfg.min_image_steps * fewer // max(1, cfg.epochs)), None, True),
            ("only clear maps decode (weaker plate at 35 %, not 10 %)", replace(cfg, only_clear_maps=True), None,
             True)] + (
        [(f"4.4.2's augmentation: {thesis.COPIES} copies of each crop, drawn once", replace(cfg, copies=thesis.COPIES),
          None, True)] if caches_features(cfg) and not cfg.copies else [])


def _step_ms(cfg, prep, idx: np.ndarray, frozen: bool, cached: bool, seed: int, repeats: int = 5) -> float:
    """Median milliseconds of one training step (M = 1) on a batch of the crops ``idx``: the
    encoder trained or frozen, and with a frozen encoder its features computed per step or
    cached (only the decoder runs)."""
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

    if cached:
        with torch.no_grad():
            feats = tuple(net.features(x))
        return median_ms(lambda: step(FeatureDecoder(net), opt, loss, feats, t), repeats, warmup=1)
    return median_ms(lambda: step(net, opt, loss, x, t), repeats, warmup=1)


@experiment("fcrn-recipe", "what each choice of the CPU profiles' FCRN recipe buys: accuracy and training time, one "
                           "change at a time, on the same image-wise fold; and the time of a training step",
            datasets=("synthetic-scenes",))
def fcrn_recipe(ctx: Context) -> Outcome:
    """Each row trains M = 1 (and, in the rows about the hypotheses, the profile's largest M) on
    the first image-wise fold and scores them on the same test crops: the profile's recipe
    trained on the scenes of the first objects of each family only, then on all its scenes, then
    with one of its choices undone.  ``step_ms`` times one training step with the encoder
    trained, frozen, and frozen with its features cached."""
    cfg = ctx.config.fcrn
    multi = max(cfg.hypotheses)
    ds = load_dataset(ctx.dataset, ctx.config, ctx.data, progress=ctx.progress)
    prep = prepare(ds, cfg.input_size)
    fold = grasp_splits(ds, "image", replace(cfg, folds=1), ctx.config.seed).folds[0]
    seed = init_seed(ctx.config.seed, fold.index)
    variants = recipe_variants(cfg)
    t0 = time.perf_counter()
    precompute_features(prep, cfg)  # the crops' own features, computed once for every row
    own = {}  # the seconds of the features one row needs alone (the copies' row: its copies)
    for name, vcfg, *_ in variants:
        t = time.perf_counter()
        precompute_features(prep, vcfg)
        own[name] = time.perf_counter() - t
    jobs = []
    for _name, vcfg, objects, many in variants:
        train = fold.train if objects is None else fold.train[(ds.object_ids[fold.train] % 1000) < objects]
        jobs.append(("fcrn", replace(vcfg, timing_images=0),  # the rows read accuracies: no image timed alone
                     (1, multi) if many and multi > 1 else (1,), train, fold.test, seed, False, None, None,
                     SCORED_TRAIN_CROPS))
    t = time.perf_counter()  # the encoder's features of the crops every row is scored on, once for all rows
    scored = {np.asarray(a, np.int64).tobytes(): a for a in [fold.test] + [job[3][:SCORED_TRAIN_CROPS] for job in jobs]}
    precompute_scoring(prep, cfg, scored.values())
    scoring_seconds = time.perf_counter() - t
    done = ctx.run_cells(_timed_fit_and_score, jobs, [(name,) for name, *_ in variants], tag="recipe rows",
                         fingerprint=ds.fingerprint(), shared=prep, workers=cfg.workers or None)
    rows = {}
    for (name, vcfg, _objects, _many), job, (cells, seconds, threads) in zip(variants, jobs, done):
        cell, many = cells[1], cells.get(multi) if multi > 1 else None
        rows[name] = {"accuracy_top": cell.metrics["accuracy_top"], "accuracy_ceiling": cell.metrics["accuracy_ceiling"],
                      "accuracy_top_train": cell.metrics["accuracy_top_train"],
                      "multi": None if many is None else
                      {"hypotheses": multi, "accuracy_top": many.metrics["accuracy_top"],
                       "accuracy_upper": many.metrics["accuracy_upper"],
                       "accuracy_top_train": many.metrics["accuracy_top_train"]},
                      "seconds": seconds + own[name], "feature_seconds": own[name], "threads": threads,
                      "train_images": int(len(job[3])), "epochs_trained": fold_epochs(vcfg, _with_rects(prep, job[3])),
                      "settings": {k: getattr(vcfg, k) for k in ("epochs", "lr", "schedule", "skips", "fg_weight",
                                                                  "dihedral", "copies", "decoder_width", "batch_size",
                                                                  "only_clear_maps")}}
    idx = np.array([i for i in fold.train if len(prep.rects[i])])[:8]
    step_ms = {"encoder trained": _step_ms(cfg, prep, idx, False, False, seed),
               "encoder frozen": _step_ms(cfg, prep, idx, True, False, seed),
               "encoder frozen, features cached": _step_ms(cfg, prep, idx, True, True, seed)}
    metrics = {"variants": rows, "test_images": int(len(fold.test)), "step_ms": step_ms, "batch": len(idx),
               "scoring_feature_seconds": scoring_seconds, "wall_seconds": time.perf_counter() - t0}
    return Outcome(metrics=metrics, data_fingerprint=ds.fingerprint(), artifacts={"dataset": ds, "prepared": prep})


def _timed_fit_and_score(prep: Any, job: tuple, threads: int) -> tuple[Any, float, int]:
    """:func:`_fit_and_score` with the seconds it took."""
    t0 = time.perf_counter()
    cell, _state, threads = _fit_and_score(prep, job, threads)
    return cell, time.perf_counter() - t0, threads
