"""Domain randomisation for the real-time network, the five-grip labelling, and the real-time
experiments' new tables (issue: the real-time test close to the thesis's 84 %)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from visgrasp_lite.data.labels import (GRIPS5, grip5_from_dimensions, grip_from_dimensions, grip_rule, grips_scheme,
                                      with_grips)
from visgrasp_lite.grip.preprocess import preprocess_for
from visgrasp_lite.realtime.augment import (AUGMENTATIONS, DomainRandomiser, box_overlap, mask_box,
                                            parse_augmentations, snapshot_input, training_inputs)
from visgrasp_lite.realtime.snapshot import SnapshotPipeline


def test_parse_augmentations():
    assert parse_augmentations("all") == AUGMENTATIONS
    assert parse_augmentations("none") == () == parse_augmentations("")
    assert parse_augmentations("all-clutter") == tuple(a for a in AUGMENTATIONS if a != "clutter")
    assert parse_augmentations("noise,blur") == ("blur", "noise")  # canonical order
    with pytest.raises(ValueError, match="shadows"):
        parse_augmentations("blur,shadows")
    with pytest.raises(ValueError):
        DomainRandomiser((60, 80), 1.0, augmentations=("fog",))


def _object(size=48):
    img = np.zeros((size, size, 3), np.uint8)
    mask = np.zeros((size, size), bool)
    mask[20:40, 18:30] = True
    img[mask] = (220, 60, 40)
    return img, mask


def test_randomised_frames_are_deterministic_and_streams_independent():
    img, mask = _object()
    clutter = [_object()] * 3
    full = DomainRandomiser((90, 120), 1.3)
    a, ma = full.frame(img, mask, (0, 1, 2), clutter)
    b, mb = full.frame(img, mask, (0, 1, 2), clutter)
    assert (a == b).all() and (ma == mb).all() and a.shape == (90, 120, 3) and a.dtype == np.uint8
    c, _ = full.frame(img, mask, (0, 1, 3), clutter)
    assert (a != c).any()  # another key, another frame
    # leaving one augmentation out does not change the others' draws: the object lands in the same place
    _, m_no_clutter = DomainRandomiser((90, 120), 1.3, augmentations=parse_augmentations("all-clutter")).frame(
        img, mask, (0, 1, 2), clutter)
    assert (m_no_clutter == ma).all()
    _, m_no_background = DomainRandomiser((90, 120), 1.3, augmentations=parse_augmentations("all-background")).frame(
        img, mask, (0, 1, 2), clutter)
    assert (m_no_background == ma).all()  # the background is drawn first: its stream is its own too
    # no jitter: the object at the nominal zoom, centred
    _, m_fixed = DomainRandomiser((90, 120), 1.3, augmentations=("background",)).frame(img, mask, (0, 1, 2))
    assert m_fixed.sum() == pytest.approx(mask.sum() * 1.3 ** 2, rel=0.25)
    # nothing: the object on black, exactly as pasted
    plain, pm = DomainRandomiser((90, 120), 1.0, augmentations=()).frame(img, mask, (5,))
    assert (plain[~pm] == 0).all() and (plain[pm] == (220, 60, 40)).all()


@given(st.tuples(st.integers(0, 50), st.integers(0, 50), st.integers(1, 40), st.integers(1, 40)),
       st.tuples(st.integers(0, 50), st.integers(0, 50), st.integers(1, 40), st.integers(1, 40)))
@settings(max_examples=60, deadline=None)
def test_box_overlap_matches_mask_counting(a, b):
    canvas = (100, 100)
    ma, mb = np.zeros(canvas, bool), np.zeros(canvas, bool)
    ma[a[1]:a[1] + a[3], a[0]:a[0] + a[2]] = True
    mb[b[1]:b[1] + b[3], b[0]:b[0] + b[2]] = True
    assert mask_box(ma) == a
    assert box_overlap(a, b) == pytest.approx((ma & mb).sum() / (ma | mb).sum())
    assert box_overlap(a, b) == pytest.approx(box_overlap(b, a))


def test_snapshot_input_falls_back_to_the_true_mask():
    pipe, prep = SnapshotPipeline(out_size=48), preprocess_for("synthetic-turntable")
    frame = np.full((90, 120, 3), 90, np.uint8)
    mask = np.zeros((90, 120), bool)
    mask[40:60, 50:70] = True
    frame[mask] = 250
    x, by_pipeline = snapshot_input(frame, mask, pipe, prep)
    assert by_pipeline and x.shape == (1, 36, 48)
    # the pipeline keeps a brighter thing at the centre, not the object: the object is cut out by its mask
    other = np.zeros((90, 120), bool)
    other[8:20, 10:30] = True
    flat = frame.copy()
    flat[other] = 95
    x2, by2 = snapshot_input(flat, other, pipe, prep)
    assert not by2 and np.isfinite(x2).all()


def test_training_inputs_are_cached_and_follow_the_view_step(tiny_turntable, tmp_path, monkeypatch):
    monkeypatch.setenv("VISGRASP_CACHE", str(tmp_path))
    pipe, prep = SnapshotPipeline(out_size=48), preprocess_for("synthetic-turntable")
    rand = DomainRandomiser((72, 96), 1.0)
    a = training_inputs(tiny_turntable, rand, pipe, prep, copies=2, seed=0, progress=False, n_jobs=1)
    n = len(tiny_turntable)
    assert a.X.shape == (2 * n - a.meta["dropped"], 1, 36, 48) and a.X.dtype == np.float16
    assert a.meta["dropped"] < n / 4 and (np.bincount(a.source, minlength=n) <= 2).all() and "cache" in a.meta
    b = training_inputs(tiny_turntable, rand, pipe, prep, copies=2, seed=0, progress=False, n_jobs=1)
    assert (a.X == b.X).all() and (a.by_pipeline == b.by_pipeline).all() and b.meta["dropped"] == a.meta["dropped"]
    half = training_inputs(tiny_turntable, rand, pipe, prep, copies=1, seed=0, progress=False, n_jobs=1, view_step=2)
    assert set(half.source) <= set(range(0, n, 2)) and len(set(half.source)) >= n // 2 - half.meta["dropped"]
    other = training_inputs(tiny_turntable, rand, pipe, prep, copies=2, seed=1, progress=False, n_jobs=1)
    assert other.X.shape != a.X.shape or (other.X != a.X).any()
    rows = a.of(np.array([0, 3]))
    assert set(a.source[rows]) == {0, 3}


@pytest.mark.parametrize("dims, four, five", [
    ((5.4, 8.6, 0.08), "pinch", "lateral"),  # a card
    ((2.3, 2.3, 0.2), "pinch", "pinch"),  # a small coin: not 3 cm across
    ((0.9, 0.9, 14.0), "pinch", "pinch"),  # a pen: thin in two sides
    ((6.0, 6.0, 12.0), "palmar_wrist_neutral", "palmar_wrist_neutral"),
    ((9.0, 9.0, 0.6), "pinch", "lateral"),  # a flat lid
])
def test_five_grip_rule(dims, four, five):
    assert grip_from_dimensions(*dims) == four
    assert grip5_from_dimensions(*dims) == five


@given(st.floats(0.05, 30), st.floats(0.05, 30), st.floats(0.05, 30))
def test_five_grips_only_move_objects_to_lateral(w, d, h):
    g4, g5 = grip_from_dimensions(w, d, h), grip5_from_dimensions(w, d, h)
    assert g5 == g4 or g5 == "lateral"


def test_grip_rule_is_the_rule_of_each_scheme():
    card = (5.4, 8.6, 0.08)
    assert grip_rule(4)(*card) == "pinch" and grip_rule(5)(*card) == "lateral"
    with pytest.raises(ValueError, match="4"):
        grip_rule(3)


def test_with_grips_relabels_from_the_object_table(tiny_turntable):
    ds5 = with_grips(tiny_turntable, 5)
    assert ds5.classes == GRIPS5 and len(ds5.labels) == len(tiny_turntable)
    fam = dict(zip(ds5.object_ids, ds5.families))
    for o, lab in zip(ds5.object_ids, ds5.labels):
        if fam[o] == "card":
            assert GRIPS5[lab] == "lateral"
        if fam[o] == "pen":
            assert GRIPS5[lab] != "lateral"
    assert with_grips(tiny_turntable, 4) is tiny_turntable
    import dataclasses

    bare = dataclasses.replace(tiny_turntable, meta={})
    with pytest.raises(ValueError, match="dimensions"):
        with_grips(bare, 5)
    with pytest.raises(ValueError, match="4"):
        grips_scheme(3)


def test_realtime_record_has_the_new_tables(smoke):
    rec, out = smoke["realtime"]
    m = rec.metrics
    seg = m["segmentation"]
    assert set(seg) == {"before", "after", "mask_iou"} and set(seg["after"]) == set(m["classes"]) | {"all"}
    # the system's pipeline refines its masks by GrabCut and reads them from depth (realtime.refine_iters,
    # realtime.depth_segment_m > 0): the edges', the edges + GrabCut's and its own
    assert set(seg["mask_iou"]) == {"edges", "grabcut", "refined"}
    for iou in seg["mask_iou"].values():
        assert set(iou) == set(m["classes"]) | {"all"} and all(np.isnan(v) or 0 <= v <= 1 for v in iou.values())
    for key in ("unrefined", "without_depth", "without_depth_mask"):
        assert 0 <= m[key]["accuracy"] <= 100 and set(m[key]["per_grip"]) == set(m["classes"])
    from visgrasp_lite.realtime import report

    table = report.refinement_frame(rec)
    assert list(table.columns) == [f"{k}, {n}{u}" for k, u in (("mask IoU", ""), ("accuracy", " (%)"))
                                   for n in ("edges", "edges + GrabCut", "depth + GrabCut")]
    assert table.loc["all", "accuracy, depth + GrabCut (%)"] == round(m["accuracy"], 2)
    assert table.loc["all", "accuracy, edges (%)"] == round(m["unrefined"]["accuracy"], 2)
    assert table.loc["all", "mask IoU, edges + GrabCut"] == round(seg["mask_iou"]["grabcut"]["all"], 2)
    sentence = report.refinement_sentence(rec)
    assert f"{m['unrefined']['accuracy']:.1f} % (edges;" in sentence
    assert f"{m['without_depth_mask']['accuracy']:.1f} % (edges + GrabCut;" in sentence
    # the system sizes its snapshots by the depth channel's distance (realtime.depth_rescale)
    assert out.artifacts["setup"].pipeline.reference_depth == pytest.approx(m["training"]["reference_depth_m"])
    assert out.artifacts["setup"].pipeline.depth_margin == rec.config["realtime"]["depth_segment_m"] > 0
    assert 0.5 < m["training"]["reference_depth_m"] < 2.5  # metres: the turntable camera's distance
    dist = m["distance"]
    # most frames' distance within a few per cent (the tail: frames whose kept blob is another object)
    assert dist["frames"] > 0.8 * m["frames"] and 0 <= dist["median_error_pct"] < 8
    assert dist["median_error_pct"] <= dist["p90_error_pct"]
    sized = report.depth_frame(rec)
    assert list(sized.columns) == ["no depth (%)", "sized by distance (%)", "sized, mask from depth (%)"]
    assert sized.loc["all", "sized, mask from depth (%)"] == round(m["accuracy"], 1)
    assert sized.loc["all", "sized by distance (%)"] == round(m["without_depth_mask"]["accuracy"], 1)
    assert sized.loc["all", "no depth (%)"] == round(m["without_depth"]["accuracy"], 1)
    sentence = report.depth_sentence(rec)
    for key in ("without_depth", "without_depth_mask"):
        assert f"{m[key]['accuracy']:.1f} %" in sentence
    assert f"{m['accuracy']:.1f} % with the mask read from the depth" in sentence
    assert m["training"]["augmentations"] and m["training"]["copies"] >= 1
    assert m["training"]["randomised_frames"] == m["training"]["copies"] * m["training"]["clean_images"]
    sd = m["seeds"]
    assert len(sd["runs"]) == len(sd["train_seeds"]) and sd["runs"][0]["accuracy"] == m["accuracy"]
    assert sd["accuracy_min"] <= sd["accuracy_mean"] <= sd["accuracy_max"]
    assert 0 <= m["ceilings"]["true_mask"] <= 100 and 0 <= m["ceilings"]["true_mask_novel"] <= 100
    assert 0 <= m["chance"] <= 100 and set(m["before"]["per_grip"]) == set(m["classes"])
    assert m["training"]["clutter_images"] > 0


def test_ablation_and_five_grip_realtime_run(tmp_path):
    from visgrasp_lite import registry
    from visgrasp_lite.config import get_config
    from visgrasp_lite.realtime import report

    cfg = get_config("smoke", seed=1)
    rec, _ = registry.run("realtime-ablation", config=cfg, progress=False, out=tmp_path,
                          params={"variants": ("none", "all-noise")})
    assert set(rec.metrics["variants"]) == {"none", "all-noise"}
    assert rec.metrics["variants"]["all-noise"]["augmentations"] == list(parse_augmentations("all-noise"))
    assert "all but noise" in report.ablation_table(rec).index
    rec5, out5 = registry.run("realtime", config=cfg, progress=False, out=tmp_path, params={"grips": 5})
    assert rec5.metrics["classes"] == list(GRIPS5) and out5.artifacts["setup"].model.n_classes == 5
    assert set(rec5.metrics["per_grip"]) == set(GRIPS5)
    # the weighted loss, and the same seeds' networks trained unweighted beside it, unless asked not to
    assert rec5.metrics["training"]["class_weights"]
    assert rec5.metrics["unweighted"]["train_seeds"] == rec5.metrics["seeds"]["train_seeds"]
    assert set(rec5.metrics["unweighted"]["per_grip_min"]) == set(GRIPS5)
    alone, _ = registry.run("realtime", config=cfg, progress=False, out=tmp_path,
                            params={"grips": 5, "seeds": 1, "unweighted": False})
    assert "unweighted" not in alone.metrics and alone.metrics["seeds"]["runs"][0] == rec5.metrics["seeds"]["runs"][0]


def test_config_lists_every_augmentation_in_order():
    from visgrasp_lite.config import get_config

    for profile in ("smoke", "fast", "full"):
        assert get_config(profile).realtime.augmentations == AUGMENTATIONS


def test_clutter_never_comes_from_a_test_object_and_lost_objects_are_dropped(tiny_turntable, tmp_path, monkeypatch):
    import dataclasses

    from visgrasp_lite.realtime.system import clutter_pool


    half = np.arange(len(tiny_turntable) // 2)
    webcam_like = dataclasses.replace(tiny_turntable, images=tiny_turntable.images[half], labels=tiny_turntable.labels[half],
                                      object_ids=tiny_turntable.object_ids[half], view_angles=tiny_turntable.view_angles[half],
                                      image_ids=tiny_turntable.image_ids[half], families=tiny_turntable.families[half],
                                      depth=None, masks=tiny_turntable.masks[half])
    pool = clutter_pool(tiny_turntable, webcam_like)
    assert len(pool) and not np.isin(tiny_turntable.object_ids[pool], webcam_like.object_ids).any()
    monkeypatch.setenv("VISGRASP_CACHE", str(tmp_path))
    far = DomainRandomiser((72, 96), 1.0, augmentations=("jitter",), shift_fraction=5.0)  # aim far off: objects leave
    out = training_inputs(tiny_turntable, far, SnapshotPipeline(out_size=48), preprocess_for("synthetic-turntable"),
                          copies=2, seed=0, progress=False, n_jobs=1, clutter=pool)
    assert out.meta["dropped"] > 0 and len(out.X) == 2 * len(tiny_turntable) - out.meta["dropped"]
    assert len(out.source) == len(out.X) == len(out.by_pipeline)


def test_a_trained_network_is_reused_from_the_cache(tmp_path, monkeypatch):
    from visgrasp_lite.config import get_config
    from visgrasp_lite.realtime.system import train_network

    monkeypatch.setenv("VISGRASP_CACHE", str(tmp_path))
    cfg = get_config("smoke")
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(40, 1, 36, 48)).astype(np.float32), rng.integers(0, 4, 40)
    a, reused_a = train_network(cfg, X, y, 4, train_seed=0, epochs=1, progress=False)
    b, reused_b = train_network(cfg, X, y, 4, train_seed=0, epochs=1, progress=False)
    assert not reused_a and reused_b
    for pa, pb in zip(a.state_dict().values(), b.state_dict().values()):
        assert (pa == pb).all()
    c, reused_c = train_network(cfg, X, y, 4, train_seed=1, epochs=1, progress=False)
    assert not reused_c


def test_the_grip_weighted_loss_is_its_own_network_and_weights_by_inverse_frequency(tmp_path, monkeypatch):
    """``realtime.class_weights`` trains another network (not read back from the unweighted one's
    cache) whose loss weights each grip by the inverse of its frequency (fit_classifier's)."""
    import torch

    from visgrasp_lite import training
    from visgrasp_lite.config import get_config
    from visgrasp_lite.realtime.system import train_network, with_class_weights

    monkeypatch.setenv("VISGRASP_CACHE", str(tmp_path))
    cfg = get_config("smoke")
    assert cfg.realtime.class_weights and not with_class_weights(cfg, False).realtime.class_weights
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(40, 1, 36, 48)).astype(np.float32), np.repeat([0, 1, 2, 3], [4, 6, 10, 20])
    seen = []
    real_loss = torch.nn.CrossEntropyLoss

    def spy(*a, **k):
        seen.append(k.get("weight"))
        return real_loss(*a, **k)

    monkeypatch.setattr(training.nn, "CrossEntropyLoss", spy)
    w, reused_w = train_network(cfg, X, y, 4, train_seed=0, epochs=1, progress=False)
    u, reused_u = train_network(with_class_weights(cfg, False), X, y, 4, train_seed=0, epochs=1, progress=False)
    assert not reused_w and not reused_u  # two networks, two cache entries
    assert seen[1] is None and torch.allclose(seen[0], torch.tensor([40 / 16, 40 / 24, 40 / 40, 40 / 80]))
    assert any((a != b).any() for a, b in zip(w.state_dict().values(), u.state_dict().values()))


def test_snapshot_memo_shares_snapshots_and_gives_what_each_network_gets_alone(monkeypatch):
    """The networks of one experiment share the test frames' snapshots (SnapshotMemo): each gets
    what it gets alone, the pipeline runs once per frame, and another webcam set is refused."""
    import dataclasses

    from visgrasp_lite.config import get_config
    from visgrasp_lite.realtime.experiments import SnapshotMemo, evaluate
    from visgrasp_lite.realtime.snapshot import SnapshotPipeline
    from visgrasp_lite.realtime.system import prepare_realtime

    cfg = get_config("smoke", seed=1)
    a = prepare_realtime(cfg, False, copies=0)
    b = prepare_realtime(cfg, False, copies=0, train_seed=5)
    alone = [evaluate(s)[0] for s in (a, b)]
    calls = []
    real = SnapshotPipeline.__call__
    monkeypatch.setattr(SnapshotPipeline, "__call__", lambda self, *x: calls.append(1) or real(self, *x))
    memo = SnapshotMemo()
    shared = [evaluate(s, memo)[0] for s in (a, b)]
    frames = sum(len(v) for v in a.frames.values())
    assert len(calls) == frames  # the second network's evaluation ran no pipeline
    for x, y in zip(alone, shared):
        for k in ("accuracy", "accuracy_seen", "accuracy_novel", "per_grip", "per_object", "no_object_found"):
            assert x[k] == y[k]
        assert shared[0]["latency_ms"]["preprocess"] == shared[1]["latency_ms"]["preprocess"] > 0
    other = dataclasses.replace(a, webcam=dataclasses.replace(a.webcam, images=a.webcam.images[..., ::-1].copy()))
    with pytest.raises(ValueError, match="another webcam set"):
        evaluate(other, memo)
