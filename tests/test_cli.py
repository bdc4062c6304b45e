import json
import subprocess
import sys


from visgrasp_lite.cli import main

from .conftest import COIL_DIR, CORNELL_DIR, needs_coil, needs_cornell


def _run(*args):
    return subprocess.run([sys.executable, "-m", "visgrasp_lite.cli", *args], capture_output=True, text=True,
                          timeout=300)


def _main(capsys, *args):
    """``visgrasp ARGS`` in this process (a subprocess costs seconds of imports): exit code, stdout, stderr."""
    capsys.readouterr()
    try:
        code = main(list(args))
    except SystemExit as e:  # argparse's --help and usage errors
        code = 0 if e.code is None else (e.code if isinstance(e.code, int) else 1)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_help_texts(capsys):
    out = _run("--help")  # the installed entry point, once
    assert out.returncode == 0, out.stderr
    assert "usage: visgrasp" in out.stdout and "predict-grasp" in out.stdout  # the parts' commands are found
    for args in (["run", "--help"], ["data", "check", "--help"]):
        code, stdout, stderr = _main(capsys, *args)
        assert code == 0, stderr
        assert "usage: visgrasp" in stdout


def test_info_lists_datasets(monkeypatch, capsys):
    monkeypatch.delenv("VISGRASP_COIL100", raising=False)
    assert main(["info", "--profile", "smoke"]) == 0
    out = capsys.readouterr().out
    assert "profile: smoke" in out and "coil100" in out and "not set" in out


@needs_coil
@needs_cornell
def test_info_finds_the_shared_datasets(capsys):
    assert main(["info", "--data", f"coil100={COIL_DIR}", "--data", f"cornell={CORNELL_DIR}"]) == 0
    out = capsys.readouterr().out
    assert "50 objects, 3568 images" in out
    assert "75 samples" in out


def test_info_reports_a_wrong_layout(tmp_path, capsys):
    assert main(["info", "--data", f"cornell={tmp_path}"]) == 0
    assert "NOT USABLE" in capsys.readouterr().out


def test_bad_data_flag(capsys):
    assert main(["info", "--data", "nonsense"]) == 1
    assert "NAME=PATH" in capsys.readouterr().err


def test_run_lists_and_writes_a_record(tmp_path, capsys):
    assert main(["run", "--list"]) == 0
    assert "dataset-summary" in capsys.readouterr().out
    assert main(["run", "dataset-summary", "--profile", "smoke", "--out", str(tmp_path), "--no-progress"]) == 0
    rec = json.loads((tmp_path / "dataset-summary__synthetic-turntable__smoke.json").read_text())
    assert rec["metrics"]["objects"] == 15 * 3
    assert rec["thesis"]["objects"] == 544
    assert main(["run", "no-such-experiment"]) == 1


def test_parameters_are_declared_checked_and_listed(capsys, tmp_path):
    assert main(["run", "--list"]) == 0
    listing = capsys.readouterr().out
    assert "--param hypotheses (ints, default none)" in listing and "synthetic: synthetic-scenes" in listing
    assert main(["run", "cnn-cv", "--profile", "smoke", "--param", "nope=1"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["visgrasp: error: cnn-cv has no parameter 'nope'; accepted: table33 (bool, default true); "
                   "codes (strs, default none, one of 11TAN, 11RMN, 22TAN, 22RMN, 21RMN, 22RML); "
                   "grips (int, default 4, one of 4, 5)"]
    assert main(["run", "cnn-cv", "--profile", "smoke", "--param", "table33=maybe"]) == 1
    assert "table33" in capsys.readouterr().err
    assert main(["run", "fcrn", "--profile", "smoke", "--param", "split=sideways"]) == 1
    assert "'sideways' is not one of image, object, shape" in capsys.readouterr().err
    assert main(["run", "fcrn", "--profile", "smoke", "--dataset", "coil100"]) == 1
    assert "runs on synthetic-scenes, cornell" in capsys.readouterr().err
    assert main(["run", "cnn-cv", "--param", "novalue"]) == 1
    assert "KEY=VALUE" in capsys.readouterr().err


def test_data_check_wrong_layout_exits_non_zero(tmp_path, capsys):
    code, _, stderr = _main(capsys, "data", "check", "--kind", "coil100", str(tmp_path))
    assert code != 0
    assert "obj{N}__{angle}.png" in stderr


@needs_cornell
def test_data_check_cornell_counts(capsys):
    code, stdout, stderr = _main(capsys, "data", "check", "--kind", "cornell", str(CORNELL_DIR), "--json")
    assert code == 0, stderr
    rep = json.loads(stdout)
    assert rep["images"] == 75 and rep["objects"] == 22
    assert rep["nan_rectangles"] == {"pcd0132cpos.txt": [9, 13], "pcd0165cpos.txt": [9]}
    assert rep["nan_rectangles_skipped"] == 3


@needs_coil
def test_data_check_coil_counts(capsys):
    code, stdout, stderr = _main(capsys, "data", "check", "--kind", "coil100", str(COIL_DIR), "--json")
    assert code == 0, stderr
    rep = json.loads(stdout)
    assert rep["objects"] == 50 and rep["images"] == 3568
    assert rep["missing_views_total"] == 32
    assert rep["missing_views"]["22"] == [120, 190, 195, 275]
    assert rep["resized_objects"] == {"1": 70}
