"""Inference time of the grip CNNs on one preprocessed image, on one CPU core.

Run: ``.venv/bin/python benchmarks/bench_cnn.py``.  The thesis reports 78 ms feature
extraction plus 3 ms classification in MATLAB on a desktop CPU (3.5.2).
"""

from __future__ import annotations

import numpy as np
import torch

from visgrasp_lite.grip.preprocess import Preprocess
from visgrasp_lite.models.cnn import TABLE33_CODES, GripCNN
from visgrasp_lite.timing import median_ms


def main() -> None:
    torch.set_num_threads(1)
    img = np.random.default_rng(0).integers(0, 255, (128, 128, 3), dtype=np.uint8)
    prep = Preprocess(size=(36, 48))
    x = torch.from_numpy(prep(img))
    print(f"preprocess one 128x128 RGB image -> 36x48: {median_ms(lambda: prep(img), 500, 20):.3f} ms")
    with torch.no_grad():
        for code in TABLE33_CODES:
            model = GripCNN(code, in_shape=(36, 48)).eval()
            ms = median_ms(lambda: model(x).argmax(1), 500, 20)
            print(f"{code}: classify one preprocessed image: {ms:.3f} ms (1 thread)")


if __name__ == "__main__":
    main()
