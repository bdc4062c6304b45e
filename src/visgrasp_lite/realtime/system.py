"""The camera half of the real-time system: a two-layer CNN trained between-object style on the
turntable library with 16 of the 24 test objects held out (novel), the snapshot pipeline
scaled to the webcam, and the test objects' webcam frames (thesis 3.4.6, 3.5.2)."""

from __future__ import annotations

import dataclasses
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch

from ..devices import to_device
from ..config import Config
from ..data import load_dataset
from ..data.base import GraspDataset
from ..data.io import DataError
from ..data.labels import GRIPS4, with_grips
from ..data.turntable_sets import dark_background_masks
from ..data.synthetic import turntable_camera
from ..grip.preprocess import Preprocess, preprocess_for
from ..grip.protocol import network
from ..models.cnn import GripCNN
from ..hashing import fingerprint
from ..paths import cache_dir
from ..timing import Stopwatch
from ..training import TrainSettings, fit_classifier, probabilities
from .augment import DomainRandomiser, mask_box, training_inputs
from .snapshot import SnapshotPipeline, object_distance

N_OBJECTS, N_NOVEL = 24, 16


def pipeline_for(config: Config) -> SnapshotPipeline:
    """The snapshot pipeline scaled so that objects keep the turntable images' apparent size."""
    tt, wc = config.turntable, config.webcam
    web_px_per_rad = (wc.height / 2) / np.tan(np.deg2rad(tt.fov_deg * 1.4) / 2)
    tt_px_per_rad = (tt.image_size / 2) / np.tan(np.deg2rad(tt.fov_deg) / 2)
    cam = turntable_camera(tt)
    base_row = float(cam.project(np.zeros((1, 3)))[0][0, 1] / tt.image_size)
    return SnapshotPipeline(out_size=tt.image_size, scale=web_px_per_rad / tt_px_per_rad, base_row=base_row)


def system_pipeline(config: Config, reference_depth: float = 0.0) -> SnapshotPipeline:
    """The pipeline the system classifies camera frames with: :func:`pipeline_for`'s, its mask
    read from the depth channel where it can be (``realtime.depth_segment_m``,
    :func:`~.snapshot.depth_mask`), refined by GrabCut (``realtime.refine_iters`` rounds,
    :func:`~.snapshot.refine_mask`), and,
    with ``realtime.depth_rescale``, each snapshot sized by the object's distance over
    ``reference_depth`` (m, :func:`training_distance`).  The training frames keep the unrefined
    masks: on two generated worlds, refining at test time only scored higher than refining both
    (measured while building it; the chapter measures what the refinement buys on the test)."""
    ref = float(reference_depth) if config.realtime.depth_rescale else 0.0
    return dataclasses.replace(pipeline_for(config), refine_iters=int(config.realtime.refine_iters), reference_depth=ref,
                               depth_margin=float(config.realtime.depth_segment_m))


def training_distance(tt: GraspDataset, train: np.ndarray) -> float:
    """The median distance (m) of the objects in the training images ``train``, each read from
    its own depth and mask as the pipeline reads a frame's (:func:`~.snapshot.object_distance`):
    the distance at which the network learnt the objects' apparent sizes; 0 when the set has no
    depth."""
    if tt.depth is None or tt.masks is None or not len(train):
        return 0.0
    d = [object_distance(tt.depth[i], tt.masks[i]) for i in train]
    d = [v for v in d if v is not None]
    return float(np.median(d)) if d else 0.0


@dataclass
class RealtimeSetup:
    """A trained network, the 24 test objects' webcam frames and the pieces to classify a frame."""

    model: GripCNN
    prep: Preprocess
    pipeline: SnapshotPipeline
    webcam: GraspDataset
    objects: list[int]
    novel: set[int]
    frames: dict[int, np.ndarray] = field(default_factory=dict)  # object -> webcam frame indices
    train_objects: set[int] = field(default_factory=set)  # objects whose turntable views trained the network
    training: dict[str, Any] = field(default_factory=dict)  # what the network was trained on

    def view(self, i: int) -> tuple[np.ndarray, np.ndarray | None]:
        """Webcam frame ``i`` and its depth channel (None when the webcam set has none)."""
        wc = self.webcam
        return wc.images[i], None if wc.depth is None else wc.depth[i]

    def classify(self, frame: np.ndarray, depth: np.ndarray | None = None) -> tuple[np.ndarray | None, dict[str, float], Any]:
        """Grip probabilities of one frame (None when no object is found), its timings in ms
        (``preprocess``: the snapshot pipeline and the network's preprocessing; ``classify``:
        the network), and the snapshot; ``depth``: the frame's depth channel (m), used when the
        pipeline reads the mask from it or rescales by distance."""
        x, snap, pre_ms = self.network_input(frame, depth)
        p, ms = self.network(x)
        return p, {"preprocess": pre_ms, **ms}, snap

    def network_input(self, frame: np.ndarray, depth: np.ndarray | None = None) -> tuple[np.ndarray | None, Any, float]:
        """The first half of :meth:`classify`: the frame's snapshot through the pipeline, the
        network's input from it (None when no object is found), and the ms the two took."""
        sw = Stopwatch()
        with sw("preprocess"):
            snap = self.pipeline(frame, depth)
            x = self.prep(snap.image) if snap.found else None
        return x, snap, sw.ms["preprocess"]

    def network(self, x: np.ndarray | None) -> tuple[np.ndarray | None, dict[str, float]]:
        """The second half of :meth:`classify`: the network's grip probabilities for a
        preprocessed snapshot (None when no object was found) and its time in ms."""
        if x is None:
            return None, {"classify": 0.0}
        sw = Stopwatch()
        with sw("classify"), torch.no_grad():
            p = probabilities(to_device(self.model).eval()(to_device(torch.from_numpy(x)))).cpu()[0].numpy()
        return p, dict(sw.ms)


def uniform_if_missing(p: np.ndarray | None, n_classes: int) -> np.ndarray:
    """A snapshot's grip probabilities, or every grip alike when no object was found."""
    return np.full(n_classes, 1 / n_classes) if p is None else p


def choose_objects(webcam: GraspDataset, seed: int, n: int = N_OBJECTS,
                   n_novel: int = N_NOVEL) -> tuple[list[int], set[int]]:
    """Six objects per grip where the webcam set has them (24 in all), 16 of them novel (4 per
    grip); with five grips, four per grip and the rest drawn from all."""
    rng = np.random.default_rng(seed)
    labels = webcam.object_labels()
    k = len(webcam.classes)
    per = n // k
    chosen, novel = [], set()
    for g in range(k):
        objs = list(rng.permutation([o for o, lab in labels.items() if lab == g]))[:per]
        chosen += objs
        novel |= set(objs[: max(0, min(len(objs) - 1, n_novel // k))])
    rest = [o for o in rng.permutation(list(labels)) if o not in chosen]
    chosen += rest[: max(0, n - len(chosen))]
    # top up the novel objects to n_novel, keeping at least one seen object of every grip
    for o in chosen:
        if len(novel) >= n_novel:
            break
        g = labels[o]
        seen_same = [q for q in chosen if labels[q] == g and q not in novel and q != o]
        if o not in novel and seen_same:
            novel.add(o)
    return [int(o) for o in chosen], {int(o) for o in novel}


def randomiser_for(config: Config, augmentations: tuple[str, ...] | None = None) -> DomainRandomiser:
    """Domain randomisation making frames of the webcam's size from the turntable images."""
    pipe = pipeline_for(config)
    names = config.realtime.augmentations if augmentations is None else augmentations
    return DomainRandomiser((config.webcam.height, config.webcam.width), zoom=pipe.scale, augmentations=names,
                            scale_range=tuple(float(v) for v in config.realtime.jitter_scale))


def clutter_pool(tt: GraspDataset, webcam: GraspDataset) -> np.ndarray:
    """Turntable images that may be pasted as clutter: those of library objects that are not
    among the webcam set's objects at all (neither novel nor seen test objects)."""
    return np.flatnonzero(~np.isin(tt.object_ids, np.unique(webcam.object_ids)))


def training_set(config: Config, tt: GraspDataset, train: np.ndarray, prep: Preprocess,
                 clutter: np.ndarray, augmentations: tuple[str, ...] | None = None, copies: int | None = None,
                 progress: bool = True, view_step: int = 1) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """The real-time network's inputs and labels: the turntable images ``train`` (every
    ``view_step``-th image) as they are, plus ``copies`` frames of each made by domain
    randomisation (with no augmentation: the object on black through the same pipeline, so
    every variant has as many images), ``clutter`` the images clutter is cut from; and a
    summary for the record."""
    names = config.realtime.augmentations if augmentations is None else tuple(augmentations)
    copies = config.realtime.copies if copies is None else int(copies)
    if view_step > 1:
        train = np.intersect1d(train, np.arange(0, len(tt), view_step))
    X = prep(tt.images[train])
    y = tt.labels[train]
    info: dict[str, Any] = {"augmentations": list(names), "copies": copies, "clean_images": len(train),
                            "view_step": view_step, "clutter_images": len(clutter)}
    if copies > 0:
        aug = training_inputs(tt, randomiser_for(config, names), pipeline_for(config), prep, copies, config.seed,
                              progress=progress, view_step=view_step, clutter=clutter)
        rows = aug.of(train)
        X = np.concatenate([X, aug.X[rows].astype(np.float32)])
        y = np.concatenate([y, tt.labels[aug.source[rows]]])
        info.update(randomised_frames=len(rows), dropped_frames=int(aug.meta.get("dropped", 0)),
                    pipeline_found_share=float(100 * aug.by_pipeline[rows].mean()) if len(rows) else float("nan"))
    return X, y, info


def with_class_weights(config: Config, on: bool) -> Config:
    """``config`` with the real-time network's loss weighted by inverse grip frequency (``on``) or not."""
    return dataclasses.replace(config, realtime=dataclasses.replace(config.realtime, class_weights=bool(on)))


def train_network(config: Config, X: np.ndarray, y: np.ndarray, n_classes: int, train_seed: int,
                  epochs: int, progress: bool = True) -> tuple[GripCNN, bool]:
    """The two-layer CNN trained on ``X``, ``y`` (the loss weighted by inverse grip frequency
    with ``realtime.class_weights``); a network trained from the same inputs, settings, seed and
    torch thread count is read back from the cache instead (weights only), and the second value
    says so."""
    settings = dataclasses.replace(TrainSettings.from_config(config.cnn), epochs=epochs)
    balanced = bool(config.realtime.class_weights)
    key = fingerprint("realtime-net", X.tobytes(), y.tobytes(), dataclasses.asdict(settings), n_classes, train_seed, balanced,
                      torch.get_num_threads(), Path(sys.modules[GripCNN.__module__].__file__).read_bytes(),
                      Path(sys.modules[fit_classifier.__module__].__file__).read_bytes())
    path = Path(cache_dir()) / f"realtime-net-{key}.pt"
    torch.manual_seed(train_seed)
    model = network("21RMN", "synthetic-turntable", config.cnn, X.shape[2:], n_classes)
    if path.exists():
        try:
            model.load_state_dict(torch.load(path, map_location="cpu", weights_only=True))
            return model, True
        except Exception:  # a damaged cache file: train again
            pass
    fit_classifier(model, X, y, settings, seed=train_seed, progress=progress, desc="two-layer CNN for the real-time tests",
                   class_weights=balanced)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    torch.save(model.state_dict(), tmp)
    os.replace(tmp, path)
    return model, False


def real_library(config: Config, name: str, data: Any = None, progress: bool = True) -> GraspDataset:
    """A real turntable set (``coil100``, ``aloi``) for the real-time network: its four-grip
    labels (COIL-100's shipped ones, or the CSV given for ALOI), every
    ``realtime.real_view_step``-th view, and object masks from its dark background (domain
    randomisation cuts the objects out with them)."""
    step = max(1, int(config.realtime.real_view_step))
    ds = load_dataset(name, config, data, progress=progress, view_step=step)
    if (ds.labels < 0).any() or tuple(ds.classes) != GRIPS4:
        raise DataError(f"{name}: the real-time network needs a four-grip label for every object "
                        f"({', '.join(GRIPS4)}); {int((ds.labels < 0).sum())} image(s) have none (ALOI ships none and the "
                        f"thesis's are private: set VISGRASP_ALOI_LABELS to a CSV 'object,grasp')")
    return dataclasses.replace(ds, masks=dark_background_masks(ds.images, name=str(ds.meta.get("root", name))))


def real_zoom(tt: GraspDataset, real: GraspDataset) -> float:
    """How much to shrink a real set's objects to the synthetic library's median apparent size:
    COIL-100 scales every object to fill its frame, so its pixels say nothing of size; ALOI's
    camera is the turntable's own (about 1)."""
    def median_extent(ds: GraspDataset) -> float:
        boxes = [mask_box(m) for m in ds.masks]
        return float(np.median([max(b[2], b[3]) for b in boxes if b is not None]))
    return median_extent(tt) / median_extent(real)


def hold_out(ds: GraspDataset, seed: int, share: float = 1 / 3) -> set[int]:
    """A ``share`` of each grip's objects (at least one where a grip has two or more), drawn with
    ``seed``: the real set's novel objects, never trained on."""
    rng = np.random.default_rng([seed, 1913])
    out: set[int] = set()
    labels = ds.object_labels()
    for g in range(len(ds.classes)):
        objs = sorted(o for o, lab in labels.items() if lab == g)
        k = int(round(share * len(objs))) if len(objs) > 2 else (1 if len(objs) == 2 else 0)
        out |= {int(o) for o in rng.permutation(objs)[:k]}
    return out


def framed(real: GraspDataset, zoom: float, pipeline: SnapshotPipeline) -> np.ndarray:
    """A real set's images as the network sees a snapshot: each object (its mask) shrunk by
    ``zoom`` to the synthetic library's apparent size and moved to the lower centre on black by
    the pipeline's last stage, (N, out, out, 3) uint8."""
    z = pipeline.scale * zoom  # webcam pixels per real-image pixel
    out = []
    for img, m in zip(real.images, real.masks):
        size = (max(1, int(round(img.shape[1] * z))), max(1, int(round(img.shape[0] * z))))
        small = cv2.resize(img, size, interpolation=cv2.INTER_AREA if z < 1 else cv2.INTER_LINEAR)
        mask = cv2.resize(m.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0
        out.append(pipeline.cut_out(small, mask))
    return np.stack(out)


def real_training_set(config: Config, tt: GraspDataset, real: GraspDataset, train: np.ndarray, prep: Preprocess,
                      augmentations: tuple[str, ...] | None = None, copies: int | None = None,
                      progress: bool = True) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """The real set's images ``train``, each framed as a snapshot (:func:`framed`: the objects
    shrunk to the synthetic library's median apparent size, :func:`real_zoom`, measured on
    these training images only) plus ``copies`` domain-randomised frames of each (clutter cut
    from the other training objects), like :func:`training_set` for the synthetic library; and
    a summary for the record."""
    names = config.realtime.augmentations if augmentations is None else tuple(augmentations)
    copies = config.realtime.copies if copies is None else int(copies)
    part = real.subset(train)
    pipe = pipeline_for(config)
    zoom = real_zoom(tt, part)
    X = prep(framed(part, zoom, pipe))
    y = part.labels
    info: dict[str, Any] = {"real_images": len(part), "real_zoom": zoom, "real_view_step": config.realtime.real_view_step,
                            "real_objects_trained_ids": sorted(int(o) for o in np.unique(part.object_ids))}
    if copies > 0:
        rand = dataclasses.replace(randomiser_for(config, names), zoom=pipe.scale * zoom)
        aug = training_inputs(part, rand, pipe, prep, copies, config.seed, progress=progress)
        X = np.concatenate([X, aug.X.astype(np.float32)])
        y = np.concatenate([y, part.labels[aug.source]])
        info.update(real_randomised_frames=len(aug.X),
                    real_pipeline_found_share=float(100 * aug.by_pipeline.mean()) if len(aug.X) else float("nan"))
    return X, y, info


def prepare_realtime(config: Config, progress: bool = True, augmentations: tuple[str, ...] | None = None,
                     copies: int | None = None, grips: int | None = None, train_seed: int | None = None,
                     view_step: int = 1, epochs: int | None = None, library: GraspDataset | None = None,
                     mix: bool = False) -> RealtimeSetup:
    """Train the between-object two-layer CNN without the novel objects (on the turntable images
    and their domain-randomised frames) and collect the test frames; ``grips``: 4 (the thesis)
    or 5 (with lateral), default the config's; ``train_seed`` seeds the network's initialisation
    and shuffling (default: the config's seed; the data do not change with it); ``epochs``
    defaults to ``realtime.epochs`` (or the cnn section's).

    ``library``: a real turntable set from :func:`real_library` to train on instead (a third of
    its objects held out, :func:`hold_out`), and with ``mix`` the synthetic library as well;
    the test frames are the same synthetic webcam frames either way (without ``mix`` all 24
    test objects are novel to the network, none seen)."""
    grips = config.realtime.grips if grips is None else int(grips)
    if library is not None and grips != 4:
        raise ValueError(f"{library.name} has four-grip labels: train on it with grips=4, not {grips}")
    if mix and library is None:
        raise ValueError("mix=True mixes a real set with the synthetic library: give the real set (library=)")
    tt = with_grips(load_dataset("synthetic-turntable", config, progress=progress), grips)
    webcam = with_grips(load_dataset("synthetic-webcam", config, progress=progress), grips)
    objects, novel = choose_objects(webcam, config.seed)
    train = np.flatnonzero(~np.isin(tt.object_ids, list(novel)))
    prep = preprocess_for("synthetic-turntable")
    if library is None or mix:
        X, y, info = training_set(config, tt, train, prep, clutter_pool(tt, webcam), augmentations, copies, progress,
                                  view_step)
    else:
        X, y = np.zeros((0, 1, *prep.size), np.float32), np.zeros(0, int)
        info = {"augmentations": list(config.realtime.augmentations if augmentations is None else augmentations),
                "copies": config.realtime.copies if copies is None else int(copies), "clean_images": 0}
        train = train[:0]
    info["library"] = "synthetic-turntable" if library is None else (
        f"{library.name}+synthetic-turntable" if mix else library.name)
    if library is not None:
        held = hold_out(library, config.seed)
        real_train = np.flatnonzero(~np.isin(library.object_ids, list(held)))
        Xr, yr, info_r = real_training_set(config, tt, library, real_train, prep, augmentations, copies, progress)
        X, y = np.concatenate([X, Xr]), np.concatenate([y, yr])
        info.update(info_r, real_objects_trained=len(info_r["real_objects_trained_ids"]),
                    real_objects_held_out=sorted(held))
        if not mix:  # no synthetic object was trained on: every test object is novel to this network
            novel = set(objects)
    train_seed = config.seed if train_seed is None else int(train_seed)
    epochs = (config.realtime.epochs or config.cnn.epochs) if epochs is None else int(epochs)
    model, reused = train_network(config, X, y, len(tt.classes), train_seed, epochs, progress)
    info.update(epochs=epochs, train_seed=train_seed, network_from_cache=reused,
                class_weights=bool(config.realtime.class_weights),
                grip_counts={g: int(n) for g, n in zip(tt.classes, np.bincount(y, minlength=len(tt.classes)))})
    frames = {o: np.flatnonzero(webcam.object_ids == o) for o in objects}
    reference = training_distance(tt, train if len(train) else np.arange(len(tt)))  # real-only: the frames were
    #                                                        shrunk to the synthetic library's apparent size
    info.update(reference_depth_m=reference if config.realtime.depth_rescale else None,
                jitter_scale=list(config.realtime.jitter_scale))
    return RealtimeSetup(model, prep, system_pipeline(config, reference), webcam, objects, novel, frames,
                         {int(o) for o in np.unique(tt.object_ids[train])}, info)


def held_out_accuracy(setup: RealtimeSetup, library: GraspDataset) -> dict[str, Any]:
    """The network on the real set's held-out objects' own photographs (between-object, never
    trained on), framed as its training images were: accuracy overall and per grip, and the
    majority class's share."""
    from ..training import predict_proba

    held = setup.training.get("real_objects_held_out", [])
    idx = np.flatnonzero(np.isin(library.object_ids, held))
    if not len(idx):
        return {"accuracy": float("nan"), "images": 0, "objects": 0}
    pred = predict_proba(setup.model, setup.prep(framed(library.subset(idx), setup.training["real_zoom"],
                                                        setup.pipeline))).argmax(1)
    y = library.labels[idx]
    return {"accuracy": float(100 * (pred == y).mean()), "images": int(len(idx)), "objects": len(held),
            "per_grip": {g: float(100 * (pred[y == k] == k).mean()) if (y == k).any() else float("nan")
                         for k, g in enumerate(library.classes)},
            "majority": float(100 * max(np.mean(y == k) for k in range(len(library.classes))))}
