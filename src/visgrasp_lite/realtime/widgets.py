"""An interactive panel (ipywidgets) for the control loop: the reader drives the two muscles
and watches raw EMG, control signals against thresholds, the snapshot, the grip
probabilities and the hand.  Every callback is a plain method, so tests can drive it."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..data.labels import GRIPS4, SHORT
from .controller import ControllerConfig, MuscleLoop, new_loop
from .emg import FS, Calibration, EMGSimulator
from .hand import draw_hand


class ControlPanel:
    """The widget panel.  ``classify_view()`` returns (probabilities, snapshot image) for a new snapshot."""

    def __init__(self, classify_view, seed: int = 0, error_correction: bool = True):
        import ipywidgets as w

        self.classify_view = classify_view
        self.last_snapshot = None
        emg = EMGSimulator(seed=seed)
        calib = Calibration.from_block(emg)

        def classify():
            p, img = self.classify_view()
            self.last_snapshot = img
            return p

        self.state: MuscleLoop = new_loop(calib, emg, ControllerConfig(error_correction=error_correction), classify)
        self.flex = w.FloatSlider(0.0, min=0, max=1.2, step=0.05, description="flexor")
        self.ext = w.FloatSlider(0.0, min=0, max=1.2, step=0.05, description="extensor")
        self.hold = w.FloatSlider(0.5, min=0.1, max=3.5, step=0.1, description="hold (s)")
        self.step_button = w.Button(description="hold muscles", button_style="primary")
        self.trial_button = w.Button(description="play a scripted trial")
        self.reset_button = w.Button(description="start over")
        self.log = w.HTML()
        self.out = w.Output()
        self.step_button.on_click(lambda _: self.on_step())
        self.trial_button.on_click(lambda _: self.on_trial())
        self.reset_button.on_click(lambda _: self.on_reset())
        self.widget = w.VBox([w.HBox([self.flex, self.ext, self.hold]),
                              w.HBox([self.step_button, self.trial_button, self.reset_button]), self.log, self.out])

    def on_step(self) -> list[str]:
        events = [e for _, e in self.state.hold(self.flex.value, self.ext.value, self.hold.value)]
        self.refresh(events)
        return events

    def on_trial(self) -> list[str]:
        """Rest, a short flexion (snapshot), wait, close proportionally, a long extension (reset)."""
        events = []
        for f, e, s in ((0.0, 0.0, 1.0), (0.9, 0.0, 0.5), (0.0, 0.0, 1.5), (0.7, 0.0, 1.2), (0.0, 0.0, 1.0), (0.0, 0.9, 3.4)):
            events += [ev for _, ev in self.state.hold(f, e, s)]
        self.refresh(events)
        return events

    def on_reset(self) -> None:
        c = self.state.controller
        self.state = new_loop(self.state.calib, self.state.emg, c.config, c.classify)
        self.last_snapshot = None
        self.refresh([])

    def figure(self):
        raw, times, c = self.state.signals() if self.state.chunks else (np.zeros((2, int(FS))), np.zeros(0), np.zeros((2, 0)))
        ctrl = self.state.controller
        fig = plt.figure(figsize=(11, 5.2))
        g = fig.add_gridspec(2, 4)
        t_raw = np.arange(raw.shape[1]) / FS
        ax = fig.add_subplot(g[0, :2])
        ax.plot(t_raw, raw[0], lw=0.3, label="flexor"); ax.plot(t_raw, raw[1] - 2.5, lw=0.3, label="extensor (offset)")
        ax.set_title("raw EMG (mV)", fontsize=9); ax.set_yticks([]); ax.legend(fontsize=7, loc="upper right")
        ax = fig.add_subplot(g[1, :2])
        for k, (name, col) in enumerate((("flexor", "tab:blue"), ("extensor", "tab:orange"))):
            ax.plot(times, c[k], color=col, label=name)
            ax.axhline(self.state.calib.thresholds[k], color=col, ls="--", lw=0.8)
        for t, e in ctrl.events:
            ax.axvline(t, color="k", lw=0.6, alpha=0.5); ax.text(t, 1.02, e, fontsize=7, rotation=90, va="bottom")
        ax.set_ylim(0, 1.05); ax.set_xlabel("time (s)"); ax.set_title("control signals (Eq 3.1) and thresholds", fontsize=9)
        ax = fig.add_subplot(g[0, 2])
        if self.last_snapshot is not None:
            ax.imshow(self.last_snapshot)
        ax.set_title("snapshot", fontsize=9); ax.axis("off")
        ax = fig.add_subplot(g[1, 2])
        probs = ctrl.probs if ctrl.probs is not None else np.zeros(len(GRIPS4))
        ax.barh([SHORT[gr] for gr in GRIPS4], probs, color=["tab:green" if i == ctrl.grip else "tab:gray" for i in range(4)])
        ax.set_xlim(0, 1); ax.set_title("grip probabilities", fontsize=9)
        ax = fig.add_subplot(g[:, 3])
        draw_hand(ax, GRIPS4[ctrl.grip] if ctrl.grip is not None else None, ctrl.closure)
        fig.tight_layout()
        return fig

    def refresh(self, events: list[str]) -> None:
        ctrl = self.state.controller
        grip = SHORT[GRIPS4[ctrl.grip]] if ctrl.grip is not None else "none"
        self.log.value = (f"<b>state</b> {ctrl.state} &nbsp; <b>grip</b> {grip} &nbsp; <b>closure</b> {ctrl.closure:.0%}"
                          f" &nbsp; <b>events</b> {', '.join(events) or '-'}")
        self.out.clear_output(wait=True)
        with self.out:
            fig = self.figure()
            plt.show()
            plt.close(fig)
