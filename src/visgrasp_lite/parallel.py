"""Independent jobs (say the folds and hypotheses of an experiment's grid) run side by side in
worker processes, each with its share of the torch threads.

On a small CPU, two single-thread trainings side by side do more work than one two-thread
training (the grasp networks' small convolutions do not keep two threads busy).  The number of
workers is ``$VISGRASP_JOBS`` (default: one per core) and each gets ``threads // workers``
threads, at least one; results depend on a job's thread count, so each job reports the count
it ran with.  With one worker, or one job, everything runs in this process.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Sequence

from tqdm.auto import tqdm


def workers(n_jobs: int | None = None) -> int:
    """Worker processes to use: ``n_jobs``, else ``$VISGRASP_JOBS``, else the number of cores."""
    if n_jobs is None:
        n_jobs = int(os.environ.get("VISGRASP_JOBS") or os.cpu_count() or 1)
    return max(1, int(n_jobs))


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


def _run(args: tuple[Callable[..., Any], Any, int]) -> Any:
    import torch

    fn, job, threads = args
    torch.set_num_threads(threads)
    return fn(job, threads)


def map_jobs(fn: Callable[[Any, int], Any], jobs: Sequence[Any], threads: int, n_jobs: int | None = None,
             progress: bool = False, desc: str = "jobs") -> list[Any]:
    """``[fn(job, threads_of_job) for job in jobs]``, in worker processes when there are several
    jobs and workers (``fn`` must be a module-level function and the jobs picklable), in order.
    ``threads`` is the budget shared by the workers."""
    n = min(workers(n_jobs), len(jobs), max(1, threads))
    if n <= 1:
        return [fn(job, threads) for job in tqdm(jobs, desc=desc, disable=not progress, leave=False)]
    return pool_map(_run, [(fn, job, max(1, threads // n)) for job in jobs], n, progress, desc)
