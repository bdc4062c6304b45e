"""The real-time experiments: the computer-based snapshot test (3.4.6, 3.5.2, Fig 3.14) and the
simulated user in the loop (3.4.9, 3.5.3, Fig 3.16, Table 3.7) with both correction schemes."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from tqdm.auto import tqdm

from ..config import Config
from ..data import load_dataset
from ..hashing import fingerprint
from ..paths import locate
from ..data.labels import GRIPS3, with_grips
from ..timing import opencv_one_thread
from ..training import predict_proba
from ..registry import Context, Outcome, Param, ParamError, experiment
from ..results import check_model_path
from . import thesis
from .augment import AUGMENTATIONS, box_found, mask_box, parse_augmentations
from .controller import shortest_trigger
from .emg import Calibration, EMGSimulator
from .snapshot import SnapshotPipeline, mask_iou
from .photos import finetuned_reference, photo_scores, photo_test
from .predictor import RealtimeGripModel
from .system import RealtimeSetup, held_out_accuracy, prepare_realtime, real_library, with_class_weights
from .user import SimulatedUser, correction_by_aim, run_protocol, summarise

TRIGGER_LEVELS = (0.5, 0.7, 0.9, 1.0)
TRIGGER_SEEDS = (0, 1, 2, 3)


def _grips_param() -> Param:
    return Param("grips", int, None, "4 (the thesis's grips) or 5 (with lateral, beyond the thesis); default the config's",
                 choices=(4, 5))


def _augment_param() -> Param:
    return Param("augment", str, None, "domain randomisation: 'all', 'none', 'all-NAME' or a comma list of "
                 f"{', '.join(AUGMENTATIONS)} (default: the config's)")


class SnapshotMemo:
    """The test frames' preprocessed snapshots, kept to be shared by the networks of one
    experiment that classify the same webcam frames through the same pipeline (the ablation's
    variants, the networks for the spread): the pipeline, which does not depend on the network,
    then runs once per frame and pipeline.  Each entry keeps the time its snapshot took, so the
    latencies reported are the pipeline's, never the memo's.  It refuses another webcam set."""

    def __init__(self) -> None:
        self.webcam: str | None = None
        self.entries: dict[tuple[SnapshotPipeline, int], tuple[np.ndarray | None, float]] = {}

    def check(self, setup: RealtimeSetup) -> None:
        """Bind the memo to ``setup``'s webcam frames, or refuse if it holds another set's."""
        fp = setup.webcam.fingerprint()
        if self.webcam is None:
            self.webcam = fp
        elif fp != self.webcam:
            raise ValueError("this SnapshotMemo holds the snapshots of another webcam set")

    def inputs(self, setup: RealtimeSetup, i: int) -> tuple[np.ndarray | None, float]:
        """Frame ``i``'s network input through ``setup``'s pipeline (None when no object is
        found) and the ms the pipeline and the preprocessing took for it."""
        key = (setup.pipeline, int(i))
        if key not in self.entries:
            x, _, ms = setup.network_input(*setup.view(i))
            self.entries[key] = (x, ms)
        return self.entries[key]


def evaluate(setup: RealtimeSetup, memo: SnapshotMemo | None = None) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Every test frame through the snapshot pipeline and the network: accuracy overall, on seen
    and novel objects and per grip, per-object predictions, latencies; and the rows.  ``memo``
    shares the snapshots with other networks' evaluations on the same frames."""
    wc = setup.webcam
    classes = tuple(wc.classes)
    rows, t_pre, t_cls = [], [], []
    memo = SnapshotMemo() if memo is None else memo
    memo.check(setup)
    with opencv_one_thread():  # the same snapshots on every run
        for o in setup.objects:
            for i in setup.frames[o]:
                x, pre_ms = memo.inputs(setup, i)
                p, ms = setup.network(x)
                t_pre.append(pre_ms)
                t_cls.append(ms["classify"])
                rows.append({"object": o, "frame": int(i), "grip": int(wc.labels[i]),
                             "pred": int(np.argmax(p)) if p is not None else -1, "found": p is not None,
                             "novel": o in setup.novel, "family": wc.families[i]})
    grips = np.array([r["grip"] for r in rows])
    preds = np.array([r["pred"] for r in rows])
    novel = np.array([r["novel"] for r in rows])

    def acc(m: np.ndarray) -> float:
        return float(100 * (grips[m] == preds[m]).mean()) if m.any() else float("nan")

    per_object = {str(o): {"grip": classes[int(wc.labels[setup.frames[o][0]])], "novel": o in setup.novel,
                           "predictions": {g: int(sum(1 for r in rows if r["object"] == o and r["pred"] == k))
                                           for k, g in enumerate(classes)},
                           "no_object": int(sum(1 for r in rows if r["object"] == o and not r["found"]))}
                  for o in setup.objects}
    metrics = {"accuracy": acc(np.ones(len(rows), bool)), "accuracy_seen": acc(~novel), "accuracy_novel": acc(novel),
               "per_grip": {g: acc(grips == k) for k, g in enumerate(classes)},
               "chance": float(100 * max(np.mean(grips == k) for k in range(len(classes)))),
               "latency_ms": {"preprocess": float(np.median(t_pre)), "classify": float(np.median(t_cls))},
               "frames": len(rows), "objects": len(setup.objects), "novel_objects": len(setup.novel),
               "no_object_found": int(sum(not r["found"] for r in rows)), "per_object": per_object,
               "classes": list(classes), "training": setup.training}
    return metrics, rows


SUMMARY = ("accuracy", "accuracy_seen", "accuracy_novel", "per_grip", "no_object_found")


def summary(metrics: dict[str, Any]) -> dict[str, Any]:
    """The headline numbers of an :func:`evaluate` result (:data:`SUMMARY`)."""
    return {k: metrics[k] for k in SUMMARY}


def with_pipeline(setup: RealtimeSetup, **changes: Any) -> dict[str, Any]:
    """The same network's :func:`summary` with the snapshot pipeline's settings ``changes``
    (e.g. ``refine_iters=0``): what one stage of the pipeline buys on the test."""
    m, _ = evaluate(dataclasses.replace(setup, pipeline=dataclasses.replace(setup.pipeline, **changes)))
    return summary(m)


def segmentation_table(setup: RealtimeSetup) -> dict[str, Any]:
    """Per grip, the share (%) of test frames where the pipeline's box overlaps the object's own
    (intersection over union at least 0.5), for the pipeline as first built (one edge threshold,
    the largest blob) and as it is now; and, when the system refines its masks, ``mask_iou``:
    the mean IoU of the snapshot's mask with the object's own over the frames whose box every
    one of these pipelines found, for the edge pipeline's mask (``edges``), the system's (``refined``) and, when the
    system reads masks from the depth channel, the edge mask refined by GrabCut without it
    (``grabcut``).  Every frame goes through with its depth channel."""
    wc = setup.webcam
    pipes = {"before": SnapshotPipeline.first_version(setup.pipeline), "after": setup.pipeline}
    if setup.pipeline.refine_iters > 0 or setup.pipeline.depth_margin > 0:
        pipes["edges"] = dataclasses.replace(setup.pipeline, refine_iters=0, depth_margin=0.0)
    if setup.pipeline.refine_iters > 0 and setup.pipeline.depth_margin > 0:
        pipes["grabcut"] = dataclasses.replace(setup.pipeline, depth_margin=0.0)
    idx = np.concatenate([setup.frames[o] for o in setup.objects])
    labels = wc.labels[idx]
    out: dict[str, Any] = {}
    ious: dict[str, np.ndarray] = {}
    found: dict[str, np.ndarray] = {}
    for name, pipe in pipes.items():
        with opencv_one_thread():
            snaps = [pipe(*setup.view(i)) for i in idx]
        hits = np.array([box_found(snap, wc.masks[i]) for snap, i in zip(snaps, idx)])
        if name in ("before", "after"):
            out[name] = _per_grip(100 * hits.astype(float), labels, wc.classes)
        if "edges" in pipes and name != "before":
            key = "refined" if name == "after" else name
            found[key] = hits
            ious[key] = np.array([mask_iou(snap.mask, wc.masks[i]) if hit else np.nan
                                  for snap, i, hit in zip(snaps, idx, hits)])
    if ious:  # over the frames whose box every one of these pipelines found: the same frames in each column
        common = np.logical_and.reduce(list(found.values()))
        out["mask_iou"] = {name: _per_grip(np.where(common, v, np.nan), labels, wc.classes) for name, v in ious.items()}
    return out


def _per_grip(values: np.ndarray, labels: np.ndarray, classes: Any) -> dict[str, float]:
    """The mean of ``values`` per grip and over all (NaN values left out; NaN where none is left)."""
    def mean(v: np.ndarray) -> float:
        v = v[~np.isnan(v)]
        return float(v.mean()) if len(v) else float("nan")

    return {**{g: mean(values[labels == k]) for k, g in enumerate(classes)}, "all": mean(values)}


def ceilings(setup: RealtimeSetup, config: Config) -> dict[str, float]:
    """What the network gets on the novel objects with perfect segmentation (their test frames
    cut out by their true masks) and on clean images (their turntable views), beside its
    accuracy on their webcam frames: the share of the gap that segmentation and the camera each
    leave, on the same objects.  ``true_mask`` is the same over all 24 test objects."""
    wc = setup.webcam

    def accuracy(objects: list[int]) -> float:
        idx = np.concatenate([setup.frames[o] for o in objects])
        cuts = []
        for i in idx:
            frame, depth = setup.view(i)
            cuts.append(setup.pipeline.cut_out(frame, wc.masks[i], depth))
        X = setup.prep(np.stack(cuts))
        return float(100 * (predict_proba(setup.model, X).argmax(1) == wc.labels[idx]).mean())

    novel = [o for o in setup.objects if o in setup.novel]
    tt = with_grips(load_dataset("synthetic-turntable", config, progress=False), len(wc.classes))
    nov = np.flatnonzero(np.isin(tt.object_ids, novel))
    clean = float(100 * (predict_proba(setup.model, setup.prep(tt.images[nov])).argmax(1) == tt.labels[nov]).mean())
    return {"true_mask": accuracy(setup.objects), "true_mask_novel": accuracy(novel), "novel_turntable_views": clean}


def distance_table(setup: RealtimeSetup) -> dict[str, Any]:
    """How well the depth channel gives the hand's distance: per test frame, the scale the
    pipeline applied against the true one (the webcam's distance factor in the generator's
    conditions: a frame taken from 1.3 times the nominal distance needs a 1.3 times smaller
    window), as the median and 90th percentile of the absolute error (%); and the true factors'
    range."""
    wc = setup.webcam
    conds = wc.meta.get("conditions")
    idx = np.concatenate([setup.frames[o] for o in setup.objects])
    if not conds or wc.depth is None:
        return {}
    err, true = [], []
    with opencv_one_thread():
        for i in idx:
            snap = setup.pipeline(*setup.view(i))
            if snap.found and snap.distance is not None:
                s_true = float(conds[i]["distance_scale"])
                err.append(100 * abs(setup.pipeline.scale / snap.scale / s_true - 1))
                true.append(s_true)
    if not err:
        return {}
    return {"frames": len(err), "median_error_pct": float(np.median(err)), "p90_error_pct": float(np.percentile(err, 90)),
            "true_factor_range": [float(min(true)), float(max(true))], "reference_depth_m": setup.pipeline.reference_depth}


def webcam_box_size(setup: RealtimeSetup) -> float:
    """The median longest side (frame pixels) of the test objects' own boxes in the webcam
    frames: the apparent size the pipeline and the network are made for."""
    wc = setup.webcam
    idx = np.concatenate([setup.frames[o] for o in setup.objects])
    boxes = [mask_box(wc.masks[i]) for i in idx]
    return float(np.median([max(b[2], b[3]) for b in boxes if b is not None]))


def before(config: Config, grips: int | None) -> dict[str, Any]:
    """The test as this book first ran it: the network trained on the clean turntable images
    only (the cnn section's epochs, no randomised frames, an unweighted loss) and the first pipeline."""
    setup = prepare_realtime(with_class_weights(config, False), False, copies=0, grips=grips, epochs=config.cnn.epochs)
    m, _ = evaluate(dataclasses.replace(setup, pipeline=SnapshotPipeline.first_version(setup.pipeline)))
    return summary(m)


def photos_for(ctx: Context) -> Any:
    """The labelled real photographs the network is also scored on: Cornell's photos that have a
    DeGol grasp type (collapsed to three grips), when Cornell is located; else None (and None,
    with a warning, when none of its photos is labelled)."""
    import warnings

    if locate("cornell", ctx.data).path is None:
        return None
    with warnings.catch_warnings():  # notes that concern grasping, not the grip: rectangles with a NaN
        warnings.filterwarnings("ignore", message=r".*\(NaN corner\)")  # corner, labels of photos not in this copy
        warnings.filterwarnings("ignore", message=r".*labels for \d+ image\(s\) that are not in")
        ds = load_dataset("cornell", ctx.config, ctx.data, progress=False, with_depth=False, on_missing_label="skip")
    if not (ds.labels >= 0).any():
        warnings.warn(f"{ds.meta.get('root', 'cornell')}: no photo has a DeGol grasp type (degol_grasp_types.json "
                      "beside it): the real-time network is not scored on real photographs", stacklevel=2)
        return None
    return ds


@experiment("realtime", "computer-based real-time test: 24 objects x views of webcam frames through the snapshot pipeline; "
                        "with --dataset coil100 or aloi the network is trained on that real set",
            datasets=("synthetic-webcam", "coil100", "aloi"),
            params=(_augment_param(), _grips_param(),
                    Param("seeds", int, None, "networks trained for the spread (default: the config's realtime.seeds)"),
                    Param("mix", bool, False, "with a real --dataset: train on the synthetic turntable library as well"),
                    Param("unweighted", bool, True, "with realtime.class_weights, on the synthetic library: also train "
                                                    "the same seeds' networks with an unweighted loss, to show what "
                                                    "the weighting bought"),
                    Param("save_model_to", str, None, "save the network with its snapshot pipeline and preprocessing "
                                                      "to this file, for 'visgrasp predict-grip'", affects_results=False)))
def realtime(ctx: Context, augment: str | None = None, grips: int | None = None, seeds: int | None = None,
             mix: bool = False, save_model_to: str | None = None, unweighted: bool = True) -> Outcome:
    """The test on the network trained with the config's seed, plus ``seeds - 1`` (default
    ``realtime.seeds - 1``) more networks (other initialisation and shuffling, the same data) for the spread; where the
    errors come from: the segmentation table, and the same network on the test objects cut out
    by their true masks (perfect segmentation) and on the novel objects' turntable views.  With
    ``realtime.class_weights`` and ``unweighted``, on the synthetic library, the same seeds'
    networks are also trained with an unweighted loss (``metrics["unweighted"]``, like
    ``metrics["seeds"]``), so the record shows what the weighting bought.

    With a real ``--dataset`` (COIL-100, ALOI) the network is trained on its photographs (a third
    of its objects held out and scored on their own photographs), with ``mix`` on the synthetic
    library as well; the test frames are the same.  Where Cornell is located, every network is
    also scored on its photographs (:func:`~visgrasp_lite.realtime.photos.photo_test`)."""
    if save_model_to:
        check_model_path(save_model_to)
    names = parse_augmentations(augment) if augment is not None else None
    cfg = ctx.config
    library = real_library(cfg, ctx.dataset, ctx.data, ctx.progress) if ctx.dataset in ("coil100", "aloi") else None
    if mix and library is None:
        raise ValueError("mix=true mixes a real training set with the synthetic one: give --dataset coil100 or aloi")
    setup = prepare_realtime(cfg, ctx.progress, augmentations=names, grips=grips, library=library, mix=mix)
    photos = photos_for(ctx)
    memo = SnapshotMemo()  # the networks for the spread classify the same snapshots
    metrics, rows = evaluate(setup, memo)
    metrics["ceilings"] = ceilings(setup, cfg)
    pipe, has_depth = setup.pipeline, setup.webcam.depth is not None
    uses_mask, uses_size = has_depth and pipe.depth_margin > 0, has_depth and pipe.reference_depth > 0
    if pipe.refine_iters > 0 or uses_mask:  # the same network on the edge pipeline's masks
        metrics["unrefined"] = with_pipeline(setup, refine_iters=0, depth_margin=0.0)
    if uses_mask or uses_size:  # ... and on the pipeline without the depth channel
        metrics["without_depth"] = with_pipeline(setup, reference_depth=0.0, depth_margin=0.0)
    if uses_mask:  # ... and with the depth's distance (when used) but the mask from the edges (and GrabCut)
        metrics["without_depth_mask"] = with_pipeline(setup, depth_margin=0.0)
    if uses_size:
        metrics["distance"] = distance_table(setup)
    if library is None:  # the pipeline's own errors (the same whatever the network) and the test as first run
        metrics["segmentation"] = segmentation_table(setup)
        metrics["before"] = before(cfg, grips)
    else:
        metrics["real_held_out"] = held_out_accuracy(setup, library)
    photo_rows: list[dict[str, Any]] = []
    if photos is not None:
        metrics["photos"], photo_rows = photo_test(RealtimeGripModel.from_setup(setup), photos, ctx.progress)
        metrics["photos"]["webcam_median_box_px"] = webcam_box_size(setup)
    keys = ("accuracy", "accuracy_seen", "accuracy_novel", "per_grip")
    runs = [{k: metrics[k] for k in keys}]
    if photos is not None:
        runs[0]["photos"] = {k: metrics["photos"][k] for k in ("accuracy", "per_grip")}
    n_seeds = cfg.realtime.seeds if seeds is None else max(1, int(seeds))

    def another(c: Config, s: int) -> tuple[RealtimeSetup, dict[str, Any]]:
        """The network of seed ``cfg.seed + s`` trained under ``c``, and its test on the same frames."""
        other = prepare_realtime(c, False, augmentations=names, grips=grips, train_seed=cfg.seed + s,
                                 library=library, mix=mix)
        m, _ = evaluate(other, memo)
        return other, {k: m[k] for k in keys}

    for s in tqdm(range(1, n_seeds), desc="networks for the spread", disable=not ctx.progress, leave=False):
        other, run = another(cfg, s)
        runs.append(run)
        if photos is not None:
            pm, _ = photo_test(RealtimeGripModel.from_setup(other), photos)
            runs[-1]["photos"] = {k: pm[k] for k in ("accuracy", "per_grip")}
    metrics["seeds"] = spread(runs, cfg.seed)
    if unweighted and library is None and cfg.realtime.class_weights:  # what the weighting bought: the same seeds unweighted
        plain = [another(with_class_weights(cfg, False), s)[1]
                 for s in tqdm(range(len(runs)), desc="networks with an unweighted loss", disable=not ctx.progress,
                               leave=False)]
        metrics["unweighted"] = spread(plain, cfg.seed)
    if photos is not None:
        acc = [r["photos"]["accuracy"] for r in runs]
        metrics["photos"].update(accuracy_mean=float(np.mean(acc)), accuracy_min=float(np.min(acc)),
                                 accuracy_max=float(np.max(acc)))
    if save_model_to:
        metrics["saved_model"] = str(RealtimeGripModel.from_setup(setup).save(save_model_to))
    data = fingerprint(setup.webcam.fingerprint(), library.fingerprint() if library is not None else "",
                       photos.fingerprint() if photos is not None else "")
    return Outcome(metrics=metrics, thesis=thesis.REALTIME, data_fingerprint=data,
                   artifacts={"setup": setup, "rows": rows, "photos": photos, "photo_rows": photo_rows,
                              "library": library})


def spread(runs: list[dict[str, Any]], seed: int) -> dict[str, Any]:
    """Networks trained with seeds ``seed``, ``seed + 1``, ... (``runs``: each one's accuracy,
    seen, novel and per grip): each accuracy's mean, min and max, and each grip's worst."""
    return {"train_seeds": [seed + s for s in range(len(runs))], "runs": runs,
            **{f"{k}_{stat}": float(fn([r[k] for r in runs]))
               for k in ("accuracy", "accuracy_seen", "accuracy_novel")
               for stat, fn in (("mean", np.mean), ("min", np.min), ("max", np.max))},
            "per_grip_min": {g: float(min(r["per_grip"][g] for r in runs)) for g in runs[0]["per_grip"]}}


@experiment("realtime-finetune", "whether the ImageNet backbone fine-tuned on a real library's grips carries them to the "
                                 "Cornell photographs, beside the small CNN trained on the same library",
            datasets=("coil100", "aloi"))
def realtime_finetune(ctx: Context) -> Outcome:
    """The small CNN trained on the real library alone (as ``realtime --dataset``, from the
    network cache when it is there) scored on the labelled Cornell photos, which gives each
    photo's snapshot box; then :func:`~visgrasp_lite.realtime.photos.finetuned_reference` on the
    same library and boxes, with ``realtime.finetune_*``'s sizes.  ``small_cnn`` holds the small
    CNN's scores on the same photos as the fine-tuned network's (those with a box), and on all
    of them (``all_photos``).  Needs Cornell located."""
    cfg = ctx.config
    photos = photos_for(ctx)
    if photos is None:
        raise ParamError("realtime-finetune scores on the Cornell photographs with DeGol grasp types: locate Cornell "
                         "(VISGRASP_CORNELL or --data cornell=DIR)")
    library = real_library(cfg, ctx.dataset, ctx.data, ctx.progress)
    setup = prepare_realtime(cfg, ctx.progress, library=library)
    cnn, rows = photo_test(RealtimeGripModel.from_setup(setup), photos, ctx.progress)
    rt = cfg.realtime
    ref = finetuned_reference(photos, rows, library, rt.finetune_size, rt.finetune_epochs, rt.finetune_lr,
                              rt.finetune_step, cfg.seed, progress=ctx.progress)
    boxed = [r for r in rows if r["box"] is not None and r["truth"] in GRIPS3]  # the photos the fine-tuning scores
    truth = np.array([GRIPS3.index(r["truth"]) for r in boxed], int)
    pred = np.array([GRIPS3.index(r["pred"]) if r["pred"] in GRIPS3 else -1 for r in boxed], int)
    small = {**(photo_scores(pred, truth) if boxed else {}), "photos": len(boxed),
             "all_photos": {k: cnn[k] for k in ("photos", "accuracy", "per_grip", "predicted", "majority")}}
    metrics = {"finetuned": ref, "small_cnn": small, "training": setup.training}
    return Outcome(metrics=metrics, thesis={}, data_fingerprint=fingerprint(library.fingerprint(), photos.fingerprint()),
                   artifacts={"photos": photos, "photo_rows": rows, "library": library})


ABLATION = ("none", "all") + tuple(f"all-{a}" for a in AUGMENTATIONS)


@experiment("realtime-ablation", "what each domain randomisation buys: the real-time test with none, all and all but one",
            datasets=("synthetic-webcam",),
            params=(Param("variants", "strs", None, f"variants to run (default: {', '.join(ABLATION)})"),))
def realtime_ablation(ctx: Context, variants: tuple[str, ...] | None = None) -> Outcome:
    """One network per variant, each trained on every ``realtime.ablation_view_step``-th clean
    turntable image plus ``realtime.ablation_copies`` frames of each made with the variant's
    augmentations (``none``: the object on black through the pipeline, so every variant has as
    many images; the same random draws for the augmentations a variant keeps), tested on the
    same frames."""
    cfg = ctx.config
    rows: dict[str, Any] = {}
    memo = SnapshotMemo()  # every variant's network classifies the same snapshots
    for v in tqdm(variants or ABLATION, desc="ablation variants", disable=not ctx.progress, leave=False):
        setup = prepare_realtime(cfg, False, augmentations=parse_augmentations(v), copies=cfg.realtime.ablation_copies,
                                 view_step=cfg.realtime.ablation_view_step)
        m, _ = evaluate(setup, memo)
        rows[v] = summary(m)
        rows[v]["augmentations"] = list(parse_augmentations(v))
        rows[v]["pipeline_found_share"] = setup.training.get("pipeline_found_share")
    webcam = load_dataset("synthetic-webcam", cfg, progress=False)
    return Outcome(metrics={"variants": rows, "copies": cfg.realtime.ablation_copies,
                            "view_step": cfg.realtime.ablation_view_step,
                            "epochs": cfg.realtime.epochs or cfg.cnn.epochs},
                   thesis={}, data_fingerprint=webcam.fingerprint())


def trigger_durations(levels=TRIGGER_LEVELS, seeds=TRIGGER_SEEDS) -> dict[str, Any]:
    """The shortest flexion (ms) that takes a snapshot through Eq 3.1 and the 300 ms rule, per
    activation level, for simulated users calibrated with each seed."""
    out: dict[str, Any] = {}
    for level in levels:
        ms = []
        for s in seeds:
            emg = EMGSimulator(seed=s)
            ms.append(1000 * shortest_trigger(Calibration.from_block(emg), emg, level))
        out[f"{level:g}"] = {"shortest_ms": ms, "min": float(np.min(ms)), "max": float(np.max(ms))}
    return {"levels": out, "seeds": list(seeds), "rule_ms": thesis.SNAPSHOT_TRIGGER_MS}


@experiment("control", "simulated user in the loop: 6 blocks x 24 objects, EMG, controller, manual vs automatic correction",
            datasets=("synthetic-webcam",), params=(_grips_param(),))
def control(ctx: Context, grips: int | None = None) -> Outcome:
    from scipy.stats import ttest_rel

    setup = prepare_realtime(ctx.config, ctx.progress, grips=grips)
    classes = tuple(setup.webcam.classes)
    user = SimulatedUser()
    seed = ctx.config.seed
    with opencv_one_thread():  # the same snapshots on every run
        manual = run_protocol(setup, user, seed, block6="manual")
        auto = run_protocol(setup, user, seed, block6="automatic")
        none = run_protocol(setup, user, seed, blocks=6, block6=None)  # the control: block 6 without correction
    s = summarise(manual, classes)
    comp = {}
    for name, trials in (("manual", manual), ("automatic", auto), ("none", none)):
        b6 = summarise([t for t in trials if t["block"] == 6], classes)["per_block"]["6"]
        comp[name] = {**{k: b6[k] for k in ("success_rate", "trial_time_s", "corrections")},
                      "snapshots": float(np.mean([t["snapshots"] for t in trials if t["block"] == 6])),
                      "by_aim": correction_by_aim(trials)}
    t1 = [t["t_end"] for t in manual if t["block"] == 1]
    t6 = [t["t_end"] for t in manual if t["block"] == 6]
    tt = ttest_rel(t1, t6)
    s["block1_vs_block6_time"] = {"t": float(tt.statistic), "df": len(t1) - 1, "p": float(tt.pvalue)}
    s["success_rate_blocks_1_5"] = float(np.mean([s["per_block"][str(b)]["success_rate"] for b in range(1, 6)]))
    s["success_rate_block_6"] = s["per_block"]["6"]["success_rate"]
    s["success_block_6_first_grasp"] = s["per_block"]["6"]["success_first_grasp"]
    s["correction"] = comp
    s["trigger"] = trigger_durations()
    s["user"] = {k: v for k, v in vars(user).items() if not k.startswith("_")}
    s["training"] = setup.training
    s["classes"] = list(classes)
    return Outcome(metrics=s, thesis=thesis.CONTROL, data_fingerprint=setup.webcam.fingerprint(),
                   artifacts={"setup": setup, "manual": manual, "automatic": auto, "none": none})
