"""The experiments behind the book's tables: each is a package function that both its chapter
and ``visgrasp run NAME`` call, and each run writes one :class:`~visgrasp_lite.results.ResultRecord`.
"""

from __future__ import annotations

import importlib
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from .config import Config, get_config
from .results import ResultRecord, git_commit
from .seeding import seed_everything


@dataclass
class Outcome:
    """What an experiment function returns; :func:`run` wraps it into a record."""

    metrics: dict[str, Any]
    thesis: dict[str, Any] = field(default_factory=dict)
    data_fingerprint: str = ""
    notes: str = ""
    artifacts: dict[str, Any] = field(default_factory=dict)  # in-memory extras for the chapter, not stored


@dataclass(frozen=True)
class Experiment:
    name: str
    func: Callable[..., Outcome]
    help: str
    datasets: tuple[str, ...]


_REGISTRY: dict[str, Experiment] = {}
# modules that define experiments; imported on first use so that `import visgrasp_lite` stays light
_MODULES = ("visgrasp_lite.data.summary", "visgrasp_lite.grip_cv", "visgrasp_lite.baselines", "visgrasp_lite.transfer",
            "visgrasp_lite.realtime", "visgrasp_lite.grasp_detection")


def experiment(name: str, help: str, datasets: tuple[str, ...] = ("synthetic",)):
    """Register ``func(config, dataset, data, progress, **params) -> Outcome`` as experiment ``name``."""
    def wrap(func):
        _REGISTRY[name] = Experiment(name, func, help, datasets)
        return func
    return wrap


def available() -> dict[str, Experiment]:
    """All experiments by name."""
    for m in _MODULES:
        importlib.import_module(m)
    return dict(sorted(_REGISTRY.items()))


def run(name: str, profile: str | None = None, dataset: str | None = None,
        data: Mapping[str, os.PathLike | str] | None = None, out: str | os.PathLike | None = None,
        seed: int | None = None, save: bool = True, progress: bool = True,
        config: Config | None = None, **params: Any) -> tuple[ResultRecord, Outcome]:
    """Run experiment ``name`` and return its record (saved to ``out``, default ``results/``)
    and the full outcome (with in-memory artifacts for plotting)."""
    exps = available()
    if name not in exps:
        raise ValueError(f"unknown experiment {name!r}; known: {', '.join(exps)}")
    exp = exps[name]
    cfg = config or get_config(profile, seed)
    dataset = dataset or exp.datasets[0]
    if dataset not in exp.datasets:
        raise ValueError(f"experiment {name!r} runs on {', '.join(exp.datasets)}, not {dataset!r}")
    seed_everything(cfg.seed)
    t0 = time.perf_counter()
    outcome = exp.func(cfg, dataset=dataset, data=data or {}, progress=progress, **params)
    wall = time.perf_counter() - t0
    record = ResultRecord(experiment=name, profile=cfg.profile, dataset=dataset, metrics=outcome.metrics,
                          thesis=outcome.thesis, config={**cfg.to_dict(), "params": params}, seed=cfg.seed,
                          data_fingerprint=outcome.data_fingerprint, commit=git_commit(), wall_s=round(wall, 3),
                          notes=outcome.notes)
    if save:
        record.save(out)
    return record, outcome
