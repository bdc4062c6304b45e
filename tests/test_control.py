import cv2
import numpy as np
import pytest

from visgrasp_lite.realtime.controller import (Controller, ControllerConfig, drive, fires, new_loop,
                                               shortest_trigger)
from visgrasp_lite.realtime.emg import (FS, Calibration, EMGSimulator, activation_profile, bandpass, control_signal,
                                        preprocess_emg)
from visgrasp_lite.realtime.hand import PRESHAPES, digit_flexion
from visgrasp_lite.realtime.snapshot import SnapshotPipeline
from visgrasp_lite.data.labels import GRIPS5

STEP = 0.1  # Eq 3.1 gives a control value every 100 ms


def values(segments):
    """Control values held constant over (flex, ext, seconds) segments, at Eq 3.1's 100 ms steps:
    the controller's input with the EMG left out, to test the state machine alone."""
    flex, ext = [], []
    for f, e, secs in segments:
        n = int(round(secs / STEP))
        flex += [f] * n
        ext += [e] * n
    times = STEP * np.arange(1, len(flex) + 1)
    return times, np.array([flex, ext])


def run(ctrl, segments):
    """Feed the controller after its own clock with the package's one drive loop; new events."""
    times, c = values(segments)
    return [e for _, e in drive(ctrl, times + ctrl.time, c)]


def make(**cfg):
    probs = np.array([0.1, 0.2, 0.6, 0.1])
    return Controller((0.3, 0.3), ControllerConfig(**cfg), classify=lambda: probs)


def test_flexion_over_the_threshold_triggers_after_300_ms():
    c = make()
    assert run(c, [(0.8, 0.0, 0.2), (0.0, 0.0, 1.0)]) == []
    assert c.state == "open"
    assert run(c, [(0.8, 0.0, 0.3)]) == ["snapshot"]
    assert c.state == "preshaped" and c.grip == 2


def test_co_contraction_does_not_trigger():
    c = make()
    assert run(c, [(0.8, 0.8, 1.0)]) == []
    assert c.state == "open"


def test_proportional_closing_and_long_extension_reset():
    c = make()
    run(c, [(0.8, 0.0, 0.3), (0.0, 0.0, 0.2)])
    run(c, [(0.8, 0.0, 0.5)])
    closed = c.closure
    assert closed > 0
    run(c, [(0.0, 0.6, 1.0)])
    assert 0 <= c.closure < closed  # extension opens proportionally
    run(c, [(0.0, 0.6, 2.1)])
    assert c.state == "open" and c.closure == 0 and "reset" in [e for _, e in c.events]


def test_error_correction_takes_a_new_snapshot():
    calls = []

    def classify():
        calls.append(1)
        return np.array([0.7, 0.2, 0.05, 0.05]) if len(calls) == 1 else np.array([0.1, 0.1, 0.7, 0.1])

    c = Controller((0.3, 0.3), ControllerConfig(error_correction=True), classify=classify)
    run(c, [(0.8, 0.0, 0.3), (0.0, 0.0, 0.5)])
    assert c.grip == 0
    run(c, [(0.8, 0.0, 1.9)])
    assert c.grip == 0  # not yet two seconds
    run(c, [(0.0, 0.0, 0.3), (0.8, 0.0, 2.0)])
    assert "correction" in [e for _, e in c.events] and c.grip == 2 and len(calls) == 2
    off = Controller((0.3, 0.3), ControllerConfig(error_correction=False), classify=classify)
    run(off, [(0.8, 0.0, 0.3), (0.0, 0.0, 0.2), (0.8, 0.0, 2.5)])
    assert "correction" not in [e for _, e in off.events]


def test_automatic_correction_takes_the_second_most_probable_grip():
    c = make(error_correction=True, automatic_correction=True)
    run(c, [(0.8, 0.0, 0.3), (0.0, 0.0, 0.3), (0.8, 0.0, 2.0)])
    assert c.grip == 1  # probabilities 0.1, 0.2, 0.6, 0.1: second best is grip 1


def test_drive_follows_the_signal_clock():
    c = make()
    times, v = values([(0.0, 0.0, 1.0)])
    drive(c, times, v)
    assert c.time == pytest.approx(times[-1])
    assert drive(c, times, v) == [] and c.time == pytest.approx(times[-1])  # values already seen are not fed again


# --------------------------------------------------------------- end to end: muscles -> EMG -> Eq 3.1 -> controller


@pytest.fixture(scope="module", params=[0, 1, 2, 3])
def calibrated(request):
    emg = EMGSimulator(seed=request.param)
    return Calibration.from_block(emg), emg


def test_what_a_flexion_does_through_eq_3_1(calibrated):
    """The thesis's rule acts on the processed signal: at the comfortable level a 100 ms blip
    does not take a snapshot, but the 500 ms window stretches a 250 ms flexion past 300 ms over
    the threshold, so it does (what the real-time chapter shows); co-contraction never does."""
    calib, emg = calibrated
    assert not fires(calib, emg, 0.10, 0.9)
    assert fires(calib, emg, 0.25, 0.9)
    assert fires(calib, emg, 0.40, 0.9)
    shortest = shortest_trigger(calib, emg, 0.9)
    assert 0.10 < shortest < 0.30
    assert shortest_trigger(calib, emg, 0.5) > shortest  # a weaker contraction must last longer
    loop = new_loop(calib, emg)
    loop.contract([("flexor", 0.5, 1.5, 0.9), ("extensor", 0.5, 1.5, 0.9)], 2.5)
    assert loop.controller.events == []


def test_a_whole_command_sequence_through_the_loop(calibrated):
    calib, emg = calibrated
    grips = []
    loop = new_loop(calib, emg, ControllerConfig(error_correction=True),
                    classify=lambda: grips.append(1) or np.array([0.1, 0.7, 0.1, 0.1]))
    assert [e for _, e in loop.contract([("flexor", 0.5, 0.9, 0.9)], 2.0)] == ["snapshot"]
    assert loop.controller.grip == 1 and len(grips) == 1
    loop.contract([("flexor", 0.5, 1.5, 0.6)], 2.0)
    assert loop.controller.closure > 0  # proportional closing
    assert [e for _, e in loop.contract([("flexor", 0.5, 3.0, 1.0)], 3.5)] == ["correction"]  # long flexion
    assert len(grips) == 2
    assert "reset" in [e for _, e in loop.contract([("extensor", 0.5, 4.0, 0.9)], 4.5)]
    assert loop.controller.state == "open"
    assert loop.duration == pytest.approx(12.0)


def test_emg_of_a_longer_signal_starts_with_the_shorter_one():
    emg = EMGSimulator(seed=3)
    act = activation_profile([("flexor", 0.5, 1.5, 1.0), ("extensor", 2.0, 2.5, 0.7)], 3.0)
    short, long = emg.simulate(act[:, :4000]), emg.simulate(act)
    assert np.array_equal(short, long[:, :4000])


def test_activation_profile_ramps_over_50_ms_and_overlapping_events_take_the_larger_level():
    a = activation_profile([("flexor", 0.2, 0.6, 0.5), ("flexor", 0.4, 0.8, 0.8), ("extensor", 0.1, 0.3, 1.0)], 1.0)
    fs = int(FS)
    assert a.shape == (2, fs) and a[0, int(0.1 * fs)] == 0.0
    assert a[0, int(0.225 * fs)] == pytest.approx(0.25)  # half-way up the first ramp
    assert a[0, int(0.3 * fs)] == pytest.approx(0.5) and a[0, int(0.5 * fs)] == pytest.approx(0.8)  # not 1.3
    assert a[1, int(0.2 * fs)] == pytest.approx(1.0) and a[1, int(0.5 * fs)] == 0.0


def test_simulated_emg_channels_crosstalk_and_fatigue():
    """Each channel has its own noise; cross-talk adds a share of the *other* channel; fatigue
    lowers a channel's amplitude as its effort (the integrated activation) grows."""
    act = activation_profile([("flexor", 0.1, 2.9, 1.0)], 3.0)
    quiet = EMGSimulator(seed=4, rest=0.0, crosstalk=0.1).simulate(act)
    np.testing.assert_allclose(quiet[1], 0.1 * quiet[0])  # the extensor at rest reads only the flexor's share
    both = EMGSimulator(seed=4, crosstalk=0.0).simulate(np.ones((2, 4000)))
    assert abs(np.corrcoef(both)[0, 1]) < 0.1  # two independent noise streams
    fresh = EMGSimulator(seed=4, crosstalk=0.0).simulate(act)
    tired = EMGSimulator(seed=4, crosstalk=0.0, fatigue=2.0).simulate(act)
    on = np.abs(fresh[0]) > 1e-9
    want = 1.0 / (1.0 + 2.0 * np.cumsum(act[0]) / FS)
    np.testing.assert_allclose((tired[0] / np.where(on, fresh[0], 1))[on], want[on], rtol=1e-6)
    assert want[-1] < 0.2 < 0.8 < want[int(0.2 * FS)]  # a trial's end, far more tired than its start


def test_calibration_thresholds_sit_a_fraction_of_the_way_from_rest_to_the_contraction():
    """Two fractions give the line through rest (fraction 0) and the comfortable level (1, by
    alpha): its value at 0 is the calibrated rest level, which a pure rest signal shows."""
    sim = EMGSimulator(seed=1)
    lo, hi = Calibration.from_block(sim, threshold_fraction=0.3), Calibration.from_block(sim, threshold_fraction=0.6)
    np.testing.assert_array_equal(lo.alpha, hi.alpha)
    rest = 2 * lo.thresholds - hi.thresholds
    np.testing.assert_allclose(hi.thresholds - lo.thresholds, 0.3 * (1 - rest))  # the same line
    t, c = control_signal(sim.simulate(np.zeros((2, 6000))), lo.alpha)
    np.testing.assert_allclose(rest, c[:, t > 0.6].mean(axis=1), rtol=0.3)
    assert (rest > 0.01).all()


def test_band_pass_designed_once_is_scipys_design():
    from scipy import signal

    sos = bandpass(20, 450, 2000)
    assert np.array_equal(sos, signal.butter(4, [20, 450], btype="bandpass", fs=2000.0, output="sos"))
    sos[:] = 0  # a caller's copy: the next caller still gets the design
    assert np.array_equal(bandpass(20, 450, 2000), signal.butter(4, [20, 450], btype="bandpass", fs=2000, output="sos"))
    raw = EMGSimulator(seed=2).simulate(activation_profile([("flexor", 0.2, 0.8, 1.0)], 1.0))
    direct = np.abs(signal.sosfilt(signal.butter(4, [20, 450], btype="bandpass", fs=2000.0, output="sos"), raw, axis=-1))
    assert np.array_equal(preprocess_emg(raw), direct)


def test_emg_processing_and_calibration():
    sim = EMGSimulator(seed=1)
    cal = Calibration.from_block(sim)
    act = activation_profile([("flexor", 1.0, 2.0, 1.0)], 3.0)
    t, c = control_signal(sim.simulate(act), cal.alpha)
    assert c.shape[0] == 2 and np.allclose(np.diff(t), 0.1)  # a value every 100 ms
    assert (0 <= c).all() and (c <= 1).all()
    during = c[:, (t > 1.6) & (t < 2.0)].mean(axis=1)
    rest = c[:, t < 0.9].mean(axis=1)
    assert during[0] > cal.thresholds[0] > rest[0]  # flexion crosses its threshold, rest does not
    assert during[1] < cal.thresholds[1]  # cross-talk stays under the extensor's threshold
    assert during[0] == pytest.approx(1.0, abs=0.15)  # the comfortable level is 1 after calibration
    tired = EMGSimulator(seed=1, fatigue=2.0).simulate(act)
    assert np.abs(tired[0, -2000:]).mean() < np.abs(sim.simulate(act)[0, -2000:]).mean()
    with pytest.raises(ValueError):
        sim.simulate(np.zeros((3, 10)))


def test_snapshot_pipeline_keeps_the_aimed_object_and_reports_empty_frames():
    frame = np.full((120, 160, 3), 90, np.uint8)
    frame[50:90, 70:100] = (230, 230, 60)  # the object, under the frame's centre
    frame[8:50, 8:50] = 250  # a larger distractor off-centre
    res = SnapshotPipeline(out_size=64)(frame)
    assert res.found and res.bbox[0] in range(65, 75)
    assert set(res.stages) >= {"grey", "edges", "dilated", "filled", "eroded", "masked", "recentred"}
    assert res.image.shape == (64, 64, 3)
    rows = np.flatnonzero(res.image.any(axis=(1, 2)))
    assert rows.max() == pytest.approx(0.73 * 64, abs=3)  # the object's bottom sits at the lower centre
    largest = SnapshotPipeline(out_size=64, select="largest")(frame)  # the first version's rule keeps the distractor
    assert largest.found and largest.bbox[0] < 15
    empty = SnapshotPipeline()(np.full((120, 160, 3), 90, np.uint8))
    assert not empty.found and "no edges" in empty.reason
    with pytest.raises(ValueError):
        SnapshotPipeline()(np.zeros((10, 10), np.uint8))
    with pytest.raises(ValueError, match="select"):
        SnapshotPipeline(select="biggest")(frame)


def test_snapshot_pipeline_keeps_a_thin_object_on_a_grained_table():
    """A pen seen side-on (6 px tall) on a table with fine grain: the first pipeline keeps the
    whole grained table; the present one finds the pen's box."""
    h, w = 240, 320
    yy, xx = np.mgrid[0:h, 0:w]
    grain = (128 + 12 * np.sin(xx / 2.0 + 3 * np.sin(yy / 9.0))).astype(np.uint8)
    frame = np.repeat(grain[..., None], 3, axis=2)
    frame[:80] = 200  # the wall above the horizon
    frame[128:134, 140:185] = (30, 30, 160)  # the pen, under the centre
    from visgrasp_lite.realtime.augment import box_found

    mask = np.zeros((h, w), bool)
    mask[128:134, 140:185] = True
    now = SnapshotPipeline(out_size=64)
    assert box_found(now(frame), mask)
    assert not box_found(SnapshotPipeline.first_version(now)(frame), mask)


def test_edge_magnitude_is_the_same_on_every_call():
    """cv2.magnitude gave other last bits on some calls with the same input, which moved a few
    training snapshots between runs of the same code; the pipeline's magnitude must not."""
    from visgrasp_lite.realtime.snapshot import edge_magnitude

    rng = np.random.default_rng(0)
    grey = (rng.random((240, 320)) * 255).astype(np.uint8)
    first = edge_magnitude(grey)
    assert all(np.array_equal(first, edge_magnitude(grey)) for _ in range(20))
    gx = cv2.Sobel(cv2.GaussianBlur(grey, (0, 0), 1.0), cv2.CV_64F, 1, 0, ksize=3)
    gy = cv2.Sobel(cv2.GaussianBlur(grey, (0, 0), 1.0), cv2.CV_64F, 0, 1, ksize=3)
    np.testing.assert_allclose(first, np.hypot(gx, gy), rtol=1e-5, atol=1e-3)


def _thin_object_frame() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 4 px pen on a grained table, its true mask, and a rough mask such as the edge
    pipeline leaves on a thin object: a 2 px margin round the part of the pen it found (all but
    its last 6 px, which lie inside the padding GrabCut may claim)."""
    h, w = 120, 160
    yy, xx = np.mgrid[0:h, 0:w]
    grain = (110 + 10 * np.sin(xx / 2.0 + 3 * np.sin(yy / 9.0))).astype(np.uint8)
    frame = np.repeat(grain[..., None], 3, axis=2)
    truth = np.zeros((h, w), bool)
    truth[58:62, 50:110] = True
    frame[truth] = (30, 40, 200)
    found = np.zeros((h, w), np.uint8)
    found[58:62, 50:104] = 1
    rough = cv2.dilate(found, np.ones((5, 5), np.uint8)) > 0
    return frame, truth, rough


def test_refine_mask_recovers_a_thin_object_and_falls_back_when_it_cannot():
    from visgrasp_lite.realtime.snapshot import mask_iou
    from visgrasp_lite.realtime.snapshot import refine_mask

    frame, truth, rough = _thin_object_frame()
    ys, xs = np.nonzero(rough)
    box = (int(xs.min()), int(ys.min()), int(np.ptp(xs)) + 1, int(np.ptp(ys)) + 1)
    refined = refine_mask(frame, rough, box, iters=2)
    assert mask_iou(refined, truth) > mask_iou(rough, truth) + 0.1
    assert refined[58:62, 104:110].all()  # the part the edges lost is the pen's again
    shrunk = refine_mask(frame, rough, box, iters=2, max_side=32)  # the window segmented at half size
    assert shrunk.shape == rough.shape and mask_iou(shrunk, truth) > mask_iou(rough, truth)
    empty = np.zeros_like(rough)
    assert not refine_mask(frame, empty, (0, 0, 5, 5)).any()  # nothing to refine: nothing comes back
    # a rough mask GrabCut would shrink to under keep_share of itself comes back as it was
    assert np.array_equal(refine_mask(frame, rough, box, iters=2, keep_share=0.99), rough)


def test_pipeline_refines_the_kept_mask_only_when_asked():
    frame, truth, _ = _thin_object_frame()
    plain = SnapshotPipeline(out_size=64)(frame)
    refined = SnapshotPipeline(out_size=64, refine_iters=2)(frame)
    assert plain.found and refined.found and "refined" not in plain.stages and "refined" in refined.stages
    from visgrasp_lite.realtime.snapshot import mask_iou

    assert mask_iou(refined.mask, truth) > mask_iou(plain.mask, truth)
    x, y, w, h = refined.bbox  # the box is the refined mask's
    ys, xs = np.nonzero(refined.mask)
    assert (x, y, x + w - 1, y + h - 1) == (xs.min(), ys.min(), xs.max(), ys.max())
    assert SnapshotPipeline.first_version(SnapshotPipeline(refine_iters=2)).refine_iters == 0


def _disc_frame(radius: int, distance: float) -> tuple[np.ndarray, np.ndarray]:
    """A bright disc on a grey table and a depth channel reading ``distance`` metres on it
    (the table a little further, some pixels with no reading)."""
    h, w = 240, 320
    yy, xx = np.mgrid[0:h, 0:w]
    disc = (xx - 160) ** 2 + (yy - 130) ** 2 <= radius ** 2
    frame = np.full((h, w, 3), 90, np.uint8)
    frame[disc] = (230, 200, 60)
    depth = np.where(disc, distance, distance + 0.2).astype(np.float32)
    depth[::7, ::5] = 0.0  # no reading
    return frame, depth


def test_object_distance_is_the_median_reading_under_the_mask():
    from visgrasp_lite.realtime.snapshot import object_distance

    depth = np.zeros((20, 20), np.float32)
    mask = np.zeros((20, 20), bool)
    mask[5:15, 5:15] = True
    depth[5:15, 5:15] = np.linspace(1.0, 1.2, 100).reshape(10, 10)
    depth[5, 5:10] = 0.0  # no reading: left out
    depth[0, 0] = 9.0  # outside the mask: ignored
    assert object_distance(depth, mask) == pytest.approx(np.median(depth[5:15, 5:15][depth[5:15, 5:15] > 0]))
    assert object_distance(np.zeros_like(depth), mask) is None  # no reading at all
    assert object_distance(depth, np.zeros_like(mask)) is None
    few = np.zeros_like(mask)
    few[10, 5:15] = True  # ten readings: just enough (min_readings=10); nine are too few
    assert object_distance(depth, few) == pytest.approx(np.median(depth[10, 5:15]))
    few[10, 5] = False
    assert object_distance(depth, few) is None and object_distance(depth, few, min_readings=9) is not None


def test_depth_rescale_keeps_an_object_s_apparent_size_at_any_distance():
    """The same disc seen from twice as far is half as wide in the frame; with the depth channel
    the snapshot shows it as wide as from the reference distance, without it half as wide."""
    near, d_near = _disc_frame(24, 1.0)
    far, d_far = _disc_frame(12, 2.0)
    pipe = SnapshotPipeline(out_size=64, scale=2.0, reference_depth=1.0)

    def width(res):
        cols = np.flatnonzero(res.image.any(axis=(0, 2)))
        return cols.max() - cols.min() + 1

    a, b = pipe(near, d_near), pipe(far, d_far)
    assert a.distance == pytest.approx(1.0, abs=1e-6) and b.distance == pytest.approx(2.0, abs=1e-6)
    assert b.scale == pytest.approx(a.scale / 2)
    assert width(b) == pytest.approx(width(a), abs=2)
    plain = SnapshotPipeline(out_size=64, scale=2.0)  # no reference distance: the depth is not used
    pa, pb = plain(near, d_near), plain(far, d_far)
    assert pb.distance is None and width(pb) == pytest.approx(width(pa) / 2, abs=2)
    assert pipe(far).scale == 2.0  # no depth channel: the nominal scale
    assert pipe.cut_out(far, b.mask, d_far).shape == (64, 64, 3)
    assert np.array_equal(pipe.cut_out(far, b.mask, d_far), b.image)  # the true-mask cut-out is scaled alike
    with pytest.raises(ValueError, match="depth channel"):
        pipe(near, d_near[:, :100])
    assert SnapshotPipeline.first_version(pipe).reference_depth == 0.0


def _table_scene(noise: float = 0.0, flat: bool = False, rows: tuple[int, int] = (55, 90)) -> tuple[np.ndarray, np.ndarray]:
    """A depth frame (m) of a table seen from above at a slant (a plane: linear in inverse depth),
    a wall across its top rows, nearer than the table behind it, and a box standing on the table
    in ``rows`` (its face at its foot's depth, so nearer than the table behind its top; ``flat``:
    a card lying on the table, at the table's depth); and the box's true mask."""
    h, w = 120, 160
    v, u = np.mgrid[0:h, 0:w]
    table = 1.0 / (0.8 + 0.003 * (v - h / 2) + 0.0002 * (u - w / 2))
    depth = table.copy()
    depth[v < 25] = table[25, 80] - 0.05  # the wall
    box = (v >= rows[0]) & (v < rows[1]) & (u >= 70) & (u < 95)
    if not flat:
        depth[box] = table[rows[1] - 1, 82] - 0.01
    rng = np.random.default_rng(0)
    depth = depth * (1 + rng.normal(0, noise, depth.shape))
    depth[rng.uniform(size=depth.shape) < 0.03] = 0.0  # no reading
    return depth.astype(np.float32), box


def test_table_plane_is_fitted_through_an_object_on_the_table():
    from visgrasp_lite.realtime.snapshot import table_plane

    depth, box = _table_scene(noise=0.01)  # the box's lower part is in the fitted half, not excluded
    a, b, c = table_plane(depth)
    assert a == pytest.approx(0.0002, abs=2e-5) and b == pytest.approx(0.003, abs=5e-5)
    assert c == pytest.approx(0.8 - 0.003 * 60 - 0.0002 * 80, abs=5e-3)
    a2, b2, c2 = table_plane(depth, exclude=box.astype(np.uint8))  # any mask type
    assert (a2, b2, c2) == pytest.approx((a, b, c), abs=1e-3)
    with pytest.raises(ValueError, match="too few"):
        table_plane(np.zeros_like(depth))


def test_depth_mask_gives_the_whole_object_from_part_of_it():
    """The edges gave only the box's top (say a cup's rim): the depth gives all of it, and not
    the table; a flat object gives None (the caller keeps its mask)."""
    from visgrasp_lite.realtime.snapshot import depth_mask, mask_iou

    depth, box = _table_scene(noise=0.01)
    rough = np.zeros_like(box)
    rough[55:65, 70:95] = True
    got = depth_mask(depth, rough, margin=0.02)
    assert got is not None and mask_iou(got, box) > 0.85 and mask_iou(rough, box) < 0.35
    as_bytes = depth_mask(depth, rough.astype(np.uint8) * 255, margin=0.02)  # any mask type
    assert as_bytes is not None and np.array_equal(as_bytes, got)
    card, cbox = _table_scene(noise=0.01, flat=True)
    assert depth_mask(card, cbox, margin=0.02) is None
    assert depth_mask(np.zeros_like(depth), rough) is None  # no reading under the mask
    # a rough mask four times the box (the box and the table round it): the depth finds the box,
    # under min_share (0.3) of the rough mask, so None unless the share allows it
    big = np.zeros_like(box)
    big[45:105, 52:112] = True
    small = depth_mask(depth, big, margin=0.02, pad=0.3, min_share=0.0)
    assert small is not None and mask_iou(small, box) > 0.85 and small.sum() < 0.3 * big.sum()
    assert depth_mask(depth, big, margin=0.02, pad=0.3) is None
    with pytest.raises(ValueError, match="depth channel"):
        depth_mask(depth[:, :100], rough)


def test_depth_mask_leaves_out_the_wall_behind_by_the_band():
    """A box whose top stands against the wall in the image: the wall is nearer than the table's
    plane too, and touches the box; only the band round the box's distance keeps it out."""
    from visgrasp_lite.realtime.snapshot import depth_mask, mask_iou

    depth, box = _table_scene(noise=0.005, rows=(15, 50))
    rough = np.zeros_like(box)
    rough[30:50, 70:95] = True
    wall = np.zeros_like(box)
    wall[:25] = True
    wall &= ~box
    narrow = depth_mask(depth, rough, margin=0.02, band=0.05)
    wide = depth_mask(depth, rough, margin=0.02, band=1.0)
    # (the 5 x 5 median filter may blur the box's outline into a pixel or two of the wall)
    assert narrow is not None and mask_iou(narrow, box) > 0.8 and (narrow & wall).sum() < 0.05 * box.sum()
    assert wide is not None and (wide & wall).sum() > box.sum()  # the wall taken for part of the object


def test_pipeline_reads_the_mask_from_depth_only_when_asked():
    from visgrasp_lite.realtime.snapshot import mask_iou

    frame, depth = _disc_frame(20, 1.0)
    truth = depth == 1.0
    truth |= (frame[..., 0] == 230)  # the disc, where the depth has no reading too
    plain = SnapshotPipeline(out_size=64)
    deep = SnapshotPipeline(out_size=64, depth_margin=0.02)
    got = deep(frame, depth)
    assert "depth mask" in got.stages and np.array_equal(got.stages["depth mask"] > 0, got.mask)
    assert mask_iou(got.mask, truth) > 0.9
    assert "depth mask" not in plain(frame, depth).stages and "depth mask" not in deep(frame).stages
    assert SnapshotPipeline.first_version(deep).depth_margin == 0.0


def test_mask_helpers_match_numpy():
    """``mask_box`` and ``apply_mask`` (OpenCV, for speed) give NumPy's results for any mask type;
    ``mask_iou`` is scikit-learn's Jaccard score (0 when both masks are empty)."""
    from sklearn.metrics import jaccard_score

    from visgrasp_lite.realtime.snapshot import apply_mask, mask_box, mask_iou

    rng = np.random.default_rng(5)
    for _ in range(200):
        m = np.zeros((int(rng.integers(1, 40)), int(rng.integers(1, 40))), bool)
        for _ in range(int(rng.integers(0, 4))):
            m[rng.integers(0, m.shape[0]), rng.integers(0, m.shape[1])] = True
        ys, xs = np.nonzero(m)
        want = None if not len(xs) else (xs.min(), ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1)
        assert mask_box(m) == want and mask_box(m.astype(np.float32) * 0.5) == want
        other = rng.uniform(size=m.shape) < rng.uniform(0, 0.3)
        assert mask_iou(m, other) == pytest.approx(jaccard_score(other.ravel(), m.ravel(), zero_division=0.0))
    assert mask_iou(np.zeros((3, 4), bool), np.zeros((3, 4), bool)) == 0.0
    frame = rng.integers(0, 256, (30, 40, 3)).astype(np.uint8)
    m = rng.uniform(size=(30, 40)) > 0.5
    for f in (frame, frame.astype(np.float32), frame[:, ::-1]):
        assert np.array_equal(apply_mask(f, m), f * m[..., None]) and apply_mask(f, m).dtype == f.dtype


def test_misaim_shifts_the_depth_channel_with_the_frame():
    from visgrasp_lite.realtime.user import misaim

    frame, depth = _disc_frame(20, 1.0)
    f1, d1 = misaim(frame, np.random.default_rng(3), depth)
    f2, none = misaim(frame, np.random.default_rng(3))
    assert np.array_equal(f1, f2) and none is None
    disc, gone = f1[..., 0] > 200, f1.sum(axis=2) == 0  # the disc moved, and the part shifted in from outside
    assert disc.sum() > 500 and gone.sum() > 1000
    assert np.all(d1[disc] <= 1.0) and np.all(d1[gone] == 0) and np.all(d1[~disc & ~gone] != 1.0)


def test_the_filled_stage_is_the_dilated_edges_with_their_holes_filled():
    """Fig 3.11's fill step: what the dilated edges enclose is object (scipy's hole filling)."""
    from scipy import ndimage

    frame, _ = _disc_frame(30, 1.0)
    res = SnapshotPipeline(out_size=64)(frame)
    dil, filled = res.stages["dilated"] > 0, res.stages["filled"] > 0
    np.testing.assert_array_equal(filled, ndimage.binary_fill_holes(dil))
    assert filled.sum() > 2 * dil.sum() and res.found and res.mask[130, 160]  # the disc's inside, not its outline


def test_unclosed_outline_is_filled_by_its_hull():
    frame = np.full((120, 160, 3), 120, np.uint8)
    frame[30:90, 60:100] = 200
    frame[30:90, 75:85] = 120  # a gap in the middle: two bars whose outlines join at top and bottom only
    frame[30:34, 60:100] = 200
    frame[86:90, 60:100] = 200
    res = SnapshotPipeline(out_size=64, open_outline=0.99)(frame)
    assert res.found and res.mask[60, 80]  # the gap inside the hull is kept


def test_hand_preshapes():
    assert PRESHAPES["palmar_wrist_pronated"].wrist_deg == 90 and PRESHAPES["palmar_wrist_neutral"].wrist_deg == 0
    f0, f1 = digit_flexion("pinch", 0.0), digit_flexion("pinch", 1.0)
    assert (f1 >= f0).all() and f1[0] > f0[0] and f0[2] == 1.0  # thumb closes; middle stays tucked
    assert (digit_flexion(None, 0.0) == 0).all()
    assert set(GRIPS5) <= set(PRESHAPES)


def test_preshapes_differ_where_a_person_would_see_it():
    """Closed, the grips put the thumb tip in different places and fold different fingers."""
    from visgrasp_lite.realtime.hand import digit_points

    def tip(g, digit):
        k = ("thumb", "index", "middle", "ring", "little").index(digit)
        return digit_points(digit, digit_flexion(g, 1.0)[k], PRESHAPES[g].thumb)[-1]

    # pinch: thumb and index tip to tip; lateral: the thumb is not at the index tip
    assert np.linalg.norm(tip("pinch", "thumb") - tip("pinch", "index")) < 0.3
    assert np.linalg.norm(tip("lateral", "thumb") - tip("lateral", "index")) > 0.4
    # pinch folds middle, ring and little; tripod uses the middle; palmar closes all round an object
    assert digit_flexion("pinch", 0.0)[2] == 1.0 and digit_flexion("tripod", 0.0)[2] < 0.5
    assert PRESHAPES["palmar_wrist_neutral"].holds > PRESHAPES["tripod"].holds > PRESHAPES["pinch"].holds
    shapes = {g: np.round(digit_flexion(g, 1.0), 2).tolist() + [PRESHAPES[g].wrist_deg, PRESHAPES[g].thumb]
              for g in GRIPS5}
    assert len({str(v) for v in shapes.values()}) == len(GRIPS5)  # no two grips alike


def test_widget_panel_drives_the_controller_headless():
    import matplotlib

    matplotlib.use("Agg")
    from visgrasp_lite.realtime.widgets import ControlPanel

    seen = []

    def classify_view():
        seen.append(1)
        return np.array([0.05, 0.8, 0.1, 0.05]), np.zeros((24, 32, 3), np.uint8)

    panel = ControlPanel(classify_view, seed=0)
    import matplotlib.pyplot as plt

    plt.close(panel.figure())  # before any command: an empty signal
    panel.flex.value, panel.ext.value, panel.hold.value = 0.0, 0.0, 1.0
    assert panel.on_step() == [] and panel.state.controller.state == "open"
    panel.flex.value, panel.hold.value = 1.0, 0.6
    assert "snapshot" in panel.on_step()
    assert panel.state.controller.state == "preshaped" and panel.state.controller.grip == 1 and seen
    assert "preshaped" in panel.log.value
    panel.flex.value, panel.ext.value, panel.hold.value = 0.0, 1.0, 3.6
    assert "reset" in panel.on_step() and panel.state.controller.state == "open"
    panel.on_reset()
    assert panel.state.controller.events == []
    events = panel.on_trial()
    assert events.count("snapshot") == 1 and "reset" in events
    plt.close(panel.figure())
    # driven from code, the panel leaves its output area alone; a reader's click makes it draw there
    assert panel.live is False and panel.out.outputs == ()
    panel.trial_button.click()
    assert panel.live is True and panel.state.controller.events


@pytest.fixture(scope="module")
def smoke_control(smoke):
    return smoke["control"]


def test_realtime_and_control_records(smoke, smoke_control):
    rec, out = smoke["realtime"]
    m = rec.metrics
    rows = out.artifacts["rows"]
    found = [r for r in rows if r["found"]]
    assert m["accuracy"] == pytest.approx(100 * np.mean([r["grip"] == r["pred"] for r in rows]))
    assert m["no_object_found"] == len(rows) - len(found)
    assert m["objects"] == 24 and m["novel_objects"] == 16
    assert m["frames"] == sum(v["no_object"] + sum(v["predictions"].values()) for v in m["per_object"].values())
    setup = out.artifacts["setup"]
    assert setup.novel and not setup.novel & setup.train_objects  # the network never trained on the novel objects
    assert set(setup.objects) - setup.novel <= setup.train_objects  # the seen ones it did
    c, cout = smoke_control
    for key in ("success_rate", "trial_time_s", "error_subtype_1", "error_subtype_2"):
        assert set(c.metrics[key]) == {str(b) for b in range(1, 7)}
    assert set(c.metrics["correction"]) == {"manual", "automatic", "none"}
    trials = cout.artifacts["manual"]
    assert len(trials) == 6 * 24
    assert all(t["t_snapshot"] <= t["t_preshape"] <= t["t_end"] for t in trials)
    assert all(t["corrections"] == 0 for t in trials if t["block"] < 6)
    b6 = [t for t in trials if t["block"] == 6]
    assert c.metrics["per_block"]["6"]["success_first_grasp"] == pytest.approx(100 * np.mean([t["first_correct"] for t in b6]))
    auto = cout.artifacts["automatic"]
    assert [t["first_grip"] for t in auto if t["block"] == 6] == [t["first_grip"] for t in b6]  # paired trials
    assert [t["final_grip"] for t in auto if t["block"] < 6] == [t["final_grip"] for t in trials if t["block"] < 6]
    trig = c.metrics["trigger"]["levels"]["0.9"]
    assert len(trig["shortest_ms"]) == 4 and trig["max"] < 300  # at the comfortable level shorter than 300 ms fires


def test_snapshot_ignores_a_horizon_that_crosses_the_frame():
    frame = np.full((120, 160, 3), 60, np.uint8)
    frame[:50] = 200  # a wall above a table: a long edge across the whole frame
    frame[70:90, 70:85] = (250, 250, 30)  # a small object on the table
    res = SnapshotPipeline(out_size=64)(frame)
    assert res.found and 60 <= res.bbox[0] <= 75 and res.bbox[2] < 40


def test_eq_3_1_is_the_mean_rectified_emg_of_the_last_500_ms_every_100_ms():
    """Eq 3.1 checked window by window on noise: each control value is alpha times the mean
    of the band-passed, rectified EMG over the 500 ms that end at its time, clipped at 1."""
    from visgrasp_lite.realtime.emg import FS

    rng = np.random.default_rng(0)
    emg = rng.normal(0, 1, (2, int(3 * FS)))
    rect = preprocess_emg(emg)
    t, c = control_signal(emg, alpha=np.array([0.5, 2.0]))
    w = int(round(0.5 * FS))
    assert np.allclose(np.diff(t), 0.1) and t[0] == pytest.approx(0.5)
    for k, alpha in enumerate((0.5, 2.0)):
        for j in (0, 7, len(t) - 1):
            end = int(round(t[j] * FS))
            assert c[k, j] == pytest.approx(min(1.0, alpha * rect[k, end - w:end].mean()), rel=1e-9)


def test_the_same_controller_takes_a_snapshot_in_each_of_two_trials():
    """After a reset the next flexion takes a new snapshot: the trigger re-arms once flexion ends."""
    c = make()
    first = run(c, [(0.8, 0.0, 0.3), (0.0, 0.0, 0.3), (0.0, 0.6, 3.1), (0.0, 0.0, 0.3)])
    second = run(c, [(0.8, 0.0, 0.3)])
    assert first.count("snapshot") == 1 and "reset" in first and second == ["snapshot"]


def test_protocol_summary_keeps_seen_and_novel_objects_apart():
    from visgrasp_lite.realtime.user import summarise

    def trial(novel, success, first, subtype=0):
        return {"block": 1, "success": success, "subtype": subtype, "correct": success, "grip": 0,
                "first_correct": first, "t_end": 5.0, "t_snapshot": 1.0, "t_preshape": 1.5, "novel": novel,
                "corrections": 0}

    s = summarise([trial(False, True, True), trial(False, True, False), trial(True, False, False, 1)])["per_block"]["1"]
    assert (s["success_seen"], s["success_unseen"]) == (100.0, 0.0)
    assert s["success_seen_first"] == 50.0 and s["success_first_grasp"] == pytest.approx(100 / 3)
    assert s["success_rate"] == pytest.approx(200 / 3) and s["error_subtype_1"] == pytest.approx(100 / 3)

