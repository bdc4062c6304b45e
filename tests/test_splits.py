import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from visgrasp_lite.data import splits
from visgrasp_lite.data.splits import Fold, LeakageError, Splits, check_fold


def test_within_object_tests_new_views_of_known_objects(tiny_turntable):
    s = splits.within_object(tiny_turntable, k=3, seed=0)
    assert len(s) == 3
    test_all = np.concatenate([f.test for f in s])
    assert sorted(test_all) == list(range(len(tiny_turntable)))  # every image tested once
    for f in s:
        assert set(tiny_turntable.object_ids[f.test]) == set(tiny_turntable.objects)


def test_between_object_never_shares_an_object(tiny_turntable):
    s = splits.between_object(tiny_turntable, k=2, seed=1)
    for f in s:
        assert not set(tiny_turntable.object_ids[f.train]) & set(tiny_turntable.object_ids[f.test])
        # stratified: every grip class is in every test fold
        assert set(tiny_turntable.labels[f.test]) == set(tiny_turntable.labels)


def _objects_dataset(per_class: list[int], views: int = 3):
    from visgrasp_lite.data.base import GraspDataset

    obj_labels = np.concatenate([[c] * n for c, n in enumerate(per_class)])
    obj = np.repeat(np.arange(len(obj_labels)), views)
    return GraspDataset("t", np.zeros((len(obj), 2, 2, 3), np.uint8), obj_labels[obj], ("a", "b", "c", "d"),
                        obj, np.tile(np.linspace(0, 360, views, endpoint=False), len(obj_labels)),
                        np.arange(len(obj)).astype(str))


@given(st.integers(0, 10_000), st.integers(2, 4), st.lists(st.integers(0, 5), min_size=4, max_size=4))
@settings(max_examples=25, deadline=None)
def test_between_object_folds_never_leak_for_any_seed(seed, k, extra):
    """Every generated case is split (each grip has at least k objects): no example is skipped."""
    ds = _objects_dataset([k + e for e in extra])
    s = splits.between_object(ds, k=k, seed=seed)
    assert len(s) == k
    tested = np.concatenate([np.unique(ds.object_ids[f.test]) for f in s])
    assert sorted(tested) == sorted(ds.objects)  # every object is tested exactly once
    for f in s:
        assert not np.intersect1d(ds.object_ids[f.train], ds.object_ids[f.test]).size
        assert set(ds.labels[f.test]) == set(range(4))  # stratified: every grip in every test fold


def test_a_grip_with_fewer_objects_than_folds_is_refused():
    with pytest.raises(ValueError, match="fewer than the 3 between-object folds"):
        splits.between_object(_objects_dataset([3, 3, 2, 3]), k=3, seed=0)
    with pytest.raises(ValueError, match="cannot hold one out"):
        splits.between_object(_objects_dataset([3, 1, 3, 3]), k=3, seed=0, test_fraction=0.1)


@given(st.integers(0, 10_000), st.floats(0.05, 1.0), st.lists(st.integers(2, 5), min_size=4, max_size=4))
@settings(max_examples=25, deadline=None)
def test_thesis_style_between_object_folds_leave_every_grip_an_object_to_train_on(seed, fraction, per_class):
    """However large the fraction, each grip keeps at least one object in training and tests at
    least one (the thesis's 10 % per class, rounded, between those bounds)."""
    ds = _objects_dataset(per_class)
    for f in splits.between_object(ds, k=3, seed=seed, test_fraction=fraction):
        for c, n in enumerate(per_class):
            n_test = len(np.unique(ds.object_ids[f.test][ds.labels[f.test] == c]))
            assert n_test == min(n - 1, max(1, round(fraction * n)))
            assert len(np.unique(ds.object_ids[f.train][ds.labels[f.train] == c])) == n - n_test


def test_object_wise_folds_follow_the_seed(tiny_scenes):
    """The objects are shuffled by the seed before they are grouped into folds: the same seed,
    the same folds; another seed, other folds (each keeping an object's images together)."""
    a, b = splits.object_wise(tiny_scenes, k=5, seed=0), splits.object_wise(tiny_scenes, k=5, seed=0)
    assert all(np.array_equal(x.test, y.test) for x, y in zip(a, b))
    others = [splits.object_wise(tiny_scenes, k=5, seed=s) for s in (1, 2, 3)]
    assert any(not np.array_equal(x.test, y.test) for o in others for x, y in zip(a, o))


def test_head_keeps_seed_and_parameters(tiny_turntable):
    s = splits.between_object(tiny_turntable, k=2, seed=9, test_fraction=0.1)
    h = s.head(1)
    assert len(h) == 1 and h.seed == 9 and h.kind == s.kind and h.dataset_fingerprint == s.dataset_fingerprint
    assert h.params["test_fraction"] == 0.1 and h.params["evaluated"] == 1
    assert np.array_equal(h.folds[0].test, s.folds[0].test)
    assert len(s.head(0)) == 1  # at least one fold


def test_between_shape_keeps_families_apart(tiny_turntable):
    s = splits.between_shape(tiny_turntable, seed=0)
    assert len(s) == 2
    for f in s:
        assert not set(tiny_turntable.families[f.train]) & set(tiny_turntable.families[f.test])
        frac = len(set(tiny_turntable.object_ids[f.test])) / len(tiny_turntable.objects)
        assert 0.15 <= frac <= 0.35
    assert set(tiny_turntable.families[s.folds[0].test]) != set(tiny_turntable.families[s.folds[1].test])


def test_image_and_object_wise(tiny_scenes):
    img = splits.image_wise(tiny_scenes, k=5, seed=0)
    obj = splits.object_wise(tiny_scenes, k=5, seed=0)
    for f in obj:
        assert not np.intersect1d(tiny_scenes.object_ids[f.train], tiny_scenes.object_ids[f.test]).size
    shared = sum(np.intersect1d(tiny_scenes.object_ids[f.train], tiny_scenes.object_ids[f.test]).size for f in img)
    assert shared > 0  # image-wise folds do put views of one object on both sides


def test_splits_are_deterministic_and_reload(tiny_turntable, tmp_path):
    a = splits.between_object(tiny_turntable, k=2, seed=7)
    b = splits.between_object(tiny_turntable, k=2, seed=7)
    c = splits.between_object(tiny_turntable, k=2, seed=8)
    assert all((x.test == y.test).all() for x, y in zip(a, b))
    assert any(not np.array_equal(x.test, y.test) for x, y in zip(a, c))
    path = a.save(tmp_path / "boc.json")
    back = Splits.load(path, tiny_turntable)
    assert all((x.train == y.train).all() and (x.test == y.test).all() for x, y in zip(a, back))
    with pytest.raises(ValueError, match="other data"):
        Splits.load(path, tiny_turntable.subset(np.arange(10)))


def test_leakage_checks_raise(tiny_turntable):
    ds = tiny_turntable
    o = ds.objects[0]
    leaky = Fold("between_object", 0, np.flatnonzero(ds.object_ids != ds.objects[1]),
                 np.flatnonzero(ds.object_ids == o))
    with pytest.raises(LeakageError, match="in both train and test"):
        check_fold(ds, leaky)
    with pytest.raises(LeakageError, match="images in both"):
        check_fold(ds, Fold("image", 0, np.arange(10), np.arange(5, 15)))
    with pytest.raises(LeakageError, match="no training views"):
        check_fold(ds, Fold("within_object", 0, np.flatnonzero(ds.object_ids != o), np.flatnonzero(ds.object_ids == o)))
    twin = ds.subset(np.concatenate([np.arange(len(ds)), np.flatnonzero(ds.object_ids == o)[:1]]))
    with pytest.raises(LeakageError, match=f"object {o} has the same view in train and test"):  # a view twice
        check_fold(twin, Fold("within_object", 0, np.arange(len(ds)), np.array([len(ds)])))
    fam = ds.families[0]
    idx = np.flatnonzero(ds.families == fam)
    with pytest.raises(LeakageError, match="shape families"):
        check_fold(ds, Fold("between_shape", 0, np.setdiff1d(np.arange(len(ds)), idx[:1]), idx[:1]))


def test_object_wise_needs_object_ids(tiny_scenes):
    ds = tiny_scenes.subset(np.arange(len(tiny_scenes)))
    ds.object_ids = np.full(len(ds), -1)
    with pytest.raises(ValueError, match="object table"):
        splits.object_wise(ds)


def test_thesis_style_random_folds(tiny_turntable):
    ds = tiny_turntable
    woc = splits.within_object(ds, k=4, seed=0, test_fraction=0.2)
    boc = splits.between_object(ds, k=4, seed=0, test_fraction=0.1)
    assert len(woc) == len(boc) == 4
    for f in woc:  # one of six views per object in test
        assert len(f.test) == len(ds.objects)
    for f in boc:
        test_objs = np.unique(ds.object_ids[f.test])
        assert len(test_objs) == len(set(ds.labels))  # one object per grip (10 % rounds up to one)
        assert not np.intersect1d(ds.object_ids[f.train], test_objs).size
    assert any(not np.array_equal(a.test, b.test) for a, b in zip(boc.folds, boc.folds[1:]))
