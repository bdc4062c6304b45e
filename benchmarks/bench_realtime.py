"""Snapshot to grip on one CPU thread: the snapshot pipeline of Fig 3.11 on a webcam frame
(grey, Sobel edges by hysteresis, dilation, hole filling, erosion, the kept blob, its mask
read from the depth channel when ``realtime.depth_segment_m`` > 0, refined by GrabCut in its box
when ``realtime.refine_iters`` > 0, the object's distance from the depth channel when
``realtime.depth_rescale``, the crop)
plus the network's preprocessing, then the two-layer CNN, with the package's own
``RealtimeSetup.classify`` (the function the real-time test and the simulated user call).
The goal is under 20 ms in all; the thesis measured about 110 ms and 40 ms on a 2014 laptop.

The network is trained for one epoch without randomisation (its weights do not change the
time); the frames are the profile's webcam frames (``$VISGRASP_PROFILE``, default fast: 320 x 240).

Run: ``.venv/bin/python benchmarks/bench_realtime.py`` (``make bench``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from visgrasp_lite.config import get_config
from visgrasp_lite.realtime.system import prepare_realtime
from visgrasp_lite.timing import single_thread

GOAL_MS = 20.0


def main() -> None:
    cfg = get_config()
    brief = dataclasses.replace(cfg, realtime=dataclasses.replace(cfg.realtime, copies=0, epochs=1, seeds=1))
    setup = prepare_realtime(brief, progress=False)
    wc = setup.webcam
    views = [setup.view(i) for i in np.random.default_rng(0).choice(len(wc), size=min(len(wc), 100), replace=False)]
    frames = np.stack([f for f, _ in views])
    pre, cls, missed = [], [], 0
    with single_thread():  # torch and OpenCV on one thread
        for f, d in views[:5]:
            setup.classify(f, d)  # warm up
        for _ in range(3):
            for f, d in views:
                p, t, _ = setup.classify(f, d)
                if p is None:  # no object found: no classification to time
                    missed += 1
                    continue
                pre.append(t["preprocess"])
                cls.append(t["classify"])
    p, c = float(np.median(pre)), float(np.median(cls))
    total = np.array(pre) + np.array(cls)
    print(f"snapshot to grip, {frames.shape[2]}x{frames.shape[1]} webcam frames, {len(total)} runs with an object "
          f"found ({missed} without, left out), 1 thread for torch and OpenCV (ms)")
    print(f"  pipeline + preprocessing  median {p:6.2f}")
    print(f"  two-layer CNN             median {c:6.2f}")
    print(f"  total                     median {np.median(total):6.2f}   95th percentile {np.percentile(total, 95):6.2f}")
    print(f"  goal {GOAL_MS:.0f} ms: {'met' if np.percentile(total, 95) < GOAL_MS else 'NOT met'} (95th percentile)")


if __name__ == "__main__":
    main()
