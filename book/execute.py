"""Execute the book's chapters side by side, for ``make book``.

This script runs ``--lanes`` chapters at once (default 1: one after another), each kernel
with ``VISGRASP_THREADS / lanes`` torch threads (and one worker when there are several
lanes), and stores each executed notebook in the jupyter-cache that ``jupyter-book build``
then reads (``execute_notebooks: cache``).  Two lanes on this 2-core machine built the fast
book in 21 min 52 s against 24 min 23 s for one: the chapters already keep both cores busy
most of the time; with two lanes every network trains on one thread, which moves the last
digits of its numbers.  The cache is emptied first: every chapter shown is executed by
this build.  A chapter that fails is reported with its error and the script exits with 1, so
``make book`` stops before the HTML build.

A chapter that reads another's record (``03`` and ``04`` read ``02``'s) starts after it, and
the pages made from this build's records (``00_glance``, the results at a glance, and ``09``,
the projection of the full profile) after all of the others.  The longest chapters start first.  Each chapter's wall time is printed and written to
``_build/chapter_times.json``.

Run: ``python book/execute.py [--lanes 2] [--cache _build/.jupyter_cache] [chapters/*.ipynb]``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Wall seconds of each chapter in a measured fast build (one after another: 57f538e on the family-26
# AMD EPYC, 2026-12-24), used to start the longest ready chapters first when no earlier build's
# _build/chapter_times.json is there.
EXPECTED_S = {"07_fcrn": 845, "05_realtime": 285, "08_fusion": 236, "02_cnn": 147, "04_transfer": 75,
              "03_sift_vs_cnn": 71, "01_data": 10, "06_beliefmaps": 4, "00_glance": 3, "00_reproduced": 1,
              "09_full_profile": 1}
# "*": after every chapter that does not itself wait for all (the pages made from this build's records)
DEPENDS = {"03_sift_vs_cnn": ("02_cnn",), "04_transfer": ("02_cnn",), "09_full_profile": ("*",), "00_glance": ("*",)}


def execute(path: str, timeout: int) -> tuple[str, float, str]:
    """Execute one notebook in a fresh kernel (in its folder); returns its name, the seconds and
    the executed notebook as JSON text, or raises with the failing cell's error."""
    import tempfile
    import uuid

    import nbformat
    from jupyter_client.manager import AsyncKernelManager
    from jupyter_core.utils import run_sync
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    source = nbformat.read(path, as_version=4)
    # each kernel talks over its own Unix sockets: two kernels started at once never share ports
    sockets = Path(tempfile.gettempdir()) / f"visgrasp-kernel-{uuid.uuid4().hex[:12]}"
    km = AsyncKernelManager(kernel_name="python3", transport="ipc", ip=str(sockets))
    t0 = time.perf_counter()
    try:
        NotebookClient(nb, km=km, timeout=timeout, kernel_name="python3",
                       resources={"metadata": {"path": str(Path(path).parent)}}).execute()
        seconds = time.perf_counter() - t0
    finally:
        # nbclient shuts down only a kernel whose manager it made: without this, each chapter's
        # kernel (and the gigabytes it holds) stayed alive until the whole build ended
        if km.has_kernel:
            run_sync(km.shutdown_kernel)(now=True)
        for f in sockets.parent.glob(f"{sockets.name}-*"):
            f.unlink(missing_ok=True)
    # the cache matches a notebook by its code and metadata: keep the source's (nbclient adds timings)
    for cell, src in zip(nb.cells, source.cells):
        cell.metadata = src.metadata
    nb.metadata["kernelspec"] = source.metadata.get("kernelspec", {})
    return Path(path).stem, seconds, nbformat.writes(nb)


def ready(name: str, done: set[str], names: set[str]) -> bool:
    deps = DEPENDS.get(name, ())
    if "*" in deps:
        return done >= {n for n in names if "*" not in DEPENDS.get(n, ())}
    return all(d in done or d not in names for d in deps)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("notebooks", nargs="*", help="default: chapters/*.ipynb")
    ap.add_argument("--lanes", type=int, default=int(os.environ.get("BOOK_LANES", "1")))
    ap.add_argument("--cache", default=str(ROOT / "_build" / ".jupyter_cache"))
    ap.add_argument("--timeout", type=int, default=3600,
                    help="seconds per cell, a guard against a kernel that stopped answering, not a time budget: "
                         "the longest fast cell (chapter 07's Cornell runs) ran past 900 s on a slow day "
                         "(2026-12-25, after 13.5 min for the first of its two runs) and a rerun does not reuse a "
                         "finished run's record; a chapter whose cell runs past it is executed once more, then "
                         "counts as failed")
    args = ap.parse_args(argv)
    paths = {Path(p).stem: str(Path(p).resolve()) for p in (args.notebooks or sorted(ROOT.glob("chapters/*.ipynb")))}
    lanes = max(1, args.lanes)
    threads = max(1, int(os.environ.get("VISGRASP_THREADS") or os.cpu_count() or 1) // lanes)
    os.environ["VISGRASP_THREADS"] = str(threads)  # the kernels inherit these
    os.environ["VISGRASP_WORKERS"] = "1" if lanes > 1 else os.environ.get("VISGRASP_WORKERS", "")

    import shutil

    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn
    import nbformat

    shutil.rmtree(args.cache, ignore_errors=True)  # nothing shown comes from an earlier build
    cache = get_cache(args.cache)
    print(f"executing {len(paths)} chapters, {lanes} at a time, {threads} torch thread(s) each "
          f"(profile {os.environ.get('VISGRASP_PROFILE', 'fast')})", flush=True)
    names, done, failed, times, retried = set(paths), set(), {}, {}, set()
    expected = dict(EXPECTED_S)
    last = ROOT / "_build" / "chapter_times.json"
    if last.is_file():  # the previous build's measured times order this one
        try:
            expected.update(json.loads(last.read_text()).get("chapters", {}))
        except (OSError, ValueError):
            pass
    pending = sorted(paths, key=lambda n: -expected.get(n, 60))
    t_start = time.perf_counter()
    with ProcessPoolExecutor(lanes, mp_context=mp.get_context("spawn")) as pool:
        running = {}
        while pending or running:
            for name in [n for n in pending if ready(n, done | set(failed), names)][:lanes - len(running)]:
                pending.remove(name)
                running[pool.submit(execute, paths[name], args.timeout)] = name
                print(f"  start  {name}  ({time.perf_counter() - t_start:6.0f} s)", flush=True)
                time.sleep(3)  # kernels start one after the other
            if not running:  # only chapters waiting for a failed one are left
                break
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in finished:
                name = running.pop(fut)
                try:
                    _, seconds, text = fut.result()
                except Exception as e:  # the build executes it again and shows the error
                    if "Timeout" in type(e).__name__ and name not in retried:  # a lost reply: one more try
                        retried.add(name)
                        pending.insert(0, name)
                        print(f"  retry  {name}: {type(e).__name__} (a cell ran past --timeout)", flush=True)
                        continue
                    failed[name] = f"{type(e).__name__}: {str(e)[-400:]}"
                    print(f"  FAILED {name}: {failed[name]}", flush=True)
                    continue
                nb = nbformat.reads(text, as_version=4)
                if cache.create_hashed_notebook(nb)[1] != cache.create_hashed_notebook(
                        nbformat.read(paths[name], as_version=4))[1]:
                    print(f"  note   {name} changed while it ran: the build executes it again", flush=True)
                cache.cache_notebook_bundle(CacheBundleIn(nb, paths[name], data={"execution_seconds": seconds}),
                                            check_validity=False, overwrite=True)
                done.add(name)
                times[name] = round(seconds, 1)
                print(f"  done   {name}  {seconds:6.0f} s  ({time.perf_counter() - t_start:6.0f} s)", flush=True)
    total = time.perf_counter() - t_start
    out = ROOT / "_build" / "chapter_times.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"lanes": lanes, "threads_per_lane": threads, "wall_s": round(total, 1),
                               "chapters": times, "failed": failed}, indent=1))
    print(f"executed in {total:.0f} s; times in {out}", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
