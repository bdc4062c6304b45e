"""Classification metrics as the thesis reports them (3.3.3): accuracy overall and per grip,
and the chance level of each grip computed from the test set's composition (Table 3.2)."""

from __future__ import annotations

from typing import Sequence

import numpy as np
from sklearn.metrics import confusion_matrix


def accuracy(y_true: np.ndarray, y_pred: np.ndarray) -> float:
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    return float((y_true == y_pred).mean()) if len(y_true) else float("nan")


def per_class_accuracy(y_true: np.ndarray, y_pred: np.ndarray, classes: Sequence[str]) -> dict[str, float]:
    """Recall of each class (the thesis's 'accuracy for each grasp'); NaN for a class absent from the test set."""
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    out = {}
    for c, name in enumerate(classes):
        m = y_true == c
        out[name] = float((y_pred[m] == c).mean()) if m.any() else float("nan")
    return out


def chance_levels(test_object_labels: np.ndarray, classes: Sequence[str]) -> dict[str, float]:
    """Probability that a randomly picked test object belongs to each class (Table 3.2)."""
    labs = np.asarray(test_object_labels)
    return {name: float((labs == c).mean()) if len(labs) else float("nan") for c, name in enumerate(classes)}


def confusion(y_true: np.ndarray, y_pred: np.ndarray, n_classes: int) -> np.ndarray:
    return confusion_matrix(y_true, y_pred, labels=list(range(n_classes)))
