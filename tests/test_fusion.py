"""Thesis chapter 5: grip labels and folds, depth normalisation, the multi-task FCRN and its
loss, the six designs, the voter, model files and ``predict-grip``."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch
from hypothesis import given, settings, strategies as st

from .conftest import CORNELL_DIR, needs_cornell


@pytest.fixture(scope="module")
def grip_scenes():
    """Smoke-size synthetic scenes with three-grip labels (key dropped)."""
    from visgrasp_lite.config import get_config
    from visgrasp_lite.data import load_dataset
    from visgrasp_lite.fusion.data import grip_dataset

    return grip_dataset(load_dataset("synthetic-scenes", get_config("smoke"), progress=False))


@pytest.fixture(scope="module")
def fold_inputs(grip_scenes):
    """A BOC fold's inputs from a multi-task FCRN trained for one epoch (smoke)."""
    from visgrasp_lite.config import get_config
    from visgrasp_lite.fusion.data import grip_splits
    from visgrasp_lite.fusion.designs import fusion_inputs
    from visgrasp_lite.fusion.multitask import MultiTaskDetector, prepare_tasks

    cfg = get_config("smoke")
    prep = prepare_tasks(grip_scenes, cfg.fcrn.input_size)
    fold = grip_splits(grip_scenes, "boc", 1, 5, 0).folds[0]
    det = MultiTaskDetector(cfg.fcrn, cfg.fusion.hypotheses).fit(prep, fold.train, 0, progress=False)
    size = cfg.fusion.input_size
    return (cfg, prep, fold, det, fusion_inputs(det, prep, fold.train, size), fusion_inputs(det, prep, fold.test, size))


def test_degol_mapping_gives_three_grips_with_tool_in_power(grip_scenes):
    from visgrasp_lite.data.labels import GRIPS3, degol_to_grip3

    assert degol_to_grip3("tool") == "power" and degol_to_grip3("3 jaw chuck") == "tripod"
    assert degol_to_grip3("key") is None and degol_to_grip3("pinch") == "pinch"
    assert tuple(grip_scenes.classes) == GRIPS3 and set(np.unique(grip_scenes.labels)) <= {0, 1, 2}
    assert grip_scenes.meta["dropped_key"] > 0  # cards and coins are key objects in the generator
    families = set(grip_scenes.families)
    assert "card" not in families  # every card is a key object


def test_boc_folds_share_no_object_and_test_every_grip(grip_scenes):
    from visgrasp_lite.fusion.data import grip_splits

    for f in grip_splits(grip_scenes, "boc", 2, 5, 0).folds:
        assert not set(grip_scenes.object_ids[f.train]) & set(grip_scenes.object_ids[f.test])
        assert set(grip_scenes.labels[f.test]) == {0, 1, 2}
    woc = grip_splits(grip_scenes, "woc", 2, 5, 0).folds
    assert len(woc) == 2 and not set(woc[0].train) & set(woc[0].test)


@needs_cornell
def test_cornell_label_noise_is_reported():
    from visgrasp_lite.data.cornell import load_cornell
    from visgrasp_lite.fusion.data import describe, grip_dataset

    ds = grip_dataset(load_cornell(CORNELL_DIR, progress=False))
    d = describe(ds)
    assert d["images"] == 75 and set(d["objects_with_two_labels"]) == {"6", "11", "16"}


@settings(max_examples=40, deadline=None)
@given(st.floats(0.2, 3.0), st.floats(0.001, 1.0), st.integers(0, 10_000))
def test_depth_normalisation_round_trips(lo, span, seed):
    from visgrasp_lite.fusion.depth import DepthScale

    rng = np.random.default_rng(seed)
    d = (lo + span * rng.random((12, 12))).astype(np.float32)
    d[rng.random((12, 12)) < 0.2] = 0  # holes: no reading
    s = DepthScale.of(d)
    n = s.normalise(d)
    valid = d > 0
    assert n[valid].min() >= -1e-6 and n[valid].max() <= 1 + 1e-6 and np.all(n[~valid] == 0)
    np.testing.assert_allclose(s.metres(n)[valid], d[valid], rtol=1e-5, atol=1e-5)
    # the range is the valid readings' own: the nearest maps to 0 and the farthest to 1 (a hole is not a depth)
    assert (s.lo, s.hi) == (float(d[valid].min()), float(d[valid].max()))
    assert n[valid].min() == pytest.approx(0, abs=1e-6) and n[valid].max() == pytest.approx(1, abs=1e-6)


def test_crop_depths_samples_the_nearest_reading_and_invents_none():
    """A disc at 0.5 m on a table at 0.9 m, a ring of holes round it and a NaN: every cropped
    depth is one of the image's readings (no blend of an object and a hole), NaN reads as 0."""
    from visgrasp_lite.data.base import GraspDataset
    from visgrasp_lite.fusion.depth import crop_depths
    from visgrasp_lite.grasp.crop import Crop

    H, W = 120, 160
    yy, xx = np.mgrid[:H, :W]
    r = np.hypot(xx - 80, yy - 60)
    depth = np.where(r < 12, 0.5, 0.9).astype(np.float32)
    depth[(r >= 12) & (r < 15)] = 0.0
    depth[5, 5] = np.nan
    ds = GraspDataset("t", np.zeros((1, H, W, 3), np.uint8), np.zeros(1, int), ("power",), np.zeros(1, int),
                      np.full(1, np.nan), np.array(["a"]), depth=depth[None])
    crop = Crop((80.0, 60.0), 64, W)
    out = crop_depths(ds, [crop], 17)  # an odd size: the resize falls between crop pixels
    assert out.shape == (1, 17, 17) and np.isfinite(out).all()
    readings = np.array([0.0, 0.5, 0.9], np.float32)
    np.testing.assert_array_equal(np.unique(out), readings)  # each of them there, and nothing else
    assert out[0, 8, 8] == readings[1]
    with pytest.raises(ValueError, match="needs depth"):
        crop_depths(dataclasses.replace(ds, depth=None), [crop], 17)


def test_depth_errors_are_masked_where_there_is_no_ground_truth():
    from visgrasp_lite.fusion.depth import depth_errors

    truth = np.array([[1.0, 0.0], [2.0, 0.0]])
    pred = np.array([[1.1, 9.0], [1.8, 9.0]])
    e = depth_errors(pred, truth)
    assert e["pixels"] == 2
    assert e["rmse_cm"] == pytest.approx(100 * np.sqrt((0.01 + 0.04) / 2))
    assert e["mare"] == pytest.approx((0.1 / 1 + 0.2 / 2) / 2)


def test_multitask_loss_is_one_grasp_plus_half_depth():
    from visgrasp_lite.fusion.multitask import TaskTargets, multitask_loss, multitask_terms
    from visgrasp_lite.grasp.loss import meta_loss

    g = torch.Generator().manual_seed(0)
    out = {"maps": torch.rand(2, 3, 8, 8, generator=g), "depth": torch.rand(2, 8, 8, generator=g),
           "logits": torch.randn(2, 3, generator=g)}
    mask = (torch.rand(2, 8, 8, generator=g) > 0.3).float()
    t = TaskTargets(torch.rand(2, 8, 8, generator=g), torch.rand(2, 8, 8, generator=g), mask, torch.tensor([0, 2]))
    terms = multitask_terms(out, t)
    depth = (((out["depth"] - t.depth) ** 2) * mask).flatten(1).sum(1).mean()
    assert terms["grasp"] == pytest.approx(meta_loss(out["maps"], t.maps).item())
    assert terms["depth"] == pytest.approx(depth.item())
    assert multitask_loss({k: terms[k] for k in ("grasp", "depth")}).item() == pytest.approx(
        (terms["grasp"] + 0.5 * terms["depth"]).item())
    ce = torch.nn.functional.cross_entropy(out["logits"], t.labels)
    assert multitask_loss(terms, 0.5, 2.0).item() == pytest.approx((terms["grasp"] + 0.5 * depth + 2 * ce).item(), rel=1e-6)


def test_fcrn_heads_shapes_and_forward_returns_the_maps_only():
    from visgrasp_lite.models.fcrn import FCRN

    net = FCRN(5, pretrained=False, width=32, depth=True, classes=3, class_from="decoder").eval()
    x = torch.randn(2, 3, 64, 64)
    out = net.forward_tasks(x)
    assert out["maps"].shape == (2, 5, 32, 32) and out["depth"].shape == (2, 32, 32) and out["logits"].shape == (2, 3)
    torch.testing.assert_close(net(x), out["maps"])
    enc = FCRN(5, pretrained=False, width=32, classes=3).eval()
    assert enc.forward_tasks(x)["logits"].shape == (2, 3) and "depth" not in enc.forward_tasks(x)
    with pytest.raises(ValueError, match="class_from"):
        FCRN(1, pretrained=False, classes=3, class_from="middle")


@pytest.mark.parametrize("channels", [5, 9])
def test_new_first_layer_takes_its_channels_and_keeps_the_pretrained_weights(channels):
    from visgrasp_lite.fusion.designs import Backbone
    from visgrasp_lite.models.pretrained import efficientnet_lite0

    ref = efficientnet_lite0(True).state_dict()
    net = Backbone(channels, 3, pretrained=True, freeze=True)
    assert net(torch.randn(2, channels, 32, 32)).shape == (2, 3)
    own = net.trunk.state_dict()
    assert own["_conv_stem.weight"].shape[1] == channels
    same = [k for k in ref if k in own and not k.startswith(("_conv_stem", "_fc"))]
    assert len(same) > 100 and all(torch.equal(ref[k], own[k]) for k in same)
    trainable = {n for n, p in net.named_parameters() if p.requires_grad}
    assert trainable == {"trunk._conv_stem.weight", "head.1.weight", "head.1.bias"}
    with pytest.raises(RuntimeError):
        net(torch.randn(2, 3, 32, 32))  # an RGB image does not fit a 5- or 9-channel first layer


def test_voter_arrays_predict_as_scikit_learn_does():
    from visgrasp_lite.fusion.designs import Voter

    rng = np.random.default_rng(0)
    X = rng.normal(size=(60, 8)) * [1, 10, 100, 1, 1, 1, 1, 1]
    y = (X[:, 0] > 0).astype(int) + (X[:, 1] > 5)
    v = Voter(8, 0).fit(X, y)
    np.testing.assert_allclose(v.predict_proba(X), v.sklearn.predict_proba(X), atol=1e-10)
    w = Voter.from_state(v.state())
    np.testing.assert_allclose(w.predict_proba(X), v.predict_proba(X))
    two = Voter(4, 0).fit(X, (X[:, 0] > 0).astype(int) * 2)  # only grips 0 and 2 in training
    p = two.predict_proba(X)
    assert p.shape == (60, 3) and np.all(p[:, 1] == 0)
    np.testing.assert_allclose(p[:, [0, 2]], two.sklearn.predict_proba(X), atol=1e-10)


def test_every_design_fits_and_predicts_a_few_images(fold_inputs):
    from visgrasp_lite.fusion.designs import BASELINE, DESIGNS, make_design

    cfg, prep, fold, det, xtr, xte = fold_inputs
    ytr = prep.labels[fold.train]
    assert xtr.maps.shape[1:] == (cfg.fusion.hypotheses, cfg.fusion.input_size, cfg.fusion.input_size)
    for name in DESIGNS + (BASELINE,):
        m = make_design(name, cfg.fusion, cfg.fcrn, cfg.cnn, 0).fit(xtr, ytr)
        p = m.predict_proba(xte)
        assert p.shape == (len(xte), 3) and np.allclose(p.sum(1), 1), name
        assert np.array_equal(m.predict(xte), p.argmax(1)), name
    with pytest.raises(ValueError, match="unknown design"):
        make_design("A7", cfg.fusion, cfg.fcrn, cfg.cnn)


@pytest.mark.parametrize("name", ["A3", "A5", "A6", "A2"])
def test_saved_design_predicts_the_same_and_runs_no_code(fold_inputs, tmp_path, name):
    from visgrasp_lite.fusion.designs import load_design, make_design, save_design

    cfg, prep, fold, det, xtr, xte = fold_inputs
    m = make_design(name, cfg.fusion, cfg.fcrn, cfg.cnn, 0).fit(xtr, prep.labels[fold.train])
    path = save_design(tmp_path / "grip.pt", name, m, det, cfg.fusion, cfg.cnn)
    name2, m2, det2, _ = load_design(path)
    assert name2 == name
    np.testing.assert_allclose(m2.predict_proba(xte), m.predict_proba(xte), atol=1e-6)
    torch.testing.assert_close(det2.predict_tasks(prep.images[:2])["depth"], det.predict_tasks(prep.images[:2])["depth"])


def test_a_pickled_payload_is_refused_and_does_not_run(tmp_path):
    from visgrasp_lite.fusion.designs import load_design

    flag = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            import os
            return (os.system, (f"touch {flag}",))

    bad = tmp_path / "bad.pt"
    torch.save({"format": "visgrasp-lite grip model 1", "x": Payload()}, bad)
    with pytest.raises(ValueError, match="bad.pt"):
        load_design(bad)
    assert not flag.exists()


def test_experiments_train_on_all_and_predict_grip_cli(tmp_path, capsys):
    import cv2

    from visgrasp_lite import registry
    from visgrasp_lite.cli import main
    from visgrasp_lite.config import get_config
    from visgrasp_lite.registry import ParamError

    cfg = get_config("smoke")
    mt, _ = registry.run("multitask", config=cfg, progress=False, out=tmp_path, folds=1, split="boc")
    c = mt.metrics["boc"]
    assert {"single", "multi", "train_time_ratio"} <= set(c) and np.isfinite(c["multi"]["depth_rmse_cm"])
    fu, _ = registry.run("fusion", config=cfg, progress=False, out=tmp_path, folds=1, split="boc",
                         designs=["A1-1", "A4"])
    assert set(fu.metrics["boc"]) >= {"A1-1", "A4", "majority"}
    conf = np.array(fu.metrics["boc"]["A4"]["confusion"])
    assert fu.metrics["boc"]["A4"]["accuracy"] == pytest.approx(100 * np.trace(conf) / conf.sum())
    with pytest.raises(ParamError, match="save_model_to"):
        registry.run("fusion", config=cfg, progress=False, out=tmp_path, train_on="all")
    model = tmp_path / "grip.pt"
    rec, _ = registry.run("fusion", config=cfg, progress=False, out=tmp_path, train_on="all", designs=["A5"],
                          save_model_to=str(model))
    assert model.is_file() and rec.metrics["design"] == "A5"
    from visgrasp_lite.fusion.designs import load_design

    w = cfg.fusion.grasp_fg_weight  # every chapter 5 FCRN is trained with the fusion section's grasp weight
    assert w != cfg.fcrn.fg_weight
    assert mt.metrics["protocol"]["fcrn"]["fg_weight"] == fu.metrics["protocol"]["fcrn"]["fg_weight"] == w
    assert load_design(model)[2].cfg.fg_weight == w
    folder = tmp_path / "imgs"
    folder.mkdir()
    rng = np.random.default_rng(1)
    for k in range(2):
        cv2.imwrite(str(folder / f"pcd020{k}r.png"), rng.integers(0, 255, (120, 160, 3), dtype=np.uint8))
    (folder / "broken.png").write_bytes(b"\x89PNG not really")
    out = tmp_path / "preds"
    assert main(["predict-grip", str(folder), "--model", str(model), "--out", str(out), "--draw"]) == 1
    assert "broken.png" in capsys.readouterr().err
    doc = json.loads((out / "pcd0200r.json").read_text())
    assert doc["grip"] in ("pinch", "power", "tripod") and sum(doc["probabilities"].values()) == pytest.approx(1)
    assert doc["design"] == "A5" and (doc["grasp"] is None or np.array(doc["grasp"]).shape == (4, 2))
    assert (out / "pcd0200r_grip.png").is_file()
    assert main(["predict-grip", str(folder), "--model", str(tmp_path / "nope.pt"), "--out", str(out)]) == 2
    assert "nope.pt" in capsys.readouterr().err


def _records(a11=75.0, a5=80.0, a6=83.0, a3=70.0, a2=72.0, single=90.0, multi=88.0, ratio=2.0):
    from visgrasp_lite.results import ResultRecord

    def cell(acc):
        return {"accuracy": acc, "accuracy_std": 1.0, "accuracy_folds": [acc, acc], "per_grip": {}, "confusion": [],
                "seconds_per_image": 0.01, "train_seconds": 1.0}

    names = ["A1-1", "A2", "A3", "A5", "A6"]
    kind = {n: cell(v) for n, v in zip(names, (a11, a2, a3, a5, a6))} | {"majority": {"accuracy": 60.0}}
    fu = ResultRecord(experiment="fusion", profile="smoke", dataset="synthetic-scenes",
                      metrics={"woc": kind, "boc": kind, "protocol": {"designs": names}})
    net = lambda acc: {"accuracy_top": acc, "accuracy_top_std": 1.0}  # noqa: E731
    mtk = {"single": net(single), "multi": net(multi), "train_time_ratio": ratio}
    mt = ResultRecord(experiment="multitask", profile="smoke", dataset="synthetic-scenes",
                      metrics={"woc": mtk, "boc": mtk})
    return fu, mt


def test_fusion_verdicts_come_out_the_other_way_when_the_numbers_do():
    from visgrasp_lite.fusion.report import disagreements, fusion_verdicts

    fu, mt = _records()
    v = [x.holds for x in fusion_verdicts(fu, mt)]
    assert all(v) and len(v) == 14
    fu2, mt2 = _records(a5=70.0, a6=76.0, a3=80.0, a2=90.0, single=90.0, multi=95.0, ratio=1.0)
    assert not any(x.holds for x in fusion_verdicts(fu2, mt2))
    split = disagreements({"a": fusion_verdicts(fu, mt), "b": fusion_verdicts(fu2, mt2)})
    assert len(split) == 14 and "agrees on a, disagrees on b" in split[0]
    # the cost's claim quotes Table 5.1's own drop on each fold kind (WOC 91.1 - 87.2, BOC 90.6 - 88.6)
    cost = {x.claim.split(":")[0]: x.claim for x in fusion_verdicts(fu, mt) if "the cost is small" in x.claim}
    assert "Table 5.1: 3.9 points" in cost["WOC (image-wise)"] and "Table 5.1: 2.0 points" in cost["BOC (object-wise)"]


def test_pretrained_weights_read_once_equal_the_packages_own_loader():
    import contextlib
    import io

    from efficientnet_lite_pytorch import EfficientNet

    from visgrasp_lite.models.pretrained import efficientnet_lite0, weights_path

    with contextlib.redirect_stdout(io.StringIO()):
        ref = EfficientNet.from_pretrained("efficientnet-lite0", weights_path=weights_path()).eval()
    x = torch.randn(1, 3, 64, 64)
    torch.testing.assert_close(efficientnet_lite0(True).eval()(x), ref(x), rtol=0, atol=0)


def test_majority_sentence_names_the_designs_at_or_below_it():
    from visgrasp_lite.fusion.report import majority_sentence

    fu, _ = _records()
    assert "every design is above it" in majority_sentence("x", fu)
    low, _ = _records(a11=55.0)
    text = majority_sentence("x", low)
    assert "at or below it" in text and "A1-1 (WOC 55.0 %)" in text and "A5" not in text.split("below it:")[1]


def test_chapter_five_fcrn_is_chapter_fours_with_its_grasp_weight_and_the_difference_is_listed():
    """The multi-task and fusion experiments train chapter 4's FCRN recipe with the grasp term's
    foreground weight and epochs of the fusion section: weighted in the CPU profiles, plain L2
    (the thesis) in full; fast's 12 epochs, full's 60 (the thesis's 5.3.4); the differences
    table lists both settings."""
    from dataclasses import replace

    from visgrasp_lite.config import differences, get_config
    from visgrasp_lite.fusion.multitask import chapter_fcrn

    for profile in ("smoke", "fast", "full"):
        cfg = get_config(profile)
        fc = chapter_fcrn(cfg)
        assert fc.fg_weight == cfg.fusion.grasp_fg_weight
        assert fc.epochs == (cfg.fusion.fcrn_epochs or cfg.fcrn.epochs)
        assert replace(fc, fg_weight=cfg.fcrn.fg_weight, epochs=cfg.fcrn.epochs) == cfg.fcrn
    smoke = get_config("smoke")
    assert chapter_fcrn(smoke).epochs == smoke.fcrn.epochs == smoke.fusion.fcrn_epochs  # set, so the table shows it
    unset = replace(smoke, fcrn=replace(smoke.fcrn, epochs=3), fusion=replace(smoke.fusion, fcrn_epochs=0))
    assert chapter_fcrn(unset).epochs == 3  # 0: the fcrn section's
    assert (chapter_fcrn(get_config("fast")).epochs, chapter_fcrn(get_config("full")).epochs) == (12, 60)
    assert get_config("fast").fusion.grasp_fg_weight > 0 and get_config("full").fusion.grasp_fg_weight == 0
    assert get_config("fast").fcrn.fg_weight == 0  # chapter 4's CPU recipe is plain L2
    table = differences(("fusion", "fcrn"))
    assert table.loc["fusion.grasp_fg_weight", "fast"] == 20.0 and table.loc["fusion.grasp_fg_weight", "thesis"] == 0
    assert table.loc["fusion.fcrn_epochs", "fast"] == 12 and table.loc["fusion.fcrn_epochs", "thesis"] == 60
    assert table.loc["fusion.fcrn_epochs", "smoke"] == 1
    assert "fcrn.fg_weight" not in table.index  # every profile trains chapter 4's FCRN on the plain L2


def test_eq_5_1_blends_w_of_the_maps_with_1_minus_w_of_the_image():
    from visgrasp_lite.fusion.designs import blend
    from visgrasp_lite.models.pretrained import normalize

    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (2, 8, 8, 3), dtype=np.uint8)
    maps3 = rng.random((2, 3, 8, 8))
    want = normalize(0.3 * 255.0 * maps3.transpose(0, 2, 3, 1) + 0.7 * rgb).numpy()
    assert np.allclose(blend(rgb, maps3, 0.3), want, atol=1e-5)
    assert np.allclose(blend(rgb, maps3, 0.0), normalize(rgb).numpy(), atol=1e-6)


def test_a6_s_map_network_sees_the_three_best_ranked_maps_in_rank_order():
    from visgrasp_lite.config import get_config
    from visgrasp_lite.fusion.designs import FusionInputs, MapsTop3, as_image_channels

    rng = np.random.default_rng(1)
    maps = rng.random((2, 5, 6, 6)).astype(np.float32)
    order = np.array([[4, 0, 2, 1, 3], [1, 3, 0, 4, 2]])
    x = FusionInputs(np.zeros((2, 6, 6, 3), np.uint8), maps, np.zeros((2, 6, 6)), np.zeros((2, 5)), order,
                     np.array(["a", "b"]))
    got = MapsTop3(get_config("smoke").fusion, pretrained=False).channels(x)
    assert np.array_equal(got[0], as_image_channels(maps[0, [4, 0, 2]]))
    assert np.array_equal(got[1], as_image_channels(maps[1, [1, 3, 0]]))


def test_out_of_fold_scores_come_from_networks_that_never_saw_the_image():
    """A5 / A6's voter learns from scores of training images that their network did not train
    on; with object ids, an object's images are held out together (BOC)."""
    from visgrasp_lite.fusion.designs import FusionInputs, out_of_fold

    n = 24
    x = FusionInputs(np.zeros((n, 4, 4, 3), np.uint8), np.zeros((n, 2, 4, 4)), np.zeros((n, 4, 4)), np.zeros((n, 2)),
                     np.zeros((n, 2), int), np.array([f"im{k}" for k in range(n)]))
    y = np.arange(n) % 3
    objects = np.arange(n) // 4  # six objects of four images
    seen: list[set] = []

    class Recorder:
        def fit(self, xs, ys):
            self.trained = set(xs.ids)
            seen.append(self.trained)
            return self

        def logits(self, xs):
            return np.array([[float(i in self.trained), 1.0, 0.0] for i in xs.ids])  # 1: it trained on the image

    for groups in (None, objects):
        seen.clear()
        out = out_of_fold(Recorder, x, y, folds=3, seed=0, groups=groups)
        assert len(seen) == 3 and (out[:, 0] == 0).all() and (out[:, 1] == 1).all()
        if groups is not None:  # each object's four images all on one side of every inner fold
            for trained in seen:
                assert all(len({i in trained for i in x.ids[objects == o]}) == 1 for o in set(objects))
