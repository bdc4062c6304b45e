"""The real-time network as a kind of model ``visgrasp predict-grip`` runs: per image the
snapshot pipeline's box, the grip probabilities (the network's grips and chapter 5's three)
and the chosen grip; ``--draw`` draws the box and the grip on the image."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..registry import GripModelKind, grip_model_kind
from .predictor import MODEL_FORMAT, RealtimeGripModel


def predict_doc(model: RealtimeGripModel, image: np.ndarray, depth: Any = None, path: Path | None = None) -> dict:
    """The JSON document of one image (the real-time network reads no depth)."""
    out = model.predict(image)
    out.pop("snapshot")
    return {"kind": "real-time network", "frame_size": list(model.frame_size),
            "trained_on": model.training.get("library"), **out}


def draw(image: np.ndarray, doc: dict, path: Path) -> None:
    """``image`` with the snapshot's box and the grip (and its probability) written above it."""
    import cv2

    out = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    colour = (0, 200, 0)
    if doc["box"] is not None:
        x, y, w, h = (int(round(v)) for v in doc["box"])
        cv2.rectangle(out, (x, y), (x + w, y + h), colour, 2)
    text = (f"{doc['grip']} {doc['probabilities'][doc['grip']]:.2f} ({doc['grip3']})" if doc["found"]
            else f"no object: {doc['reason']}")
    cv2.putText(out, text, (10, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.8, colour, 2)
    cv2.imwrite(str(path), out)


grip_model_kind(GripModelKind(MODEL_FORMAT, "a real-time network", RealtimeGripModel.load, predict_doc, draw,
                              "_snapshot.png", uses_depth=False))
