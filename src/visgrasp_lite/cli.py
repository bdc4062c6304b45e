"""The ``visgrasp`` command line: ``info``, ``run EXPERIMENT``, ``data check`` and ``data prepare``."""

from __future__ import annotations

import argparse
import json

import numpy as np
import platform
import sys
from typing import Sequence

from . import __version__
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
    run.add_argument("--dataset", help="which data to run on (default: the experiment's first, usually synthetic)")
    run.add_argument("--out", help="folder for the record (default: $VISGRASP_RESULTS or results/)")
    run.add_argument("--seed", type=int, help="seed (default: $VISGRASP_SEED or 0)")
    run.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                     help="experiment-specific parameter (repeatable; values are read as JSON when they parse)")
    run.add_argument("--hypotheses", type=int, nargs="+", help="fcrn: number(s) of grasp hypotheses M")
    run.add_argument("--split", choices=("image", "object", "shape"), help="fcrn: image-, object- or shape-wise folds")
    run.add_argument("--no-progress", action="store_true", help="no progress bars")

    data = sub.add_parser("data", help="check a dataset folder or prepare the synthetic data")
    dsub = data.add_subparsers(dest="data_command", required=True)
    check = dsub.add_parser("check", help="report what a real dataset folder holds")
    check.add_argument("--kind", required=True, choices=("coil100", "aloi", "cornell"))
    check.add_argument("path")
    check.add_argument("--json", action="store_true", help="print the report as JSON")
    prep = dsub.add_parser("prepare", help="generate and cache the synthetic data of a profile")
    prep.add_argument("--profile", choices=PROFILES)

    pg = sub.add_parser("predict-grasp", help="ranked grasp rectangles of an image from a trained FCRN, as JSON")
    pg.add_argument("image", help="an RGB image (PNG or JPEG)")
    pg.add_argument("--model", required=True, help="a model saved by 'visgrasp run fcrn --param save_model_to=PATH'")
    pg.add_argument("--depth", help="optional depth TIFF (metres) to centre the crop on the object")
    pg.add_argument("--draw", help="write the image with the ranked rectangles drawn to this PNG")
    return parser


def _params(items: Sequence[str]) -> dict:
    out = {}
    for item in items:
        key, sep, val = item.partition("=")
        if not sep:
            raise SystemExit(f"visgrasp: --param expects KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(val)
        except json.JSONDecodeError:
            out[key] = val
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
    from . import experiments

    exps = experiments.available()
    if args.list or not args.experiment:
        for e in exps.values():
            print(f"{e.name:20s} {e.help} (datasets: {', '.join(e.datasets)})")
        return 0 if args.list else 2
    record, _ = experiments.run(args.experiment, profile=args.profile, dataset=args.dataset,
                                data=parse_data_flags(args.data), out=args.out, seed=args.seed,
                                progress=not args.no_progress, **_params(args.param),
                                **{k: v for k, v in (("hypotheses", args.hypotheses), ("split", args.split)) if v is not None})
    with __import__("pandas").option_context("display.max_rows", 200, "display.width", 160):
        print(side_by_side(record).to_string())
    print(describe(record))
    print(f"record: {results_dir(args.out) / record.filename}")
    return 0


def cmd_data(args) -> int:
    if args.data_command == "prepare":
        from .data import load_dataset

        cfg = get_config(args.profile)
        for name in ("synthetic", "synthetic-webcam", "synthetic-scenes"):
            ds = load_dataset(name, cfg)
            print(f"{name}: {len(ds)} images, {len(ds.objects)} objects -> {ds.meta.get('cache')}")
        return 0
    from .data.check import check_dataset, format_report

    rep = check_dataset(args.kind, args.path)
    if args.json:
        print(json.dumps(rep, indent=2, default=str))
    else:
        print(f"{args.kind} at {args.path}: layout ok")
        print(format_report(rep))
    return 0


def cmd_predict_grasp(args) -> int:
    import cv2

    from .data.io import read_depth_tiff, read_rgb
    from .grasp_detection import load_model, predict_grasps

    img = read_rgb(args.image)
    depth = read_depth_tiff(args.depth) if args.depth else None
    model, cfg = load_model(args.model)
    ranked = predict_grasps(model, cfg, img, depth)
    print(json.dumps({"image": args.image, "grasps": ranked}, indent=2))
    if args.draw:
        out = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
        for g in ranked[::-1]:
            if g["corners"] is not None:
                color = (0, 200, 0) if g["rank"] == 0 else (0, 165, 255)
                cv2.polylines(out, [np.round(np.array(g["corners"])).astype(np.int32)], True, color, 2)
        cv2.imwrite(args.draw, out)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    from .data.io import DataError

    args = build_parser().parse_args(argv)
    try:
        if args.command == "info":
            return cmd_info(args)
        if args.command == "run":
            return cmd_run(args)
        if args.command == "predict-grasp":
            return cmd_predict_grasp(args)
        return cmd_data(args)
    except (DataError, ValueError, FileNotFoundError) as e:
        print(f"visgrasp: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
