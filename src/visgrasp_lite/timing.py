"""The one timing helper of the package and of ``benchmarks/``.

Every millisecond figure in a record or a chapter is measured with these functions, so that
"ms per image" means the same thing everywhere: wall time of one call on one input (a user's
snapshot), the median of repeated calls after untimed warm-up calls, with the thread count
stated.
"""

from __future__ import annotations

import contextlib
import time
from typing import Callable, Iterator

import numpy as np


def median_ms(fn: Callable[[], object], repeats: int = 30, warmup: int = 3) -> float:
    """Median wall time of ``fn()`` in milliseconds over ``repeats`` calls, after ``warmup``
    untimed calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(max(1, repeats)):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1000 * float(np.median(times))


class Stopwatch:
    """Accumulates the wall time of named stages: ``with sw("ranking"): ...``; ``sw.ms`` holds
    the totals in milliseconds and ``sw.per(n)`` the totals divided by ``n`` items."""

    def __init__(self) -> None:
        self.ms: dict[str, float] = {}

    @contextlib.contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        t = time.perf_counter()
        try:
            yield
        finally:
            self.ms[stage] = self.ms.get(stage, 0.0) + 1000 * (time.perf_counter() - t)

    def per(self, n: int) -> dict[str, float]:
        """Each stage's total divided by ``n`` (milliseconds per item)."""
        return {k: v / max(1, n) for k, v in self.ms.items()}


@contextlib.contextmanager
def torch_threads(n: int | None) -> Iterator[int]:
    """Run the block with torch limited to ``n`` threads (None: leave as is); yields the count used."""
    import torch

    before = torch.get_num_threads()
    if n is not None:
        torch.set_num_threads(int(n))
    try:
        yield torch.get_num_threads()
    finally:
        torch.set_num_threads(before)


@contextlib.contextmanager
def opencv_one_thread() -> Iterator[None]:
    """Run the block with OpenCV on one thread.  Some of its parallel paths give results that
    differ in the last bits from run to run (measured: 1 frame in about 4000 of the real-time
    pipeline moved), so code whose output is cached or compared runs OpenCV on one thread."""
    import cv2

    before = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(before)


@contextlib.contextmanager
def single_thread() -> Iterator[None]:
    """Run the block on one thread for both torch and OpenCV: how every "ms per image" of a
    method is measured, so that methods are compared on the same footing."""
    with opencv_one_thread(), torch_threads(1):
        yield
