import numpy as np
import pytest
import torch

from visgrasp_lite.config import get_config
from visgrasp_lite.data import splits
from visgrasp_lite.grip.preprocess import Preprocess
from visgrasp_lite.grip.protocol import network
from visgrasp_lite.models.cnn import TABLE33_CODES, GripCNN, GroupedConv2d, StochasticPool2d, parse_code
from visgrasp_lite.models.cnn import _GroupedConvFunction
from visgrasp_lite.training import TrainSettings, fit_classifier, predict_proba


@pytest.mark.parametrize("code", TABLE33_CODES)
def test_every_table33_code_builds_and_trains_a_step(code):
    torch.manual_seed(0)
    model = GripCNN(code, in_shape=(36, 48), n_classes=4)
    x = torch.randn(8, 1, 36, 48)
    y = torch.randint(0, 4, (8,))
    before = [p.detach().clone() for p in model.parameters()]
    hist = fit_classifier(model, x.numpy(), y.numpy(), TrainSettings(epochs=1, batch_size=8), seed=0)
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


def _activation_first(model: GripCNN) -> GripCNN:
    """The same network with each max pooling moved back after its activation (the textbook order)."""
    mods = list(model.features)
    for i in range(len(mods) - 1):
        if isinstance(mods[i], torch.nn.MaxPool2d) and isinstance(mods[i + 1], (torch.nn.ReLU, torch.nn.Tanh, torch.nn.Sigmoid)):
            mods[i], mods[i + 1] = mods[i + 1], mods[i]
    model.features = torch.nn.Sequential(*mods)
    return model


def _plain_convolution(model: GripCNN) -> GripCNN:
    """The same network with its GroupedConv2d replaced by an ``nn.Conv2d`` of the same weights."""
    k = next(i for i, m in enumerate(model.features) if isinstance(m, GroupedConv2d))
    ours = model.features[k]
    model.features[k] = torch.nn.Conv2d(ours.in_channels, ours.out_channels, ours.kernel_size, groups=ours.groups)
    model.features[k].load_state_dict(ours.state_dict())
    return model


def _twins(code: str, change) -> tuple[GripCNN, GripCNN]:
    """GripCNN(code) and ``change`` of it, from the same initial weights."""
    torch.manual_seed(0)
    ours = GripCNN(code)
    torch.manual_seed(0)
    return ours, change(GripCNN(code))


def _max_weight_difference(a: GripCNN, b: GripCNN, X: np.ndarray, y: np.ndarray) -> float:
    """The largest difference between the two networks' weights after the same training on X, y."""
    for net in (a, b):
        fit_classifier(net, X, y, TrainSettings(epochs=2, batch_size=32, lr=0.05), seed=0)
    return max((p - q).abs().max().item() for p, q in zip(a.state_dict().values(), b.state_dict().values()))


def _trained_alike(a: GripCNN, b: GripCNN, X: np.ndarray, y: np.ndarray) -> bool:
    """Whether the two networks have exactly the same weights after the same training on X, y."""
    return _max_weight_difference(a, b, X, y) == 0.0


def _random_set(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(96, 1, 36, 48)).astype(np.float32), rng.integers(0, 4, 96)


@pytest.mark.parametrize("code", ["21RMN", "22RMN", "11TMN", "22RML"])
def test_max_pooling_before_the_activation_trains_bit_for_bit_as_after_it(code):
    """GripCNN pools before a max pooling's activation (faster): outputs, feature maps and the
    weights after training equal the textbook order's exactly."""
    X, y = _random_set(0)
    ours, textbook = _twins(code, _activation_first)
    assert [type(m) for m in ours.features] != [type(m) for m in textbook.features]  # the orders differ
    x = torch.from_numpy(X[:4])
    assert torch.equal(ours(x), textbook(x))
    assert torch.equal(ours.feature_maps(x), textbook.feature_maps(x))
    assert (ours.feature_maps(x) >= 0).all() if code[2] == "R" else True  # after the activation
    assert _trained_alike(ours, textbook, X, y)


def test_grouped_convolution_has_the_gradients_of_nn_conv2d():
    """GroupedConv2d's own backward: numerically right (gradcheck in float64), in float32 the
    gradients of ``nn.Conv2d`` to rounding (its input gradient sums the same products in another
    order: bit for bit on some CPUs, within about 1e-7 of the values on others), and the two-layer
    CNN trained with it ends with ``nn.Conv2d``'s weights to rounding."""
    conv = GroupedConv2d(3, 6, 3, groups=3).double()
    x = torch.randn(2, 3, 7, 8, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda a, w, b: _GroupedConvFunction.apply(a, w, b, 3), (x, conv.weight, conv.bias))
    with pytest.raises(ValueError, match="one input channel per group"):
        GroupedConv2d(4, 8, 3, groups=2)
    torch.manual_seed(0)  # the two-layer CNN's second layer, float32, a batch of 32
    ours = GroupedConv2d(5, 25, 5, groups=5)
    plain = torch.nn.Conv2d(5, 25, 5, groups=5)
    plain.load_state_dict(ours.state_dict())
    x = torch.randn(32, 5, 16, 22, requires_grad=True)
    g = torch.randn(32, 25, 12, 18)
    got = torch.autograd.grad(ours(x), (x, ours.weight, ours.bias), g)
    want = torch.autograd.grad(plain(x), (x, plain.weight, plain.bias), g)
    for a, b in zip(got, want):
        assert torch.allclose(a, b, rtol=1e-5, atol=1e-5 * b.abs().max().item())
    X, y = _random_set(1)
    ours_net, plain_net = _twins("21RMN", _plain_convolution)
    assert type(plain_net.features[2]) is torch.nn.Conv2d and isinstance(ours_net.features[2], GroupedConv2d)
    assert _max_weight_difference(ours_net, plain_net, X, y) < 1e-5  # 9e-8 at most seen; the weights are ~0.1
    ours_net.load_state_dict(plain_net.state_dict())  # the same parameters load either way ...
    with torch.no_grad():  # ... and evaluation takes nn.Conv2d's own path: the same outputs, bit for bit
        assert torch.equal(ours_net(torch.from_numpy(X[:4])), plain_net(torch.from_numpy(X[:4])))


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


def test_preprocess_crops_the_centre_to_the_aspect():
    """A 4:3 image (48 x 36 cols x rows) padded on both sides, or above and below, with other
    pixels: the centred crop cuts the padding off, so the result is the unpadded image's."""
    rng = np.random.default_rng(1)
    core = rng.integers(0, 255, (72, 96, 3), dtype=np.uint8)
    wide = np.concatenate([np.zeros((72, 20, 3), np.uint8), core, np.full((72, 20, 3), 255, np.uint8)], axis=1)
    tall = np.concatenate([np.zeros((16, 96, 3), np.uint8), core, np.full((16, 96, 3), 255, np.uint8)], axis=0)
    p = Preprocess(size=(36, 48))
    for padded in (wide, tall):
        np.testing.assert_array_equal(p(padded), p(core))
    assert not np.array_equal(Preprocess(size=(36, 48), crop_to_aspect=False)(wide), p(core))


def test_each_dataset_s_input_size():
    """COIL-100 at 32 x 32 (3.3.1), the ALOI-like turntable data at 36 x 48 rows x columns (3.4.1)."""
    from visgrasp_lite.grip.preprocess import preprocess_for

    assert preprocess_for("coil100").size == (32, 32)
    assert preprocess_for("aloi").size == preprocess_for("synthetic-turntable").size == (36, 48)


def test_training_is_deterministic():
    x = np.random.default_rng(0).normal(size=(16, 1, 36, 48)).astype(np.float32)
    y = np.arange(16) % 4
    outs = []
    for _ in range(2):
        torch.manual_seed(3)
        m = GripCNN("21RMN")
        fit_classifier(m, x, y, TrainSettings(epochs=2, batch_size=4), seed=3)
        outs.append(m(torch.from_numpy(x)).detach())
    assert torch.equal(outs[0], outs[1])


@pytest.fixture(scope="module")
def smoke_run(smoke):
    return smoke["cnn-cv"]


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


def test_cnn_cv_record_agrees_with_its_runs(smoke_run):
    """The summaries are what the runs give: the mean accuracy is the mean of the runs and, with
    equal test folds, the confusion matrix's diagonal share; the chance levels are the test
    objects' grip shares; the mean of WOC and BOC is their mean."""
    rec, out = smoke_run
    ds, res = out.artifacts["dataset"], out.artifacts["results"]
    for code in ("11RMN", "21RMN"):
        m = rec.metrics[code]
        for cv in ("woc", "boc"):
            runs = res[cv][code].frame()["accuracy"]
            assert m[cv]["accuracy_mean"] == pytest.approx(runs.mean())
            assert m[cv]["runs"] == len(runs) == m["protocol"]["folds"] * m["protocol"]["inits"]
            assert set(m[cv]["per_class"]) == set(ds.classes)
        cm = res["woc"][code].confusion
        assert 100 * np.trace(cm) / cm.sum() == pytest.approx(m["woc"]["accuracy_mean"])
        assert m["mean_woc_boc"] == pytest.approx((m["woc"]["accuracy_mean"] + m["boc"]["accuracy_mean"]) / 2)
        assert set(m["latency_ms"]) == {"preprocess", "features", "classify", "total"}
    assert {"cv", "layers", "interaction"} <= set(rec.metrics["anova"])
    boc = out.artifacts["splits"]["boc"]
    f0 = boc.folds[0]
    objs = np.unique(ds.object_ids[f0.test])
    labs = [ds.object_labels()[o] for o in objs]
    first = res["boc"]["21RMN"].rows[0]["chance"]
    assert first == {g: pytest.approx(100 * labs.count(k) / len(labs)) for k, g in enumerate(ds.classes)}


def _separable(n: int, seed: int):
    """Four classes, each a bright patch in its own quadrant of noise: any working classifier
    separates them."""
    rng = np.random.default_rng(seed)
    y = rng.integers(0, 4, n)
    X = rng.normal(0, 0.3, (n, 1, 36, 48)).astype(np.float32)
    for i, k in enumerate(y):
        r, c = divmod(int(k), 2)
        X[i, 0, r * 18 + 4:r * 18 + 14, c * 24 + 6:c * 24 + 18] += 2.0
    return X, y


@pytest.mark.parametrize("code", ["11RMN", "21RMN"])
def test_grip_cnn_beats_chance_by_far_on_separable_data(code):
    X, y = _separable(400, 0)
    Xt, yt = _separable(200, 1)
    torch.manual_seed(0)
    model = GripCNN(code)
    fit_classifier(model, X, y, TrainSettings(epochs=5, batch_size=32, lr=0.05), seed=0)
    assert (predict_proba(model, Xt).argmax(1) == yt).mean() > 0.9  # chance: 0.25


def test_coil100_one_layer_network_has_15_filters():
    cnn = get_config("fast").cnn
    assert network("11RMN", "coil100", cnn, (32, 32), 4).features[0].out_channels == 15  # Fig 3.4
    assert network("21RMN", "coil100", cnn, (32, 32), 4).features[0].out_channels == 5
    assert network("11RMN", "synthetic-turntable", cnn, (36, 48), 4).features[0].out_channels == 5  # 3.4.1


def test_per_grip_accuracy_is_each_grip_s_recall_as_scikit_learn_computes_it():
    from sklearn.metrics import recall_score

    from visgrasp_lite.grip.metrics import per_class_accuracy

    y_true = np.array([0, 0, 0, 1, 1, 2, 2, 2, 2])
    y_pred = np.array([0, 1, 0, 1, 2, 2, 2, 0, 2])
    got = per_class_accuracy(y_true, y_pred, ("pinch", "tripod", "palmar", "pronated"))
    want = recall_score(y_true, y_pred, labels=[0, 1, 2], average=None)
    assert [got[g] for g in ("pinch", "tripod", "palmar")] == pytest.approx(want)
    assert got["pinch"] == pytest.approx(2 / 3) and np.isnan(got["pronated"])  # absent from the test set


def test_paired_t_is_scipy_s_with_the_second_method_first():
    """The post-hoc test (3.4.5): t > 0 when the second architecture's fold means are higher."""
    from scipy.stats import ttest_rel

    from visgrasp_lite.grip.protocol import CVResult
    from visgrasp_lite.grip.stats import paired_t

    def result(accs):
        return CVResult("x", "between_object", ("a", "b"), [{"fold": f, "init": 0, "accuracy": a}
                                                            for f, a in enumerate(accs)])

    one, two = [0.50, 0.55, 0.60, 0.52], [0.58, 0.61, 0.66, 0.55]
    got = paired_t(result(one), result(two))
    want = ttest_rel(two, one)
    assert got["t"] == pytest.approx(want.statistic) and got["t"] > 0
    assert got["p"] == pytest.approx(want.pvalue) and got["df"] == 3
    assert np.isnan(paired_t(result([0.5]), result([0.6]))["p"])  # one fold: no test
