"""Shared fixtures: the real data subsets beside the project (when present) and small synthetic sets."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("VISGRASP_SHARED_DATA", ROOT.parent / "shared" / "data"))
COIL_DIR = SHARED_DATA / "coil-100"
CORNELL_DIR = SHARED_DATA / "cornell"

needs_coil = pytest.mark.skipif(not COIL_DIR.is_dir(), reason=f"real COIL-100 subset not found at {COIL_DIR}")
needs_cornell = pytest.mark.skipif(not CORNELL_DIR.is_dir(), reason=f"real Cornell subset not found at {CORNELL_DIR}")


@pytest.fixture(autouse=True, scope="session")
def _isolated_dirs(tmp_path_factory):
    """Caches and results of the test run go to a temporary folder, never the user's."""
    base = tmp_path_factory.mktemp("visgrasp")
    old = {k: os.environ.get(k) for k in ("VISGRASP_CACHE", "VISGRASP_RESULTS", "VISGRASP_JOBS", "VISGRASP_WORKERS")}
    os.environ["VISGRASP_CACHE"] = str(base / "cache")
    os.environ["VISGRASP_RESULTS"] = str(base / "results")
    os.environ["VISGRASP_JOBS"] = os.environ["VISGRASP_WORKERS"] = "1"
    yield
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture(scope="session")
def tiny_turntable():
    from visgrasp_lite.config import TurntableConfig
    from visgrasp_lite.data import synthetic

    return synthetic.generate_turntable(TurntableConfig(objects_per_family=2, n_views=6, image_size=48), 3,
                                        progress=False, n_jobs=1)


@pytest.fixture(scope="session")
def tiny_scenes():
    from visgrasp_lite.config import SceneConfig
    from visgrasp_lite.data import synthetic

    return synthetic.generate_scenes(SceneConfig(objects_per_family=1, views_per_object=2, width=160, height=120), 5,
                                     progress=False)


def write_png(path: Path, img: np.ndarray) -> None:
    import cv2

    path.parent.mkdir(parents=True, exist_ok=True)
    assert cv2.imwrite(str(path), img)


SMOKE_EXPERIMENTS = ("cnn-cv", "sift-vs-cnn", "transfer", "realtime", "control", "fcrn", "fcrn-recipe")


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    """Every experiment once in the smoke profile, in one results folder (so sift-vs-cnn and
    transfer reuse the cnn-cv record): ``{name: (record, outcome)}``, and ``"out"``: the folder."""
    from visgrasp_lite import registry
    from visgrasp_lite.config import get_config

    out = tmp_path_factory.mktemp("smoke-results")
    cfg = get_config("smoke", seed=1)
    runs = {name: registry.run(name, config=cfg, progress=False, out=out) for name in SMOKE_EXPERIMENTS}
    runs["out"] = out
    return runs


def assert_refuses_foreign_files(load, tmp_path: Path, foreign_format: str = "something else") -> None:
    """``load`` (a model loader) refuses a file that is not a model and a model file of
    ``foreign_format``, each with an error naming the file."""
    import torch

    (tmp_path / "junk.pt").write_bytes(b"not a model")
    with pytest.raises(ValueError, match="junk.pt"):
        load(tmp_path / "junk.pt")
    torch.save({"format": foreign_format}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="other.pt"):
        load(tmp_path / "other.pt")
