"""The embedded default data: a synthetic turntable library, webcam variants and
Cornell-like grasp scenes, generated deterministically and cached on disk.

One object library is drawn per seed (object ``i`` of family ``f`` always comes from the same
random stream), and every generator takes the first objects of each family from it, so the
turntable images, the webcam frames and the grasp scenes show the same physical objects.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from dataclasses import asdict
from pathlib import Path
from typing import Any, Callable

import cv2
import numpy as np
from tqdm.auto import tqdm

from ..config import SceneConfig, TurntableConfig, WebcamConfig
from ..hashing import fingerprint
from ..parallel import pool_map
from ..paths import cache_dir, save_npz_atomic
from . import shapes
from .base import GraspDataset
from .labels import GRIPS4, grip_from_dimensions
from .render import Camera, Light, Material, Plane, Primitive, matmul, norm, render, rotation

GENERATOR_VERSION = "2"
FAMILY_NAMES = tuple(shapes.FAMILIES)
_STREAM = {"object": 0, "turntable": 1, "scene": 2, "webcam": 3}


def object_id(family_index: int, i: int) -> int:
    """Object ids: family index times 1000 plus the object's index within the family."""
    return family_index * 1000 + i


def draw_library(objects_per_family: int, seed: int) -> list[tuple[int, shapes.ObjectSpec]]:
    """The first ``objects_per_family`` objects of every family, with their ids."""
    out = []
    for f, fam in enumerate(FAMILY_NAMES):
        for i in range(objects_per_family):
            rng = np.random.default_rng([seed, _STREAM["object"], f, i])
            out.append((object_id(f, i), shapes.make_object(fam, rng)))
    return out


def grip_of(obj: shapes.ObjectSpec) -> str:
    """The four-class grip of an object from its body dimensions."""
    return grip_from_dimensions(*obj.dims)


# ----------------------------------------------------------------------------- turntable

def turntable_camera(cfg: TurntableConfig, distance_scale: float = 1.0, width: int | None = None,
                     height: int | None = None) -> Camera:
    """ALOI-like fixed camera: ``camera_distance_cm`` from the axis, ``camera_height_cm`` up."""
    d = cfg.camera_distance_cm * distance_scale
    return Camera(eye=np.array([0.0, -d, cfg.camera_height_cm]), target=np.array([0.0, 0.0, 8.0]),
                  fov_deg=cfg.fov_deg, width=width or cfg.image_size, height=height or cfg.image_size)


_STUDIO_LIGHTS = [Light(np.array([-0.5, -1.0, 0.9]), 0.85), Light(np.array([0.8, -0.6, 0.3]), 0.3)]


def render_turntable_view(obj: shapes.ObjectSpec, angle_deg: float, camera: Camera,
                          lights: list[Light] = _STUDIO_LIGHTS, extra: list[Primitive] = (),
                          ambient: float = 0.12) -> dict[str, np.ndarray]:
    """Render ``obj`` turned by ``angle_deg`` on the turntable (lights and camera fixed)."""
    prims, _ = obj.placed(rotation("z", angle_deg), np.zeros(3))
    out = render(prims + list(extra), camera, lights, ambient=ambient, object_mask_ids=set(range(len(prims))))
    return out


def _to_uint8(rgb: np.ndarray) -> np.ndarray:
    return np.clip(np.round(rgb * 255), 0, 255).astype(np.uint8)


def _render_object_views(job: tuple[int, int, int, TurntableConfig]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Worker: all turntable views of library object ``i`` of family ``f`` (redrawn from its seed)."""
    seed, f, i, cfg = job
    obj = shapes.make_object(FAMILY_NAMES[f], np.random.default_rng([seed, _STREAM["object"], f, i]))
    cam = turntable_camera(cfg)
    angles = np.arange(cfg.n_views) * 360.0 / cfg.n_views
    outs = [render_turntable_view(obj, a, cam) for a in angles]
    return (np.stack([_to_uint8(o["rgb"]) for o in outs]),
            np.stack([(o["depth"] / 100.0).astype(np.float32) for o in outs]),
            np.stack([o["mask"] for o in outs]))


def default_jobs() -> int:
    """Worker processes for rendering: ``$VISGRASP_WORKERS`` or the number of cores."""
    from ..parallel import workers

    return workers()


def generate_turntable(cfg: TurntableConfig, seed: int, progress: bool = True,
                       n_jobs: int | None = None) -> GraspDataset:
    """Render every library object at ``cfg.n_views`` turntable angles on black.

    Objects are rendered in ``n_jobs`` processes (default :func:`default_jobs`); each object is
    redrawn from its own seed, so the result does not depend on the number of processes."""
    library = draw_library(cfg.objects_per_family, seed)
    angles = np.arange(cfg.n_views) * 360.0 / cfg.n_views
    jobs = [(seed, oid // 1000, oid % 1000, cfg) for oid, _ in library]
    n_jobs = default_jobs() if n_jobs is None else n_jobs
    n_jobs = n_jobs if len(jobs) * cfg.n_views >= 400 else 1  # small sets: not worth starting workers
    parts = pool_map(_render_object_views, jobs, n_jobs, progress, "turntable objects", chunksize=2)
    images = np.concatenate([p[0] for p in parts])
    depth = np.concatenate([p[1] for p in parts])
    masks = np.concatenate([p[2] for p in parts])
    labels, oids, views, ids, fams = [], [], [], [], []
    for oid, obj in library:
        g = GRIPS4.index(grip_of(obj))
        for a in angles:
            labels.append(g); oids.append(oid); views.append(a); fams.append(obj.family)
            ids.append(f"syn{oid:05d}_r{int(round(a)):03d}")
    return GraspDataset(
        name="synthetic-turntable", images=images, labels=np.array(labels, int), classes=GRIPS4,
        object_ids=np.array(oids, int), view_angles=np.array(views, float), image_ids=np.array(ids),
        families=np.array(fams, dtype=object), depth=depth, masks=masks,
        meta={"objects": _object_table(library), "generator_version": GENERATOR_VERSION,
              "camera": {"distance_cm": cfg.camera_distance_cm, "height_cm": cfg.camera_height_cm,
                         "fov_deg": cfg.fov_deg}})


def _object_table(library) -> list[dict[str, Any]]:
    return [{"object_id": oid, "family": o.family, "width_cm": round(o.dims[0], 3),
             "depth_cm": round(o.dims[1], 3), "height_cm": round(o.dims[2], 3), "grip": grip_of(o)}
            for oid, o in library]


# ----------------------------------------------------------------------------- webcam

DEPTH_SENSOR = {"relative_noise": 0.01, "dropout": 0.03, "bias": 0.03}
"""The webcam's depth channel, like a consumer RGB-D camera's: each pixel off by Gaussian noise of
1 % of its depth, 3 % of pixels with no reading (0), and the whole frame's depths off by one
calibration factor drawn uniformly within +-3 %."""

WEBCAM_DISTANCE = (0.7, 1.3)
"""The webcam's distance to the object in a frame, as a factor of the turntable camera's, drawn
uniformly in this range."""


def _depth_reading(depth_cm: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """A rendered z-depth (cm) as the webcam's depth channel reads it (metres, 0 = no reading,
    :data:`DEPTH_SENSOR`), and the frame's calibration error."""
    s = DEPTH_SENSOR
    bias = float(rng.uniform(-s["bias"], s["bias"]))
    z = depth_cm / 100.0 * (1 + bias) * (1 + rng.normal(0.0, s["relative_noise"], depth_cm.shape))
    z[(depth_cm <= 0) | (rng.uniform(size=depth_cm.shape) < s["dropout"])] = 0.0
    return z.astype(np.float32), bias


def generate_webcam(cfg: WebcamConfig, turntable: TurntableConfig, seed: int,
                    progress: bool = True) -> GraspDataset:
    """The library objects as a webcam on the hand would see them: a table and a wall behind,
    sometimes clutter, other light, the distance off by up to 30 % (:data:`WEBCAM_DISTANCE`), blur
    and sensor noise; with a depth channel (metres) as an RGB-D camera would read it
    (:data:`DEPTH_SENSOR`; the thesis's webcam had none: its 5.4.2 and 6.2 name depth for the
    hand's distance as future work)."""
    library = draw_library(cfg.objects_per_family, seed)
    clutter_pool = draw_library(max(cfg.objects_per_family, 1), seed + 7919)
    n = len(library) * cfg.views_per_object
    images = np.zeros((n, cfg.height, cfg.width, 3), np.uint8)
    depth = np.zeros((n, cfg.height, cfg.width), np.float32)
    masks = np.zeros((n, cfg.height, cfg.width), bool)
    labels, oids, views, ids, fams, conds = [], [], [], [], [], []
    k = 0
    for oid, obj in tqdm(library, desc="webcam objects", disable=not progress, leave=False):
        for v in range(cfg.views_per_object):
            rng = np.random.default_rng([seed, _STREAM["webcam"], oid, v])
            angle = float(rng.uniform(0, 360))
            scale = float(rng.uniform(*WEBCAM_DISTANCE))
            cam = turntable_camera(turntable, scale, cfg.width, cfg.height)
            cam.fov_deg = turntable.fov_deg * 1.4
            tcol = rng.uniform(0.3, 0.8, 3)
            table = Plane(material=Material(color=tuple(tcol), pattern="grain", color2=tuple(tcol * rng.uniform(0.75, 0.9)),
                                            scale=rng.uniform(3, 9), specular=0.05), extent=400.0)
            wall = Plane(material=Material(color=tuple(rng.uniform(0.4, 0.95, 3)), specular=0.0),
                         rot=rotation("x", 90), pos=np.array([0.0, rng.uniform(40, 90), 0.0]), extent=400.0)
            extra: list[Primitive] = [table, wall]
            n_clutter = int(rng.integers(1, 3)) if rng.uniform() < 0.35 else 0
            for c in range(n_clutter):
                _, other = clutter_pool[int(rng.integers(len(clutter_pool)))]
                side = rng.choice([-1, 1])
                pos = np.array([side * rng.uniform(14, 22), rng.uniform(10, 35), 0.0])
                extra += other.placed(rotation("z", rng.uniform(0, 360)), pos)[0]
            light_dir = np.array([rng.uniform(-1, 1), rng.uniform(-1.2, -0.3), rng.uniform(0.4, 1.2)])
            tint = tuple(np.clip(1 + rng.normal(0, 0.08, 3), 0.8, 1.2))
            lights = [Light(light_dir, float(rng.uniform(0.6, 1.3)), tint), Light(np.array([0.6, -0.8, 0.2]), 0.25)]
            out = render_turntable_view(obj, angle, cam, lights, extra, ambient=float(rng.uniform(0.15, 0.35)))
            img = out["rgb"]
            sigma = float(rng.uniform(0.0, 1.5))
            if sigma > 0.3:
                img = cv2.GaussianBlur(img, (0, 0), sigma)
            noise = float(rng.uniform(0.005, 0.03))
            img = img + rng.normal(0.0, noise, img.shape)
            images[k] = _to_uint8(img)
            depth[k], depth_bias = _depth_reading(out["depth"], np.random.default_rng([seed, _STREAM["webcam"], oid, v, 1]))
            masks[k] = out["mask"]
            labels.append(GRIPS4.index(grip_of(obj))); oids.append(oid); views.append(angle)
            fams.append(obj.family); ids.append(f"cam{oid:05d}_{v:02d}")
            conds.append({"distance_scale": round(scale, 3), "blur_sigma": round(sigma, 3),
                          "noise": round(noise, 4), "clutter": n_clutter, "depth_bias": round(depth_bias, 4)})
            k += 1
    return GraspDataset(
        name="synthetic-webcam", images=images, labels=np.array(labels, int), classes=GRIPS4,
        object_ids=np.array(oids, int), view_angles=np.array(views, float), image_ids=np.array(ids),
        families=np.array(fams, dtype=object), depth=depth, masks=masks,
        meta={"objects": _object_table(library), "conditions": conds, "generator_version": GENERATOR_VERSION,
              "depth_sensor": DEPTH_SENSOR})


# ----------------------------------------------------------------------------- grasp scenes

def scene_camera(cfg: SceneConfig) -> Camera:
    """Kinect-like camera about 70 cm from the table, tilted like Cornell's."""
    return Camera(eye=np.array([0.0, -28.0, 62.0]), target=np.array([0.0, 0.0, 0.0]),
                  fov_deg=43.0, width=cfg.width, height=cfg.height)


def _rect_corners(center: np.ndarray, u: np.ndarray, opening_px: float, plate_px: float) -> np.ndarray:
    """Cornell-style corners: edge 0->1 spans the opening along ``u``, edge 1->2 the plate."""
    v = np.array([-u[1], u[0]])
    hw, hh = u * opening_px / 2, v * plate_px / 2
    return np.array([center - hw - hh, center + hw - hh, center + hw + hh, center - hw + hh])


def project_grasps(grasps: list[shapes.GraspCandidate], camera: Camera, clearance_cm: float = 1.0
                   ) -> list[np.ndarray]:
    """Image rectangles (4, 2) of 3-D grasp candidates; foreshortened ones are left out."""
    rects = []
    for g in grasps:
        half = g.axis * (g.opening + clearance_cm) / 2
        uv, z = camera.project(np.stack([g.center, g.center - half, g.center + half]))
        span = uv[2] - uv[1]
        px_per_cm = camera.focal_px / z[0]
        expected = (g.opening + clearance_cm) * px_per_cm
        length = norm(span)
        if length < 0.5 * expected or length < 2:
            continue  # the jaw axis points at the camera: not a top-down grasp in this view
        rects.append(_rect_corners(uv[0], span / length, length, max(g.plate * px_per_cm, 2.0)))
    return rects


def _inside(rect: np.ndarray, w: int, h: int) -> bool:
    return bool((rect[:, 0] >= 0).all() and (rect[:, 0] <= w - 1).all() and
                (rect[:, 1] >= 0).all() and (rect[:, 1] <= h - 1).all())


def _negatives(pos: list[np.ndarray], mask: np.ndarray, rng: np.random.Generator) -> list[np.ndarray]:
    """Bad grasps: a positive turned by 90 degrees with the jaws too close to span the object,
    and a positive moved off the object."""
    h, w = mask.shape
    out = []
    for r in pos[:2]:
        c = r.mean(0)
        u = (r[1] - r[0]) / (norm(r[1] - r[0]) + 1e-9)
        opening = norm(r[1] - r[0])
        plate = norm(r[2] - r[1])
        out.append(_rect_corners(c, np.array([-u[1], u[0]]), opening * 0.5, plate))
        for _ in range(10):
            shift = rng.uniform(-1, 1, 2)
            shift = shift / (norm(shift) + 1e-9) * rng.uniform(1.2, 2.0) * opening
            cand = r + shift
            cx, cy = np.round(cand.mean(0)).astype(int)
            if 0 <= cx < w and 0 <= cy < h and not mask[cy, cx] and _inside(cand, w, h):
                out.append(cand)
                break
    return [r for r in out if _inside(r, w, h)]


def _render_scene_object(job: tuple[int, int, int, SceneConfig]) -> list[dict[str, Any]]:
    """Worker: the ``views_per_object`` grasp scenes of library object ``i`` of family ``f``
    (the object redrawn from its seed, each view from its own seed)."""
    seed, f, i, cfg = job
    oid = object_id(f, i)
    obj = shapes.make_object(FAMILY_NAMES[f], np.random.default_rng([seed, _STREAM["object"], f, i]))
    cam = scene_camera(cfg)
    kernel = np.ones((5, 5), np.uint8)
    views = []
    for v in range(cfg.views_per_object):
        rng = np.random.default_rng([seed, _STREAM["scene"], oid, v])
        for attempt in range(8):
            yaw = float(rng.uniform(0, 360))
            lie = obj.lying_pose is not None and rng.uniform() < 0.5
            if lie:
                base = obj.lying_pose
                offset = np.array([-obj.dims[2] / 2, 0.0, obj.dims[0] / 2])
            else:
                base, offset = np.eye(3), np.zeros(3)
            rz = rotation("z", yaw)
            spread = 4.0 * (1 - attempt / 8)
            pos = np.array([rng.uniform(-spread, spread), rng.uniform(-spread, spread), 0.0])
            prims, grasps = obj.placed(matmul(rz, base), matmul(rz, offset) + pos)
            tcol = rng.uniform(0.75, 0.95, 3)
            table = Plane(material=Material(color=tuple(tcol), pattern="grain", color2=tuple(tcol * rng.uniform(0.85, 0.95)),
                                            scale=float(rng.uniform(2, 6)), specular=0.05), extent=300.0)
            lights = [Light(np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.8, 0.2), 1.0]),
                            float(rng.uniform(0.7, 1.0))), Light(np.array([0.5, -0.5, 0.6]), 0.25)]
            out = render(prims + [table], cam, lights, ambient=0.2, object_mask_ids=set(range(len(prims))))
            mask = out["mask"]
            near = cv2.dilate(mask.astype(np.uint8), kernel) > 0
            pos_rects = [r for r in project_grasps(grasps, cam)
                         if _inside(r, cfg.width, cfg.height)
                         and near[int(round(r.mean(0)[1])), int(round(r.mean(0)[0]))]]
            if pos_rects and mask.any():
                break
        else:
            raise RuntimeError(f"could not place object {oid} ({obj.family}) with a visible grasp")
        views.append({"rgb": _to_uint8(out["rgb"]), "depth": (out["depth"] / 100.0).astype(np.float32), "mask": mask,
                      "rects": np.array(pos_rects, np.float32),
                      "negs": np.array(_negatives(pos_rects, mask, rng), np.float32).reshape(-1, 4, 2),
                      "label": GRIPS4.index(grip_of(obj)), "oid": oid, "yaw": yaw, "family": obj.family,
                      "id": f"scene{oid:05d}_{v}"})
    return views


def generate_scenes(cfg: SceneConfig, seed: int, progress: bool = True, n_jobs: int | None = None) -> GraspDataset:
    """Cornell-like scenes: one library object on a textured table, seen from above at an
    angle, with RGB, depth (metres), a mask and grasp rectangles computed from the geometry.

    Objects are rendered in ``n_jobs`` processes (default :func:`default_jobs`); every scene is
    drawn from its own seed, so the result does not depend on the number of processes."""
    library = draw_library(cfg.objects_per_family, seed)
    jobs = [(seed, oid // 1000, oid % 1000, cfg) for oid, _ in library]
    n_jobs = default_jobs() if n_jobs is None else n_jobs
    n_jobs = n_jobs if len(jobs) * cfg.views_per_object >= 200 else 1  # small sets: not worth starting workers
    parts = pool_map(_render_scene_object, jobs, n_jobs, progress, "grasp scenes (objects)", chunksize=4)
    views = [v for p in parts for v in p]
    return GraspDataset(
        name="synthetic-scenes", images=np.stack([v["rgb"] for v in views]),
        labels=np.array([v["label"] for v in views], int), classes=GRIPS4,
        object_ids=np.array([v["oid"] for v in views], int), view_angles=np.array([v["yaw"] for v in views], float),
        image_ids=np.array([v["id"] for v in views]), families=np.array([v["family"] for v in views], dtype=object),
        depth=np.stack([v["depth"] for v in views]), masks=np.stack([v["mask"] for v in views]),
        rectangles=[v["rects"] for v in views], negatives=[v["negs"] for v in views],
        meta={"objects": _object_table(library), "generator_version": GENERATOR_VERSION})


# ----------------------------------------------------------------------------- cache

def _pack(ds: GraspDataset) -> dict[str, np.ndarray]:
    arrays: dict[str, np.ndarray] = {
        "images": ds.images, "labels": ds.labels, "object_ids": ds.object_ids,
        "view_angles": ds.view_angles, "image_ids": ds.image_ids.astype(str),
        "header": np.array(json.dumps({"name": ds.name, "classes": list(ds.classes), "meta": ds.meta})),
    }
    if ds.families is not None:
        arrays["families"] = ds.families.astype(str)
    for key in ("depth", "masks"):
        if getattr(ds, key) is not None:
            arrays[key] = getattr(ds, key)
    for key in ("rectangles", "negatives"):
        rs = getattr(ds, key)
        if rs is not None:
            arrays[key] = np.concatenate([r.reshape(-1, 4, 2) for r in rs]).astype(np.float32)
            arrays[key + "_count"] = np.array([len(r) for r in rs], int)
    return arrays


def _unpack(z) -> GraspDataset:
    header = json.loads(str(z["header"]))
    ragged = {}
    for key in ("rectangles", "negatives"):
        if key in z:
            ragged[key] = np.split(z[key], np.cumsum(z[key + "_count"])[:-1])
    return GraspDataset(
        name=header["name"], images=z["images"], labels=z["labels"], classes=tuple(header["classes"]),
        object_ids=z["object_ids"], view_angles=z["view_angles"], image_ids=z["image_ids"].astype(object),
        families=z["families"].astype(object) if "families" in z else None,
        depth=z["depth"] if "depth" in z else None, masks=z["masks"] if "masks" in z else None,
        rectangles=ragged.get("rectangles"), negatives=ragged.get("negatives"), meta=header["meta"])


def generator_source() -> list[bytes]:
    """The source of the modules that make the synthetic data (this one, the shapes, the
    renderer, the labelling rule, the dataset type): part of the cache key, so that a cache
    made by other code is never read back as this code's data."""
    from . import base, labels, render

    return [Path(m.__file__).read_bytes() for m in (sys.modules[__name__], shapes, render, labels, base)]


def cache_key(kind: str, params: dict[str, Any], seed: int) -> str:
    """The cache key: a hash of the generator kind, its config, the seed, the generator version
    and its source (:func:`generator_source`)."""
    return fingerprint(kind, params, int(seed), GENERATOR_VERSION, *generator_source())


def cached(kind: str, params: dict[str, Any], seed: int, build: Callable[[], GraspDataset],
           directory: str | os.PathLike | None = None) -> GraspDataset:
    """Load dataset ``kind`` from the cache, or build it and write it atomically.

    The file name holds :func:`cache_key`, so a change of config, seed, generator version or
    generator code builds anew.  The file is written under a temporary name and renamed, so an interrupted run
    never leaves a cache file that loads; a cache file that fails to load is rebuilt."""
    root = Path(directory) if directory else cache_dir()
    path = root / f"{kind}-{cache_key(kind, params, seed)}.npz"
    if path.exists():
        try:
            with np.load(path, allow_pickle=False) as z:
                ds = _unpack(z)
            ds.meta["cache"] = str(path)
            return ds
        except Exception as e:  # a damaged cache file must not stop the book
            warnings.warn(f"cache file {path} could not be read ({e}); regenerating it")
    ds = build()
    save_npz_atomic(path, _pack(ds))
    ds.meta["cache"] = str(path)
    return ds


def turntable(cfg: TurntableConfig, seed: int, cache: bool = True, progress: bool = True) -> GraspDataset:
    """The synthetic turntable library of a config (cached)."""
    build = lambda: generate_turntable(cfg, seed, progress)  # noqa: E731
    return cached("turntable", asdict(cfg), seed, build) if cache else build()


def webcam(cfg: WebcamConfig, turntable_cfg: TurntableConfig, seed: int, cache: bool = True,
           progress: bool = True) -> GraspDataset:
    """The webcam variants of a config (cached)."""
    build = lambda: generate_webcam(cfg, turntable_cfg, seed, progress)  # noqa: E731
    params = {"webcam": asdict(cfg), "turntable": asdict(turntable_cfg), "depth_sensor": DEPTH_SENSOR}
    return cached("webcam", params, seed, build) if cache else build()


def scenes(cfg: SceneConfig, seed: int, cache: bool = True, progress: bool = True) -> GraspDataset:
    """The Cornell-like grasp scenes of a config (cached)."""
    build = lambda: generate_scenes(cfg, seed, progress)  # noqa: E731
    return cached("scenes", asdict(cfg), seed, build) if cache else build()
