"""The real-time grip classifier as one object a prototype would call on a camera frame: the
snapshot pipeline scaled to the webcam, the network's preprocessing and the two-layer CNN,
saved together in one file (tensors and plain values only) and loaded without running code.

``predict`` takes a photograph of any size: it is resized to the frame size the pipeline was
scaled for (the webcam's), as the real-time test's frames are, and the snapshot's box is
given back in the photograph's own pixels.  The four grips are also collapsed to chapter 5's
three (pinch, power, tripod): power is both palmar grips, their probabilities summed.
"""

from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from ..data.labels import GRIPS3, grip4_to_grip3
from ..grasp.detector import read_model, write_model
from ..grip.preprocess import Preprocess
from ..models.cnn import GripCNN
from ..results import _json_default
from ..training import predict_proba
from .snapshot import SnapshotPipeline, check_depth

MODEL_FORMAT = "visgrasp-lite real-time grip model 1"
# the snapshot pipeline's settings it reads only for a frame with a depth channel
DEPTH_ONLY = {"reference_depth": 0.0, "depth_margin": 0.0, "depth_band": 0.0}


def collapse_to_three(p: np.ndarray, classes: tuple[str, ...]) -> np.ndarray:
    """Grip probabilities over ``classes`` (the four thesis grips, or five) summed into chapter
    5's three, in :data:`GRIPS3` order; lateral, which chapter 5 drops, is left out and the rest
    renormalised."""
    out = np.zeros(len(GRIPS3))
    for k, g in enumerate(classes):
        if g in ("pinch", "tripod", "palmar_wrist_neutral", "palmar_wrist_pronated"):
            out[GRIPS3.index(grip4_to_grip3(g))] += float(p[k])
    s = out.sum()
    return out / s if s > 0 else np.full(len(GRIPS3), 1 / len(GRIPS3))


@dataclass
class RealtimeGripModel:
    """The pieces the real-time system classifies a frame with: ``frame_size`` (width, height)
    is the webcam's, which the pipeline's scale was set for; ``training`` says what the network
    was trained on (from the experiment's record)."""

    model: GripCNN
    prep: Preprocess
    pipeline: SnapshotPipeline
    frame_size: tuple[int, int]
    classes: tuple[str, ...]
    training: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_setup(cls, setup: Any) -> "RealtimeGripModel":
        """From a :class:`~visgrasp_lite.realtime.system.RealtimeSetup`."""
        wc = setup.webcam
        return cls(setup.model, setup.prep, setup.pipeline, (int(wc.images.shape[2]), int(wc.images.shape[1])),
                   tuple(wc.classes), dict(setup.training))

    def frame(self, image: np.ndarray) -> tuple[np.ndarray, float, float]:
        """``image`` resized to the frame size, and the x and y factors back to its pixels."""
        if image.ndim != 3 or image.shape[2] != 3:
            raise ValueError(f"expected an RGB image (H, W, 3), got shape {image.shape}")
        W, H = self.frame_size
        h, w = image.shape[:2]
        if (w, h) == (W, H):
            return image, 1.0, 1.0
        interp = cv2.INTER_AREA if w > W else cv2.INTER_LINEAR
        return cv2.resize(image, (W, H), interpolation=interp), w / W, h / H

    def predict(self, image: np.ndarray, depth: np.ndarray | None = None) -> dict[str, Any]:
        """One RGB image (H, W, 3) uint8 through the pipeline and the network: ``found`` (and
        ``reason`` when not), ``box`` (x, y, w, h in the image's pixels), ``probabilities`` per
        grip, ``grip``, and the same collapsed to three grips (``probabilities3``, ``grip3``).
        Where no object is found every grip is given alike and ``grip`` is None.  ``depth``
        (H, W) metres from the webcam's depth channel sizes the snapshot when the pipeline
        rescales by distance, and gives the object's mask when it reads masks from depth; a photo from another camera is classified without it, since the
        reference distance holds only for the webcam's field of view."""
        snap, fx, fy = self.snapshot(image, depth)
        return self.classify(snap, fx, fy)

    def snapshot(self, image: np.ndarray, depth: np.ndarray | None = None) -> tuple[Any, float, float]:
        """The first half of :meth:`predict`: ``image`` framed and through the snapshot pipeline;
        the snapshot and the x and y factors from frame pixels back to the image's."""
        fr, fx, fy = self.frame(image)
        if depth is not None:
            check_depth(image, depth)
            depth = cv2.resize(np.asarray(depth, np.float32), self.frame_size, interpolation=cv2.INTER_NEAREST)
        return self.pipeline(fr, depth), fx, fy

    def classify(self, snap: Any, fx: float = 1.0, fy: float = 1.0) -> dict[str, Any]:
        """The second half of :meth:`predict`: a snapshot from :meth:`snapshot` (of this model or of
        one with the same pipeline, frame size and preprocessing) through the network."""
        p = (predict_proba(self.model, self.prep(snap.image))[0] if snap.found
             else np.full(len(self.classes), 1 / len(self.classes)))
        p3 = collapse_to_three(p, self.classes)
        box = None
        if snap.bbox is not None:
            x0, y0, bw, bh = snap.bbox
            box = [round(x0 * fx, 1), round(y0 * fy, 1), round(bw * fx, 1), round(bh * fy, 1)]
        return {"found": bool(snap.found), "reason": snap.reason, "box": box,
                "grip": self.classes[int(np.argmax(p))] if snap.found else None,
                "probabilities": {g: float(v) for g, v in zip(self.classes, p)},
                "grip3": GRIPS3[int(np.argmax(p3))] if snap.found else None,
                "probabilities3": {g: float(v) for g, v in zip(GRIPS3, p3)},
                "snapshot": snap}

    def same_snapshots(self, other: "RealtimeGripModel", depth: bool = True) -> bool:
        """Whether ``other`` makes the same snapshot of every image as this model (the same
        pipeline, frame size and preprocessing), so that one snapshot can serve both; with
        ``depth`` False, of every image given without a depth channel (the pipeline's depth
        settings, which it reads only with one, may then differ)."""
        def pipe(m: "RealtimeGripModel") -> SnapshotPipeline:
            return m.pipeline if depth else dataclasses.replace(m.pipeline, **DEPTH_ONLY)
        return pipe(self) == pipe(other) and tuple(self.frame_size) == tuple(other.frame_size) and self.prep == other.prep

    def save(self, path: str | os.PathLike) -> Any:
        """One file (and ``PATH.json`` describing it) that :meth:`load` reads back."""
        net = self.model.cpu()
        return write_model(path, {
            "format": MODEL_FORMAT, "code": str(net.code),
            "in_shape": list(net.in_shape), "n_classes": int(net.n_classes), "filters": int(net.features[0].out_channels),
            "kernel_size": int(net.features[0].kernel_size[0]), "state": net.state_dict(),
            "preprocess": _plain(dataclasses.asdict(self.prep)), "pipeline": _plain(dataclasses.asdict(self.pipeline)),
            "frame_size": list(self.frame_size), "classes": list(self.classes), "training": _plain(self.training)})

    @classmethod
    def load(cls, path: str | os.PathLike) -> "RealtimeGripModel":
        """From a file written by ``visgrasp run realtime --param save_model_to=PATH``; one
        error naming the file if it is not one."""
        def build(blob: dict) -> "RealtimeGripModel":
            net = GripCNN(blob["code"], in_shape=tuple(blob["in_shape"]), n_classes=int(blob["n_classes"]),
                          filters=int(blob["filters"]), kernel_size=int(blob["kernel_size"]))
            net.load_state_dict(blob["state"])
            prep = Preprocess(**{k: tuple(v) if isinstance(v, list) else v for k, v in blob["preprocess"].items()})
            pipe = SnapshotPipeline(**blob["pipeline"])
            return cls(net.eval(), prep, pipe, tuple(blob["frame_size"]), tuple(blob["classes"]), blob.get("training", {}))
        return read_model(path, MODEL_FORMAT, "a real-time grip model", build)


def _plain(d: dict) -> dict:
    """Settings as plain Python values (tuples as lists, NumPy scalars as numbers): a model file
    holds nothing ``weights_only`` loading would refuse."""
    return json.loads(json.dumps(d, default=_json_default))
