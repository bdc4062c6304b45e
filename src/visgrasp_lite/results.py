"""Results records: one JSON file per experiment run, and the thesis-beside-ours table.

A record says what was computed, how (config, seed, data fingerprint, code version and commit)
and when, so a number shown in the book can always be traced to the run that made it.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
import os
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

from . import __version__

RESULTS_ENV = "VISGRASP_RESULTS"
REQUIRED_FIELDS = (
    "experiment", "profile", "dataset", "metrics", "thesis", "config", "seed",
    "data_fingerprint", "version", "commit", "wall_s", "created",
)


def results_dir(path: str | os.PathLike | None = None) -> Path:
    """Where records go: ``path``, else ``$VISGRASP_RESULTS``, else ``results/`` in the cwd."""
    return Path(path or os.environ.get(RESULTS_ENV) or "results")


def git_commit(start: str | os.PathLike | None = None) -> str | None:
    """The git commit of the source tree (``+dirty`` when it has uncommitted changes), or None."""
    where = Path(start) if start else Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True,
                             text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=where, capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return sha + ("+dirty" if dirty else "") if sha else None


@dataclass
class ResultRecord:
    """One experiment run.  ``metrics`` and ``thesis`` are nested dicts of numbers.

    ``params`` are the experiment's parameters that differ from their defaults and change its
    results (they are part of the file name); ``config["params"]`` holds all of them.
    ``code`` is :func:`~visgrasp_lite.hashing.source_fingerprint` of the package that ran;
    ``depends_on`` lists the other experiments' records this one used, each saying whether it
    was computed in this run or reused, and from which file.  ``data_report`` counts what the
    dataset's loader skipped, dropped or repaired (its load report, for real datasets).
    ``device`` is where the networks ran (type and name); ``grid`` how its grids' cells ran
    (engine, workers, threads per cell, cells computed and reused, seconds per cell)."""

    experiment: str
    profile: str
    dataset: str
    metrics: dict[str, Any]
    thesis: dict[str, Any] = field(default_factory=dict)
    config: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    data_fingerprint: str = ""
    version: str = __version__
    commit: str | None = None
    wall_s: float = float("nan")
    created: str = ""
    notes: str = ""
    params: dict[str, Any] = field(default_factory=dict)
    code: str = ""
    threads: int | None = None
    depends_on: list[dict[str, Any]] = field(default_factory=list)
    data_report: dict[str, Any] = field(default_factory=dict)
    device: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @property
    def filename(self) -> str:
        """:func:`record_filename` of this record."""
        return record_filename(self.experiment, self.dataset, self.profile, self.params, self.seed)

    def save(self, directory: str | os.PathLike | None = None) -> Path:
        """Write the record atomically to ``directory`` (default :func:`results_dir`)."""
        out = results_dir(directory)
        out.mkdir(parents=True, exist_ok=True)
        if not self.created:
            self.created = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        path = out / self.filename
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        try:  # written beside, then renamed: an interrupted write leaves the previous record as it was
            tmp.write_text(json.dumps(self.to_dict(), indent=2, sort_keys=False, default=_json_default))
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> "ResultRecord":
        """Read a record; raise ``ValueError`` naming the file if it lacks a required field."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise RecordError(f"{path}: not a valid results record ({e})") from None
        except OSError as e:
            raise RecordError(f"{path}: cannot read the results record ({e.strerror or e})") from None
        if not isinstance(data, dict):
            raise RecordError(f"{path}: not a valid results record (a JSON {type(data).__name__}, not an object)")
        missing = [k for k in REQUIRED_FIELDS if k not in data]
        if missing:
            raise RecordError(f"{path}: results record lacks {', '.join(missing)}")
        known = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})


def summarise_report(report: dict[str, Any]) -> dict[str, Any]:
    """A loader's report for a record: numbers and names as they are, lists and mappings of
    files by their size (how many files or items)."""
    out: dict[str, Any] = {}
    for k, v in report.items():
        if isinstance(v, (list, tuple)):
            out[k] = len(v)
        elif isinstance(v, dict):
            vals = list(v.values())
            out[k] = int(sum(vals)) if vals and all(isinstance(x, (int, float)) for x in vals) else len(v)
        else:
            out[k] = v
    return out


class RecordError(ValueError):
    """A results record that cannot be read; the message names the file."""


def check_writable(directory: str | os.PathLike | None = None) -> Path:
    """The results folder, created if needed, after checking that a file can be written there
    (a read-only or full folder is an error before a run starts, not after it)."""
    out = results_dir(directory)
    try:
        _write_probe(out)
    except OSError as e:
        raise RecordError(f"{out}: cannot write results records here ({e.strerror or e})") from None
    return out


def _write_probe(folder: Path) -> None:
    """Make ``folder`` if needed and write and remove a small file in it; ``OSError`` if it cannot."""
    folder.mkdir(parents=True, exist_ok=True)
    probe = folder / f".write-test-{os.getpid()}"
    probe.write_text("ok")
    probe.unlink()


def check_model_path(path: str | os.PathLike) -> Path:
    """The file a network is to be saved to (``save_model_to``), checked before the training that
    makes it, so that a bad path is an error at the start and not the loss of the trained network
    at the end: not a folder, in a folder that exists or can be made and that takes a file."""
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{p}: save_model_to names a folder; give the model file's name")
    try:
        _write_probe(p.parent)
    except OSError as e:
        raise ValueError(f"{p}: cannot write a model file there ({e.strerror or e})") from None
    return p


def record_filename(experiment: str, dataset: str, profile: str, params: Mapping[str, Any] | None = None,
                    seed: int = 0) -> str:
    """``{experiment}__{dataset}__{profile}[__{key}={value}...][__seed={seed}].json``: one file
    per experiment, dataset, profile, set of non-default parameters and seed (the default seed 0
    is left out); the newest run of a cell replaces the last, and ``--param split=shape`` does
    not overwrite the ``split=image`` record, nor seed 1 the seed 0 one."""
    def safe(s: Any) -> str:
        return "".join(c if c.isalnum() or c in "-_.=" else "-" for c in str(s))

    def value(v: Any) -> str:
        if isinstance(v, (list, tuple)):
            return "-".join(value(x) for x in v)
        if isinstance(v, bool):
            return "true" if v else "false"
        return str(v)

    tail = "".join(f"__{safe(k)}={safe(value(v))}" for k, v in sorted((params or {}).items()))
    if seed:
        tail += f"__seed={int(seed)}"
    return f"{safe(experiment)}__{safe(dataset)}__{safe(profile)}{tail}.json"


def _json_default(o: Any) -> Any:
    try:
        import numpy as np
    except ImportError:  # pragma: no cover
        np = None
    if np is not None and isinstance(o, np.generic):
        return o.item()
    if np is not None and isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"cannot store {type(o).__name__} in a results record")


def load_record(experiment: str, dataset: str, profile: str, directory: str | os.PathLike | None = None,
                params: Mapping[str, Any] | None = None, seed: int = 0) -> ResultRecord:
    """The stored record of one experiment cell."""
    return ResultRecord.load(results_dir(directory) / record_filename(experiment, dataset, profile, params, seed))


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"woc": {"accuracy": 1}}`` -> ``{"woc.accuracy": 1}``."""
    flat: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            flat.update(flatten(v, key + "."))
        else:
            flat[key] = v
    return flat


def side_by_side(record: ResultRecord, keys: Iterable[str] | None = None,
                 only_thesis: bool = False):
    """A table (pandas DataFrame) with the thesis's value and this run's value for each metric.

    Rows are the flattened metric keys (``keys`` picks and orders them); ``only_thesis`` keeps
    the rows the thesis reports.  The caption-like ``attrs`` hold profile, seed and timing.
    """
    import pandas as pd

    ours = flatten(record.metrics)
    theirs = flatten(record.thesis)
    rows = list(keys) if keys is not None else list(dict.fromkeys([*theirs, *ours]))
    if only_thesis:
        rows = [r for r in rows if r in theirs]
    table = []
    for k in rows:
        t, o = theirs.get(k), ours.get(k)
        diff = o - t if _is_number(o) and _is_number(t) else None
        table.append({"metric": k, "thesis": t, "this run": o, "difference": diff})
    df = pd.DataFrame(table, columns=["metric", "thesis", "this run", "difference"]).set_index("metric")
    df.attrs.update(experiment=record.experiment, dataset=record.dataset, profile=record.profile,
                    seed=record.seed, wall_s=record.wall_s, created=record.created,
                    commit=record.commit, data_fingerprint=record.data_fingerprint)
    return df


def describe(record: ResultRecord) -> str:
    """One line saying how and when a record was made, to print under its table."""
    params = "".join(f", {k}={v}" for k, v in sorted(record.params.items()))
    threads = f", {record.threads} torch thread(s)" if record.threads else ""
    g = record.grid or {}
    if g.get("computed") or g.get("reused"):
        threads += (f", cells on {g.get('engine')} ({g.get('workers')} at once, {g.get('threads_per_cell')} thread(s) "
                    f"each; {g.get('computed')} computed, {g.get('reused')} reused)")
    if record.device and record.device.get("device", "cpu") != "cpu":
        threads += f", on {record.device.get('device')} ({record.device.get('name')})"
    elif record.device and record.device.get("torch_isa"):  # the CPU's kernels, where the record has them
        blas = f", BLAS {record.device['blas']}" if record.device.get("blas") else ""
        threads += f", on {record.device.get('name')} (torch {record.device['torch_isa']}{blas})"
    deps = "".join(f"; {d['experiment']} {'reused from ' + d['file'] if d.get('reused') else 'computed in this run'}"
                   for d in record.depends_on)
    return (f"{record.experiment} on {record.dataset}{params}, profile {record.profile}, seed {record.seed}, "
            f"data {record.data_fingerprint or '-'}, {record.wall_s:.1f} s{threads}, {record.created}, "
            f"visgrasp-lite {record.version} ({record.commit or 'no git commit'}, code {record.code or '-'}){deps}")


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and not (
        isinstance(x, float) and math.isnan(x))
