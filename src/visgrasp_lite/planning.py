"""How long the ``full`` profile would take: each grid's cells counted from the config, each
cell's work from its sizes, and the seconds per unit of work measured by a run of another
profile (the ``fast`` book's records, which store every cell's seconds).

The model is stated, not hidden: a cell's time is taken as proportional to its training
images x epochs (x input pixels for the grasp networks, x hypotheses trained in the cell), on
the same machine and the same threads per cell.  It ignores what does not scale that way
(start-up, evaluation, a GPU's better use of large batches), so it is an order of magnitude
for planning, printed with the measured rate it came from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .config import Config, get_config
from .results import ResultRecord, record_filename

@dataclass(frozen=True)
class GridPlan:
    """One grid of one experiment in one profile: its cells and their work (arbitrary units)."""

    experiment: str
    dataset: str
    grid: str
    chapter: str
    cells: int
    work: float  # summed over the cells


def _turntable_images(cfg: Config) -> int:
    """Turntable images per shape family (every profile has the same families: they cancel)."""
    return cfg.turntable.objects_per_family * cfg.turntable.n_views


def _scene_images(cfg: Config) -> int:
    """Grasp scenes per shape family."""
    return cfg.scenes.objects_per_family * cfg.scenes.views_per_object


def grid_plans(cfg: Config) -> list[GridPlan]:
    """The grids the book's chapters run, counted for ``cfg``'s sizes; ``work`` sums each cell's
    training images x epochs (x crop pixels relative to 96 px and x the M trained, for the
    grasp networks; the fusion cell adds its seven designs' epochs at their input size).
    Units are arbitrary: only the ratio of two profiles' work is used."""
    c, f, fu = cfg.cnn, cfg.fcrn, cfg.fusion
    n_tt = 0.9 * _turntable_images(cfg)  # a fold trains on about 90 % of the images
    main = 2 * (2 * c.folds * c.inits * c.epochs + c.table33_folds * c.epochs)  # 2 networks, WOC + BOC, objects
    variants = 6 * 3 * c.table33_folds * c.table33_epochs  # Table 3.3: 4 variants and the 2 again, 3 kinds
    cnn_cells = 2 * (2 * c.folds * c.inits + c.table33_folds) + 6 * 3 * c.table33_folds
    n_sc = 0.8 * _scene_images(cfg)
    px = (f.input_size / 96) ** 2  # relative to the fast profile's crops
    m = len(f.hypotheses)
    fe = cfg.fusion_fcrn_epochs()  # the fusion chapter's FCRNs train their own epochs where set
    fcrn_cells = 2 * min(5, f.folds) + min(2, f.folds)  # of 5 image- and object-wise folds, 2 between-shape (4.4.3)
    return [
        GridPlan("cnn-cv", "synthetic-turntable", "CNN cells", "02_cnn", cnn_cells, n_tt * (main + variants)),
        GridPlan("fcrn", "synthetic-scenes", "FCRN folds", "07_fcrn", fcrn_cells, fcrn_cells * m * n_sc * f.epochs * px),
        GridPlan("multitask", "synthetic-scenes", "multitask folds", "08_fusion", 2 * fu.folds,
                 2 * fu.folds * 2 * n_sc * fe * px),
        GridPlan("fusion", "synthetic-scenes", "fusion folds", "08_fusion", 2 * fu.folds,
                 2 * fu.folds * n_sc * (fe * px + 7 * fu.epochs * (fu.input_size / 64) ** 2)),
    ]


def measured_rate(plan: GridPlan, record: ResultRecord) -> dict[str, Any] | None:
    """Seconds per unit of work of ``plan``'s grid in ``record`` (computed cells only), with the
    threads per cell and the cells it is measured on; None when the record has no such grid."""
    g = (record.grid or {}).get("grids", {}).get(plan.grid)
    if not g or not g.get("cell_seconds") or g.get("reused"):
        return None
    seconds = float(sum(g["cell_seconds"]))
    return {"seconds": seconds, "cells": len(g["cell_seconds"]), "threads_per_cell": g.get("threads_per_cell"),
            "engine": g.get("engine"), "per_work": seconds / plan.work}


def estimate(results: str | Path, measured_profile: str = "fast", target: str = "full",
             workers: int = 1) -> list[dict[str, Any]]:
    """Per grid: its cells in ``target``, the measured seconds of the ``measured_profile`` run
    (from its record in ``results``), and the projected hours for ``target`` with ``workers``
    cells at once at the measured threads per cell; "not run" where the record is missing."""
    have, want = get_config(measured_profile), get_config(target)
    rows = []
    for p_have, p_want in zip(grid_plans(have), grid_plans(want)):
        path = Path(results) / record_filename(p_have.experiment, p_have.dataset, measured_profile, {}, have.seed)
        row: dict[str, Any] = {"chapter": p_want.chapter, "experiment": p_want.experiment, "grid": p_want.grid,
                               f"cells ({measured_profile})": p_have.cells, f"cells ({target})": p_want.cells}
        rate = measured_rate(p_have, ResultRecord.load(path)) if path.is_file() else None
        if rate is None:
            row.update({"measured": f"not run (no {path.name} with computed cells)", "hours": math.nan})
        else:
            hours = rate["per_work"] * p_want.work / max(1, workers) / 3600
            row.update({"measured": f"{rate['seconds']:.0f} s for {rate['cells']} cells, "
                                    f"{rate['threads_per_cell']} thread(s) each ({rate['engine']})",
                        "work ratio": p_want.work / p_have.work, "hours": hours})
        rows.append(row)
    return rows
