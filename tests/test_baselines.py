import cv2
import numpy as np
import pytest
import torch

from visgrasp_lite import registry
from visgrasp_lite.config import get_config
from visgrasp_lite.grip.features import BagOfVisualWords, dense_sift, hog_features, match_views
from visgrasp_lite.models.resnet import ResNet18

from .conftest import COIL_DIR, needs_coil


def _textured(seed=0, size=160):
    rng = np.random.default_rng(seed)
    img = np.zeros((size, size, 3), np.uint8)
    for _ in range(40):
        c = tuple(int(v) for v in rng.integers(0, 255, 3))
        p = tuple(int(v) for v in rng.integers(0, size, 2))
        cv2.circle(img, p, int(rng.integers(3, 15)), c, -1)
    return img


def test_sift_matching_recovers_a_rotation():
    a = _textured()
    M = cv2.getRotationMatrix2D((80, 80), 25, 0.9)
    b = cv2.warpAffine(a, M, (160, 160))
    m = match_views(a, b)
    assert m["homography"] is not None and m["inliers"].sum() >= 10
    pt = np.float32([[[40, 60]]])
    got = cv2.perspectiveTransform(pt, m["homography"])[0, 0]
    want = M @ np.array([40, 60, 1.0])
    assert np.abs(got - want).max() < 3


def test_bag_of_words_and_hog_shapes():
    imgs = np.stack([_textured(s, 128) for s in range(4)])
    descs = [dense_sift(im, step=16, size=12) for im in imgs]
    assert all(d.shape[1] == 128 and len(d) > 20 for d in descs)
    bovw = BagOfVisualWords(n_words=8, max_descriptors=500).fit(descs)
    h = bovw.transform(descs)
    assert h.shape == (4, 8) and np.allclose((h ** 2).sum(1), 1, atol=1e-5)  # Hellinger-normalised
    assert hog_features(imgs[0]).shape == (1764,)
    with pytest.raises(RuntimeError):
        BagOfVisualWords(4).transform(descs)


def test_resnet18_forward_and_size():
    net = ResNet18(n_classes=4)
    assert net(torch.zeros(2, 3, 64, 64)).shape == (2, 4)
    n = sum(p.numel() for p in net.parameters())
    assert 11.0e6 < n < 11.3e6  # ResNet-18 has 11.2 M parameters (with a 4-way head)


@needs_coil
def test_packaged_weights_are_imagenet_weights():
    from visgrasp_lite.models.pretrained import imagenet_top5

    imgs = np.stack([cv2.cvtColor(cv2.imread(str(COIL_DIR / f"obj{o}__0.png")), cv2.COLOR_BGR2RGB) for o in (43, 24)])
    top = imagenet_top5(imgs)
    assert 504 in top[0], f"mug: top-5 {top[0]} lacks 504 (coffee mug)"
    assert 720 in top[1], f"pill bottle: top-5 {top[1]} lacks 720 (pill bottle)"


@pytest.fixture(scope="module")
def smoke_records(smoke, tmp_path_factory):
    """The session's smoke records (sift-vs-cnn and transfer ran after cnn-cv in the same folder),
    and sift-vs-cnn alone in an empty folder (it computes cnn-cv itself)."""
    alone = tmp_path_factory.mktemp("alone")
    recs = {name: smoke[name][0] for name in ("sift-vs-cnn", "transfer")}
    return (smoke["cnn-cv"][0], recs, registry.run("sift-vs-cnn", config=get_config("smoke", seed=1), progress=False,
                                                   out=alone)[0], smoke["out"])


def test_sift_and_transfer_records_carry_the_keys(smoke_records):
    _, recs, _, out = smoke_records
    for rec in recs.values():
        methods = [k for k, v in rec.metrics.items() if isinstance(v, dict) and "boc" in v]
        assert len(methods) == 4
        for k in methods:
            m = rec.metrics[k]
            assert m["woc"]["accuracy_mean"] is None or 0 <= m["woc"]["accuracy_mean"] <= 100
            assert set(m["per_class"]) == {"pinch", "tripod", "palmar_wrist_neutral", "palmar_wrist_pronated"}
            assert "ms_per_image" in m
        assert (out / rec.filename).exists()


def test_cnn_rows_are_the_cnn_cv_records_and_say_where_they_came_from(smoke_records):
    cnn, recs, alone, _ = smoke_records
    for name, rec in recs.items():
        rows = {"CNN 1-layer": "11RMN", "CNN 2-layer": "21RMN"} if name == "sift-vs-cnn" else {"CNN 2-layer": "21RMN"}
        for row, code in rows.items():
            assert rec.metrics[row]["boc"] == cnn.metrics[code]["boc"]
            assert rec.metrics[row]["woc"] == cnn.metrics[code]["woc"]
        (dep,) = rec.depends_on
        assert dep["experiment"] == "cnn-cv" and dep["reused"] is True and dep["file"] == cnn.filename
        assert dep["created"] == cnn.created
    (dep,) = alone.depends_on
    assert dep["reused"] is False and "no stored record" in dep["why_not_reused"]
    assert alone.metrics["CNN 2-layer"]["boc"] == cnn.metrics["21RMN"]["boc"]  # the same folds, seeds and code


def _patterns(n: int, seed: int):
    """Four classes of 128-px images: stripes at 0, 45, 90 and 135 degrees, random phase,
    width and noise; hand-made gradient features separate them."""
    rng = np.random.default_rng(seed)
    ys, xs = np.mgrid[0:128, 0:128]
    y = rng.integers(0, 4, n)
    imgs = []
    for k in y:
        t = np.deg2rad(45 * k)
        period = rng.uniform(10, 18)
        wave = np.sin(2 * np.pi * (xs * np.cos(t) + ys * np.sin(t)) / period + rng.uniform(0, 2 * np.pi))
        g = np.clip(127 + 90 * wave + rng.normal(0, 20, wave.shape), 0, 255).astype(np.uint8)
        imgs.append(np.repeat(g[..., None], 3, axis=2))
    return np.stack(imgs), y


def test_hand_made_features_with_a_linear_svm_beat_chance_by_far():
    from visgrasp_lite.grip.features import linear_svm

    X, y = _patterns(80, 0)
    Xt, yt = _patterns(40, 1)
    hog = linear_svm().fit(np.stack([hog_features(im) for im in X]), y)
    assert (hog.predict(np.stack([hog_features(im) for im in Xt])) == yt).mean() > 0.9  # chance: 0.25
    bovw = BagOfVisualWords(n_words=16, step=16, max_descriptors=3000).fit([dense_sift(im, 16) for im in X])
    svm = linear_svm().fit(bovw.transform([dense_sift(im, 16) for im in X]), y)
    assert (svm.predict(bovw.transform([dense_sift(im, 16) for im in Xt])) == yt).mean() > 0.8


def test_sift_and_hog_summaries_are_their_folds(smoke):
    rec, out = smoke["sift-vs-cnn"]
    for name in ("SIFT-BoVW", "HOG"):
        for cv in ("woc", "boc"):
            runs = out.artifacts["results"][name][cv].frame()["accuracy"]
            assert rec.metrics[name][cv]["accuracy_mean"] == pytest.approx(runs.mean())
            assert rec.metrics[name][cv]["fold_means"] == pytest.approx(list(runs))
