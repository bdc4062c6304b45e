"""What this book reproduces of the thesis, item by item, generated from the parts' own lists.

Each part's ``thesis`` module has a function ``coverage(config)`` that returns a
:class:`ThesisItem` per table, figure or result of its thesis chapter: whether it is
reproduced, partly reproduced, simulated, only quoted, or not reproduced, in which chapter of
the book, and what differs in the given profile.  The book's page *What this book reproduces*
and the README's list are made from :func:`collect`, so neither can claim more than the parts
declare.  Run ``python -m visgrasp_lite.coverage README.md`` to refresh the README's list.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

from .config import Config, get_config

STATUSES = ("reproduced", "partly", "simulated", "analogue", "quoted", "not reproduced")
README_START, README_END = "<!-- coverage:start -->", "<!-- coverage:end -->"


@dataclass(frozen=True)
class ThesisItem:
    """One table, figure or result of the thesis and what the book does with it."""

    ref: str  # "Table 4.1", "Fig 3.16 D", "3.5.1 ANOVA"
    section: str
    status: str  # one of STATUSES
    chapter: str  # the book's chapter ("-" when none)
    note: str = ""

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"{self.ref}: status {self.status!r} is not one of {', '.join(STATUSES)}")


def collect(config: Config | None = None) -> list[ThesisItem]:
    """Every part's items for ``config`` (default: the active profile), in thesis order."""
    config = config or get_config()
    items: list[ThesisItem] = []
    here = Path(__file__).resolve().parent
    for info in sorted(pkgutil.iter_modules([str(here)]), key=lambda i: i.name):
        name = f"{__package__}.{info.name}.thesis"
        if info.ispkg and importlib.util.find_spec(name) is not None:
            module = importlib.import_module(name)
            if hasattr(module, "coverage"):
                items.extend(module.coverage(config))
    return sorted(items, key=lambda i: _order(i.section))


def _order(section: str) -> tuple:
    digits = []
    for part in section.replace("Table", "").replace("Fig", "").split()[0].split("."):
        digits.append(int(part) if part.isdigit() else 99)
    return tuple(digits)


def table(config: Config | None = None):
    """:func:`collect` as a pandas DataFrame."""
    import pandas as pd

    return pd.DataFrame([asdict(i) for i in collect(config)]).set_index("ref")


def markdown(config: Config | None = None) -> str:
    """:func:`collect` as a Markdown table."""
    rows = ["| thesis | section | status | chapter | what differs |", "|---|---|---|---|---|"]
    rows += [f"| {i.ref} | {i.section} | {i.status} | {i.chapter} | {i.note} |" for i in collect(config)]
    return "\n".join(rows)


def refresh_readme(path: str | Path, config: Config | None = None) -> bool:
    """Rewrite the list between the README's coverage markers; True when it changed."""
    path = Path(path)
    text = path.read_text()
    start, end = text.index(README_START) + len(README_START), text.index(README_END)
    new = text[:start] + "\n" + markdown(config or get_config("fast")) + "\n" + text[end:]
    if new != text:
        path.write_text(new)
    return new != text


if __name__ == "__main__":  # pragma: no cover
    changed = refresh_readme(sys.argv[1] if len(sys.argv) > 1 else "README.md")
    print("README coverage list", "updated" if changed else "already up to date")
