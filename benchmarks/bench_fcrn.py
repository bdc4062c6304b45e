"""Inference time of the default grasp network: M = 5 belief maps for one image, ranked by the
Gaussian-mixture fit and decoded into rectangles (``GraspDetector.predict``: crop, network,
ranking, conversion; one image, batch of one).  The thesis reports 56 ms on a Titan Xp.

Run: ``.venv/bin/python benchmarks/bench_fcrn.py [--model PATH]`` (``make bench``).  Without
``--model`` the default profile's network is built with its ImageNet encoder and an untrained
decoder, whose noisy maps cost the ranking *more* than a trained network's clean ones.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from visgrasp_lite.config import get_config
from visgrasp_lite.data import load_dataset
from visgrasp_lite.grasp.detector import GraspDetector, build_fcrn
from visgrasp_lite.grasp.crop import Crop, object_centre
from visgrasp_lite.timing import median_ms


def det_crop(det: GraspDetector, image: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """The crop ``predict`` feeds the network."""
    return Crop(object_centre(depth, image.shape[:2]), det.cfg.input_size, image.shape[1]).apply(image)[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", help="a model saved with visgrasp run fcrn --param save_model_to=PATH")
    ap.add_argument("--hypotheses", type=int, default=5)
    args = ap.parse_args()
    cfg = get_config()
    if args.model:
        det = GraspDetector.load(args.model)
    else:
        det = GraspDetector(cfg.fcrn, args.hypotheses, build_fcrn(cfg.fcrn, args.hypotheses).eval())
    fc = det.cfg
    scenes = load_dataset("synthetic-scenes", get_config("smoke"), {}, progress=False)
    image, depth = scenes.images[0], scenes.depth[0]
    print(f"profile {cfg.profile}: {fc.encoder} encoder, {fc.input_size}-px crop, M = {det.hypotheses}, "
          f"image {image.shape[1]}x{image.shape[0]}")
    crops = np.repeat(det_crop(det, image, depth)[None], 8, axis=0)
    for threads in (torch.get_num_threads(), 1):
        torch.set_num_threads(threads)
        ms = median_ms(lambda: det.predict(image, depth), repeats=30, warmup=3)
        print(f"{threads} thread(s): {ms:.1f} ms per image (one image, batch of one: crop, network, ranking, "
              f"conversion; median of 30), {'under' if ms < 100 else 'OVER'} the 100 ms target")
        batched = median_ms(lambda: det.predict_maps(crops), repeats=10, warmup=1) / len(crops)
        print(f"  second figure, for comparison only: the network alone in batches of 8, {batched:.1f} ms per image")


if __name__ == "__main__":
    main()
