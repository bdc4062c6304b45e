"""``visgrasp predict-grasp``: ranked grasp rectangles of an image, or of every image in a folder,
from a saved detector; one JSON file per image under ``--out`` (or JSON on stdout for one image)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..paths import IMAGE_SUFFIXES, is_cornell_depth_name
from ..registry import command

MIN_SIDE = 32  # the smallest image side the predict commands accept, px


def _configure(p) -> None:
    p.add_argument("image", help="an RGB image (PNG or JPEG), or a folder of them (Cornell's pcdXXXXr.png and the "
                                 "like; a depth TIFF named by the Cornell rule, pcdXXXXd.tiff, is used when present)")
    p.add_argument("--model", required=True, help="a model saved by 'visgrasp run fcrn --param save_model_to=PATH'")
    p.add_argument("--depth", help="for one image: a depth TIFF (float metres, or 16-bit millimetres) to centre the "
                                   "crop on the object")
    p.add_argument("--out", help="write one JSON of ranked rectangles per image into this folder (named after "
                                 "the image, with its extension where two names differ only in it); without it, one "
                                 "image's JSON goes to stdout")
    p.add_argument("--draw", action="store_true", help="with --out: also draw the ranked rectangles into a PNG per image")


def is_depth_of_another(path: Path) -> bool:
    """Whether ``path`` is the Cornell-named depth TIFF of an image beside it (``pcdXXXXd.tiff``
    for ``pcdXXXXr.png``): the file :func:`depth_beside` would pick for that image."""
    if not is_cornell_depth_name(path):
        return False
    return any(path.with_name(path.stem[:-1] + "r" + suffix).is_file() for suffix in IMAGE_SUFFIXES)


def images_in(path: Path, skip_suffix: str | None = None) -> list[Path]:
    """The images to predict: ``path`` itself, or the image files of a folder, sorted: the
    Cornell-named depth TIFFs of images beside them are left out, and so are the files whose
    names end in ``skip_suffix`` (the drawings a command wrote into the same folder)."""
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise FileNotFoundError(f"{path}: no such image or folder")
    found = sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES
                   and not is_depth_of_another(p) and not (skip_suffix and p.name.endswith(skip_suffix)))
    if not found:
        raise FileNotFoundError(f"{path}: no images ({', '.join(IMAGE_SUFFIXES)}) in this folder")
    return found


def depth_beside(image: Path) -> Path | None:
    """Cornell's depth file for an image: ``pcdXXXXr.png`` -> ``pcdXXXXd.tiff``, if it exists."""
    if image.stem.endswith("r"):
        cand = image.with_name(image.stem[:-1] + "d.tiff")
        if cand.is_file():
            return cand
    return None


def out_name(image: Path, suffix: str, full: bool = False) -> str:
    """A file name for an image's output that stays inside the output folder: the image's name
    without its extension (``full``: with it, for images whose names differ only there)."""
    name = Path(image.name).name if full else Path(image.name).stem
    return name.replace("/", "_").replace("\\", "_").lstrip(".") + suffix


def out_names(images: list[Path], suffix: str) -> dict[Path, str]:
    """Each image's output name (:func:`out_name`), unique within the list: images whose names
    differ only in their extension (``a.png``, ``a.jpg``) keep it (``a.png.json``, ``a.jpg.json``),
    so that no output overwrites another."""
    stems: dict[str, int] = {}
    for p in images:
        stems[out_name(p, "")] = stems.get(out_name(p, ""), 0) + 1
    return {p: out_name(p, suffix, full=stems[out_name(p, "")] > 1) for p in images}


def draw(img: np.ndarray, ranked: list[dict], path: Path) -> None:
    """The image with its ranked rectangles: the top one green, the others orange."""
    import cv2

    out = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    for g in ranked[::-1]:
        if g["corners"] is not None:
            color = (0, 200, 0) if g["rank"] == 0 else (0, 165, 255)
            cv2.polylines(out, [np.round(np.array(g["corners"])).astype(np.int32)], True, color, 2)
    cv2.imwrite(str(path), out)


def predict_each(args, load: Callable[[str], Any], predict: Callable[[Any, np.ndarray, np.ndarray | None, Path], dict],
                 drawer: Callable[[np.ndarray, dict, Path], None], draw_suffix: str,
                 depth_for: Callable[[Path, int], Path | None] | None = None) -> int:
    """The loop of the ``predict-*`` commands: load the model (``load(args.model)``), then for
    each image of ``args.image`` read it and its depth (``depth_for(path, n_images)``, default
    the Cornell naming), ``predict(model, image, depth, path)`` a JSON document, and print it or write
    it (and with ``--draw`` a picture) into ``args.out``.  A bad input is one line naming the
    file; returns the exit code (0, 1 when some image failed, 2 when nothing could start)."""
    import cv2

    from ..data.io import DataError, read_depth_tiff, read_rgb

    out = Path(args.out) if args.out else None
    try:
        model = load(args.model)
        same_folder = out is not None and Path(args.image).is_dir() and out.resolve() == Path(args.image).resolve()
        images = images_in(Path(args.image), draw_suffix if same_folder else None)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if len(images) > 1 and not args.out:
        print(f"error: {args.image} holds {len(images)} images: give --out DIR for their JSON files", file=sys.stderr)
        return 2
    if out is not None:
        if out.exists() and not out.is_dir():
            print(f"error: {out}: --out names a file, not a folder", file=sys.stderr)
            return 2
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            print(f"error: {out}: cannot make the output folder ({e.strerror or e})", file=sys.stderr)
            return 2
    json_names, draw_names = out_names(images, ".json"), out_names(images, draw_suffix)
    failed = 0
    for path in images:
        try:
            img = read_rgb(path)
            if min(img.shape[:2]) < MIN_SIDE:
                raise DataError(f"{path}: an image of {img.shape[1]} x {img.shape[0]} px is too small "
                                f"(at least {MIN_SIDE} px a side)")
            dpath = depth_for(path, len(images)) if depth_for is not None else depth_beside(path)
            depth = read_depth_tiff(dpath) if dpath is not None else None
            if depth is not None and depth.shape != img.shape[:2]:
                raise DataError(f"{dpath}: depth of {depth.shape[1]} x {depth.shape[0]} px for an image of "
                                f"{img.shape[1]} x {img.shape[0]}")
            doc = {"image": str(path), "depth": None if dpath is None else str(dpath), "model": str(args.model),
                   **predict(model, img, depth, path)}
        except (DataError, ValueError) as e:
            print(f"error: {e}", file=sys.stderr)
            failed += 1
            continue
        except (RuntimeError, cv2.error) as e:  # the network or OpenCV refused this image: name it, go on
            first = (str(e).strip().splitlines() or [""])[0][:200]
            print(f"error: {path}: could not be predicted ({type(e).__name__}: {first})", file=sys.stderr)
            failed += 1
            continue
        if out is None:
            print(json.dumps(doc, indent=2))
            continue
        try:
            (out / json_names[path]).write_text(json.dumps(doc, indent=2))
            if args.draw:
                drawer(img, doc, out / draw_names[path])
        except OSError as e:
            print(f"error: {out / json_names[path]}: cannot write ({e.strerror or e})", file=sys.stderr)
            failed += 1
    if out is not None:
        print(f"{len(images) - failed} of {len(images)} images predicted; JSON in {out}")
    return 1 if failed else 0


@command("predict-grasp", "ranked grasp rectangles of an image or a folder from a trained FCRN, as JSON", _configure)
def predict_grasp(args) -> int:
    from .detector import GraspDetector

    def depth_for(path: Path, n: int) -> Path | None:
        return Path(args.depth) if (args.depth and n == 1) else depth_beside(path)

    return predict_each(args, GraspDetector.load,
                        lambda det, img, depth, _path: {"hypotheses": det.hypotheses, "grasps": det.predict(img, depth)},
                        lambda img, doc, path: draw(img, doc["grasps"], path), "_grasps.png", depth_for)
