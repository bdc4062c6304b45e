"""Reliability: model files that cannot run code, every bad input named, readers fuzzed,
nothing lost when a write is interrupted."""

from __future__ import annotations

import json
import re
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings, strategies as st

from .conftest import ROOT

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def test_every_torch_load_in_the_package_is_weights_only():
    calls = [(path.name, line) for path in (ROOT / "src" / "visgrasp_lite").rglob("*.py")
             for line in path.read_text().splitlines() if re.search(r"torch\.load\(", line)]
    assert calls and all("weights_only=True" in line for _, line in calls), calls


def _payload_file(tmp_path: Path, fmt: str) -> tuple[Path, Path]:
    flag = tmp_path / "payload-ran"

    class Payload:
        def __reduce__(self):
            import os
            return (os.system, (f"touch {flag}",))

    bad = tmp_path / "shared-model.pt"
    torch.save({"format": fmt, "state_dict": Payload()}, bad)
    return bad, flag


def test_a_crafted_fcrn_file_is_refused_and_its_payload_does_not_run(tmp_path, capsys):
    from visgrasp_lite.cli import main
    from visgrasp_lite.grasp.detector import MODEL_FORMAT, GraspDetector

    bad, flag = _payload_file(tmp_path, MODEL_FORMAT)
    with pytest.raises(ValueError, match="shared-model.pt"):
        GraspDetector.load(bad)
    img = tmp_path / "x.png"
    cv2.imwrite(str(img), np.zeros((64, 64, 3), np.uint8))
    assert main(["predict-grasp", str(img), "--model", str(bad)]) == 2
    assert "shared-model.pt" in capsys.readouterr().err
    assert not flag.exists()


class _Script(torch.nn.Module):
    def forward(self, x):
        return x


_UNLOADABLE = {"crafted": "pickled Python objects, which are never loaded", "garbage": "not a torch archive",
               "truncated": "not a torch archive", "empty": "an empty file", "text": "not a torch archive",
               "torchscript": "a TorchScript archive", "npz": "a zip file that is not a torch archive",
               "folder": "a folder, not a model file", "no weights": "no entry '"}


@pytest.mark.parametrize("command", ["predict-grasp", "predict-grip"])
@pytest.mark.parametrize("kind", sorted(_UNLOADABLE))
def test_an_unloadable_model_file_is_one_line_that_names_it(tmp_path, command, kind, capsys):
    """torch's own refusals run to a dozen lines and advise ``weights_only=False``: the user
    gets one line naming the file and saying what it is, and no warning from torch."""
    import warnings

    from visgrasp_lite.cli import main
    from visgrasp_lite.grasp.detector import MODEL_FORMAT
    from visgrasp_lite.realtime.predictor import MODEL_FORMAT as GRIP_FORMAT

    bad = tmp_path / "shared-model.pt"
    if kind == "crafted":
        bad, _ = _payload_file(tmp_path, MODEL_FORMAT)
    elif kind == "torchscript":
        torch.jit.save(torch.jit.script(_Script()), str(bad))
    elif kind == "npz":
        with open(bad, "wb") as f:
            np.savez(f, a=np.zeros(3))
    elif kind == "folder":
        bad.mkdir()
    else:  # "no weights": a format of ours, none of its entries (each command reads its own format)
        torch.save({"format": MODEL_FORMAT if command == "predict-grasp" else GRIP_FORMAT}, bad)
        data = {"garbage": b"xx", "truncated": bad.read_bytes()[:200], "empty": b"", "text": b"hello\n"}
        if kind in data:
            bad.write_bytes(data[kind])
    img = tmp_path / "x.png"
    cv2.imwrite(str(img), np.zeros((64, 64, 3), np.uint8))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main([command, str(img), "--model", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {bad}") and "weights_only" not in err, err
    assert _UNLOADABLE[kind] in err, err
    assert not caught, [str(w.message) for w in caught]


def test_model_files_carry_the_package_version(tmp_path):
    from visgrasp_lite import __version__
    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.detector import GraspDetector, build_fcrn

    cfg = get_config("smoke").fcrn
    path = GraspDetector(cfg, 1, build_fcrn(cfg, 1, pretrained=False)).save(tmp_path / "m.pt")
    assert torch.load(path, weights_only=True)["package_version"] == __version__
    side = json.loads(path.with_name("m.pt.json").read_text())
    assert side["format"] == "visgrasp-lite fcrn 2" and side["fcrn"]["input_size"] == cfg.input_size
    assert side["package_version"] == __version__ and side["state_dict"]["head.weight"].startswith("tensor")


def _cornell_folder(root: Path) -> Path:
    """Four samples with the usual oddities, labels for a fifth that is not there."""
    folder = root / "cornell" / "01"
    folder.mkdir(parents=True)
    rng = np.random.default_rng(0)
    good = "100 100\n140 100\n140 120\n100 120\n"
    for sid, cpos, depth in (("pcd0100", good, np.full((120, 160), 0.7, np.float32)),
                             ("pcd0101", "", np.full((120, 160), 0.7, np.float32)),  # no positive rectangle
                             ("pcd0102", good + "9000 9000\n9040 9000\n9040 9020\n9000 9020\n",  # one wholly outside
                              np.full((120, 160), 0.7, np.float32)),
                             ("pcd0103", good, np.full((120, 160), np.nan, np.float32))):  # all-NaN depth
        cv2.imwrite(str(folder / f"{sid}r.png"), rng.integers(0, 255, (120, 160, 3), dtype=np.uint8))
        (folder / f"{sid}cpos.txt").write_text(cpos)
        cv2.imwrite(str(folder / f"{sid}d.tiff"), depth)
    labels = {f"pcd01{k:02d}r.png": {"grip": "power"} for k in (0, 1, 2, 3, 99)}  # pcd0199 is not there
    (root / "cornell" / "degol_grasp_types.json").write_text(json.dumps(labels))
    return root / "cornell"


def test_data_check_names_every_bad_cornell_input_and_strict_fails(tmp_path, capsys):
    from visgrasp_lite.cli import main
    from visgrasp_lite.data.cornell import load_cornell

    root = _cornell_folder(tmp_path)
    assert main(["data", "check", "--kind", "cornell", str(root)]) == 0
    text = capsys.readouterr().out
    for name in ("pcd0101cpos.txt", "pcd0102cpos.txt", "pcd0103d.tiff", "pcd0199r.png"):
        assert name in text, name
    assert "problem(s)" in text
    assert main(["data", "check", "--kind", "cornell", str(root), "--strict"]) == 1
    capsys.readouterr()
    assert main(["data", "check", "--kind", "cornell", str(root), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["no_positive_rectangles"] == 1 and rep["rectangles_outside"] == 1 and rep["all_zero_depth"] == 1
    assert rep["nonfinite_depth"] == 120 * 160 and rep["labels_without_image"] == 1
    with pytest.warns(UserWarning):
        ds = load_cornell(root, progress=False)
    assert list(ds.image_ids) == ["pcd0100", "pcd0102", "pcd0103"]  # the image without a rectangle is left out
    assert [len(r) for r in ds.rectangles] == [1, 1, 1]
    assert ds.meta["report"]["rectangles_outside"] == {"pcd0102cpos.txt": 1}


def test_mixed_image_modes_are_reported(tmp_path):
    from visgrasp_lite.data.check import check_dataset

    rng = np.random.default_rng(0)
    for k, angle in enumerate(range(0, 360, 5)):
        img = rng.integers(0, 255, (32, 32, 3), dtype=np.uint8)
        cv2.imwrite(str(tmp_path / f"obj1__{angle}.png"), img if k % 2 else img[:, :, 0])
    rep = check_dataset("coil100", tmp_path)
    assert any("several modes" in p["problem"] for p in rep["problems"])


@pytest.mark.parametrize("kind", ["grey", "rgba", "16-bit", "jpeg"])
def test_read_rgb_takes_what_users_have(tmp_path, kind):
    from visgrasp_lite.data.io import read_rgb

    base = np.tile(np.arange(64, dtype=np.uint8)[None, :, None] * 4, (48, 1, 3))
    if kind == "grey":
        path, data = tmp_path / "g.png", base[:, :, 0]
    elif kind == "rgba":
        path, data = tmp_path / "a.png", np.dstack([base, np.full((48, 64), 255, np.uint8)])
    elif kind == "16-bit":
        path, data = tmp_path / "s.png", base.astype(np.uint16) * 257
    else:
        path, data = tmp_path / "j.jpg", base
    cv2.imwrite(str(path), data)
    img = read_rgb(path)
    assert img.shape == (48, 64, 3) and img.dtype == np.uint8
    assert abs(int(img[0, 40, 0]) - 160) <= 3  # the same brightness as the 8-bit original


def test_predict_refuses_tiny_and_non_images_and_writes_inside_out(tmp_path, capsys):
    from visgrasp_lite.cli import main
    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.detector import GraspDetector, build_fcrn

    cfg = get_config("smoke").fcrn
    model = GraspDetector(cfg, 1, build_fcrn(cfg, 1, pretrained=False)).save(tmp_path / "m.pt")
    folder = tmp_path / "in"
    (folder / "sub").mkdir(parents=True)
    cv2.imwrite(str(folder / "tiny.png"), np.zeros((10, 10, 3), np.uint8))
    (folder / "notes.jpg").write_text("not an image at all")
    cv2.imwrite(str(folder / "ok.png"), np.zeros((64, 80), np.uint8))  # grey is fine
    out = tmp_path / "out"
    assert main(["predict-grasp", str(folder), "--model", str(model), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "tiny.png" in err and "too small" in err and "notes.jpg" in err
    assert sorted(p.name for p in out.iterdir()) == ["ok.json"]
    assert main(["predict-grasp", str(folder / "sub" / ".." / "ok.png"), "--model", str(model), "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "m.pt", "m.pt.json", "out"]  # nothing outside --out


@FUZZ
@given(st.binary(max_size=300))
def test_fuzzed_bytes_give_the_readers_own_error(tmp_path, blob):
    from visgrasp_lite.data.cornell import read_degol_labels, read_object_table
    from visgrasp_lite.data.io import DataError, read_depth_tiff, read_rgb
    from visgrasp_lite.data.rectangles import read_cornell_rectangles
    from visgrasp_lite.data.turntable_sets import read_grip_csv
    from visgrasp_lite.results import RecordError, ResultRecord

    for name, reader, errors in (("r.txt", lambda p: read_cornell_rectangles(p, warn=False), DataError),
                                 ("i.png", read_rgb, DataError), ("d.tiff", read_depth_tiff, DataError),
                                 ("l.json", read_degol_labels, DataError), ("o.csv", read_object_table, DataError),
                                 ("g.csv", read_grip_csv, DataError), ("rec.json", ResultRecord.load, RecordError)):
        path = tmp_path / name
        path.write_bytes(blob)
        try:
            reader(path)
        except errors as e:
            assert name in str(e)


_line = st.one_of(st.tuples(st.floats(allow_nan=True, allow_infinity=True), st.floats(allow_nan=True))
                  .map(lambda t: f"{t[0]} {t[1]}"), st.text(alphabet="0123456789.-e naNx,", max_size=12))


@FUZZ
@given(st.lists(_line, max_size=14))
def test_fuzzed_near_valid_text_gives_the_readers_own_error(tmp_path, lines):
    import warnings

    from visgrasp_lite.data.cornell import read_degol_labels, read_object_table
    from visgrasp_lite.data.io import DataError
    from visgrasp_lite.data.rectangles import read_cornell_rectangles
    from visgrasp_lite.data.turntable_sets import read_grip_csv

    text = "\n".join(lines)
    cases = (("r.txt", text, lambda p: read_cornell_rectangles(p, warn=False)),
             ("o.csv", "sample,object\n" + text.replace(" ", ","), read_object_table),
             ("g.csv", "object,grasp\n" + text.replace(" ", ","), read_grip_csv),
             ("l.json", json.dumps({f"pcd{k:04d}r.png": {"grip": ln} for k, ln in enumerate(lines)}), read_degol_labels))
    for name, content, reader in cases:
        path = tmp_path / name
        path.write_text(content)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                out = reader(path)
            except DataError as e:
                assert name in str(e)
                continue
        if name == "r.txt":
            assert out[0].ndim == 3 and np.isfinite(out[0]).all()


def test_an_interrupted_write_leaves_the_previous_file(tmp_path, monkeypatch):
    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp import detector as det_mod
    from visgrasp_lite.results import ResultRecord

    rec = ResultRecord(experiment="x", profile="smoke", dataset="d", metrics={"a": 1})
    path = rec.save(tmp_path)
    before = path.read_text()
    rec.metrics = {"a": 2}
    monkeypatch.setattr("visgrasp_lite.results.json.dumps", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        rec.save(tmp_path)
    assert path.read_text() == before and sorted(p.name for p in tmp_path.iterdir()) == [path.name]
    monkeypatch.undo()
    cfg = get_config("smoke").fcrn
    d = det_mod.GraspDetector(cfg, 1, det_mod.build_fcrn(cfg, 1, pretrained=False))
    model = d.save(tmp_path / "m" / "net.pt")
    size = model.stat().st_size

    def broken_save(obj, f):
        Path(f).write_bytes(b"half a file")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(det_mod.torch, "save", broken_save)
    with pytest.raises(OSError):
        d.save(model)
    assert model.stat().st_size == size and sorted(p.name for p in model.parent.iterdir()) == ["net.pt", "net.pt.json"]
    assert det_mod.GraspDetector.load(model).hypotheses == 1


def test_an_unwritable_results_folder_fails_before_the_run(tmp_path):
    from visgrasp_lite import registry
    from visgrasp_lite.results import RecordError

    blocker = tmp_path / "a-file"
    blocker.write_text("")
    with pytest.raises(RecordError, match="cannot write results records"):
        registry.run("dataset-summary", profile="smoke", out=blocker / "results", progress=False)


def test_records_count_what_the_loader_dropped(tmp_path):
    import warnings

    from visgrasp_lite import registry

    root = _cornell_folder(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec, _ = registry.run("dataset-summary", profile="smoke", dataset="cornell", data={"cornell": str(root)},
                              out=tmp_path / "results", progress=False)
    r = rec.data_report
    assert r["no_positive_rectangles"] == 1 and r["rectangles_outside"] == 1 and r["all_zero_depth"] == 1
    assert r["labels_without_image"] == 1 and r["nonfinite_depth"] == 120 * 160


def test_a_folders_images_keep_names_ending_in_d_and_leave_out_only_cornell_depth(tmp_path):
    """Only the Cornell-named depth TIFF of an image beside it is left out: 'bread.png' or
    'red.jpg' are images (they were once dropped for ending in 'd')."""
    from visgrasp_lite.grasp.commands import images_in

    for name in ("bread.png", "red.jpg", "pcd0100r.png", "pcd0100d.tiff", "cloud.tiff", "x_grasps.png"):
        cv2.imwrite(str(tmp_path / name), np.zeros((40, 40, 3), np.uint8))
    assert [p.name for p in images_in(tmp_path)] == ["bread.png", "cloud.tiff", "pcd0100r.png", "red.jpg",
                                                     "x_grasps.png"]
    assert "x_grasps.png" not in [p.name for p in images_in(tmp_path, "_grasps.png")]  # a command's own drawings


def test_images_whose_names_differ_only_in_their_extension_get_outputs_that_do_not_overwrite(tmp_path, capsys):
    from visgrasp_lite.cli import main
    from visgrasp_lite.config import get_config
    from visgrasp_lite.grasp.commands import out_names
    from visgrasp_lite.grasp.detector import GraspDetector, build_fcrn

    names = out_names([Path("a.png"), Path("a.jpg"), Path("b.png")], ".json")
    assert names == {Path("a.png"): "a.png.json", Path("a.jpg"): "a.jpg.json", Path("b.png"): "b.json"}
    cfg = get_config("smoke").fcrn
    model = GraspDetector(cfg, 1, build_fcrn(cfg, 1, pretrained=False)).save(tmp_path / "m.pt")
    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("a.png", "a.jpg", "b.png"):
        cv2.imwrite(str(folder / name), np.full((64, 80, 3), 90, np.uint8))
    assert main(["predict-grasp", str(folder), "--model", str(model), "--out", str(folder), "--draw"]) == 0
    made = sorted(p.name for p in folder.iterdir() if p.name.endswith(".json"))
    assert made == ["a.jpg.json", "a.png.json", "b.json"]
    drawn = sorted(p.name for p in folder.iterdir() if "_grasps" in p.name)
    assert len(drawn) == 3
    # run again into the same folder: its own drawings are not taken for images
    assert main(["predict-grasp", str(folder), "--model", str(model), "--out", str(folder), "--draw"]) == 0
    assert "3 of 3 images predicted" in capsys.readouterr().out
    # --out naming a file is one line, and nothing is written
    (tmp_path / "taken").write_text("a file")
    assert main(["predict-grasp", str(folder), "--model", str(model), "--out", str(tmp_path / "taken")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "taken" in err[0] and "not a folder" in err[0]


def test_a_phones_portrait_jpeg_is_read_upright(tmp_path):
    """A camera stores a portrait photo as a landscape JPEG with an EXIF orientation tag;
    read_rgb turns it as the tag says (IMREAD_UNCHANGED alone would not)."""
    import io as _io

    from PIL import Image

    from visgrasp_lite.data.io import read_rgb

    a = np.zeros((40, 80, 3), np.uint8)
    a[:, :40] = 255  # the left half white
    im = Image.fromarray(a)
    exif = im.getexif()
    exif[0x0112] = 6  # rotate 90 degrees clockwise to view
    buf = _io.BytesIO()
    im.save(buf, "JPEG", exif=exif.tobytes(), quality=95)
    path = tmp_path / "portrait.jpg"
    path.write_bytes(buf.getvalue())
    img = read_rgb(path)
    assert img.shape == (80, 40, 3)
    assert img[:40].mean() > 200 and img[40:].mean() < 50  # the white half now on top


def _with_orientation(a: np.ndarray, orientation: int, path) -> None:
    """``a`` saved by Pillow with EXIF orientation ``orientation`` (PNG or TIFF by the suffix)."""
    from PIL import Image

    im = Image.fromarray(a)
    if str(path).endswith(".tiff"):
        im.save(path, tiffinfo={0x0112: orientation})
    else:
        exif = im.getexif()
        exif[0x0112] = orientation
        im.save(path, exif=exif.tobytes())


@pytest.mark.parametrize("suffix", [".png", ".tiff"])
@pytest.mark.parametrize("orientation", range(1, 9))
def test_rgba_and_16_bit_images_are_turned_once_by_their_exif_orientation(tmp_path, orientation, suffix):
    """A portrait photo stored on its side with an EXIF orientation tag stands upright whether it
    is 8-bit RGB, RGBA or 16-bit grey, PNG or TIFF (OpenCV's IMREAD_UNCHANGED leaves a PNG
    unturned and turns a TIFF; read_rgb must turn each once), as Pillow's exif_transpose turns it."""
    from PIL import Image, ImageOps

    from visgrasp_lite.data.io import read_rgb

    rgb = np.zeros((20, 30, 3), np.uint8)
    rgb[:4, :6] = (250, 0, 0)  # a red corner and a green edge: no turn or mirror leaves it alike
    rgb[:, -3:, 1] = 200
    _with_orientation(rgb, orientation, tmp_path / f"rgb{suffix}")
    with Image.open(tmp_path / f"rgb{suffix}") as im:
        upright = np.asarray(ImageOps.exif_transpose(im).convert("RGB"))
    assert upright.shape[:2] == ((30, 20) if orientation >= 5 else (20, 30))
    assert np.array_equal(read_rgb(tmp_path / f"rgb{suffix}"), upright)
    alpha = 128 if suffix == ".png" else 255  # (OpenCV reads a TIFF's colours premultiplied by its alpha)
    _with_orientation(np.dstack([rgb, np.full((20, 30), alpha, np.uint8)]), orientation, tmp_path / f"rgba{suffix}")
    assert np.array_equal(read_rgb(tmp_path / f"rgba{suffix}"), upright)  # alpha dropped, the colours kept
    grey = rgb[..., 0].astype(np.uint16) * 257  # 16-bit grey: the red corner as white
    _with_orientation(grey, orientation, tmp_path / f"g16{suffix}")
    assert np.array_equal(read_rgb(tmp_path / f"g16{suffix}")[..., 0], upright[..., 0])


def test_a_16_bit_depth_tiff_is_read_as_millimetres(tmp_path):
    from visgrasp_lite.data.io import read_depth_tiff

    mm = np.full((30, 40), 1250, np.uint16)
    mm[0, 0] = 0  # no reading
    cv2.imwrite(str(tmp_path / "d16.tiff"), mm)
    d = read_depth_tiff(tmp_path / "d16.tiff")
    assert d.dtype == np.float32 and d[5, 5] == pytest.approx(1.25) and d[0, 0] == 0
    metres = np.full((30, 40), 1.25, np.float32)
    cv2.imwrite(str(tmp_path / "d32.tiff"), metres)
    assert read_depth_tiff(tmp_path / "d32.tiff")[5, 5] == pytest.approx(1.25)  # Cornell's float metres unchanged


def test_a_csv_saved_with_a_byte_order_mark_is_read(tmp_path):
    from visgrasp_lite.data.turntable_sets import read_grip_csv

    path = tmp_path / "labels.csv"
    path.write_bytes("object,grasp\n1,pinch\n2,tripod\n".encode("utf-8-sig"))  # as a spreadsheet saves UTF-8
    assert read_grip_csv(path) == {1: "pinch", 2: "tripod"}


def test_a_model_path_that_cannot_be_written_fails_before_training(tmp_path, capsys):
    from visgrasp_lite.cli import main
    from visgrasp_lite.results import check_model_path

    assert check_model_path(tmp_path / "new" / "m.pt") == tmp_path / "new" / "m.pt"  # its folder is made
    with pytest.raises(ValueError, match="names a folder"):
        check_model_path(tmp_path)
    (tmp_path / "plain").write_text("a file")
    with pytest.raises(ValueError, match="cannot write a model file"):
        check_model_path(tmp_path / "plain" / "m.pt")
    for experiment in ("fcrn", "realtime"):  # refused at the start: no data is made, nothing trains
        rc = main(["run", experiment, "--profile", "smoke", "--out", str(tmp_path / "res"), "--no-progress",
                   "--param", f"save_model_to={tmp_path / 'plain' / 'm.pt'}"])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc != 0 and "cannot write a model file" in err[-1] and "plain" in err[-1]


def test_data_check_names_every_unreadable_image_at_once(tmp_path, capsys):
    """The loaders stop at the first unreadable file; `data check` then lists every one, so a
    damaged copy is mended in one pass, not one file per run."""
    from visgrasp_lite.cli import main

    root = _cornell_folder(tmp_path)
    folder = root / "01"
    (folder / "pcd0100r.png").write_bytes(b"\x89PNG broken")
    (folder / "pcd0102r.png").write_bytes((folder / "pcd0102r.png").read_bytes()[:200])  # truncated
    (folder / "pcd0103d.tiff").write_text("not a tiff")
    assert main(["data", "check", "--kind", "cornell", str(root)]) != 0
    err = capsys.readouterr().err
    assert "3 unreadable files" in err
    for name in ("pcd0100r.png", "pcd0102r.png", "pcd0103d.tiff"):
        assert name in err, name
    (folder / "pcd0100r.png").unlink()
    (folder / "pcd0100cpos.txt").unlink()
    (folder / "pcd0100d.tiff").unlink()
    (folder / "pcd0103d.tiff").unlink()
    assert main(["data", "check", "--kind", "cornell", str(root)]) != 0  # one bad file: the loader's own line
    err = capsys.readouterr().err
    assert "pcd0102r.png" in err and "unreadable files" not in err
