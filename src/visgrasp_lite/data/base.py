"""The one dataset interface that the synthetic generators and the real loaders both return."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np

from ..hashing import fingerprint


@dataclass
class GraspDataset:
    """Images with grip labels, object ids and view angles; optionally depth, masks and
    grasp rectangles.

    Attributes
    ----------
    name: where it came from (``synthetic-turntable``, ``coil100``, ``cornell``, ...).
    images: (N, H, W, 3) uint8 RGB.
    labels: (N,) int index into ``classes``, or -1 where unlabelled.
    classes: the grip names of the label scheme.
    object_ids: (N,) int, the physical object each image shows.
    view_angles: (N,) float degrees on the turntable, NaN where unknown.
    image_ids: (N,) str, a file name or a generated id per image.
    families: (N,) str shape family or category, or None.
    depth: (N, H, W) float32 metres (0 = no reading), or None.
    masks: (N, H, W) bool object masks, or None.
    rectangles / negatives: per image an (k, 4, 2) float array of Cornell-style corners (x, y),
        the first edge spanning the gripper opening, or None.
    meta: free-form provenance and load report (missing views, skipped rectangles, ...).
    """

    name: str
    images: np.ndarray
    labels: np.ndarray
    classes: tuple[str, ...]
    object_ids: np.ndarray
    view_angles: np.ndarray
    image_ids: np.ndarray
    families: np.ndarray | None = None
    depth: np.ndarray | None = None
    masks: np.ndarray | None = None
    rectangles: list[np.ndarray] | None = None
    negatives: list[np.ndarray] | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.images)
        for key in ("labels", "object_ids", "view_angles", "image_ids"):
            if len(getattr(self, key)) != n:
                raise ValueError(f"{self.name}: {key} has {len(getattr(self, key))} entries for {n} images")
        for key in ("families", "depth", "masks", "rectangles", "negatives"):
            v = getattr(self, key)
            if v is not None and len(v) != n:
                raise ValueError(f"{self.name}: {key} has {len(v)} entries for {n} images")

    def __len__(self) -> int:
        return len(self.images)

    @property
    def grips(self) -> np.ndarray:
        """The grip name of every image (``''`` where unlabelled)."""
        names = np.array(list(self.classes) + [""], dtype=object)
        return names[self.labels]

    @property
    def objects(self) -> np.ndarray:
        """The distinct object ids, sorted."""
        return np.unique(self.object_ids)

    def object_labels(self) -> dict[int, int]:
        """Each object's label: objects have one grip, as in the thesis; where a real dataset
        gives an object's images different labels (Cornell's label noise), the most common one
        (the smallest label index on a tie)."""
        out = {}
        for o in self.objects:
            labs = self.labels[self.object_ids == o]
            vals, counts = np.unique(labs, return_counts=True)
            out[int(o)] = int(vals[np.argmax(counts)])
        return out

    def subset(self, index: Sequence[int] | np.ndarray) -> "GraspDataset":
        """The images at ``index`` (int indices or a boolean mask), all fields kept aligned."""
        idx = np.asarray(index)
        if idx.dtype == bool:
            idx = np.flatnonzero(idx)
        pick = lambda a: None if a is None else (  # noqa: E731
            [a[i] for i in idx] if isinstance(a, list) else a[idx])
        return replace(self, images=self.images[idx], labels=self.labels[idx],
                       object_ids=self.object_ids[idx], view_angles=self.view_angles[idx],
                       image_ids=self.image_ids[idx], families=pick(self.families),
                       depth=pick(self.depth), masks=pick(self.masks),
                       rectangles=pick(self.rectangles), negatives=pick(self.negatives),
                       meta=dict(self.meta))

    def relabel(self, mapping: dict[str, str | None], classes: tuple[str, ...]) -> "GraspDataset":
        """Map grip names to another scheme; images whose grip maps to None are dropped."""
        new = [mapping.get(g) if g else None for g in self.grips]
        keep = np.array([g is not None for g in new])
        out = self.subset(keep)
        out.labels = np.array([classes.index(g) for g, k in zip(new, keep) if k], dtype=int)
        out.classes = tuple(classes)
        out.meta["relabelled_dropped"] = int((~keep).sum())
        return out

    def class_counts(self, per: str = "image") -> dict[str, int]:
        """How many images (``per='image'``) or objects (``per='object'``) each grip has."""
        if per == "object":
            labs = np.array(list(self.object_labels().values()), dtype=int)
        else:
            labs = self.labels
        return {c: int((labs == i).sum()) for i, c in enumerate(self.classes)}

    def fingerprint(self) -> str:
        """A hash of the images, labels and ids: two equal fingerprints mean the same data."""
        return fingerprint(self.name, self.images.tobytes(), self.labels.tobytes(),
                           self.object_ids.tobytes(), list(map(str, self.image_ids)))

    def summary(self) -> dict[str, Any]:
        """Counts for reports and records."""
        out: dict[str, Any] = {
            "name": self.name, "images": len(self), "objects": int(len(self.objects)),
            "image_shape": list(self.images.shape[1:]), "classes": list(self.classes),
            "images_per_class": self.class_counts("image"),
            "objects_per_class": self.class_counts("object"),
            "unlabelled_images": int((self.labels < 0).sum()),
            "has_depth": self.depth is not None, "has_rectangles": self.rectangles is not None,
        }
        if self.rectangles is not None:
            out["rectangles"] = int(sum(len(r) for r in self.rectangles))
        if self.families is not None:
            out["families"] = int(len(set(self.families)))
        return out
