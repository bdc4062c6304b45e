"""Time of the grip CNNs on one image, on one CPU thread: preprocessing, the convolutions
(the thesis's "feature extraction", 78 ms in MATLAB on a desktop CPU, 3.5.2) and the
classification (the thesis's 3 ms), with the package's own latency function.

Run: ``.venv/bin/python benchmarks/bench_cnn.py`` (``make bench``).
"""

from __future__ import annotations

import numpy as np

from visgrasp_lite.config import get_config
from visgrasp_lite.grip.preprocess import preprocess_for
from visgrasp_lite.grip.protocol import latency_ms, network
from visgrasp_lite.models.cnn import TABLE33_CODES


def main() -> None:
    img = np.random.default_rng(0).integers(0, 255, (128, 128, 3), dtype=np.uint8)
    cnn = get_config().cnn
    for dataset in ("synthetic-turntable", "coil100"):
        prep = preprocess_for(dataset)
        print(f"{dataset}: one 128x128 RGB image -> {prep.size[0]}x{prep.size[1]}, median of 500, 1 thread (ms)")
        print(f"  {'code':6s} {'preprocess':>10s} {'features':>9s} {'classify':>9s} {'total':>7s}")
        for code in TABLE33_CODES:
            t = latency_ms(network(code, dataset, cnn, prep.size, 4), prep, img, repeats=500)
            print(f"  {code:6s} {t['preprocess']:10.3f} {t['features']:9.3f} {t['classify']:9.3f} {t['total']:7.3f}")


if __name__ == "__main__":
    main()
