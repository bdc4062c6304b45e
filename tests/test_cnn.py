import numpy as np
import pytest
import torch

from visgrasp_lite import experiments, splits
from visgrasp_lite.config import get_config
from visgrasp_lite.models.cnn import TABLE33_CODES, GripCNN, StochasticPool2d, parse_code
from visgrasp_lite.preprocess import Preprocess
from visgrasp_lite.training import TrainSettings, fit


@pytest.mark.parametrize("code", TABLE33_CODES)
def test_every_table33_code_builds_and_trains_a_step(code):
    torch.manual_seed(0)
    model = GripCNN(code, in_shape=(36, 48), n_classes=4)
    x = torch.randn(8, 1, 36, 48)
    y = torch.randint(0, 4, (8,))
    before = [p.detach().clone() for p in model.parameters()]
    hist = fit(model, x.numpy(), y.numpy(), TrainSettings(epochs=1, batch_size=8), seed=0)
    assert np.isfinite(hist["loss"]).all()
    assert any(not torch.equal(a, b) for a, b in zip(before, model.parameters()))
    assert model(x).shape == (8, 4)
    a = parse_code(code)
    assert sum(isinstance(m, torch.nn.Conv2d) for m in model.features) == a.convs
    assert sum(isinstance(m, (torch.nn.MaxPool2d, torch.nn.AvgPool2d, StochasticPool2d)) for m in model.features) == a.pools
    assert any(isinstance(m, torch.nn.LocalResponseNorm) for m in model.features) == a.lrn


def test_two_layer_cnn_has_25_maps_after_the_second_convolution():
    model = GripCNN("21RMN", in_shape=(36, 48))
    maps = model.feature_maps(torch.zeros(2, 1, 36, 48))
    assert maps.shape[:2] == (2, 25)


@pytest.mark.parametrize("bad", ["21RM", "31RMN", "12RMN", "21XMN", "21RQN", "21RMX"])
def test_bad_codes_are_rejected(bad):
    with pytest.raises(ValueError):
        parse_code(bad)


def test_stochastic_pooling_samples_in_training_and_averages_in_eval():
    torch.manual_seed(0)
    pool = StochasticPool2d(2)
    x = torch.tensor([[[[1.0, 3.0], [0.0, 0.0]]]])
    pool.eval()
    assert float(pool(x)) == pytest.approx((1 * 1 + 3 * 3) / 4)  # probability-weighted: sum p_i a_i
    pool.train()
    draws = torch.stack([pool(x) for _ in range(400)]).flatten()
    assert set(draws.tolist()) <= {1.0, 3.0}
    assert 0.65 < float((draws == 3.0).float().mean()) < 0.85  # drawn with p = 3/4
    assert float(pool(torch.zeros(1, 1, 2, 2))) == 0.0
    big = torch.rand(2, 3, 8, 8)
    pool.eval()
    e = pool(big)
    pool.train()
    assert not torch.allclose(pool(big), e)


def test_preprocess_shapes_and_zscore():
    imgs = np.random.default_rng(0).integers(0, 255, (3, 128, 128, 3), dtype=np.uint8)
    out = Preprocess(size=(36, 48))(imgs)
    assert out.shape == (3, 1, 36, 48) and out.dtype == np.float32
    assert np.allclose(out.mean(axis=(1, 2, 3)), 0, atol=1e-4)
    assert np.allclose(out.std(axis=(1, 2, 3)), 1, atol=1e-2)
    assert Preprocess(size=(32, 32))(imgs[0]).shape == (1, 1, 32, 32)
    with pytest.raises(ValueError):
        Preprocess()(np.zeros((5, 5), np.uint8))


def test_training_is_deterministic():
    x = np.random.default_rng(0).normal(size=(16, 1, 36, 48)).astype(np.float32)
    y = np.arange(16) % 4
    outs = []
    for _ in range(2):
        torch.manual_seed(3)
        m = GripCNN("21RMN")
        fit(m, x, y, TrainSettings(epochs=2, batch_size=4), seed=3)
        outs.append(m(torch.from_numpy(x)).detach())
    assert torch.equal(outs[0], outs[1])


@pytest.fixture(scope="module")
def smoke_run():
    cfg = get_config("smoke", seed=2)
    return experiments.run("cnn-cv", config=cfg, progress=False, save=False, table33=False)


def test_protocol_never_tests_on_a_training_view_or_object(smoke_run):
    _, out = smoke_run
    ds = out.artifacts["dataset"]
    woc, boc = out.artifacts["splits"]["woc"], out.artifacts["splits"]["boc"]
    for f in woc:
        train_views = set(zip(ds.object_ids[f.train], ds.view_angles[f.train]))
        assert not train_views & set(zip(ds.object_ids[f.test], ds.view_angles[f.test]))
        splits.check_fold(ds, f)
    for f in boc:
        assert not set(ds.object_ids[f.train]) & set(ds.object_ids[f.test])
        splits.check_fold(ds, f)


def test_cnn_cv_record_keys(smoke_run):
    rec, _ = smoke_run
    for code in ("11RMN", "21RMN"):
        m = rec.metrics[code]
        for cv in ("woc", "boc"):
            assert 0 <= m[cv]["accuracy_mean"] <= 100
            assert set(m[cv]["per_class"]) == {"pinch", "tripod", "palmar_wrist_neutral", "palmar_wrist_pronated"}
        assert "accuracy_mean" in m["object_recognition"]
        assert m["latency_ms"]["classify"] > 0
    assert {"cv", "layers", "interaction"} <= set(rec.metrics["anova"])
    assert sum(rec.metrics["chance"]["boc"].values()) == pytest.approx(100)
