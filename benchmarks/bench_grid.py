"""Throughput of the grid engine: the same cells of the grip CNN's grid (the fast profile's
two-layer network, 21RMN, its WOC and BOC folds x initialisations) on one core (1 worker, 1
thread), then with 1 worker on all the threads and with 2 workers on half each, in one run,
printed as cells per minute and the ratio of 2 workers to 1.

Run: ``.venv/bin/python benchmarks/bench_grid.py [--profile fast] [--cells 12] [--threads 2]``
(``make bench``).  The first run generates the profile's synthetic turntable (about a minute
in ``fast``); it is cached afterwards.
"""

from __future__ import annotations

import argparse
import time

import torch

from visgrasp_lite.config import get_config
from visgrasp_lite.grid import GridOptions, run_cells
from visgrasp_lite.grip.preprocess import preprocess_for
from visgrasp_lite.grip.protocol import CVPlan, cnn_cell, cnn_shared, cv_splits, load_grip_data
from visgrasp_lite.training import TrainSettings


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--profile", default="fast")
    ap.add_argument("--cells", type=int, default=12, help="cells timed with each worker count")
    ap.add_argument("--threads", type=int, default=2, help="the thread budget the workers share")
    args = ap.parse_args()
    cfg = get_config(args.profile)
    ds = load_grip_data(cfg, "synthetic-turntable", {}, progress=True)
    X = preprocess_for("synthetic-turntable")(ds.images)
    woc, boc = cv_splits(ds, cfg)
    st = TrainSettings.from_config(cfg.cnn)
    cells = [c for split in (woc, boc) for c in CVPlan(split.kind, "21RMN", split, cfg.cnn.inits, st).cells()]
    cells = (cells * (1 + args.cells // max(1, len(cells))))[:args.cells]
    coords = [(*c, k) for k, (c, _) in enumerate(cells)]
    jobs = [j for _, j in cells]
    shared = cnn_shared(X, ds, cfg.seed, "synthetic-turntable", cfg.cnn)
    print(f"{args.profile}: {len(ds)} images {X.shape[2]}x{X.shape[3]}, 21RMN, {st.epochs} epochs per cell, "
          f"{len(jobs)} cells, {args.threads} threads in all, torch {torch.__version__}")
    rate = {}
    for threads, n in ((1, 1), (args.threads, 1), (args.threads, 2)):
        t0 = time.perf_counter()
        out = run_cells(cnn_cell, jobs, coords, seed=cfg.seed, threads=threads,
                        options=GridOptions(workers=n, scheduler=""), shared=shared, progress=True,
                        desc=f"{n} worker(s), {threads} thread(s)")
        seconds = time.perf_counter() - t0
        rate[(threads, n)] = 60 * len(jobs) / seconds
        print(f"  {threads} thread(s) in all, {n} worker(s) x {out[0]['threads']} thread(s) per cell: {seconds:6.1f} s, "
              f"{rate[(threads, n)]:5.1f} cells per minute", flush=True)
    r1, r2 = rate[(args.threads, 1)], rate[(args.threads, 2)]
    print(f"  ratio of 2 workers to 1 ({args.threads} threads in all): {r2 / r1:.2f}; "
          f"of {args.threads} threads to one core (1 worker): {r1 / rate[(1, 1)]:.2f}")


if __name__ == "__main__":
    main()
