"""The architecture rules (import-linter contracts in pyproject.toml) hold, and would catch a
violation: a library module importing an experiments module, an experiment importing
another, or a lower layer importing a higher one."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")


def lint(src: Path, config: Path) -> subprocess.CompletedProcess:
    env = {"PYTHONPATH": str(src), "PATH": str(LINT.parent), "HOME": str(Path.home())}
    return subprocess.run([str(LINT), "--no-cache", "--no-logo", str(config)], cwd=src, env=env,
                          capture_output=True, text=True, timeout=120)


def test_the_import_contracts_are_kept():
    out = lint(ROOT / "src", ROOT / "pyproject.toml")
    assert out.returncode == 0, out.stdout + out.stderr
    assert "3 kept, 0 broken" in out.stdout


@pytest.mark.parametrize("module, line, broken", [
    ("grip/report.py", "from ..grasp import experiments", "Library modules never import an experiments module"),
    ("grip/experiments.py", "from ..grasp import experiments", "No experiment imports another experiment"),
    ("data/base.py", "from ..grip import protocol", "Layers"),
    ("results.py", "from .data import base", "Layers"),
    ("registry.py", "from .grip import thesis", "Layers"),
])
def test_a_wrong_import_breaks_a_contract(tmp_path, module, line, broken):
    src = tmp_path / "src"
    shutil.copytree(ROOT / "src" / "visgrasp_lite", src / "visgrasp_lite",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    target = src / "visgrasp_lite" / module
    target.write_text(target.read_text() + f"\n{line}  # deliberately wrong\n")
    out = lint(src, ROOT / "pyproject.toml")
    assert out.returncode != 0
    assert f"{broken}" in out.stdout and "BROKEN" in out.stdout
