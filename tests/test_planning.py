"""The full-profile projection: cells counted from the config, rates from a record's cells."""

from visgrasp_lite.config import get_config
from visgrasp_lite.planning import estimate, grid_plans
from visgrasp_lite.results import ResultRecord


def test_the_full_profile_has_more_cells_and_work_than_fast():
    fast, full = grid_plans(get_config("fast")), grid_plans(get_config("full"))
    assert [p.grid for p in fast] == [p.grid for p in full]
    for a, b in zip(fast, full):
        assert b.cells >= a.cells and b.work > a.work
    cnn = get_config("fast").cnn
    assert fast[0].cells == 2 * (2 * cnn.folds * cnn.inits + cnn.table33_folds) + 18 * cnn.table33_folds


def test_a_projection_scales_the_measured_seconds_and_says_not_run_without_a_record(tmp_path):
    rows = estimate(tmp_path, "fast", "full")
    assert all(r["measured"].startswith("not run") for r in rows)
    plan = grid_plans(get_config("fast"))[0]
    rec = ResultRecord("cnn-cv", "fast", "synthetic-turntable", metrics={}, seed=0,
                       grid={"grids": {"CNN cells": {"cell_seconds": [2.0] * plan.cells, "reused": 0,
                                                     "threads_per_cell": 1, "engine": "serial"}}})
    rec.save(tmp_path)
    row = estimate(tmp_path, "fast", "full")[0]
    full = grid_plans(get_config("full"))[0]
    assert abs(row["hours"] - 2.0 * plan.cells * full.work / plan.work / 3600) < 1e-9
    assert abs(estimate(tmp_path, "fast", "full", workers=4)[0]["hours"] - row["hours"] / 4) < 1e-9


def test_the_fusion_chapters_plans_count_its_own_fcrn_epochs():
    """fusion.fcrn_epochs (fast 12, full 60), not the fcrn section's (16, 50), sizes chapter 08's grids."""
    from dataclasses import replace

    for profile in ("fast", "full"):
        cfg = get_config(profile)
        plans = {p.experiment: p for p in grid_plans(cfg)}
        doubled = {p.experiment: p for p in grid_plans(replace(cfg, fusion=replace(cfg.fusion,
                                                                             fcrn_epochs=2 * cfg.fusion.fcrn_epochs)))}
        assert abs(doubled["multitask"].work / plans["multitask"].work - 2.0) < 1e-9
        assert doubled["fusion"].work > plans["fusion"].work and doubled["fcrn"].work == plans["fcrn"].work
        other = {p.experiment: p for p in grid_plans(replace(cfg, fcrn=replace(cfg.fcrn, epochs=2 * cfg.fcrn.epochs)))}
        assert other["multitask"].work == plans["multitask"].work  # set fcrn_epochs: the fcrn section's do not count


def test_the_plans_and_the_fusion_chapter_read_one_rule_for_its_fcrn_epochs():
    """Unset (0), fusion.fcrn_epochs falls back to the fcrn section's epochs in the plans as in
    the networks the chapter trains (Config.fusion_fcrn_epochs, read by both)."""
    from dataclasses import replace

    from visgrasp_lite.fusion.multitask import chapter_fcrn

    cfg = get_config("fast")
    for fusion_epochs, fcrn_epochs in ((0, 7), (0, 14), (5, 7)):
        c = replace(cfg, fcrn=replace(cfg.fcrn, epochs=fcrn_epochs),
                    fusion=replace(cfg.fusion, fcrn_epochs=fusion_epochs))
        assert c.fusion_fcrn_epochs() == chapter_fcrn(c).epochs == (fusion_epochs or fcrn_epochs)
    unset = replace(cfg, fusion=replace(cfg.fusion, fcrn_epochs=0))
    twice = replace(unset, fcrn=replace(unset.fcrn, epochs=2 * unset.fcrn.epochs))
    a = {p.experiment: p for p in grid_plans(unset)}
    b = {p.experiment: p for p in grid_plans(twice)}
    assert abs(b["multitask"].work / a["multitask"].work - 2.0) < 1e-9  # the fcrn section's epochs now count


def test_the_fcrn_plan_counts_the_folds_the_splits_make():
    """Image- and object-wise give fcrn.folds folds each, between-shape at most its two (4.4.3):
    12 cells in `full`, not 3 x 5."""
    from visgrasp_lite.data.synthetic import scenes
    from visgrasp_lite.grasp.evaluation import grasp_splits

    ds = scenes(get_config("smoke").scenes, 0, progress=False)
    for profile in ("smoke", "fast", "full"):
        cfg = get_config(profile)
        (plan,) = [p for p in grid_plans(cfg) if p.experiment == "fcrn"]
        made = sum(len(grasp_splits(ds, kind, cfg.fcrn, 0).folds) for kind in ("image", "object", "shape"))
        assert plan.cells == made, profile
    assert [p.cells for p in grid_plans(get_config("full")) if p.experiment == "fcrn"] == [12]
