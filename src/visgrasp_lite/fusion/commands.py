"""``visgrasp predict-grip``: the grip of an image, or of every image in a folder, from a saved
grip model, one JSON per image.  Two kinds of model file: a fusion design (chapter 5: the grip
and the top-ranked grasp rectangle, from ``visgrasp run fusion --param train_on=all --param
save_model_to=PATH``) and the real-time network (chapter 3: the snapshot pipeline's box and the
grip, from ``visgrasp run realtime --param save_model_to=PATH``); the file says which it is."""

from __future__ import annotations

import sys
from pathlib import Path

from ..registry import GripModelKind, command, grip_model_kind, grip_model_kinds
from .designs import GRIP_MODEL_FORMAT


def _configure(p) -> None:
    p.add_argument("image", help="an RGB image, or a folder of them (for a fusion design, a Cornell depth TIFF, "
                                 "pcdXXXXd.tiff, beside an image centres the crop on the object)")
    p.add_argument("--model", required=True,
                   help="a model saved by 'visgrasp run fusion --param train_on=all --param save_model_to=PATH' "
                        "or by 'visgrasp run realtime --param save_model_to=PATH'")
    p.add_argument("--out", help="write one JSON per image into this folder; without it, one image's JSON goes to stdout")
    p.add_argument("--draw", action="store_true", help="with --out: also draw the result (grasp or snapshot box, and "
                                                       "the grip) into a PNG per image")


def _draw(img, doc: dict, path: Path) -> None:
    import cv2
    import numpy as np

    out = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    if doc["grasp"] is not None:
        cv2.polylines(out, [np.round(np.array(doc["grasp"])).astype(np.int32)], True, (0, 200, 0), 2)
    cv2.putText(out, f"{doc['grip']} {doc['probabilities'][doc['grip']]:.2f}", (10, 30), cv2.FONT_HERSHEY_SIMPLEX,
                0.9, (0, 200, 0), 2)
    cv2.imwrite(str(path), out)


def _load(path: str):
    from .predictor import GripPredictor

    return GripPredictor.load(path)


grip_model_kind(GripModelKind(GRIP_MODEL_FORMAT, "a fusion design", _load,
                              lambda model, img, depth, path: model.predict(img, depth, path.stem), _draw, "_grip.png"))


@command("predict-grip", "grip probabilities and the chosen grip of an image or a folder, from a saved fusion design "
                         "(with the top grasp rectangle) or real-time network (with the snapshot's box), as JSON",
         _configure)
def predict_grip(args) -> int:
    from ..grasp.commands import predict_each
    from ..grasp.detector import model_format

    try:
        fmt = model_format(args.model)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    kinds = grip_model_kinds()
    if fmt not in kinds:
        print(f"error: {args.model}: a model file of format {fmt!r}, which predict-grip does not run; it runs "
              + "; ".join(f"{k.what} ({f!r})" for f, k in kinds.items()), file=sys.stderr)
        return 2
    kind = kinds[fmt]
    return predict_each(args, kind.load, kind.predict, kind.draw, kind.suffix,
                        None if kind.uses_depth else (lambda path, n: None))
