"""The ``dataset-summary`` experiment: what a dataset holds, beside the thesis's datasets."""

from __future__ import annotations

import time
from typing import Any, Mapping

from ..config import Config
from ..experiments import Outcome, experiment
from . import load_dataset

# Thesis Table 3.1 (ALOI 473 + Newcastle 71 objects), COIL-100 (3.3) and Cornell (4.4.1)
THESIS_COUNTS = {
    "synthetic": {"objects": 544, "objects_per_class": {"pinch": 109, "tripod": 174, "palmar_wrist_neutral": 113,
                                                       "palmar_wrist_pronated": 148}},
    "coil100": {"objects": 100, "images": 7200, "objects_per_class": {"pinch": 25, "tripod": 19,
                                                                     "palmar_wrist_neutral": 45,
                                                                     "palmar_wrist_pronated": 11}},
    "cornell": {"objects": 240, "images": 885, "rectangles_per_image": 5.0},
    "synthetic-scenes": {"objects": 240, "images": 885, "rectangles_per_image": 5.0},
}


@experiment("dataset-summary", "counts of a dataset (images, objects, classes) beside the thesis's data",
            datasets=("synthetic", "synthetic-webcam", "synthetic-scenes", "coil100", "aloi", "cornell"))
def dataset_summary(config: Config, dataset: str, data: Mapping[str, Any], progress: bool = True) -> Outcome:
    t = time.perf_counter()
    ds = load_dataset(dataset, config, data, progress=progress)
    seconds = time.perf_counter() - t
    s = ds.summary()
    metrics = {"images": s["images"], "objects": s["objects"], "images_per_class": s["images_per_class"],
               "objects_per_class": s["objects_per_class"], "load_or_generate_s": round(seconds, 3)}
    if "rectangles" in s:
        metrics["rectangles"] = s["rectangles"]
        metrics["rectangles_per_image"] = round(s["rectangles"] / max(1, s["images"]), 3)
    return Outcome(metrics=metrics, thesis=THESIS_COUNTS.get(dataset, {}), data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds})
