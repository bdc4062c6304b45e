import json
import random

import numpy as np
import torch

from visgrasp_lite import registry
from visgrasp_lite.config import get_config
from visgrasp_lite.results import flatten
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


def _without_timings(metrics: dict) -> str:
    """The metrics but the timings, as JSON (so that NaN compares equal to NaN)."""
    return json.dumps({k: v for k, v in flatten(metrics).items() if "latency" not in k and "_ms" not in k},
                      sort_keys=True)


def test_training_experiment_twice_from_a_cold_cache_gives_the_same_numbers(tmp_path, monkeypatch):
    """cnn-cv (data generation, folds, training, testing, statistics) twice, each with its own
    empty data cache: every number but the timings is identical, and another seed differs."""
    runs = []
    for name, seed in (("a", 11), ("b", 11), ("c", 12)):
        monkeypatch.setenv("VISGRASP_CACHE", str(tmp_path / f"cache-{name}"))
        rec, out = registry.run("cnn-cv", config=get_config("smoke", seed=seed), out=tmp_path / name,
                                progress=False, table33=False)
        assert "cache-" + name in out.artifacts["dataset"].meta["cache"]  # generated, not read from the other run
        runs.append(rec)
    a, b, c = runs
    assert a.data_fingerprint == b.data_fingerprint != c.data_fingerprint
    assert _without_timings(a.metrics) == _without_timings(b.metrics)
    assert _without_timings(a.metrics) != _without_timings(c.metrics)
    assert a.threads == b.threads and a.code == b.code
