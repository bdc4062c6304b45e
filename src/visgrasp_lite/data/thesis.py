"""The thesis's datasets in numbers (Table 3.1, 3.3, 4.4.1), and what the data chapter shows of them."""

from __future__ import annotations

from ..config import Config
from ..coverage import ThesisItem
from .shapes import FAMILIES

# Thesis Table 3.1 (ALOI 473 + Newcastle 71 objects), COIL-100 (3.3) and Cornell (4.4.1)
COUNTS = {
    "synthetic-turntable": {"objects": 544, "objects_per_class": {"pinch": 109, "tripod": 174,
                                                                 "palmar_wrist_neutral": 113,
                                                                 "palmar_wrist_pronated": 148}},
    "coil100": {"objects": 100, "images": 7200, "objects_per_class": {"pinch": 25, "tripod": 19,
                                                                     "palmar_wrist_neutral": 45,
                                                                     "palmar_wrist_pronated": 11}},
    "cornell": {"objects": 240, "images": 885, "rectangles_per_image": 5.0},
    "synthetic-scenes": {"objects": 240, "images": 885, "rectangles_per_image": 5.0},
}


def coverage(config: Config) -> list[ThesisItem]:
    tt = config.turntable
    return [
        ThesisItem("Table 3.1", "3.2.3", "analogue", "01_data",
                   f"the synthetic library's counts ({len(FAMILIES) * tt.objects_per_family} objects x {tt.n_views} views) beside "
                   "ALOI + Newcastle's 544 objects, whose grip labels are not public"),
        ThesisItem("Fig 3.3", "3.3.1", "reproduced", "01_data", "COIL-100 by grip, with this book's labels, when found"),
        ThesisItem("Figs 3.6, 3.7, 3.9, 3.10", "3.3.3, 3.4.4", "reproduced", "01_data",
                   "the WOC / BOC / between-shape folds as tables, each checked for leakage"),
    ]
