"""Train / test splits, each with a leakage check that raises if train and test share what
they must not.

- within-object (WOC, thesis 3.3.3 / 3.4.4): every object's views are split, so test views are
  new but test objects are not;
- between-object (BOC): within each grip class the objects are split (about 1/k of each
  class's objects test per fold, as Table 3.4), all views of an object on one side;
- between-shape (BSC, 4.4.3): shape families on one side only; the thesis's two folds take
  the first 20 % of objects, ordered by family, as test, then the same from the other end;
- image-wise and object-wise k-fold for Cornell (4.4.3).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from sklearn.model_selection import GroupKFold, KFold

from .base import GraspDataset

KINDS = ("within_object", "between_object", "between_shape", "image", "object")


class LeakageError(AssertionError):
    """Train and test share images, objects or shape families that a split must keep apart."""


@dataclass
class Fold:
    """One train / test split as image indices into a dataset."""

    kind: str
    index: int
    train: np.ndarray
    test: np.ndarray


@dataclass
class Splits:
    """The folds of one split kind over one dataset, reproducible from ``seed``."""

    kind: str
    seed: int
    folds: list[Fold]
    dataset_fingerprint: str = ""
    params: dict = field(default_factory=dict)

    def __iter__(self):
        return iter(self.folds)

    def __len__(self) -> int:
        return len(self.folds)

    def head(self, n: int) -> "Splits":
        """The first ``n`` folds (at least one), with the same kind, seed, data and parameters:
        what a profile that evaluates fewer folds than it makes uses."""
        return replace(self, folds=self.folds[:max(1, int(n))], params={**self.params, "evaluated": max(1, int(n))})

    def save(self, path: str | os.PathLike) -> Path:
        """Write the folds as JSON (indices, kind, seed, data fingerprint)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({
            "kind": self.kind, "seed": self.seed, "dataset_fingerprint": self.dataset_fingerprint,
            "params": self.params,
            "folds": [{"index": f.index, "train": f.train.tolist(), "test": f.test.tolist()} for f in self.folds]}))
        return path

    @classmethod
    def load(cls, path: str | os.PathLike, dataset: GraspDataset | None = None) -> "Splits":
        """Read saved folds; with ``dataset``, check they were made for it and do not leak."""
        data = json.loads(Path(path).read_text())
        out = cls(kind=data["kind"], seed=data["seed"], dataset_fingerprint=data["dataset_fingerprint"],
                  params=data.get("params", {}),
                  folds=[Fold(data["kind"], f["index"], np.array(f["train"], int), np.array(f["test"], int))
                         for f in data["folds"]])
        if dataset is not None:
            if out.dataset_fingerprint and out.dataset_fingerprint != dataset.fingerprint():
                raise ValueError(f"{path}: these splits were made for other data "
                                 f"({out.dataset_fingerprint} != {dataset.fingerprint()})")
            for f in out.folds:
                check_fold(dataset, f)
        return out


def check_fold(ds: GraspDataset, fold: Fold) -> None:
    """Raise :class:`LeakageError` if ``fold`` lets train and test share what its kind forbids."""
    tr, te = np.asarray(fold.train), np.asarray(fold.test)
    if len(te) == 0 or len(tr) == 0:
        raise LeakageError(f"{fold.kind} fold {fold.index}: empty train or test set")
    shared = np.intersect1d(tr, te)
    if shared.size:
        raise LeakageError(f"{fold.kind} fold {fold.index}: {shared.size} images in both train and test")
    if fold.kind in ("between_object", "object"):
        both = np.intersect1d(ds.object_ids[tr], ds.object_ids[te])
        if both.size:
            raise LeakageError(f"{fold.kind} fold {fold.index}: objects {both[:10].tolist()} in both train and test")
    if fold.kind == "between_shape":
        if ds.families is None:
            raise LeakageError("between-shape folds need shape families")
        both = set(ds.families[tr]) & set(ds.families[te])
        if both:
            raise LeakageError(f"between_shape fold {fold.index}: shape families {sorted(both)} in both train and test")
    if fold.kind == "within_object":
        missing = np.setdiff1d(ds.object_ids[te], ds.object_ids[tr])
        if missing.size:
            raise LeakageError(f"within_object fold {fold.index}: test objects {missing[:10].tolist()} have no training views")
        for o in np.unique(ds.object_ids[te]):  # no view of an object on both sides
            a = ds.view_angles[tr][ds.object_ids[tr] == o]
            b = ds.view_angles[te][ds.object_ids[te] == o]
            if np.intersect1d(a[~np.isnan(a)], b[~np.isnan(b)]).size:
                raise LeakageError(f"within_object fold {fold.index}: object {o} has the same view in train and test")


def _finish(ds: GraspDataset, kind: str, seed: int, folds: list[tuple[np.ndarray, np.ndarray]], **params) -> Splits:
    out = Splits(kind, int(seed), [Fold(kind, i, np.sort(tr), np.sort(te)) for i, (tr, te) in enumerate(folds)],
                 ds.fingerprint(), params)
    for f in out.folds:
        check_fold(ds, f)
    return out


def within_object(ds: GraspDataset, k: int = 10, seed: int = 0, test_fraction: float | None = None) -> Splits:
    """WOC.  By default each object's views are shuffled and cut into ``k`` parts and fold i
    tests part i of every object.  With ``test_fraction`` the folds are ``k`` independent draws
    of that fraction of every object's views, as the thesis does (65 of 72 views train)."""
    rng = np.random.default_rng(seed)
    per_obj = [np.flatnonzero(ds.object_ids == o) for o in ds.objects]
    all_idx = np.arange(len(ds))
    folds = []
    if test_fraction is not None:
        for _ in range(k):
            te = np.concatenate([rng.choice(idx, max(1, int(round(test_fraction * len(idx)))), replace=False)
                                 for idx in per_obj if len(idx) > 1])
            folds.append((np.setdiff1d(all_idx, te), te))
        return _finish(ds, "within_object", seed, folds, k=k, test_fraction=test_fraction)
    parts: list[list[np.ndarray]] = [[] for _ in range(k)]
    for o, idx in zip(ds.objects, per_obj):
        idx = rng.permutation(idx)
        if len(idx) < k:
            raise ValueError(f"object {o} has {len(idx)} views, fewer than the {k} within-object folds")
        for i, chunk in enumerate(np.array_split(idx, k)):
            parts[i].append(chunk)
    for i in range(k):
        te = np.concatenate(parts[i])
        folds.append((np.setdiff1d(all_idx, te), te))
    return _finish(ds, "within_object", seed, folds, k=k)


def between_object(ds: GraspDataset, k: int = 10, seed: int = 0, test_fraction: float | None = None) -> Splits:
    """BOC.  By default, within each grip class the objects are shuffled and cut into ``k``
    parts and fold i tests part i of every class (all views of those objects).  With
    ``test_fraction`` the folds are ``k`` independent draws of that fraction of each class's
    objects (at least one; the thesis's 10 % per class, Table 3.4)."""
    rng = np.random.default_rng(seed)
    labels = ds.object_labels()
    by_class = {c: [o for o, lab in labels.items() if lab == c] for c in sorted(set(labels.values()))}
    test_objs: list[list[int]] = [[] for _ in range(k)]
    for c, objs in by_class.items():
        name = ds.classes[c] if c >= 0 else "unlabelled"
        if test_fraction is not None:
            if len(objs) < 2:
                raise ValueError(f"grip {name} has {len(objs)} object(s): cannot hold one out and still train on it")
            n_test = min(len(objs) - 1, max(1, int(round(test_fraction * len(objs)))))
            for i in range(k):
                test_objs[i].extend(rng.choice(objs, n_test, replace=False).tolist())
            continue
        objs = rng.permutation(objs)
        if len(objs) < k:
            raise ValueError(f"grip {name} has {len(objs)} objects, fewer than the {k} between-object folds")
        for i, chunk in enumerate(np.array_split(objs, k)):
            test_objs[i].extend(chunk.tolist())
    folds = []
    for objs in test_objs:
        te = np.isin(ds.object_ids, objs)
        folds.append((np.flatnonzero(~te), np.flatnonzero(te)))
    return _finish(ds, "between_object", seed, folds, k=k, test_fraction=test_fraction)


def between_shape(ds: GraspDataset, test_fraction: float = 0.2, seed: int = 0) -> Splits:
    """BSC (thesis 4.4.3): families in a seeded order; fold 0 tests the first families holding
    about ``test_fraction`` of the objects, fold 1 the same counted from the other end."""
    if ds.families is None:
        raise ValueError(f"{ds.name}: between-shape folds need shape families")
    rng = np.random.default_rng(seed)
    fam_of = {int(o): ds.families[np.flatnonzero(ds.object_ids == o)[0]] for o in ds.objects}
    order = list(rng.permutation(sorted(set(fam_of.values()))))
    n_obj = len(fam_of)
    folds = []
    for seq in (order, order[::-1]):
        test_fams, count = [], 0
        for fam in seq:
            if count >= test_fraction * n_obj:
                break
            test_fams.append(fam)
            count += sum(1 for f in fam_of.values() if f == fam)
        te = np.isin(ds.families.astype(str), test_fams)
        folds.append((np.flatnonzero(~te), np.flatnonzero(te)))
    return _finish(ds, "between_shape", seed, folds, test_fraction=test_fraction)


def image_wise(ds: GraspDataset, k: int = 5, seed: int = 0) -> Splits:
    """Image-wise k-fold (Cornell WOC): images shuffled, an object may be on both sides."""
    kf = KFold(n_splits=k, shuffle=True, random_state=seed)
    return _finish(ds, "image", seed, list(kf.split(np.arange(len(ds)))), k=k)


def object_wise(ds: GraspDataset, k: int = 5, seed: int = 0) -> Splits:
    """Object-wise k-fold (Cornell BOC): all images of an object on one side."""
    if (ds.object_ids < 0).any():
        raise ValueError(f"{ds.name}: object-wise folds need an object id for every image (an object table)")
    rng = np.random.default_rng(seed)
    objs = ds.objects
    relabel = dict(zip(objs, rng.permutation(len(objs))))  # seeded shuffle of the groups
    groups = np.array([relabel[o] for o in ds.object_ids])
    gkf = GroupKFold(n_splits=k)
    return _finish(ds, "object", seed, list(gkf.split(np.arange(len(ds)), groups=groups)), k=k)


def make_splits(ds: GraspDataset, kind: str, k: int = 5, seed: int = 0) -> Splits:
    """Splits of ``kind`` (one of :data:`KINDS`)."""
    if kind == "within_object":
        return within_object(ds, k, seed)
    if kind == "between_object":
        return between_object(ds, k, seed)
    if kind == "between_shape":
        return between_shape(ds, seed=seed)
    if kind == "image":
        return image_wise(ds, k, seed)
    if kind == "object":
        return object_wise(ds, k, seed)
    raise ValueError(f"unknown split kind {kind!r}; known: {', '.join(KINDS)}")
