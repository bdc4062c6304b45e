"""The chapter-5 experiments: ``multitask`` (Table 5.1, Fig 5.9) and ``fusion`` (Table 5.2)."""

from __future__ import annotations

import time
from dataclasses import asdict, replace
from typing import Any

import numpy as np

from ..data import load_dataset
from ..grasp.detector import GraspDetector, caches_features, precompute_features
from ..grasp.evaluation import aggregate, evaluate
from ..registry import Context, Outcome, Param, ParamError, experiment
from ..results import check_model_path
from ..timing import median_ms
from ..training import init_seed
from . import thesis
from .data import KINDS, describe, grip_dataset, grip_splits
from .depth import depth_errors
from .designs import BASELINE, DESIGNS, fusion_inputs, make_design, save_design
from .multitask import chapter_fcrn, fold_detector, mean_scale, predicted_depth_metres, prepare_tasks

_SPLIT = Param("split", "strs", None, "folds: woc (image-wise) and/or boc (object-wise, stratified by grip); "
                                      "default both", choices=KINDS)
_FOLDS = Param("folds", int, None, "evaluate only the first N folds of each kind (default: the profile's)")


def _load(ctx: Context):
    fc = chapter_fcrn(ctx.config)
    ds = grip_dataset(load_dataset(ctx.dataset, ctx.config, ctx.data, progress=ctx.progress))
    prep = prepare_tasks(ds, fc.input_size)
    precompute_features(prep, fc)  # computed once here, sent to every worker with the crops
    return ds, prep


def _folds(ctx: Context, ds, split, folds) -> list[tuple[str, Any]]:
    fu = ctx.config.fusion
    return [(kind, f) for kind in (split or KINDS)
            for f in grip_splits(ds, kind, folds or fu.folds, fu.folds_total, ctx.config.seed).folds]


def _fold_counts(ctx: Context, ds, where) -> dict[str, Any]:
    """How many folds of each kind were evaluated, of how many drawn (BOC draws fewer when a
    grip has fewer objects than ``folds_total``)."""
    fu = ctx.config.fusion
    kinds = list(dict.fromkeys(k for k, _ in where))
    return {k: {"evaluated": sum(1 for kk, _ in where if kk == k),
                "of": grip_splits(ds, k, fu.folds_total, fu.folds_total, ctx.config.seed).params["k"]} for k in kinds}


@experiment("multitask", "the multi-task FCRN (depth and M grasp maps) against the single-task one on the same "
                         "folds: Table 5.1 and the training curves of Fig 5.9",
            datasets=("synthetic-scenes", "cornell"),
            params=(_SPLIT, _FOLDS, Param("depth_weight", float, None, "the depth loss's weight (default: the "
                                                                        "profile's; 5.2.1: 0.5)")))
def multitask(ctx: Context, split: tuple[str, ...] | None = None, folds: int | None = None,
              depth_weight: float | None = None) -> Outcome:
    """Per fold kind: ``single`` and ``multi`` (grasp accuracy as chapter 4 scores it, time per
    image, training seconds, loss curves), and the multi-task network's depth ``rmse_cm`` and
    ``mare``; each the mean over folds, with every fold's value."""
    fc, fu = chapter_fcrn(ctx.config), ctx.config.fusion
    if depth_weight is not None:
        if not depth_weight >= 0:
            raise ParamError(f"depth_weight must be a number >= 0, got {depth_weight}")
        fu = replace(fu, depth_weight=float(depth_weight))
    ds, prep = _load(ctx)
    where = _folds(ctx, ds, split, folds)
    jobs = [(fc, fu, f.train, f.test, init_seed(ctx.config.seed, i, f.index), _model_dir(ctx))
            for i, (kind, f) in enumerate(where)]
    done = ctx.run_cells(_multitask_fold, jobs, [(kind, f.index) for kind, f in where], tag="multitask folds",
                         fingerprint=ds.fingerprint(), shared=prep, workers=fc.workers or None)
    metrics: dict[str, Any] = {}
    for kind in dict.fromkeys(k for k, _ in where):
        res = [r for (k, _), r in zip(where, done) if k == kind]
        out = {}
        for net in ("single", "multi"):
            agg = aggregate([r[net]["cell"] for r in res])
            agg["train_seconds"] = float(np.mean([r[net]["seconds"] for r in res]))
            agg["curves"] = [r[net]["history"] for r in res]
            out[net] = agg
        for src, suffix in (("depth", ""), ("depth_fixed", "_fixed_range")):
            for key in ("rmse_cm", "mare"):
                vals = [r[src][key] for r in res]
                out["multi"][f"depth_{key}{suffix}"] = float(np.mean(vals))
                out["multi"][f"depth_{key}{suffix}_folds"] = vals
        out["train_time_ratio"] = out["multi"]["train_seconds"] / max(out["single"]["train_seconds"], 1e-9)
        out["threads"] = res[0]["threads"]
        metrics[kind] = out
    metrics["data"] = describe(ds)
    metrics["protocol"] = {"fcrn": asdict(fc), "hypotheses": fu.hypotheses, "depth_weight": fu.depth_weight,
                           "folds": _fold_counts(ctx, ds, where), "features_cached": caches_features(fc),
                           "depth_errors": "depth_* use each test crop's own ground-truth range to undo the per-crop "
                                           "normalisation; depth_*_fixed_range one range, the training crops' mean",
                           "single_task": "rerun at the same settings and folds (the thesis quoted chapter 4's)"}
    return Outcome(metrics=metrics, thesis={"table51": thesis.T51}, data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds, "prepared": prep, "folds": where, "results": done})


def _model_dir(ctx: Context) -> str:
    from ..results import results_dir

    return str(results_dir(ctx.out) / "models")


def _multitask_fold(prep: Any, job: tuple, threads: int) -> dict[str, Any]:
    """One fold (a cell of the grid): the single-task and the multi-task FCRN trained on the
    same crops of ``prep`` and the same seed."""
    fc, fu, train, test, seed, model_dir = job
    out: dict[str, Any] = {"threads": threads}
    t0 = time.perf_counter()  # the single-task network at the multi-task one's settings (no augmentation)
    single = GraspDetector(replace(fc, augment=False), fu.hypotheses).fit(prep, train, seed, progress=False)
    out["single"] = {"seconds": time.perf_counter() - t0, "history": single.history}
    multi, seconds = fold_detector(fc, fu, prep, train, seed, model_dir, reuse=False)
    out["multi"] = {"seconds": seconds, "history": multi.history}
    for name, det in (("single", single), ("multi", multi)):
        cell = evaluate(det, prep, test, fc.timing_images)
        cell.detector = None
        out[name]["cell"] = cell
    out["depth"] = depth_errors(*predicted_depth_metres(multi, prep, test))
    out["depth_fixed"] = depth_errors(*predicted_depth_metres(multi, prep, test, mean_scale(prep, train)))
    return out


@experiment("fusion", "grip classification from RGB, grasp maps and depth: the six designs A1-1 to A6 and the "
                      "two-layer CNN on the same folds (Table 5.2)",
            datasets=("synthetic-scenes", "cornell"),
            params=(Param("designs", "strs", None, "designs to run (default: all, and the two-layer CNN)",
                          choices=DESIGNS + (BASELINE,)),
                    _SPLIT, _FOLDS,
                    Param("train_on", str, "folds", "folds: train and score every fold; all: train the (first) "
                                                    "design and its FCRN on every image and save them",
                          choices=("folds", "all")),
                    Param("save_model_to", str, None, "with train_on=all: the model file to write",
                          affects_results=False)))
def fusion(ctx: Context, designs: tuple[str, ...] | None = None, split: tuple[str, ...] | None = None,
           folds: int | None = None, train_on: str = "folds", save_model_to: str | None = None) -> Outcome:
    """Per fold kind and design: ``accuracy`` (top-1, %), per-grip accuracy, the confusion
    matrix (summed over folds), ``seconds_per_image`` (one image at a time, with the FCRN
    where the design uses it) and ``train_seconds``; means over folds with every fold's value."""
    if save_model_to:
        check_model_path(save_model_to)
    fc, fu = chapter_fcrn(ctx.config), ctx.config.fusion
    names = list(designs or DESIGNS + (BASELINE,))
    ds, prep = _load(ctx)
    if train_on == "all":
        if not save_model_to:
            raise ParamError("train_on=all trains on every image and scores nothing: give save_model_to=PATH")
        everything = np.arange(len(ds))
        seed = init_seed(ctx.config.seed, 0)
        det, _ = fold_detector(fc, fu, prep, everything, seed, _model_dir(ctx))
        x = fusion_inputs(det, prep, everything, fu.input_size)
        model = make_design(names[0], fu, fc, ctx.config.cnn, seed).fit(x, ds.labels, ctx.progress,
                                                                        groups=ds.object_ids)
        path = save_design(save_model_to, names[0], model, det, fu, ctx.config.cnn)
        train_acc = float(100 * np.mean(model.predict(x) == ds.labels))
        return Outcome(metrics={"design": names[0], "model": str(path), "images": len(ds),
                                "train_accuracy": train_acc, "data": describe(ds)},
                       data_fingerprint=ds.fingerprint(), artifacts={"dataset": ds, "model": model, "detector": det})
    where = _folds(ctx, ds, split, folds)
    jobs = [(fc, fu, ctx.config.cnn, f.train, f.test, init_seed(ctx.config.seed, i, f.index), names,
             _model_dir(ctx), i == 0 or where[i - 1][0] != kind, ds.object_ids if kind == "boc" else None)
            for i, (kind, f) in enumerate(where)]
    done = ctx.run_cells(_fusion_fold, jobs, [(kind, f.index, *names) for kind, f in where], tag="fusion folds",
                         fingerprint=ds.fingerprint(), shared=prep, workers=fc.workers or None)
    metrics: dict[str, Any] = {}
    classes = list(ds.classes)
    for kind in dict.fromkeys(k for k, _ in where):
        res = [r for (k, _), r in zip(where, done) if k == kind]
        out: dict[str, Any] = {}
        for name in names:
            accs = [r["designs"][name]["accuracy"] for r in res]
            conf = np.sum([r["designs"][name]["confusion"] for r in res], axis=0)
            out[name] = {"accuracy": float(np.mean(accs)), "accuracy_folds": accs,
                         "accuracy_std": float(np.std(accs, ddof=1)) if len(accs) > 1 else None,
                         "per_grip": {c: (float(100 * conf[i, i] / conf[i].sum()) if conf[i].sum() else None)
                                      for i, c in enumerate(classes)},
                         "confusion": conf.tolist(),
                         "seconds_per_image": float(np.mean([r["designs"][name]["seconds_per_image"] for r in res])),
                         "train_seconds": float(np.mean([r["designs"][name]["train_seconds"] for r in res]))}
        maj = [float(100 * np.mean(ds.labels[f.test] == np.bincount(ds.labels[f.train], minlength=3).argmax()))
               for k, f in where if k == kind]
        out["majority"] = {"accuracy": float(np.mean(maj)), "accuracy_folds": maj,
                           "note": "always the training images' most common grip, scored on the test images"}
        out["threads"] = res[0]["threads"]
        metrics[kind] = out
    metrics["data"] = describe(ds)
    metrics["protocol"] = {"fusion": asdict(fu), "fcrn": asdict(fc), "classes": classes, "designs": names,
                           "folds": _fold_counts(ctx, ds, where),
                           "fcrn_per_fold": ["reused (the multitask experiment's model file)" if r["fcrn_trained_seconds"] is None
                                             else f"trained here in {r['fcrn_trained_seconds']:.1f} s" for r in done]}
    return Outcome(metrics=metrics, thesis={"table52": thesis.T52, "degol_unseen": thesis.DEGOL_UNSEEN},
                   data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds, "prepared": prep, "folds": where, "results": done})


def _fusion_fold(prep: Any, job: tuple, threads: int) -> dict[str, Any]:
    """One fold (a cell of the grid, every design of it): the fold's multi-task FCRN (trained, or reused from ``multitask``), its maps
    and depth for every image, then each design trained on the training images and scored
    on the test images.  On BOC the voters' inner folds keep each object on one side
    (``objects``), as the outer folds do.  Each design's seconds per image (Table 5.2) are
    timed on the fold's first test crop, 3 calls after a warm-up, in every profile."""
    fc, fu, cnn, train, test, seed, names, model_dir, keep_examples, objects = job
    det, fcrn_seconds = fold_detector(fc, fu, prep, train, seed, model_dir)
    xtr = fusion_inputs(det, prep, train, fu.input_size)
    xte = fusion_inputs(det, prep, test, fu.input_size)
    ytr, yte = prep.labels[train], prep.labels[test]
    groups = None if objects is None else np.asarray(objects)[train]
    one = prep.images[np.asarray(test[:1])]
    # one image at a time: the FCRN's forward pass, then the ranking of its maps (A5, A6 use it)
    net_ms = median_ms(lambda: det.predict_tasks(one), repeats=3, warmup=1)
    maps1 = det.predict_tasks(one)["maps"][0]
    rank_ms = median_ms(lambda: det.rank(maps1), repeats=3, warmup=1)
    out: dict[str, Any] = {"threads": threads, "designs": {}, "fcrn_trained_seconds": fcrn_seconds,
                           "ms": {"fcrn": net_ms, "ranking": rank_ms}}
    probas = {}
    for name in names:
        t0 = time.perf_counter()
        model = make_design(name, fu, fc, cnn, seed).fit(xtr, ytr, groups=groups)
        seconds = time.perf_counter() - t0
        p = model.predict_proba(xte)
        probas[name] = p
        x1 = xte.take([0])
        own_ms = median_ms(lambda: model.predict_proba(x1), repeats=3, warmup=1)
        extra = {"A1-1": 0.0, "A2": 0.0, BASELINE: 0.0, "A5": net_ms + rank_ms, "A6": net_ms + rank_ms}.get(name, net_ms)
        pred = p.argmax(1)
        conf = np.zeros((3, 3), int)
        np.add.at(conf, (yte, pred), 1)
        out["designs"][name] = {"accuracy": float(100 * np.mean(pred == yte)), "confusion": conf,
                                "train_seconds": seconds, "seconds_per_image": (own_ms + extra) / 1000}
    if keep_examples:  # what the chapter draws: the test images' inputs, rankings and every design's probabilities
        shown = xte.take(np.arange(len(xte)))
        shown.prep, shown.idx = None, None  # travels back without the crops
        out["examples"] = {"test": np.asarray(test), "inputs": shown, "probas": probas, "top_rects": shown.top}
    return out
