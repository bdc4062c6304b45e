import pytest

from visgrasp_lite.config import PROFILES, get_config, profile_name


def test_profile_from_environment(monkeypatch):
    monkeypatch.setenv("VISGRASP_PROFILE", "full")
    assert profile_name() == "full"
    assert get_config().profile == "full"
    monkeypatch.delenv("VISGRASP_PROFILE")
    assert profile_name() == "fast"


def test_explicit_profile_wins(monkeypatch):
    monkeypatch.setenv("VISGRASP_PROFILE", "full")
    assert get_config("smoke").profile == "smoke"


def test_unknown_profile_is_an_error(monkeypatch):
    monkeypatch.setenv("VISGRASP_PROFILE", "huge")
    with pytest.raises(ValueError, match="VISGRASP_PROFILE"):
        get_config()


def test_profiles_grow_and_full_is_thesis_size():
    sizes = [get_config(p) for p in PROFILES]
    assert [c.turntable.n_views for c in sizes] == sorted(c.turntable.n_views for c in sizes)
    full = get_config("full")
    assert full.turntable.n_views == 72  # 5-degree steps as ALOI and COIL-100
    assert (full.cnn.folds, full.cnn.inits) == (10, 10)  # the thesis's 10 x 10 stability analysis


def test_seed_from_environment(monkeypatch):
    monkeypatch.setenv("VISGRASP_SEED", "17")
    assert get_config("smoke").seed == 17
    monkeypatch.setenv("VISGRASP_SEED", "x")
    with pytest.raises(ValueError):
        get_config("smoke")
    assert get_config("smoke", seed=3).seed == 3
