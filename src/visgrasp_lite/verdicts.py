"""Verdicts: sentences that compare this run with the thesis and can come out either way.

A :class:`Verdict` holds the claim, the numbers it was decided on and the outcome (``holds``:
True, False, or None when this run cannot decide, e.g. with too few folds for a test).  Its
text is written from those numbers by the function that decided it, so a chapter never prints
a comparison that was not computed.  Each part's ``report`` module builds its chapter's
verdicts with the helpers below; the unit tests flip each verdict by changing its numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable


@dataclass(frozen=True)
class Verdict:
    """One checked claim: ``holds`` is True (agrees), False (disagrees) or None (undecided);
    ``text`` says what this run found, with the numbers (the claim itself is not repeated)."""

    claim: str
    holds: bool | None
    text: str
    numbers: dict[str, float] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return {True: "agrees", False: "disagrees", None: "undecided"}[self.holds]


def _ok(x: float | None) -> bool:
    return x is not None and not (isinstance(x, float) and math.isnan(x))


def fmt(x: float | None, unit: str = " %", digits: int = 1) -> str:
    """A number as the chapters print it (``n/a`` for a missing value)."""
    return f"{x:.{digits}f}{unit}" if _ok(x) else "n/a"


def _as(holds: bool, ours: bool) -> str:
    if ours:
        return "as this book expected" if holds else "not as this book expected"
    return "as in the thesis" if holds else "unlike the thesis"


def higher(claim: str, a_name: str, a: float | None, b_name: str, b: float | None, unit: str = " %",
           margin: float = 0.0, expect: bool = True, ours: bool = False) -> Verdict:
    """Does ``a`` exceed ``b`` by more than ``margin``?  ``expect`` is what the thesis found
    (True: a above b), or this book expects when ``ours``; the verdict agrees when this run
    finds the same."""
    numbers = {a_name: a, b_name: b}
    if not (_ok(a) and _ok(b)):
        return Verdict(claim, None, f"not decided ({a_name} {fmt(a, unit)}, {b_name} {fmt(b, unit)}).", numbers)
    above = a - b > margin
    digits = 1 if unit == " %" else 2
    while a != b and round(a - b, digits) == 0 and digits < 6:  # show enough digits to see the difference
        digits += 1
    diff = f"{a - b:+.{digits}f}" + (" points" if unit == " %" else unit)
    word = "above" if a > b else "below" if a < b else "equal to"
    if margin and a > b and not above:
        word = f"above, but by no more than {margin:g},"
    holds = above == expect
    return Verdict(claim, holds, f"{a_name} {fmt(a, unit)} is {word} {b_name} {fmt(b, unit)} ({diff}): "
                                 f"{_as(holds, ours)}.", numbers)


def at_least(claim: str, a_name: str, a: float | None, b_name: str, b: float | None, unit: str = " %") -> Verdict:
    """Does ``a`` reach ``b`` (``a >= b``)?  The thesis's finding is that it does."""
    numbers = {a_name: a, b_name: b}
    if not (_ok(a) and _ok(b)):
        return Verdict(claim, None, f"not decided ({a_name} {fmt(a, unit)}, {b_name} {fmt(b, unit)}).", numbers)
    holds = a >= b
    diff = f"{a - b:+.1f} points" if unit == " %" else f"{a - b:+.2f}{unit}"
    return Verdict(claim, holds, f"{a_name} {fmt(a, unit)} {'reaches' if holds else 'falls short of'} {b_name} "
                                 f"{fmt(b, unit)} ({diff}).", numbers)


def within(claim: str, name: str, value: float | None, lo: float, hi: float, unit: str = " points") -> Verdict:
    """Is ``value`` between ``lo`` and ``hi`` (inclusive)?  The thesis's finding is that it is
    (say a cost of "about 2 %", taken as 0 to 5 points)."""
    numbers = {name: value, "low": lo, "high": hi}
    if not _ok(value):
        return Verdict(claim, None, f"not decided ({name} {fmt(value, unit)}).", numbers)
    holds = lo <= value <= hi
    where = "within" if holds else ("below" if value < lo else "above")
    return Verdict(claim, holds, f"{name} is {fmt(value, unit)}, {where} {lo:g} to {hi:g}{unit}: "
                                 f"{_as(holds, False)}.", numbers)


def significant(claim: str, p: float | None, statistic: str, expect: bool, alpha: float = 0.05) -> Verdict:
    """Is ``p`` below ``alpha``?  ``expect`` is whether the thesis found the effect significant."""
    if not _ok(p):
        return Verdict(claim, None, f"{statistic}, not decided (too few folds for the test).", {"p": p})
    sig = p < alpha
    holds = sig == expect
    return Verdict(claim, holds, f"{statistic}, p = {p:.3g}: {'significant' if sig else 'not significant'} "
                                 f"at {alpha:g}, {'as in the thesis' if holds else 'unlike the thesis'}.", {"p": p})


def beyond_spread(claim: str, diff: float | None, spread: float | None, what: str) -> Verdict:
    """Is a difference ``diff`` larger than ``spread`` (say the standard deviation across
    folds)?  ``holds`` is False when it is within: this run's data do not decide it."""
    numbers = {"difference": diff, "spread": spread}
    if not (_ok(diff) and _ok(spread)):
        return Verdict(claim, None, "no spread to compare with (one fold).", numbers)
    beyond = abs(diff) > spread
    return Verdict(claim, beyond, f"the difference, {diff:+.1f} points, is {'larger than' if beyond else 'within'} "
                                  f"{what} ({spread:.1f} points)"
                                  f"{'' if beyond else ', so this run does not decide it'}.", numbers)


def to_markdown(verdicts: Iterable[Verdict], title: str | None = None) -> str:
    """The verdicts as a Markdown list: each claim, then what this run found, tagged agrees /
    disagrees / undecided."""
    lines = [f"**{title}.**", ""] if title else []
    lines += [f"- **{v.claim}** ({v.label}): {v.text}" for v in verdicts]
    return "\n".join(lines)
