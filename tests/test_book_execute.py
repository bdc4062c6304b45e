"""``book/execute.py``, the chapters' executor of ``make book``: each chapter's kernel is shut
down when its chapter is done, not kept until the whole build ends."""

from __future__ import annotations

import importlib.util
import subprocess
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parent.parent


def _kernels() -> set[str]:
    out = subprocess.run(["pgrep", "-f", "ipykernel_launcher"], capture_output=True, text=True).stdout
    return set(out.split())


def test_each_chapters_kernel_is_shut_down_when_it_is_done(tmp_path):
    spec = importlib.util.spec_from_file_location("book_execute", ROOT / "book" / "execute.py")
    execute = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(execute)
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 6 * 7\nx")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    path = tmp_path / "tiny.ipynb"
    nbformat.write(nb, path)
    before = _kernels()
    name, seconds, text = execute.execute(str(path), timeout=120)
    assert name == "tiny" and seconds > 0
    assert nbformat.reads(text, as_version=4).cells[0].outputs[0]["data"]["text/plain"] == "42"
    assert _kernels() - before == set()
