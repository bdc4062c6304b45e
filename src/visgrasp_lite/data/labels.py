"""Grip classes, the geometric labelling rule and the mappings between label schemes.

The thesis (chapter 3) uses four grips; chapter 5 uses three (pinch, power, tripod) on
Cornell with DeGol et al.'s five-class labels.  The synthetic objects are labelled from their
body dimensions by :func:`grip_from_dimensions`, a rule written down so that it can be read,
tested and argued with.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Callable

import numpy as np

if TYPE_CHECKING:
    from .base import GraspDataset

GRIPS4 = ("pinch", "tripod", "palmar_wrist_neutral", "palmar_wrist_pronated")
GRIPS5 = GRIPS4 + ("lateral",)  # beyond the thesis (its future work, 3.7.5): flat objects, thumb on the index's side
GRIPS3 = ("pinch", "power", "tripod")
GRIPS_DEGOL = ("key", "pinch", "power", "three_jaw_chuck", "tool")
SCHEMES = {"grip4": GRIPS4, "grip5": GRIPS5, "grip3": GRIPS3, "degol5": GRIPS_DEGOL}
SHORT = {"pinch": "pinch", "tripod": "tripod", "palmar_wrist_neutral": "neutral",
         "palmar_wrist_pronated": "pronated", "power": "power", "key": "key",
         "three_jaw_chuck": "3-jaw chuck", "tool": "tool", "lateral": "lateral"}

# Rule thresholds, cm (see grip_from_dimensions)
THIN_CM = 1.2  # thinner than this: held between thumb and index
TINY_CM = 3.0  # nothing larger than this: pinch
COMPACT_CM = 8.0  # nothing larger than this: tripod (three fingers)
UPRIGHT_RATIO = 1.15  # taller than wide by this factor: from the side, thumb up
SIDE_GRASP_CM = 10.0  # at most this wide to be wrapped from the side
ELONGATED_RATIO = 4.0  # DeGol "tool": long thin handles
LATERAL_CM = 3.0  # five grips: thin, and at least this wide across its second side: lateral (key) grip


def grip_from_dimensions(width: float, depth: float, height: float) -> str:
    """The four-class grip of an object from its body dimensions in cm (width, depth, height).

    In order, the first that applies:
    1. pinch: thin (smallest side < 1.2 cm) or tiny (largest side < 3 cm): coins, cards, pens;
    2. tripod: compact (largest side <= 8 cm): small balls, cubes, small toys;
    3. palmar wrist neutral: upright (height >= 1.15 x the larger horizontal side) and at most
       10 cm across: cans, bottles, mugs, tall boxes, figurines, grasped from the side, thumb up;
    4. palmar wrist pronated: everything else: large or wide items grasped from above.
    """
    dims = (float(width), float(depth), float(height))
    if any(not (d > 0) for d in dims):
        raise ValueError(f"dimensions must be positive and finite, got {dims}")
    smallest, largest = min(dims), max(dims)
    across = max(width, depth)
    if smallest < THIN_CM or largest < TINY_CM:
        return "pinch"
    if largest <= COMPACT_CM:
        return "tripod"
    if height >= UPRIGHT_RATIO * across and across <= SIDE_GRASP_CM:
        return "palmar_wrist_neutral"
    return "palmar_wrist_pronated"


def grip5_from_dimensions(width: float, depth: float, height: float) -> str:
    """Five grips: the four-class rule, except that a flat object (smallest side < 1.2 cm) at
    least 3 cm across its second side (cards, keys, flat lids) takes the lateral grip, held
    between the thumb and the side of the index.  Thin in two sides (pens, needles) stays pinch."""
    g = grip_from_dimensions(width, depth, height)
    dims = sorted((float(width), float(depth), float(height)))
    return "lateral" if dims[0] < THIN_CM and dims[1] >= LATERAL_CM else g


def grips_scheme(n: int) -> tuple[str, ...]:
    """The grip classes for ``n`` grips: 4 (the thesis) or 5 (with lateral)."""
    if int(n) not in (4, 5):
        raise ValueError(f"grips must be 4 (the thesis's) or 5 (with lateral), got {n}")
    return GRIPS4 if int(n) == 4 else GRIPS5


def grip_rule(n: int) -> Callable[[float, float, float], str]:
    """The labelling rule for ``n`` grips, from an object's three sides in cm: four grips,
    :func:`grip_from_dimensions`; five, :func:`grip5_from_dimensions`."""
    return grip5_from_dimensions if grips_scheme(n) == GRIPS5 else grip_from_dimensions


def with_grips(ds: "GraspDataset", n: int) -> "GraspDataset":
    """``ds`` (a synthetic set whose ``meta["objects"]`` lists each object's body dimensions)
    labelled with ``n`` grips by the same rule the generator labels with (four grips:
    :func:`grip_from_dimensions`; five: :func:`grip5_from_dimensions`); a set already labelled
    so is returned as it is."""
    classes = grips_scheme(n)
    if classes == tuple(ds.classes):
        return ds
    table = {o["object_id"]: o for o in ds.meta.get("objects", [])}
    missing = sorted(set(map(int, np.unique(ds.object_ids))) - set(table))
    if missing:
        raise ValueError(f"{ds.name}: {n} grips need each object's dimensions (meta['objects']); "
                         f"{len(missing)} object(s) lack them, e.g. {missing[:3]}. Only the synthetic sets have them.")
    rule = grip_rule(n)
    grip = {oid: rule(o["width_cm"], o["depth_cm"], o["height_cm"]) for oid, o in table.items()}
    labels = np.array([classes.index(grip[int(o)]) for o in ds.object_ids], int)
    return dataclasses.replace(ds, labels=labels, classes=classes)


def degol_from_dimensions(width: float, depth: float, height: float) -> str:
    """DeGol et al.'s five classes from the same dimensions: key (lateral) for flat items at
    least 3 cm across, tool for long thin handles, otherwise the four-class rule with tripod
    named three-jaw chuck and both palmar grips named power."""
    dims = sorted((float(width), float(depth), float(height)))
    g = grip_from_dimensions(width, depth, height)
    if dims[0] < THIN_CM and dims[1] >= TINY_CM:
        return "key"
    if dims[2] >= ELONGATED_RATIO * dims[1] and dims[2] >= 8.0:
        return "tool"
    return {"pinch": "pinch", "tripod": "three_jaw_chuck"}.get(g, "power")


def grip4_to_grip3(grip: str) -> str:
    """Four thesis grips to chapter 5's three: both palmar grips are power grips."""
    return {"pinch": "pinch", "tripod": "tripod", "palmar_wrist_neutral": "power",
            "palmar_wrist_pronated": "power"}[grip]


def normalize_degol(grip: str) -> str:
    """A DeGol label as written in its JSON (``3 jaw chuck``, ``power`` ...) to a GRIPS_DEGOL name."""
    g = grip.strip().lower().replace("-", " ").replace("_", " ")
    table = {"power": "power", "tool": "tool", "pinch": "pinch", "3 jaw chuck": "three_jaw_chuck",
             "three jaw chuck": "three_jaw_chuck", "tripod": "three_jaw_chuck", "key": "key", "lateral": "key"}
    if g not in table:
        raise ValueError(f"unknown DeGol grasp type {grip!r}; expected one of {', '.join(sorted(table))}")
    return table[g]


def degol_to_grip3(grip: str) -> str | None:
    """DeGol labels to the thesis's three classes (chapter 5): tool -> power, three-jaw chuck
    -> tripod, key dropped (None)."""
    return {"power": "power", "tool": "power", "pinch": "pinch", "three_jaw_chuck": "tripod",
            "key": None}[normalize_degol(grip)]
