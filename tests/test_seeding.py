import random

import numpy as np
import torch

from visgrasp_lite import experiments
from visgrasp_lite.config import get_config
from visgrasp_lite.seeding import seed_everything


def _draw():
    return random.random(), float(np.random.rand()), float(torch.rand(1))


def test_same_seed_same_numbers():
    g1 = seed_everything(5)
    a = _draw() + (float(g1.random()),)
    g2 = seed_everything(5)
    b = _draw() + (float(g2.random()),)
    assert a == b
    seed_everything(6)
    assert _draw() != a[:3]


def test_experiment_twice_gives_the_same_record(tmp_path):
    cfg = get_config("smoke", seed=11)
    r1, _ = experiments.run("dataset-summary", config=cfg, out=tmp_path / "a", progress=False)
    r2, _ = experiments.run("dataset-summary", config=cfg, out=tmp_path / "b", progress=False)
    m1 = {k: v for k, v in r1.metrics.items() if k != "load_or_generate_s"}
    m2 = {k: v for k, v in r2.metrics.items() if k != "load_or_generate_s"}
    assert m1 == m2
    assert r1.data_fingerprint == r2.data_fingerprint
