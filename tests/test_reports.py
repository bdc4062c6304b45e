"""Each chapter's tables and verdicts, built from this session's smoke records: the tables
carry the records' numbers, and every verdict flips when its numbers are changed across its rule."""

from __future__ import annotations

import copy

import pytest

from visgrasp_lite.config import get_config
from visgrasp_lite.grasp import report as grasp_report
from visgrasp_lite.grip import report as grip_report
from visgrasp_lite.realtime import report as rt_report


def _with(rec, changes: dict):
    """A copy of the record with metrics at dotted ``changes`` keys replaced."""
    out = copy.deepcopy(rec)
    for key, value in changes.items():
        d = out.metrics
        *head, last = key.split(".")
        for k in head:
            d = d[k]
        d[last] = value
    return out


def _holds(verdicts, claim_start):
    (v,) = [v for v in verdicts if v.claim.startswith(claim_start)]
    return v.holds


def test_cnn_tables_and_verdicts(smoke):
    rec, _ = smoke["cnn-cv"]
    t = grip_report.table33(rec)
    assert t.loc["21RMN", "BOC"] == pytest.approx(rec.metrics["21RMN"]["table33"]["boc"]["accuracy_mean"], abs=0.01)
    assert t.loc["22TAN", "BOC"] == pytest.approx(rec.metrics["22TAN"]["boc"]["accuracy_mean"], abs=0.01)
    assert rec.metrics["21RMN"]["table33"]["protocol"] == rec.metrics["22TAN"]["table33"]["protocol"]
    # the thesis's Table 3.3 (COIL-100) beside every run, also the synthetic library's, labelled with its set
    assert t.loc["11RMN", "object rec. (thesis, COIL-100)"] == 99.06 and t.loc["22TAN", "object rec. (thesis, COIL-100)"] == 55.23
    g = grip_report.table33_grips(rec)
    assert len(g) == 12 and g.loc[("21RMN", "WOC"), "pinch (thesis, COIL-100)"] == 96.8
    assert g.loc[("11RMN", "BOC"), "pronated (thesis, COIL-100)"] == 18.8  # the column order is pinch, pronated, ...
    assert g.loc[("22TAN", "BOC"), "pinch"] == pytest.approx(
        rec.metrics["22TAN"]["table33"]["boc"]["per_class"]["pinch"], abs=0.05)
    c = grip_report.chance_table(rec)
    assert c.loc["palmar_wrist_neutral", "chance WOC (thesis, COIL-100)"] == 45.0
    assert c.loc["tripod", "chance BOC (thesis, COIL-100)"] == 22.0
    assert len(t) == 6 and set(grip_report.stability_table(rec).index) == {"WOC 1-layer", "WOC 2-layer",
                                                                           "BOC 1-layer", "BOC 2-layer"}
    up = _with(rec, {"pooled.woc.accuracy_mean": 90.0, "pooled.boc.accuracy_mean": 50.0})
    down = _with(rec, {"pooled.woc.accuracy_mean": 50.0, "pooled.boc.accuracy_mean": 90.0})
    assert _holds(grip_report.cnn_verdicts(up), "Within-object above") is True
    assert _holds(grip_report.cnn_verdicts(down), "Within-object above") is False
    relu = _with(rec, {f"{c}.table33.woc.accuracy_mean": 90.0 for c in ("11RMN", "22RMN", "21RMN", "22RML")}
                 | {f"{c}.table33.woc.accuracy_mean": 40.0 for c in ("11TAN", "22TAN")})
    tanh = _with(rec, {f"{c}.table33.woc.accuracy_mean": 40.0 for c in ("11RMN", "22RMN", "21RMN", "22RML")}
                 | {f"{c}.table33.woc.accuracy_mean": 90.0 for c in ("11TAN", "22TAN")})
    assert _holds(grip_report.cnn_verdicts(relu), "ReLU variants above tanh variants in WOC") is True
    assert _holds(grip_report.cnn_verdicts(tanh), "ReLU variants above tanh variants in WOC") is False
    sig = _with(rec, {"anova.layers.p": 0.001})
    assert _holds(grip_report.cnn_verdicts(sig), "Number of layers") is False
    assert _holds(grip_report.cnn_verdicts(_with(rec, {"anova.layers.p": 0.9})), "Number of layers") is True
    assert "ms" in grip_report.latency_sentence(rec)


def test_sift_and_transfer_verdicts(smoke):
    rec, _ = smoke["sift-vs-cnn"]
    assert list(grip_report.sift_table(rec).index) == list(grip_report.SIFT_METHODS)
    slow = _with(rec, {"SIFT-BoVW.ms_per_image.total": 50.0, "CNN 2-layer.ms_per_image.total": 0.5})
    v = grip_report.sift_verdicts(slow)
    assert _holds(v, "SIFT with its bag of words slower") is True and "100.0 times as long" in v[0].text
    assert "order of magnitude or more" in v[0].text
    fast = _with(rec, {"SIFT-BoVW.ms_per_image.total": 0.05, "CNN 2-layer.ms_per_image.total": 0.5})
    v = grip_report.sift_verdicts(fast)
    assert _holds(v, "SIFT with its bag of words slower") is False
    assert "10.0 times as fast (an order of magnitude or more)" in v[0].text and "times as long" not in v[0].text
    assert grip_report.times_as_long(0.0, 0.5).startswith("not compared")  # no division by a zero time
    # HOG: the thesis puts it between SIFT and the learned method
    between = {"SIFT-BoVW.ms_per_image.total": 50.0, "HOG.ms_per_image.total": 5.0, "CNN 2-layer.ms_per_image.total": 0.5}
    assert _holds(grip_report.sift_verdicts(_with(rec, between)), "HOG faster than SIFT") is True
    assert _holds(grip_report.sift_verdicts(_with(rec, {**between, "HOG.ms_per_image.total": 0.2})),
                  "HOG faster than SIFT") is False
    assert _holds(grip_report.sift_verdicts(_with(rec, {**between, "HOG.ms_per_image.total": 60.0})),
                  "HOG faster than SIFT") is False
    tr, _ = smoke["transfer"]
    helped = _with(tr, {"EfficientNet-Lite0 fine-tuned.boc.accuracy_mean": 99.0, "CNN 2-layer.boc_on_finetune_folds": 40.0})
    assert _holds(grip_report.transfer_verdicts(helped), "The pretrained network, fine-tuned") is False
    not_helped = _with(tr, {"EfficientNet-Lite0 fine-tuned.boc.accuracy_mean": 10.0,
                            "CNN 2-layer.boc_on_finetune_folds": 40.0})
    assert _holds(grip_report.transfer_verdicts(not_helped), "The pretrained network, fine-tuned") is True
    probe = _with(tr, {"EfficientNet-Lite0 probe.boc.accuracy_mean": 99.0, "CNN 2-layer.boc.accuracy_mean": 40.0})
    assert _holds(grip_report.transfer_verdicts(probe), "The pretrained network, as a linear probe") is False
    cnn = tr.metrics["CNN 2-layer"]
    nf = tr.metrics["protocol"]["finetune_folds"]
    assert cnn["boc_on_finetune_folds"] == pytest.approx(sum(cnn["boc"]["fold_means"][:nf]) / nf)
    assert "thesis: ResNet-50 fine-tuned (Table 3.9: seen and unseen test objects)" in grip_report.transfer_table(tr).index
    (pv,) = [x for x in grip_report.transfer_verdicts(probe) if x.claim.startswith("The pretrained network, as a linear")]
    assert "this book's addition" in pv.claim and "3.6.2" not in pv.claim  # the thesis ran no probe
    assert pv.text.endswith("not as this book expected.") and "thesis" not in pv.text


def test_realtime_tables_and_verdicts(smoke):
    rt, _ = smoke["realtime"]
    assert _holds(rt_report.realtime_verdicts(_with(rt, {"accuracy": 90.0})), "The thesis's accuracy") is True
    assert _holds(rt_report.realtime_verdicts(_with(rt, {"accuracy": 40.0})), "The thesis's accuracy") is False
    ctl, _ = smoke["control"]
    t37 = rt_report.table37(ctl)
    assert t37.loc[6, "seen, first (sim)"] == pytest.approx(ctl.metrics["per_block"]["6"]["success_seen_first"], abs=0.1)
    better = _with(ctl, {"success_rate_block_6": 90.0, "success_rate_blocks_1_5": 70.0})
    worse = _with(ctl, {"success_rate_block_6": 60.0, "success_rate_blocks_1_5": 70.0})
    assert _holds(rt_report.control_verdicts(better), "Error correction raises") is True
    assert _holds(rt_report.control_verdicts(worse), "Error correction raises") is False
    helps = _with(ctl, {"correction.manual.success_rate": 80.0, "correction.none.success_rate": 50.0})
    assert _holds(rt_report.control_verdicts(helps), "Correction itself raises") is True
    assert _holds(rt_report.control_verdicts(_with(ctl, {"correction.manual.success_rate": 40.0,
                                                          "correction.none.success_rate": 50.0})),
                  "Correction itself raises") is False
    c = ctl.metrics["correction"]
    assert c["none"]["corrections"] == 0 and c["manual"]["success_rate"] == ctl.metrics["success_rate_block_6"]
    assert "300 ms" in rt_report.trigger_sentence(ctl) and len(rt_report.trigger_table(ctl)) == 4
    assert "ms" in rt_report.latency_sentence(rt, 300)
    lat = rt_report.latency_sentence(rt, 300)
    assert "450 ms" in lat and "78 ± 6 ms" in lat and "(3.5.3)" in lat and "2014" not in lat
    assert "(3.4.7, 3.5.3)" in rt_report.trigger_sentence(ctl)


def test_the_real_time_test_s_and_the_protocol_s_other_verdicts_flip_with_their_numbers(smoke):
    """Seen above novel, the target verdict's worst grip, faster trials from block 1 to 6, and
    automatic correction faster than manual re-capture."""
    rt, _ = smoke["realtime"]
    name = "Seen objects easier"
    assert _holds(rt_report.realtime_verdicts(_with(rt, {"accuracy_seen": 90.0, "accuracy_novel": 60.0})), name) is True
    assert _holds(rt_report.realtime_verdicts(_with(rt, {"accuracy_seen": 60.0, "accuracy_novel": 90.0})), name) is False
    grips = sorted(rt.metrics["seeds"]["per_grip_min"])
    weak = _with(rt, {f"seeds.per_grip_min.{g}": 40.0 if g == grips[0] else 80.0 for g in grips})
    (every,) = [v for v in rt_report.target_verdicts(weak) if v.claim == "Every grip"]
    assert every.holds is False and str(rt_report.SHORT[grips[0]]) in every.text
    ctl, _ = smoke["control"]

    def times(block1, block6, manual, automatic):
        return rt_report.control_verdicts(_with(ctl, {
            "per_block.1.trial_time_s": block1, "per_block.6.trial_time_s": block6,
            "correction.manual.trial_time_s": manual, "correction.automatic.trial_time_s": automatic}))

    assert _holds(times(10.0, 5.0, 8.0, 6.0), "Trials get faster") is True
    assert _holds(times(10.0, 5.0, 8.0, 6.0), "Automatic correction (3.7.4") is True
    assert _holds(times(5.0, 10.0, 6.0, 8.0), "Trials get faster") is False
    assert _holds(times(5.0, 10.0, 6.0, 8.0), "Automatic correction (3.7.4") is False


def _aim(ctl, manual, automatic, trials=(3, 5)):
    """``ctl`` with block 6's fixed shares by aim: ``manual`` and ``automatic`` are (badly aimed,
    well aimed) percentages over ``trials`` (badly, well aimed) trials."""
    out = {}
    for scheme, pct in (("manual", manual), ("automatic", automatic)):
        for aim, p, n in (("misaimed", pct[0], trials[0]), ("well_aimed", pct[1], trials[1])):
            out.update({f"correction.{scheme}.by_aim.{aim}.trials": n, f"correction.{scheme}.by_aim.{aim}.fixed_pct": p,
                        f"correction.{scheme}.by_aim.{aim}.fixed": round(p * n / 100)})
    return _with(ctl, out)


def test_the_bad_picture_explanation_needs_manual_recapture_ahead_on_badly_aimed_trials(smoke):
    """A smaller deficit is not an advantage: with automatic correction ahead on both kinds of
    trial (fast, seed 0: 66.7 / 60 % manual against 100 / 100 % automatic) the explanation fails."""
    ctl, _ = smoke["control"]
    name = "A bad picture is what automatic correction cannot fix"
    behind = rt_report.control_verdicts(_aim(ctl, (66.7, 60.0), (100.0, 100.0)))
    assert _holds(behind, name) is False
    assert "not ahead on the badly aimed" in next(v for v in behind if v.claim.startswith(name)).text
    assert _holds(rt_report.control_verdicts(_aim(ctl, (100.0, 80.0), (33.3, 80.0))), name) is True
    assert _holds(rt_report.control_verdicts(_aim(ctl, (100.0, 100.0), (80.0, 60.0))), name) is False


def test_scaling_table_and_verdicts(smoke):
    """The more-scenes comparison: one row per split and M of both records, and verdicts that
    flip with the numbers (more scenes above or below; the 75 % goal reached or not)."""
    rec, _ = smoke["fcrn"]
    n = rec.metrics["protocol"]["images"]
    more = _with(rec, {"protocol.images": 4 * n, "image.M1.accuracy_top": 80.0,  # object-wise: no better
                       "object.M1.accuracy_top": rec.metrics["object"]["M1"]["accuracy_top"]})
    t = grasp_report.scaling_table(rec, more)
    assert set(t.index) == {(k, m) for k in ("image-wise", "object-wise", "between-shape") for m in (1, 3)}
    p = rec.metrics["protocol"]
    recipe = f"batch {p['batch_size']}, lr {p['lr']:g}, {p['epochs']} epochs"
    assert t.loc[("image-wise", 1), f"top: {4 * n} scenes, {recipe}"] == 80.0
    assert t.loc[("image-wise", 1), "top (thesis, Cornell)"] == 83.3
    assert t.loc[("image-wise", 3), f"any right: {n} scenes, {recipe}"] == round(rec.metrics["image"]["M3"]["accuracy_upper"], 1)
    with pytest.raises(ValueError, match="same scenes and recipe"):
        grasp_report.scaling_table(rec, rec)
    v = grasp_report.scaling_verdicts(rec, more)
    assert _holds(v, f"image-wise, M = 1: {4 * n} scenes beat") is (rec.metrics["image"]["M1"]["accuracy_top"] < 80)
    assert _holds(v, f"object-wise, M = 1: {4 * n} scenes beat") is False
    assert _holds(v, "image-wise, M = 1 on") is True
    assert _holds(grasp_report.scaling_verdicts(rec, _with(more, {"image.M1.accuracy_top": 74.9})),
                  "image-wise, M = 1 on") is False


def test_scaling_curve_and_the_diminishing_returns_verdict(smoke):
    """The curve keeps only fast records with the image-wise split, sorted by scenes; the
    verdict needs three runs and flips when the second step buys more than the first."""
    import dataclasses

    rec, _ = smoke["fcrn"]
    base = _with(rec, {"image.M5": rec.metrics["image"]["M3"]})

    def run(n, m1):
        return dataclasses.replace(_with(base, {"protocol.images": n, "image.M1.accuracy_top": m1}), profile="fast")

    curve = grasp_report.scaling_curve([run(2160, 66.0), None, rec, run(540, 55.0), run(8640, 68.0)])
    assert curve.index.tolist() == [540, 2160, 8640]  # the smoke record and None left out
    assert curve["M = 1 top"].tolist() == [55.0, 66.0, 68.0]
    assert curve["M = 5 any right"].iloc[0] == rec.metrics["image"]["M3"]["accuracy_upper"]
    v = grasp_report.diminishing_verdict(curve)
    assert v.holds is True and v.numbers == {"the first step": 11.0, "the second": 2.0}
    assert grasp_report.diminishing_verdict(
        grasp_report.scaling_curve([run(540, 55.0), run(2160, 60.0), run(8640, 68.0)])).holds is False
    assert grasp_report.diminishing_verdict(curve.iloc[:2]) is None


def test_fcrn_tables_and_verdicts(smoke):
    rec, _ = smoke["fcrn"]
    t = grasp_report.fcrn_table(rec)
    assert set(t.index) == {(k, m) for k in ("image-wise", "object-wise", "between-shape") for m in (1, 3)}
    t41 = grasp_report.table41(rec)
    assert "GG-CNN (rerun here, same crops and folds)" in t41.index
    assert t41.loc["FCRN, M = 1 (thesis, Cornell)", "object-wise"] == 81.0
    assert t41.loc["folds evaluated", "image-wise"] == rec.metrics["image"]["M1"]["folds"] == 2
    assert t41.loc["GG-CNN (rerun here, same crops and folds)", "between-shape"] is None  # where the peers are
    t42 = grasp_report.table42(rec)
    assert t42.loc[("image-wise", 3), "lower: mean over the M"] == round(rec.metrics["image"]["M3"]["accuracy_mean_hypothesis"], 1)
    speed = grasp_report.speed_table(rec)
    peer_ms = rec.metrics["image"]["GG-CNN"]["ms_per_image"]["total"]
    assert speed.loc[("image-wise", "M = 1"), "ratio FCRN / GG-CNN (totals)"] == pytest.approx(
        rec.metrics["image"]["M1"]["ms_per_image"]["total"] / peer_ms, abs=0.01)
    wins = _with(rec, {"image.M3.accuracy_top": 60.0, "image.M1.accuracy_top": 40.0,
                       "image.M3.accuracy_mean_decodable": 30.0, "image.M3.accuracy_upper": 95.0})
    loses = _with(rec, {"image.M3.accuracy_top": 20.0, "image.M1.accuracy_top": 40.0,
                        "image.M3.accuracy_mean_decodable": 30.0, "image.M3.accuracy_upper": 80.0})
    for claim in ("image-wise: the ranked choice", "image-wise: the mixture-fit ranking", "image-wise: at least one"):
        assert _holds(grasp_report.fcrn_verdicts(wins), claim) is True
        assert _holds(grasp_report.fcrn_verdicts(loses), claim) is False
    hard = _with(rec, {"image.M1.accuracy_top": 60.0, "object.M1.accuracy_top": 50.0, "shape.M1.accuracy_top": 40.0})
    easy = _with(hard, {"shape.M1.accuracy_top": 55.0})
    assert _holds(grasp_report.fcrn_verdicts(hard), "Unseen shapes") is True
    assert _holds(grasp_report.fcrn_verdicts(easy), "Unseen shapes") is False  # above the object-wise 50
    only_m3 = copy.deepcopy(rec)
    for kind in ("image", "object", "shape"):
        only_m3.metrics[kind].pop("M1")
    assert grasp_report.fcrn_verdicts(only_m3) == []  # nothing to compare without M = 1, and no error
    rg = _with(rec, {"object.M1.accuracy_top": 10.0})
    assert _holds(grasp_report.fcrn_verdicts(_with(rec, {"object.M1.accuracy_top": 50.0}), rg),
                  "A random ground truth") is True
    assert _holds(grasp_report.fcrn_verdicts(_with(rec, {"object.M1.accuracy_top": 5.0}), rg),
                  "A random ground truth") is False
    ns = _with(rec, {"image.M1.accuracy_top": 30.0})  # stands in for the run without skips
    assert _holds(grasp_report.fcrn_verdicts(_with(rec, {"image.M1.accuracy_top": 50.0}), no_skips=ns),
                  "Long skip connections do not help") is False
    assert _holds(grasp_report.fcrn_verdicts(_with(rec, {"image.M1.accuracy_top": 20.0}), no_skips=ns),
                  "Long skip connections do not help") is True
    sim = _with(rec, {"image.M1.accuracy_top": 60.0})
    assert _holds(grasp_report.cornell_verdicts(_with(rec, {"image.M1.accuracy_top": 40.0}), sim),
                  "image-wise, M = 1: pretraining") is True
    assert _holds(grasp_report.cornell_verdicts(_with(rec, {"image.M1.accuracy_top": 70.0}), sim),
                  "image-wise, M = 1: pretraining") is False
    recipe, _ = smoke["fcrn-recipe"]
    table = grasp_report.recipe_table(recipe)
    names = list(recipe.metrics["variants"])
    assert len(table) == len(names) == 8 and table.loc[names[3], "against"] == names[1]
    assert recipe.metrics["variants"][names[7]]["settings"]["copies"] == 6
    multi = recipe.metrics["variants"][names[1]]["multi"]["hypotheses"]
    assert multi == max(get_config("smoke").fcrn.hypotheses) and f"M = {multi} any right %" in table.columns
    def rows(changes):  # variant names hold dots ("lr 0.002"), so not _with's dotted keys
        out = copy.deepcopy(recipe)
        for (i, key), value in changes.items():
            out.metrics["variants"][names[i]][key] = value
        return out

    up = rows({(1, "accuracy_top"): 50.0, (0, "accuracy_top"): 30.0})
    down = rows({(1, "accuracy_top"): 20.0, (0, "accuracy_top"): 30.0})
    assert _holds(grasp_report.recipe_verdicts(up), "More scenes help") is True
    assert _holds(grasp_report.recipe_verdicts(down), "More scenes help") is False
    gap = rows({(1, "accuracy_top_train"): 95.0, (1, "accuracy_top"): 50.0})
    assert _holds(grasp_report.recipe_verdicts(gap), "The profile's network fits") is True
    def multi_top(i, value):
        out = copy.deepcopy(recipe)
        out.metrics["variants"][names[i]]["multi"]["accuracy_top"] = value
        out.metrics["variants"][names[i]]["accuracy_top"] = 40.0
        return out

    claim = f"With the profile's recipe, M = {multi} hypotheses beat one"
    assert _holds(grasp_report.recipe_verdicts(multi_top(1, 55.0)), claim) is True
    assert _holds(grasp_report.recipe_verdicts(multi_top(1, 35.0)), claim) is False
    earlier = f"With {names[4].split(' instead')[0]} (this book's earlier loss), M = {multi} hypotheses do not"
    assert _holds(grasp_report.recipe_verdicts(multi_top(4, 35.0)), earlier) is True
    assert _holds(grasp_report.recipe_verdicts(multi_top(4, 55.0)), earlier) is False
    aug = "At the profile's epochs, 6 copies of each crop, drawn once (4.4.2's augmentation) help M = "
    copies = rows({(7, "accuracy_top"): 60.0, (1, "accuracy_top"): 40.0})
    assert _holds(grasp_report.recipe_verdicts(copies), aug + "1") is True
    copies = rows({(7, "accuracy_top"): 30.0, (1, "accuracy_top"): 40.0})
    assert _holds(grasp_report.recipe_verdicts(copies), aug + "1") is False
    old = copy.deepcopy(recipe)  # a record from before the copies' row: no verdict about them
    del old.metrics["variants"][names[7]]
    for row in old.metrics["variants"].values():
        del row["settings"]["copies"]
    assert not [v for v in grasp_report.recipe_verdicts(old) if v.claim.startswith(aug[:25])]
    assert table.loc[names[7], "seconds (train and score)"] >= recipe.metrics["variants"][names[7]]["feature_seconds"] > 0
    for value, holds in ((70.0, True), (10.0, False)):
        out = multi_top(1, 40.0)
        out.metrics["variants"][names[7]]["multi"]["accuracy_top"] = value
        assert _holds(grasp_report.recipe_verdicts(out), aug + str(multi)) is holds
    assert recipe.metrics["variants"][names[6]]["settings"]["only_clear_maps"] is True
    faint = "Reading the maps whose second plate is faint helps M = 1"
    assert _holds(grasp_report.recipe_verdicts(rows({(1, "accuracy_top"): 50.0, (6, "accuracy_top"): 40.0})), faint) is True
    assert _holds(grasp_report.recipe_verdicts(rows({(1, "accuracy_top"): 40.0, (6, "accuracy_top"): 50.0})), faint) is False
    faint_m = f"Reading faint maps, with the clear ones ranked first, helps M = {multi}"
    for value, holds in ((30.0, True), (70.0, False)):
        out = multi_top(1, 50.0)
        out.metrics["variants"][names[6]]["multi"]["accuracy_top"] = value
        assert _holds(grasp_report.recipe_verdicts(out), faint_m) is holds
    epochs = "The profile's epochs"
    # smoke's one epoch cannot be halved: its epochs row repeats the profile's and gets no verdict
    assert not [v for v in grasp_report.recipe_verdicts(recipe) if v.claim.startswith(epochs)]

    def epochs_row(profile_top, fewer_top):
        out = copy.deepcopy(recipe)
        rows_ = out.metrics["variants"]
        rows_[names[5]]["settings"]["epochs"] = rows_[names[1]]["settings"]["epochs"] + 5
        rows_[names[1]]["multi"]["accuracy_top"], rows_[names[5]]["multi"]["accuracy_top"] = profile_top, fewer_top
        return out

    assert _holds(grasp_report.recipe_verdicts(epochs_row(50.0, 40.0)), epochs) is True
    assert _holds(grasp_report.recipe_verdicts(epochs_row(40.0, 50.0)), epochs) is False
    assert table[f"M = {multi} top %"].isna().sum() == 3  # the largest M only where the choice is about it
    assert list(table["networks"]) == [1, 2, 1, 1, 2, 2, 2, 2]
    old = copy.deepcopy(recipe)  # a record from before the largest M was trained: M = 1 only
    for row in old.metrics["variants"].values():
        row.pop("multi")
    assert not any("M = 3" in c for c in grasp_report.recipe_table(old).columns)
    assert not [v for v in grasp_report.recipe_verdicts(old) if "hypotheses" in v.claim]
    ms = recipe.metrics["step_ms"]
    assert _holds(grasp_report.recipe_verdicts(recipe), "Caching") == (
        ms["encoder frozen, features cached"] < ms["encoder frozen"] < ms["encoder trained"])


def test_family_table_and_sentence(smoke):
    """The per-family table sorts the hardest family for M = 1 first and puts each labelled run's
    columns side by side; the sentence names the lowest and highest families with their numbers;
    a record without per-family results adds nothing."""
    rec, _ = smoke["fcrn"]
    fam = rec.metrics["image"]["M1"]["per_family"]
    names = sorted(fam)
    assert len(names) >= 6
    changes = {f"image.M1.per_family.{f}.accuracy_top": float(10 * k) for k, f in enumerate(names)}
    changes[f"image.M3.per_family.{names[0]}.accuracy_upper"] = 77.0
    ranked = _with(rec, changes)
    t = grasp_report.family_table({"a": ranked, "b": rec})
    assert t.index[0] == names[0] and t.index[-1] == names[-1]
    assert {"M = 1 top: a", "M = 3 top: a", "M = 3 any right: a", "M = 1 top: b", "largest GT plate (crop px)"} <= set(t.columns)
    assert t.loc[names[1], "M = 1 top: a"] == 10.0
    text = grasp_report.family_sentence(ranked)
    assert text.startswith(f"Image-wise, M = 1 is least often right on {names[0]} 0.0 %, {names[1]} 10.0 %")
    assert f"{names[-1]} {10.0 * (len(names) - 1):.1f} %" in text and f"{names[0]} 77.0 %" in text
    bare = _with(rec, {"image.M1": {k: v for k, v in rec.metrics["image"]["M1"].items() if k != "per_family"}})
    assert grasp_report.family_table({"bare": bare}).empty
    assert grasp_report.family_sentence(bare) == ""



def _objects(*rows):
    """A stand-in for a synthetic set: only its ``meta["objects"]`` (id, family, sides in cm, and
    the four-grip label the generator writes there)."""
    from types import SimpleNamespace

    def side(s):
        return s if isinstance(s, tuple) else (s, s, s)

    return SimpleNamespace(meta={"objects": [
        {"object_id": o, "family": f, "width_cm": side(s)[0], "depth_cm": side(s)[1], "height_cm": side(s)[2],
         "grip": "pinch"} for o, f, s in rows]})


def _test_record(objects: dict, grips=("pinch", "tripod", "palmar_wrist_neutral", "palmar_wrist_pronated")):
    """A real-time record holding only what the weakest-grip report reads: ``objects`` maps an id
    to (grip, {grip: frames}, frames with no object)."""
    from types import SimpleNamespace

    per_object, right, total = {}, dict.fromkeys(grips, 0), dict.fromkeys(grips, 0)
    for oid, (grip, preds, none) in objects.items():
        per_object[str(oid)] = {"grip": grip, "novel": True, "no_object": none,
                                "predictions": {g: preds.get(g, 0) for g in grips}}
        right[grip] += preds.get(grip, 0)
        total[grip] += sum(preds.values()) + none
    per_grip = {g: 100 * right[g] / total[g] if total[g] else float("nan") for g in grips}
    return SimpleNamespace(metrics={"per_grip": per_grip, "per_object": per_object, "classes": list(grips)})


def test_the_weakest_grips_objects_are_read_against_their_familys_training_sizes():
    library = _objects((14001, "cube", 1.3), (14002, "cube", 4.4), (14003, "cube", 6.0), (14004, "cube", 2.0),
                       (1, "ball", 3.5))
    trained = {14001, 14002, 14003, 1}  # 14004 (2.0 cm, pinch) is in the library but did not train the network

    def sentence(webcam_objects, objects, trained=trained):
        return rt_report.weakest_grip_sentence(_test_record(objects), library, _objects(*webcam_objects), trained)

    cube = {14000: ("pinch", {"tripod": 7}, 0), 2: ("tripod", {"tripod": 7}, 0)}
    webcam = [(14000, "cube", 2.6), (2, "ball", 4.0)]
    table = rt_report.weakest_grip_objects(_test_record(cube), library, _objects(*webcam), trained)
    assert list(table.index) == ["cube 14000"]  # only the weakest grip's objects
    assert table.loc["cube 14000", "pinch frames right"] == "0 of 7"
    assert table.loc["cube 14000", "its misses mostly"] == "tripod"
    # the family's training objects only (not the 3.5 cm tripod ball), by grip
    assert table.loc["cube 14000", "its family in training, by grip (largest sides, cm)"] == \
        "pinch 1.3 (1 object); tripod 4.4 to 6.0 (2 objects)"
    said = sentence(webcam, cube)
    assert "0 of 7 frames right" in said and "largest pinch cube" in said and "(1.30 cm)" in said and "(4.40 cm)" in said
    # outside the untaught range, below it or above it, nothing is said to lie in it
    for size in (1.0, 5.0):
        assert "lies between" not in sentence([(14000, "cube", size), (2, "ball", 4.0)], cube)
    # a training object of 2.0 cm moves the range's lower end
    assert "(2.00 cm)" in sentence(webcam, cube, trained | {14004})
    # the other way round: a 3.5 cm tripod cube called pinch lies between the same two
    up = {14000: ("tripod", {"pinch": 7}, 0), 2: ("pinch", {"pinch": 7}, 0)}
    said = sentence([(14000, "cube", 3.5), (2, "cube", 2.0)], up)
    assert "weakest grip is tripod" in said and "largest pinch cube" in said and "smallest tripod one (4.40 cm)" in said
    # a thin object's grip is not its size's: no range is claimed for it
    thin = {14000: ("pinch", {"tripod": 7}, 0), 2: ("tripod", {"tripod": 7}, 0)}
    assert "lies between" not in sentence([(14000, "cube", (2.6, 2.6, 0.5)), (2, "ball", 4.0)], thin)
    # misses that are mostly frames without an object are said so, and claim no range
    lost = {14000: ("pinch", {"tripod": 1}, 6), 2: ("tripod", {"tripod": 7}, 0)}
    said = sentence(webcam, lost)
    assert "misses mostly no object" in said and "lies between" not in said
    # a tie between two grips: both names, not a unique answer (so no range is looked for), and shown by their
    # short names (a guard: the same output as before grip_rule; the tie was already said so)
    tie = {14000: ("pinch", {"tripod": 3, "palmar_wrist_neutral": 3}, 1), 2: ("tripod", {"tripod": 7}, 0)}
    po = _test_record(tie).metrics["per_object"]["14000"]
    assert rt_report._missed_as(po, "pinch") == ("palmar_wrist_neutral or tripod", False)
    assert rt_report._missed_as(_test_record(cube).metrics["per_object"]["14000"], "pinch") == ("tripod", True)
    said = sentence(webcam, tie)
    assert "misses mostly neutral or tripod" in said and "lies between" not in said
    table = rt_report.weakest_grip_objects(_test_record(tie), library, _objects(*webcam), trained)
    assert table.loc["cube 14000", "its misses mostly"] == "neutral or tripod"
    # the target decides who is listed: 4 of 8 frames is 50 %, not under it; 3 of 8 is
    half = {14000: ("pinch", {"pinch": 4, "tripod": 4}, 0), 2: ("tripod", {"tripod": 8}, 0)}
    assert "No pinch object has fewer than 50 %" in sentence(webcam, half)
    under = {14000: ("pinch", {"pinch": 3, "tripod": 5}, 0), 2: ("tripod", {"tripod": 8}, 0)}
    assert "3 of 8 frames right" in sentence(webcam, under)
    # an object the webcam set does not describe is still listed
    assert "object 14000 has 0 of 7 frames right" in sentence([(2, "ball", 4.0)], cube)
    # five grips: the grips come from the sides by the five-grip rule, not from the meta's four-grip label
    grips5 = ("pinch", "tripod", "palmar_wrist_neutral", "palmar_wrist_pronated", "lateral")
    cards = _objects((8001, "card", (6.0, 4.0, 0.1)), (8002, "card", (5.0, 3.5, 0.1)))
    rec5 = _test_record({8000: ("lateral", {"pinch": 7}, 0), 2: ("pinch", {"pinch": 7}, 0)}, grips5)
    said = rt_report.weakest_grip_sentence(rec5, cards, _objects((8000, "card", (5.5, 4.0, 0.1))), {8001, 8002})
    assert "weakest grip is lateral" in said and "no card with the lateral grip" not in said


def _weighted_record(weighted: dict, unweighted: dict | None):
    """A real-time record with what the before/after table and the class-weight sentence read."""
    from types import SimpleNamespace

    def spread(r):
        return {"runs": [{}, {}], "accuracy_mean": r["all"], "accuracy_seen_mean": r["all"] + 1,
                "accuracy_novel_mean": r["novel"], "per_grip_min": r["grips"]}

    grips = {"pinch": 10.0, "tripod": 20.0, "palmar_wrist_neutral": 30.0, "palmar_wrist_pronated": 40.0}
    m = {"before": {"accuracy": 40.5, "accuracy_seen": 55.4, "accuracy_novel": 33.0, "per_grip": grips},
         "seeds": spread(weighted), "training": {"class_weights": unweighted is not None}}
    if unweighted is not None:
        m["unweighted"] = spread(unweighted)
    return SimpleNamespace(metrics=m)


def test_the_class_weights_row_and_sentence_come_from_both_trainings():
    g = {"pinch": 42.9, "tripod": 100.0, "palmar_wrist_neutral": 97.6, "palmar_wrist_pronated": 76.2}
    gw = {**g, "pinch": 52.4, "palmar_wrist_pronated": 74.6}
    rec = _weighted_record({"all": 78.0, "novel": 74.6, "grips": gw}, {"all": 77.1, "novel": 75.0, "grips": g})
    table = rt_report.before_after_table(rec)
    assert list(table.index) == ["before (first pipeline, clean training images, unweighted loss)",
                                 "now, unweighted loss (mean of 2 networks; per grip the worst)",
                                 "now, grip-weighted loss (mean of 2 networks; per grip the worst)", "target"]
    assert table.loc["now, unweighted loss (mean of 2 networks; per grip the worst)", "pinch (%)"] == 42.9
    assert table.loc["now, grip-weighted loss (mean of 2 networks; per grip the worst)", "pinch (%)"] == 52.4
    said = rt_report.class_weight_sentence(rec)
    assert "rose from 77.1 to 78.0 % overall" in said and "fell from 75.0 to 74.6 % on the novel" in said
    assert "worst grip, pinch, rose from 42.9 to 52.4 %" in said and "it is still the weighted networks' worst grip" in said
    # the other way round: the sentence says what happened, not what was hoped
    back = _weighted_record({"all": 77.1, "novel": 75.0, "grips": g}, {"all": 78.0, "novel": 75.0, "grips": gw})
    said = rt_report.class_weight_sentence(back)
    assert "fell from 78.0 to 77.1 % overall" in said and "stayed at 75.0 % on the novel" in said
    assert "worst grip, pinch, fell from 52.4 to 42.9 %" in said and "still" in said
    # another worst grip once weighted: named with its own number
    shifted = _weighted_record({"all": 78.0, "novel": 74.6, "grips": {**gw, "pinch": 80.0}},
                               {"all": 77.1, "novel": 75.0, "grips": g})
    said = rt_report.class_weight_sentence(shifted)
    assert "pinch, rose from 42.9 to 80.0 %" in said and "the weighted networks' worst grip is pronated (74.6 %)" in said
    # a run trained one way only: no row, no sentence; the row says how its networks were trained
    weighted_only = _weighted_record({"all": 78.0, "novel": 74.6, "grips": gw}, None)
    weighted_only.metrics["training"]["class_weights"] = True
    assert list(rt_report.before_after_table(weighted_only).index)[1] == \
        "now, grip-weighted loss (mean of 2 networks; per grip the worst)"
    one = _weighted_record({"all": 78.0, "novel": 74.6, "grips": gw}, None)
    assert list(rt_report.before_after_table(one).index) == ["before (first pipeline, clean training images, unweighted loss)",
                                                              "now (mean of 2 networks; per grip the worst)", "target"]
    assert rt_report.class_weight_sentence(one) == ""


def test_correction_table_names_its_units_and_rounds(smoke):
    ctl, _ = smoke["control"]
    t = rt_report.correction_table(ctl)
    assert list(t.index) == ["manual", "automatic", "none"]
    assert t.loc["manual", "success (%)"] == round(ctl.metrics["correction"]["manual"]["success_rate"], 1)
    assert t.loc["none", "corrections per trial (mean)"] == 0
    assert "misaimed: fixed / trials" in t.columns
