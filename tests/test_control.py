import numpy as np
import pytest

from visgrasp_lite.control import (Calibration, Controller, ControllerConfig, EMGSimulator, activation_profile,
                                   control_signal)
from visgrasp_lite.hand import PRESHAPES, digit_flexion
from visgrasp_lite.snapshot import SnapshotPipeline

DT = 0.01


def drive(ctrl, segments):
    """segments: (flex, ext, seconds) held constant; returns the events."""
    for f, e, secs in segments:
        for _ in range(int(round(secs / DT))):
            ctrl.update(f, e, DT)
    return [e for _, e in ctrl.events]


def make(**cfg):
    probs = np.array([0.1, 0.2, 0.6, 0.1])
    return Controller((0.3, 0.3), ControllerConfig(**cfg), classify=lambda: probs)


def test_short_flexion_triggers_only_after_300_ms():
    c = make()
    assert drive(c, [(0.8, 0.0, 0.25), (0.0, 0.0, 1.0)]) == []
    assert c.state == "open"
    assert drive(c, [(0.8, 0.0, 0.35)]) == ["snapshot"]
    assert c.state == "preshaped" and c.grip == 2


def test_co_contraction_does_not_trigger():
    c = make()
    assert drive(c, [(0.8, 0.8, 1.0)]) == []
    assert c.state == "open"


def test_proportional_closing_and_long_extension_reset():
    c = make()
    drive(c, [(0.8, 0.0, 0.35), (0.0, 0.0, 0.2)])
    drive(c, [(0.8, 0.0, 0.5)])
    closed = c.closure
    assert closed > 0
    drive(c, [(0.0, 0.6, 1.0)])
    assert 0 <= c.closure < closed  # extension opens proportionally
    drive(c, [(0.0, 0.6, 2.1)])
    assert c.state == "open" and c.closure == 0 and "reset" in [e for _, e in c.events]


def test_error_correction_takes_a_new_snapshot():
    calls = []

    def classify():
        calls.append(1)
        return np.array([0.7, 0.2, 0.05, 0.05]) if len(calls) == 1 else np.array([0.1, 0.1, 0.7, 0.1])

    c = Controller((0.3, 0.3), ControllerConfig(error_correction=True), classify=classify)
    drive(c, [(0.8, 0.0, 0.35), (0.0, 0.0, 0.5)])
    assert c.grip == 0
    drive(c, [(0.8, 0.0, 1.9)])
    assert c.grip == 0  # not yet two seconds
    drive(c, [(0.0, 0.0, 0.3), (0.8, 0.0, 2.05)])
    assert "correction" in [e for _, e in c.events] and c.grip == 2 and len(calls) == 2
    off = Controller((0.3, 0.3), ControllerConfig(error_correction=False), classify=classify)
    drive(off, [(0.8, 0.0, 0.35), (0.0, 0.0, 0.2), (0.8, 0.0, 2.5)])
    assert "correction" not in [e for _, e in off.events]


def test_automatic_correction_takes_the_second_most_probable_grip():
    c = make(error_correction=True, automatic_correction=True)
    drive(c, [(0.8, 0.0, 0.35), (0.0, 0.0, 0.3), (0.8, 0.0, 2.05)])
    assert c.grip == 1  # probabilities 0.1, 0.2, 0.6, 0.1: second best is grip 1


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
    tired = EMGSimulator(seed=1, fatigue=2.0).simulate(act)
    assert np.abs(tired[0, -2000:]).mean() < np.abs(sim.simulate(act)[0, -2000:]).mean() * 1.5
    with pytest.raises(ValueError):
        sim.simulate(np.zeros((3, 10)))


def test_snapshot_pipeline_finds_the_largest_blob_and_reports_empty_frames():
    frame = np.full((120, 160, 3), 90, np.uint8)
    frame[40:90, 60:100] = (200, 30, 30)  # the object
    frame[5:12, 5:12] = (20, 200, 20)  # a small distractor
    res = SnapshotPipeline(out_size=64)(frame)
    assert res.found and res.bbox[0] in range(55, 65)
    assert set(res.stages) >= {"grey", "edges", "dilated", "filled", "eroded", "masked", "recentred"}
    assert res.image.shape == (64, 64, 3)
    rows = np.flatnonzero(res.image.any(axis=(1, 2)))
    assert rows.max() == pytest.approx(0.73 * 64, abs=3)  # the object's bottom sits at the lower centre
    empty = SnapshotPipeline()(np.full((120, 160, 3), 90, np.uint8))
    assert not empty.found and "no edges" in empty.reason
    with pytest.raises(ValueError):
        SnapshotPipeline()(np.zeros((10, 10), np.uint8))


def test_hand_preshapes():
    assert PRESHAPES["palmar_wrist_pronated"].wrist_deg == 90 and PRESHAPES["palmar_wrist_neutral"].wrist_deg == 0
    f0, f1 = digit_flexion("pinch", 0.0), digit_flexion("pinch", 1.0)
    assert (f1 >= f0).all() and f1[0] == 1.0 and f0[2] == 1.0  # thumb closes; middle stays tucked
    assert (digit_flexion(None, 0.0) == 0).all()


def test_widget_panel_drives_the_controller_headless():
    import matplotlib

    matplotlib.use("Agg")
    from visgrasp_lite.widgets import ControlPanel

    seen = []

    def classify_view():
        seen.append(1)
        return np.array([0.05, 0.8, 0.1, 0.05]), np.zeros((24, 32, 3), np.uint8)

    panel = ControlPanel(classify_view, seed=0)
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
    import matplotlib.pyplot as plt

    plt.close(panel.figure())


@pytest.fixture(scope="module")
def smoke_control():
    from visgrasp_lite import experiments
    from visgrasp_lite.config import get_config

    return experiments.run("control", config=get_config("smoke"), progress=False, save=False)


def test_realtime_and_control_records(smoke_control):
    from visgrasp_lite import experiments
    from visgrasp_lite.config import get_config

    rec, out = experiments.run("realtime", config=get_config("smoke"), progress=False, save=False)
    m = rec.metrics
    assert 0 <= m["accuracy"] <= 100 and m["latency_ms"]["preprocess"] > 0 and m["latency_ms"]["classify"] > 0
    assert m["objects"] == 24 and m["novel_objects"] == 16 and m["frames"] == sum(v["no_object"] + sum(v["predictions"].values()) for v in m["per_object"].values())
    setup = out.artifacts["setup"]
    assert setup.novel and not setup.novel & setup.train_objects  # the network never trained on the novel objects
    assert set(setup.objects) - setup.novel <= setup.train_objects  # the seen ones it did
    c, cout = smoke_control
    for key in ("success_rate", "trial_time_s", "error_subtype_1", "error_subtype_2"):
        assert set(c.metrics[key]) == {str(b) for b in range(1, 7)}
    assert set(c.metrics["correction"]) == {"manual", "automatic"}
    trials = cout.artifacts["manual"]
    assert len(trials) == 6 * 24
    assert all(t["t_snapshot"] <= t["t_preshape"] <= t["t_end"] for t in trials)
    assert all(t["corrections"] == 0 for t in trials if t["block"] < 6)


def test_snapshot_ignores_a_horizon_that_crosses_the_frame():
    frame = np.full((120, 160, 3), 60, np.uint8)
    frame[:50] = 200  # a wall above a table: a long edge across the whole frame
    frame[70:90, 70:85] = (250, 250, 30)  # a small object on the table
    res = SnapshotPipeline(out_size=64)(frame)
    assert res.found and 60 <= res.bbox[0] <= 75 and res.bbox[2] < 40
