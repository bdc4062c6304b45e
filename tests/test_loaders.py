import json

import numpy as np
import pytest

from visgrasp_lite.data.cornell import depth_from_pcd, load_cornell
from visgrasp_lite.data.io import DataError, LayoutError, read_rgb
from visgrasp_lite.data.turntable_sets import load_aloi, load_coil100, read_grip_csv
from visgrasp_lite.data.rectangles import write_cornell_rectangles
from visgrasp_lite.grasp.geometry import GraspRectangle

from .conftest import COIL_DIR, CORNELL_DIR, needs_coil, needs_cornell, write_png


def _img(seed, size=(32, 32)):
    return np.random.default_rng(seed).integers(0, 255, (*size, 3), dtype=np.uint8)


# ------------------------------------------------------------------ COIL-100 fixture

@pytest.fixture
def coil_dir(tmp_path):
    root = tmp_path / "coil"
    for obj in (1, 2, 3):
        for angle in range(0, 360, 30):
            if obj == 2 and angle == 60:
                continue  # a missing view
            size = (16, 16) if obj == 3 else (32, 32)  # object 3 downsized
            write_png(root / f"obj{obj}__{angle}.png", _img(obj * 1000 + angle, size))
    (root / "README.txt").write_text("not an image")
    return root


def test_coil_loader_reports_missing_and_downsized(coil_dir):
    ds = load_coil100(coil_dir, size=32, progress=False)
    rep = ds.meta["report"]
    assert len(ds) == 35 and ds.images.shape[1:] == (32, 32, 3)
    assert 60 in rep["missing_views"][2]
    assert rep["resized_objects"] == {3: 12}
    assert rep["other_files"] == ["README.txt"]
    grips = read_grip_csv()
    assert ds.grips[0] == grips[1] == "pinch"  # the shipped labels: object 1 is a gum pack
    assert len(grips) == 100


def test_coil_views_thinned_before_reading_are_the_subset_of_all(coil_dir, monkeypatch):
    import visgrasp_lite.data.turntable_sets as ts

    full = load_coil100(coil_dir, size=32, progress=False)
    reads = []
    real = ts.read_rgb
    monkeypatch.setattr(ts, "read_rgb", lambda path, modes: reads.append(path.name) or real(path, modes))
    thin = load_coil100(coil_dir, size=32, progress=False, view_step=12)  # every 60 degrees
    keep = np.flatnonzero(np.round(full.view_angles) % 60 == 0)
    assert len(thin) == len(keep) == 17  # 3 objects x 6 views, object 2's 60-degree view missing
    assert len(reads) == len(keep)  # the other files were never decoded
    assert thin.fingerprint() == full.subset(keep).fingerprint()
    assert thin.meta["report"]["view_step"] == 12
    with pytest.raises(ValueError, match="view_step"):
        load_coil100(coil_dir, size=32, progress=False, view_step=0)


def test_coil_missing_labels(coil_dir, tmp_path):
    labels = tmp_path / "labels.csv"
    labels.write_text("object,grasp\n1,pinch\n2,tripod\n")
    with pytest.raises(DataError, match=r"no grip label for object\(s\) \[3\]"):
        load_coil100(coil_dir, size=32, labels=labels, progress=False)
    ds = load_coil100(coil_dir, size=32, labels=labels, on_missing_label="skip", progress=False)
    assert ds.meta["report"]["skipped_unlabelled_objects"] == [3]
    assert ds.meta["report"]["skipped_unlabelled_images"] == 12
    labels.write_text("object,grasp\n1,fist\n")
    with pytest.raises(DataError, match="unknown grip 'fist'"):
        load_coil100(coil_dir, labels=labels, progress=False)


def test_coil_wrong_layout(tmp_path):
    (tmp_path / "sub").mkdir()
    write_png(tmp_path / "sub" / "obj1__0.png", _img(0))
    with pytest.raises(LayoutError, match=r"obj\{N\}__\{angle\}.png.*sub-folders \['sub'\]"):
        load_coil100(tmp_path, progress=False)


def test_corrupt_and_truncated_images(coil_dir):
    bad = coil_dir / "obj1__30.png"
    data = bad.read_bytes()
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(DataError, match="obj1__30.png"):
        load_coil100(coil_dir, size=32, progress=False)
    for cut in (8, 33, len(data) - 12, len(data) - 1):  # in the header, the data, and only the end chunk lost
        bad.write_bytes(data[:cut])
        with pytest.raises(DataError, match=r"obj1__30.png: not a readable image \(corrupt or truncated"):
            read_rgb(bad)
    bad.write_bytes(data + b"\x00 bytes after the end chunk")  # a whole PNG with trailing bytes is still its image
    trailing = read_rgb(bad)
    bad.write_bytes(data)
    np.testing.assert_array_equal(trailing, read_rgb(bad))
    bad.write_bytes(b"this is not a png at all")
    with pytest.raises(DataError, match=r"obj1__30.png: not a readable image"):
        read_rgb(bad)
    bad.write_bytes(b"")
    with pytest.raises(DataError, match="empty"):
        read_rgb(bad)


def test_a_rectangle_with_a_non_finite_corner_says_so():
    from visgrasp_lite.data.rectangles import RectangleError, check_corners

    with pytest.raises(RectangleError, match="non-finite corners"):
        check_corners([[0, 0], [10, 0], [10, float("nan")], [0, 5]])
    with pytest.raises(RectangleError, match="non-finite corners"):
        GraspRectangle.from_corners([[0, 0], [10, 0], [10, float("inf")], [0, 5]])
    with pytest.raises(RectangleError, match="no area"):
        check_corners([[0, 0], [10, 0], [20, 0], [5, 0]])


@needs_coil
def test_real_coil_subset():
    ds = load_coil100(COIL_DIR, progress=False)
    assert len(ds) == 3568 and len(ds.objects) == 50
    assert ds.images.shape[1:] == (128, 128, 3)
    assert ds.meta["report"]["resized_objects"] == {1: 70}
    assert ds.meta["report"]["missing_views"][1] == [160, 180]
    assert ds.class_counts("object") == {"pinch": 10, "tripod": 9, "palmar_wrist_neutral": 22,
                                         "palmar_wrist_pronated": 9}


# ------------------------------------------------------------------ ALOI fixture

@pytest.mark.parametrize("variant", ["", "png4", "grey4"])
def test_aloi_layouts(tmp_path, variant):
    base = tmp_path / "aloi" / variant if variant else tmp_path / "aloi"
    for obj in (1, 2):
        for angle in (0, 5, 10):
            img = _img(obj + angle, (24, 32))
            if variant.startswith("grey"):
                img = img[:, :, 0]
            write_png(base / str(obj) / f"{obj}_r{angle}.png", img)
    labels = tmp_path / "aloi_grips.csv"
    labels.write_text("object,grasp\n1,tripod\n2,palmar_wrist_neutral\n")
    ds = load_aloi(tmp_path / "aloi", labels=labels, progress=False)
    assert len(ds) == 6 and ds.images.shape[1:] == (24, 32, 3)
    assert list(ds.view_angles[:3]) == [0, 5, 10]
    assert ds.grips[-1] == "palmar_wrist_neutral"
    unl = load_aloi(tmp_path / "aloi", progress=False)
    assert (unl.labels == -1).all() and "no grip labels" in unl.meta["report"]["note"]


def test_aloi_wrong_layouts(tmp_path):
    write_png(tmp_path / "flat" / "1_r0.png", _img(0))
    with pytest.raises(LayoutError, match=r"numbered folders \{obj\}/ holding \{obj\}_r\{angle\}.png"):
        load_aloi(tmp_path / "flat", progress=False)
    write_png(tmp_path / "mixed" / "1" / "2_r0.png", _img(0))
    with pytest.raises(LayoutError, match="do not follow"):
        load_aloi(tmp_path / "mixed", progress=False)


# ------------------------------------------------------------------ Cornell fixture

@pytest.fixture
def cornell_dir(tmp_path):
    root = tmp_path / "cornell"
    folder = root / "01"
    for k, sid in enumerate(("pcd0100", "pcd0101", "pcd0102")):
        write_png(folder / f"{sid}r.png", _img(k, (48, 64)))
        rects = np.array([GraspRectangle.from_params(30, 20, 10 * k, 20, 8).points])
        write_cornell_rectangles(folder / f"{sid}cpos.txt", rects)
        write_cornell_rectangles(folder / f"{sid}cneg.txt", rects + 5)
    with open(folder / "pcd0101cpos.txt", "a") as fh:
        fh.write("NaN NaN\n1 2\n3 4\n5 6\n")
    import cv2

    cv2.imwrite(str(folder / "pcd0100d.tiff"), np.full((48, 64), 0.7, np.float32))
    # pcd0101: only a point cloud; pcd0102: no depth at all
    lines = ["# .PCD v.7", "FIELDS x y z rgb index", "POINTS 2", "DATA ascii",
             "300 400 0 4.2e+06 65", "0 0 700 4.2e+06 66"]
    (folder / "pcd0101.txt").write_text("\n".join(lines) + "\n")
    (root / "degol_grasp_types.json").write_text(json.dumps({
        "pcd0100r.png": {"grip": "power"}, "pcd0101r.png": {"grip": "3 jaw chuck"}, "pcd0102r.png": {"grip": "key"}}))
    (root / "objects_01.csv").write_text("sample,object,description\npcd0100,0,a\npcd0101,0,a\npcd0102,1,b\n")
    return root


def test_cornell_fixture(cornell_dir):
    with pytest.warns(UserWarning, match=r"pcd0101cpos.txt:5: skipping rectangle 2 \(NaN corner\)"):
        ds = load_cornell(cornell_dir, scheme="degol5", progress=False, with_depth=True)
    rep = ds.meta["report"]
    assert len(ds) == 3 and rep["nan_rectangles"] == {"pcd0101cpos.txt": [5]}
    assert [len(r) for r in ds.rectangles] == [1, 1, 1]
    assert list(ds.grips) == ["power", "three_jaw_chuck", "key"]
    assert rep["depth_from_pcd"] == ["pcd0101"] and rep["missing_depth"] == ["pcd0102"]
    assert ds.depth[0].mean() == pytest.approx(0.7)
    assert ds.depth[1].reshape(-1)[65] == pytest.approx(0.5)  # sqrt(300^2 + 400^2) mm
    assert ds.depth[1].reshape(-1)[66] == pytest.approx(0.7)
    assert list(ds.object_ids) == [0, 0, 1]
    with pytest.warns(UserWarning):
        three = load_cornell(cornell_dir, progress=False)
    assert len(three) == 2 and rep is not three.meta["report"]
    assert three.meta["report"]["dropped_key"] == ["pcd0102"]  # key is dropped in the 3-class scheme
    assert list(three.grips) == ["power", "tripod"]


def test_cornell_bad_inputs(cornell_dir, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(LayoutError, match="pcdXXXXr.png"):
        load_cornell(empty, progress=False)
    (cornell_dir / "01" / "pcd0100cpos.txt").write_text("1 2\n3 4\n")
    with pytest.raises(DataError, match=r"pcd0100cpos.txt: 2 corner lines"):
        load_cornell(cornell_dir, progress=False)


def test_cornell_missing_label(cornell_dir):
    (cornell_dir / "degol_grasp_types.json").write_text(json.dumps({"pcd0100r.png": {"grip": "power"}}))
    with pytest.raises(DataError, match="no grasp-type label for pcd0101r.png"):
        load_cornell(cornell_dir, progress=False)
    ds = load_cornell(cornell_dir, progress=False, on_missing_label="skip")
    assert ds.meta["report"]["unlabelled"] == ["pcd0101", "pcd0102"]


def test_point_cloud_errors(tmp_path):
    p = tmp_path / "pcd0001.txt"
    p.write_text("# header only\n")
    with pytest.raises(DataError, match="no point lines"):
        depth_from_pcd(p)
    p.write_text("1 2 3 4 999999999\n")
    with pytest.raises(DataError, match="outside"):
        depth_from_pcd(p)


def test_point_cloud_indices_run_to_the_last_pixel_and_no_further(tmp_path):
    """``index`` = row * width + column: the last pixel (H W - 1) is in the image, H W is not."""
    p = tmp_path / "pcd0001.txt"
    h, w = 3, 4
    p.write_text(f"0 0 500 0 {h * w - 1}\n0 0 800 0 4\n")
    d = depth_from_pcd(p, (h, w))
    assert d[h - 1, w - 1] == pytest.approx(0.5) and d[1, 0] == pytest.approx(0.8) and (d > 0).sum() == 2
    p.write_text(f"0 0 500 0 {h * w}\n")
    with pytest.raises(DataError, match="pcd0001.txt: point index outside a 4x3 image"):
        depth_from_pcd(p, (h, w))


def test_rectangles_outside_the_image_are_dropped_and_those_across_its_border_kept():
    """split_outside on a 100 x 60 (cols x rows) image: the rectangles wholly beyond each of its
    four sides are dropped; one across a side is kept and counted; one inside is kept."""
    from visgrasp_lite.data.cornell import split_outside

    def box(x0, y0, x1, y1):
        return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]

    rects = np.array([box(10, 10, 30, 20),  # inside
                      box(-30, 10, -1, 20), box(100, 10, 120, 20),  # beyond the left and right sides
                      box(10, -20, 30, -0.5), box(10, 60, 30, 70),  # beyond the top and the bottom (row 59 is the last)
                      box(80, 20, 110, 30), box(10, 50, 30, 65),  # across the right side, across the bottom
                      box(70, 40, 99, 59)])  # touching the last column and row: inside
    kept, outside, partly = split_outside(rects, (60, 100))
    assert outside == 4 and partly == 2
    np.testing.assert_array_equal(kept, rects[[0, 5, 6, 7]])
    assert split_outside(np.zeros((0, 4, 2)), (60, 100))[1:] == (0, 0)


def test_a_cornell_sample_found_in_two_folders_is_an_error(cornell_dir):
    import shutil

    (cornell_dir / "02").mkdir()
    for name in ("pcd0100r.png", "pcd0100cpos.txt"):
        shutil.copy(cornell_dir / "01" / name, cornell_dir / "02" / name)
    with pytest.raises(DataError, match=r"samples found twice: \['pcd0100'\]"):
        load_cornell(cornell_dir, progress=False)


def test_cornell_object_table_names_may_carry_spaces_and_a_sample_it_lacks_is_reported(cornell_dir):
    (cornell_dir / "objects_01.csv").write_text("sample,object\n pcd0100 ,3\npcd0101 ,3\n\tpcd0102,4\n")
    with pytest.warns(UserWarning):
        ds = load_cornell(cornell_dir, scheme="degol5", progress=False)
    assert list(ds.object_ids) == [3, 3, 4] and ds.meta["report"]["not_in_object_table"] == []
    (cornell_dir / "objects_01.csv").write_text("sample,object\npcd0100,3\npcd0101,3\n")  # pcd0102 not in it
    with pytest.warns(UserWarning):
        ds = load_cornell(cornell_dir, scheme="degol5", progress=False)
    assert list(ds.object_ids) == [3, 3, -1] and ds.meta["report"]["not_in_object_table"] == ["pcd0102"]


def test_cornell_images_of_two_sizes_are_refused(cornell_dir):
    write_png(cornell_dir / "01" / "pcd0101r.png", _img(1, (40, 64)))
    with pytest.raises(DataError, match=r"cornell: Cornell images of several sizes \[\(40, 64, 3\), \(48, 64, 3\)\]"):
        load_cornell(cornell_dir, scheme="degol5", progress=False, with_depth=False)


@needs_cornell
def test_real_cornell_subset():
    with pytest.warns(UserWarning, match="NaN corner"):
        ds = load_cornell(CORNELL_DIR, progress=False)
    rep = ds.meta["report"]
    assert len(ds) == 75 and len(ds.objects) == 22
    assert rep["nan_rectangles"] == {"pcd0132cpos.txt": [9, 13], "pcd0165cpos.txt": [9]}
    assert ds.depth.shape == (75, 480, 640) and ds.depth.max() < 3.0 and ds.depth.max() > 0.3
    assert min(len(r) for r in ds.rectangles) >= 1
