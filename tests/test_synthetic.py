import dataclasses
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from visgrasp_lite.config import SceneConfig, TurntableConfig
from visgrasp_lite.data import labels, shapes, synthetic
from visgrasp_lite.grasp.geometry import GraspRectangle


def test_turntable_is_byte_identical_for_the_same_seed(tiny_turntable):
    again = synthetic.generate_turntable(TurntableConfig(objects_per_family=2, n_views=6, image_size=48), 3,
                                         progress=False, n_jobs=1)
    assert tiny_turntable.images.tobytes() == again.images.tobytes()
    assert tiny_turntable.depth.tobytes() == again.depth.tobytes()
    assert (tiny_turntable.labels == again.labels).all()
    other = synthetic.generate_turntable(TurntableConfig(objects_per_family=2, n_views=6, image_size=48), 4,
                                         progress=False, n_jobs=1)
    assert tiny_turntable.images.tobytes() != other.images.tobytes()


def test_parallel_rendering_gives_the_same_bytes():
    cfg = TurntableConfig(objects_per_family=2, n_views=14, image_size=32)  # 420 images: uses processes
    one = synthetic.generate_turntable(cfg, 0, progress=False, n_jobs=1)
    two = synthetic.generate_turntable(cfg, 0, progress=False, n_jobs=2)
    assert one.images.tobytes() == two.images.tobytes()


def test_scenes_are_byte_identical(tiny_scenes):
    again = synthetic.generate_scenes(SceneConfig(objects_per_family=1, views_per_object=2, width=160, height=120),
                                      5, progress=False)
    assert tiny_scenes.images.tobytes() == again.images.tobytes()
    assert all((a == b).all() for a, b in zip(tiny_scenes.rectangles, again.rectangles))


def test_cache_hit_and_invalidation(tmp_path, monkeypatch):
    monkeypatch.setenv("VISGRASP_CACHE", str(tmp_path))
    cfg = TurntableConfig(objects_per_family=1, n_views=2, image_size=24)
    a = synthetic.turntable(cfg, 0, progress=False)
    files = sorted(tmp_path.glob("turntable-*.npz"))
    assert len(files) == 1
    b = synthetic.turntable(cfg, 0, progress=False)
    assert b.images.tobytes() == a.images.tobytes() and b.meta["cache"] == str(files[0])
    synthetic.turntable(dataclasses.replace(cfg, image_size=28), 0, progress=False)  # config change
    assert len(list(tmp_path.glob("turntable-*.npz"))) == 2
    monkeypatch.setattr(synthetic, "GENERATOR_VERSION", "test-bump")  # generator change
    synthetic.turntable(cfg, 0, progress=False)
    assert len(list(tmp_path.glob("turntable-*.npz"))) == 3
    source = synthetic.generator_source()
    edited = [source[0], source[1], source[2], source[3] + b"\n# the labelling rule edited\n", source[4]]
    monkeypatch.setattr(synthetic, "generator_source", lambda: edited)  # code change, same version
    synthetic.turntable(cfg, 0, progress=False)
    assert len(list(tmp_path.glob("turntable-*.npz"))) == 4  # built anew, not read from the old cache
    assert not list(tmp_path.glob("*.tmp"))


def test_damaged_cache_is_rebuilt(tmp_path, monkeypatch):
    monkeypatch.setenv("VISGRASP_CACHE", str(tmp_path))
    cfg = TurntableConfig(objects_per_family=1, n_views=2, image_size=24)
    a = synthetic.turntable(cfg, 0, progress=False)
    path = next(tmp_path.glob("turntable-*.npz"))
    path.write_bytes(path.read_bytes()[:100])  # an interrupted copy
    with pytest.warns(UserWarning, match="could not be read"):
        b = synthetic.turntable(cfg, 0, progress=False)
    assert b.images.tobytes() == a.images.tobytes()


def test_interrupted_write_leaves_no_loadable_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("VISGRASP_CACHE", str(tmp_path))

    def broken_savez(fh, **arrays):
        fh.write(b"partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", broken_savez)
    with pytest.raises(KeyboardInterrupt):
        synthetic.turntable(TurntableConfig(objects_per_family=1, n_views=2, image_size=24), 0, progress=False)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("dims, grip", [
    ((2.4, 2.4, 0.2), "pinch"),  # coin
    ((14.0, 0.9, 0.9), "pinch"),  # pen
    ((2.5, 2.5, 2.5), "pinch"),  # tiny die
    ((6.5, 6.5, 6.5), "tripod"),  # tennis ball
    ((5.0, 5.0, 6.0), "tripod"),  # small can: compact beats upright
    ((6.6, 6.6, 12.0), "palmar_wrist_neutral"),  # soft-drink can
    ((8.0, 8.0, 25.0), "palmar_wrist_neutral"),  # bottle
    ((12.0, 12.0, 20.0), "palmar_wrist_pronated"),  # too wide to wrap from the side
    ((9.0, 9.0, 9.0), "palmar_wrist_pronated"),  # large ball
    ((20.0, 14.0, 5.0), "palmar_wrist_pronated"),  # lying box
])
def test_grip_rule(dims, grip):
    assert labels.grip_from_dimensions(*dims) == grip


def test_grip_rule_rejects_bad_dimensions():
    with pytest.raises(ValueError):
        labels.grip_from_dimensions(1.0, float("nan"), 2.0)
    with pytest.raises(ValueError):
        labels.grip_from_dimensions(1.0, -1.0, 2.0)


def test_label_schemes():
    assert labels.grip4_to_grip3("palmar_wrist_neutral") == "power"
    assert labels.degol_to_grip3("3 jaw chuck") == "tripod"
    assert labels.degol_to_grip3("tool") == "power"
    assert labels.degol_to_grip3("key") is None
    assert labels.degol_from_dimensions(8.5, 5.4, 0.1) == "key"  # a card
    assert labels.degol_from_dimensions(15.0, 1.4, 1.4) == "tool"  # a handle
    assert labels.degol_from_dimensions(8.0, 1.5, 1.5) == "tool"  # the shortest handle: 8 cm, four times its width
    assert labels.degol_from_dimensions(5.0, 1.2, 1.2) == "three_jaw_chuck"  # as slender but short: no tool
    with pytest.raises(ValueError):
        labels.degol_to_grip3("spherical")


def test_degol_labels_are_read_as_people_write_them():
    """Case, spaces, hyphens and underscores do not matter, and the grips' other names
    (tripod, lateral) map to DeGol's; an unknown one names the accepted ones."""
    for written, name in ((" Power ", "power"), ("3-jaw chuck", "three_jaw_chuck"), ("Three_Jaw_Chuck", "three_jaw_chuck"),
                          ("tripod", "three_jaw_chuck"), ("lateral", "key"), ("KEY\n", "key"), ("tool", "tool")):
        assert labels.normalize_degol(written) == name, written
    assert [labels.degol_to_grip3(g) for g in ("Pinch", "tool", "tripod", "lateral")] == ["pinch", "power", "tripod", None]
    with pytest.raises(ValueError, match="unknown DeGol grasp type 'spherical'; expected one of 3 jaw chuck, key"):
        labels.normalize_degol("spherical")


@pytest.mark.parametrize("dims, grip", [
    ((1.19, 5, 5), "pinch"), ((1.2, 5, 5), "tripod"),  # thin: under 1.2 cm
    ((2.99, 2, 2), "pinch"), ((3.0, 2, 2), "tripod"),  # tiny: every side under 3 cm
    ((8.0, 8.0, 8.0), "tripod"), ((8.1, 8.1, 8.1), "palmar_wrist_pronated"),  # compact: at most 8 cm
    ((10.0, 10.0, 12.0), "palmar_wrist_neutral"), ((10.1, 10.1, 12.0), "palmar_wrist_pronated"),  # at most 10 cm across
])
def test_the_grip_rule_at_its_thresholds(dims, grip):
    assert labels.grip_from_dimensions(*dims) == grip


ROUND = ("ball", "fruit", "can", "bottle", "cup", "coin", "figurine")  # grasped across a round body
LONG = ("pen", "upright_box", "lying_box", "card", "toy_car")  # across the narrow side, along the long one


def _heading(axis: np.ndarray) -> float:
    return float(np.degrees(np.arctan2(axis[1], axis[0])) % 180.0)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), family=st.sampled_from(ROUND), direction=st.floats(0.0, 180.0))
def test_a_round_body_is_labelled_within_15_degrees_of_any_grasp_across_it(seed, family, direction):
    obj = shapes.make_object(family, np.random.default_rng(seed))
    across = [g for g in obj.grasps if np.hypot(*g.center[:2]) < 1e-9]  # through the body's axis
    gaps = [abs((_heading(g.axis) - direction + 90.0) % 180.0 - 90.0) for g in across]
    assert across and min(gaps) <= shapes.ANGLE_STEP_DEG / 2 + 1e-9


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), family=st.sampled_from(LONG))
def test_a_long_body_is_labelled_at_most_one_plate_apart_along_it(seed, family):
    obj = shapes.make_object(family, np.random.default_rng(seed))
    axis = np.cross(obj.grasps[0].axis, [0.0, 0.0, 1.0])  # along the body, across the jaws
    t = np.sort([float(g.center @ axis) for g in obj.grasps])
    assert len(t) >= 3 and np.all(np.diff(t) <= obj.grasps[0].plate + 1e-9)
    assert {_heading(g.axis) for g in obj.grasps} == {_heading(obj.grasps[0].axis)}


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_ring_is_labelled_all_round_its_band_at_most_one_plate_apart(seed):
    obj = shapes.make_object("ring", np.random.default_rng(seed))
    angles = np.sort([np.arctan2(g.center[1], g.center[0]) for g in obj.grasps])
    steps = np.diff(np.r_[angles, angles[0] + 2 * np.pi]) * obj.params["R"]  # arc between neighbours, cm
    assert np.all(steps <= obj.grasps[0].plate + 1e-9)
    assert all(abs(g.axis[0] * g.center[1] - g.axis[1] * g.center[0]) < 1e-9 for g in obj.grasps)  # across the band


def test_every_family_renders_and_classes_overlap_in_size(tiny_turntable):
    ds = tiny_turntable
    assert len(set(ds.families)) == len(synthetic.FAMILY_NAMES) >= 10
    assert all(ds.masks[i].any() for i in range(len(ds)))  # every view shows its object
    # classes share sizes: each class's largest-dimension range overlaps another class's
    objs = ds.meta["objects"]
    ranges = {}
    for o in objs:
        m = max(o["width_cm"], o["depth_cm"], o["height_cm"])
        lo, hi = ranges.get(o["grip"], (np.inf, -np.inf))
        ranges[o["grip"]] = (min(lo, m), max(hi, m))
    assert len(ranges) == 4
    overlaps = sum(1 for a in ranges for b in ranges if a < b and
                   ranges[a][0] < ranges[b][1] and ranges[b][0] < ranges[a][1])
    assert overlaps >= 3


def test_depth_is_finite_and_positive_on_the_object(tiny_turntable, tiny_scenes):
    for ds in (tiny_turntable, tiny_scenes):
        assert np.isfinite(ds.depth).all()
        on = ds.depth[ds.masks]
        assert (on > 0).all()
        assert on.max() < 2.0  # metres: the camera is about 1.25 m (turntable) or 0.7 m (scenes) away
    assert (tiny_turntable.depth[~tiny_turntable.masks] == 0).all()  # black background: no reading


def test_rectangles_inside_the_image_and_across_the_object(tiny_scenes):
    import cv2

    ds = tiny_scenes
    h, w = ds.images.shape[1:3]
    for i, rects in enumerate(ds.rectangles):
        assert len(rects) >= 1
        near = cv2.dilate(ds.masks[i].astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
        for r in rects:
            assert (r[:, 0] >= 0).all() and (r[:, 0] <= w - 1).all()
            assert (r[:, 1] >= 0).all() and (r[:, 1] <= h - 1).all()
            cx, cy = np.round(r.mean(0)).astype(int)
            assert near[cy, cx], "grasp centre off the object"
            g = GraspRectangle.from_corners(r)
            # the jaws' line crosses the object: some of its pixels are object pixels
            t = np.linspace(0, 1, 50)[:, None]
            line = np.round(r[0] * (1 - t) + r[1] * t + (r[3] - r[0]) / 2).astype(int)
            assert ds.masks[i][line[:, 1].clip(0, h - 1), line[:, 0].clip(0, w - 1)].any()
            assert g.width > 0 and g.height > 0
        for r in ds.negatives[i]:
            assert (r[:, 0] >= 0).all() and (r[:, 0] <= w - 1).all()


def test_webcam_variants_differ_from_the_turntable():
    from visgrasp_lite.config import WebcamConfig

    cfg = WebcamConfig(objects_per_family=1, views_per_object=1, width=80, height=60)
    cam = synthetic.generate_webcam(cfg, TurntableConfig(1, 4, 32), 0, progress=False)
    assert len(cam) == len(synthetic.FAMILY_NAMES)
    background = cam.images[~cam.masks]
    assert background.mean() > 30  # not a black studio background
    assert {"distance_scale", "blur_sigma", "noise", "clutter"} <= set(cam.meta["conditions"][0])
    near, far = synthetic.WEBCAM_DISTANCE  # the range the real-time chapter prints
    assert all(near <= c["distance_scale"] <= far for c in cam.meta["conditions"])
    # the depth channel: metres, the object nearer than the wall behind it, a few pixels with no reading
    assert cam.depth.shape == cam.masks.shape and cam.depth.dtype == np.float32
    share_none = float((cam.depth == 0).mean())
    assert 0.01 < share_none < 0.06
    from visgrasp_lite.realtime.snapshot import object_distance

    checked = 0
    for i, c in enumerate(cam.meta["conditions"]):
        if cam.masks[i].sum() < 40:  # a coin a few pixels across in this tiny frame
            continue
        checked += 1
        d = object_distance(cam.depth[i], cam.masks[i])
        nominal = TurntableConfig(1, 4, 32).camera_distance_cm / 100 * c["distance_scale"]
        assert d is not None and 0.8 * nominal < d < 1.1 * nominal  # the object's front, not the axis
        assert abs(c["depth_bias"]) <= synthetic.DEPTH_SENSOR["bias"]
    assert checked >= 8


_DIGEST = """
import hashlib
from visgrasp_lite.config import SceneConfig, TurntableConfig, WebcamConfig
from visgrasp_lite.data import synthetic
tt_cfg = TurntableConfig(objects_per_family=1, n_views=4, image_size=48)
sets = [synthetic.generate_turntable(tt_cfg, 2, progress=False, n_jobs=1),
        synthetic.generate_webcam(WebcamConfig(objects_per_family=1, views_per_object=1, width=96, height=72), tt_cfg, 2,
                                  progress=False),
        synthetic.generate_scenes(SceneConfig(objects_per_family=1, views_per_object=1, width=96, height=72), 2,
                                  progress=False, n_jobs=1)]
h = hashlib.sha256()
for ds in sets:
    for a in (ds.images, ds.depth, ds.masks):
        h.update(a.tobytes())
    for r in (ds.rectangles or []) + (ds.negatives or []):
        h.update(r.tobytes())
print(h.hexdigest())
"""


# each forces one library that picks its code by the CPU onto another path: OpenBLAS's kernel,
# NumPy's vectorised loops (AVX2 and FMA off), OpenCV's
_OTHER_PATHS = [{"OPENBLAS_CORETYPE": "Prescott"}, {"OPENBLAS_CORETYPE": "Sandybridge"},
                {"NPY_DISABLE_CPU_FEATURES": "X86_V3"}, {"OPENCV_CPU_DISABLE": "AVX2,FMA3,AVX"}]


@pytest.mark.parametrize("env", _OTHER_PATHS, ids=lambda e: "-".join(f"{k}={v}" for k, v in e.items()))
def test_synthetic_sets_do_not_depend_on_the_cpus_code_paths(env):
    """BLAS, NumPy and OpenCV pick their kernels by the CPU (and BLAS with them the order and
    fusing of a product's sums): the generator sums its products term by term and computes the
    grain's sine itself, so that every machine renders the same bytes.  Forcing another path in a
    second process must not change them (with ``@``, OpenBLAS's Prescott kernel did)."""
    def run(code: str, **extra: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-c", code], env={**os.environ, **extra}, capture_output=True, text=True)

    if run("import numpy, cv2", **env).returncode:
        pytest.skip(f"this CPU's libraries refuse {env}")
    here, there = run(_DIGEST), run(_DIGEST, **env)
    assert here.returncode == 0 and there.returncode == 0, here.stderr + there.stderr
    assert here.stdout.strip().splitlines()[-1] == there.stdout.strip().splitlines()[-1]


def test_the_grain_sine_is_numpys_to_rounding():
    from visgrasp_lite.data.render import sine

    x = np.concatenate([np.random.default_rng(0).uniform(-1e4, 1e4, 20000), np.arange(-8, 9) * np.pi / 2])
    assert np.abs(sine(x) - np.sin(x)).max() < 1e-9
