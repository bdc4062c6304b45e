"""Where the user's real datasets and the project's caches live.

Real datasets are never downloaded or committed: the user points the project at a copy with
an environment variable (``VISGRASP_COIL100``, ``VISGRASP_ALOI``, ``VISGRASP_CORNELL``) or a
CLI flag (``--data coil100=PATH``).  Flags win over the environment.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

DATASETS = ("coil100", "aloi", "cornell")
ENV_VARS = {name: f"VISGRASP_{name.upper()}" for name in DATASETS}
CACHE_ENV = "VISGRASP_CACHE"
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")  # the files read as images


def is_cornell_depth_name(path: Path) -> bool:
    """Whether ``path`` is named as Cornell names its depth images (``pcdXXXXd.tiff``)."""
    return path.suffix.lower() == ".tiff" and path.stem.endswith("d")


@dataclass(frozen=True)
class DataLocation:
    """One dataset's path and where the path came from (``flag``, ``env`` or ``unset``)."""

    name: str
    path: Path | None
    source: str

    @property
    def found(self) -> bool:
        return self.path is not None and self.path.is_dir()


def parse_data_flags(flags: Iterable[str] | None) -> dict[str, Path]:
    """Parse ``NAME=PATH`` strings from ``--data`` flags; raise ``ValueError`` on a bad one."""
    out: dict[str, Path] = {}
    for item in flags or ():
        name, sep, path = item.partition("=")
        name = name.strip().lower().replace("-", "").replace("_", "")
        if not sep or not path:
            raise ValueError(f"--data expects NAME=PATH, got {item!r}")
        if name not in DATASETS:
            raise ValueError(f"--data {item!r}: unknown dataset {name!r}; known: {', '.join(DATASETS)}")
        out[name] = Path(path).expanduser()
    return out


def locate(name: str, overrides: Mapping[str, os.PathLike | str] | None = None) -> DataLocation:
    """Where dataset ``name`` is, from ``overrides`` (CLI flags) or the environment."""
    if name not in DATASETS:
        raise ValueError(f"unknown dataset {name!r}; known: {', '.join(DATASETS)}")
    if overrides and overrides.get(name):
        return DataLocation(name, Path(overrides[name]).expanduser(), "flag")
    env = os.environ.get(ENV_VARS[name])
    if env:
        return DataLocation(name, Path(env).expanduser(), "env")
    return DataLocation(name, None, "unset")


def locate_all(overrides: Mapping[str, os.PathLike | str] | None = None) -> dict[str, DataLocation]:
    """:func:`locate` for every known dataset."""
    return {n: locate(n, overrides) for n in DATASETS}


def cache_dir() -> Path:
    """Where generated synthetic data is cached: ``$VISGRASP_CACHE`` or ``~/.cache/visgrasp-lite``."""
    return Path(os.environ.get(CACHE_ENV) or Path.home() / ".cache" / "visgrasp-lite")


def save_npz_atomic(path: str | os.PathLike, arrays: Mapping[str, Any]) -> Path:
    """Write ``arrays`` to ``path`` (.npz) under a temporary name and rename it, so an
    interrupted run never leaves a file that loads half-written; the folder is made if needed."""
    import numpy as np

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
