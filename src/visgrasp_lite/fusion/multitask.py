"""The multi-task FCRN of thesis 5.2.1 (Fig 5.1): one encoder and decoder, two heads (one
depth channel and M grasp maps), trained on loss = 1 x Eq 4.4 + 0.5 x Eq 4.2 on depth; and,
with a grip head as the third task, design A2 (Fig 5.3).

It is chapter 4's :class:`~visgrasp_lite.grasp.detector.GraspDetector` with more heads: the
same training loop, cached encoder features, ranking and evaluation; only the network, the
targets and the loss differ (the detector's hooks)."""

from __future__ import annotations

import os
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch
from torch import nn

from ..config import FCRNConfig
from ..devices import to_device
from ..data.base import GraspDataset
from ..grasp.crop import dihedral
from ..grasp.detector import GraspDetector, Prepared, fcrn_config, prepare, read_model, write_model
from ..grasp.loss import meta_loss
from ..models.fcrn import FCRN
from ..models.pretrained import normalize
from .depth import DepthScale, crop_depths

MODEL_FORMAT = "visgrasp-lite multitask fcrn 1"


def prepare_tasks(ds: GraspDataset, size: int) -> Prepared:
    """:func:`~visgrasp_lite.grasp.detector.prepare`'s crops with each crop's depth (metres,
    at the maps' resolution) and grip label attached."""
    prep = prepare(ds, size)
    prep.depth = crop_depths(ds, prep.crops, size // 2)
    prep.labels = np.asarray(ds.labels)
    return prep


class TaskTargets:
    """A batch of targets of every head: grasp maps (N, h, w), normalised depth and its mask
    (N, h, w), grip labels (N,)."""

    def __init__(self, maps: torch.Tensor, depth: torch.Tensor, mask: torch.Tensor, labels: torch.Tensor):
        self.maps, self.depth, self.mask, self.labels = maps, depth, mask, labels

    def __len__(self) -> int:
        return len(self.maps)


def depth_loss(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Eq 4.2 on depth: the squared L2 distance over the pixels with a ground truth, per
    sample, averaged over the batch."""
    return (((pred - target) ** 2) * mask).flatten(1).sum(1).mean()


def multitask_terms(out: dict[str, torch.Tensor], t: TaskTargets, fg_weight: float = 0.0) -> dict[str, torch.Tensor]:
    """Each task's loss on a batch: ``grasp`` (the meta-loss, Eq 4.4), ``depth`` (Eq 4.2 on
    the pixels with a ground truth) and ``grip`` (cross-entropy), for the heads the network has."""
    terms = {"grasp": meta_loss(out["maps"], t.maps, fg_weight=fg_weight)}
    if "depth" in out:
        terms["depth"] = depth_loss(out["depth"], t.depth, t.mask)
    if "logits" in out:
        terms["grip"] = nn.functional.cross_entropy(out["logits"], t.labels)
    return terms


def multitask_loss(terms: dict[str, torch.Tensor], depth_weight: float = 0.5, grip_weight: float = 0.0) -> torch.Tensor:
    """Thesis 5.2.1: 1 x grasp + ``depth_weight`` x depth; with a grip head (A2), +
    ``grip_weight`` x the grip's cross-entropy."""
    loss = terms["grasp"]
    if "depth" in terms:
        loss = loss + depth_weight * terms["depth"]
    if "grip" in terms:
        loss = loss + grip_weight * terms["grip"]
    return loss


class MultiTaskDetector(GraspDetector):
    """``MultiTaskDetector(cfg, M, depth_weight=0.5)`` is the multi-task FCRN (depth + M maps);
    with ``classes`` and ``grip_weight`` it also classifies the grip (design A2).  ``fit`` takes
    crops from :func:`prepare_tasks`.  Augmentation is off: depth is not transformed with the image."""

    def __init__(self, cfg: FCRNConfig, hypotheses: int, depth_weight: float = 0.5, grip_weight: float = 0.0,
                 classes: int = 0, class_from: str = "encoder", class_dropout: float = 0.5, model: FCRN | None = None):
        super().__init__(replace(cfg, augment=False, copies=0), hypotheses, model)
        self.depth_weight, self.grip_weight = float(depth_weight), float(grip_weight)
        self.classes, self.class_from, self.class_dropout = int(classes), class_from, float(class_dropout)

    def fit(self, data: Prepared, idx: np.ndarray, seed: int, **kwargs: Any) -> "MultiTaskDetector":
        if data.depth is None or (self.classes and data.labels is None):
            raise ValueError("the multi-task FCRN needs crops with depth (and labels for a grip head): "
                             "use fusion.multitask.prepare_tasks")
        running: dict[str, float] = {}
        self._running = running
        user_hook = kwargs.pop("after_epoch", None)
        parts: dict[str, list[float]] = {}

        def hook(epoch: int, det: "GraspDetector") -> None:
            n = running.pop("n", 1.0)
            for k in list(running):
                parts.setdefault(k, []).append(running.pop(k) / n)
            if user_hook is not None:
                user_hook(epoch, det)

        super().fit(data, idx, seed, after_epoch=hook, **kwargs)
        self.history.update(parts)  # per epoch: the total and each task's mean loss
        return self

    def _build(self, cfg: FCRNConfig, hypotheses: int, pretrained: bool) -> FCRN:
        net = FCRN(hypotheses, cfg.encoder, pretrained=pretrained, skips=cfg.skips, width=cfg.decoder_width,
                   dropout=cfg.dropout, depth=True, classes=self.classes, class_from=self.class_from,
                   class_dropout=self.class_dropout)
        return net.freeze_encoder() if cfg.freeze_encoder else net

    def _target(self, data: Prepared, i: int, rect: np.ndarray, view: int) -> Any:
        if not 0 <= view < 8:  # an augmented copy: its depth would need the copy's own transform
            raise ValueError(f"the multi-task FCRN's depth follows dihedral views 0 to 7 only, not view {view}")
        truth = data.depth[i]
        norm = DepthScale.of(truth).normalise(truth)
        d = dihedral(norm, np.zeros((0, 4, 2)), view)[0]
        m = dihedral((truth > 0).astype(np.float32), np.zeros((0, 4, 2)), view)[0]
        label = int(data.labels[i]) if data.labels is not None else -1
        return super()._target(data, i, rect, view), d, m, label

    def _collate(self, targets: list) -> TaskTargets:
        maps, depth, mask, labels = zip(*targets)
        return TaskTargets(torch.from_numpy(np.stack(maps)), torch.from_numpy(np.stack(depth)),
                           torch.from_numpy(np.stack(mask)), torch.tensor(labels, dtype=torch.long))

    def _loss(self, cfg: FCRNConfig) -> Callable[[Any, Any], torch.Tensor]:
        def loss(out: dict[str, torch.Tensor], t: TaskTargets) -> torch.Tensor:
            terms = multitask_terms(out, t, cfg.fg_weight)
            run = getattr(self, "_running", None)
            if run is not None:
                for k, v in terms.items():
                    run[k] = run.get(k, 0.0) + v.item() * len(t)
                run["n"] = run.get("n", 0.0) + len(t)
            return multitask_loss(terms, self.depth_weight if self.depth_weight else 0.0, self.grip_weight)
        return loss

    def _tasks(self) -> bool:
        return True

    @torch.no_grad()
    def predict_tasks(self, crops: np.ndarray, batch_size: int = 16) -> dict[str, np.ndarray]:
        """Every head's output for crops (N, S, S, 3): ``maps`` (N, M, S/2, S/2), ``depth``
        (N, S/2, S/2, normalised per crop as in training) and, with a grip head, ``logits``."""
        net = to_device(self._net()).eval()
        parts = [net.forward_tasks(to_device(normalize(crops[s:s + batch_size]))) for s in range(0, len(crops), batch_size)]
        return {k: torch.cat([p[k].cpu() for p in parts]).numpy() for k in parts[0]} if parts else {}

    def with_weights(self, state: dict[str, torch.Tensor]) -> "MultiTaskDetector":
        """This detector with a network of its shape holding ``state`` (weights from a file), ready to predict."""
        self.model = self._build(self.cfg, self.hypotheses, pretrained=False)
        self.model.load_state_dict(state)
        self.model.eval()
        return self

    def save(self, path: str | os.PathLike) -> Path:
        """As :meth:`GraspDetector.save`, with the heads' settings."""
        return write_model(path, {"format": MODEL_FORMAT, "state_dict": self._net().state_dict(),
                                  "hypotheses": self.hypotheses, "fcrn": asdict(self.cfg),
                                  "tasks": {"depth_weight": self.depth_weight, "grip_weight": self.grip_weight,
                                            "classes": self.classes, "class_from": self.class_from,
                                            "class_dropout": self.class_dropout}})

    @classmethod
    def load(cls, path: str | os.PathLike) -> "MultiTaskDetector":
        """A detector from :meth:`save`'s file; a clear error naming the file if it is not one."""
        def build(blob: dict) -> "MultiTaskDetector":
            return cls(fcrn_config(blob["fcrn"]), blob["hypotheses"], **blob["tasks"]).with_weights(blob["state_dict"])
        return read_model(path, MODEL_FORMAT, "a multi-task FCRN model", build)


def chapter_fcrn(config) -> FCRNConfig:
    """The FCRN recipe of this chapter's networks: the ``fcrn`` section's, with the grasp term's
    foreground weight ``fusion.grasp_fg_weight``, ``fusion.fcrn_epochs`` epochs (where set) and
    no augmented copies (depth is not transformed with the image)."""
    fu = config.fusion
    return replace(config.fcrn, fg_weight=fu.grasp_fg_weight, copies=0, epochs=config.fusion_fcrn_epochs())


def fold_detector(fc: FCRNConfig, fu, prep: Prepared, train: np.ndarray, seed: int, model_dir: str | os.PathLike,
                  reuse: bool = True) -> tuple[MultiTaskDetector, float | None]:
    """The multi-task FCRN (depth + ``fu.hypotheses`` maps) of one fold, and the seconds its
    training took (None when reused).  It is kept as a model file in ``model_dir``, named by a
    fingerprint of the crops, the training indices, the configs, the seed, the torch threads
    and the package's code, so that ``fusion`` reuses the networks ``multitask`` trained
    (``reuse=False`` always trains, and writes the file)."""
    import hashlib

    from ..hashing import fingerprint, source_fingerprint

    key = fingerprint({"images": hashlib.sha256(prep.images.tobytes()).hexdigest(), "ids": [str(i) for i in prep.ids],
                       "depth": hashlib.sha256(prep.depth.tobytes()).hexdigest(), "train": np.asarray(train).tolist(),
                       "fcrn": asdict(fc), "m": fu.hypotheses, "depth_weight": fu.depth_weight, "seed": int(seed),
                       "threads": torch.get_num_threads(), "code": source_fingerprint()})[:16]
    path = Path(model_dir) / f"multitask-M{fu.hypotheses}-{key}.pt"
    if reuse and path.is_file():
        return MultiTaskDetector.load(path), None
    import time

    t0 = time.perf_counter()
    det = MultiTaskDetector(fc, fu.hypotheses, fu.depth_weight).fit(prep, train, seed, progress=False)
    seconds = time.perf_counter() - t0
    det.save(path)
    return det, seconds


def predicted_depth_metres(det: MultiTaskDetector, prep: Prepared, idx: np.ndarray,
                           fixed: DepthScale | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The network's depth of crops ``idx`` back in metres, and the ground truth.  The
    network predicts depth normalised per crop; by default each crop's own ground-truth range
    maps it back (so the errors measure the depth's shape after the true shift and scale, what
    the per-crop normalisation of 5.2.1 implies), or, with ``fixed``, one range for every crop
    (say the training crops' mean: an estimate that uses no test ground truth)."""
    pred = det.predict_tasks(prep.images[idx])["depth"]
    truth = prep.depth[idx]
    out = np.stack([(fixed or DepthScale.of(t)).metres(p) for p, t in zip(pred, truth)])
    return out, truth


def mean_scale(prep: Prepared, idx: np.ndarray) -> DepthScale:
    """The mean depth range of crops ``idx`` (their ground truth): one range for all crops."""
    scales = [DepthScale.of(prep.depth[i]) for i in idx]
    return DepthScale(float(np.mean([s.lo for s in scales])), float(np.mean([s.hi for s in scales])))
