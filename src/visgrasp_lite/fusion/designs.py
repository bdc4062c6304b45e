"""The six grip-classification designs of thesis 5.2.2 (Figs 5.2 to 5.7), each a small class
with ``fit`` / ``predict`` / ``predict_proba`` over :class:`FusionInputs`.

- A1-1: RGB -> the pretrained backbone with a new 3-way head;
- A1-2: the M predicted grasp maps -> the backbone with a new first convolution of M channels;
- A2: one network for depth, grasp maps and the grip, trained together (the multi-task FCRN
  with a grip head, :class:`~visgrasp_lite.fusion.multitask.MultiTaskDetector`);
- A3: RGB + M maps + predicted depth as 3 + M + 1 channels (new first convolution);
- A4: the combined image w G(m) + (1 - w) I of Eq 5.1, three maps (one per colour channel);
- A5: the maps' GMM log-likelihoods beside A1-1's class scores, rescaled to one range, into a voter;
- A6: A1-1 and a backbone on three maps, trained separately, then a voter on their probabilities.

The pretrained backbone is EfficientNet-Lite0 with ImageNet weights where the thesis used an
ImageNet ResNet-50 (see ``models.pretrained``).  With ``freeze_backbone`` (the CPU profiles)
only the new layers learn: the head, a new first convolution, the voter; a backbone whose
first convolution is its own then sees the same input every epoch, so its pooled features are
computed once.  The voters learn from out-of-fold scores of the training images (inner folds,
object-wise on BOC), not from scores of images the scoring networks were trained on.  The
frozen FCRN's maps and depth of the training images, though, come from the FCRN trained on
those images (as in the thesis, which froze it after training): they are cleaner than a test
image's.
"""

from __future__ import annotations

import copy
import zlib
from dataclasses import dataclass, field
from typing import Any, Iterable

import cv2
import numpy as np
import torch
from sklearn.model_selection import GroupKFold, KFold, StratifiedGroupKFold, StratifiedKFold
from sklearn.neural_network import MLPClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import MinMaxScaler
from torch import nn

from ..config import CNNConfig, FCRNConfig, FusionConfig
from ..devices import to_device
from ..grasp.detector import Prepared
from ..grip.preprocess import Preprocess
from ..models.cnn import GripCNN
from ..models.pretrained import N_FEATURES, efficientnet_lite0, normalize
from ..training import TrainSettings, fit, fit_classifier, predict_proba, probabilities
from .multitask import MultiTaskDetector

DESIGNS = ("A1-1", "A1-2", "A2", "A3", "A4", "A5", "A6")
BASELINE = "two-layer CNN"


@dataclass
class FusionInputs:
    """What the designs see of a set of images: RGB crops (N, s, s, 3) uint8; the frozen
    FCRN's M grasp maps (N, M, s, s) clipped to [0, 1] and its depth (N, s, s) normalised
    per crop, resized to s; the maps' GMM log-likelihoods (N, M) and ranking (N, M, best
    first); the image ids; the top-ranked map's rectangle (4, 2) in the detector's crop
    pixels, or None where it does not decode; and, for A2 (which trains its own network on the
    crops), the detector's crops and these images' indices into them."""

    rgb: np.ndarray
    maps: np.ndarray
    depth: np.ndarray
    loglik: np.ndarray
    order: np.ndarray
    ids: np.ndarray
    top: list = field(default_factory=list)
    prep: Prepared | None = None
    idx: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.rgb)

    def take(self, pos: np.ndarray) -> "FusionInputs":
        """The images at positions ``pos``."""
        pos = np.asarray(pos)
        return FusionInputs(self.rgb[pos], self.maps[pos], self.depth[pos], self.loglik[pos], self.order[pos],
                            self.ids[pos], [self.top[i] for i in pos] if self.top else [], self.prep,
                            None if self.idx is None else self.idx[pos])


def fusion_inputs(det: MultiTaskDetector, prep: Prepared, idx: np.ndarray, size: int) -> FusionInputs:
    """Run the frozen multi-task FCRN on crops ``idx``: maps, depth and the GMM ranking of
    each image's maps, all resized to the classifiers' ``size``."""
    idx = np.asarray(idx)
    out = det.predict_tasks(prep.images[idx])
    maps, depth = out["maps"], out["depth"]
    orders, logliks, top = [], [], []
    for mp in maps:
        order, fits, decoded = det.rank(mp)
        orders.append(order)
        logliks.append([f.log_likelihood for f in fits])
        top.append(None if decoded[order[0]] is None else decoded[order[0]].points)
    resize = lambda a: cv2.resize(a, (size, size), interpolation=cv2.INTER_AREA if a.shape[0] > size  # noqa: E731
                                  else cv2.INTER_LINEAR)
    rgb = np.stack([resize(im) for im in prep.images[idx]]) if len(idx) else np.zeros((0, size, size, 3), np.uint8)
    maps_r = np.stack([np.stack([resize(np.clip(m, 0, 1)) for m in mp]) for mp in maps]).astype(np.float32)
    depth_r = np.stack([resize(np.clip(d, 0, 1)) for d in depth]).astype(np.float32)
    return FusionInputs(rgb, maps_r, depth_r, np.asarray(logliks, np.float64), np.asarray(orders, int),
                        np.asarray(prep.ids)[idx], top, prep, idx)


def as_image_channels(x: np.ndarray) -> np.ndarray:
    """Maps or depth in [0, 1] scaled to [0, 255] (as the thesis scales every input) and
    normalised like the backbone's RGB input."""
    return ((255.0 * np.clip(x, 0, 1) - 127.0) / 128.0).astype(np.float32)


def three_random_maps(x: FusionInputs) -> np.ndarray:
    """For each image three of its maps (N, 3, s, s), drawn once from a generator seeded by
    the image id (so the same image always gets the same three)."""
    out = []
    for maps, image_id in zip(x.maps, x.ids):
        rng = np.random.default_rng(zlib.crc32(str(image_id).encode()))
        out.append(maps[rng.choice(len(maps), 3, replace=len(maps) < 3)])
    return np.stack(out)


class GripClassifier:
    """What every design shares: ``predict`` is the most probable grip of ``predict_proba``."""

    def predict_proba(self, x: FusionInputs) -> np.ndarray:
        raise NotImplementedError

    def predict(self, x: FusionInputs) -> np.ndarray:
        """The most probable grip (index into pinch, power, tripod) of each image."""
        return self.predict_proba(x).argmax(1)


class Backbone(nn.Module):
    """The pretrained backbone with a new grip head; a new first convolution for inputs that
    are not RGB (``in_channels != 3``, randomly initialised as in the thesis); with ``freeze``
    everything else keeps its ImageNet weights and batch-norm statistics."""

    def __init__(self, in_channels: int = 3, n_classes: int = 3, pretrained: bool = True, dropout: float = 0.5,
                 freeze: bool = False):
        super().__init__()
        self.n_classes, self.in_channels, self.frozen = n_classes, in_channels, freeze
        self.trunk = efficientnet_lite0(pretrained)
        self.new_stem = in_channels != 3
        if self.new_stem:
            stem = copy.deepcopy(self.trunk._conv_stem)
            w = torch.empty(stem.out_channels, in_channels, *stem.kernel_size)
            nn.init.kaiming_normal_(w, mode="fan_out")
            stem.weight = nn.Parameter(w)
            stem.in_channels = in_channels
            self.trunk._conv_stem = stem
        if freeze:  # only the new first convolution learns; the batch norm after it keeps ImageNet's statistics,
            # which the new convolution learns to feed (training that batch norm too was measured worse: on the
            # fast synthetic scenes A1-2 fell to the majority grip, 66.3 % WOC, and A3 to 62.5 %)
            self.trunk.requires_grad_(False)
            if self.new_stem:
                self.trunk._conv_stem.requires_grad_(True)
        self.head = nn.Sequential(nn.Dropout(dropout), nn.Linear(N_FEATURES, n_classes))
        self.train()  # a frozen trunk keeps its batch-norm statistics from the first call on

    @property
    def features_fixed(self) -> bool:
        """Whether the pooled features of an input never change in training (frozen, own stem)."""
        return self.frozen and not self.new_stem

    def train(self, mode: bool = True) -> "Backbone":
        super().train(mode)
        if self.frozen:
            self.trunk.eval()
        return self

    def pooled(self, x: torch.Tensor) -> torch.Tensor:
        """The backbone's pooled features (N, 1280)."""
        return torch.flatten(nn.functional.adaptive_avg_pool2d(self.trunk.extract_features(x), 1), 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.pooled(x))


def _settings(cfg: FusionConfig, epochs: int | None = None) -> TrainSettings:
    return TrainSettings(epochs or cfg.epochs, cfg.batch_size, cfg.lr, cfg.momentum, cfg.weight_decay, cfg.optimizer,
                         "constant")


class BackboneDesign(GripClassifier):
    """A design that is one :class:`Backbone` on some channels of :class:`FusionInputs`
    (A1-1, A1-2, A3, A4, and A6's map network); subclasses say which (:meth:`channels`)."""

    name = "backbone"
    in_channels = 3

    def __init__(self, cfg: FusionConfig, seed: int = 0, pretrained: bool = True):
        self.cfg, self.seed, self.pretrained = cfg, int(seed), pretrained
        self.net: Backbone | None = None
        self.history: dict[str, list[float]] = {}

    def channels(self, x: FusionInputs) -> np.ndarray:
        """The network's input (N, C, s, s) float32."""
        raise NotImplementedError

    def _pooled(self, x: np.ndarray, batch: int = 64) -> torch.Tensor:
        with torch.no_grad():
            to_device(self.net).eval()
            return torch.cat([self.net.pooled(to_device(torch.from_numpy(x[s:s + batch]))).cpu()
                              for s in range(0, len(x), batch)])

    def fit(self, x: FusionInputs, y: np.ndarray, progress: bool = False,
            groups: np.ndarray | None = None) -> "BackboneDesign":
        torch.manual_seed(self.seed)
        g = torch.Generator().manual_seed(self.seed)
        self.net = Backbone(self.in_channels, 3, self.pretrained, self.cfg.dropout, self.cfg.freeze_backbone)
        X, yt = self.channels(x), torch.as_tensor(y, dtype=torch.long)
        if self.net.features_fixed:  # only the head learns, on features computed once
            feats, module = self._pooled(X), self.net.head
        else:
            feats, module = torch.from_numpy(X), self.net

        def batches(_epoch: int) -> Iterable[tuple[torch.Tensor, torch.Tensor]]:
            order = torch.randperm(len(yt), generator=g)
            for s in range(0, len(order), self.cfg.batch_size):
                b = order[s:s + self.cfg.batch_size]
                yield feats[b], yt[b]

        self.history = fit(module, batches, nn.CrossEntropyLoss(), _settings(self.cfg), progress, desc=self.name)
        self.net.eval()
        return self

    @torch.no_grad()
    def logits(self, x: FusionInputs) -> np.ndarray:
        """Class scores (N, 3) before the softmax."""
        if self.net is None:
            raise RuntimeError(f"{self.name}: fit it first")
        return self.net.head(to_device(self._pooled(self.channels(x)))).cpu().numpy()

    def predict_proba(self, x: FusionInputs) -> np.ndarray:
        return probabilities(torch.from_numpy(self.logits(x))).numpy()



class A1RGB(BackboneDesign):
    """A1-1: RGB into the pretrained backbone, a new 3-way head."""

    name = "A1-1"

    def channels(self, x: FusionInputs) -> np.ndarray:
        return normalize(x.rgb).numpy()


class A1Maps(BackboneDesign):
    """A1-2: the M grasp maps into the backbone through a new M-channel first convolution."""

    name = "A1-2"

    def __init__(self, cfg: FusionConfig, seed: int = 0, pretrained: bool = True):
        super().__init__(cfg, seed, pretrained)
        self.in_channels = cfg.hypotheses

    def channels(self, x: FusionInputs) -> np.ndarray:
        return as_image_channels(x.maps)


class A3Stack(BackboneDesign):
    """A3: RGB, the M maps and the predicted depth as 3 + M + 1 channels (new first convolution)."""

    name = "A3"

    def __init__(self, cfg: FusionConfig, seed: int = 0, pretrained: bool = True):
        super().__init__(cfg, seed, pretrained)
        self.in_channels = 3 + cfg.hypotheses + 1

    def channels(self, x: FusionInputs) -> np.ndarray:
        return np.concatenate([normalize(x.rgb).numpy(), as_image_channels(x.maps),
                               as_image_channels(x.depth[:, None])], axis=1)


class A4Blend(BackboneDesign):
    """A4: Eq 5.1, w G(m_c) + (1 - w) I_c per colour channel c, with three of the maps
    (:func:`three_random_maps`) and ``blend_weight`` w, into the backbone as an RGB image."""

    name = "A4"

    def channels(self, x: FusionInputs) -> np.ndarray:
        return blend(x.rgb, three_random_maps(x), self.cfg.blend_weight)


def blend(rgb: np.ndarray, maps3: np.ndarray, w: float) -> np.ndarray:
    """Eq 5.1 on (N, s, s, 3) uint8 images and (N, 3, s, s) maps in [0, 1]: the backbone's
    normalised input of w G(m) + (1 - w) I, G scaling a map to [0, 255]."""
    g = 255.0 * np.clip(maps3, 0, 1).transpose(0, 2, 3, 1)
    combined = w * g + (1 - w) * rgb.astype(np.float32)
    return normalize(combined).numpy()


class MapsTop3(BackboneDesign):
    """A6's map network: the three best-ranked maps as the three channels of the backbone."""

    name = "A6 maps"

    def channels(self, x: FusionInputs) -> np.ndarray:
        top = np.stack([mp[o[:3]] for mp, o in zip(x.maps, x.order)])
        return as_image_channels(top)


class Voter:
    """A5 / A6's voter: features rescaled to [0, 1] (min-max over the training rows), then one
    hidden ReLU layer and a softmax, trained by scikit-learn's ``MLPClassifier``; kept as plain
    arrays (so it saves as data and predicts with :meth:`predict_proba` below, checked
    against scikit-learn's in the tests)."""

    def __init__(self, hidden: int = 16, seed: int = 0):
        self.hidden, self.seed = int(hidden), int(seed)
        self.arrays: dict[str, np.ndarray] = {}

    def fit(self, X: np.ndarray, y: np.ndarray) -> "Voter":
        import warnings

        from sklearn.exceptions import ConvergenceWarning

        pipe = make_pipeline(MinMaxScaler(), MLPClassifier((self.hidden,), max_iter=2000, random_state=self.seed))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            pipe.fit(X, y)
        scaler, mlp = pipe[0], pipe[1]
        if len(mlp.classes_) < 2:
            raise ValueError("the voter needs training images of at least two grips")
        self.sklearn = pipe
        self.arrays = {"min": scaler.min_, "scale": scaler.scale_, "w1": mlp.coefs_[0], "b1": mlp.intercepts_[0],
                       "w2": mlp.coefs_[1], "b2": mlp.intercepts_[1], "classes": mlp.classes_.astype(np.int64)}
        return self

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        a = self.arrays
        h = np.maximum(0.0, (np.asarray(X, np.float64) * a["scale"] + a["min"]) @ a["w1"] + a["b1"])
        z = h @ a["w2"] + a["b2"]
        if z.shape[1] == 1:  # two classes: scikit-learn's logistic output
            p1 = 1.0 / (1.0 + np.exp(-z[:, 0]))
            p = np.stack([1 - p1, p1], 1)
        else:
            z = z - z.max(1, keepdims=True)
            p = np.exp(z) / np.exp(z).sum(1, keepdims=True)
        out = np.zeros((len(p), 3))
        out[:, a["classes"]] = p
        return out

    def state(self) -> dict[str, Any]:
        return {"hidden": self.hidden, "seed": self.seed, **{k: torch.from_numpy(np.asarray(v)) for k, v in self.arrays.items()}}

    @classmethod
    def from_state(cls, st: dict[str, Any]) -> "Voter":
        v = cls(st["hidden"], st["seed"])
        v.arrays = {k: st[k].numpy() for k in ("min", "scale", "w1", "b1", "w2", "b2", "classes")}
        return v


def _voter(cfg: FusionConfig, seed: int) -> Voter:
    return Voter(cfg.voter_hidden, seed)


def out_of_fold(make, x: FusionInputs, y: np.ndarray, folds: int, seed: int, what: str = "logits",
                groups: np.ndarray | None = None) -> np.ndarray:
    """Scores of each training image from a model trained on the other inner folds (so a
    voter learns what the scores look like on images a network has not seen); with
    ``groups`` (object ids) an object's images stay in one inner fold, as on BOC."""
    counts = np.bincount(y, minlength=3)
    k = max(2, min(folds, len(y) if groups is None else len(np.unique(groups))))
    stratify = counts[counts > 0].min() >= k
    if groups is not None:
        cv = (StratifiedGroupKFold(k, shuffle=True, random_state=seed) if stratify else GroupKFold(k))
        splits = cv.split(np.zeros(len(y)), y, groups)
    else:
        cv = StratifiedKFold(k, shuffle=True, random_state=seed) if stratify else KFold(k, shuffle=True, random_state=seed)
        splits = cv.split(np.zeros(len(y)), y)
    out = np.zeros((len(y), 3))
    for tr, te in splits:
        m = make().fit(x.take(tr), y[tr])
        out[te] = getattr(m, what)(x.take(te))
    return out


class A5Voter(GripClassifier):
    """A5: the M maps' GMM log-likelihoods (4.3.4) beside A1-1's class scores, rescaled to
    one range (min-max, fitted on the training images), into a one-hidden-layer voter."""

    name = "A5"

    def __init__(self, cfg: FusionConfig, seed: int = 0, pretrained: bool = True):
        self.cfg, self.seed, self.pretrained = cfg, int(seed), pretrained

    LOGLIK_FLOOR = -50.0  # an empty map's fit has no likelihood (-inf): it counts as this

    def _features(self, scores: np.ndarray, x: FusionInputs) -> np.ndarray:
        ll = np.where(np.isfinite(x.loglik), np.maximum(x.loglik, self.LOGLIK_FLOOR), self.LOGLIK_FLOOR)
        return np.concatenate([np.sort(ll, axis=1)[:, ::-1], scores], axis=1)

    def fit(self, x: FusionInputs, y: np.ndarray, progress: bool = False,
            groups: np.ndarray | None = None) -> "A5Voter":
        make = lambda: A1RGB(self.cfg, self.seed, self.pretrained)  # noqa: E731
        oof = out_of_fold(make, x, y, self.cfg.voter_folds, self.seed, groups=groups)
        self.rgb = make().fit(x, y)
        self.voter = _voter(self.cfg, self.seed).fit(self._features(oof, x), y)
        return self

    def predict_proba(self, x: FusionInputs) -> np.ndarray:
        return self.voter.predict_proba(self._features(self.rgb.logits(x), x))



class A6Parallel(GripClassifier):
    """A6: A1-1 on RGB and a backbone on three maps (:class:`MapsTop3`), trained separately;
    a one-hidden-layer voter on their six class probabilities."""

    name = "A6"

    def __init__(self, cfg: FusionConfig, seed: int = 0, pretrained: bool = True):
        self.cfg, self.seed, self.pretrained = cfg, int(seed), pretrained

    def fit(self, x: FusionInputs, y: np.ndarray, progress: bool = False,
            groups: np.ndarray | None = None) -> "A6Parallel":
        rgb = lambda: A1RGB(self.cfg, self.seed, self.pretrained)  # noqa: E731
        maps = lambda: MapsTop3(self.cfg, self.seed + 1, self.pretrained)  # noqa: E731
        f = self.cfg.voter_folds
        oof = np.concatenate([out_of_fold(rgb, x, y, f, self.seed, "predict_proba", groups),
                              out_of_fold(maps, x, y, f, self.seed, "predict_proba", groups)], axis=1)
        self.rgb, self.maps = rgb().fit(x, y), maps().fit(x, y)
        self.voter = _voter(self.cfg, self.seed).fit(oof, y)
        return self

    def predict_proba(self, x: FusionInputs) -> np.ndarray:
        return self.voter.predict_proba(np.concatenate([self.rgb.predict_proba(x), self.maps.predict_proba(x)], axis=1))



class A2ThreeTask(GripClassifier):
    """A2: the multi-task FCRN with a grip head (depth, maps and grip trained together, on the
    crops of the training images); the grip is read from the network's logits."""

    name = "A2"

    def __init__(self, cfg: FusionConfig, fcrn: FCRNConfig, seed: int = 0):
        self.cfg, self.fcrn, self.seed = cfg, fcrn, int(seed)
        self.detector: MultiTaskDetector | None = None

    def fit(self, x: FusionInputs, y: np.ndarray, progress: bool = False,
            groups: np.ndarray | None = None) -> "A2ThreeTask":
        if x.prep is None or x.idx is None:
            raise ValueError("A2 trains on the detector's crops: FusionInputs needs prep and idx")
        if not np.array_equal(x.prep.labels[x.idx], y):
            raise ValueError("A2: the labels given differ from the crops' labels")
        self.detector = MultiTaskDetector(self.fcrn, self.cfg.hypotheses, self.cfg.depth_weight, self.cfg.grip_weight,
                                          3, self.cfg.class_from, self.cfg.dropout).fit(x.prep, x.idx, self.seed,
                                                                                         progress=progress)
        return self

    def predict_proba(self, x: FusionInputs) -> np.ndarray:
        if self.detector is None:
            raise RuntimeError("A2: fit it first")
        logits = self.detector.predict_tasks(x.prep.images[x.idx])["logits"]
        return probabilities(torch.from_numpy(logits)).numpy()



class TwoLayerCNN(GripClassifier):
    """Chapter 3's two-layer grip CNN (``21RMN``: five 5 x 5 filters, 36 x 48 grey input),
    rerun on the same crops and folds (the thesis quoted its ALOI numbers)."""

    name = BASELINE

    def __init__(self, cnn: CNNConfig, seed: int = 0):
        self.cnn, self.seed = cnn, int(seed)
        self.prep = Preprocess(size=(36, 48))

    def fit(self, x: FusionInputs, y: np.ndarray, progress: bool = False,
            groups: np.ndarray | None = None) -> "TwoLayerCNN":
        torch.manual_seed(self.seed)
        self.net = GripCNN("21RMN", in_shape=(36, 48), n_classes=3, filters=self.cnn.filters)
        fit_classifier(self.net, self.prep(x.rgb), y, TrainSettings.from_config(self.cnn), seed=self.seed,
                       progress=progress, desc=self.name)
        return self

    def predict_proba(self, x: FusionInputs) -> np.ndarray:
        return predict_proba(self.net, self.prep(x.rgb))



def make_design(name: str, cfg: FusionConfig, fcrn: FCRNConfig, cnn: CNNConfig, seed: int = 0) -> Any:
    """A fresh, untrained design by its thesis name (or the two-layer CNN)."""
    table = {"A1-1": A1RGB, "A1-2": A1Maps, "A3": A3Stack, "A4": A4Blend, "A5": A5Voter, "A6": A6Parallel}
    if name in table:
        return table[name](cfg, seed)
    if name == "A2":
        return A2ThreeTask(cfg, fcrn, seed)
    if name == BASELINE:
        return TwoLayerCNN(cnn, seed)
    raise ValueError(f"unknown design {name!r}; choose from {', '.join(DESIGNS + (BASELINE,))}")


# ----------------------------------------------------------------------------- model files

GRIP_MODEL_FORMAT = "visgrasp-lite grip model 1"


def _design_state(model: Any) -> dict[str, Any]:
    if isinstance(model, BackboneDesign):
        return {"in_channels": model.in_channels, "net": model.net.state_dict()}
    if isinstance(model, A5Voter):
        return {"rgb": _design_state(model.rgb), "voter": model.voter.state()}
    if isinstance(model, A6Parallel):
        return {"rgb": _design_state(model.rgb), "maps": _design_state(model.maps), "voter": model.voter.state()}
    if isinstance(model, A2ThreeTask):
        return {"net": model.detector.model.state_dict()}
    if isinstance(model, TwoLayerCNN):
        return {"net": model.net.state_dict()}
    raise TypeError(f"cannot save a {type(model).__name__}")


def _restore_backbone(d: BackboneDesign, st: dict[str, Any]) -> BackboneDesign:
    d.net = Backbone(st["in_channels"], 3, False, d.cfg.dropout, d.cfg.freeze_backbone)
    d.net.load_state_dict(st["net"])
    d.net.eval()
    return d


def save_design(path, name: str, model: Any, detector: MultiTaskDetector, fu: FusionConfig, cnn: CNNConfig):
    """One model file for ``predict-grip``: the design's weights (tensors and plain values), the
    multi-task FCRN it reads maps and depth from, and the configs; loading runs no code."""
    from dataclasses import asdict

    from ..grasp.detector import write_model

    return write_model(path, {"format": GRIP_MODEL_FORMAT, "design": name, "fusion": asdict(fu), "cnn": asdict(cnn),
                              "fcrn": asdict(detector.cfg), "hypotheses": detector.hypotheses,
                              "depth_weight": detector.depth_weight, "detector": detector.model.state_dict(),
                              "model": _design_state(model)})


def load_design(path) -> tuple[str, Any, MultiTaskDetector, FusionConfig]:
    """(design name, trained design, its multi-task FCRN, the fusion config) from
    :func:`save_design`'s file; one error naming the file if it is not one."""
    from ..grasp.detector import fcrn_config, read_model

    def build(blob: dict) -> tuple[str, Any, MultiTaskDetector, FusionConfig]:
        fu, cnn, fc = FusionConfig(**blob["fusion"]), CNNConfig(**blob["cnn"]), fcrn_config(blob["fcrn"])
        det = MultiTaskDetector(fc, blob["hypotheses"], blob["depth_weight"]).with_weights(blob["detector"])
        name, st = blob["design"], blob["model"]
        model = make_design(name, fu, fc, cnn)
        if isinstance(model, BackboneDesign):
            _restore_backbone(model, st)
        elif isinstance(model, A5Voter):
            model.rgb = _restore_backbone(A1RGB(fu), st["rgb"])
            model.voter = Voter.from_state(st["voter"])
        elif isinstance(model, A6Parallel):
            model.rgb = _restore_backbone(A1RGB(fu), st["rgb"])
            model.maps = _restore_backbone(MapsTop3(fu), st["maps"])
            model.voter = Voter.from_state(st["voter"])
        elif isinstance(model, A2ThreeTask):
            model.detector = MultiTaskDetector(fc, fu.hypotheses, fu.depth_weight, fu.grip_weight, 3, fu.class_from,
                                               fu.dropout).with_weights(st["net"])
        else:
            model.net = GripCNN("21RMN", in_shape=(36, 48), n_classes=3, filters=cnn.filters)
            model.net.load_state_dict(st["net"])
            model.net.eval()
        return name, model, det, fu
    return read_model(path, GRIP_MODEL_FORMAT, "a grip model", build)
