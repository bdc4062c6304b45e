"""Datasets: the embedded synthetic default and loaders for the user's real copies.

Everything returns :class:`GraspDataset`.  :func:`load_dataset` picks one by name.
"""

from __future__ import annotations

import os
from typing import Any, Mapping

from ..config import Config
from ..paths import locate
from .base import GraspDataset
from .io import DataError, LayoutError

SYNTHETIC = ("synthetic-turntable", "synthetic-webcam", "synthetic-scenes")
REAL = ("coil100", "aloi", "cornell")


def load_dataset(name: str, config: Config, data: Mapping[str, os.PathLike | str] | None = None,
                 progress: bool = True, **kwargs: Any) -> GraspDataset:
    """A dataset by name: the embedded ``synthetic-turntable`` library, its ``synthetic-webcam``
    frames and the ``synthetic-scenes`` for grasping (generated for the config's profile and
    seed, and cached), or a real one (``coil100``, ``aloi``, ``cornell``) at the path given in
    ``data`` or the environment (``VISGRASP_COIL100`` ...; ALOI's grip CSV ``object,grasp`` in
    ``VISGRASP_ALOI_LABELS`` when ``labels`` is not given)."""
    from . import synthetic

    if name == "synthetic-turntable":
        return synthetic.turntable(config.turntable, config.seed, progress=progress)
    if name == "synthetic-webcam":
        return synthetic.webcam(config.webcam, config.turntable, config.seed, progress=progress)
    if name == "synthetic-scenes":
        return synthetic.scenes(config.scenes, config.seed, progress=progress)
    if name not in REAL:
        hint = " ('synthetic' alone is each experiment's default; name one here)" if name == "synthetic" else ""
        raise ValueError(f"unknown dataset {name!r}{hint}; known: {', '.join(SYNTHETIC + REAL)}")
    loc = locate(name, data)
    if loc.path is None:
        raise DataError(f"dataset {name!r} not configured: pass --data {name}=PATH or set VISGRASP_{name.upper()}")
    if name == "coil100":
        from .turntable_sets import load_coil100
        return load_coil100(loc.path, progress=progress, **kwargs)
    if name == "aloi":
        from .turntable_sets import load_aloi
        if "labels" not in kwargs and os.environ.get("VISGRASP_ALOI_LABELS"):  # the thesis's ALOI grips are private
            kwargs["labels"] = os.environ["VISGRASP_ALOI_LABELS"]
        return load_aloi(loc.path, progress=progress, **kwargs)
    from .cornell import load_cornell
    return load_cornell(loc.path, progress=progress, **kwargs)


__all__ = ["GraspDataset", "DataError", "LayoutError", "load_dataset", "SYNTHETIC", "REAL"]
