"""The experiments behind the book's tables, and the commands of the ``visgrasp`` CLI.

Each part of the package (``grip/``, ``realtime/``, ``grasp/``, ... and ``data/``) lists its
experiments once, in its ``experiments`` module, with :func:`experiment`; the registry finds
those modules by itself (no hand-kept list).  An experiment declares its datasets and its
parameters (:class:`Param`: type, default, help); :func:`run` validates and converts the
parameters, runs the experiment and writes one :class:`~visgrasp_lite.results.ResultRecord`.

An experiment that needs another's result asks for it with :meth:`Context.require`: the
stored record is reused only when experiment, parameters, config, seed, data fingerprint and
code version all match, otherwise the other experiment runs; either way the record says which
(``depends_on``).  Library modules never import an experiments module; experiments never
import each other (import-linter contracts in ``pyproject.toml``).
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import json
import os
import pkgutil
import time
from dataclasses import dataclass, field
from dataclasses import replace as dc_replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .config import Config, get_config
from .grid import CellStore, GridOptions, GridStats, requested_workers, run_cells, shares, workers_chosen
from .hashing import source_fingerprint
from .results import ResultRecord, git_commit, record_filename, results_dir
from .seeding import seed_everything

THREADS_ENV = "VISGRASP_THREADS"
_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


class ParamError(ValueError):
    """A parameter an experiment does not take, or a value of the wrong type."""


@dataclass(frozen=True)
class Param:
    """One parameter of an experiment.

    ``kind`` is ``bool``, ``int``, ``float``, ``str`` or ``"ints"`` / ``"strs"`` (lists, written
    ``1,5`` on the command line).  ``choices`` limits the values (each element for lists).
    ``affects_results=False`` marks an output option (where to save a model): it is not part of
    the record's file name and does not stop a stored record from being reused."""

    name: str
    kind: Any
    default: Any = None
    help: str = ""
    choices: tuple[Any, ...] | None = None
    affects_results: bool = True

    def describe(self) -> str:
        kind = self.kind if isinstance(self.kind, str) else self.kind.__name__
        extra = f", one of {', '.join(map(str, self.choices))}" if self.choices else ""
        return f"{self.name} ({kind}, default {_show(self.default)}{extra})"

    def convert(self, value: Any, experiment: str = "") -> Any:
        """``value`` (Python, or text from ``--param``) as this parameter's type."""
        if value is None:
            return None
        where = f"{experiment}: parameter {self.name!r}"
        try:
            if self.kind in ("ints", "strs"):
                items = value
                if isinstance(value, str):
                    text = value.strip().strip("[]()")
                    items = [v for v in text.replace(",", " ").split() if v]
                elif not isinstance(value, (list, tuple)):
                    items = [value]
                one = int if self.kind == "ints" else str
                out = tuple(one(v) for v in items)
                if not out:
                    raise ValueError("empty list")
                bad = [v for v in out if self.choices and v not in self.choices]
            else:
                out = _scalar(self.kind, value)
                bad = [out] if self.choices and out not in self.choices else []
        except (TypeError, ValueError) as e:
            raise ParamError(f"{where} expects {self.describe().split(' (', 1)[1][:-1]}; got {value!r} ({e})") from None
        if bad:
            raise ParamError(f"{where}: {bad[0]!r} is not one of {', '.join(map(str, self.choices))}")
        return out


def _scalar(kind: Any, value: Any) -> Any:
    if kind is bool:
        if isinstance(value, str):
            v = value.strip().lower()
            if v not in _TRUE + _FALSE:
                raise ValueError("expected true or false")
            return v in _TRUE
        if not isinstance(value, (bool, int)) or (isinstance(value, int) and value not in (0, 1)):
            raise ValueError("expected true or false")
        return bool(value)
    if kind is int:
        if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
            raise ValueError("expected a whole number")
        return int(value)
    if kind is float:
        if isinstance(value, bool):
            raise ValueError("expected a number")
        return float(value)
    if kind is str:
        if not isinstance(value, str):
            raise ValueError("expected text")
        return value
    raise TypeError(f"unknown parameter kind {kind!r}")


def _show(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return ",".join(map(str, v))
    return "none" if v is None else str(v)


@dataclass
class Outcome:
    """What an experiment function returns; :func:`run` wraps it into a record.  ``artifacts``
    are in-memory results for the chapter (datasets, trained models, typed per-cell results);
    they are not stored."""

    metrics: dict[str, Any]
    thesis: dict[str, Any] = field(default_factory=dict)
    data_fingerprint: str = ""
    notes: str = ""
    artifacts: dict[str, Any] = field(default_factory=dict)


@dataclass
class Context:
    """What an experiment is run with: the config, the dataset name (explicit, e.g.
    ``synthetic-scenes``), the user's dataset paths, and where records live."""

    config: Config
    dataset: str
    data: Mapping[str, os.PathLike | str] = field(default_factory=dict)
    progress: bool = True
    out: str | os.PathLike | None = None
    save: bool = True
    depends_on: list[dict[str, Any]] = field(default_factory=list)
    experiment: str = ""
    params: Mapping[str, Any] = field(default_factory=dict)
    grid: GridOptions = field(default_factory=GridOptions)
    grid_stats: GridStats = field(default_factory=GridStats)
    stores: list[CellStore] = field(default_factory=list)

    def run_cells(self, fn: Callable[[Any, Any, int], Any], jobs: Sequence[Any], coords: Sequence[tuple],
                  tag: str, fingerprint: str = "", shared: Any = None, desc: str | None = None,
                  workers: int | None = None, default_workers: int | None = None) -> list[Any]:
        """The cells of one of this run's grids (see :mod:`visgrasp_lite.grid`): ``fn(shared, job,
        threads)`` for every job, with the run's workers, Dask scheduler, device and thread budget,
        each cell seeded from its ``coords``.  When the run saves its record, each finished cell
        is kept under ``<results>/.cells/`` until the record is written, so an interrupted run
        resumes where it stopped; ``tag`` names the grid and ``fingerprint`` the data.  ``workers``
        caps the run's workers for this grid (a network that runs faster on all threads);
        ``default_workers`` replaces the default (one per core) when the user chose no count."""
        threads = _threads()
        opts = self.grid
        if default_workers is not None and opts.workers is None and not workers_chosen():
            opts = dc_replace(opts, workers=default_workers)
        if workers is not None:
            opts = dc_replace(opts, workers=min(workers, opts.n_workers()))
        store = None
        if self.save:
            _, per_cell = shares(opts, len(jobs), threads)
            key = {"experiment": self.experiment, "dataset": self.dataset, "grid": tag,
                   "params": _normal(dict(self.params)), "config": _normal(self.config.to_dict()),
                   "seed": self.config.seed, "data": fingerprint, "code": source_fingerprint(),
                   "threads_per_cell": per_cell, "device": self.grid.device}
            store = CellStore(results_dir(self.out) / ".cells" / f"{self.experiment}__{self.dataset}__"
                              f"{self.config.profile}", key)
            self.stores.append(store)
        return run_cells(fn, jobs, coords, seed=self.config.seed, threads=threads, options=opts, shared=shared,
                         store=store, stats=self.grid_stats, progress=self.progress, desc=desc or tag)

    def require(self, name: str, dataset: str | None = None, fingerprint: str | None = None,
                **params: Any) -> ResultRecord:
        """The record of experiment ``name`` on ``dataset`` (default: this run's) with ``params``,
        for this run's config and seed: the stored one when it matches in every respect
        (experiment, parameters, config, seed, data ``fingerprint`` when given, code version),
        otherwise computed now.  Which of the two happened is added to :attr:`depends_on`."""
        exp = get(name)
        ds_name = exp.resolve_dataset(dataset or self.dataset)
        resolved = exp.resolve_params(params)
        variant = exp.variant(resolved)
        path = results_dir(self.out) / record_filename(name, ds_name, self.config.profile, variant, self.config.seed)
        rec, why = _matching_record(path, exp, self.config, resolved, fingerprint, self.grid)
        entry: dict[str, Any] = {"experiment": name, "dataset": ds_name, "params": variant}
        if rec is not None:
            entry.update(reused=True, file=path.name, created=rec.created, commit=rec.commit, code=rec.code)
        else:
            with _kept_random_state():  # the calling experiment's random streams go on as if it had been reused
                rec, _ = run(name, config=self.config, dataset=ds_name, data=self.data, out=self.out, save=self.save,
                             progress=self.progress, threads=_threads(), params=resolved, workers=self.grid.workers,
                             scheduler=self.grid.scheduler, device=self.grid.device)
            entry.update(reused=False, why_not_reused=why, file=rec.filename if self.save else None)
        self.depends_on.append(entry)
        return rec


@contextlib.contextmanager
def _kept_random_state():
    """Restore Python's, NumPy's and torch's global random state after the block."""
    import random

    import numpy as np
    import torch

    states = random.getstate(), np.random.get_state(), torch.get_rng_state()
    try:
        yield
    finally:
        random.setstate(states[0])
        np.random.set_state(states[1])
        torch.set_rng_state(states[2])


def _threads() -> int:
    import torch

    return torch.get_num_threads()


def _normal(x: Any) -> Any:
    """JSON's view of a value (tuples become lists), for comparing with stored records."""
    return json.loads(json.dumps(x, default=str))


def _matching_record(path: Path, exp: "Experiment", config: Config, params: Mapping[str, Any],
                     fingerprint: str | None, grid: GridOptions | None = None) -> tuple[ResultRecord | None, str]:
    """The record at ``path`` if it was made by the same experiment, parameters, config, seed,
    data, code, device and threads per cell; else None and the first reason it does not match."""
    if not path.is_file():
        return None, f"no stored record {path.name}"
    try:
        rec = ResultRecord.load(path)
    except ValueError as e:
        return None, str(e)
    stored_cfg = dict(rec.config)
    stored_params = stored_cfg.pop("params", {})
    affecting = {p.name for p in exp.params if p.affects_results}
    checks = [
        (rec.experiment == exp.name, "another experiment"),
        (rec.seed == config.seed, f"seed {rec.seed}, not {config.seed}"),
        (stored_cfg == _normal(config.to_dict()), "another config"),
        ({k: v for k, v in stored_params.items() if k in affecting}
         == _normal({k: v for k, v in params.items() if k in affecting}), "other parameters"),
        (fingerprint is None or rec.data_fingerprint == fingerprint, "other data"),
        (rec.code == source_fingerprint(), "another code version"),
        (rec.threads == _threads(), f"{rec.threads} torch threads, not {_threads()}"),
    ]
    from .devices import cpu_kernels

    stored_kernels = cpu_kernels(rec.device or {})
    if stored_kernels:  # made on a CPU whose kernels the record names (records made before did not)
        here = cpu_kernels()
        checks.append((stored_kernels == here, f"made on CPU kernels {stored_kernels}, not {here}"))
    if grid is not None:  # the same device, and the same workers asked for (so the same threads per cell)
        stored_dev = rec.device.get("device", "cpu") if rec.device else "cpu"
        asked, stored_asked = requested_workers(grid), (rec.grid or {}).get("requested_workers")
        checks += [(stored_dev == grid.device, f"made on {stored_dev}, not {grid.device}"),
                   (not rec.grid or stored_asked == asked,  # a record without a grid did not use workers
                    f"made with workers={stored_asked}, not {asked}")]
    for ok, why in checks:
        if not ok:
            return None, f"{path.name}: {why}"
    return rec, ""


def provenance(rec: ResultRecord, data_fingerprint: str | None = None) -> list[str]:
    """What a chapter prints beside a stored (e.g. committed) record it shows instead of running
    it: whether this build's code made it, on this build's CPU kernels, and, given this build's
    ``data_fingerprint`` of the same data, whether it read the same data."""
    from .devices import cpu_kernels

    here_code = source_fingerprint()
    lines = ["made with the code of this build" if rec.code == here_code else
             f"made with other code ({rec.code or 'not recorded'}) than this build's ({here_code}): "
             f"rerun its command to refresh it"]
    made, here = cpu_kernels(rec.device or {}), cpu_kernels()
    if rec.device and rec.device.get("device", "cpu") != "cpu":
        lines.append(f"made on {rec.device.get('name') or rec.device.get('device')}, not on this CPU: "
                     f"its numbers may differ from a run here")
    elif not made:
        lines.append("its record does not name its CPU's kernels")
    else:
        lines.append("made on this build's CPU kernels" if made == here else
                     f"made on other CPU kernels ({made}) than this build's ({here}): its numbers may differ "
                     f"from a run here")
    if data_fingerprint is not None:
        lines.append("read the same data as this build" if rec.data_fingerprint == data_fingerprint else
                     f"read other data ({rec.data_fingerprint}) than this build's ({data_fingerprint})")
    return lines


NAMED_RECORDS = Path("..") / "book" / "records"  # from a chapter's folder: the named runs committed with the book


def named_record(name: str, data_fingerprint: str | None = None,
                 folder: str | os.PathLike = NAMED_RECORDS) -> ResultRecord | None:
    """A record committed with the book (a named run too long for its chapter), loaded from
    ``folder`` and printed with its :func:`provenance`: how and when it was made, whether this
    build's code made it, on this build's CPU kernels, and, given this build's
    ``data_fingerprint`` of the same data, from the same data; None, saying so, when it is not
    there."""
    from .results import describe

    path = Path(folder) / name
    if not path.is_file():
        print(f"{path} not found: run the command above to make it")
        return None
    rec = ResultRecord.load(path)
    print(describe(rec))
    print("\n".join(provenance(rec, data_fingerprint)))
    return rec


@dataclass(frozen=True)
class Experiment:
    """A registered experiment: ``func(ctx, **params) -> Outcome``."""

    name: str
    func: Callable[..., Outcome]
    help: str
    datasets: tuple[str, ...]
    params: tuple[Param, ...] = ()
    synthetic: str = ""

    def resolve_dataset(self, dataset: str | None) -> str:
        """The explicit dataset name: ``None`` and ``synthetic`` mean :attr:`synthetic`."""
        name = self.synthetic if dataset in (None, "", "synthetic") else dataset
        if name not in self.datasets:
            raise ValueError(f"experiment {self.name!r} runs on {', '.join(self.datasets)} "
                             f"('synthetic' means {self.synthetic}), not {dataset!r}")
        return name

    def resolve_params(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """Every parameter with its default or converted given value; an unknown name is a
        :class:`ParamError` that lists the accepted ones."""
        known = {p.name: p for p in self.params}
        unknown = [k for k in given if k not in known]
        if unknown:
            accepted = "; ".join(p.describe() for p in self.params) or "none"
            raise ParamError(f"{self.name} has no parameter {unknown[0]!r}; accepted: {accepted}")
        return {p.name: p.convert(given[p.name], self.name) if p.name in given else p.default for p in self.params}

    def variant(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """The parameters that differ from their defaults and change the results."""
        return {p.name: params[p.name] for p in self.params
                if p.affects_results and _normal(params[p.name]) != _normal(p.default)}


_REGISTRY: dict[str, Experiment] = {}


def experiment(name: str, help: str, datasets: Sequence[str], params: Sequence[Param] = (),
               synthetic: str | None = None):
    """Register ``func(ctx, **params) -> Outcome`` as experiment ``name``; ``synthetic`` is what
    ``--dataset synthetic`` (and no dataset) means for it, by default the first of ``datasets``."""
    def wrap(func):
        _REGISTRY[name] = Experiment(name, func, help, tuple(datasets), tuple(params), synthetic or datasets[0])
        return func
    return wrap


def _discover(module: str) -> None:
    """Import ``visgrasp_lite.<part>.<module>`` for every part that has one."""
    for info in pkgutil.iter_modules([str(Path(__file__).resolve().parent)]):
        if info.ispkg:
            full = f"{__package__}.{info.name}.{module}"
            if importlib.util.find_spec(full) is not None:
                importlib.import_module(full)


def available() -> dict[str, Experiment]:
    """All experiments by name (found in every part's ``experiments`` module)."""
    _discover("experiments")
    return dict(sorted(_REGISTRY.items()))


def get(name: str) -> Experiment:
    exps = available()
    if name not in exps:
        raise ValueError(f"unknown experiment {name!r}; known: {', '.join(exps)}")
    return exps[name]


def run(name: str, profile: str | None = None, dataset: str | None = None,
        data: Mapping[str, os.PathLike | str] | None = None, out: str | os.PathLike | None = None,
        seed: int | None = None, save: bool = True, progress: bool = True,
        config: Config | None = None, threads: int | None = None, params: Mapping[str, Any] | None = None,
        workers: int | None = None, scheduler: str | None = None, device: str | None = None,
        **kwargs: Any) -> tuple[ResultRecord, Outcome]:
    """Run experiment ``name`` and return its record (saved to ``out``, default ``results/``)
    and the full outcome (with in-memory artifacts for plotting).

    The experiment's parameters come in ``params`` (what the CLI passes: a parameter may be
    called ``seed`` or ``out`` without clashing with this function's own arguments) and, for
    Python callers, as keyword arguments.  ``threads`` (default ``$VISGRASP_THREADS``, else
    torch's current setting) is the number of torch threads for the run; it changes trained networks'
    numbers (at times by a point or more, not only their last digits), so the record stores it.

    ``workers`` (default ``$VISGRASP_WORKERS``, else the cores) cells of the experiment's grids
    run at once, each with ``threads // workers`` threads; ``scheduler`` (default
    ``$VISGRASP_DASK_SCHEDULER``) sends them to a Dask cluster instead; ``device`` (default
    ``$VISGRASP_DEVICE``, else ``auto``) is where the networks run.  The record stores all three."""
    from .devices import describe, resolve_device, using_device
    from .timing import torch_threads

    exp = get(name)
    cfg = config or get_config(profile, seed)
    ds_name = exp.resolve_dataset(dataset)
    resolved = exp.resolve_params({**(params or {}), **kwargs})
    if threads is None and os.environ.get(THREADS_ENV):
        threads = int(os.environ[THREADS_ENV])
    if save:
        from .results import check_writable

        check_writable(out)
    dev = resolve_device(device)
    options = GridOptions(workers, scheduler, str(dev))
    ctx = Context(cfg, ds_name, data or {}, progress, out, save, experiment=name, params=resolved, grid=options,
                  grid_stats=GridStats(requested_workers=requested_workers(options)))
    with torch_threads(threads) as n_threads, using_device(dev):
        seed_everything(cfg.seed)
        t0 = time.perf_counter()
        outcome = exp.func(ctx, **resolved)
        wall = time.perf_counter() - t0
    record = ResultRecord(experiment=name, profile=cfg.profile, dataset=ds_name, metrics=outcome.metrics,
                          thesis=outcome.thesis, config={**cfg.to_dict(), "params": resolved}, seed=cfg.seed,
                          data_fingerprint=outcome.data_fingerprint, commit=git_commit(), wall_s=round(wall, 3),
                          notes=outcome.notes, params=exp.variant(resolved), code=source_fingerprint(),
                          threads=n_threads, depends_on=ctx.depends_on,
                          data_report=_data_report(outcome), device=describe(dev),
                          grid=ctx.grid_stats.as_dict() if ctx.stores or ctx.grid_stats.computed else {})
    if save:
        record.save(out)
        for store in ctx.stores:  # the cells are in the record now
            store.clear()
    return record, outcome


def _data_report(outcome: Outcome) -> dict[str, Any]:
    """The load report of the dataset an experiment ran on (what its loader dropped or repaired)."""
    from .results import summarise_report

    ds = outcome.artifacts.get("dataset")
    report = getattr(ds, "meta", {}).get("report") if ds is not None else None
    return summarise_report(report) if isinstance(report, dict) else {}


# ----------------------------------------------------------------------------- CLI commands


@dataclass(frozen=True)
class Command:
    """A ``visgrasp`` sub-command contributed by a part (``configure`` adds its arguments)."""

    name: str
    help: str
    configure: Callable[[Any], None]
    func: Callable[[Any], int]


_COMMANDS: dict[str, Command] = {}


def command(name: str, help: str, configure: Callable[[Any], None]):
    """Register ``func(args) -> exit code`` as ``visgrasp NAME``; ``configure(parser)`` adds its arguments."""
    def wrap(func):
        _COMMANDS[name] = Command(name, help, configure, func)
        return func
    return wrap


@dataclass(frozen=True)
class GripModelKind:
    """A kind of saved grip model ``visgrasp predict-grip`` can run: the file ``format`` it
    reads, ``load(path)``, ``predict(model, image, depth, path) -> dict`` (JSON-able), and
    ``draw(image, doc, path)`` with the drawing's file-name ``suffix``; ``uses_depth``: whether
    a depth image beside the photo is read.  Each part registers its own (in its ``commands``
    module), so the command needs no part to import another."""

    format: str
    what: str
    load: Callable[[str], Any]
    predict: Callable[..., dict]
    draw: Callable[..., None]
    suffix: str
    uses_depth: bool = True


_GRIP_MODELS: dict[str, GripModelKind] = {}


def grip_model_kind(kind: GripModelKind) -> GripModelKind:
    """Register a kind of grip model for ``predict-grip``."""
    _GRIP_MODELS[kind.format] = kind
    return kind


def grip_model_kinds() -> dict[str, GripModelKind]:
    """The registered kinds of grip model by file format (found in every part's ``commands`` module)."""
    _discover("commands")
    return dict(_GRIP_MODELS)


def commands() -> dict[str, Command]:
    """All part-contributed commands (found in every part's ``commands`` module)."""
    _discover("commands")
    return dict(sorted(_COMMANDS.items()))
