"""The ``visgrasp`` command line: ``info``, ``run EXPERIMENT``, ``report``, ``data check``,
``data prepare``, and the commands the parts contribute (``predict-grasp`` ...), found by the registry."""

from __future__ import annotations

import argparse
import json
import platform
import sys
from typing import Sequence

from . import __version__, registry
from .config import PROFILES, get_config
from .paths import ENV_VARS, cache_dir, locate_all, parse_data_flags
from .results import describe, results_dir, side_by_side


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--profile", choices=PROFILES, help="size profile (default: $VISGRASP_PROFILE or fast)")
    p.add_argument("--data", action="append", metavar="NAME=PATH", default=[],
                   help="where a real dataset is: coil100=PATH, aloi=PATH, cornell=PATH (repeatable; "
                        "overrides VISGRASP_COIL100 / VISGRASP_ALOI / VISGRASP_CORNELL)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="visgrasp", description=(
        "visgrasp-lite: reproduce 'Deep Vision for Prosthetic Grasp' on the embedded synthetic data "
        "or on your own copies of COIL-100, ALOI and Cornell."))
    parser.add_argument("--version", action="version", version=f"visgrasp-lite {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    info = sub.add_parser("info", help="versions, profile, caches and which real datasets are found")
    _add_common(info)

    run = sub.add_parser("run", help="run an experiment and write its results record",
                         description="Run EXPERIMENT (see 'visgrasp run --list') and write its record.")
    run.add_argument("experiment", nargs="?", help="experiment name")
    run.add_argument("--list", action="store_true", help="list the experiments and exit")
    _add_common(run)
    run.add_argument("--dataset", help="which data to run on (default: synthetic, which means the experiment's own "
                                       "synthetic set: synthetic-turntable, synthetic-webcam or synthetic-scenes)")
    run.add_argument("--out", help="folder for the record (default: $VISGRASP_RESULTS or results/)")
    run.add_argument("--seed", type=int, help="seed (default: $VISGRASP_SEED or 0)")
    run.add_argument("--seeds", metavar="S,S,...", help="run once per seed (e.g. 0,1,2), each record in the same "
                                                       "folder under its own name; 'visgrasp report --seeds' then "
                                                       "shows the seed-to-seed spread")
    run.add_argument("--threads", type=int, help="torch threads (default: $VISGRASP_THREADS or torch's own)")
    run.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                     help="an experiment's parameter (repeatable; 'visgrasp run --list' shows each experiment's; "
                          "lists are written 1,5)")
    run.add_argument("--workers", type=int, help="cells of the experiment's grids at once, each with threads/workers "
                                                 "torch threads (default: $VISGRASP_WORKERS or the cores; 1: serial)")
    run.add_argument("--scheduler", metavar="ADDRESS", help="run the cells on the Dask cluster of this scheduler, "
                                                          "e.g. tcp://HOST:8786 (default: $VISGRASP_DASK_SCHEDULER)")
    run.add_argument("--device", choices=("auto", "cpu", "cuda", "mps"),
                     help="where the networks run (default: $VISGRASP_DEVICE or auto: CUDA, then MPS, then CPU)")
    run.add_argument("--no-progress", action="store_true", help="no progress bars")

    rep = sub.add_parser("report", help="every thesis claim, the thesis's number, this run's and the verdict",
                         description="Decide every claim of the thesis from a folder of records (the table of the "
                                     "book's page 'Results at a glance'), or compare two folders.")
    rep.add_argument("--results", metavar="DIR", help="folder of records (default: $VISGRASP_RESULTS or results/)")
    rep.add_argument("--compare", nargs=2, metavar=("DIR_A", "DIR_B"), help="two folders side by side (fast against "
                                                                           "full, CPU against GPU, two seeds)")
    rep.add_argument("--profile", choices=PROFILES, help="the records' profile (default: what most records in the "
                                                         "folder have)")
    rep.add_argument("--seed", type=int, help="the records' seed (default: $VISGRASP_SEED or 0)")
    rep.add_argument("--seeds", metavar="S,S,...", help="decide on the mean over these seeds' records and show the "
                                                       "seed-to-seed spread ('all': every seed found)")
    rep.add_argument("--format", choices=("text", "markdown", "json"), default="text")
    rep.add_argument("--any-code", action="store_true", help="also use records made by another code version "
                                                             "(marked; by default they count as not run)")
    rep.add_argument("--claim", action="append", default=[], metavar="ID", help="only these claims (repeatable)")

    data = sub.add_parser("data", help="check a dataset folder or prepare the synthetic data")
    dsub = data.add_subparsers(dest="data_command", required=True)
    check = dsub.add_parser("check", help="report what a real dataset folder holds")
    check.add_argument("--kind", required=True, choices=("coil100", "aloi", "cornell"))
    check.add_argument("path")
    check.add_argument("--json", action="store_true", help="print the report as JSON")
    check.add_argument("--strict", action="store_true", help="exit with status 1 when any input had a problem")
    prep = dsub.add_parser("prepare", help="generate and cache the synthetic data of a profile")
    prep.add_argument("--profile", choices=PROFILES)

    for cmd in registry.commands().values():
        cmd.configure(sub.add_parser(cmd.name, help=cmd.help))
    return parser


def _params(items: Sequence[str]) -> dict[str, str]:
    """``KEY=VALUE`` texts; the experiment converts and checks the values."""
    out = {}
    for item in items:
        key, sep, val = item.partition("=")
        if not sep or not key.strip():
            raise registry.ParamError(f"--param expects KEY=VALUE, got {item!r}")
        out[key.strip()] = val
    return out


def cmd_info(args) -> int:
    import cv2
    import numpy
    import sklearn
    import torch

    cfg = get_config(args.profile)
    print(f"visgrasp-lite {__version__}")
    print(f"python {platform.python_version()} | torch {torch.__version__} | numpy {numpy.__version__} | "
          f"opencv {cv2.__version__} | scikit-learn {sklearn.__version__}")
    print(f"profile: {cfg.profile}   seed: {cfg.seed}")
    print(f"cache: {cache_dir()}   results: {results_dir().resolve()}")
    print("datasets:")
    for name, loc in locate_all(parse_data_flags(args.data)).items():
        if loc.path is None:
            print(f"  {name:8s} not set (use --data {name}=PATH or {ENV_VARS[name]})")
            continue
        print(f"  {name:8s} {loc.path} (from {loc.source}): {_probe(name, loc.path)}")
    return 0


def _probe(name: str, path) -> str:
    """A quick look: does the folder have the expected layout, and how many files."""
    from .data.io import DataError

    try:
        if name == "coil100":
            from .data.turntable_sets import scan_coil100
            files, rep = scan_coil100(path)
            return f"found, {rep['objects']} objects, {rep['images']} images"
        if name == "aloi":
            from .data.turntable_sets import scan_aloi
            files, rep = scan_aloi(path)
            return f"found ({rep['layout']}), {rep['objects']} objects, {rep['images']} images"
        from .data.cornell import scan_cornell
        return f"found, {len(scan_cornell(path))} samples"
    except DataError as e:
        return f"NOT USABLE: {e}"


def cmd_run(args) -> int:
    exps = registry.available()
    if args.list or not args.experiment:
        for e in exps.values():
            print(f"{e.name:16s} {e.help}")
            print(f"{'':16s}   datasets: {', '.join(e.datasets)} (synthetic: {e.synthetic})")
            for p in e.params:
                print(f"{'':16s}   --param {p.describe()}: {p.help}")
        return 0 if args.list else 2
    seeds = _seeds(args.seeds) if args.seeds else [args.seed]
    for seed in seeds:
        record, _ = registry.run(args.experiment, profile=args.profile, dataset=args.dataset,
                                 data=parse_data_flags(args.data), out=args.out, seed=seed, threads=args.threads,
                                 progress=not args.no_progress, params=_params(args.param), workers=args.workers,
                                 scheduler=args.scheduler, device=args.device)
        with __import__("pandas").option_context("display.max_rows", 200, "display.width", 160):
            print(side_by_side(record).to_string())
        print(describe(record))
        print(f"record: {results_dir(args.out) / record.filename}")
    if len(seeds) > 1:
        print(f"seed-to-seed spread: visgrasp report --results {results_dir(args.out)} --seeds "
              f"{','.join(map(str, seeds))}")
    return 0


def _seeds(text: str) -> list[int]:
    try:
        seeds = [int(s) for s in text.replace(",", " ").split()]
    except ValueError:
        raise ValueError(f"--seeds expects whole numbers such as 0,1,2, got {text!r}") from None
    if not seeds:
        raise ValueError("--seeds is empty")
    return seeds


def cmd_report(args) -> int:
    from . import claims

    chosen = [c for c in claims.collect() if not args.claim or c.id in args.claim]
    unknown = set(args.claim) - {c.id for c in chosen}
    if unknown:
        raise ValueError(f"no claim {sorted(unknown)[0]!r}; known: {', '.join(c.id for c in claims.collect())}")

    def findings(folder):  # one run's findings; with --seeds, on the mean over those seeds
        if folder is not None and not results_dir(folder).is_dir():
            raise FileNotFoundError(f"{folder}: no such results folder")
        run = claims.open_run(folder, args.profile, args.seed, check_code=not args.any_code)
        seeds = None
        if args.seeds:
            seeds = claims.seeds_found(run) if args.seeds == "all" else _seeds(args.seeds)
        return run, claims.evaluate(run, chosen, seeds=seeds)

    if args.compare:
        (ra, fa), (rb, fb) = findings(args.compare[0]), findings(args.compare[1])
        df = claims.compare(fa, fb, ("A", "B"))
        changed = int((df["verdict changed"] == "yes").sum())
        if args.format == "json":
            print(json.dumps({"A": ra.label(), "B": rb.label(), "changed": changed,
                              "rows": json.loads(df.to_json(orient="records"))}, indent=1))
            return 0
        print(f"A: {ra.label()}\nB: {rb.label()}")
        if args.format == "markdown":
            print(claims.frame_markdown(df))
        else:
            with __import__("pandas").option_context("display.max_rows", 500, "display.width", 200,
                                                     "display.max_colwidth", 60):
                print(df.to_string(index=False))
        print(f"{len(df)} claim-dataset pairs, {changed} with a different verdict in B than in A")
        return 0
    run, fs = findings(args.results)
    if args.format == "json":
        print(claims.to_json(fs))
    elif args.format == "markdown":
        print(f"Records: {run.label()}\n")
        print(claims.to_markdown(fs))
        print("\n" + claims.summary_sentence(fs))
    else:
        print(f"Records: {run.label()}")
        print(claims.to_text(fs))
    return 0



def cmd_data(args) -> int:
    if args.data_command == "prepare":
        from .data import load_dataset

        cfg = get_config(args.profile)
        from .data import SYNTHETIC

        for name in SYNTHETIC:
            ds = load_dataset(name, cfg)
            print(f"{name}: {len(ds)} images, {len(ds.objects)} objects -> {ds.meta.get('cache')}")
        return 0
    from .data.check import check_dataset, format_report

    rep = check_dataset(args.kind, args.path)
    if args.json:
        print(json.dumps(rep, indent=2, default=str))
    else:
        print(f"{args.kind} at {args.path}: layout ok, {rep['problem_count']} problem(s) with its files")
        print(format_report(rep))
    return 1 if (args.strict and rep["problem_count"]) else 0


def main(argv: Sequence[str] | None = None) -> int:
    from .data.io import DataError

    args = build_parser().parse_args(argv)
    try:
        if args.command == "info":
            return cmd_info(args)
        if args.command == "run":
            return cmd_run(args)
        if args.command == "report":
            return cmd_report(args)
        if args.command == "data":
            return cmd_data(args)
        return registry.commands()[args.command].func(args)
    except (DataError, ValueError, FileNotFoundError) as e:
        print(f"visgrasp: error: {e}", file=sys.stderr)
        return 1
    except OSError as e:  # a file the run could not write or read: one line that names it
        where = f"{e.filename}: " if getattr(e, "filename", None) else ""
        print(f"visgrasp: error: {where}{e.strerror or e}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
