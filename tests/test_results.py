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


def test_a_cpu_record_says_which_kernels_made_it():
    """The CPU's model, torch's instruction set and OpenBLAS's kernel go into every CPU record and its line:
    the same code and data have trained to other numbers on another CPU."""
    import dataclasses

    import torch

    from visgrasp_lite.devices import describe as describe_device

    dev = describe_device()
    assert dev["device"] == "cpu" and dev["name"]
    assert dev["torch_isa"] == torch.backends.cpu.get_cpu_capability()
    rec = dataclasses.replace(_record(), device=dev)
    assert f"on {dev['name']} (torch {dev['torch_isa']}" in describe(rec)
    old = dataclasses.replace(_record(), device={"device": "cpu", "name": "x86_64"})  # a record made before
    assert "x86_64" not in describe(old) and "torch " not in describe(old)


def test_openblass_kernel_is_read_from_the_running_library():
    """Forcing OpenBLAS's kernel (OPENBLAS_CORETYPE) shows in the record's CPU facts, so a record says the kernel
    its numpy products ran on, not what the CPU would pick."""
    import os
    import subprocess
    import sys

    code = "from visgrasp_lite.devices import cpu_facts; print(cpu_facts().get('blas', ''))"
    env = {**os.environ, "OPENBLAS_CORETYPE": "Prescott"}
    forced = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    default = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    if not default.strip():
        pytest.skip("threadpoolctl reads no BLAS here")
    assert forced != default, (forced, default)


def test_the_code_fingerprint_changes_with_a_file_s_contents_or_its_name(tmp_path):
    """A record's ``code`` names the code that made it: renaming or editing a module gives
    another value; the same files, or a change to a file that is not code, give the same one."""
    from visgrasp_lite.hashing import fingerprint, source_fingerprint

    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    (pkg / "notes.txt").write_text("not code")
    base = source_fingerprint(pkg)
    assert source_fingerprint(pkg) == base and len(base) == 16
    (pkg / "notes.txt").write_text("still not code")
    assert source_fingerprint(pkg) == base
    (pkg / "sub" / "b.py").rename(pkg / "sub" / "c.py")
    renamed = source_fingerprint(pkg)
    assert renamed != base
    (pkg / "sub" / "c.py").write_text("y = 3\n")
    assert source_fingerprint(pkg) not in (base, renamed)
    assert fingerprint({"a": 1, "b": 2}) == fingerprint({"b": 2, "a": 1}) != fingerprint({"a": 1, "b": 3})
