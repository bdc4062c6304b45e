"""Helpers for the chapters: show a package function's source where the chapter explains it,
and print computed sentences as Markdown."""

from __future__ import annotations

import inspect
import textwrap
from typing import Any


def show_source(obj: Any):
    """The source of a package function or class as a highlighted code block, so a reader
    sees the code that the chapter is explaining (not a copy of it)."""
    from IPython.display import Markdown

    src = textwrap.dedent(inspect.getsource(obj))
    where = f"{obj.__module__}.{obj.__qualname__}"
    return Markdown(f"`{where}`:\n\n```python\n{src}```")


def markdown(text: str):
    """``text`` rendered as Markdown in the notebook."""
    from IPython.display import Markdown

    return Markdown(text)
