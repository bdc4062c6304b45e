import json

import pytest

from visgrasp_lite.results import (REQUIRED_FIELDS, ResultRecord, describe, flatten, load_record, record_filename,
                                   side_by_side)


def _record():
    return ResultRecord(experiment="cnn-cv", profile="smoke", dataset="synthetic",
                        metrics={"woc": {"accuracy_mean": 0.9}, "boc": {"accuracy_mean": 0.5}, "extra": 3},
                        thesis={"woc": {"accuracy_mean": 0.8529}, "boc": {"accuracy_mean": 0.7474}},
                        config={"a": 1}, seed=4, data_fingerprint="abc", wall_s=1.5)


def test_round_trip(tmp_path):
    rec = _record()
    path = rec.save(tmp_path)
    data = json.loads(path.read_text())
    assert set(REQUIRED_FIELDS) <= set(data)
    back = ResultRecord.load(path)
    assert back.to_dict() == rec.to_dict()
    assert back.created  # stamped on save
    assert path.name == "cnn-cv__synthetic__smoke__seed=4.json"
    assert load_record("cnn-cv", "synthetic", "smoke", tmp_path, seed=4).metrics == rec.metrics


def test_load_rejects_incomplete_records(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"experiment": "x"}))
    with pytest.raises(ValueError, match="bad.json.*lacks"):
        ResultRecord.load(p)
    p.write_text("{not json")
    with pytest.raises(ValueError, match="not a valid results record"):
        ResultRecord.load(p)


def test_side_by_side_table():
    df = side_by_side(_record())
    assert list(df.columns) == ["thesis", "this run", "difference"]
    assert df.loc["woc.accuracy_mean", "thesis"] == pytest.approx(0.8529)
    assert df.loc["woc.accuracy_mean", "this run"] == pytest.approx(0.9)
    assert df.loc["boc.accuracy_mean", "difference"] == pytest.approx(0.5 - 0.7474)
    assert df.loc["extra", "thesis"] is None or df["thesis"].isna()["extra"]
    only = side_by_side(_record(), only_thesis=True)
    assert "extra" not in only.index
    assert df.attrs["seed"] == 4
    assert "seed 4" in describe(_record())


def test_flatten():
    assert flatten({"a": {"b": 1, "c": {"d": 2}}, "e": 3}) == {"a.b": 1, "a.c.d": 2, "e": 3}


def test_file_names_keep_parameter_variants_apart():
    assert record_filename("fcrn", "synthetic-scenes", "fast") == "fcrn__synthetic-scenes__fast.json"
    a = record_filename("fcrn", "synthetic-scenes", "fast", {"split": ("shape",)})
    b = record_filename("fcrn", "synthetic-scenes", "fast", {"split": ("image",), "hypotheses": (1, 5)})
    assert a == "fcrn__synthetic-scenes__fast__split=shape.json"
    assert b == "fcrn__synthetic-scenes__fast__hypotheses=1-5__split=image.json"
    assert record_filename("x", "d", "p", {"path": "../../etc"}).count("/") == 0
