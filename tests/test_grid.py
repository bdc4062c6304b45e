"""The grid engine: cells serial, in joblib workers and on Dask give the same bits; an
interrupted run resumes from its stored cells; stored cells are data, never pickles; devices."""

import json

import numpy as np
import pytest
import torch

from visgrasp_lite import registry
from visgrasp_lite.devices import describe, resolve_device, to_device, using_device
from visgrasp_lite.grasp.geometry import GraspRectangle
from visgrasp_lite.grid import CellStore, GridOptions, cell_seed, dumps_cell, loads_cell, run_cells, shares

TIMING_WORDS = ("ms", "latency", "seconds", "wall", "fcrn_per_fold")  # the last: "trained here in 1.1 s"


def _no_timings(x):
    """A record's metrics without the measured times (they differ from run to run)."""
    if isinstance(x, dict):
        return {k: _no_timings(v) for k, v in x.items() if not any(w in k for w in TIMING_WORDS)}
    if isinstance(x, list):
        return [_no_timings(v) for v in x]
    return x


def _metrics(rec):
    return _no_timings(json.loads(json.dumps(rec.metrics, default=str)))


# ----------------------------------------------------------------------------- codec


def test_a_cell_survives_the_store_as_it_was():
    value = {"pred": np.arange(200, dtype=np.int64), "small": np.array([[1.5, 2.0]], np.float32),
             "state": {"w": torch.arange(100, dtype=torch.float32).reshape(10, 10)}, "t": (1, "a", None),
             ("boc", 3): [float("nan"), True, 2], "rect": GraspRectangle(np.array([[0., 0], [4, 0], [4, 2], [0, 2]])),
             "names": np.array(["a", 3], dtype=object)}
    back = loads_cell(dumps_cell(value))
    assert np.array_equal(back["pred"], value["pred"]) and back["pred"].dtype == np.int64
    assert back["small"].dtype == np.float32 and back["small"].shape == (1, 2)
    assert torch.equal(back["state"]["w"], value["state"]["w"])
    assert back["t"] == (1, "a", None) and np.isnan(back[("boc", 3)][0]) and back[("boc", 3)][1:] == [True, 2]
    assert isinstance(back["rect"], GraspRectangle) and np.array_equal(back["rect"].points, value["rect"].points)
    assert list(back["names"]) == ["a", 3]


def test_a_stored_cell_cannot_name_a_class_outside_the_package(tmp_path):
    import io

    doc = json.dumps({"__dataclass__": "os:system", "fields": {}}).encode()
    buf = io.BytesIO()
    np.savez(buf, __cell__=np.frombuffer(doc, np.uint8))
    with pytest.raises(ValueError, match="not one of this package's classes"):
        loads_cell(buf.getvalue())
    with pytest.raises(TypeError, match="cannot be stored"):
        dumps_cell({"f": print})


def test_an_unreadable_stored_cell_is_computed_again(tmp_path):
    store = CellStore(tmp_path, {"run": 1})
    store.save(("a", 0), {"x": 1})
    store.path(("a", 0)).write_bytes(b"not an npz")
    with pytest.warns(UserWarning, match="unreadable stored cell"):
        assert store.load(("a", 0)) == (False, None)
    for cut in (0.5, 0.9):  # a truncated file (a full disk, a killed copy) is a zip without its end
        store.save(("a", 0), {"x": 1, "y": np.arange(50)})
        data = store.path(("a", 0)).read_bytes()
        store.path(("a", 0)).write_bytes(data[: int(cut * len(data))])
        with pytest.warns(UserWarning, match="unreadable stored cell"):
            assert store.load(("a", 0)) == (False, None)


def test_a_cell_is_stored_when_another_run_clears_the_folder_while_it_is_written(tmp_path, monkeypatch):
    """Two chapters side by side may run the same experiment: one clears the shared folder when
    its record is written while the other is writing a cell (a fresh clone's CI hit this)."""
    import shutil

    from visgrasp_lite import grid

    store = CellStore(tmp_path, {"run": 1})
    real, removals = grid._write_atomic, []

    def cleared_first(path, data, times=2):
        if len(removals) < times:  # the other run's clear() lands between the mkdir and the write
            removals.append(path.name)
            shutil.rmtree(store.folder)
        return real(path, data)

    monkeypatch.setattr(grid, "_write_atomic", cleared_first)
    assert store.save(("a", 0), {"x": 1}) == store.path(("a", 0))
    assert len(removals) == 2 and store.load(("a", 0)) == (True, {"x": 1})
    removals.clear()
    monkeypatch.setattr(grid, "_write_atomic", lambda path, data: cleared_first(path, data, times=99))
    with pytest.warns(UserWarning, match=r"cell \['b', 1\] not stored"):
        assert store.save(("b", 1), {"x": 2}) is None
    assert len(removals) == 3  # three attempts, then the run goes on


# ----------------------------------------------------------------------------- engine


def _draw(shared, job, threads):
    """A cell that uses the global random streams (seeded per cell) and reports its threads."""
    return {"job": job, "draw": float(np.random.rand()), "torch": float(torch.rand(1)), "threads": threads,
            "torch_threads": torch.get_num_threads(), "offset": shared["offset"]}


def test_cells_are_seeded_by_their_coordinates_and_share_the_threads():
    jobs, coords = [1, 2, 3], [("a", 1), ("a", 2), ("b", 1)]
    one = run_cells(_draw, jobs, coords, seed=0, threads=1, options=GridOptions(workers=1), shared={"offset": 5})
    two = run_cells(_draw, jobs, coords, seed=0, threads=2, options=GridOptions(workers=2), shared={"offset": 5})
    assert [c["draw"] for c in one] == [c["draw"] for c in two] and [c["job"] for c in two] == jobs
    assert len({c["draw"] for c in one}) == 3  # distinct cells, distinct streams
    assert {(c["threads"], c["torch_threads"]) for c in two} == {(1, 1)}
    assert cell_seed(0, ("a", 1)) != cell_seed(1, ("a", 1))
    assert shares(GridOptions(workers=2), 5, 2) == (2, 1) and shares(GridOptions(workers=4), 1, 2) == (1, 2)
    with pytest.raises(ValueError, match="distinct"):
        run_cells(_draw, jobs, [("a",)] * 3, seed=0, threads=1)


def _fails(shared, job, threads):
    raise ValueError(f"job {job} failed")


def test_an_error_in_a_worker_reaches_the_caller():
    with pytest.raises(ValueError, match="job [12] failed"):
        run_cells(_fails, [1, 2], [(1,), (2,)], seed=0, threads=2, options=GridOptions(workers=2))


def test_three_ways_give_the_same_bits(tmp_path):
    """The same smoke grid (cnn-cv's 2 architectures x 3 splits x folds x initialisations) serial,
    on 2 loky workers and on a Dask LocalCluster of 2 one-thread workers, compared exactly."""
    distributed = pytest.importorskip("distributed")
    common = dict(profile="smoke", params={"table33": False}, progress=False, save=False)
    serial, _ = registry.run("cnn-cv", threads=1, workers=1, **common)
    loky, _ = registry.run("cnn-cv", threads=2, workers=2, **common)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        dask, _ = registry.run("cnn-cv", threads=2, workers=2, scheduler=cl.scheduler_address, **common)
    assert serial.grid["engine"] == "serial" and loky.grid["engine"] == "joblib loky"
    assert serial.device["device"] == "cpu"
    assert dask.grid["engine"].startswith("dask ")
    assert serial.grid["threads_per_cell"] == loky.grid["threads_per_cell"] == dask.grid["threads_per_cell"] == 1
    assert serial.grid["computed"] == loky.grid["computed"] == dask.grid["computed"] > 10
    assert _metrics(serial) == _metrics(loky) == _metrics(dask)
    assert serial.metrics["21RMN"]["boc"]["fold_means"] == dask.metrics["21RMN"]["boc"]["fold_means"]


def test_a_scheduler_that_does_not_answer_is_a_clear_error(monkeypatch):
    monkeypatch.setattr("visgrasp_lite.grid.CONNECT_TIMEOUT", "2s")
    with pytest.raises(ValueError, match="no Dask scheduler answers"):
        run_cells(_draw, [1], [(1,)], seed=0, threads=1, shared={"offset": 0},
                  options=GridOptions(scheduler="tcp://127.0.0.1:1"))


# ----------------------------------------------------------------------------- resume


def _interrupt_after(monkeypatch, module, name, k):
    """Make ``module.name`` raise on its (k+1)-th call; returns the call counter."""
    real = getattr(module, name)
    calls = {"n": 0}

    def wrapped(*args):
        if calls["n"] >= k:
            raise KeyboardInterrupt(f"injected interruption after {k} cells")
        calls["n"] += 1
        return real(*args)

    monkeypatch.setattr(module, name, wrapped)
    return calls


@pytest.mark.parametrize("k", [5])
def test_an_interrupted_run_resumes_from_its_cells_and_gives_the_same_record(tmp_path, monkeypatch, k):
    from visgrasp_lite.grip import protocol

    common = dict(profile="smoke", params={"table33": False}, progress=False, threads=1, workers=1)
    whole, _ = registry.run("cnn-cv", out=tmp_path / "whole", **common)
    assert not any((tmp_path / "whole" / ".cells").rglob("cell-*.npz"))  # cleared once the record is written
    out = tmp_path / "cut"
    _interrupt_after(monkeypatch, protocol, "cnn_cell", k)
    with pytest.raises(KeyboardInterrupt, match="injected"):
        registry.run("cnn-cv", out=out, **common)
    assert len(list((out / ".cells").rglob("cell-*.npz"))) == k and not list(out.glob("*.json"))
    monkeypatch.undo()
    resumed, _ = registry.run("cnn-cv", out=out, **common)
    assert resumed.grid["reused"] == k and resumed.grid["computed"] == whole.grid["computed"] - k
    assert _metrics(resumed) == _metrics(whole)
    # a changed config starts afresh: the stored cells are not its cells
    _interrupt_after(monkeypatch, protocol, "cnn_cell", k)
    with pytest.raises(KeyboardInterrupt):
        registry.run("cnn-cv", out=out, **common)
    monkeypatch.undo()
    other, _ = registry.run("cnn-cv", out=out, seed=1, **common)
    assert other.grid["reused"] == 0


def test_fusion_cells_resume_with_their_typed_results(tmp_path, monkeypatch):
    """The fusion grid's cells (dataclasses, arrays, confusion matrices, examples) come back
    from the store as they left: the resumed record equals an uninterrupted one."""
    from visgrasp_lite.fusion import experiments as fusion_exps

    common = dict(profile="smoke", progress=False, threads=1, workers=1, params={"designs": ["A1-1", "A5"]})
    whole, _ = registry.run("fusion", out=tmp_path / "whole", **common)
    _interrupt_after(monkeypatch, fusion_exps, "_fusion_fold", 1)
    with pytest.raises(KeyboardInterrupt):
        registry.run("fusion", out=tmp_path / "cut", **common)
    monkeypatch.undo()
    resumed, out = registry.run("fusion", out=tmp_path / "cut", **common)
    assert resumed.grid["reused"] == 1 and resumed.grid["computed"] == whole.grid["computed"] - 1
    assert _metrics(resumed) == _metrics(whole)
    assert "examples" in out.artifacts["results"][0]


# ----------------------------------------------------------------------------- devices


def test_devices_resolve_and_move_nested_batches():
    assert resolve_device("cpu") == torch.device("cpu")
    if not torch.cuda.is_available():
        assert resolve_device("auto").type in ("cpu", "mps")
        with pytest.raises(ValueError, match="no CUDA GPU"):
            resolve_device("cuda")
    with pytest.raises(ValueError, match="choose one of"):
        resolve_device("tpu")
    with using_device("cpu") as dev:
        batch = to_device({"x": torch.ones(2), "y": (torch.zeros(1), 3)})
        assert batch["x"].device == dev and batch["y"][1] == 3
    assert describe(torch.device("cpu"))["device"] == "cpu"


def test_asking_for_a_gpu_the_machine_lacks_is_a_clear_cli_error(tmp_path, capsys):
    from visgrasp_lite.cli import main

    if torch.cuda.is_available():
        pytest.skip("this machine has a CUDA GPU")
    assert main(["run", "cnn-cv", "--profile", "smoke", "--device", "cuda", "--out", str(tmp_path)]) == 1
    assert "no CUDA GPU" in capsys.readouterr().err and not list(tmp_path.glob("*.json"))
