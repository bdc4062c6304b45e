"""Chapters are committed without outputs: the book and nbmake execute them."""

import json
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def notebooks_with_outputs(paths):
    bad = []
    for p in paths:
        nb = json.loads(Path(p).read_text())
        n = sum(1 for c in nb.get("cells", []) if c.get("cell_type") == "code"
                and (c.get("outputs") or c.get("execution_count") is not None))
        if n:
            bad.append(f"{p}: {n} code cells carry outputs or execution counts")
    return bad


def test_committed_notebooks_have_no_outputs():
    try:
        listed = subprocess.run(["git", "ls-files", "*.ipynb"], cwd=ROOT, capture_output=True, text=True,
                                check=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        listed = []
    paths = sorted({str(ROOT / p) for p in listed} | {str(p) for p in (ROOT / "chapters").glob("*.ipynb")})
    assert paths, "no chapter notebooks found"
    assert notebooks_with_outputs(paths) == []


def test_the_check_catches_outputs(tmp_path):
    nb = {"cells": [{"cell_type": "code", "source": "1", "metadata": {}, "execution_count": 1,
                     "outputs": [{"output_type": "execute_result", "data": {"text/plain": "1"}}]}],
          "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    p = tmp_path / "x.ipynb"
    p.write_text(json.dumps(nb))
    assert notebooks_with_outputs([p])


@pytest.mark.parametrize("nb", sorted((ROOT / "chapters").glob("*.ipynb")), ids=lambda p: p.name)
def test_every_chapter_is_in_the_toc(nb):
    toc = (ROOT / "book" / "_toc.yml").read_text()
    assert f"chapters/{nb.stem}" in toc


def discarded_markdown(source: str) -> list[int]:
    """Lines of a code cell where ``markdown(...)`` is called as a bare statement that Jupyter
    does not display: anywhere but as the cell's last top-level statement (inside an ``if`` or a
    loop, or before other statements) its Markdown object is thrown away; wrap it in display()."""
    import ast

    tree = ast.parse(source)
    last = tree.body[-1] if tree.body else None
    out = []
    for node in ast.walk(tree):
        if (isinstance(node, ast.Expr) and isinstance(node.value, ast.Call)
                and getattr(node.value.func, "id", None) == "markdown" and node is not last):
            out.append(node.lineno)
    return out


def test_no_chapter_throws_away_a_computed_sentence():
    bad = []
    for p in sorted((ROOT / "chapters").glob("*.ipynb")):
        for k, c in enumerate(json.loads(p.read_text())["cells"]):
            if c["cell_type"] == "code":
                src = "".join(c["source"])
                lines = discarded_markdown("\n".join(ln for ln in src.splitlines() if not ln.lstrip().startswith(("%", "!"))))
                bad += [f"{p.name} cell {k} line {n}" for n in lines]
    assert bad == []


def test_the_markdown_check_catches_a_sentence_inside_a_block():
    assert discarded_markdown("if x:\n    markdown('a')\n") == [2]
    assert discarded_markdown("markdown('a')\ny = 1\n") == [1]
    assert discarded_markdown("y = 1\nmarkdown('a')\n") == []
    assert discarded_markdown("if x:\n    display(markdown('a'))\n") == []
