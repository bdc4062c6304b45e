import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from visgrasp_lite.data.rectangles import RectangleFileError, read_cornell_rectangles, write_cornell_rectangles
from visgrasp_lite.grasp.geometry import (GraspRectangle, RectangleError, angle_difference, cornell_match, iou,
                                          normalize_angle)

coord = st.floats(-500, 500, allow_nan=False)
size = st.floats(2, 150, allow_nan=False)
angle = st.floats(-720, 720, allow_nan=False)


@st.composite
def rects(draw):
    return GraspRectangle.from_params(draw(coord), draw(coord), draw(angle), draw(size), draw(size))


@given(rects(), rects())
@settings(max_examples=150, deadline=None)
def test_iou_is_symmetric_and_bounded(a, b):
    assert iou(a, b) == pytest.approx(iou(b, a), abs=1e-9)
    assert 0.0 <= iou(a, b) <= 1.0 + 1e-9


@given(rects())
@settings(max_examples=100, deadline=None)
def test_iou_with_itself_is_one(r):
    assert iou(r, r) == pytest.approx(1.0)


@given(rects(), st.permutations(range(4)))
@settings(max_examples=100, deadline=None)
def test_iou_ignores_corner_order(r, perm):
    shuffled = GraspRectangle(r.points[list(perm)])
    other = GraspRectangle.from_params(*r.center, r.angle + 20, r.width, r.height)
    assert iou(shuffled, other) == pytest.approx(iou(r, other), abs=1e-9)


@given(rects())
@settings(max_examples=100, deadline=None)
def test_a_half_turn_is_the_same_grasp(r):
    x, y, t, w, h = r.as_params()
    turned = GraspRectangle.from_params(x, y, t + 180, w, h)
    assert iou(r, turned) == pytest.approx(1.0)
    assert angle_difference(r.angle, turned.angle) == pytest.approx(0.0, abs=1e-6)
    assert cornell_match(turned, [r])


@given(rects(), st.floats(0, 360))
@settings(max_examples=100, deadline=None)
def test_far_apart_rectangles_do_not_overlap(r, direction):
    d = 2 * (r.width + r.height) + 1
    far = r.translated(d * math.cos(math.radians(direction)), d * math.sin(math.radians(direction)))
    assert iou(r, far) == 0.0
    assert not cornell_match(far, [r])


@given(angle)
def test_angles_normalise_to_half_open_interval(a):
    n = normalize_angle(a)
    assert -90 <= n < 90
    assert angle_difference(a, n) == pytest.approx(0.0, abs=1e-6)


def test_params_round_trip_and_conventions():
    r = GraspRectangle.from_params(100, 50, 30, 40, 10)
    x, y, t, w, h = r.as_params()
    assert (x, y, w, h) == pytest.approx((100, 50, 40, 10))
    assert t == pytest.approx(30)
    assert r.points[1][1] < r.points[0][1]  # counter-clockwise on screen: edge goes up (y down)
    assert r.area == pytest.approx(400)


def test_cornell_metric_thresholds():
    gt = GraspRectangle.from_params(100, 100, 0, 60, 20)
    assert cornell_match(GraspRectangle.from_params(100, 100, 29, 60, 20), [gt])
    assert not cornell_match(GraspRectangle.from_params(100, 100, 31, 60, 20), [gt])  # angle off by > 30
    assert not cornell_match(GraspRectangle.from_params(150, 100, 0, 60, 20), [gt])  # IoU < 25 %
    assert cornell_match(GraspRectangle.from_params(150, 100, 0, 60, 20), [gt, GraspRectangle.from_params(150, 100, 5, 50, 20)])
    assert not cornell_match(gt, [])


def test_bad_rectangles_are_rejected():
    with pytest.raises(RectangleError, match="non-finite"):
        GraspRectangle.from_corners([[0, 0], [1, 0], [1, np.nan], [0, 1]])
    with pytest.raises(RectangleError, match="4 corners"):
        GraspRectangle.from_corners([[0, 0], [1, 0], [1, 1]])
    with pytest.raises(RectangleError, match="no area"):
        GraspRectangle.from_corners([[0, 0], [1, 0], [2, 0], [3, 0]])
    with pytest.raises(RectangleError):
        GraspRectangle.from_params(0, 0, float("nan"), 10, 10)


def test_rectangle_files(tmp_path):
    good = np.array([GraspRectangle.from_params(50, 60, 10, 30, 10).points,
                     GraspRectangle.from_params(80, 60, -40, 20, 8).points])
    p = tmp_path / "pcd0001cpos.txt"
    write_cornell_rectangles(p, good)
    back, skipped = read_cornell_rectangles(p)
    assert np.allclose(back, good, atol=1e-3) and skipped == []
    p.write_text(p.read_text() + "NaN NaN\n1 2\n3 4\n5 6\n")
    with pytest.warns(UserWarning, match=r"pcd0001cpos.txt:9: skipping rectangle 3 \(NaN corner\)"):
        back, skipped = read_cornell_rectangles(p)
    assert len(back) == 2 and skipped == [(9, "NaN corner")]
    p.write_text("1 2\n3 4\n5 6\n")
    with pytest.raises(RectangleFileError, match="not a multiple of 4"):
        read_cornell_rectangles(p)
    p.write_text("1 2\n3 x\n5 6\n7 8\n")
    with pytest.raises(RectangleFileError, match=r"pcd0001cpos.txt:2"):
        read_cornell_rectangles(p)
    p.write_text("1 2 3\n")
    with pytest.raises(RectangleFileError, match="expected 'x y'"):
        read_cornell_rectangles(p)


@st.composite
def depth_rows(draw):
    """A small 2-D float array with NaN holes (whole rows of NaN too), float32 or float64."""
    rows, cols = draw(st.integers(1, 6)), draw(st.integers(1, 9))
    dtype = draw(st.sampled_from([np.float32, np.float64]))
    vals = draw(st.lists(st.one_of(st.floats(0.25, 3.0, width=32), st.just(float("nan"))),
                         min_size=rows * cols, max_size=rows * cols))
    return np.array(vals, dtype).reshape(rows, cols)


@given(depth_rows())
@settings(max_examples=200, deadline=None)
def test_row_nanmedian_is_numpys_nanmedian_bit_for_bit(d):
    import warnings

    from visgrasp_lite.grasp.crop import row_nanmedian

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numpy warns on an all-NaN row
        want = np.nanmedian(d, axis=1, keepdims=True)
    got = row_nanmedian(d)
    assert got.dtype == want.dtype and got.shape == want.shape
    assert np.array_equal(got, want, equal_nan=True)


def test_a_half_turn_whose_edges_nearly_coincide_is_still_the_same_grasp():
    """Hypothesis found it: in floating point GEOS overlapped these two in a few points (IoU 0);
    the corners of the turned copy differ from the original's by a few ulp."""
    r = GraspRectangle.from_params(74.0, 130.0, 149.96875, 140.75, 78.875)
    turned = GraspRectangle.from_params(*r.center, r.angle + 180, r.width, r.height)
    assert np.abs(r.polygon.intersection(turned.polygon).area) < 1  # the floating-point overlay's failure
    assert iou(r, turned) == pytest.approx(1.0)
    assert cornell_match(turned, [r])
