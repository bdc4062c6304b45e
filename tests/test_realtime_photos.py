"""The real-time grip classifier on real photographs (issue: the real-time grip classifier on real
photographs): real turntable sets as training data, the saved network, ``predict-grip`` with it,
and the scoring of labelled photographs."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from visgrasp_lite.data.base import GraspDataset
from visgrasp_lite.data.io import DataError
from visgrasp_lite.data.labels import GRIPS3, GRIPS4, GRIPS5
from visgrasp_lite.data.turntable_sets import dark_background_masks
from visgrasp_lite.grip.preprocess import Preprocess
from visgrasp_lite.models.cnn import GripCNN
from visgrasp_lite.realtime.photos import NONE, photo_test, rescaled
from visgrasp_lite.realtime.predictor import MODEL_FORMAT, RealtimeGripModel, collapse_to_three
from visgrasp_lite.realtime.snapshot import SnapshotPipeline
from visgrasp_lite.realtime.system import hold_out

from .conftest import COIL_DIR, CORNELL_DIR, assert_refuses_foreign_files, needs_coil, needs_cornell


def test_dark_background_masks_fill_print_and_drop_specks():
    imgs = np.full((3, 60, 60, 3), 26, np.uint8)
    imgs[:, 10:40, 15:35] = 200
    imgs[:, 20:25, 20:25] = 5  # dark print on the label: inside the object
    imgs[:, 55, 55] = 255  # a sensor speck
    m = dark_background_masks(imgs)
    assert m.shape == (3, 60, 60) and m.dtype == bool
    assert m[:, 10:40, 15:35].all() and m.sum() == 3 * 30 * 20
    dark = imgs.copy()
    dark[1] = 20
    with pytest.raises(DataError, match=r"image\(s\) \[1\]"):
        dark_background_masks(dark, name="obj-test")
    with pytest.raises(DataError, match="RGB"):
        dark_background_masks(imgs[..., 0])


@needs_coil
def test_dark_background_masks_on_real_coil100():
    import cv2

    files = sorted(COIL_DIR.glob("obj*__0.png"))[:12]
    imgs = np.stack([cv2.resize(cv2.imread(str(f))[..., ::-1], (128, 128)) for f in files])
    share = dark_background_masks(imgs).mean(axis=(1, 2))
    assert (share > 0.05).all() and (share < 0.95).all(), dict(zip([f.name for f in files], share.round(2)))


def _objects_dataset(per_grip=6, views=2) -> GraspDataset:
    n = 4 * per_grip * views
    objects = np.repeat(np.arange(4 * per_grip), views)
    return GraspDataset("toy", np.zeros((n, 8, 8, 3), np.uint8), objects // per_grip, GRIPS4, objects,
                        np.zeros(n), np.arange(n).astype(str).astype(object))


def test_hold_out_takes_a_third_of_every_grip_and_is_seeded():
    ds = _objects_dataset()
    held = hold_out(ds, seed=0)
    labels = ds.object_labels()
    assert sorted(sum(labels[o] == g for o in held) for g in range(4)) == [2, 2, 2, 2]
    assert hold_out(ds, seed=0) == held and hold_out(ds, seed=1) != held


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=5, max_size=5).filter(lambda v: sum(v) > 1e-3))
def test_collapse_to_three_sums_the_palmar_grips(values):
    p = np.array(values) / sum(values)
    p4 = p[:4] / p[:4].sum() if p[:4].sum() > 1e-9 else np.full(4, 0.25)
    q = collapse_to_three(p4, GRIPS4)
    assert q.sum() == pytest.approx(1) and (q >= 0).all()
    assert q[GRIPS3.index("power")] == pytest.approx(p4[2] + p4[3])
    assert q[GRIPS3.index("pinch")] == pytest.approx(p4[0]) and q[GRIPS3.index("tripod")] == pytest.approx(p4[1])
    q5 = collapse_to_three(p, GRIPS5)  # lateral is dropped, the rest renormalised
    rest = p[:4] / p[:4].sum() if p[:4].sum() > 1e-9 else None
    if rest is not None:
        assert q5 == pytest.approx([rest[0], rest[2] + rest[3], rest[1]])


def _tiny_model(seed=0) -> RealtimeGripModel:
    torch.manual_seed(seed)
    net = GripCNN("21RMN", in_shape=(36, 48), n_classes=4).eval()
    pipe = SnapshotPipeline(out_size=64, scale=np.float64(1.25))  # a NumPy scale, as pipeline_for gives
    return RealtimeGripModel(net, Preprocess((36, 48)), pipe, (160, 120), GRIPS4, {"library": "toy", "n": np.int64(3)})


def _frame(w=320, h=240, seed=0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = np.full((h, w, 3), 230, np.uint8) + rng.integers(0, 8, (h, w, 3), dtype=np.uint8)
    img[h // 3: h // 2, w // 3: w // 2] = (40, 60, 150)
    return img


def test_realtime_model_file_round_trip_and_refusals(tmp_path):
    model = _tiny_model()
    path = model.save(tmp_path / "rt.pt")
    assert path.is_file() and json.loads((tmp_path / "rt.pt.json").read_text())["format"] == MODEL_FORMAT
    back = RealtimeGripModel.load(path)
    assert back.frame_size == (160, 120) and back.classes == GRIPS4 and back.pipeline == model.pipeline
    a, b = model.predict(_frame()), back.predict(_frame())
    assert a["found"] and a["probabilities"] == pytest.approx(b["probabilities"]) and a["box"] == b["box"]
    x, y, w, h = a["box"]  # in the photo's pixels (320 x 240), not the frame's
    assert abs(x - 320 / 3) <= 8 and abs(w - 320 / 6) <= 12 and abs(y - 80) <= 8
    assert a["grip3"] in GRIPS3 and sum(a["probabilities3"].values()) == pytest.approx(1)
    assert_refuses_foreign_files(RealtimeGripModel.load, tmp_path, "visgrasp-lite grip model 1")  # a fusion design
    empty = model.predict(np.zeros((240, 320, 3), np.uint8))
    assert not empty["found"] and empty["grip"] is None and empty["reason"]


def test_predict_grip_runs_a_realtime_model(tmp_path, capsys):
    import cv2

    from visgrasp_lite.cli import main

    model = _tiny_model().save(tmp_path / "rt.pt")
    folder = tmp_path / "photos"
    folder.mkdir()
    for k in range(2):
        cv2.imwrite(str(folder / f"photo{k}.png"), _frame(seed=k)[..., ::-1])
    (folder / "broken.png").write_bytes(b"\x89PNG not really")
    out = tmp_path / "preds"
    assert main(["predict-grip", str(folder), "--model", str(model), "--out", str(out), "--draw"]) == 1
    assert "broken.png" in capsys.readouterr().err
    doc = json.loads((out / "photo0.json").read_text())
    assert doc["kind"] == "real-time network" and doc["depth"] is None and doc["trained_on"] == "toy"
    assert doc["grip"] in GRIPS4 and doc["grip3"] in GRIPS3 and len(doc["box"]) == 4
    assert sum(doc["probabilities"].values()) == pytest.approx(1)
    assert (out / "photo0_snapshot.png").is_file() and not (out / "broken.json").exists()
    torch.save({"format": "someone else's"}, tmp_path / "other.pt")
    assert main(["predict-grip", str(folder), "--model", str(tmp_path / "other.pt"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "someone else's" in err and "a real-time network" in err and "a fusion design" in err


def test_photo_test_counts_and_chance_levels():
    model = _tiny_model()
    n = 9
    imgs = np.stack([_frame(seed=k) for k in range(n)] + [np.zeros((240, 320, 3), np.uint8)])
    labels = np.array([1] * 6 + [0, 2, 2] + [1])  # power is the majority
    photos = GraspDataset("toy-photos", imgs, labels, GRIPS3, np.arange(n + 1), np.zeros(n + 1),
                          np.array([f"p{k}" for k in range(n + 1)], dtype=object))
    m, rows = photo_test(model, photos)
    assert m["photos"] == len(rows) == n + 1 and m["no_object_found"] == 1 and rows[-1]["pred"] == NONE
    cm = np.array(m["confusion"]["counts"])
    assert cm.sum() == n + 1 and m["confusion"]["columns"][-1] == NONE
    assert m["accuracy"] == pytest.approx(100 * np.trace(cm[:, :3]) / (n + 1))
    assert m["majority"] == {"grip": "power", "accuracy": pytest.approx(70.0)}
    assert sum(m["predicted"].values()) == n + 1 and m["share"]["tripod"] == pytest.approx(20.0)
    with pytest.raises(ValueError, match="three grips"):
        photo_test(model, GraspDataset("x", imgs, labels, GRIPS4, np.arange(n + 1), np.zeros(n + 1),
                                       np.arange(n + 1).astype(str).astype(object)))


def test_rescaled_keeps_the_frame_size():
    img = _frame()
    for z in (0.3, 0.5, 1.0, 2.0):
        assert rescaled(img, z, (160, 120)).shape == (120, 160, 3)


def test_scale_sweeps_share_snapshots_and_match_one_model_at_a_time(monkeypatch):
    import dataclasses

    from visgrasp_lite.realtime import photos as photos_mod

    a, b = _tiny_model(0), _tiny_model(1)
    b.pipeline = dataclasses.replace(b.pipeline, reference_depth=1.3, depth_margin=0.02)  # read only with depth
    c = _tiny_model(2)
    c.pipeline = dataclasses.replace(c.pipeline, edge_threshold=c.pipeline.edge_threshold * 2)  # other snapshots
    assert a.same_snapshots(b, depth=False) and not a.same_snapshots(b) and not a.same_snapshots(c, depth=False)
    n = 8
    imgs = np.stack([_frame(seed=k) for k in range(n)])
    photos = GraspDataset("toy-photos", imgs, np.arange(n) % 3, GRIPS3, np.arange(n), np.zeros(n),
                          np.array([f"p{k}" for k in range(n)], dtype=object))
    zooms = (1.0, 1.5)
    alone = {name: photos_mod.scale_sweep(m, photos, zooms) for name, m in (("a", a), ("b", b), ("c", c))}
    calls = []
    real = RealtimeGripModel.snapshot
    monkeypatch.setattr(RealtimeGripModel, "snapshot", lambda self, *x: calls.append(self) or real(self, *x))
    together = photos_mod.scale_sweeps({"a": a, "b": b, "c": c}, photos, zooms)
    assert together == alone
    assert len(calls) == 2 * n * len(zooms)  # a and b share their snapshots, c has its own


@needs_coil
@needs_cornell
def test_realtime_trained_on_coil100_and_scored_on_cornell(tmp_path):
    from visgrasp_lite import registry
    from visgrasp_lite.config import get_config
    from visgrasp_lite.realtime import report

    cfg = get_config("smoke", seed=1)
    data = {"coil100": str(COIL_DIR), "cornell": str(CORNELL_DIR)}
    model = tmp_path / "rt.pt"
    rec, out = registry.run("realtime", config=cfg, dataset="coil100", data=data, progress=False, out=tmp_path,
                            save_model_to=str(model))
    m, t = rec.metrics, rec.metrics["training"]
    assert t["library"] == "coil100" and t["clean_images"] == 0 and t["real_images"] > 0
    assert 0 < t["real_zoom"] < 1  # COIL-100 fills its frames: its objects are shrunk
    held, trained = set(t["real_objects_held_out"]), set(t["real_objects_trained_ids"])
    assert not held & trained and len(trained) == t["real_objects_trained"]
    assert held | trained == {int(f.name.split("__")[0][3:]) for f in COIL_DIR.glob("obj*__*.png")}
    assert 0.2 <= len(held) / (len(held) + len(trained)) <= 0.45
    assert m["accuracy_novel"] == m["accuracy"] and np.isnan(m["accuracy_seen"])  # no synthetic object trained on
    assert out.artifacts["setup"].novel == set(out.artifacts["setup"].objects)
    assert m["real_held_out"]["objects"] == len(held) and 0 <= m["real_held_out"]["accuracy"] <= 100
    assert "segmentation" not in m and "before" not in m  # those are the synthetic network's
    ph = m["photos"]
    assert ph["dataset"] == "cornell" and ph["photos"] == 75 and np.array(ph["confusion"]["counts"]).sum() == 75
    assert ph["labels"] == {"pinch": 7, "power": 47, "tripod": 21}  # DeGol's grips of pcd0100-0174, collapsed
    assert ph["majority"]["accuracy"] == pytest.approx(100 * 47 / 75)
    assert 0 <= ph["boxes_on_object"] <= 75 and ph["median_box_px"] > 0 and ph["webcam_median_box_px"] > 0
    assert report.segmentation_on_photos(ph).startswith("The snapshot pipeline found an object in")
    assert RealtimeGripModel.load(model).training["library"] == "coil100"
    mixed, _ = registry.run("realtime", config=cfg, dataset="coil100", data=data, progress=False, out=tmp_path, mix=True)
    assert mixed.metrics["training"]["library"] == "coil100+synthetic-turntable"
    assert mixed.metrics["training"]["clean_images"] > 0
    recs = {"COIL-100 only": rec, "mixed": mixed}
    table = report.photo_table(recs)
    assert list(table.index)[:2] == list(recs) and table.loc["mixed", "majority (%)"] == pytest.approx(62.7, abs=0.05)
    assert table.loc["chance: always power", "photos (%)"] == pytest.approx(62.7, abs=0.05)
    assert table.loc["chance: guessing in the photos' proportions", "tripod recall (%)"] == pytest.approx(28.0)
    v = report.photo_verdicts(recs)
    assert "of the 75 photographs" in report.photo_sentence(recs) and "median longest side" in report.size_sentence(rec)
    assert len(v) == 4 and all(x.holds in (True, False) for x in v)
    with pytest.raises(ValueError, match="real"):
        registry.run("realtime", config=cfg, progress=False, save=False, mix=True)
    with pytest.raises(ValueError, match="four-grip"):
        registry.run("realtime", config=cfg, dataset="coil100", data=data, progress=False, save=False, grips=5)


def _fake_aloi(root, objects=8, angles=range(0, 360, 30)):
    """ALOI's layout ({obj}/{obj}_r{angle}.png): a bright blob on a dark background per view."""
    import cv2

    for o in range(1, objects + 1):
        (root / str(o)).mkdir(parents=True)
        for a in angles:
            img = np.full((48, 64, 3), 24, np.uint8)
            cv2.circle(img, (32, 24), 6 + o, (60 + 20 * o, 200, 90), -1)
            cv2.imwrite(str(root / str(o) / f"{o}_r{a}.png"), img)


def test_real_library_reads_aloi_with_the_users_labels(tmp_path, monkeypatch):
    from visgrasp_lite.config import get_config
    from visgrasp_lite.realtime.system import real_library

    cfg = get_config("smoke")
    _fake_aloi(tmp_path / "aloi")
    data = {"aloi": str(tmp_path / "aloi")}
    monkeypatch.delenv("VISGRASP_ALOI_LABELS", raising=False)
    with pytest.raises(DataError, match="VISGRASP_ALOI_LABELS"):
        real_library(cfg, "aloi", data, progress=False)
    labels = tmp_path / "grips.csv"
    labels.write_text("object,grasp\n" + "".join(f"{o},{GRIPS4[(o - 1) % 4]}\n" for o in range(1, 9)))
    monkeypatch.setenv("VISGRASP_ALOI_LABELS", str(labels))
    ds = real_library(cfg, "aloi", data, progress=False)
    step = cfg.realtime.real_view_step
    assert len(ds) == 8 * len([a for a in range(0, 360, 30) if a % (5 * step) == 0])
    assert ds.masks is not None and ds.masks.any(axis=(1, 2)).all() and tuple(ds.classes) == GRIPS4
    held = hold_out(ds, cfg.seed)
    assert len(held) == 4 and len({ds.object_labels()[o] for o in held}) == 4  # one of each grip's two objects


def test_no_photos_without_cornell(monkeypatch):
    from visgrasp_lite.config import get_config
    from visgrasp_lite.realtime.experiments import photos_for
    from visgrasp_lite.registry import Context

    monkeypatch.delenv("VISGRASP_CORNELL", raising=False)
    assert photos_for(Context(get_config("smoke"), "synthetic-webcam", {})) is None


def test_box_on_object_and_snapshot_framing():
    from visgrasp_lite.realtime.photos import box_on_object
    from visgrasp_lite.realtime.system import framed

    rect = np.array([[[10, 10], [20, 10], [20, 14], [10, 14]]], float)  # centre (15, 12)
    assert box_on_object([12, 8, 6, 6], rect) is True and box_on_object([30, 8, 6, 6], rect) is False
    assert box_on_object(None, rect) is False and box_on_object([0, 0, 5, 5], None) is None
    assert box_on_object([12, 0, 6, 20], rect) is True  # a tall box over the centre
    assert box_on_object([12, 8, 30, 3], rect) is False  # a wide one that ends above it (y 8 to 11)
    img = np.zeros((1, 100, 100, 3), np.uint8)
    img[0, 20:80, 30:70] = 200
    ds = GraspDataset("toy", img, np.zeros(1, int), GRIPS4, np.zeros(1, int), np.zeros(1), np.array(["a"], dtype=object),
                      masks=img[..., 0] > 0)
    pipe = SnapshotPipeline(out_size=64, scale=1.0, base_row=0.75)
    out = framed(ds, 0.5, pipe)[0]  # 60 x 40 px shrunk to 30 x 20 in a 64-px snapshot, bottom at 3/4
    ys, xs = np.nonzero(out[..., 0])
    assert out.shape == (64, 64, 3) and abs((ys.max() + 1) - 48) <= 1 and abs(len(np.unique(ys)) - 30) <= 1
    assert abs(xs.mean() - 31.5) <= 1 and abs(len(np.unique(xs)) - 20) <= 1


def _coloured_photos(n_objects=9, views=3, seed=0) -> tuple[GraspDataset, list[dict]]:
    """Photos of objects whose grip follows their colour (learnable from looks), with boxes."""
    rng = np.random.default_rng(seed)
    colours = [(200, 30, 30), (30, 30, 200), (30, 200, 30)]
    imgs, labels, objs, rows = [], [], [], []
    for o in range(n_objects):
        g = o % 3
        for v in range(views):
            img = np.full((120, 160, 3), 235, np.uint8)
            x, y = int(rng.integers(5, 100)), int(rng.integers(5, 70))
            img[y:y + 40, x:x + 50] = np.clip(np.array(colours[g]) + rng.integers(-20, 20, 3), 0, 255)
            imgs.append(img); labels.append(g); objs.append(o)
            rows.append({"image": f"p{len(rows)}", "box": [float(x), float(y), 50.0, 40.0]})
    n = len(imgs)
    ds = GraspDataset("toy-photos", np.stack(imgs), np.array(labels), GRIPS3, np.array(objs), np.zeros(n),
                      np.array([r["image"] for r in rows], dtype=object))
    return ds, rows


def test_box_crops_are_square_around_the_box_and_padded_at_the_border():
    from visgrasp_lite.realtime.photos import box_crops

    ds, rows = _coloured_photos(3, 1)
    rows = rows + [{"image": "p0", "box": [150.0, 110.0, 20.0, 10.0]}, {"image": "p1", "box": None}]
    crops, idx = box_crops(ds, rows, margin=0.25)
    assert len(crops) == 4 and list(idx) == [0, 1, 2, 0]  # the photo without a box is left out
    assert all(c.shape[0] == c.shape[1] for c in crops)
    assert crops[0].shape[:2] == (75, 75)  # 50 px side and a quarter of it on each side
    centre = crops[0][30:45, 30:45].reshape(-1, 3).mean(0)
    assert centre[0] > 150 and centre[2] < 80  # the red object is in the middle
    assert crops[3].shape[:2] == (30, 30)  # past the corner: padded with the photo's edge, not cut short


def test_in_domain_reference_learns_labels_that_follow_the_looks_leaving_objects_out():
    from visgrasp_lite.realtime.photos import in_domain_reference

    ds, rows = _coloured_photos()
    ref = in_domain_reference(ds, rows, sizes=(48, 64), Cs=(0.1, 1.0))
    assert ref["objects"] == 9 and ref["photos"] == 27 and set(ref["settings"]) == {"48/0.1", "48/1", "64/0.1", "64/1"}
    assert ref["min_accuracy"] <= ref["best_accuracy"] == ref["settings"][ref["best"]]["accuracy"]
    assert ref["majority"] == pytest.approx(100 / 3)
    assert ref["best_accuracy"] >= 90  # colour decides the grip: learnt from the other objects
    # labels that follow the object, not its looks (each colour has every grip once): a new
    # object's grip cannot be learnt from the others
    by_object = np.array([0, 1, 2, 1, 2, 0, 2, 0, 1])
    arbitrary = GraspDataset(ds.name, ds.images, by_object[ds.object_ids], ds.classes, ds.object_ids, ds.view_angles,
                             ds.image_ids)
    assert in_domain_reference(arbitrary, rows, sizes=(64,), Cs=(0.1,))["best_accuracy"] < 50
    few = GraspDataset(ds.name, ds.images[:6], ds.labels[:6], ds.classes, ds.object_ids[:6], ds.view_angles[:6],
                       ds.image_ids[:6])
    assert "skipped" in in_domain_reference(few, rows[:6], sizes=(64,))


def _coloured_library(seed=1, grips=(0, 2, 1)) -> GraspDataset:
    """A turntable library on black: objects coloured as :func:`_coloured_photos`' (red, blue,
    green), each colour with the four-grip label ``grips[colour]``, with their masks."""
    rng = np.random.default_rng(seed)
    colours = [(200, 30, 30), (30, 30, 200), (30, 200, 30)]
    imgs, labels, objs = [], [], []
    for o in range(9):
        c = o % 3
        for v in range(4):
            img = np.zeros((64, 64, 3), np.uint8)
            h, w = int(rng.integers(20, 40)), int(rng.integers(20, 40))
            y, x = int(rng.integers(2, 62 - h)), int(rng.integers(2, 62 - w))
            img[y:y + h, x:x + w] = np.clip(np.array(colours[c]) + rng.integers(-20, 20, 3), 0, 255)
            imgs.append(img); labels.append(grips[c]); objs.append(o)
    n = len(imgs)
    images = np.stack(imgs)
    return GraspDataset("toy-library", images, np.array(labels), GRIPS4, np.array(objs), np.zeros(n),
                        np.array([f"l{i}" for i in range(n)], dtype=object), masks=images.max(-1) > 0)


def test_object_cutouts_are_square_around_the_mask_on_the_background_asked_for():
    from visgrasp_lite.realtime.photos import object_cutouts

    img = np.zeros((1, 50, 60, 3), np.uint8)
    img[0, 10:30, 20:40] = (200, 30, 30)  # a 20 x 20 object
    img[0, 6, 16] = (9, 9, 9)  # a speck outside the mask, inside the cut-out (rows 5 to 34, columns 15 to 44)
    mask = img[..., 0] == 200
    own, grey = object_cutouts(img, mask, None, margin=0.25)[0], object_cutouts(img, mask, (100, 110, 120), margin=0.25)[0]
    assert own.shape == grey.shape == (30, 30, 3)  # 20 px and a quarter of it on each side
    assert tuple(own[1, 1]) == (9, 9, 9) and tuple(grey[1, 1]) == (100, 110, 120)  # its own pixels, or the background
    assert tuple(own[5, 5]) == tuple(grey[5, 5]) == (200, 30, 30) and tuple(own[4, 4]) == (0, 0, 0)  # the object's corner
    corner = np.zeros((1, 20, 20, 3), np.uint8)
    corner[0, :8, :8] = 200
    cut = object_cutouts(corner, corner[..., 0] > 0, (100, 110, 120), margin=0.5)[0]
    assert cut.shape == (16, 16, 3) and tuple(cut[0, 0]) == (100, 110, 120)  # past the border: the background
    edge = object_cutouts(corner, corner[..., 0] > 0, None, margin=0.5)[0]
    assert edge.shape == (16, 16, 3) and tuple(edge[0, 0]) == (200, 200, 200)  # its own: the image's edge repeated
    blank = object_cutouts(np.zeros((1, 8, 8, 3), np.uint8), np.zeros((1, 8, 8), bool), None)[0]
    assert blank.shape == (8, 8, 3)  # no object: kept whole


def test_library_reference_carries_grips_that_follow_the_looks_and_not_arbitrary_ones():
    from visgrasp_lite.realtime import report
    from visgrasp_lite.realtime.photos import library_reference

    photos, rows = _coloured_photos()  # red pinch, blue power, green tripod
    lib = _coloured_library()  # red pinch, blue palmar neutral (power), green tripod
    like = {"its own": None, "like the photos": (235, 235, 235)}
    ref = library_reference(photos, rows, lib, sizes=(96,), backgrounds=like)
    assert set(ref["settings"]) == {"96/its own", "96/like the photos"} and ref["library_images"] == 36
    assert ref["library_objects"] == 9 and ref["photos"] == 27 and ref["majority"] == pytest.approx(100 / 3)
    assert ref["library_share"]["power"] == pytest.approx(100 / 3)
    assert ref["settings"]["96/like the photos"]["accuracy"] >= 90  # the grips follow the colours as the photos' do
    assert ref["photo_share"]["pinch"] == pytest.approx(100 / 3) and ref["best"] == "96/like the photos"
    assert ref["best_accuracy"] >= 90 and "reaches the goal" in report.library_sentence(ref, {})
    swapped = library_reference(photos, rows, _coloured_library(grips=(1, 0, 3)), sizes=(96,), step=2, backgrounds=like)
    assert swapped["library_images"] == 18  # red tripod, blue pinch, green power: wrong on the photos
    assert swapped["best_accuracy"] < 100 / 3 and "does not reach the goal" in report.library_sentence(swapped, {})

    def record(library: str, accuracy: float) -> SimpleNamespace:  # what the sentence reads of a realtime record
        return SimpleNamespace(metrics={"training": {"library": library}, "photos": {"accuracy": accuracy}})

    recs = {"mixed": record("toy-library+synthetic-turntable", 99.0), "library only": record("toy-library", 10.0)}
    assert "('library only') gets 10.0 %" in report.library_sentence(swapped, recs)  # the same library's, not the best
    assert "beats the small CNN but not the goal" in report.library_sentence(swapped, recs)
    recs["library only"] = record("toy-library", 50.0)
    assert "stays at or below the small CNN" in report.library_sentence(swapped, recs)
    recs["library only"] = SimpleNamespace(metrics={"training": {"library": "toy-library"}, "photos": {
        "accuracy": 95.0, "predicted": {"pinch": 9, "power": 9, "tripod": 9, "no object": 0}}})
    assert "reaches the goal, as the small CNN does" in report.library_sentence(ref, recs)
    recs["library only"].metrics["photos"]["predicted"]["tripod"] = 0  # the small CNN never says tripod: short of the goal
    assert "where the small CNN does not" in report.library_sentence(ref, recs)
    assert "not computed" in report.library_sentence(library_reference(photos, [dict(r, box=None) for r in rows], lib), {})
    table = report.library_table(ref)
    assert list(table.index) == ["96 px, its own", "96 px, like the photos", "majority class"]
    with pytest.raises(ValueError, match="masks"):
        library_reference(photos, rows, GraspDataset(lib.name, lib.images, lib.labels, lib.classes, lib.object_ids,
                                                     lib.view_angles, lib.image_ids), sizes=(64,))


def test_finetuned_reference_learns_grips_that_follow_the_looks_and_not_arbitrary_ones():
    from visgrasp_lite.realtime import plots, report
    from visgrasp_lite.realtime.photos import finetuned_reference

    photos, rows = _coloured_photos()  # red pinch, blue power, green tripod
    like = {"its own": None, "like the photos": (235, 235, 235)}
    ref = finetuned_reference(photos, rows, _coloured_library(), size=48, epochs=20, lr=2e-3, batch_size=12,
                              step=1, backgrounds=like)
    assert ref["trained_images"] == 72 and ref["library_images"] == 36 and ref["photos"] == 27
    assert len(ref["curve"]) == len(ref["loss"]) == 20 and ref["final"] == ref["curve"][-1]
    assert ref["loss"][-1] < ref["loss"][0] and ref["best_accuracy"] == max(c["accuracy"] for c in ref["curve"])
    assert ref["final"]["accuracy"] >= 90  # the grips follow the colours in both sets: fine-tuning learns them

    def metrics(r: dict, cnn: float) -> dict:  # what the sentence reads of a realtime-finetune record
        return {"finetuned": r, "small_cnn": {"accuracy": cnn, "per_grip": {g: 50.0 for g in r["photo_share"]},
                                              "predicted": {g: 9 for g in r["photo_share"]},
                                              "majority": {"accuracy": r["majority"]}}}

    assert "it reaches the goal, so fine-tuning carries" in report.finetune_sentence(metrics(ref, 40.0))
    assert "it reaches the goal, as the small CNN does" in report.finetune_sentence(metrics(ref, 95.0))
    one_grip = dict(ref, final=dict(ref["final"], predicted={"pinch": 27, "power": 0, "tripod": 0}))
    assert "never predicts power or tripod" in report.finetune_sentence(metrics(one_grip, 40.0))
    swapped = finetuned_reference(photos, rows, _coloured_library(grips=(1, 0, 3)), size=48, epochs=20, lr=2e-3,
                                  batch_size=12, step=2, backgrounds=like)
    assert swapped["trained_images"] == 36 and swapped["final"]["accuracy"] < 100 / 3  # learnt, and wrong on the photos
    assert "stays at or below the small CNN" in report.finetune_sentence(metrics(swapped, 40.0))
    assert "beats the small CNN by" in report.finetune_sentence(metrics(swapped, -1.0))
    table = report.finetune_table(metrics(swapped, 40.0))
    assert list(table.index)[-2:] == ["small CNN, same library", "majority class"] and len(table) == 22
    assert table.loc["small CNN, same library", "photos (%)"] == 40.0
    assert plots.finetune_figure(metrics(swapped, 40.0)) is not None
    none = finetuned_reference(photos, [dict(r, box=None) for r in rows], _coloured_library(), size=48, epochs=1)
    nothing = {"finetuned": none, "small_cnn": {"photos": 0}}
    assert "not trained" in report.finetune_sentence(nothing) and plots.finetune_figure(nothing) is None
    assert list(report.finetune_table(nothing).index) == ["majority class"]
    with pytest.raises(ValueError, match="epochs must be at least 1"):
        finetuned_reference(photos, rows, _coloured_library(), size=48, epochs=0)
    with pytest.raises(ValueError, match="at least one background"):
        finetuned_reference(photos, rows, _coloured_library(), size=48, backgrounds={})


@needs_coil
@needs_cornell
def test_realtime_finetune_scores_the_small_cnn_and_the_fine_tuned_backbone_on_the_same_boxes(tmp_path, monkeypatch):
    from visgrasp_lite import registry
    from visgrasp_lite.config import get_config
    from visgrasp_lite.registry import ParamError

    cfg = get_config("smoke")
    data = {"coil100": str(COIL_DIR), "cornell": str(CORNELL_DIR)}
    rec, out = registry.run("realtime-finetune", config=cfg, dataset="coil100", data=data, progress=False, out=tmp_path)
    ref, cnn = rec.metrics["finetuned"], rec.metrics["small_cnn"]
    boxes = sum(r["box"] is not None for r in out.artifacts["photo_rows"])
    assert ref["photos"] == cnn["photos"] == boxes and cnn["all_photos"]["photos"] == 75
    assert cnn["all_photos"]["majority"]["accuracy"] == pytest.approx(100 * 47 / 75)
    assert sum(cnn["predicted"].values()) == boxes  # the small CNN scored on the same photos as the fine-tuned one
    assert ref["size"] == cfg.realtime.finetune_size and len(ref["curve"]) == cfg.realtime.finetune_epochs
    assert ref["library"] == rec.metrics["training"]["library"] == "coil100"
    assert 0 <= ref["final"]["accuracy"] <= 100 and sum(ref["final"]["predicted"].values()) == boxes
    monkeypatch.delenv("VISGRASP_CORNELL", raising=False)
    with pytest.raises(ParamError, match="Cornell"):
        registry.run("realtime-finetune", config=cfg, dataset="coil100", data={"coil100": str(COIL_DIR)},
                     progress=False, save=False)


def test_a_snapshot_box_goes_back_to_the_image_s_pixels_along_each_axis():
    """A photo of another shape than the webcam's frame is squeezed to it: its box comes back
    with the x factor on x and width, the y factor on y and height."""
    from visgrasp_lite.realtime.predictor import RealtimeGripModel

    model = RealtimeGripModel(None, None, None, (320, 240), GRIPS4)
    out = model.classify(SimpleNamespace(found=False, bbox=(10, 20, 30, 40), reason="no object"), 2.0, 0.5)
    assert out["box"] == [20.0, 10.0, 60.0, 20.0] and out["grip"] is None
    assert out["probabilities"] == {g: 0.25 for g in GRIPS4}
