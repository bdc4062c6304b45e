"""``visgrasp predict-grip``: the grip (pinch, power, tripod) and the top-ranked grasp rectangle
of an image, or of every image in a folder, from a saved fusion design; one JSON per image."""

from __future__ import annotations

from pathlib import Path

from ..registry import command


def _configure(p) -> None:
    p.add_argument("image", help="an RGB image, or a folder of them (a Cornell depth TIFF, pcdXXXXd.tiff, beside an "
                                 "image centres the crop on the object)")
    p.add_argument("--model", required=True,
                   help="a model saved by 'visgrasp run fusion --param train_on=all --param save_model_to=PATH'")
    p.add_argument("--out", help="write one JSON per image into this folder; without it, one image's JSON goes to stdout")
    p.add_argument("--draw", action="store_true", help="with --out: also draw the grasp and the grip into a PNG per image")


def _draw(img, doc: dict, path: Path) -> None:
    import cv2
    import numpy as np

    out = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    if doc["grasp"] is not None:
        cv2.polylines(out, [np.round(np.array(doc["grasp"])).astype(np.int32)], True, (0, 200, 0), 2)
    cv2.putText(out, f"{doc['grip']} {doc['probabilities'][doc['grip']]:.2f}", (10, 30), cv2.FONT_HERSHEY_SIMPLEX,
                0.9, (0, 200, 0), 2)
    cv2.imwrite(str(path), out)


@command("predict-grip", "grip probabilities, the chosen grip and the top grasp rectangle of an image or a folder, "
                         "from a trained fusion design, as JSON", _configure)
def predict_grip(args) -> int:
    from ..grasp.commands import predict_each
    from .predictor import GripPredictor

    return predict_each(args, GripPredictor.load, lambda model, img, depth, path: model.predict(img, depth, path.stem), _draw,
                        "_grip.png")
