"""The grasp detector of thesis 4.3: the multi-hypothesis FCRN with its crop, belief maps and
ranking, as one object with ``fit`` / ``predict`` / ``save`` / ``load``.

``fit`` trains a fresh network with the package's one training loop: each step draws, per
sample, the largest-area ground truth (M = 1) or a random one (M > 1, or ``random_gt`` as in
4.5.3), augments image and rectangles together when the config says so, and minimises the
meta-loss (Eq 4.4; the L2 loss of Eq 4.2 for M = 1).  With a frozen encoder and no
augmentation (the CPU profiles), the encoder's features of every training crop, in each of
``dihedral`` exact views (mirror, right-angle turns) and of ``copies`` augmented copies drawn
once (as the thesis drew its augmented set once), are computed once and only the decoder
runs in the epochs: the same network and loss, at a fraction of the cost of a step
(``fcrn-recipe`` times both).  ``predict`` crops one image around the
object found from depth, predicts M maps, ranks them by the Gaussian-mixture fit (4.3.4) and
returns the rectangles in the image's own pixels, best first.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pickle
import warnings
import zipfile
from collections import OrderedDict
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np
import torch

from ..config import FCRNConfig
from ..data.base import GraspDataset
from ..models.fcrn import FCRN
from ..models.pretrained import normalize
from ..devices import to_device
from ..timing import Stopwatch
from torch import nn

from ..training import TrainSettings, fit, predict
from .beliefmap import BeliefMapCodec
from .crop import THESIS_CROP_PX, Crop, augment, dihedral, dihedral_rects, object_centre
from .geometry import GraspRectangle
from .loss import meta_loss
from .ranking import rank_hypotheses

MODEL_FORMAT = "visgrasp-lite fcrn 2"  # 2: up-projections as transposed convolutions


@dataclass
class Prepared:
    """The crops a detector sees (N, S, S, 3), their ground-truth rectangles in crop pixels,
    the image ids and each image's :class:`Crop` (to map predictions back).  ``features``
    keeps the frozen encoder's features of every crop once computed (see :meth:`views`), and
    ``scoring`` those of the crops an accuracy-only scoring reads (:meth:`scoring_features`)."""

    images: np.ndarray
    rects: list[np.ndarray]
    ids: np.ndarray
    crops: list[Crop]
    features: dict = field(default_factory=dict, repr=False)
    depth: np.ndarray | None = None  # (N, S/2, S/2) metres at the maps' resolution (multi-task targets), 0 = none
    labels: np.ndarray | None = None  # (N,) grip class per crop (design A2's third task)
    scoring: OrderedDict = field(default_factory=OrderedDict, repr=False)  # see :meth:`scoring_features`

    SCORING_KEPT = 3  # sets of crops whose full-precision features :meth:`scoring_features` keeps

    def scoring_features(self, net: FCRN, idx: np.ndarray, batch_size: int = 8) -> list[list[torch.Tensor]]:
        """The frozen encoder's features (full precision) of the crops ``idx``, batch by batch
        of ``batch_size`` as :func:`~visgrasp_lite.training.predict` computes them: the
        networks scored on the same crops (the recipe rows, the training crops of every M)
        decode them instead of each running the encoder again, and get the maps a full
        forward pass gives (on the CPU, to the bit).  Kept for the last :attr:`SCORING_KEPT`
        sets of crops, keyed by the encoder's weights and the crops' pixels (a network with
        other weights, or other images under the same indices, gets its own)."""
        idx = np.asarray(idx, np.int64)
        crops = self.images[idx]
        pixels = hashlib.blake2b(crops.tobytes(), digest_size=16)
        pixels.update(repr(crops.shape).encode())
        key = (encoder_fingerprint(net), pixels.hexdigest(), int(batch_size))
        out = self.scoring.get(key)
        if out is None:
            enc = to_device(net).eval()
            with torch.no_grad():
                out = [enc.features(to_device(normalize(crops[s:s + batch_size]).contiguous()))
                       for s in range(0, len(idx), batch_size)]
            self.scoring[key] = out
        try:
            self.scoring.move_to_end(key)
            while len(self.scoring) > self.SCORING_KEPT:
                self.scoring.popitem(last=False)
        except KeyError:  # (another thread sharing this object evicted it meanwhile: the features are still ours)
            pass
        return out

    def views(self, net: FCRN, views: int) -> list[list[torch.Tensor]]:
        """:func:`encoder_views` of every crop, computed on the first call for this encoder and
        number of views and kept: every fold and M of a run shares them (the encoder is frozen
        with its ImageNet weights, so they do not depend on the network being trained)."""
        key = (net.encoder_name, self.images.shape[1], views)
        if key not in self.features:
            self.features[key] = encoder_views(net, self.images, views)
        return self.features[key]

    def copies(self, net: FCRN, copies: int, translate_px: float, seed: int = 0
               ) -> tuple[list[list[torch.Tensor]], list[list[np.ndarray]]]:
        """``copies`` augmented copies of every crop (4.4.2's rotation, translation and scale,
        see :func:`augment`), drawn once, as the thesis drew its six: the frozen encoder's
        features of each copy, ``out[copy][level]`` (N, C, h, w), and each copy's rectangles,
        ``rects[copy][crop]``.  Crop ``i``'s copies depend only on ``(seed, i)``, not on the fold;
        a copy whose every rectangle left the crop is the crop itself.  Kept like :meth:`views`."""
        key = ("copies", net.encoder_name, self.images.shape[1], copies, float(translate_px), seed)
        if key not in self.features:
            images: list[list[np.ndarray]] = [[] for _ in range(copies)]
            rects: list[list[np.ndarray]] = [[] for _ in range(copies)]
            for i, (img, r) in enumerate(zip(self.images, self.rects)):
                rng = np.random.default_rng([seed, i])
                for c in range(copies):
                    img2, r2 = augment(img, r, rng, translate_px)
                    if not len(r2):  # (a crop without rectangles, too)
                        img2, r2 = img, r
                    images[c].append(img2)
                    rects[c].append(np.asarray(r2, np.float32))
            feats = [encoder_views(net, np.stack(images[c]), 1)[0] for c in range(copies)]
            self.features[key] = (feats, rects)
        return self.features[key]


def encoder_fingerprint(net: FCRN) -> str:
    """A digest of the encoder's weights and batch-norm statistics (what its features depend on)."""
    h = hashlib.blake2b(net.encoder_name.encode(), digest_size=16)
    for name, t in net.encoder.state_dict().items():
        h.update(name.encode())
        h.update(t.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()


def prepare(ds: GraspDataset, size: int) -> Prepared:
    """Crop every image of ``ds`` around its object (from depth) to ``size`` pixels."""
    imgs, rects, crops = [], [], []
    for i in range(len(ds)):
        c = Crop(object_centre(None if ds.depth is None else ds.depth[i], ds.images.shape[1:3]), size, ds.images.shape[2])
        im, r = c.apply(ds.images[i], ds.rectangles[i])
        imgs.append(im)
        rects.append(r)
        crops.append(c)
    return Prepared(np.stack(imgs), rects, ds.image_ids, crops)


def largest(rects: np.ndarray) -> int:
    """The index of the largest-area rectangle (the thesis's single ground truth, 4.4.2)."""
    return int(np.argmax([GraspRectangle.from_corners(r).area for r in rects]))


def build_fcrn(cfg: FCRNConfig, hypotheses: int, pretrained: bool = True) -> FCRN:
    """The FCRN a config describes, with M = ``hypotheses`` output maps."""
    net = FCRN(hypotheses, cfg.encoder, pretrained=pretrained, skips=cfg.skips, width=cfg.decoder_width,
               dropout=cfg.dropout)
    return net.freeze_encoder() if cfg.freeze_encoder else net


def train_settings(cfg: FCRNConfig, steps_per_epoch: int = 0) -> TrainSettings:
    """The optimiser and learning-rate schedule of a config."""
    return TrainSettings(cfg.epochs, cfg.batch_size, cfg.lr, 0.9, cfg.weight_decay, cfg.optimizer, cfg.schedule,
                         steps_per_epoch)


def fold_epochs(cfg: FCRNConfig, crops: int) -> int:
    """The epochs a fold network of the fcrn experiment trains for on ``crops`` training crops:
    the config's, or more where ``min_image_steps`` asks for more crop presentations in all."""
    if cfg.min_image_steps <= 0:
        return cfg.epochs
    return max(cfg.epochs, math.ceil(cfg.min_image_steps / max(1, crops)))


def for_set(cfg: FCRNConfig, crops: list[int]) -> FCRNConfig:
    """The config a run whose folds train on ``crops`` crops each uses: with ``small_set_views``
    dihedral views (or more, if ``dihedral`` asks) where ``min_image_steps`` raises any fold's
    epochs, else ``cfg`` as it is."""
    if any(fold_epochs(cfg, n) > cfg.epochs for n in crops):
        return replace(cfg, dihedral=max(cfg.dihedral, cfg.small_set_views))
    return cfg


def translate_px(cfg: FCRNConfig) -> float:
    """4.4.2's largest translation, 20 px at the thesis's crop scale, in this config's crop pixels."""
    return 20 * cfg.input_size / THESIS_CROP_PX


def dihedral_views(cfg: FCRNConfig) -> int:
    """How many dihedral views of every crop a config's cached-feature training reads (1 to 8)."""
    return max(1, min(8, cfg.dihedral))


def caches_features(cfg: FCRNConfig) -> bool:
    """Whether training computes the encoder's features once (frozen encoder, no augmentation)."""
    return cfg.freeze_encoder and not cfg.augment


def precompute_features(data: Prepared, cfg: FCRNConfig) -> None:
    """Compute, once, the frozen encoder's features that ``cfg``'s training reads (its dihedral
    views and augmented copies; nothing when it does not cache them), so that workers sharing
    ``data`` do not each compute them."""
    if caches_features(cfg):
        net = build_fcrn(cfg, 1)
        data.views(net, dihedral_views(cfg))
        if cfg.copies:
            data.copies(net, cfg.copies, translate_px(cfg))


def precompute_scoring(data: Prepared, cfg: FCRNConfig, crop_sets: Iterable[np.ndarray]) -> None:
    """Compute, once, the frozen encoder's features of each set of crops that accuracy-only
    scorings will read (:meth:`Prepared.scoring_features`, at most :attr:`Prepared.SCORING_KEPT`
    sets), so that every network scored on them, in this process or in a worker sharing
    ``data``, decodes the same kept features and none pays for them; nothing where ``cfg``'s
    encoder trains (its features change with every network)."""
    if not cfg.freeze_encoder:
        return
    net = build_fcrn(cfg, 1)
    for idx in crop_sets:
        data.scoring_features(net, idx)


class FeatureDecoder(nn.Module):
    """The FCRN seen from its encoder's features: what trains when the features are cached
    (``tasks``: every head's output as :meth:`FCRN.decode_tasks` gives it, not only the maps)."""

    def __init__(self, net: FCRN, tasks: bool = False):
        super().__init__()
        self.net, self.tasks = net, tasks

    def forward(self, features: tuple[torch.Tensor, ...]) -> Any:
        return self.net.decode_tasks(features) if self.tasks else self.net.decode(features)


class ImageTasks(nn.Module):
    """The FCRN on images, returning every head's output (:meth:`FCRN.forward_tasks`)."""

    def __init__(self, net: FCRN):
        super().__init__()
        self.net = net

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        return self.net.forward_tasks(x)


@torch.no_grad()
def encoder_views(net: FCRN, images: np.ndarray, views: int, batch_size: int = 64) -> list[list[torch.Tensor]]:
    """The frozen encoder's four feature maps of ``images`` (N, S, S, 3) in each of the first
    ``views`` dihedral views, stored in half precision: ``out[view][level]`` is (N, C, h, w)."""
    net.encoder.eval()
    out = []
    for k in range(views):
        parts = []
        for s in range(0, len(images), batch_size):
            batch = np.stack([dihedral(im, np.zeros((0, 4, 2)), k)[0] for im in images[s:s + batch_size]])
            parts.append([f.half().cpu() for f in to_device(net).features(to_device(normalize(batch)))])
        out.append([torch.cat([p[level] for p in parts]) for level in range(4)])
    return out


class GraspDetector:
    """Multi-hypothesis grasp detection: ``GraspDetector(cfg, M).fit(prepared, train_idx, seed)``,
    then ``predict(image, depth)`` or :meth:`predict_maps` on crops."""

    def __init__(self, cfg: FCRNConfig, hypotheses: int, model: FCRN | None = None):
        self.cfg, self.hypotheses, self.model = cfg, int(hypotheses), model
        self.codec = BeliefMapCodec.for_crop(cfg.input_size, only_clear=cfg.only_clear_maps)
        self.history: dict[str, list[float]] = {}

    def _net(self) -> FCRN:
        if self.model is None:
            raise RuntimeError("the detector has no network yet: fit or load it first")
        return self.model

    def fit(self, data: Prepared, idx: np.ndarray, seed: int, progress: bool = True, random_gt: bool = False,
            pretrained: bool = True, epochs: int | None = None,
            after_epoch: Callable[[int, "GraspDetector"], None] | None = None,
            init_from: "GraspDetector | None" = None) -> "GraspDetector":
        """Train a network on the crops ``idx`` of ``data`` (those with a rectangle): a fresh one,
        or one that starts from ``init_from``'s weights (fine-tuning, as sim-to-real does);
        ``after_epoch(epoch, detector)`` looks at the detector after each epoch."""
        m = self.hypotheses
        if self.cfg.copies < 0 or (self.cfg.copies and not caches_features(self.cfg)):
            raise ValueError(f"copies={self.cfg.copies}: augmented copies drawn once are a number >= 0, for a frozen "
                             "encoder with augment off (augment=True draws a fresh augmentation every step)")
        cfg = replace(self.cfg, batch_size=self.cfg.batch_size_single) if (m == 1 and self.cfg.batch_size_single) else self.cfg
        rng = np.random.default_rng(seed)
        torch.manual_seed(seed)
        self.model = self._build(cfg, m, pretrained)
        if init_from is not None:
            self.model.start_from(init_from._net())
        idx = np.array([i for i in idx if len(data.rects[i])])
        choose = (lambda r: int(rng.integers(len(r)))) if (m > 1 or random_gt) else largest
        size = data.images.shape[1]
        if caches_features(cfg):
            views = dihedral_views(cfg)
            if self.model.encoder_name != "lite0" or not pretrained:
                raise ValueError("cached features need the frozen ImageNet encoder (encoder lite0, pretrained)")
            feats = list(data.views(self.model, views))
            rects = [[dihedral_rects(data.rects[i], size, k) for k in range(views)] for i in idx]
            if cfg.copies:
                copy_feats, copy_rects = data.copies(self.model, cfg.copies, translate_px(cfg))
                feats += copy_feats
                rects = [r + [copy_rects[c][i] for c in range(cfg.copies)] for r, i in zip(rects, idx)]
                views += cfg.copies
            made: dict[tuple[int, int, int], Any] = {}  # each target encoded once: (crop, view, rectangle)
            biggest: dict[tuple[int, int], int] = {}  # the largest rectangle of (crop, view), found once

            def target(p: int, v: int) -> Any:
                if choose is largest:  # the same rectangle every epoch (its area search was 28 % of an M = 1 step)
                    if (p, v) not in biggest:
                        biggest[p, v] = largest(rects[p][v])
                    j = biggest[p, v]
                else:  # a random rectangle each step, drawn from the run's stream
                    j = choose(rects[p][v])
                if (p, v, j) not in made:
                    made[p, v, j] = self._target(data, int(idx[p]), rects[p][v][j], v)
                return made[p, v, j]

            def batches(_epoch: int) -> Iterable[tuple[tuple[torch.Tensor, ...], torch.Tensor]]:
                order = rng.permutation(len(idx))
                for s in range(0, len(order), cfg.batch_size):
                    pos = order[s:s + cfg.batch_size]
                    view = rng.integers(views, size=len(pos))
                    x = tuple(torch.stack([feats[v][level][idx[p]] for v, p in zip(view, pos)]).float()
                              for level in range(4))
                    yield x, self._collate([target(int(p), int(v)) for v, p in zip(view, pos)])
            module: nn.Module = FeatureDecoder(self.model, tasks=self._tasks())
        else:
            translate = translate_px(cfg)

            def batches(_epoch: int) -> Iterable[tuple[torch.Tensor, torch.Tensor]]:
                order = rng.permutation(idx)
                for s in range(0, len(order), cfg.batch_size):
                    images, targets = [], []
                    for i in order[s:s + cfg.batch_size]:
                        img, r = data.images[i], data.rects[i]
                        if cfg.augment:
                            img2, r2 = augment(img, r, rng, translate)
                            if len(r2):
                                img, r = img2, r2
                        images.append(img)
                        targets.append(self._target(data, int(i), r[choose(r)], 0))
                    yield normalize(np.stack(images)), self._collate(targets)
            module = ImageTasks(self.model) if self._tasks() else self.model

        settings = train_settings(cfg, math.ceil(len(idx) / cfg.batch_size))
        if epochs is not None:
            settings = replace(settings, epochs=epochs)
        hook = None if after_epoch is None else (lambda epoch, _net: after_epoch(epoch, self))
        self.history = fit(module, batches, self._loss(cfg), settings, progress, desc=f"FCRN M={m}", after_epoch=hook)
        self.model.eval()
        return self

    # What a subclass with more heads (thesis chapter 5's multi-task FCRN) changes: the
    # network, each sample's target, how targets are batched, the loss and whether the
    # training module returns every head's output.
    def _build(self, cfg: FCRNConfig, hypotheses: int, pretrained: bool) -> FCRN:
        return build_fcrn(cfg, hypotheses, pretrained)

    def _target(self, data: Prepared, i: int, rect: np.ndarray, view: int) -> Any:
        """The training target of crop ``i`` (in dihedral ``view``) for its chosen rectangle."""
        return self.codec.encode_crop(GraspRectangle.from_corners(rect))

    def _collate(self, targets: list) -> Any:
        return torch.from_numpy(np.stack(targets))

    def _loss(self, cfg: FCRNConfig) -> Callable[[Any, Any], torch.Tensor]:
        return lambda p, t: meta_loss(p, t, fg_weight=cfg.fg_weight)

    def _tasks(self) -> bool:
        return False

    def predict_maps(self, crops: np.ndarray, batch_size: int = 8) -> np.ndarray:
        """Belief maps (N, M, S/2, S/2) of crops (N, S, S, 3)."""
        return predict(self._net(), crops, batch_size, transform=normalize, channels_last=False).numpy()

    def scoring_maps(self, data: Prepared, idx: np.ndarray, batch_size: int = 8) -> np.ndarray:
        """:meth:`predict_maps` of the crops ``idx`` of ``data`` (on the CPU, the same to the bit)
        for a scoring that reads only accuracies: with a frozen encoder only the decoder runs,
        on :meth:`Prepared.scoring_features` (so its time is not the network's)."""
        net = self._net()
        if not (isinstance(net, FCRN) and net.encoder_frozen) or not len(idx):
            return self.predict_maps(data.images[np.asarray(idx, np.int64)], batch_size)
        feats = data.scoring_features(net, idx, batch_size)
        to_device(net).eval()
        with torch.no_grad():
            return torch.cat([net.decode(f).cpu() for f in feats]).numpy()

    def rank(self, maps: np.ndarray, sw: Stopwatch | None = None, fit_single: bool = True
             ) -> tuple[np.ndarray, list, list[GraspRectangle | None]]:
        """For one image's M maps: the ranking (best first), the mixture fits and the rectangle
        each map decodes to (crop pixels; None for a deformed map, ranked last; clear maps
        first).  ``sw`` times the two stages as ``conversion`` and ``ranking``.  A single map
        (M = 1) needs no ranking: with ``fit_single=False`` its mixture is not fitted (fits
        ``[None]``), as a scoring that reads only the order wants."""
        sw = sw or Stopwatch()
        with sw("conversion"):
            decoded, clear = zip(*[self.codec.read_crop(mp) for mp in maps])
        decoded = list(decoded)
        with sw("ranking"):
            if len(maps) == 1 and not fit_single:
                order, fits = np.zeros(1, int), [None]
            else:
                order, fits = rank_hypotheses(maps, [d is not None for d in decoded], clear)
        return order, fits, decoded

    def predict(self, image: np.ndarray, depth: np.ndarray | None = None) -> list[dict[str, Any]]:
        """Ranked rectangles (best first) in the original image's pixels for one RGB image."""
        c = Crop(object_centre(depth, image.shape[:2]), self.cfg.input_size, image.shape[1])
        img, _ = c.apply(image)
        maps = self.predict_maps(img[None])[0]
        order, fits, decoded = self.rank(maps)
        return [{"rank": rank, "hypothesis": int(h), "log_likelihood": fits[h].log_likelihood,
                 "corners": None if decoded[h] is None else c.to_image(decoded[h].points).tolist()}
                for rank, h in enumerate(order)]

    def save(self, path: str | os.PathLike) -> Path:
        """The network's weights, M and the config that built it, in one file of tensors and
        plain values (loaded with ``weights_only=True``: opening it runs no code)."""
        return write_model(path, {"format": MODEL_FORMAT, "state_dict": self._net().state_dict(),
                                  "hypotheses": self.hypotheses, "fcrn": asdict(self.cfg)})

    @classmethod
    def load(cls, path: str | os.PathLike) -> "GraspDetector":
        """A detector from :meth:`save`'s file; a clear error naming the file if it is not one."""
        def build(blob: dict) -> "GraspDetector":
            cfg = fcrn_config(blob["fcrn"])
            det = cls(cfg, blob["hypotheses"], build_fcrn(cfg, blob["hypotheses"], pretrained=False))
            det.model.load_state_dict(blob["state_dict"])
            return det
        det = read_model(path, MODEL_FORMAT, "an FCRN model", build)
        det.model.eval()
        return det


def fcrn_config(d: dict) -> FCRNConfig:
    """An :class:`FCRNConfig` from its saved dictionary."""
    return FCRNConfig(**{**d, "hypotheses": tuple(d["hypotheses"])})


def write_model(path: str | os.PathLike, blob: dict) -> Path:
    """Save a model file (tensors and plain values only, with the package version) atomically:
    written beside, then renamed; ``PATH.json`` beside it describes it (format, configuration,
    version, tensor shapes) for people and tools that do not load it."""
    from .. import __version__

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    blob = {**blob, "package_version": __version__}
    side = path.with_name(path.name + ".json")
    side_tmp = side.with_name(f".{side.name}.{os.getpid()}.tmp")
    try:  # an interrupted write leaves the previous file as it was
        torch.save(blob, tmp)
        side_tmp.write_text(json.dumps(_plain(blob), indent=2))
        os.replace(tmp, path)
        os.replace(side_tmp, side)
    finally:
        tmp.unlink(missing_ok=True)
        side_tmp.unlink(missing_ok=True)
    return path


def _plain(obj: Any) -> Any:
    """A model file's contents for its JSON description: tensors as their shapes."""
    if isinstance(obj, torch.Tensor):
        return f"tensor {list(obj.shape)}"
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def model_format(path: str | os.PathLike) -> str:
    """The ``format`` a model file written by :func:`write_model` declares (read with
    ``weights_only=True``); one error naming the file when it is missing or not one."""
    path = _model_file(path)
    try:
        blob = load_weights_only(path)
    except Exception as exc:
        raise ValueError(f"{path}: not a model file saved by visgrasp-lite ({load_failure(exc)})") from exc
    if not isinstance(blob, dict) or not isinstance(blob.get("format"), str):
        raise ValueError(f"{path}: not a model file saved by visgrasp-lite (no format entry)")
    return blob["format"]


def read_model(path: str | os.PathLike, fmt: str, what: str, build: Callable[[dict], Any]) -> Any:
    """``build(blob)`` of the model file at ``path`` whose format is ``fmt``, loaded with
    ``weights_only=True`` (no pickled objects, so opening it runs no code); any failure is one
    error naming the file and saying it is not ``what`` saved by visgrasp-lite."""
    path = _model_file(path)
    try:
        blob = load_weights_only(path)
        if not isinstance(blob, dict) or blob.get("format") != fmt:
            raise ValueError(f"format {blob.get('format') if isinstance(blob, dict) else type(blob).__name__!r}, "
                             f"expected {fmt!r}")
        return build(blob)
    except Exception as exc:  # any failure means the file is not one of ours
        raise ValueError(f"{path}: not {what} saved by visgrasp-lite ({load_failure(exc)})") from exc


class UnreadableModel(ValueError):
    """A model file that cannot be read safely; the message says, in one line, what it is."""


def _model_file(path: str | os.PathLike) -> Path:
    """``path`` as a Path, or one error naming it when it is missing or a folder."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path}: a folder, not a model file")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such model file")
    return path


def load_weights_only(path: Path) -> Any:
    """The contents of a torch file read with ``weights_only=True`` (tensors and plain values
    only, so opening it runs no code), or :class:`UnreadableModel` saying what the file is:
    empty, not a torch archive (``torch.save`` writes a zip holding ``data.pkl``), a
    TorchScript archive, or an archive holding pickled objects.  A file that cannot be opened
    raises its own ``OSError``; torch's warnings about the file are not passed on."""
    with open(path, "rb") as f:
        if not f.read(1):
            raise UnreadableModel("an empty file")
    if not zipfile.is_zipfile(path):
        raise UnreadableModel("not a torch archive: another kind of file, or one cut short")
    with zipfile.ZipFile(path) as z:
        names = [n.split("/", 1)[-1] for n in z.namelist()]
    if "constants.pkl" in names and any(n.startswith("code/") for n in names):
        raise UnreadableModel("a TorchScript archive, which this package does not run")
    if "data.pkl" not in names:
        raise UnreadableModel("a zip file that is not a torch archive")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return torch.load(path, map_location="cpu", weights_only=True)
        except pickle.UnpicklingError as exc:
            raise UnreadableModel("a torch archive holding pickled Python objects, which are never loaded") from exc


def load_failure(exc: BaseException) -> str:
    """Why a model file could not be read or built, in one line: :class:`UnreadableModel`'s
    message, a missing entry, or the first sentence of any other error with its lines joined
    (torch's refusals run to a dozen lines and advise ``weights_only=False``, which would run
    whatever the file holds: this package never does)."""
    if isinstance(exc, UnreadableModel):
        return str(exc)
    if isinstance(exc, KeyError):
        return f"no entry {exc}"
    text = "; ".join(ln.strip() for ln in str(exc).splitlines() if ln.strip()) or type(exc).__name__
    first = text.split(". ")[0]
    text = first if len(first) >= 40 else text  # a first sentence too short to say anything: all of it
    return text if len(text) <= 300 else text[:299] + "…"
