"""Data generation in worker processes: the synthetic renderers and the real-time chapter's
domain-randomised frames split their images into chunks, one per worker, with
:func:`pool_map`.  (The cells of experiments' grids run through :mod:`visgrasp_lite.grid`, on
joblib or Dask, with their results kept for resuming.)  The number of workers is
:func:`visgrasp_lite.grid.workers`: ``$VISGRASP_WORKERS``, else one per core.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from tqdm.auto import tqdm


def workers(n_jobs: int | None = None) -> int:
    """Worker processes to use: ``n_jobs``, else :func:`visgrasp_lite.grid.workers`."""
    from .grid import workers as grid_workers

    return grid_workers(n_jobs)


def pool_map(fn: Callable[[Any], Any], items: Sequence[Any], n_jobs: int, progress: bool = False,
             desc: str = "jobs", chunksize: int = 1) -> list[Any]:
    """``[fn(item) for item in items]`` in ``n_jobs`` spawned worker processes (in this process
    when ``n_jobs`` is 1), in order, with a progress bar; ``fn`` must be a module-level function."""
    bar = dict(desc=desc, total=len(items), disable=not progress, leave=False)
    if n_jobs <= 1 or len(items) <= 1:
        return [fn(item) for item in tqdm(items, **bar)]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(n_jobs, mp_context=mp.get_context("spawn")) as pool:
        return list(tqdm(pool.map(fn, items, chunksize=chunksize), **bar))
