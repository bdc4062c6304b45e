from pathlib import Path

import pytest

from visgrasp_lite.config import PROFILES, get_config, profile_name


def test_profile_from_environment(monkeypatch):
    monkeypatch.setenv("VISGRASP_PROFILE", "full")
    assert profile_name() == "full"
    assert get_config().profile == "full"
    monkeypatch.setenv("VISGRASP_PROFILE", " Smoke\n")  # as a shell or a .env file may leave it
    assert profile_name() == "smoke"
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


def test_differences_table_is_generated_from_the_config():
    from visgrasp_lite import config as config_module
    from visgrasp_lite.config import THESIS_SETTINGS, differences

    d = differences(("cnn", "transfer"))
    assert d.loc["cnn.folds", "thesis"] == 10 and d.loc["cnn.folds", "fast"] == 3
    assert "cnn.filters" not in d.index  # five filters everywhere, as the thesis
    assert d.loc["cnn.lr", "thesis"].startswith("not stated")
    assert d.loc["transfer.lr", "thesis"] == 0.2 and "pretrained backbone" in d.index
    assert "fcrn.lr" not in d.index  # only the sections asked for
    for key in THESIS_SETTINGS:  # every referenced setting exists in the config
        config_module._lookup(get_config("fast").to_dict(), key)


def test_a_setting_every_profile_shares_with_the_thesis_is_not_listed(monkeypatch):
    from visgrasp_lite import config as config_module
    from visgrasp_lite.config import ThesisSetting, differences

    assert {get_config(p).cnn.batch_size for p in PROFILES} == {64}
    monkeypatch.setitem(config_module.THESIS_SETTINGS, "cnn.batch_size", ThesisSetting(64, "test"))
    assert "cnn.batch_size" not in differences(("cnn",)).index
    monkeypatch.setitem(config_module.THESIS_SETTINGS, "cnn.batch_size", ThesisSetting(50, "test"))
    row = differences(("cnn",)).loc["cnn.batch_size"]
    assert (row["thesis"], row["smoke"], row["fast"], row["full"]) == (50, 64, 64, 64)


def test_coverage_lists_every_part_and_the_readme_matches():
    from visgrasp_lite import coverage

    items = coverage.collect(get_config("fast"))
    refs = {i.ref for i in items}
    assert {"Table 3.3", "Table 4.1", "Fig 3.16 A-D", "Fig 4.7", "Table 5.2", "3.7.5 lateral grip"} <= refs
    assert {i.status for i in items} <= set(coverage.STATUSES)
    assert [i.status for i in items if i.ref == "Fig 4.7"] == ["not reproduced"]
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = readme.split(coverage.README_START)[1].split(coverage.README_END)[0].strip()
    assert block == coverage.markdown(get_config("fast")), "README list is stale: python -m visgrasp_lite.coverage README.md"


def test_readmes_profile_table_matches_the_config():
    """The README's table of profiles is written by hand: every size it gives is the config's."""
    import re

    from visgrasp_lite.data.shapes import FAMILIES

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    rows = {m.group(1): m.group(2) for m in re.finditer(r"^\| `(smoke|fast|full)` \|[^|]*\|(.*)\|\s*$", readme, re.M)}
    assert set(rows) == set(PROFILES), f"README's profile table lists {sorted(rows)}"
    nf = len(FAMILIES)
    for name, cells in rows.items():
        c = get_config(name)
        turntable, scenes = (s.strip() for s in cells.split("|"))
        tt = re.match(r"(\d+)(?: families)? x (\d+) objects x (\d+) views.*, (\d+) px$", turntable)
        sc = re.match(r"(\d+) x (\d+)(?: objects)? x (\d+) views, (\d+)x(\d+)$", scenes)
        assert tt and sc, f"{name}: cannot read {turntable!r} / {scenes!r}"
        assert tuple(map(int, tt.groups())) == (nf, c.turntable.objects_per_family, c.turntable.n_views,
                                                c.turntable.image_size), f"README's {name} turntable: {turntable!r}"
        assert tuple(map(int, sc.groups())) == (nf, c.scenes.objects_per_family, c.scenes.views_per_object,
                                                c.scenes.width, c.scenes.height), f"README's {name} scenes: {scenes!r}"


def test_the_whole_table_lists_every_fixed_difference_and_a_part_only_its_own():
    from visgrasp_lite.config import FIXED_DIFFERENCES, differences

    every = differences()
    assert all(name in every.index for _, name, *_ in FIXED_DIFFERENCES)
    cnn = differences(("cnn",))
    for concerns, name, *_ in FIXED_DIFFERENCES:
        assert (name in cnn.index) == ("cnn" in concerns)
