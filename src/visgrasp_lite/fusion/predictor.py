"""A trained grip design and its multi-task FCRN as one object a prosthesis prototype would
call: one RGB image (and its depth, when there is one) in, the grip probabilities, the chosen
grip and the top-ranked grasp rectangle out."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..data.labels import GRIPS3
from ..grasp.crop import Crop, object_centre
from ..grasp.detector import Prepared
from .designs import fusion_inputs, load_design


class GripPredictor:
    """``GripPredictor.load(path)`` then ``predict(image, depth)``."""

    def __init__(self, name: str, model: Any, detector, fusion_cfg):
        self.name, self.model, self.detector, self.cfg = name, model, detector, fusion_cfg

    @classmethod
    def load(cls, path: str | os.PathLike) -> "GripPredictor":
        """From a file written by ``visgrasp run fusion --param train_on=all --param save_model_to=PATH``."""
        return cls(*load_design(path))

    def predict(self, image: np.ndarray, depth: np.ndarray | None = None, image_id: str = "image") -> dict[str, Any]:
        """The grip of one RGB image (H, W, 3) uint8: ``grip``, ``probabilities`` per grip, and
        ``grasp``, the top-ranked rectangle's corners in the image's pixels (None if its map
        does not decode), with every hypothesis's log-likelihood.  ``image_id`` seeds A4's
        choice of three maps, as the image id does in training; without ``depth`` the crop is
        centred on the image (training crops are centred on the object found from depth)."""
        size = self.detector.cfg.input_size
        c = Crop(object_centre(depth, image.shape[:2]), size, image.shape[1])
        crop, _ = c.apply(image)
        prep = Prepared(crop[None], [np.zeros((0, 4, 2), np.float32)], np.array([str(image_id)]), [c])
        x = fusion_inputs(self.detector, prep, np.array([0]), self.cfg.input_size)
        p = self.model.predict_proba(x)[0]
        order, rect = x.order[0], x.top[0]
        return {"design": self.name, "grip": GRIPS3[int(np.argmax(p))],
                "probabilities": {g: float(v) for g, v in zip(GRIPS3, p)},
                "grasp": None if rect is None else c.to_image(rect).tolist(),
                "hypothesis_order": [int(h) for h in order],
                "log_likelihoods": [float(v) for v in x.loglik[0]]}
