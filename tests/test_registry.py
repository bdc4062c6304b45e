"""The registry: declared parameters, explicit dataset names, record file names, and
dependencies that are reused only when everything matches."""

from __future__ import annotations

import json

import pytest

from visgrasp_lite import registry
from visgrasp_lite.config import get_config
from visgrasp_lite.registry import Outcome, Param, ParamError
from visgrasp_lite.results import ResultRecord

CALLS: list[dict] = []


@pytest.fixture
def toy():
    """Two toy experiments: ``toy-base`` counts its runs, ``toy-user`` requires it."""
    @registry.experiment("toy-base", "a toy", datasets=("synthetic-turntable", "cornell"),
                         params=(Param("k", int, 3, "a number"), Param("tag", str, None, "output only",
                                                                        affects_results=False)))
    def toy_base(ctx, k=3, tag=None):
        CALLS.append({"k": k, "dataset": ctx.dataset})
        return Outcome(metrics={"k2": k * k, "seed": ctx.config.seed}, data_fingerprint="fp-" + ctx.dataset)

    @registry.experiment("toy-user", "uses toy-base", datasets=("synthetic-turntable",))
    def toy_user(ctx):
        rec = ctx.require("toy-base", fingerprint="fp-synthetic-turntable", k=4)
        return Outcome(metrics={"from_base": rec.metrics["k2"]})

    CALLS.clear()
    yield
    registry._REGISTRY.pop("toy-base")
    registry._REGISTRY.pop("toy-user")


def test_parameters_convert_from_text_and_python():
    p = Param("m", "ints", None)
    assert p.convert("1,5") == (1, 5) and p.convert("[1, 5, 10]") == (1, 5, 10) and p.convert(5) == (5,)
    assert Param("b", bool, False).convert("yes") is True and Param("b", bool, False).convert(0) is False
    assert Param("s", "strs", None, choices=("image", "shape")).convert("image,shape") == ("image", "shape")
    for bad, value in ((Param("b", bool), "maybe"), (Param("n", int), "2.5"), (Param("n", int), 2.5),
                       (Param("s", "strs", choices=("a",)), "b"), (Param("m", "ints"), "")):
        with pytest.raises(ParamError):
            bad.convert(value)


def test_unknown_parameter_lists_the_accepted_ones(toy):
    with pytest.raises(ParamError, match=r"toy-base has no parameter 'kk'; accepted: k \(int, default 3\)"):
        registry.run("toy-base", profile="smoke", save=False, progress=False, kk=1)
    for name in ("seed", "out", "config", "save"):  # the runner's own arguments are no parameters either
        with pytest.raises(ParamError, match=f"no parameter '{name}'"):
            registry.run("toy-base", profile="smoke", save=False, progress=False, params={name: "1"})


def test_dataset_names_and_the_synthetic_default(toy, tmp_path):
    rec, _ = registry.run("toy-base", profile="smoke", dataset="synthetic", out=tmp_path, progress=False)
    assert rec.dataset == "synthetic-turntable"
    with pytest.raises(ValueError, match="runs on synthetic-turntable, cornell"):
        registry.run("toy-base", profile="smoke", dataset="coil100", save=False)


def test_file_names_carry_non_default_results_parameters(toy, tmp_path):
    a, _ = registry.run("toy-base", profile="smoke", out=tmp_path, progress=False)
    b, _ = registry.run("toy-base", profile="smoke", out=tmp_path, progress=False, k="7", tag="x")
    assert a.filename == "toy-base__synthetic-turntable__smoke.json"
    assert b.filename == "toy-base__synthetic-turntable__smoke__k=7.json"  # tag does not change results
    assert (tmp_path / a.filename).exists() and (tmp_path / b.filename).exists()
    assert b.params == {"k": 7} and b.config["params"] == {"k": 7, "tag": "x"} and b.metrics["k2"] == 49


def _other_kernels() -> dict[str, str]:
    """CPU kernels other than this machine's (AVX-512 / SkylakeX on an AVX2 machine, AVX2 /
    Haswell on an AVX-512 one), so that the tests below mean the same on every CPU."""
    from visgrasp_lite.devices import cpu_kernels

    here = cpu_kernels()
    return ({"torch_isa": "AVX2", "blas": "openblas Haswell"} if here.get("torch_isa") == "AVX512"
            else {"torch_isa": "AVX512", "blas": "openblas SkylakeX"})


def test_a_dependency_is_reused_only_when_everything_matches(toy, tmp_path):
    cfg = get_config("smoke", seed=2)
    first, _ = registry.run("toy-user", config=cfg, out=tmp_path, progress=False)
    assert first.depends_on[0]["reused"] is False and first.metrics["from_base"] == 16 and len(CALLS) == 1
    again, _ = registry.run("toy-user", config=cfg, out=tmp_path, progress=False)
    dep = again.depends_on[0]
    assert dep["reused"] is True and dep["file"] == "toy-base__synthetic-turntable__smoke__k=4__seed=2.json"
    assert len(CALLS) == 1  # not run again
    other_seed, _ = registry.run("toy-user", config=get_config("smoke", seed=3), out=tmp_path, progress=False)
    assert other_seed.depends_on[0]["reused"] is False and len(CALLS) == 2  # another file, so computed
    stored = tmp_path / other_seed.depends_on[0]["file"]
    for field, value, why in (("code", "another", "another code version"),
                              ("data_fingerprint", "fp-other", "other data"), ("seed", 4, "seed 4, not 3"),
                              ("threads", 99, "99 torch threads"),
                              ("device", {"device": "cpu", "name": "another CPU", **_other_kernels()},
                               "made on CPU kernels"),
                              ("config", {"profile": "fast"}, "another config")):
        data = json.loads(stored.read_text())
        data[field] = value
        stored.write_text(json.dumps(data))
        rec, _ = registry.run("toy-user", config=get_config("smoke", seed=3), out=tmp_path, progress=False)
        assert rec.depends_on[0]["reused"] is False and why in rec.depends_on[0]["why_not_reused"]
    assert ResultRecord.load(stored).code not in ("another", "")  # rewritten by the run


def test_a_stored_records_provenance_says_what_differs_from_this_build(toy, tmp_path):
    """registry.provenance: what a chapter prints beside a committed record; each sentence turns
    when the code, the CPU's kernels or the data differ from this build's."""
    from dataclasses import replace

    from visgrasp_lite.devices import cpu_kernels

    rec, _ = registry.run("toy-base", profile="smoke", out=tmp_path, progress=False)
    if rec.device.get("device") != "cpu":
        pytest.skip("the toy ran on a GPU")
    assert cpu_kernels(rec.device) == cpu_kernels() and cpu_kernels()
    lines = registry.provenance(rec, rec.data_fingerprint)
    assert lines == ["made with the code of this build", "made on this build's CPU kernels",
                     "read the same data as this build"]
    other = replace(rec, code="0123", data_fingerprint="fp-other",
                    device={**rec.device, **_other_kernels()})
    code, kernels, data = registry.provenance(other, rec.data_fingerprint)
    assert code.startswith("made with other code (0123)") and "rerun its command" in code
    assert kernels.startswith("made on other CPU kernels") and _other_kernels()["torch_isa"] in kernels
    assert data.startswith("read other data (fp-other)")
    old = replace(rec, device={"device": "cpu", "name": "x86_64"})  # made before records named their kernels
    assert registry.provenance(old)[1:] == ["its record does not name its CPU's kernels"]
    gpu = replace(rec, device={"device": "cuda:0", "name": "NVIDIA H100"})
    assert cpu_kernels(gpu.device) == {} and "made on NVIDIA H100" in registry.provenance(gpu)[1]


def test_every_part_lists_its_experiments():
    names = set(registry.available())
    assert {"dataset-summary", "cnn-cv", "sift-vs-cnn", "transfer", "realtime", "control", "fcrn",
            "fcrn-recipe"} <= names
    assert "predict-grasp" in registry.commands()
