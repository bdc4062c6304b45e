"""Fingerprints: short stable hashes that say whether two things are the same.

Used for data (a dataset's images, labels and ids), for the synthetic-data cache keys and for
the code version stored in every results record.  It imports nothing of the package, so the
data layer can use it without depending on results records.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any


def fingerprint(*parts: Any) -> str:
    """A short stable hash of JSON-able parts or bytes."""
    h = hashlib.sha256()
    for p in parts:
        if isinstance(p, (bytes, bytearray, memoryview)):
            h.update(bytes(p))
        else:
            h.update(json.dumps(p, sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


def source_fingerprint(package_dir: str | Path | None = None) -> str:
    """A hash of every ``.py`` file of the package (names and contents): the code version that
    a results record was made with, independent of git.  Two runs with the same value ran the
    same code."""
    root = Path(package_dir) if package_dir else Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]
