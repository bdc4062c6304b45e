"""The independent cells of an experiment's grid (fold x initialisation x architecture for the
grip CNN, fold x M for the FCRN, fold x design for the fusion chapter), run one after another,
in ``joblib`` worker processes, or on a Dask cluster, and kept on disk as they finish.

* **Workers**: ``--workers N`` (or ``$VISGRASP_WORKERS``; default the machine's cores) cells at
  once in joblib's ``loky`` processes; 1 is the serial path, in this process.
* **Dask**: ``--scheduler tcp://HOST:8786`` (or ``$VISGRASP_DASK_SCHEDULER``) sends the same
  cells to a ``distributed`` cluster (``Client.submit`` and ``as_completed``).
* **Threads**: a cell runs with ``max(1, threads // workers)`` torch threads, where ``threads``
  is the run's budget.  Numbers depend on a cell's thread count, so it is part of every cell's
  key and of the record; with the same count per cell, serial, loky and Dask give the same
  bits, because
* **Seeding**: each cell seeds Python's, NumPy's and torch's generators from the run's seed
  and its own coordinates (:func:`cell_seed`) before it starts, so no cell sees another's
  random state, whatever ran before it and wherever it runs.
* **Resume**: a :class:`CellStore` writes each finished cell atomically under the run's folder,
  in a sub-folder named by the run's key (experiment, parameters, config, seed, data
  fingerprint, code version, device and threads per cell).  Running the same command again
  loads the finished cells and computes only the missing ones; a changed key starts afresh.
  Cells are stored as JSON with NumPy arrays beside it in an ``.npz`` (never pickled); the
  package's own dataclasses are rebuilt from their fields.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import io
import json
import os
import shutil
import time
import warnings
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
from tqdm.auto import tqdm

WORKERS_ENV = "VISGRASP_WORKERS"
SCHEDULER_ENV = "VISGRASP_DASK_SCHEDULER"
_PACKAGE = __name__.rsplit(".", 1)[0]
CONNECT_TIMEOUT = "20s"  # how long to wait for a Dask scheduler to answer

Coords = tuple[Any, ...]
CellFn = Callable[[Any, Any, int], Any]  # fn(shared, job, threads) -> result


def workers_chosen() -> bool:
    """Whether the user chose a worker count in the environment (``$VISGRASP_WORKERS`` or ``$VISGRASP_JOBS``)."""
    return bool(os.environ.get(WORKERS_ENV) or os.environ.get("VISGRASP_JOBS"))


def requested_workers(options: GridOptions) -> int | None:
    """The worker count the user asked for (flag, then environment), or None for the defaults."""
    if options.workers is not None:
        return workers(options.workers)
    return workers() if workers_chosen() else None


def workers(n: int | None = None) -> int:
    """Cells at once: ``n``, else ``$VISGRASP_WORKERS`` (``$VISGRASP_JOBS``, its older name), else
    the number of cores."""
    if n is None:
        n = int(os.environ.get(WORKERS_ENV) or os.environ.get("VISGRASP_JOBS") or os.cpu_count() or 1)
    return max(1, int(n))


def scheduler_address(address: str | None = None) -> str | None:
    """The Dask scheduler to use: ``address``, else ``$VISGRASP_DASK_SCHEDULER``, else None (no Dask)."""
    return address or os.environ.get(SCHEDULER_ENV) or None


def cell_seed(seed: int, coords: Coords) -> int:
    """The seed of the cell at ``coords`` (ints and strings) in a run seeded ``seed``."""
    digest = hashlib.sha256(json.dumps([int(seed), *coords], default=str).encode()).digest()
    return int.from_bytes(digest[:4], "little")


@dataclass(frozen=True)
class GridOptions:
    """How a run's cells are run: ``workers`` at once (None: :func:`workers`), on the Dask
    ``scheduler`` at that address (None: :func:`scheduler_address`; ``""``: never), on
    ``device`` (a name for :func:`~visgrasp_lite.devices.resolve_device`)."""

    workers: int | None = None
    scheduler: str | None = None
    device: str = "cpu"

    def n_workers(self) -> int:
        return workers(self.workers)

    def address(self) -> str | None:
        return None if self.scheduler == "" else scheduler_address(self.scheduler)


def shares(options: GridOptions, n_jobs: int, threads: int) -> tuple[int, int]:
    """(cells at once, torch threads per cell) for ``n_jobs`` cells and a budget of ``threads``:
    on this machine at most one cell per thread; on Dask the ``workers`` asked for."""
    if options.address():
        n = options.n_workers()
    else:
        n = min(options.n_workers(), max(1, n_jobs), max(1, threads))
    return n, max(1, threads // n)


# ----------------------------------------------------------------------------- cell codec


def _encode(obj: Any, arrays: dict[str, np.ndarray]) -> Any:
    """``obj`` as JSON-able data; arrays of more than 64 values go to ``arrays``."""
    import torch

    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, (int, np.integer)) and not isinstance(obj, bool):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, torch.Tensor):
        return {"__tensor__": _encode(obj.detach().cpu().numpy(), arrays)}
    if isinstance(obj, np.ndarray):
        if obj.dtype == object:  # say image names: element by element
            return {"__objects__": [_encode(v, arrays) for v in obj.ravel().tolist()], "shape": list(obj.shape)}
        if obj.size <= 64:
            return {"__array__": obj.tolist(), "dtype": obj.dtype.str, "shape": list(obj.shape)}
        key = f"a{len(arrays)}"
        arrays[key] = obj
        return {"__npz__": key}
    if isinstance(obj, tuple):
        return {"__tuple__": [_encode(v, arrays) for v in obj]}
    if isinstance(obj, list):
        return [_encode(v, arrays) for v in obj]
    if isinstance(obj, dict):
        if all(isinstance(k, str) and not k.startswith("__") for k in obj):
            return {k: _encode(v, arrays) for k, v in obj.items()}
        return {"__items__": [[_encode(k, arrays), _encode(v, arrays)] for k, v in obj.items()]}
    if dataclasses.is_dataclass(obj) and type(obj).__module__.startswith(_PACKAGE + "."):
        cls = type(obj)
        fields = {f.name: _encode(getattr(obj, f.name), arrays) for f in dataclasses.fields(obj) if f.init}
        return {"__dataclass__": f"{cls.__module__}:{cls.__qualname__}", "fields": fields}
    raise TypeError(f"a cell result holds a {type(obj).__module__}.{type(obj).__qualname__}, which cannot be "
                    "stored (numbers, text, arrays, tensors, lists, dicts and this package's dataclasses can)")


def _decode(obj: Any, arrays: Mapping[str, np.ndarray]) -> Any:
    import torch

    if isinstance(obj, list):
        return [_decode(v, arrays) for v in obj]
    if not isinstance(obj, dict):
        return obj
    if "__npz__" in obj:
        return arrays[obj["__npz__"]]
    if "__objects__" in obj:
        flat = np.empty(len(obj["__objects__"]), dtype=object)
        flat[:] = [_decode(v, arrays) for v in obj["__objects__"]]
        return flat.reshape(obj["shape"])
    if "__array__" in obj:
        return np.array(obj["__array__"], dtype=np.dtype(obj["dtype"])).reshape(obj["shape"])
    if "__tensor__" in obj:
        return torch.from_numpy(np.array(_decode(obj["__tensor__"], arrays)))
    if "__tuple__" in obj:
        return tuple(_decode(v, arrays) for v in obj["__tuple__"])
    if "__items__" in obj:
        return {_decode(k, arrays): _decode(v, arrays) for k, v in obj["__items__"]}
    if "__dataclass__" in obj:
        module, _, name = obj["__dataclass__"].partition(":")
        if not module.startswith(_PACKAGE + "."):
            raise ValueError(f"a stored cell names {module}:{name}, which is not one of this package's classes")
        cls = importlib.import_module(module)
        for part in name.split("."):
            cls = getattr(cls, part)
        if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
            raise ValueError(f"a stored cell names {module}:{name}, which is not a dataclass")
        return cls(**{k: _decode(v, arrays) for k, v in obj["fields"].items()})
    return {k: _decode(v, arrays) for k, v in obj.items()}


def dumps_cell(value: Any) -> bytes:
    """``value`` as the bytes of one ``.npz`` file (JSON under ``__cell__``, arrays beside it)."""
    arrays: dict[str, np.ndarray] = {}
    doc = json.dumps(_encode(value, arrays), allow_nan=True)
    buf = io.BytesIO()
    np.savez(buf, __cell__=np.frombuffer(doc.encode(), dtype=np.uint8), **arrays)
    return buf.getvalue()


def loads_cell(data: bytes | os.PathLike | str) -> Any:
    """The value :func:`dumps_cell` wrote (from bytes or a file), without unpickling anything."""
    src = io.BytesIO(data) if isinstance(data, (bytes, bytearray)) else data
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files if k != "__cell__"}
        doc = json.loads(bytes(z["__cell__"]).decode())
    return _decode(doc, arrays)


# ----------------------------------------------------------------------------- the store


class CellStore:
    """Finished cells of one run, one file each under ``root/<key hash>/``; ``key`` (JSON-able)
    says what the run is.  Writes are atomic: an interrupted run leaves whole cells or none."""

    def __init__(self, root: str | os.PathLike, key: Mapping[str, Any]):
        text = json.dumps(key, sort_keys=True, default=str)
        self.key = json.loads(text)
        self.folder = Path(root) / hashlib.sha256(text.encode()).hexdigest()[:16]

    def path(self, coords: Coords) -> Path:
        name = hashlib.sha256(json.dumps(list(coords), default=str).encode()).hexdigest()[:20]
        return self.folder / f"cell-{name}.npz"

    def load(self, coords: Coords) -> tuple[bool, Any]:
        """(True, value) for a finished cell, (False, None) otherwise; an unreadable file (a
        crash of the disk, a hand edit) counts as unfinished and is said so."""
        p = self.path(coords)
        if not p.is_file():
            return False, None
        try:
            return True, loads_cell(p)
        except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as e:  # truncated, flipped bits
            warnings.warn(f"{p}: unreadable stored cell {list(coords)} ({e}); computing it again", stacklevel=2)
            return False, None

    def save(self, coords: Coords, value: Any, attempts: int = 3) -> Path | None:
        """Store a finished cell; its path.  Another process running the same experiment (two
        chapters side by side needing the same record) may clear the folder meanwhile, when its
        own record is written: the folder is made again and the write tried again, up to
        ``attempts`` times; after that the cell is only not stored (the run keeps its value:
        what is lost is resuming from it), with a warning, and None."""
        p = self.path(coords)
        data = dumps_cell(value)
        key_file = self.folder / "key.json"
        for _ in range(attempts):
            try:
                self.folder.mkdir(parents=True, exist_ok=True)
                if not key_file.exists():
                    _write_atomic(key_file, json.dumps(self.key, indent=1, sort_keys=True).encode())
                _write_atomic(p, data)
                return p
            except FileNotFoundError:  # the folder went away between the mkdir and the write
                continue
        warnings.warn(f"{self.folder}: cell {list(coords)} not stored (the folder was removed {attempts} times while "
                      "writing it, by another run of the same experiment); the run goes on with its value",
                      stacklevel=2)
        return None

    def clear(self) -> None:
        """Remove this run's cells (once its record is written they are in the record)."""
        shutil.rmtree(self.folder, ignore_errors=True)


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


# ----------------------------------------------------------------------------- running cells


@dataclass
class GridStats:
    """What a run's grids did: in all, cells computed and reused; per grid (by its name), the
    engine, cells at once, threads per cell, the counts and the seconds of each computed cell."""

    computed: int = 0
    reused: int = 0
    grids: dict[str, dict[str, Any]] = field(default_factory=dict)
    requested_workers: int | None = None  # what the user asked for (None: each grid's default)

    def grid(self, name: str) -> dict[str, Any]:
        return self.grids.setdefault(name, {"engine": "serial", "workers": 1, "threads_per_cell": 0, "computed": 0,
                                            "reused": 0, "cell_seconds": []})

    def as_dict(self) -> dict[str, Any]:
        first = next(iter(self.grids.values()), {})
        return {"computed": self.computed, "reused": self.reused, "requested_workers": self.requested_workers,
                "engine": first.get("engine"),
                "workers": first.get("workers"), "threads_per_cell": first.get("threads_per_cell"),
                "grids": self.grids}


def _call(fn: CellFn, shared: Any, job: Any, threads: int, seed: int, device: str, index: int) -> tuple[int, Any, float]:
    """One cell wherever it runs: its threads, device and seeds set first."""
    import random

    import torch

    from .devices import using_device
    from .seeding import seed_everything
    from .timing import torch_threads

    t0 = time.perf_counter()
    with torch_threads(threads), using_device(device):
        state = random.getstate(), np.random.get_state(), torch.get_rng_state()
        seed_everything(seed)
        try:
            out = fn(shared, job, threads)
        finally:  # the caller's random streams go on as if no cell had run here
            random.setstate(state[0])
            np.random.set_state(state[1])
            torch.set_rng_state(state[2])
    return index, out, time.perf_counter() - t0


def run_cells(fn: CellFn, jobs: Sequence[Any], coords: Sequence[Coords], *, seed: int, threads: int,
              options: GridOptions | None = None, shared: Any = None, store: CellStore | None = None,
              stats: GridStats | None = None, progress: bool = False, desc: str = "cells") -> list[Any]:
    """``[fn(shared, job, threads_per_cell) for job in jobs]``, in order, each cell seeded from
    ``seed`` and its ``coords`` (distinct per cell); finished cells are loaded from ``store``
    and each new one is saved there as soon as it is done.  ``fn`` must be a module-level
    function and the jobs and ``shared`` picklable (large arrays travel once: loky memory-maps
    them, Dask scatters ``shared``).  ``threads`` is the budget the workers share."""
    opts = options or GridOptions()
    if len(coords) != len(jobs) or len(set(map(tuple, coords))) != len(coords):
        raise ValueError("run_cells needs one distinct coordinate tuple per job")
    address = opts.address()
    n, per_cell = shares(opts, len(jobs), threads)
    st = stats if stats is not None else GridStats()
    g = st.grid(desc)
    g["threads_per_cell"] = per_cell
    out: list[Any] = [None] * len(jobs)
    todo = []
    for i, c in enumerate(coords):
        found, value = store.load(tuple(c)) if store is not None else (False, None)
        if found:
            out[i] = value
            st.reused += 1
            g["reused"] += 1
        else:
            todo.append(i)
    bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc=desc, disable=not progress, leave=False,
               unit="cell")
    seeds = {i: cell_seed(seed, tuple(coords[i])) for i in todo}

    def finished(i: int, value: Any, seconds: float) -> None:
        out[i] = value
        if store is not None:
            store.save(tuple(coords[i]), value)
        st.computed += 1
        g["computed"] += 1
        g["cell_seconds"].append(round(seconds, 3))
        bar.update(1)

    try:
        if address:
            g["engine"], g["workers"] = f"dask {address}", n
            _run_dask(address, fn, shared, jobs, todo, per_cell, seeds, opts.device, finished)
        elif n <= 1 or len(todo) <= 1:
            g["engine"], g["workers"] = "serial", 1
            for i in todo:
                finished(*_call(fn, shared, jobs[i], per_cell, seeds[i], opts.device, i))
        else:
            from joblib import Parallel, delayed

            g["engine"], g["workers"] = "joblib loky", n
            run = Parallel(n_jobs=n, backend="loky", return_as="generator_unordered")
            for i, value, seconds in run(delayed(_call)(fn, shared, jobs[i], per_cell, seeds[i], opts.device, i)
                                         for i in todo):
                finished(i, value, seconds)
    finally:
        bar.close()
    return out


def _run_dask(address: str, fn: CellFn, shared: Any, jobs: Sequence[Any], todo: Iterable[int], threads: int,
              seeds: Mapping[int, int], device: str, finished: Callable[[int, Any, float], None]) -> None:
    """The cells ``todo`` on the Dask cluster at ``address``, handed to ``finished`` as they end."""
    try:
        from distributed import Client, as_completed
    except ImportError as e:  # pragma: no cover - distributed is a dependency
        raise RuntimeError("--scheduler needs dask's 'distributed' package") from e
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except OSError as e:
        raise ValueError(f"no Dask scheduler answers at {address!r} ({e}); start one with 'dask scheduler' "
                         "and workers with 'dask worker ADDRESS'") from None
    try:
        from .hashing import source_fingerprint

        ours = source_fingerprint()
        stale = {w: fp for w, fp in client.run(source_fingerprint).items() if fp != ours}
        if stale:
            raise ValueError(f"Dask worker(s) {', '.join(sorted(stale))} run visgrasp-lite code "
                             f"{', '.join(sorted(set(stale.values())))}, this run {ours}: restart them "
                             "('dask worker ADDRESS') from the same version of the code")
        shared_f = client.scatter(shared, broadcast=True) if shared is not None else None
        futures = [client.submit(_call, fn, shared_f, jobs[i], threads, seeds[i], device, i, pure=False) for i in todo]
        for fut in as_completed(futures, loop=client.loop):
            finished(*fut.result())
    finally:
        client.close()
