"""The ``dataset-summary`` experiment: what a dataset holds, beside the thesis's datasets."""

from __future__ import annotations

import time

from ..registry import Context, Outcome, experiment
from . import REAL, SYNTHETIC, load_dataset
from .thesis import COUNTS

@experiment("dataset-summary", "counts of a dataset (images, objects, classes) beside the thesis's data",
            datasets=SYNTHETIC + REAL, synthetic="synthetic-turntable")
def dataset_summary(ctx: Context) -> Outcome:
    t = time.perf_counter()
    ds = load_dataset(ctx.dataset, ctx.config, ctx.data, progress=ctx.progress)
    seconds = time.perf_counter() - t
    s = ds.summary()
    metrics = {"images": s["images"], "objects": s["objects"], "images_per_class": s["images_per_class"],
               "objects_per_class": s["objects_per_class"], "load_or_generate_s": round(seconds, 3)}
    if "rectangles" in s:
        metrics["rectangles"] = s["rectangles"]
        metrics["rectangles_per_image"] = round(s["rectangles"] / max(1, s["images"]), 3)
    return Outcome(metrics=metrics, thesis=COUNTS.get(ctx.dataset, {}), data_fingerprint=ds.fingerprint(),
                   artifacts={"dataset": ds})
