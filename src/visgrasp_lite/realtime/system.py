"""The camera half of the real-time system: a two-layer CNN trained between-object style on the
turntable library with 16 of the 24 test objects held out (novel), the snapshot pipeline
scaled to the webcam, and the test objects' webcam frames (thesis 3.4.6, 3.5.2)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from ..config import Config
from ..data import load_dataset
from ..data.base import GraspDataset
from ..data.labels import GRIPS4
from ..data.synthetic import turntable_camera
from ..grip.preprocess import Preprocess, preprocess_for
from ..grip.protocol import network
from ..models.cnn import GripCNN
from ..timing import Stopwatch
from ..training import TrainSettings, fit_classifier, probabilities
from .snapshot import SnapshotPipeline

N_OBJECTS, N_NOVEL = 24, 16


def pipeline_for(config: Config) -> SnapshotPipeline:
    """The snapshot pipeline scaled so that objects keep the turntable images' apparent size."""
    tt, wc = config.turntable, config.webcam
    web_px_per_rad = (wc.height / 2) / np.tan(np.deg2rad(tt.fov_deg * 1.4) / 2)
    tt_px_per_rad = (tt.image_size / 2) / np.tan(np.deg2rad(tt.fov_deg) / 2)
    cam = turntable_camera(tt)
    base_row = float(cam.project(np.zeros((1, 3)))[0][0, 1] / tt.image_size)
    return SnapshotPipeline(out_size=tt.image_size, scale=web_px_per_rad / tt_px_per_rad, base_row=base_row)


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

    def classify(self, frame: np.ndarray) -> tuple[np.ndarray | None, dict[str, float], Any]:
        """Grip probabilities of one frame (None when no object is found), its timings in ms
        (``preprocess``: the snapshot pipeline and the network's preprocessing; ``classify``:
        the network), and the snapshot."""
        sw = Stopwatch()
        with sw("preprocess"):
            snap = self.pipeline(frame)
            x = torch.from_numpy(self.prep(snap.image)) if snap.found else None
        if x is None:
            return None, {"preprocess": sw.ms["preprocess"], "classify": 0.0}, snap
        with sw("classify"), torch.no_grad():
            p = probabilities(self.model.eval()(x))[0].numpy()
        return p, dict(sw.ms), snap


def choose_objects(webcam: GraspDataset, seed: int, n: int = N_OBJECTS,
                   n_novel: int = N_NOVEL) -> tuple[list[int], set[int]]:
    """Six objects per grip where the webcam set has them (24 in all), 16 of them novel (4 per grip)."""
    rng = np.random.default_rng(seed)
    labels = webcam.object_labels()
    per = n // len(GRIPS4)
    chosen, novel = [], set()
    for g in range(len(GRIPS4)):
        objs = list(rng.permutation([o for o, lab in labels.items() if lab == g]))[:per]
        chosen += objs
        novel |= set(objs[: max(0, min(len(objs) - 1, n_novel // len(GRIPS4)))])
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


def prepare_realtime(config: Config, progress: bool = True) -> RealtimeSetup:
    """Train the between-object two-layer CNN without the novel objects and collect the test frames."""
    tt = load_dataset("synthetic-turntable", config, progress=progress)
    webcam = load_dataset("synthetic-webcam", config, progress=progress)
    objects, novel = choose_objects(webcam, config.seed)
    train = np.flatnonzero(~np.isin(tt.object_ids, list(novel)))
    prep = preprocess_for("synthetic-turntable")
    X = prep(tt.images[train])
    torch.manual_seed(config.seed)
    model = network("21RMN", "synthetic-turntable", config.cnn, prep.size, len(GRIPS4))
    fit_classifier(model, X, tt.labels[train], TrainSettings.from_config(config.cnn), seed=config.seed,
                   progress=progress, desc="two-layer CNN for the real-time tests")
    frames = {o: np.flatnonzero(webcam.object_ids == o) for o in objects}
    return RealtimeSetup(model, prep, pipeline_for(config), webcam, objects, novel, frames,
                         {int(o) for o in np.unique(tt.object_ids[train])})
