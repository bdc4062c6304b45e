"""The real-time grip classifier on real photographs: every photo of a labelled set (Cornell,
with DeGol et al.'s grasp types collapsed to chapter 5's three grips) through the snapshot
pipeline and the network, as a camera frame would go, scored against its label.

Beside the accuracy it gives what a classifier that learnt nothing gets: the majority class's
share (always answering the most common grip) and each grip's share of the photos (the recall
a guesser drawing grips in those proportions would get on it, on average)."""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from ..data.base import GraspDataset
from ..data.labels import GRIPS3
from ..timing import opencv_one_thread
from .predictor import RealtimeGripModel

NONE = "no object"


def box_on_object(box: list[float] | None, rectangles: np.ndarray | None) -> bool | None:
    """Whether a snapshot box (x, y, w, h) holds the centre of at least one of the photo's
    labelled grasp rectangles (k, 4, 2), i.e. lies on the labelled object; None when the photo
    has no rectangles to tell, False when there is no box."""
    if rectangles is None or not len(rectangles):
        return None
    if box is None:
        return False
    x, y, w, h = box
    c = np.asarray(rectangles, float).mean(axis=1)
    return bool(np.any((c[:, 0] >= x) & (c[:, 0] <= x + w) & (c[:, 1] >= y) & (c[:, 1] <= y + h)))


def photo_test(model: RealtimeGripModel, photos: GraspDataset, progress: bool = False) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The three-grip accuracy of ``model`` on ``photos`` (labelled with :data:`GRIPS3`), per-grip
    recall, the grips it predicted, the confusion matrix (rows: the label; columns: the
    prediction, then photos where no object was found), the majority-class and per-grip chance
    levels, how many boxes lie on the labelled object (:func:`box_on_object`, where the photos
    have grasp rectangles) and the boxes' median longest side in frame pixels; and one row per
    photo (its id, label, prediction, probabilities and box)."""
    if tuple(photos.classes) != GRIPS3:
        raise ValueError(f"{photos.name}: photos labelled with {photos.classes}, expected the three grips {GRIPS3}")
    keep = np.flatnonzero(photos.labels >= 0)
    if not len(keep):
        raise ValueError(f"{photos.name}: no labelled photos to score")
    rows = []
    with opencv_one_thread():
        for i in tqdm(keep, desc=f"{photos.name} photos", disable=not progress, leave=False):
            out = model.predict(photos.images[i])
            rects = photos.rectangles[i] if photos.rectangles is not None else None
            rows.append({"image": str(photos.image_ids[i]), "object": int(photos.object_ids[i]),
                         "truth": GRIPS3[int(photos.labels[i])], "pred": out["grip3"] or NONE,
                         "grip4": out["grip"], "probabilities3": out["probabilities3"], "box": out["box"],
                         "found": out["found"], "on_object": box_on_object(out["box"], rects),
                         "box_px": (max(out["box"][2:]) * model.frame_size[0] / photos.images[i].shape[1]
                                    if out["box"] is not None else None)})
    truth = np.array([r["truth"] for r in rows])
    pred = np.array([r["pred"] for r in rows])
    cols = list(GRIPS3) + [NONE]
    confusion = [[int(np.sum((truth == t) & (pred == p))) for p in cols] for t in GRIPS3]
    counts = Counter(truth.tolist())
    share = {g: float(100 * counts.get(g, 0) / len(rows)) for g in GRIPS3}
    majority = max(GRIPS3, key=lambda g: share[g])
    metrics = {
        "dataset": photos.name, "photos": len(rows), "accuracy": float(100 * np.mean(truth == pred)),
        "per_grip": {g: float(100 * np.mean(pred[truth == g] == g)) if counts.get(g) else float("nan") for g in GRIPS3},
        "predicted": {g: int(np.sum(pred == g)) for g in cols},
        "grips_predicted": int(sum(np.any(pred == g) for g in GRIPS3)),
        "labels": {g: int(counts.get(g, 0)) for g in GRIPS3}, "share": share,
        "majority": {"grip": majority, "accuracy": share[majority]},
        "uniform_chance": float(100 / len(GRIPS3)),
        "confusion": {"rows": list(GRIPS3), "columns": cols, "counts": confusion},
        "no_object_found": int(np.sum(pred == NONE)),
        "boxes_on_object": (int(sum(bool(r["on_object"]) for r in rows))
                            if all(r["on_object"] is not None for r in rows if r["found"]) else None),
        "median_box_px": (float(np.median([r["box_px"] for r in rows if r["box_px"] is not None]))
                          if any(r["box_px"] is not None for r in rows) else float("nan")),
        "frame_size": list(model.frame_size),
    }
    metrics["above_majority"] = metrics["accuracy"] - share[majority]
    return metrics, rows


def rescaled(image: np.ndarray, zoom: float, frame_size: tuple[int, int]) -> np.ndarray:
    """``image`` scaled by ``zoom`` and cut (or padded with its border) to ``frame_size`` (width,
    height) about its centre: the photo as a camera with another field of view or distance
    would frame it."""
    import cv2

    W, H = frame_size
    r = cv2.resize(image, None, fx=zoom, fy=zoom, interpolation=cv2.INTER_AREA if zoom < 1 else cv2.INTER_LINEAR)
    h, w = r.shape[:2]
    py, px = max(0, H - h), max(0, W - w)
    if py or px:
        r = cv2.copyMakeBorder(r, py // 2, py - py // 2, px // 2, px - px // 2, cv2.BORDER_REPLICATE)
        h, w = r.shape[:2]
    y0, x0 = (h - H) // 2, (w - W) // 2
    return np.ascontiguousarray(r[y0:y0 + H, x0:x0 + W])


def scale_sweep(model: RealtimeGripModel, photos: GraspDataset, zooms: tuple[float, ...]) -> dict[float, dict[str, Any]]:
    """The three-grip accuracy and per-grip recall with every photo framed at each of ``zooms``
    (relative to resizing the whole photo to the webcam frame): whether the objects' apparent
    size is what the network misses."""
    return scale_sweeps({"": model}, photos, zooms)[""]


def scale_sweeps(models: dict[str, RealtimeGripModel], photos: GraspDataset,
                 zooms: tuple[float, ...]) -> dict[str, dict[float, dict[str, Any]]]:
    """:func:`scale_sweep` for several models, by name; models that make the same snapshots
    (:meth:`~.predictor.RealtimeGripModel.same_snapshots` for photos, which have no depth
    channel) share each photo's snapshot at each zoom, so the pipeline runs once per photo and
    zoom for all of them."""
    keep = np.flatnonzero(photos.labels >= 0)
    truth = np.array([GRIPS3[int(photos.labels[i])] for i in keep])
    groups: list[list[str]] = []
    for name, m in models.items():
        g = next((g for g in groups if models[g[0]].same_snapshots(m, depth=False)), None)
        if g is None:
            groups.append([name])
        else:
            g.append(name)
    preds: dict[str, dict[float, list[str]]] = {name: {float(z): [] for z in zooms} for name in models}
    with opencv_one_thread():
        for group in groups:
            lead = models[group[0]]
            for z in zooms:
                for i in keep:
                    img = photos.images[i]
                    base = lead.frame_size[0] / img.shape[1]
                    snap, fx, fy = lead.snapshot(rescaled(img, base * z, lead.frame_size))
                    for name in group:
                        preds[name][float(z)].append(models[name].classify(snap, fx, fy)["grip3"] or NONE)
    out: dict[str, dict[float, dict[str, Any]]] = {}
    for name, by_zoom in preds.items():
        out[name] = {}
        for z, pred in by_zoom.items():
            pred = np.array(pred)
            out[name][z] = {"accuracy": float(100 * np.mean(pred == truth)),
                            "per_grip": {g: float(100 * np.mean(pred[truth == g] == g)) if (truth == g).any()
                                         else float("nan") for g in GRIPS3}}
    return out


def square_cut(img: np.ndarray, x0: int, y0: int, s: int, background: tuple[int, int, int] | None = None) -> np.ndarray:
    """The ``s`` x ``s`` square of ``img`` (H, W, 3) whose top-left corner is (``x0``, ``y0``);
    where it passes the border, padded with the image's edge repeated, or with ``background``."""
    pad = max(0, -x0, -y0, x0 + s - img.shape[1], y0 + s - img.shape[0])
    if pad:
        fill = [(pad, pad), (pad, pad), (0, 0)]
        img = (np.pad(img, fill, mode="edge") if background is None else
               np.stack([np.pad(img[..., c], fill[:2], constant_values=background[c]) for c in range(3)], -1))
    return img[y0 + pad:y0 + pad + s, x0 + pad:x0 + pad + s]


def box_crops(photos: GraspDataset, rows: list[dict[str, Any]], margin: float = 0.15) -> tuple[list[np.ndarray], np.ndarray]:
    """The object each photo's snapshot box holds (``rows`` from :func:`photo_test`, boxes in the
    photo's pixels), cut out with ``margin`` of the box's longest side around it and made square
    with the photo's own pixels; and the rows' indices in ``photos``.  Photos without a box are
    left out."""
    index = {str(i): k for k, i in enumerate(photos.image_ids)}
    crops, idx = [], []
    for r in rows:
        if r["box"] is None:
            continue
        k = index[r["image"]]
        img = photos.images[k]
        x, y, w, h = r["box"]
        side = max(w, h) * (1 + 2 * margin)
        cx, cy = x + w / 2, y + h / 2
        x0, y0 = int(round(cx - side / 2)), int(round(cy - side / 2))
        crops.append(square_cut(img, x0, y0, max(1, int(round(side)))))
        idx.append(k)
    return crops, np.array(idx, int)


def in_domain_reference(photos: GraspDataset, rows: list[dict[str, Any]], sizes: tuple[int, ...] = (224,),
                        Cs: tuple[float, ...] = (0.01, 0.1, 1.0)) -> dict[str, Any]:
    """What a learner trained on the same camera's photos of *other* objects gets on these
    photos: ImageNet features of each snapshot box's crop (the pretrained EfficientNet-Lite0,
    :func:`box_crops`, resized to each of ``sizes`` pixels) and a logistic regression
    (scikit-learn, standardised features, inverse regularisation ``C``), scored
    leave-one-object-out (each photo predicted by a model that never saw its object; photos
    without an object id are their own group).  One result per size and ``C`` (``"96/0.1"``);
    the best of them is chosen on these photos, so it is an optimistic reference, not a result.
    It tells how far the labels can be learnt from the objects' looks on this set at all,
    beside what the real-time network learnt elsewhere."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import LeaveOneGroupOut, cross_val_predict
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    crops, idx = box_crops(photos, rows)
    y = photos.labels[idx]
    ok = y >= 0
    crops, idx, y = [c for c, k in zip(crops, ok) if k], idx[ok], y[ok]
    groups = photos.object_ids[idx].astype(int)
    lone = groups < 0
    groups[lone] = -1 - np.flatnonzero(lone)  # no object id: a group of its own
    if len(np.unique(groups)) < 3 or len(np.unique(y)) < 2:
        return {"photos": int(len(y)), "objects": int(len(np.unique(groups))), "skipped": "fewer than 3 objects or 2 grips"}
    out: dict[str, Any] = {"photos": int(len(y)), "objects": int(len(np.unique(groups))), "sizes": [int(v) for v in sizes],
                           "Cs": [float(c) for c in Cs],
                           "majority": float(100 * max(np.mean(y == k) for k in range(len(GRIPS3)))), "settings": {}}
    net = imagenet_trunk()
    for size in sizes:
        feats = imagenet_features(net, crops, size)
        for C in Cs:
            clf = make_pipeline(StandardScaler(), LogisticRegression(C=C, max_iter=5000))
            pred = cross_val_predict(clf, feats, y, groups=groups, cv=LeaveOneGroupOut())
            out["settings"][f"{size}/{C:g}"] = {"size": int(size), "C": float(C), **photo_scores(pred, y)}
    accs = {k: v["accuracy"] for k, v in out["settings"].items()}
    best = max(accs, key=accs.get)
    out.update(best=best, best_accuracy=accs[best], min_accuracy=min(accs.values()))
    return out


def imagenet_trunk() -> Any:
    """The pretrained EfficientNet-Lite0 (this book's ImageNet backbone) in evaluation mode; its
    new head is not used, only :meth:`forward_features`."""
    from ..models.pretrained import LiteClassifier

    return LiteClassifier(len(GRIPS3)).eval()


def imagenet_features(net: Any, crops: list[np.ndarray], size: int, batch: int = 16) -> np.ndarray:
    """ImageNet features (N, D) of uint8 RGB crops, each resized to ``size`` x ``size`` (area
    interpolation when shrinking, cubic when enlarging), from ``net`` (:func:`imagenet_trunk`),
    which is put in channels-last memory format in place (the same outputs, to float rounding)."""
    import torch

    from ..models.pretrained import normalize, square_resize

    square = np.stack([square_resize(c, size) for c in crops])
    net = net.to(memory_format=torch.channels_last)  # about 1.5 times faster on this CPU at 224 px
    with torch.no_grad():
        return np.concatenate([net.forward_features(normalize(square[s:s + batch]).contiguous(
            memory_format=torch.channels_last)).numpy() for s in range(0, len(square), batch)])


def photo_scores(pred: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """Three-grip accuracy, per-grip recall and the grips predicted, of predictions ``pred``
    (grip indices into :data:`GRIPS3`) against labels ``y``."""
    return {"accuracy": float(100 * np.mean(pred == y)),
            "per_grip": {g: float(100 * np.mean(pred[y == k] == k)) if (y == k).any() else float("nan")
                         for k, g in enumerate(GRIPS3)},
            "predicted": {g: int(np.sum(pred == k)) for k, g in enumerate(GRIPS3)}}


def object_cutouts(images: np.ndarray, masks: np.ndarray, background: tuple[int, int, int] | None,
                   margin: float = 0.15) -> list[np.ndarray]:
    """Each turntable image's object (its mask's box) cut out square with ``margin`` of the
    box's longest side around it, as :func:`box_crops` cuts a photo's snapshot box; outside the
    mask the pixels are ``background`` (an RGB colour), or the image's own with None.  An image
    whose mask is empty is kept whole."""
    out = []
    for img, m in zip(images, masks):
        ys, xs = np.nonzero(m)
        if background is not None:
            img = np.where(m[..., None], img, np.asarray(background, np.uint8)).astype(np.uint8)
        if not len(ys):
            out.append(img)
            continue
        h, w = ys.max() + 1 - ys.min(), xs.max() + 1 - xs.min()
        s = max(1, int(round(max(h, w) * (1 + 2 * margin))))
        y0, x0 = int(round((ys.min() + ys.max() + 1 - s) / 2)), int(round((xs.min() + xs.max() + 1 - s) / 2))
        out.append(square_cut(img, x0, y0, s, background))
    return out


def _library_and_photos(photos: GraspDataset, rows: list[dict[str, Any]], library: GraspDataset,
                        step: int) -> tuple[list[np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
    """What a reference learnt from a real library reads: the labelled photos' snapshot-box crops
    (:func:`box_crops`) and their grips, every ``step``-th labelled library image and its grip
    collapsed to three, and the record's header (the library's size, both sets' grip shares and
    the majority class); an empty crop list when no labelled photo has a box."""
    from ..data.labels import grip4_to_grip3

    if library.masks is None:
        raise ValueError(f"{library.name}: a library reference needs the objects' masks")
    if tuple(photos.classes) != GRIPS3:
        raise ValueError(f"{photos.name}: photos labelled with {photos.classes}, expected the three grips {GRIPS3}")
    crops, idx = box_crops(photos, rows)
    y = photos.labels[idx]
    ok = y >= 0
    crops, y = [c for c, k in zip(crops, ok) if k], y[ok]
    keep = np.flatnonzero(library.labels >= 0)[::max(1, int(step))]
    y_lib = np.array([GRIPS3.index(grip4_to_grip3(library.classes[int(library.labels[i])])) for i in keep], int)
    head: dict[str, Any] = {"library": library.name, "photos": int(len(y))}
    if crops:
        head.update(library_images=int(len(keep)), library_objects=int(len(np.unique(library.object_ids[keep]))),
                    library_share={g: float(100 * np.mean(y_lib == k)) for k, g in enumerate(GRIPS3)},
                    photo_share={g: float(100 * np.mean(y == k)) for k, g in enumerate(GRIPS3)},
                    majority=float(100 * max(np.mean(y == k) for k in range(len(GRIPS3)))))
    else:
        head["skipped"] = "no labelled photo has a snapshot box"
    return crops, y, keep, y_lib, head


LIGHT_GREY = (200, 200, 200)  # the second background a library's objects are cut out on: a table's grey


def library_reference(photos: GraspDataset, rows: list[dict[str, Any]], library: GraspDataset,
                      sizes: tuple[int, ...] = (224,), C: float = 0.1, step: int = 1,
                      backgrounds: dict[str, tuple[int, int, int] | None] | None = None) -> dict[str, Any]:
    """Whether a pretrained backbone would carry a real library's grips to these photos where
    the small CNN does not: ImageNet features (:func:`imagenet_features`) of every ``step``-th
    image of ``library`` (a real turntable set with four-grip labels, e.g. COIL-100's shipped
    ones, collapsed to three), its object cut out (:func:`object_cutouts`) on each of
    ``backgrounds`` (default: its own, and a light grey like a table), a logistic regression
    (scikit-learn, standardised features, ``C``) trained on them, one per size and background,
    then each photo's snapshot-box crop (:func:`box_crops`; photos without a box are left out)
    predicted.  One result per size and background, with one ``C`` fixed beforehand; the best of
    them (``best_accuracy``) is chosen on the photos.  The grips' shares in the library and in the
    photos are given beside, since a classifier learns the library's mix."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    backgrounds = {"its own": None, "light grey": LIGHT_GREY} if backgrounds is None else backgrounds
    crops, y, keep, y_lib, out = _library_and_photos(photos, rows, library, step)
    if not crops:
        return out
    out.update({"C": float(C), "sizes": [int(v) for v in sizes], "settings": {}})
    net = imagenet_trunk()
    for size in sizes:
        test = imagenet_features(net, crops, size)
        for name, bg in backgrounds.items():
            train = imagenet_features(net, object_cutouts(library.images[keep], library.masks[keep], bg), size)
            clf = make_pipeline(StandardScaler(), LogisticRegression(C=C, max_iter=5000)).fit(train, y_lib)
            out["settings"][f"{size}/{name}"] = {"size": int(size), "background": name,
                                                 **photo_scores(clf.predict(test), y)}
    accs = {k: v["accuracy"] for k, v in out["settings"].items()}
    best = max(accs, key=accs.get)
    out.update(best=best, best_accuracy=accs[best], min_accuracy=min(accs.values()))
    return out


def relit_crop(image: np.ndarray, size: int, rng: np.random.Generator) -> np.ndarray:
    """A random ``size`` x ``size`` cut of ``image`` (uint8 RGB, at least ``size`` on a side),
    mirrored left to right half the time, its brightness scaled by 0.7 to 1.3, each channel by
    0.85 to 1.15 and shifted by a normal draw (standard deviation 12 grey levels): the
    fine-tuning's augmentation, so that
    the network does not learn the library's exact framing and light."""
    y0, x0 = (int(rng.integers(0, d - size + 1)) for d in image.shape[:2])
    im = image[y0:y0 + size, x0:x0 + size]
    if rng.random() < 0.5:
        im = im[:, ::-1]
    im = im.astype(np.float32) * np.float32(rng.uniform(0.7, 1.3)) * rng.uniform(0.85, 1.15, 3).astype(np.float32) \
        + rng.normal(0, 12, 3).astype(np.float32)
    return np.clip(im, 0, 255).astype(np.uint8)


def finetuned_reference(photos: GraspDataset, rows: list[dict[str, Any]], library: GraspDataset, size: int = 128,
                        epochs: int = 8, lr: float = 3e-4, step: int = 2, seed: int = 0, batch_size: int = 32,
                        backgrounds: dict[str, tuple[int, int, int] | None] | None = None,
                        progress: bool = False) -> dict[str, Any]:
    """:func:`library_reference` a step further: the pretrained EfficientNet-Lite0 with a new
    three-grip head (:class:`~visgrasp_lite.models.pretrained.LiteClassifier`), every weight
    fine-tuned (Adam, a one-cycle rate peaking at ``lr``, the package's one training loop) on every
    ``step``-th library image, its object cut out on each of ``backgrounds`` (default: its own and
    a light grey) and resized to 1.15 ``size``, each presentation a :func:`relit_crop`.  After
    every epoch each photo's snapshot-box crop, resized to ``size``, is predicted.  The result
    (``final``) is the last epoch's, fixed beforehand; the epochs' ``curve`` is beside it, and its
    best epoch is chosen on the photos (optimistic)."""
    import torch

    from ..models.pretrained import LiteClassifier, normalize, square_resize
    from ..training import TrainSettings, fit, predict

    backgrounds = {"its own": None, "light grey": LIGHT_GREY} if backgrounds is None else backgrounds
    for name, value in (("epochs", epochs), ("step", step), ("size", size), ("batch_size", batch_size)):
        if int(value) < 1:
            raise ValueError(f"finetuned_reference: {name} must be at least 1, not {value}")
    if not backgrounds:
        raise ValueError("finetuned_reference: give at least one background to cut the library's objects out on")
    crops, y, keep, y_lib, out = _library_and_photos(photos, rows, library, step)
    if not crops:
        return out
    if not len(keep):
        raise ValueError(f"{library.name}: no labelled image to fine-tune on")

    big = int(round(1.15 * size))
    cuts = [c for bg in backgrounds.values() for c in object_cutouts(library.images[keep], library.masks[keep], bg)]
    train = np.stack([square_resize(c, big) for c in cuts])
    labels = torch.from_numpy(np.tile(y_lib, len(backgrounds)))
    test = np.stack([square_resize(c, size) for c in crops])
    rng = np.random.default_rng([int(seed), 4244])
    steps = -(-len(train) // batch_size)

    def batches(_epoch: int) -> Any:
        order = rng.permutation(len(train))
        for s in range(0, len(order), batch_size):
            b = order[s:s + batch_size]
            x = normalize(np.stack([relit_crop(train[i], size, rng) for i in b]))
            yield x.contiguous(memory_format=torch.channels_last), labels[b]

    curve: list[dict[str, Any]] = []

    def score(epoch: int, model: Any) -> None:  # on the run's device, predictions back on the CPU
        pred = predict(model, test, batch_size=64, transform=normalize).argmax(1).numpy()
        curve.append({"epoch": epoch + 1, **photo_scores(pred, y)})

    settings = TrainSettings(int(epochs), int(batch_size), float(lr), 0.9, 0.0, "adam", "onecycle", steps)
    with torch.random.fork_rng():  # the initialisation and dropout draw from the seed, not the caller's stream
        torch.manual_seed(int(seed))
        net = LiteClassifier(len(GRIPS3)).to(memory_format=torch.channels_last)  # channels-last: faster on the CPU
        history = fit(net, batches, torch.nn.CrossEntropyLoss(), settings, progress, desc="fine-tuning Lite0",
                      after_epoch=score)
    best = max(curve, key=lambda c: c["accuracy"])
    out.update(size=int(size), epochs=int(epochs), lr=float(lr), step=int(step), seed=int(seed),
               batch_size=int(batch_size), backgrounds=list(backgrounds), trained_images=int(len(train)),
               loss=[float(v) for v in history["loss"]], curve=curve, final=curve[-1],
               best_epoch=int(best["epoch"]), best_accuracy=float(best["accuracy"]))
    return out
