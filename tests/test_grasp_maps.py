import json
import os

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from visgrasp_lite.grasp.beliefmap import BeliefMapCodec
from visgrasp_lite.grasp.crop import Crop, augment, crop, object_centre
from visgrasp_lite.grasp.geometry import GraspRectangle, cornell_match
from visgrasp_lite.grasp.loss import meta_loss
from visgrasp_lite.grasp.ranking import fit_gmm, rank_hypotheses
from visgrasp_lite.models.fcrn import FCRN

from .conftest import assert_refuses_foreign_files, needs_cornell

CODEC = BeliefMapCodec((128, 128))


@given(st.floats(30, 98), st.floats(30, 98), st.floats(-90, 90), st.floats(7, 35), st.floats(3, 15))
@settings(max_examples=120, deadline=None)
def test_round_trip_passes_the_cornell_metric(x, y, theta, w, h):
    r = GraspRectangle.from_params(x, y, theta, w, h)
    d = CODEC.decode(CODEC.encode(r))
    assert d is not None and cornell_match(d, [r])


def test_deformed_or_empty_maps_give_no_rectangle():
    assert CODEC.decode(np.zeros((128, 128))) is None
    ys, xs = np.mgrid[0:128, 0:128]
    one_blob = np.exp(-((xs - 64) ** 2 + (ys - 64) ** 2) / (2 * 3.0 ** 2))
    assert CODEC.decode(one_blob) is None  # one plate only
    r = GraspRectangle.from_params(64, 64, 0, 40, 10)
    m = CODEC.encode(r)
    m[:, 64:] *= 0.05  # one plate nearly gone
    assert CODEC.decode(m) is None and CODEC.read(m) == (None, False)


def test_a_map_with_a_faint_second_plate_decodes_but_is_not_clear():
    r = GraspRectangle.from_params(64, 64, 30, 40, 10)
    clean = CODEC.encode(r)
    got, clear = CODEC.read(clean)
    assert clear and cornell_match(got, [r])
    faint = clean.copy()
    faint[:, 64:] *= 0.2  # the network sure of one plate, unsure of the other
    got, clear = CODEC.read(faint)
    assert got is not None and not clear and cornell_match(got, [r])
    assert CODEC.decode(faint) is not None
    order, _ = rank_hypotheses(np.stack([faint, clean]), decodable=[True, True], clear=[False, True])
    assert order.tolist() == [1, 0]  # the clear map first, whatever the likelihoods
    order, _ = rank_hypotheses(np.stack([faint, clean]), clear=[False, True])
    assert order.tolist() == [1, 0]  # clear alone groups the maps too
    assert CODEC.decode_crop(faint) is not None and CODEC.decode_crop(clean * 0) is None
    order, _ = rank_hypotheses(np.stack([clean, faint, clean * 0]), decodable=[False, True, False],
                               clear=[False, False, False])
    assert order[0] == 1  # a map that decodes before those that do not


def test_meta_loss_is_l2_for_one_hypothesis_and_feeds_every_hypothesis():
    torch.manual_seed(0)
    target = torch.rand(3, 8, 8)
    pred1 = torch.rand(3, 1, 8, 8, requires_grad=True)
    assert torch.isclose(meta_loss(pred1, target), ((pred1[:, 0] - target) ** 2).sum((1, 2)).mean())
    pred = torch.rand(3, 5, 8, 8, requires_grad=True)
    loss = meta_loss(pred, target)
    loss.backward()
    assert (pred.grad.flatten(2).abs().sum(-1) > 0).all()  # every hypothesis of every sample gets a gradient
    losses = ((pred - target[:, None]) ** 2).flatten(2).sum(-1)
    best = losses.min(1).values
    rest = (losses.sum(1) - best) / 4
    assert torch.isclose(loss, (0.95 * best + 0.05 * rest).mean())


def test_ranking_prefers_the_clean_map():
    import cv2

    clean = CODEC.encode(GraspRectangle.from_params(64, 64, 20, 40, 16))
    noisy = np.clip(0.7 * clean + np.random.default_rng(0).uniform(0, 0.45, clean.shape), 0, None)
    blurred = cv2.GaussianBlur(clean, (0, 0), 6)
    maps = np.stack([noisy, blurred / blurred.max(), clean])
    order, _ = rank_hypotheses(maps)
    assert order[0] == 2
    order, _ = rank_hypotheses(maps, decodable=[True, True, False])  # a map that decodes to nothing goes last
    assert order[-1] == 2 and sorted(order.tolist()) == [0, 1, 2]
    from visgrasp_lite.grasp.ranking import rank_by_consistency

    assert rank_by_consistency(maps, CODEC)[0] == 2


def test_hand_written_em_agrees_with_scikit_learn():
    from sklearn.mixture import GaussianMixture

    m = CODEC.encode(GraspRectangle.from_params(50, 70, -35, 36, 14))
    fit = fit_gmm(m)
    rng = np.random.default_rng(1)
    p = m.ravel() / m.sum()
    idx = rng.choice(p.size, 6000, p=p)
    pts = np.stack([idx % 128, idx // 128], 1) + rng.uniform(-0.5, 0.5, (6000, 2))
    sk = GaussianMixture(2, random_state=0).fit(pts)
    ours = np.array(sorted(fit.means.tolist()))
    theirs = np.array(sorted(sk.means_.tolist()))
    assert np.abs(ours - theirs).max() < 0.5


def _log_gauss(x: np.ndarray, mean: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """Log-density of a 2-D Gaussian at points ``x`` (n, 2), with the 2 x 2 inverse written out:
    the package's per-component code before the components were laid out side by side."""
    dx, dy = x[:, 0] - mean[0], x[:, 1] - mean[1]
    a, b, c = cov[0, 0], cov[0, 1], cov[1, 1]
    det = a * c - b * b
    quad = (c * dx * dx - 2 * b * dx * dy + a * dy * dy) / det
    return -0.5 * (quad + np.log(det) + 2 * np.log(2 * np.pi))


def _em_one_component_at_a_time(m: np.ndarray, k: int = 2, iters: int = 30, reg: float = 0.25, floor: float = 0.0):
    """fit_gmm as it was first written (a column per component, each from ``_log_gauss``): the
    reference the faster layout must reproduce to the bit, so that no ranking moves."""
    m = np.asarray(m, np.float64)
    ys, xs = np.nonzero(m > floor)
    w = m[ys, xs] - floor
    x = np.stack([xs, ys], 1).astype(np.float64)
    w = w / w.sum()
    first = x[np.argmax(w)]
    means = np.stack([first, x[np.argmax(w * ((x - first) ** 2).sum(1))]])[:k]
    covs, pis = np.tile(np.eye(2) * 4.0, (k, 1, 1)), np.full(k, 1 / k)
    for _ in range(iters):
        logp = np.stack([np.log(pis[j] + 1e-300) + _log_gauss(x, means[j], covs[j]) for j in range(k)], 1)
        resp = np.exp(logp - logp.max(1, keepdims=True))
        resp /= resp.sum(1, keepdims=True)
        r = resp * w[:, None]
        nk = r.sum(0) + 1e-12
        pis = nk / nk.sum()
        means = (r.T @ x) / nk[:, None]
        for j in range(k):
            d = x - means[j]
            covs[j] = (r[:, j, None] * d).T @ d / nk[j] + reg * np.eye(2)
    logp = np.stack([np.log(pis[j] + 1e-300) + _log_gauss(x, means[j], covs[j]) for j in range(k)], 1)
    mx = logp.max(1)
    return pis, means, covs, float((w * (mx + np.log(np.exp(logp - mx[:, None]).sum(1)))).sum())


def test_em_gives_the_one_component_at_a_time_fit_to_the_bit():
    """The EM's components side by side (rows) must give exactly the numbers of one column per
    component: maps clean and noisy, plate-like and spread, floors 0 and 10 % of the peak."""
    rng = np.random.default_rng(3)
    maps = [CODEC.encode(GraspRectangle.from_params(50, 70, -35, 36, 14))]
    for t in range(12):
        h = int(rng.integers(8, 48))
        noise = rng.random((h, h)) ** rng.uniform(1, 6)
        yy, xx = np.mgrid[:h, :h]
        blob = np.exp(-((xx - rng.uniform(0, h)) ** 2 + (yy - rng.uniform(0, h)) ** 2) / rng.uniform(2, 40))
        maps.append((noise if t % 2 else blob + 0.1 * noise).astype(np.float32))
    for m in maps:
        for floor in (0.0, 0.1 * float(m.max())):
            fit = fit_gmm(m, floor=floor)
            pis, means, covs, ll = _em_one_component_at_a_time(m, floor=floor)
            assert fit.log_likelihood == ll
            assert np.array_equal(fit.weights, pis) and np.array_equal(fit.means, means) and np.array_equal(fit.covs, covs)


def test_augmentation_keeps_rectangles_on_the_object(tiny_scenes):
    ds = tiny_scenes
    rng = np.random.default_rng(0)
    for i in range(len(ds)):
        c = object_centre(ds.depth[i], ds.images.shape[1:3])
        img, rects = crop(ds.images[i], ds.rectangles[i], c, 96)
        mask, _ = crop((ds.masks[i][..., None] * 255).repeat(3, 2).astype(np.uint8), np.zeros((0, 4, 2)), c, 96)
        stacked = np.concatenate([img, mask], axis=2)
        for _ in range(3):
            aug, r2 = augment(stacked, rects, rng, 20 * 96 / 350)
            obj = aug[..., 3] > 127
            for rr in r2:
                cx, cy = np.round(rr.mean(0)).astype(int)
                assert 0 <= cx < 96 and 0 <= cy < 96
                window = obj[max(0, cy - 3):cy + 4, max(0, cx - 3):cx + 4]
                assert window.any(), "an augmented grasp centre left the object"


def test_augmentation_drops_a_rectangle_whose_centre_leaves_the_crop():
    inside = GraspRectangle.from_params(48, 48, 0, 20, 8).points
    outside = GraspRectangle.from_params(-200, -200, 0, 20, 8).points
    img, r = augment(np.zeros((96, 96, 3), np.uint8), np.stack([inside, outside]).astype(np.float32),
                     np.random.default_rng(0), 4.0)
    assert r.shape == (1, 4, 2) and np.all(np.abs(r[0].mean(0) - 48) < 20)


def test_object_centre_uses_depth_not_rectangles(tiny_scenes):
    ds = tiny_scenes
    for i in range(len(ds)):
        cx, cy = object_centre(ds.depth[i], ds.images.shape[1:3])
        ys, xs = np.nonzero(ds.masks[i])
        assert abs(cx - xs.mean()) < 12 and abs(cy - ys.mean()) < 12
    assert object_centre(None, (100, 200)) == (100, 50)


def test_fcrn_shapes_and_save_load(tmp_path):
    from visgrasp_lite.config import differences, get_config
    from visgrasp_lite.grasp.detector import GraspDetector, build_fcrn

    for enc in ("lite0", "resnet18"):
        net = FCRN(3, enc, pretrained=False, skips=enc == "resnet18").eval()
        assert net(torch.zeros(1, 3, 64, 64)).shape == (1, 3, 32, 32)
    full = get_config("full").fcrn  # the thesis's sizes: 256-px crops, M up to 10, no skips, all layers trained
    assert (full.skips, full.freeze_encoder, full.fg_weight, full.augment, full.dropout) == (False, False, 0.0, True, 0.5)
    with torch.no_grad():
        assert build_fcrn(full, 10, pretrained=False).eval()(torch.zeros(1, 3, 256, 256)).shape == (1, 10, 128, 128)
    # and where even full differs from the thesis, the generated table says so
    diff = differences(("fcrn",))
    assert {"fcrn.optimizer", "fcrn.lr", "fcrn.encoder", "fcrn.decoder_width", "FCRN augmentation"} <= set(diff.index)
    assert diff.loc["fcrn.optimizer", "full"] == "adam" and diff.loc["fcrn.optimizer", "thesis"] == "sgd"
    cfg = get_config("smoke").fcrn
    det = GraspDetector(cfg, 2, build_fcrn(cfg, 2, pretrained=False).eval())
    path = det.save(tmp_path / "m.pt")
    back = GraspDetector.load(path)
    x = torch.rand(1, 3, 64, 64)
    with torch.no_grad():
        assert torch.allclose(det.model(x), back.model(x))
    assert back.cfg == cfg and back.hypotheses == 2
    ranked = back.predict(np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8))
    assert [g["rank"] for g in ranked] == [0, 1]
    assert_refuses_foreign_files(GraspDetector.load, tmp_path)
    with pytest.raises(FileNotFoundError):
        GraspDetector.load(tmp_path / "missing.pt")


class _FixedMaps(torch.nn.Module):
    """A stand-in network that predicts the same maps for every crop."""

    def __init__(self, maps: np.ndarray):
        super().__init__()
        self.maps = torch.from_numpy(np.asarray(maps, np.float32))

    def forward(self, x):
        return self.maps[None].expand(len(x), *self.maps.shape).clone()


def test_crop_and_its_inverse_are_exact():
    c = Crop((123.4, 87.6), 96, 320)
    pts = np.array([[0.0, 0.0], [319.0, 239.0], [123.4, 87.6], [10.5, 200.25]])
    assert np.allclose(c.to_image(pts @ c.matrix[:, :2].T.astype(np.float64) + c.matrix[:, 2]), pts, atol=1e-4)
    assert np.allclose(c.to_image(np.array([[48.0, 48.0]])), [[123.4, 87.6]], atol=1e-4)  # the crop's centre


def test_predict_maps_a_known_rectangle_back_to_image_pixels():
    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.detector import GraspDetector

    from dataclasses import replace

    cfg = replace(get_config("smoke").fcrn, input_size=192)  # maps fine enough to decode the plates' height well
    image = np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    truth = GraspRectangle.from_params(90, 55, 25, 30, 12)  # in image pixels, near the centre
    c = Crop((80.0, 60.0), cfg.input_size, image.shape[1])  # no depth: the crop is centred on the image
    in_crop = GraspRectangle(truth.points @ c.matrix[:, :2].T.astype(np.float64) + c.matrix[:, 2])
    det = GraspDetector(cfg, 1)
    det.model = _FixedMaps(det.codec.encode_crop(in_crop)[None])
    (g,) = det.predict(image)
    back = GraspRectangle.from_corners(g["corners"])
    assert np.abs(back.center - truth.center).max() < 0.5  # pixels
    assert abs(back.width - truth.width) < 1.0 and abs(back.angle - truth.angle) < 2
    assert back.iou(truth) > 0.85


def test_evaluation_counts_top_lower_upper_and_mean_from_known_maps(tiny_scenes):
    """Two hypotheses, one the exact map of a ground truth and one empty: the ranking must pick
    the right one (top 100 %), all-right is 0 %, any-right 100 %, one hypothesis on average 50 %."""
    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.detector import GraspDetector, prepare
    from visgrasp_lite.grasp.evaluation import CellResult, aggregate, evaluate

    cfg = get_config("smoke").fcrn
    prep = prepare(tiny_scenes, cfg.input_size)
    i = next(k for k in range(len(prep.images)) if len(prep.rects[k]))
    det = GraspDetector(cfg, 2)
    good = det.codec.encode_crop(GraspRectangle.from_corners(prep.rects[i][0]))
    det.model = _FixedMaps(np.stack([np.zeros_like(good), good]))
    cell = evaluate(det, prep, np.array([i]), timing_images=1)
    m = cell.metrics
    assert (m["accuracy_top"], m["accuracy_lower"], m["accuracy_upper"], m["accuracy_mean_hypothesis"]) == (100, 0, 100, 50)
    assert cell.per_image[0].order[0] == 1 and cell.per_image[0].ok == [False, True]
    assert m["ms_per_image"]["network"] > 0 and set(m["ms_per_image"]) >= {"network", "network_batched", "total"}
    untimed = evaluate(det, prep, np.array([i]), timing_images=0).metrics  # accuracies only: no image timed alone
    assert untimed["accuracy_top"] == 100 and untimed["ms_per_image"]["network"] is None
    assert untimed["ms_per_image"]["total"] is None and untimed["ms_per_image"]["network_batched"] is None
    timed = cell.metrics["ms_per_image"]
    agg = aggregate([cell, CellResult(untimed, [], None, np.array([i]), det)])  # folds scored both ways
    assert agg["ms_per_image"]["network"] == pytest.approx(timed["network"])  # the timed fold's, not None or NaN
    assert agg["ms_per_image"]["network_batched"] == pytest.approx(timed["network_batched"])
    assert agg["ms_per_image"]["ranking"] == pytest.approx((timed["ranking"] + untimed["ms_per_image"]["ranking"]) / 2)
    assert aggregate([CellResult(untimed, [], None, np.array([i]), det)])["ms_per_image"]["total"] is None
    assert m["accuracy_ceiling"] == 100  # its ground truth survives its own round trip through a map
    two = aggregate([CellResult(dict(untimed, accuracy_top=t), [], None, np.array([i]), det) for t in (40.0, 60.0)])
    assert two["accuracy_top_std"] == pytest.approx(np.std([40.0, 60.0], ddof=1))  # the folds' sample spread
    from dataclasses import replace

    flat = GraspRectangle.from_params(cfg.input_size / 2, cfg.input_size / 2, 20, 30, 0.5)  # decodes 3.4 px tall
    rects = list(prep.rects)
    rects[i] = flat.points[None].astype(np.float32)
    lost = evaluate(det, replace(prep, rects=rects), np.array([i]), timing_images=0).metrics
    assert lost["accuracy_ceiling"] == 0  # it decodes, but to a rectangle the metric does not accept


def test_accuracy_only_scoring_decodes_kept_features_to_the_same_maps_and_ranks(tiny_scenes):
    """``evaluate(..., timing_images=0)`` (the recipe rows, the training crops) decodes the frozen
    encoder's features kept in ``Prepared`` instead of running the whole network: the maps must
    equal a full forward pass bit for bit, the kept features must be reused by a second network
    with the same encoder and not by one with other encoder weights, and the accuracies must be
    those of a timed scoring.  M = 1 skips the mixture fit only where nothing reads it."""
    from dataclasses import replace

    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.detector import GraspDetector, Prepared, prepare
    from visgrasp_lite.grasp.evaluation import evaluate

    cfg = get_config("smoke").fcrn
    prep = prepare(tiny_scenes, cfg.input_size)
    idx = np.arange(len(prep.images))
    train, test = idx[::2], idx[1::2]
    one = GraspDetector(cfg, 1).fit(prep, train, 0, progress=False)
    three = GraspDetector(cfg, 3).fit(prep, train, 1, progress=False)
    for det in (one, three):
        full = det.predict_maps(prep.images[test])
        assert np.array_equal(det.scoring_maps(prep, test), full)
        timed, untimed = evaluate(det, prep, test, 1), evaluate(det, prep, test, 0)
        assert [(r.order, r.ok) for r in timed.per_image] == [(r.order, r.ok) for r in untimed.per_image]
        assert {k: v for k, v in timed.metrics.items() if k.startswith("accuracy")} == \
               {k: v for k, v in untimed.metrics.items() if k.startswith("accuracy")}
        assert untimed.metrics["ms_per_image"]["network_batched"] is None
        assert timed.metrics["ms_per_image"]["ranking"] > 0  # a timed scoring fits even one map, as predict does
    assert len(prep.scoring) == 1  # both networks decoded the one encoder's kept features
    flipped = replace(prep, images=np.ascontiguousarray(prep.images[:, ::-1]))  # (shares the kept features)
    assert np.array_equal(one.scoring_maps(flipped, test), one.predict_maps(flipped.images[test]))
    assert len(prep.scoring) == 2  # other pixels under the same indices: features of their own
    other = GraspDetector(cfg, 1).fit(prep, train, 0, progress=False)
    with torch.no_grad():
        other.model.encoder.parameters().__next__().mul_(1.01)  # other encoder weights: its own features
    assert not np.array_equal(other.predict_maps(prep.images[test]), one.predict_maps(prep.images[test]))
    assert np.array_equal(other.scoring_maps(prep, test), other.predict_maps(prep.images[test]))
    assert len(prep.scoring) == 3
    for s in range(Prepared.SCORING_KEPT + 1):  # only the last few sets of crops are kept
        one.scoring_maps(prep, idx[s:s + 2])
    assert len(prep.scoring) == Prepared.SCORING_KEPT
    order, fits, _ = one.rank(one.predict_maps(prep.images[test[:1]])[0], fit_single=False)
    assert list(order) == [0] and fits == [None]
    order, fits, _ = one.rank(one.predict_maps(prep.images[test[:1]])[0])  # a user's prediction: still fitted
    assert list(order) == [0] and np.isfinite(fits[0].log_likelihood) and fits[0].means.shape == (2, 2)


def test_each_scored_network_is_timed_on_the_profiles_timing_crops(tiny_scenes, monkeypatch):
    """A fold's networks are timed one image at a time on ``fcrn.timing_images`` test crops (smoke 2,
    the other profiles 10): the experiment's cell passes the config's number to ``evaluate``."""
    from dataclasses import replace

    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp import evaluation, experiments, peer
    from visgrasp_lite.grasp.detector import prepare

    assert get_config("smoke").fcrn.timing_images == 2
    assert get_config("fast").fcrn.timing_images == get_config("full").fcrn.timing_images == 10
    cfg = replace(get_config("smoke").fcrn, timing_images=3, augment=False)
    prep = prepare(tiny_scenes, cfg.input_size)
    timed = []
    real = evaluation.median_ms
    monkeypatch.setattr(evaluation, "median_ms", lambda fn, **kw: timed.append(kw) or real(fn, **kw))
    idx = np.arange(len(prep.images))
    cells, _, _ = experiments._fit_and_score(prep, ("fcrn", cfg, (1,), idx[:4], idx[4:], 0, False, None, None), 1)
    assert len(timed) == 3 and cells[1].metrics["ms_per_image"]["network"] > 0
    timed.clear()  # scoring the training crops too (what fcrn-recipe reads) times no more images
    cells, _, _ = experiments._fit_and_score(prep, ("fcrn", cfg, (1,), idx[:4], idx[4:], 0, False, None, None, 4), 1)
    assert len(timed) == 3 and 0 <= cells[1].metrics["accuracy_top_train"] <= 100
    timed.clear()  # GG-CNN, the peer: the same crops, and one more call that times its decoding
    monkeypatch.setattr(peer, "median_ms", lambda fn, **kw: timed.append(kw) or real(fn, **kw))
    row, _, _ = experiments._fit_and_score(prep, ("ggcnn", cfg, (), idx[:4], idx[4:], 0, False, None, None), 1)
    assert len(timed) == 3 + 1 and row["ms_per_image"]["network"] > 0


def test_fcrn_loss_falls_and_it_fits_eight_crops(tiny_scenes):
    """The CPU recipe can memorise eight training crops: the meta-loss falls and most of the
    crops' own rectangles come back out of the maps (what fcrn-recipe measures for the book)."""
    from dataclasses import replace

    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.detector import GraspDetector, prepare
    from visgrasp_lite.grasp.geometry import rectangles_from_array

    cfg = replace(get_config("smoke").fcrn, batch_size=8, augment=False)
    prep = prepare(tiny_scenes, cfg.input_size)
    idx = np.array([k for k in range(len(prep.images)) if len(prep.rects[k])])[:8]
    det = GraspDetector(cfg, 1).fit(prep, idx, seed=0, progress=False, epochs=120)
    loss = det.history["loss"]
    assert loss[-1] < 0.5 * loss[0]
    maps = det.predict_maps(prep.images[idx])
    fitted = [(d := det.codec.decode_crop(m[0])) is not None and cornell_match(d, rectangles_from_array(prep.rects[i]))
              for m, i in zip(maps, idx)]
    assert sum(fitted) >= 6, fitted


def test_foreground_weight_is_off_by_default_and_raises_plate_pixels():
    target = torch.zeros(1, 6, 6)
    target[0, 2, 2] = 1.0
    pred = torch.zeros(1, 1, 6, 6)
    assert torch.isclose(meta_loss(pred, target), torch.tensor(1.0))
    assert torch.isclose(meta_loss(pred, target, fg_weight=20.0), torch.tensor(21.0))
    pred_bg = pred.clone()
    pred_bg[0, 0, 0, 0] = 1.0  # a background error costs the same either way
    assert torch.isclose(meta_loss(pred_bg, torch.zeros(1, 6, 6), fg_weight=20.0), torch.tensor(1.0))


def test_fcrn_experiment_and_predict_cli(tmp_path, capsys):
    from visgrasp_lite import registry
    from visgrasp_lite.cli import main
    from visgrasp_lite.config import get_config

    model = tmp_path / "fcrn.pt"
    rec, out = registry.run("fcrn", config=get_config("smoke"), progress=False, out=tmp_path, hypotheses=[1, 2],
                            split="image", save_model_to=str(model))
    assert rec.filename == "fcrn__synthetic-scenes__smoke__hypotheses=1-2__split=image.json"  # save_model_to is not
    for m in ("M1", "M2"):
        cell = rec.metrics["image"][m]
        assert {"accuracy_top", "accuracy_lower", "accuracy_upper", "accuracy_mean_hypothesis", "accuracy_ceiling",
                "ms_per_image"} <= set(cell)
        assert set(cell["ms_per_image"]) == {"network", "network_batched", "ranking", "conversion", "total"}
        cells = [c for (k, mm, _), c in out.artifacts["cells"].items() if k == "image" and f"M{mm}" == m]
        per = [r for c in cells for r in c.per_image]
        assert cell["accuracy_top"] == pytest.approx(100 * np.mean([r.ok[r.order[0]] for r in per]))
        assert cell["accuracy_upper"] == pytest.approx(100 * np.mean([any(r.ok) for r in per]))
    import cv2

    img = tmp_path / "scene.png"
    cv2.imwrite(str(img), np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8))
    assert main(["predict-grasp", str(img), "--model", str(model)]) == 0
    out_json = json.loads(capsys.readouterr().out)
    assert len(out_json["grasps"]) == 2 and out_json["hypotheses"] == 2


def test_scene_views_and_recipe_params_change_the_run_and_are_recorded(tmp_path):
    """fcrn's scene_views renders more views of the same objects and the recipe params replace
    the profile's; the record's name and protocol say so, and values that cannot be are
    refused."""
    from visgrasp_lite import registry
    from visgrasp_lite.config import get_config
    from visgrasp_lite.registry import ParamError

    cfg = get_config("smoke")
    base, _ = registry.run("fcrn", config=cfg, progress=False, out=tmp_path, hypotheses=[1], split="image", peer=False)
    more, _ = registry.run("fcrn", config=cfg, progress=False, out=tmp_path, hypotheses=[1], split="image", peer=False,
                           scene_views=3, epochs=2, batch_size=4, lr=0.004)
    assert more.filename == ("fcrn__synthetic-scenes__smoke__batch_size=4__epochs=2__hypotheses=1__lr=0.004__peer=false"
                             "__scene_views=3__split=image.json")
    p0, p1 = base.metrics["protocol"], more.metrics["protocol"]
    assert p0["scenes"]["views_per_object"] == cfg.scenes.views_per_object == 2
    assert p1["scenes"]["views_per_object"] == 3 and p1["images"] == p0["images"] * 3 // 2
    assert (p1["epochs"], p1["batch_size"], p1["batch_size_single"], p1["lr"]) == (2, 4, 0, 0.004)
    assert more.notes.startswith("run away from its profile: scenes with 3 views per object, epochs 2") and not base.notes
    assert (p0["epochs"], p0["batch_size"], p0["lr"]) == (cfg.fcrn.epochs, cfg.fcrn.batch_size, cfg.fcrn.lr)
    with pytest.raises(ParamError, match="cornell has its own images"):
        registry.run("fcrn", config=cfg, progress=False, out=tmp_path, dataset="cornell", scene_views=3)
    with pytest.raises(ParamError, match="epochs must be above 0"):
        registry.run("fcrn", config=cfg, progress=False, out=tmp_path, epochs=0)


def test_train_on_all_then_predict_a_folder(tmp_path, capsys):
    """train_on=all trains on every image and saves the network; predict-grasp on a folder
    writes one JSON per image into --out (with the depth found by the Cornell naming), names
    the file of a bad input, and keeps every output inside --out."""
    import cv2

    from visgrasp_lite import registry
    from visgrasp_lite.cli import main
    from visgrasp_lite.config import get_config
    from visgrasp_lite.registry import ParamError

    with pytest.raises(ParamError, match="save_model_to"):
        registry.run("fcrn", config=get_config("smoke"), progress=False, out=tmp_path, hypotheses=[1], train_on="all")
    model = tmp_path / "all.pt"
    rec, _ = registry.run("fcrn", config=get_config("smoke"), progress=False, out=tmp_path, hypotheses=[2],
                          train_on="all", save_model_to=str(model))
    assert model.is_file() and rec.metrics["trained"]["M2"]["images"] > 0 and "image" not in rec.metrics
    folder = tmp_path / "imgs"
    folder.mkdir()
    rng = np.random.default_rng(1)
    for k in range(3):
        cv2.imwrite(str(folder / f"pcd010{k}r.png"), rng.integers(0, 255, (120, 160, 3), dtype=np.uint8))
    cv2.imwrite(str(folder / "pcd0100d.tiff"), np.full((120, 160), 0.7, np.float32))
    cv2.imwrite(str(folder / "pcd0101d.tiff"), np.full((60, 80), 0.7, np.float32))  # the wrong size
    (folder / "broken.png").write_bytes(b"\x89PNG not really")
    out = tmp_path / "preds"
    assert main(["predict-grasp", str(folder), "--model", str(model), "--out", str(out), "--draw"]) == 1
    err = capsys.readouterr().err
    assert "pcd0101d.tiff" in err and "broken.png" in err
    written = sorted(p.name for p in out.glob("*.json"))
    assert written == ["pcd0100r.json", "pcd0102r.json"]
    doc = json.loads((out / "pcd0100r.json").read_text())
    assert doc["depth"].endswith("pcd0100d.tiff") and len(doc["grasps"]) == 2
    assert (out / "pcd0100r_grasps.png").is_file()
    assert main(["predict-grasp", str(folder), "--model", str(tmp_path / "missing.pt"), "--out", str(out)]) == 2
    assert "missing.pt" in capsys.readouterr().err
    from visgrasp_lite.grasp.commands import out_name
    from pathlib import Path

    assert "/" not in out_name(Path("../../x.png"), ".json") and not out_name(Path(".hidden.png"), ".json").startswith(".")


@given(st.floats(12, 36), st.floats(12, 36), st.floats(-90, 90), st.floats(5, 16), st.floats(2, 8))
@settings(max_examples=120, deadline=None)
def test_round_trip_on_the_small_maps_of_the_cpu_profiles(x, y, theta, w, h):
    """48 x 48 maps (96-px crops): plates 5 px apart (3.3 sigma_across) must still give two modes;
    closer plates merge into one blob, the resolution limit the FCRN chapter shows."""
    codec = BeliefMapCodec((48, 48))
    r = GraspRectangle.from_params(x, y, theta, w, h)
    d = codec.decode(codec.encode(r))
    assert d is not None and cornell_match(d, [r])


def test_up_projection_as_transposed_convolution_equals_unpool_then_convolution():
    """Laina's up-projection: a 5x5 convolution of the zero-interleaved map (the thesis's
    unpooling) is what the transposed convolution computes, three and a half times faster."""
    from visgrasp_lite.models.fcrn import UpProjection

    up = UpProjection(6, 4)
    x = torch.randn(2, 6, 5, 7)
    with torch.no_grad():
        literal = UpProjection.as_convolution(up.a1)(UpProjection.unpool(x))
        assert torch.allclose(up.a1(x), literal, atol=1e-5)
        assert up(x).shape == (2, 4, 10, 14)


@given(st.integers(0, 7), st.floats(20, 76), st.floats(20, 76), st.floats(-90, 90), st.floats(8, 30), st.floats(3, 10))
@settings(max_examples=60, deadline=None)
def test_dihedral_views_move_image_and_rectangle_together(k, x, y, theta, w, h):
    """A rectangle drawn into a crop, then viewed (mirrored and turned), is the viewed
    rectangle drawn into the viewed crop: pixel for pixel."""
    import cv2

    from visgrasp_lite.grasp.crop import dihedral, dihedral_rects

    size = 96
    r = GraspRectangle.from_params(x, y, theta, w, h).points[None].astype(np.float32)
    img = np.zeros((size, size, 3), np.uint8)
    cv2.fillPoly(img, [np.round(r[0]).astype(np.int32)], (255, 255, 255))
    view, rv = dihedral(img, r, k)
    drawn = np.zeros_like(view)
    cv2.fillPoly(drawn, [np.round(rv[0]).astype(np.int32)], (255, 255, 255))
    assert np.mean(view[..., 0] != drawn[..., 0]) < 0.01  # rounding of the corners only
    assert np.allclose(dihedral_rects(r, size, 0), r)
    assert GraspRectangle.from_corners(rv[0]).area == pytest.approx(GraspRectangle.from_corners(r[0]).area, rel=1e-4)


@given(st.integers(0, 7), st.integers(0, 15), st.integers(0, 15))
@settings(max_examples=60, deadline=None)
def test_a_dihedral_view_takes_a_corner_to_the_pixel_it_takes_the_image_s(k, x, y):
    """Exact on the pixel grid: a corner at pixel (x, y) lands on the one lit pixel of the view."""
    from visgrasp_lite.grasp.crop import dihedral

    size = 16
    img = np.zeros((size, size, 3), np.uint8)
    img[y, x] = 255
    r = np.array([[[x, y], [x + 0.5, y], [x + 0.5, y + 0.5], [x, y + 0.5]]], np.float32)
    view, rv = dihedral(img, r, k)
    (ly,), (lx,) = np.nonzero(view[..., 0])
    assert (rv[0, 0, 0], rv[0, 0, 1]) == (lx, ly)


def test_cached_features_train_the_same_network_faster(tiny_scenes):
    """With a frozen encoder and no augmentation, fit computes the encoder's features once per
    crop and view and trains only the decoder; the features are shared by every fit on the same
    crops; the loss falls."""
    from dataclasses import replace

    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.detector import GraspDetector, caches_features, prepare

    # the plate pixels weighted (fg_weight) so that the loss of eight crops halves within 30 epochs
    cfg = replace(get_config("smoke").fcrn, dihedral=2, epochs=30, schedule="onecycle", fg_weight=20.0)
    assert caches_features(cfg) and not caches_features(get_config("full").fcrn)
    prep = prepare(tiny_scenes, cfg.input_size)
    idx = np.array([k for k in range(len(prep.images)) if len(prep.rects[k])])[:8]
    enc_before = {k: v.clone() for k, v in GraspDetector(cfg, 1).fit(prep, idx, 0, False, epochs=1).model
                  .encoder.state_dict().items()}
    det = GraspDetector(cfg, 1).fit(prep, idx, seed=0, progress=False)
    assert len(prep.features) == 1  # one set of features for both fits
    (views,) = prep.features.values()
    assert len(views) == 2 and views[0][0].shape[0] == len(prep.images)
    assert det.history["loss"][-1] < 0.5 * det.history["loss"][0]
    assert all(torch.equal(v, det.model.encoder.state_dict()[k]) for k, v in enc_before.items())


def test_augmented_copies_are_drawn_once_per_crop_and_train(tiny_scenes):
    """``copies`` adds 4.4.2-augmented copies of every crop as cached views: each copy's
    rectangles are its crop's moved by the copy's own transform (a rectangle drawn into the crop
    lands on the same pixels of the copy), a crop's copies depend on the crop and not on which
    crops train, and fit trains on them with the features computed once."""
    from dataclasses import replace

    import cv2

    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.detector import GraspDetector, precompute_features, prepare, translate_px

    cfg = replace(get_config("smoke").fcrn, copies=3, epochs=2)
    prep = prepare(tiny_scenes, cfg.input_size)
    k = next(i for i in range(len(prep.images)) if len(prep.rects[i]))
    plate = np.zeros_like(prep.images)
    for i, r in enumerate(prep.rects):
        for rect in r:
            cv2.fillPoly(plate[i], [np.round(rect).astype(np.int32)], (255, 255, 255))
    drawn = replace(prep, images=plate, features={})
    net = GraspDetector(cfg, 1)._build(cfg, 1, True)
    feats, rects = drawn.copies(net, cfg.copies, translate_px(cfg))
    assert len(rects) == 3 and len(rects[0]) == len(prep.images)
    assert not np.allclose(rects[0][k], prep.rects[k])  # moved
    # the same draws, re-made from the drawn plates: the copies' plates are where their rectangles say
    rng = np.random.default_rng([0, k])
    from visgrasp_lite.grasp.crop import augment
    img_copy, r_copy = augment(plate[k], prep.rects[k], rng, translate_px(cfg))
    assert np.allclose(r_copy, rects[0][k])
    redrawn = np.zeros_like(img_copy)
    for rect in r_copy:
        cv2.fillPoly(redrawn, [np.round(rect).astype(np.int32)], (255, 255, 255))
    assert np.mean((img_copy[..., 0] > 127) != (redrawn[..., 0] > 0)) < 0.03
    from visgrasp_lite.grasp.detector import encoder_views

    own = encoder_views(net, img_copy[None], 1)[0]  # the copy's features are those of the copy's image
    assert all(torch.allclose(feats[0][level][k].float(), own[level][0].float(), rtol=1e-2, atol=0.05)
               for level in range(4))  # (half precision)
    # independent of the fold: another Prepared of the same crops gives the same copies
    _, again = replace(prep, images=plate, features={}).copies(net, cfg.copies, translate_px(cfg))
    assert all(np.array_equal(a, b) for a, b in zip(again[2], rects[2]))
    precompute_features(prep, cfg)
    assert len(prep.features) == 2  # the crop's own view and the copies
    idx = np.array([i for i in range(len(prep.images)) if len(prep.rects[i])])[:6]
    det = GraspDetector(cfg, 1).fit(prep, idx, seed=0, progress=False)
    assert len(prep.features) == 2 and np.isfinite(det.history["loss"]).all()
    plain = GraspDetector(replace(cfg, copies=0), 1).fit(prep, idx, seed=0, progress=False)
    assert plain.history["loss"] != det.history["loss"]  # the copies were trained on
    with pytest.raises(ValueError, match="copies"):
        GraspDetector(replace(cfg, copies=-1), 1).fit(prep, idx, seed=0, progress=False)
    with pytest.raises(ValueError, match="copies"):  # fresh augmentation each step has no copies to draw
        GraspDetector(replace(cfg, copies=2, augment=True), 1).fit(prep, idx, seed=0, progress=False)


def test_ggcnn_peer_has_its_size_targets_and_decoding():
    """GG-CNN as published has about 62 k parameters (depth input); its targets decode back to
    the rectangle's centre, angle and opening; it trains and scores on the FCRN's crops."""
    from visgrasp_lite.grasp.geometry import angle_difference
    from visgrasp_lite.grasp.peer import decode_ggcnn, ggcnn_targets
    from visgrasp_lite.models.ggcnn import GGCNN

    assert 60_000 < sum(p.numel() for p in GGCNN(1).parameters()) < 64_000
    assert GGCNN(3)(torch.zeros(1, 3, 96, 96)).shape == (1, 4, 96, 96)
    assert GGCNN(3)(torch.zeros(1, 3, 64, 70)).shape == (1, 4, 64, 70)  # padded to 72 x 72 and cut back
    r = GraspRectangle.from_params(40.0, 50.0, 30.0, 24.0, 8.0)
    got = decode_ggcnn(ggcnn_targets(r.points[None], 96))
    x, y, t, w, h = got.as_params()
    assert abs(x - 40) <= 1.5 and abs(y - 50) <= 1.5 and angle_difference(t, 30.0) < 5 and abs(w - 24) < 2
    assert h == pytest.approx(w / 2)
    q = ggcnn_targets(GraspRectangle.from_params(48.0, 48.0, 0.0, 30.0, 10.0).points[None], 96)[0]
    assert q[48, 48] == 1 and q[48, 48 + 3] == 1 and q[48, 48 + 9] == 0  # quality on the middle third of the opening


def test_latency_is_the_median_of_the_timed_calls(monkeypatch):
    """One slow call among the repeats (a page fault, a context switch) does not move it."""
    from visgrasp_lite import timing

    ticks = iter(np.cumsum([0, 0.001, 0, 0.002, 0, 0.100, 0, 0.003, 0, 0.004]))
    monkeypatch.setattr(timing.time, "perf_counter", lambda: float(next(ticks)))
    assert timing.median_ms(lambda: None, repeats=5, warmup=0) == pytest.approx(3.0)


def test_onecycle_schedule_steps_per_batch():
    from visgrasp_lite.training import TrainSettings, fit

    net = torch.nn.Linear(2, 1)
    seen = []
    batches = lambda _e: [(torch.randn(4, 2), torch.randn(4, 1)) for _ in range(5)]
    settings = TrainSettings(3, 4, 0.1, 0.9, 0.0, "adam", "onecycle", steps_per_epoch=5)
    fit(net, batches, torch.nn.functional.mse_loss, settings, after_epoch=lambda e, m: seen.append(e))
    assert seen == [0, 1, 2]
    with pytest.raises(ValueError, match="steps_per_epoch"):
        fit(net, batches, torch.nn.functional.mse_loss, TrainSettings(1, 4, 0.1, schedule="onecycle"))


@pytest.mark.skipif(not __import__("tests.conftest", fromlist=["CORNELL_DIR"]).CORNELL_DIR.is_dir(),
                    reason="real Cornell subset not found")
def test_sim_to_real_on_the_cornell_subset_reuses_its_pretrained_networks(tmp_path, monkeypatch):
    """pretrain=synthetic-scenes trains each M on every synthetic scene, keeps the networks as
    model files named by data, config, seed and code, reuses them on a second run, and
    fine-tunes each Cornell fold from them."""
    from visgrasp_lite import registry
    from visgrasp_lite.config import get_config

    from .conftest import CORNELL_DIR

    monkeypatch.setenv("VISGRASP_RESULTS", str(tmp_path))
    kw = dict(config=get_config("smoke"), dataset="cornell", data={"cornell": str(CORNELL_DIR)}, progress=False,
              out=tmp_path, hypotheses=[1], split="object", peer=False, pretrain="synthetic-scenes")
    rec, _ = registry.run("fcrn", **kw)
    files = rec.metrics["protocol"]["pretrain"]["models"]
    assert set(files) == {"M1"} and all(os.path.isfile(f) for f in files.values())
    stamp = {f: os.path.getmtime(f) for f in files.values()}
    rec2, _ = registry.run("fcrn", **kw, save=False)
    assert {f: os.path.getmtime(f) for f in files.values()} == stamp  # reused, not retrained
    assert rec2.metrics["object"]["M1"]["accuracy_top"] == rec.metrics["object"]["M1"]["accuracy_top"]
    assert rec.metrics["object"]["M1"]["folds"] == 2 and rec.metrics["protocol"]["pretrain"]["images"] > 0


def test_a_small_set_trains_for_the_steps_a_large_one_gets():
    """fold_epochs: the config's epochs, or enough for min_image_steps crop presentations."""
    from dataclasses import replace

    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.detector import fold_epochs

    fast = get_config("fast").fcrn
    assert fold_epochs(fast, 432) == fast.epochs == 16  # the scenes' folds as they are
    assert fold_epochs(fast, 60) == 116 and fold_epochs(fast, 59) == 118  # the Cornell subset's
    assert fold_epochs(fast, 10_000) == 16
    assert fold_epochs(replace(fast, min_image_steps=0), 60) == 16
    assert get_config("smoke").fcrn.min_image_steps == get_config("full").fcrn.min_image_steps == 0
    from visgrasp_lite.grasp.experiments import recipe_variants

    rows = {name: vcfg for name, vcfg, *_ in recipe_variants(fast)}
    fewer = next(v for name, v in rows.items() if name.startswith("8 epochs"))
    assert fold_epochs(fewer, 432) == 8  # the recipe's epochs row trains its epochs, not the steps' floor
    assert all(fold_epochs(v, 432) == 16 for name, v in rows.items() if not name.startswith("8 epochs"))


def test_fold_networks_of_a_small_set_train_for_the_fold_epochs_in_the_small_set_views(tmp_path, monkeypatch):
    """Where min_image_steps raises a fold's epochs, every fold network (FCRN and GG-CNN) trains
    for them and reads small_set_views dihedral views, and the protocol records both; a large
    set keeps the profile's epochs and views."""
    from dataclasses import replace

    from visgrasp_lite import registry
    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp import experiments
    from visgrasp_lite.grasp.detector import for_set

    seen = []

    class Spy(experiments.GGCNNDetector):
        def fit(self, data, idx, seed, progress=False):
            seen.append((self.epochs, self.views))
            return super().fit(data, idx, seed, progress)

    monkeypatch.setattr(experiments, "GGCNNDetector", Spy)
    cfg = get_config("smoke")
    cfg = replace(cfg, fcrn=replace(cfg.fcrn, min_image_steps=100, small_set_views=2))  # a few epochs of the scenes
    rec, _ = registry.run("fcrn", config=cfg, progress=False, out=tmp_path, hypotheses=[1], split="image",
                          folds=1, workers=1)
    p = rec.metrics["protocol"]
    assert p["dihedral"] == 2 and len(p["epochs_trained"]) == 1 and p["epochs_trained"][0] > cfg.fcrn.epochs
    assert seen == [(p["epochs_trained"][0], 2)]
    fast = get_config("fast").fcrn
    assert for_set(fast, [432, 432]) == fast and for_set(fast, [60, 59]).dihedral == 8


def test_per_family_pools_the_folds_and_scores_the_top_ranked_hypothesis():
    """Two folds' cells pooled per family: the top-ranked hypothesis (not the first map) decides
    accuracy_top, any right decides accuracy_upper, a top map decoding to nothing counts as
    deformed, and the largest ground truth gives the opening and plate; one family gives None."""
    from visgrasp_lite.grasp.evaluation import CellResult, ImageResult, per_family

    def rect(w, h):
        return GraspRectangle.from_params(20, 20, 0, w, h).points

    rects = [np.stack([rect(10, 4), rect(30, 6)]), np.stack([rect(8, 2)]), np.stack([rect(12, 4)]), np.zeros((0, 4, 2))]
    families = np.array(["ring", "ring", "cube", "cube"])
    r = GraspRectangle.from_params(20, 20, 0, 10, 4)
    fold0 = CellResult({}, [ImageResult("a", [1, 0], [False, True], [r, r]),  # ranked second map first: right
                            ImageResult("b", [0, 1], [False, True], [None, r])], np.zeros(0), np.array([0, 1]))
    fold1 = CellResult({}, [ImageResult("c", [0, 1], [True, False], [r, r]),
                            ImageResult("d", [0, 1], [False, False], [r, r])], np.zeros(0), np.array([2, 3]))
    out = per_family([fold0, fold1], families, rects)
    assert out["ring"]["accuracy_top"] == 50.0 and out["ring"]["accuracy_upper"] == 100.0
    assert out["ring"]["top_deformed"] == 50.0 and out["ring"]["images"] == 2
    assert out["ring"]["ground_truths"] == 1.5
    assert out["ring"]["opening_px"] == pytest.approx((30 + 8) / 2) and out["ring"]["plate_px"] == pytest.approx(4.0)
    assert out["cube"]["accuracy_top"] == 50.0 and out["cube"]["accuracy_upper"] == 50.0
    assert out["cube"]["opening_px"] == pytest.approx(12.0)  # the image without a rectangle adds no size
    assert per_family([fold0], np.array(["ring"] * 4), rects) is None
    assert per_family([fold0], None, rects) is None


def test_the_largest_rectangle_of_a_crop_and_view_is_found_once_per_fit(tiny_scenes, monkeypatch):
    """M = 1 trains on each crop's largest rectangle (4.4.2): with cached features, fit finds it
    once per crop and view, not at every step (its shapely areas took 7 of a fast M = 1 network's 25 s);
    M > 1 still draws a rectangle at random at every step."""
    from dataclasses import replace

    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp import detector as det_mod

    cfg = replace(get_config("smoke").fcrn, dihedral=2, epochs=6, batch_size=2, batch_size_single=2)
    prep = det_mod.prepare(tiny_scenes, cfg.input_size)
    idx = np.array([k for k in range(len(prep.images)) if len(prep.rects[k])])[:6]
    calls = []
    found = det_mod.largest
    monkeypatch.setattr(det_mod, "largest", lambda rects: (calls.append(len(rects)), found(rects))[1])
    det_mod.GraspDetector(cfg, 1).fit(prep, idx, seed=0, progress=False)
    assert 0 < len(calls) <= 2 * len(idx) < cfg.epochs * len(idx)  # one per (crop, view) at most, not one per step
    calls.clear()
    det_mod.GraspDetector(cfg, 2).fit(prep, idx, seed=0, progress=False)
    assert not calls  # M = 2: a random rectangle, never the largest


@needs_cornell
def test_a_real_dataset_evaluates_fcrn_real_folds_and_the_scenes_fcrn_folds(tmp_path, monkeypatch):
    """fcrn.real_folds sets the folds evaluated on Cornell (fast: all five, each image tested
    once); the synthetic scenes keep fcrn.folds, and a folds parameter overrides both."""
    from dataclasses import replace

    from visgrasp_lite import registry
    from visgrasp_lite.config import get_config

    from .conftest import CORNELL_DIR

    assert (get_config("fast").fcrn.real_folds, get_config("fast").fcrn.folds) == (5, 2)
    smoke = get_config("smoke")
    cfg = replace(smoke, fcrn=replace(smoke.fcrn, epochs=1, min_image_steps=0, real_folds=3))
    monkeypatch.setenv("VISGRASP_RESULTS", str(tmp_path))
    kw = dict(config=cfg, data={"cornell": str(CORNELL_DIR)}, progress=False, save=False, hypotheses=[1],
              split="image", peer=False)
    rec, _ = registry.run("fcrn", dataset="cornell", **kw)
    assert rec.metrics["image"]["M1"]["folds"] == 3 and rec.metrics["image"]["M1"]["test_images"] == 45
    assert rec.metrics["protocol"]["folds"] == 3  # the record's protocol names the folds evaluated
    rec, _ = registry.run("fcrn", dataset="cornell", folds=1, **kw)
    assert rec.metrics["image"]["M1"]["folds"] == 1
    rec, _ = registry.run("fcrn", dataset="synthetic-scenes", **kw)
    assert rec.metrics["image"]["M1"]["folds"] == cfg.fcrn.folds == 2


def test_random_ground_truth_runs_are_set_beside_the_thesis_random_ground_truth_network():
    """4.5.3's baseline scored 68 % object-wise (M = 1) in the thesis; Table 4.1's 81 % is the
    largest-rectangle network's, which a random-ground-truth run must not be set beside."""
    from visgrasp_lite.grasp import thesis

    plain = thesis.cells(("image", "object"), (1, 5))
    assert plain["object"]["M1"]["accuracy_top"] == thesis.T41["object"]["M1"]
    rg = thesis.cells(("image", "object"), (1, 5), random_gt=True)
    assert rg["object"]["M1"]["accuracy_top"] == thesis.RANDOM_GT["random"] == 68.0
    assert rg["image"]["M1"]["accuracy_top"] is None
    assert rg["object"]["M5"] == plain["object"]["M5"]  # M > 1 draws its ground truth at random either way


def test_a_random_ground_truth_run_carries_the_thesis_random_ground_truth_value():
    from visgrasp_lite import registry
    from visgrasp_lite.config import get_config

    rec, _ = registry.run("fcrn", config=get_config("smoke"), dataset="synthetic-scenes", hypotheses=1,
                          split="object", random_gt=True, peer=False, progress=False, save=False)
    assert rec.thesis["object"]["M1"]["accuracy_top"] == 68.0


def test_a_belief_map_keeps_the_larger_plate_gaussian_not_their_sum():
    """Eq 4.1's two plates combined by their maximum: between the plates of a narrow rectangle
    the map is one plate's Gaussian (their sum would be twice it), and no map exceeds 1."""
    codec = BeliefMapCodec((64, 64))
    w = 2.0
    m = codec.encode(GraspRectangle.from_params(32, 32, 0, w, 8))
    one_plate = np.exp(-0.5 * ((w / 2) / codec.sigma_across) ** 2)  # the centre, w / 2 from each plate
    assert m[32, 32] == pytest.approx(one_plate, abs=1e-6)
    assert m.max() <= 1.0


@given(st.floats(-90, 90), st.floats(0.5, 4), st.floats(3, 15))
@settings(max_examples=40, deadline=None)
def test_no_belief_map_exceeds_one_however_close_its_plates(theta, w, h):
    m = BeliefMapCodec((64, 64)).encode(GraspRectangle.from_params(32, 32, theta, w, h))
    assert 0.5 < m.max() <= 1.0
