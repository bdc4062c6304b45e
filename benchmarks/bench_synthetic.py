"""Images per second of each synthetic-data generator on this machine.

Run: ``.venv/bin/python benchmarks/bench_synthetic.py`` (or ``make bench``).  Caching is off,
so every image is rendered; turntable rendering is timed on one process and on all cores.
"""

from __future__ import annotations

import os
import time

from visgrasp_lite.config import SceneConfig, TurntableConfig, WebcamConfig, get_config
from visgrasp_lite.data import synthetic


def rate(fn, n_images_of):
    t = time.perf_counter()
    ds = fn()
    dt = time.perf_counter() - t
    return len(ds), dt, n_images_of(ds) / dt


def main() -> None:
    seed = 0
    tt = TurntableConfig(objects_per_family=2, n_views=24, image_size=128)
    rows = []
    for jobs in (1, os.cpu_count() or 1):
        n, dt, r = rate(lambda: synthetic.generate_turntable(tt, seed, progress=False, n_jobs=jobs), len)
        rows.append((f"turntable 128x128, {jobs} process(es)", n, dt, r))
    wc = WebcamConfig(objects_per_family=1, views_per_object=4, width=320, height=240)
    rows.append(("webcam 320x240, 1 process", *rate(lambda: synthetic.generate_webcam(wc, tt, seed, progress=False), len)))
    sc = SceneConfig(objects_per_family=1, views_per_object=4, width=320, height=240)
    rows.append(("grasp scenes 320x240, 1 process", *rate(lambda: synthetic.generate_scenes(sc, seed, progress=False), len)))
    sc6 = SceneConfig(objects_per_family=1, views_per_object=2, width=640, height=480)
    rows.append(("grasp scenes 640x480, 1 process", *rate(lambda: synthetic.generate_scenes(sc6, seed, progress=False), len)))
    print(f"{'generator':40s} {'images':>7s} {'seconds':>8s} {'images/s':>9s}")
    for name, n, dt, r in rows:
        print(f"{name:40s} {n:7d} {dt:8.2f} {r:9.1f}")
    cfg = get_config("fast")
    t = time.perf_counter()
    synthetic.turntable(cfg.turntable, cfg.seed, cache=False, progress=False)
    synthetic.webcam(cfg.webcam, cfg.turntable, cfg.seed, cache=False, progress=False)
    synthetic.scenes(cfg.scenes, cfg.seed, cache=False, progress=False)
    print(f"fast-profile default data from cold (no cache): {time.perf_counter() - t:.1f} s")


if __name__ == "__main__":
    main()
