"""The thesis's checkable claims, the records that test them and the rules that decide them.

Each part's ``thesis`` module lists its chapter's claims with ``claims()``: a :class:`Claim`
names its thesis section, the experiment whose record tests it (:class:`Source`), the
:class:`Quantity` values it reads from that record (metric keys, with the thesis's value and,
where the record has one, the spread across folds), the :class:`Rule` that decides it, and
the book section that computes it.  :func:`evaluate` reads a results folder and decides
every claim on every dataset that has a record; a claim whose record is missing, or was made
by another config or code version, is "not run" with the reason, never a stale number.

The book's page *Results at a glance*, ``visgrasp report`` and the README's list are all made
from :func:`evaluate`, so none of them can claim more than the records show.  Run
``python -m visgrasp_lite.claims README.md --results DIR`` to refresh the README's list.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import math
import os
import pkgutil
import re
import statistics
import sys
import unicodedata
from dataclasses import dataclass, field
from dataclasses import replace as dc_replace
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from .config import get_config
from .hashing import source_fingerprint
from .registry import _show  # a parameter value as the command line writes it
from .results import ResultRecord, record_filename, results_dir
from .verdicts import fmt

NOT_RUN = "not run"
STATUSES = ("agrees", "disagrees", "undecided", NOT_RUN)
README_START, README_END = "<!-- claims:start -->", "<!-- claims:end -->"


# ----------------------------------------------------------------------------- declarations


@dataclass(frozen=True)
class Source:
    """The record of one experiment: ``params`` are the parameters it was run with (only those
    that differ from the defaults matter, as in the record's file name)."""

    experiment: str
    params: Mapping[str, Any] = field(default_factory=dict)
    where: Mapping[str, Any] = field(default_factory=dict)  # metric path -> the value the record must have

    def label(self) -> str:
        extra = "".join(f", {k}={_show(v)}" for k, v in sorted(self.params.items()))
        return f"{self.experiment}{extra}"


@dataclass(frozen=True)
class Quantity:
    """One number a claim is decided on, read from a record's metrics.

    ``keys`` are flattened metric paths (``"pooled.woc.accuracy_mean"``); ``how`` combines
    them: ``value`` (the one key), ``max``, ``min``, ``mean``, ``sum``, ``diff`` (first minus
    second), ``ratio`` (first over second) or ``max_diff`` (the largest of the differences of
    the pairs ``keys[0] - keys[1]``, ``keys[2] - keys[3]``, ...).  The thesis's value is
    ``thesis`` (a number, or a number per dataset) when given, else the same combination of
    the record's own ``thesis`` entries at ``thesis_keys`` (default: ``keys``).  ``spread``
    names the metric path(s) of this value's spread across folds (a standard deviation, or a
    list of values whose standard deviation is taken; ``a[].b`` reads field ``b`` of each item
    of list ``a``); with several, the largest counts.  ``source`` reads another record than
    the claim's (with several, the first usable one: a record must also have the values its
    source's ``where`` asks for)."""

    name: str
    keys: tuple[str, ...]
    how: str = "value"
    thesis: float | Mapping[str, float] | None = None
    spread: str | tuple[str, ...] | None = None
    source: Source | tuple[Source, ...] | None = None
    unit: str = " %"
    thesis_keys: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.how not in _HOW:
            raise ValueError(f"{self.name}: how={self.how!r} is not one of {', '.join(_HOW)}")
        if isinstance(self.keys, str):
            object.__setattr__(self, "keys", (self.keys,))

    def describe(self) -> str:
        keys = ", ".join(f"`{k}`" for k in self.keys)
        sources = (self.source,) if isinstance(self.source, Source) else (self.source or ())
        where = f" of {' or '.join(s.label() for s in sources)}" if sources else ""
        return keys + where if self.how == "value" else f"{self.how}({keys}){where}"


def _diff(v):
    return v[0] - v[1]


def _ratio(v):
    return v[0] / v[1] if v[1] else math.nan


def _max_diff(v):
    return max(v[i] - v[i + 1] for i in range(0, len(v) - 1, 2))


_HOW = {"value": lambda v: v[0], "max": max, "min": min, "mean": statistics.fmean, "sum": sum,
        "diff": _diff, "ratio": _ratio, "max_diff": _max_diff}


@dataclass(frozen=True)
class Rule:
    """How a claim is decided from its quantities (by name).

    ``kind`` is one of:

    - ``above``: ``a > b``, or ``a - b >= margin`` when a margin is given (``b`` a quantity, or
      ``value`` a number); ``expect=False`` turns it into "``a`` is not above ``b``";
    - ``at_least`` / ``at_most``: ``a >= b`` / ``a <= b`` (or ``value``);
    - ``within``: ``low <= a <= high``;
    - ``significant``: ``a`` (a p-value) below ``alpha`` is significant; ``expect`` says whether
      the thesis found the effect significant;
    - ``among_best``: quantity ``a`` is at most ``margin`` below the best of ``among``.

    The claim agrees when the rule holds."""

    kind: str
    a: str
    b: str | None = None
    value: float | None = None
    margin: float = 0.0
    expect: bool = True
    low: float | None = None
    high: float | None = None
    alpha: float = 0.05
    among: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        kinds = ("above", "at_least", "at_most", "within", "significant", "among_best")
        if self.kind not in kinds:
            raise ValueError(f"rule kind {self.kind!r} is not one of {', '.join(kinds)}")
        if self.kind in ("above", "at_least", "at_most") and (self.b is None) == (self.value is None):
            raise ValueError(f"rule {self.kind}: give either b (a quantity) or value (a number)")
        if self.kind == "within" and (self.low is None or self.high is None):
            raise ValueError("rule within: give low and high")
        if self.kind == "among_best" and not self.among:
            raise ValueError("rule among_best: give the quantities it is compared among")

    def names(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys([self.a, *([self.b] if self.b else []), *self.among]))

    def _other(self) -> str:
        return _term(self.b) if self.b is not None else f"{self.value:g}"

    def describe(self) -> str:
        """The rule in words, as the page shows it."""
        if self.kind == "above":
            by = f" by at least {self.margin:g}" if self.margin > 0 else ""
            return f"{self.a} {'above' if self.expect else 'not above'} {self._other()}{by}"
        if self.kind == "at_least":
            return f"{self.a} at least {self._other()}"
        if self.kind == "at_most":
            return f"{self.a} at most {self._other()}"
        if self.kind == "within":
            return f"{self.a} between {self.low:g} and {self.high:g}"
        if self.kind == "significant":
            return f"{self.a} {'below' if self.expect else 'not below'} {self.alpha:g} (significant)" \
                if self.expect else f"{self.a} at least {self.alpha:g} (not significant)"
        return f"{self.a} within {self.margin:g} of the best of {', '.join(self.among)}"

    def decide(self, v: Mapping[str, float | None]) -> tuple[bool | None, float | None, str]:
        """``(holds, distance, text)``: whether the rule holds for values ``v``, how far the
        deciding difference is from the rule's threshold (in the values' unit; None for a
        p-value), and a sentence with the numbers.  ``holds`` is None when a value is missing."""
        missing = [n for n in self.names() if not _ok(v.get(n))]
        if missing:
            return None, None, f"no value for {', '.join(missing)}"
        a = v[self.a]
        other = v[self.b] if self.b is not None else self.value
        if self.kind == "above":  # strictly above; by at least ``margin`` when one is given
            d = a - other - self.margin
            holds = (d >= 0 if self.margin > 0 else d > 0) == self.expect
            return holds, d, f"{_term(self.a)} - {self._other()} = {a - other:+.2f}" + (
                f" (threshold {self.margin:g})" if self.margin else "")
        if self.kind == "at_least":
            return a >= other, a - other, f"{_term(self.a)} - {self._other()} = {a - other:+.2f}"
        if self.kind == "at_most":
            return a <= other, other - a, f"{self._other()} - {_term(self.a)} = {other - a:+.2f}"
        if self.kind == "within":
            d = min(a - self.low, self.high - a)
            return self.low <= a <= self.high, d, f"{self.a} = {a:.2f}, range {self.low:g} to {self.high:g}"
        if self.kind == "significant":
            sig = a < self.alpha
            return sig == self.expect, None, f"p = {a:.3g}: {'significant' if sig else 'not significant'} at {self.alpha:g}"
        best = max(self.among, key=lambda n: v[n])
        d = self.margin - (v[best] - a)
        return d >= 0, d, f"best {best} {v[best]:.2f}, {self.a} {a:.2f} ({v[best] - a:.2f} behind)"


def _term(name: str) -> str:
    """A quantity's name inside a difference: in parentheses when it is a sum or difference itself."""
    return f"({name})" if " + " in name or " - " in name else name


@dataclass(frozen=True)
class Claim:
    """One checkable claim of the thesis: what it says, where, the numbers that test it, the
    rule that decides it and the book section (notebook stem, heading) that computes it.
    ``datasets`` limits where it is checked (default: every dataset of the experiment)."""

    id: str
    section: str
    statement: str
    source: Source
    quantities: tuple[Quantity, ...]
    rule: Rule
    chapter: tuple[str, str]
    datasets: tuple[str, ...] | None = None
    note: str = ""

    def __post_init__(self) -> None:
        names = {q.name for q in self.quantities}
        unknown = [n for n in self.rule.names() if n not in names]
        if unknown:
            raise ValueError(f"claim {self.id}: the rule uses {unknown}, which are not among its quantities")

    def quantity(self, name: str) -> Quantity:
        return next(q for q in self.quantities if q.name == name)


@dataclass(frozen=True)
class ThesisTable:
    """A thesis table drawn beside this run's numbers: each row ``(label, key, thesis)``
    reads metric ``key`` of ``source``'s record and sets it beside the thesis's value."""

    ref: str
    source: Source
    rows: tuple[tuple[str, str, float | None], ...]
    datasets: tuple[str, ...] | None = None


def _parts(attr: str) -> list:
    """What every part's ``thesis`` module returns from ``attr()``."""
    out: list = []
    here = Path(__file__).resolve().parent
    for info in sorted(pkgutil.iter_modules([str(here)]), key=lambda i: i.name):
        name = f"{__package__}.{info.name}.thesis"
        if info.ispkg and importlib.util.find_spec(name) is not None:
            module = importlib.import_module(name)
            if hasattr(module, attr):
                out.extend(getattr(module, attr)())
    return out


def collect() -> list[Claim]:
    """Every part's claims, in thesis order; ids are unique."""
    claims = sorted(_parts("claims"), key=lambda c: _order(c.section))
    seen: set[str] = set()
    for c in claims:
        if c.id in seen:
            raise ValueError(f"two claims have the id {c.id!r}")
        seen.add(c.id)
    return claims


def tables() -> list[ThesisTable]:
    """Every part's thesis tables (for the dot plots), in thesis order."""
    return sorted(_parts("tables"), key=lambda t: _order(t.ref))


def _order(section: str) -> tuple:
    m = re.search(r"(\d+(?:\.\d+)*)", section)
    return tuple(int(x) for x in m.group(1).split(".")) if m else (99,)


# ----------------------------------------------------------------------------- reading records


@dataclass(frozen=True)
class Run:
    """A results folder read at one profile and seed; ``check_code`` refuses records made by
    another code version than the installed one (the book's rule: no stale numbers)."""

    directory: Path
    profile: str
    seed: int = 0
    check_code: bool = True

    def label(self) -> str:
        return f"{self.directory} ({self.profile}, seed {self.seed})"


def open_run(directory: str | os.PathLike | None = None, profile: str | None = None, seed: int | None = None,
             check_code: bool = True) -> Run:
    """A :class:`Run` of ``directory`` (default: the results folder).  ``profile`` defaults to
    the profile most of its records have (else the active profile), ``seed`` to the active one."""
    d = results_dir(directory)
    if profile is None:
        counts: dict[str, int] = {}
        for f in d.glob("*.json") if d.is_dir() else ():
            parts = f.stem.split("__")
            if len(parts) >= 3 and parts[2] in ("smoke", "fast", "full"):
                counts[parts[2]] = counts.get(parts[2], 0) + 1
        profile = max(counts, key=counts.get) if counts else get_config().profile
    return Run(d, profile, get_config(profile).seed if seed is None else int(seed), check_code)


class _Records:
    """Records of one run, loaded once each, with the reason a record cannot be used."""

    def __init__(self, run: Run) -> None:
        self.run = run
        self._cache: dict[tuple, tuple[ResultRecord | None, str]] = {}
        cfg = get_config(run.profile, run.seed)
        self._config = json.loads(json.dumps(cfg.to_dict(), default=str))
        self._code = source_fingerprint()
        self.foreign: set[str] = set()  # records of another code version, used because check_code is off

    def get(self, source: Source | Sequence[Source], dataset: str) -> tuple[ResultRecord | None, str]:
        """The first usable record of ``source`` (or of the first of several that has one)."""
        whys = []
        for src in (source,) if isinstance(source, Source) else source:
            key = (src.experiment, dataset, json.dumps(dict(src.params), sort_keys=True, default=str))
            if key not in self._cache:
                self._cache[key] = self._load(src, dataset)
            rec, why = self._cache[key]
            if rec is not None:
                bad = [k for k, v in src.where.items() if _path(rec.metrics, k) != v]
                if not bad:
                    return rec, ""
                why = f"{rec.filename} has {bad[0]} = {_path(rec.metrics, bad[0])!r}, not {src.where[bad[0]]!r}"
            whys.append(why)
        return None, "; ".join(whys)

    def _load(self, source: Source, dataset: str) -> tuple[ResultRecord | None, str]:
        name = record_filename(source.experiment, dataset, self.run.profile, _variant(source), self.run.seed)
        path = self.run.directory / name
        if not path.is_file():
            return None, f"no record {name} in {self.run.directory}"
        try:
            rec = ResultRecord.load(path)
        except (ValueError, OSError) as e:
            return None, f"{name} cannot be read ({e})"
        stored = {k: v for k, v in rec.config.items() if k != "params"}
        if stored != self._config:
            return None, f"{name} was made with another {self.run.profile} config than this code's"
        if rec.code != self._code:
            if self.run.check_code:
                return None, f"{name} was made by another code version ({rec.code or '-'}, installed {self._code})"
            self.foreign.add(name)
        return rec, ""


def _variant(source: Source) -> dict[str, Any]:
    """The parameters that differ from the experiment's defaults (what the file name holds)."""
    if not source.params:
        return {}
    from . import registry

    exp = registry.get(source.experiment)
    return exp.variant(exp.resolve_params(dict(source.params)))


def _path(d: Any, key: str) -> Any:
    """The value at a flattened metric path; ``a[].b`` maps over list ``a``."""
    if "[]" in key:
        head, _, tail = key.partition("[].")
        items = _path(d, head)
        return [_path(i, tail) for i in items] if isinstance(items, list) else None
    for part in key.split("."):
        if not isinstance(d, Mapping) or part not in d:
            return None
        d = d[part]
    return d


def _number(x: Any) -> float | None:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return None
    return None if math.isnan(x) else float(x)


def _ok(x: Any) -> bool:
    return _number(x) is not None


def _combine(q: Quantity, d: Mapping[str, Any]) -> float | None:
    vals = [_number(_path(d, k)) for k in q.keys]
    if any(v is None for v in vals):
        return None
    out = _HOW[q.how](vals)
    return _number(out)


def _spread(q: Quantity, d: Mapping[str, Any]) -> float | None:
    out = []
    for key in (q.spread,) if isinstance(q.spread, str) else (q.spread or ()):
        x = _path(d, key)
        if isinstance(x, list):
            nums = [_number(v) for v in x]
            x = statistics.stdev(nums) if len(nums) > 1 and all(v is not None for v in nums) else None
        if _number(x) is not None:
            out.append(float(x))
    return max(out) if out else None


def _thesis_value(q: Quantity, rec: ResultRecord, dataset: str) -> float | None:
    if q.thesis is not None:
        return q.thesis.get(dataset) if isinstance(q.thesis, Mapping) else float(q.thesis)
    keys = q.keys if q.thesis_keys is None else q.thesis_keys  # () : the thesis gives no number
    return _combine(dc_replace(q, keys=tuple(keys)), rec.thesis) if keys else None


# ----------------------------------------------------------------------------- findings


@dataclass
class Finding:
    """One claim decided on one dataset: the status (agrees, disagrees, undecided, not run),
    this run's and the thesis's value of each quantity, the spread across folds (or seeds) of
    the deciding difference and whether the decision lies within it, and the sentence that
    says what decided it (or why it was not run)."""

    claim: Claim
    dataset: str
    status: str
    values: dict[str, float | None] = field(default_factory=dict)
    thesis: dict[str, float | None] = field(default_factory=dict)
    spread: float | None = None
    within_spread: bool | None = None
    text: str = ""
    records: list[str] = field(default_factory=list)
    profile: str = ""
    seeds: list[int] = field(default_factory=list)
    per_seed: list[str] = field(default_factory=list)  # the status in each seed's run
    seed_values: dict[str, list[float | None]] = field(default_factory=dict)

    @property
    def decided(self) -> bool:
        return self.status in ("agrees", "disagrees")

    def values_text(self, which: str = "values") -> str:
        vals = getattr(self, which)
        if not vals:
            return "-"
        out = []
        for q in self.claim.quantities:
            v = vals.get(q.name)
            if v is None and which == "thesis":
                continue
            sd = ""
            if which == "values" and self.seed_values.get(q.name) and len(self.seed_values[q.name]) > 1:
                xs = [x for x in self.seed_values[q.name] if x is not None]
                if len(xs) > 1:
                    sd = f" ± {statistics.stdev(xs):.2f} over {len(xs)} seeds"
            out.append(f"{q.name} {_fmt(v, q.unit)}{sd}")
        return "; ".join(out) or "-"

    def verdict_text(self) -> str:
        """The status with the rule that decided it and, for a decided claim, its spread."""
        if self.status == NOT_RUN:
            return f"not run: {self.text}"
        out = f"{self.status} ({self.claim.rule.describe()}: {self.text})"
        ran = [s for s in self.per_seed if s != NOT_RUN]
        if len(self.per_seed) > 1:
            out += f"; agrees in {sum(s == 'agrees' for s in ran)} of the {len(ran)} seeds with records"
        if self.within_spread is not None and self.spread is not None:
            if self.within_spread:
                out += (f"; the difference lies within the spread ({self.spread:.2f}), so "
                        f"{'the disagreement' if self.status == 'disagrees' else 'the agreement'} is not beyond noise")
            else:
                out += f"; beyond the spread ({self.spread:.2f})"
        return out


def _fmt(v: float | None, unit: str) -> str:
    if unit == "p":
        return "n/a" if v is None else f"{v:.3g}"
    digits = 1 if unit == " %" else 2
    return fmt(v, unit, digits)


def datasets_of(claim: Claim) -> tuple[str, ...]:
    """The datasets a claim can be checked on: its own list, else its experiment's."""
    if claim.datasets:
        return claim.datasets
    from . import registry

    return registry.get(claim.source.experiment).datasets


def _decide_one(claim: Claim, dataset: str, records: _Records) -> Finding:
    values: dict[str, float | None] = {}
    thesis: dict[str, float | None] = {}
    spreads: list[float] = []
    used: list[str] = []
    for q in claim.quantities:
        src = q.source or claim.source
        rec, why = records.get(src, dataset)
        if rec is None:
            return Finding(claim, dataset, NOT_RUN, text=why, profile=records.run.profile, seeds=[records.run.seed])
        if rec.filename not in used:
            used.append(rec.filename)
        values[q.name] = _combine(q, rec.metrics)
        thesis[q.name] = _thesis_value(q, rec, dataset)
        s = _spread(q, rec.metrics)
        if s is not None and q.name in claim.rule.names():
            spreads.append(s)
    f = _finish(claim, dataset, values, thesis, max(spreads) if spreads else None, used, records.run)
    foreign = [u for u in used if u in records.foreign]
    if foreign:
        f.text += f" [from another code version: {', '.join(foreign)}]"
    return f


def _finish(claim: Claim, dataset: str, values, thesis, spread, used, run: Run, seeds=None) -> Finding:
    holds, dist, text = claim.rule.decide(values)
    status = "undecided" if holds is None else ("agrees" if holds else "disagrees")
    within = None if dist is None or spread is None or holds is None else abs(dist) <= spread
    return Finding(claim, dataset, status, values, thesis, spread, within, text, used, run.profile,
                   seeds or [run.seed])


def evaluate(run: Run | str | os.PathLike | None = None, claims: Sequence[Claim] | None = None,
             seeds: Sequence[int] | None = None, datasets: str = "found") -> list[Finding]:
    """Every claim decided on the records of ``run`` (a :class:`Run`, or a folder for
    :func:`open_run`).  ``datasets="found"`` checks each claim on its synthetic dataset and on
    every real dataset that has a record or is located (``VISGRASP_COIL100``, ...);
    ``"all"`` lists every dataset of the claim.  With several ``seeds`` each claim's values are
    the mean over the seeds' records, its verdict is decided on the means, the spread is the
    larger of the spread across folds and the standard deviation across seeds, and the status
    in each seed's run is kept (``per_seed``)."""
    from .paths import locate

    run = run if isinstance(run, Run) else open_run(run)
    claims = list(claims or collect())
    seeds = list(seeds) if seeds else [run.seed]
    runs = [Run(run.directory, run.profile, s, run.check_code) for s in seeds]
    readers = [_Records(r) for r in runs]
    out: list[Finding] = []
    for claim in claims:
        for ds in datasets_of(claim):
            per = [_decide_one(claim, ds, rd) for rd in readers]
            real = ds in ("coil100", "aloi", "cornell")
            if datasets == "found" and real and all(f.status == NOT_RUN for f in per) and not locate(ds).found:
                continue
            out.append(per[0] if len(per) == 1 else _merge(claim, ds, per, run, seeds))
    return out


def _merge(claim: Claim, ds: str, per: list[Finding], run: Run, seeds: list[int]) -> Finding:
    """One finding from the same claim in several seeds' runs."""
    done = [f for f in per if f.status != NOT_RUN]
    if not done:
        f = per[0]
        f.seeds, f.per_seed = seeds, [p.status for p in per]
        return f
    names = [q.name for q in claim.quantities]
    seed_values = {n: [f.values.get(n) for f in done] for n in names}
    means = {n: (statistics.fmean([x for x in xs if x is not None]) if any(x is not None for x in xs) else None)
             for n, xs in seed_values.items()}
    spreads = [f.spread for f in done if f.spread is not None]
    # the seed-to-seed spread of the deciding difference: of each seed's distance from the threshold
    dists = [claim.rule.decide(f.values)[1] for f in done]
    dists = [d for d in dists if d is not None]
    if len(dists) > 1:
        spreads.append(statistics.stdev(dists))
    f = _finish(claim, ds, means, done[0].thesis, max(spreads) if spreads else None,
                sorted({r for p in done for r in p.records}), run, seeds)
    f.per_seed = [p.status for p in per]
    f.seed_values = seed_values
    missing = [s for s, p in zip(seeds, per) if p.status == NOT_RUN]
    if missing:
        f.text += f" (seeds {', '.join(map(str, missing))} not run)"
    return f


def seeds_found(run: Run | str | os.PathLike | None = None) -> list[int]:
    """The seeds that have records of ``run``'s profile in its folder."""
    run = run if isinstance(run, Run) else open_run(run)
    found = set()
    for f in run.directory.glob(f"*__{run.profile}*.json") if run.directory.is_dir() else ():
        m = re.search(r"__seed=(\d+)\.json$", f.name)
        found.add(int(m.group(1)) if m else 0)
    return sorted(found)


# ----------------------------------------------------------------------------- output


def anchor(heading: str) -> str:
    """The HTML id Sphinx gives a heading (docutils' ``make_id``): lower case, ASCII, runs of
    other characters as one hyphen, no leading digits or hyphens."""
    s = unicodedata.normalize("NFKD", heading).encode("ascii", "ignore").decode().lower()
    s = re.sub(r"[^a-z0-9]+", "-", s)
    s = re.sub(r"^[^a-z]+", "", s).rstrip("-")
    return s


def link(claim: Claim) -> str:
    """The book page and section that compute a claim, as a relative HTML link target."""
    stem, heading = claim.chapter
    return f"{stem}.html" + (f"#{anchor(heading)}" if heading else "")


def rows(findings: Iterable[Finding]) -> list[dict[str, Any]]:
    """One plain dictionary per finding (what the table, Markdown and JSON show)."""
    out = []
    for f in findings:
        c = f.claim
        out.append({"claim": c.id, "section": c.section, "statement": c.statement, "dataset": f.dataset,
                    "thesis": f.values_text("thesis"), "this run": f.values_text("values"), "status": f.status,
                    "verdict": f.verdict_text(), "rule": c.rule.describe(), "profile": f.profile,
                    "seeds": ",".join(map(str, f.seeds)), "records": ", ".join(f.records),
                    "chapter": f"{c.chapter[0]}: {c.chapter[1]}", "link": link(c),
                    "values": f.values, "thesis_values": f.thesis, "spread": f.spread,
                    "within_spread": f.within_spread, "per_seed": f.per_seed})
    return out


def table(findings: Iterable[Finding]):
    """The findings as a pandas DataFrame, a row per claim and dataset."""
    import pandas as pd

    cols = ["claim", "section", "statement", "dataset", "thesis", "this run", "verdict", "profile"]
    return pd.DataFrame([{k: r[k] for k in cols} for r in rows(findings)], columns=cols)


def summary(findings: Sequence[Finding]) -> dict[str, int]:
    """How many findings have each status."""
    return {s: sum(f.status == s for f in findings) for s in STATUSES}


def summary_sentence(findings: Sequence[Finding]) -> str:
    """What the records show, counted: the sentence the introduction and the README print."""
    n = summary(findings)
    claims = len({f.claim.id for f in findings})
    datasets = sorted({f.dataset for f in findings if f.status != NOT_RUN})
    prof = sorted({f.profile for f in findings})
    return (f"Of the {claims} claims of the thesis that this book checks, on {len(findings)} claim-dataset pairs "
            f"({', '.join(datasets) or 'no dataset'}; profile {', '.join(prof)}), {n['agrees']} agree with the "
            f"thesis, {n['disagrees']} disagree, {n['undecided']} are undecided and {n[NOT_RUN]} were not run.")


def to_markdown(findings: Sequence[Finding]) -> str:
    """A Markdown table of the findings."""
    lines = ["| claim | section | dataset | thesis | this run | verdict |", "|---|---|---|---|---|---|"]
    for r in rows(findings):
        cell = lambda s: str(s).replace("|", "\\|")  # noqa: E731
        lines.append(f"| {cell(r['statement'])} | {r['section']} | {r['dataset']} | {cell(r['thesis'])} | "
                     f"{cell(r['this run'])} | {cell(r['verdict'])} |")
    return "\n".join(lines)


def to_text(findings: Sequence[Finding]) -> str:
    """The findings for a terminal: one block per claim and dataset."""
    out = []
    for r in rows(findings):
        out.append(f"[{r['status']:>9}] {r['claim']} ({r['section']}, {r['dataset']}): {r['statement']}\n"
                   f"            thesis: {r['thesis']}\n            this run: {r['this run']}\n"
                   f"            {r['verdict']}")
    out.append(summary_sentence(findings))
    return "\n".join(out)


def to_json(findings: Sequence[Finding]) -> str:
    return json.dumps({"findings": rows(findings), "summary": summary(findings)}, indent=1, default=str)


_COLOURS = {"agrees": "#1a7f37", "disagrees": "#cf222e", "undecided": "#9a6700", NOT_RUN: "#6e7781"}


def to_html(findings: Sequence[Finding]) -> str:
    """The findings as an HTML table with each claim linked to the section that computes it
    (the page's table; HTML so the links need no cross-reference targets)."""
    from html import escape

    head = "".join(f"<th>{h}</th>" for h in ("claim", "section", "dataset", "thesis", "this run", "verdict",
                                             "profile"))
    body = []
    for r in rows(findings):
        colour = _COLOURS[r["status"]]
        body.append(f"<tr><td><a href=\"{escape(r['link'])}\">{escape(r['statement'])}</a></td>"
                    f"<td>{escape(r['section'])}</td><td>{escape(r['dataset'])}</td><td>{escape(r['thesis'])}</td>"
                    f"<td>{escape(r['this run'])}</td><td><b style=\"color:{colour}\">{escape(r['status'])}</b>"
                    f"{escape(r['verdict'][len(r['status']):])}</td><td>{escape(r['profile'])}</td></tr>")
    return f"<table class=\"claims\"><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def compare(a: Sequence[Finding], b: Sequence[Finding], names: tuple[str, str] = ("A", "B")):
    """Two runs' findings side by side (a pandas DataFrame): each claim and dataset, both runs'
    values and statuses, the difference of each quantity and whether the verdict changed."""
    import pandas as pd

    fb = {(f.claim.id, f.dataset): f for f in b}
    keys = list(dict.fromkeys([(f.claim.id, f.dataset) for f in a] + list(fb)))
    fa = {(f.claim.id, f.dataset): f for f in a}
    out = []
    for key in keys:
        x, y = fa.get(key), fb.get(key)
        claim = (x or y).claim
        diffs = []
        for q in claim.quantities:
            vx = x.values.get(q.name) if x else None
            vy = y.values.get(q.name) if y else None
            if vx is not None and vy is not None:
                diffs.append(f"{q.name} {vy - vx:+.2f}")
        sx, sy = (x.status if x else NOT_RUN), (y.status if y else NOT_RUN)
        out.append({"claim": claim.id, "dataset": key[1], f"{names[0]}": x.values_text() if x else "-",
                    f"{names[0]} verdict": sx, f"{names[1]}": y.values_text() if y else "-",
                    f"{names[1]} verdict": sy, f"{names[1]} - {names[0]}": "; ".join(diffs) or "-",
                    "verdict changed": "yes" if sx != sy else ""})
    return pd.DataFrame(out)


def frame_markdown(df) -> str:
    """A pandas DataFrame as a Markdown table (without the optional ``tabulate`` package)."""
    cell = lambda x: str(x).replace("|", "\\|")  # noqa: E731
    lines = ["| " + " | ".join(map(cell, df.columns)) + " |", "|" + "---|" * len(df.columns)]
    lines += ["| " + " | ".join(cell(x) for x in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- figures


def table_values(t: ThesisTable, run: Run) -> dict[str, list[tuple[str, float | None, float | None]]]:
    """For each dataset with a usable record, the rows of thesis table ``t`` as
    ``(label, thesis, this run)``."""
    rd = _Records(run)
    out: dict[str, list] = {}
    from . import registry

    for ds in t.datasets or registry.get(t.source.experiment).datasets:
        rec, _ = rd.get(t.source, ds)
        if rec is None:
            continue
        vals = []
        for label, key, th in t.rows:
            vals.append((label, th, _number(_path(rec.metrics, key))))
        out[ds] = vals
    return out


def table_figure(t: ThesisTable, run: Run):
    """A dot plot of thesis table ``t``: per row, the thesis's value (black cross) and this
    run's on each dataset (coloured dots); None when no dataset has a usable record."""
    import matplotlib.pyplot as plt

    data = table_values(t, run)
    if not data:
        return None
    labels = [r[0] for r in t.rows]
    fig, ax = plt.subplots(figsize=(6.4, 0.28 * len(labels) + 1.2))
    y = list(range(len(labels)))
    first = next(iter(data.values()))
    ax.scatter([r[1] if r[1] is not None else math.nan for r in first], y, marker="x", color="black",
               label="thesis", zorder=3)
    for i, (ds, vals) in enumerate(data.items()):
        ax.scatter([v[2] if v[2] is not None else math.nan for v in vals], [yy + 0.12 * (i + 1) for yy in y],
                   s=22, label=f"this run, {ds}", zorder=2)
    ax.set_yticks(y, labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("%")
    ax.grid(axis="x", alpha=0.3)
    ax.set_title(f"{t.ref}: the thesis against this run ({run.profile}, seed {run.seed})", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


# ----------------------------------------------------------------------------- README


def readme_block(findings: Sequence[Finding], run: Run) -> str:
    """The README's list: every claim with its thesis section, the rule and the verdict on each
    dataset in ``run``'s records, with where and when those records were made."""
    created = sorted({r.created for r in _records_used(findings, run)})
    commits = sorted({r.commit or "-" for r in _records_used(findings, run)})
    when = (f"From the records of the `{run.profile}` profile, seed {run.seed}, made {created[0][:10]} to "
            f"{created[-1][:10]} at commit(s) {', '.join(c[:10] for c in commits)}") if created else \
        f"No usable records of the `{run.profile}` profile were found"
    lines = [f"{when} (generated by `python -m visgrasp_lite.claims README.md --results DIR`). "
             + summary_sentence(findings), "",
             "| claim | thesis section | rule | verdicts |", "|---|---|---|---|"]
    by_claim: dict[str, list[Finding]] = {}
    for f in findings:
        by_claim.setdefault(f.claim.id, []).append(f)
    for claim in collect():
        fs = by_claim.get(claim.id, [])
        verdicts = "; ".join(f"{f.dataset}: {f.status}" for f in fs) or NOT_RUN
        lines.append(f"| {claim.statement} | {claim.section} | {claim.rule.describe()} | {verdicts} |")
    return "\n".join(lines)


def _records_used(findings: Sequence[Finding], run: Run) -> list[ResultRecord]:
    out = []
    for name in sorted({r for f in findings for r in f.records}):
        try:
            out.append(ResultRecord.load(run.directory / name))
        except (ValueError, OSError):
            continue
    return out


def refresh_readme(path: str | os.PathLike, run: Run) -> bool:
    """Rewrite the list between the README's claims markers; True when it changed."""
    path = Path(path)
    text = path.read_text()
    start, end = text.index(README_START) + len(README_START), text.index(README_END)
    new = text[:start] + "\n" + readme_block(evaluate(run, datasets="found"), run) + "\n" + text[end:]
    if new != text:
        path.write_text(new)
    return new != text


if __name__ == "__main__":  # pragma: no cover
    import argparse

    ap = argparse.ArgumentParser(description="refresh the README's list of claims from a results folder")
    ap.add_argument("readme", nargs="?", default="README.md")
    ap.add_argument("--results", default=None)
    ap.add_argument("--profile", default=None)
    a = ap.parse_args()
    # the package's own module, not this __main__ copy: the parts' claims are made of its classes
    pkg = importlib.import_module("visgrasp_lite.claims")
    changed = pkg.refresh_readme(a.readme, pkg.open_run(a.results, a.profile))
    print("README claims list", "updated" if changed else "already up to date", file=sys.stderr)
