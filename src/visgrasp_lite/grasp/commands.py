"""``visgrasp predict-grasp``: ranked grasp rectangles of an image from a saved detector."""

from __future__ import annotations

import json

import numpy as np

from ..registry import command


def _configure(p) -> None:
    p.add_argument("image", help="an RGB image (PNG or JPEG)")
    p.add_argument("--model", required=True, help="a model saved by 'visgrasp run fcrn --param save_model_to=PATH'")
    p.add_argument("--depth", help="optional depth TIFF (metres) to centre the crop on the object")
    p.add_argument("--draw", help="write the image with the ranked rectangles drawn to this PNG")


@command("predict-grasp", "ranked grasp rectangles of an image from a trained FCRN, as JSON", _configure)
def predict_grasp(args) -> int:
    import cv2

    from ..data.io import read_depth_tiff, read_rgb
    from .detector import GraspDetector

    img = read_rgb(args.image)
    depth = read_depth_tiff(args.depth) if args.depth else None
    ranked = GraspDetector.load(args.model).predict(img, depth)
    print(json.dumps({"image": args.image, "grasps": ranked}, indent=2))
    if args.draw:
        out = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
        for g in ranked[::-1]:
            if g["corners"] is not None:
                color = (0, 200, 0) if g["rank"] == 0 else (0, 165, 255)
                cv2.polylines(out, [np.round(np.array(g["corners"])).astype(np.int32)], True, color, 2)
        cv2.imwrite(args.draw, out)
    return 0
