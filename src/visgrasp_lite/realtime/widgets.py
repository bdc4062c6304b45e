"""An interactive panel (ipywidgets) for the control loop: the reader picks an object, drives
the two muscles and watches raw EMG, control signals against thresholds, the webcam frame, its
segmentation, the network's crop, the grip probabilities and the hand, whose preshape can be
played from open to closed.  Every callback is a plain method, so tests can drive it, and
:meth:`ControlPanel.figure` is the static picture of the panel for the HTML book."""

from __future__ import annotations

from typing import Callable

import matplotlib.pyplot as plt
import numpy as np

from ..data.labels import GRIPS4, SHORT
from .controller import ControllerConfig, MuscleLoop, new_loop
from .emg import FS, Calibration, EMGSimulator
from .hand import draw_hand


class ControlPanel:
    """The widget panel.

    ``classify_view()`` returns, for a new snapshot, either ``(probabilities, image)`` or
    ``(probabilities, frame, snapshot)`` where ``snapshot`` is the pipeline's
    :class:`~visgrasp_lite.realtime.snapshot.SnapshotResult` (then the panel shows the frame,
    the kept mask and the crop).  ``objects`` (name -> anything) fills the object chooser;
    ``on_object(name)`` is called when the reader picks one.  ``classes`` names the grips.

    The panel draws into its output area only after a reader's action (a button, slider or
    the object chooser): a chapter that drives it from code shows :meth:`figure` itself.  An
    output area written while a headless executor (nbclient, nbmake) runs the cell can leave
    the executor waiting for ever for the cell's reply (nbclient issue 312)."""

    def __init__(self, classify_view: Callable[[], tuple], seed: int = 0, error_correction: bool = True,
                 classes: tuple[str, ...] = GRIPS4, objects: dict[str, object] | None = None,
                 on_object: Callable[[str], None] | None = None):
        import ipywidgets as w

        self.classify_view = classify_view
        self.classes = tuple(classes)
        self.last_snapshot = None
        self.last_frame = None
        self.last_snap = None
        self.shown_closure: float | None = None  # the preshape animation's closure (None: the controller's)
        self.live = False  # True once a reader has used the panel: then it draws into its output area
        emg = EMGSimulator(seed=seed)
        calib = Calibration.from_block(emg)

        def classify():
            out = self.classify_view()
            if len(out) == 3:
                p, self.last_frame, self.last_snap = out
                self.last_snapshot = self.last_snap.image if self.last_snap is not None and self.last_snap.found else None
            else:
                p, self.last_snapshot = out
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
        self.step_button.on_click(lambda _: self._by_reader(self.on_step))
        self.trial_button.on_click(lambda _: self._by_reader(self.on_trial))
        self.reset_button.on_click(lambda _: self._by_reader(self.on_reset))
        # the preshape, played from open (0) to the grip's closed posture (10)
        self.play = w.Play(value=0, min=0, max=10, step=1, interval=150, description="preshape")
        self.closure_slider = w.IntSlider(0, min=0, max=10, description="preshape")
        w.jslink((self.play, "value"), (self.closure_slider, "value"))
        self.closure_slider.observe(lambda ch: self._by_reader(self.on_closure, ch["new"] / 10), names="value")
        rows = [w.HBox([self.flex, self.ext, self.hold]),
                w.HBox([self.step_button, self.trial_button, self.reset_button]),
                w.HBox([self.play, self.closure_slider])]
        self.on_object = on_object
        if objects:
            self.object_choice = w.Dropdown(options=list(objects), description="object")
            self.object_choice.observe(lambda ch: self._by_reader(self.choose, ch["new"]), names="value")
            rows.insert(0, self.object_choice)
        self.widget = w.VBox(rows + [self.log, self.out])

    def _by_reader(self, action: Callable, *args):
        """Run ``action`` for a reader's click or slide: from now on the panel draws itself."""
        self.live = True
        return action(*args)

    def on_step(self) -> list[str]:
        self.shown_closure = None  # the hand follows the controller again
        events = [e for _, e in self.state.hold(self.flex.value, self.ext.value, self.hold.value)]
        self.refresh(events)
        return events

    def on_trial(self, reset: bool = True) -> list[str]:
        """Rest, a short flexion (snapshot), wait, close proportionally, and (``reset``) a long
        extension that opens the hand and resets the grip."""
        self.shown_closure = None
        events = []
        steps = ((0.0, 0.0, 1.0), (0.9, 0.0, 0.5), (0.0, 0.0, 1.5), (0.7, 0.0, 1.2), (0.0, 0.0, 1.0))
        for f, e, s in steps + (((0.0, 0.9, 3.4),) if reset else ()):
            events += [ev for _, ev in self.state.hold(f, e, s)]
        self.refresh(events)
        return events

    def choose(self, name: str) -> None:
        """The reader picked an object: the next snapshots are of it."""
        if self.on_object is not None:
            self.on_object(name)
        self.refresh([f"object {name}"])

    def on_closure(self, closure: float) -> None:
        """Show the hand's present grip at ``closure`` (the preshape animation)."""
        self.shown_closure = float(closure)
        self.refresh([])

    def on_reset(self) -> None:
        c = self.state.controller
        self.state = new_loop(self.state.calib, self.state.emg, c.config, c.classify)
        self.last_snapshot = self.last_frame = self.last_snap = None
        self.shown_closure = None
        self.refresh([])

    def figure(self):
        """The panel as one figure: EMG and control signals, the frame, the kept mask, the crop,
        the grip probabilities and the hand."""
        raw, times, c = self.state.signals() if self.state.chunks else (np.zeros((2, int(FS))), np.zeros(0), np.zeros((2, 0)))
        ctrl = self.state.controller
        fig = plt.figure(figsize=(13, 5.4))
        g = fig.add_gridspec(2, 5)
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
        panels = [("webcam frame", self.last_frame), ("segmentation (kept blob)",
                   None if self.last_snap is None or self.last_snap.mask is None else self.last_snap.mask),
                  ("crop for the network", self.last_snapshot)]
        if self.last_frame is None:
            panels = [("snapshot", self.last_snapshot)]
        for k, (name, img) in enumerate(panels):
            ax = fig.add_subplot(g[k // 2, 2 + k % 2]) if len(panels) > 1 else fig.add_subplot(g[0, 2])
            if img is not None:
                ax.imshow(img, cmap="gray" if img.ndim == 2 else None)
            ax.set_title(name, fontsize=9); ax.axis("off")
        ax = fig.add_subplot(g[1, 3] if len(panels) > 1 else g[1, 2])
        probs = ctrl.probs if ctrl.probs is not None else np.zeros(len(self.classes))
        ax.barh([SHORT[gr] for gr in self.classes], probs,
                color=["tab:green" if i == ctrl.grip else "tab:gray" for i in range(len(self.classes))])
        ax.set_xlim(0, 1); ax.set_title("grip probabilities", fontsize=9)
        ax = fig.add_subplot(g[:, 4])
        closure = ctrl.closure if self.shown_closure is None else self.shown_closure
        draw_hand(ax, self.classes[ctrl.grip] if ctrl.grip is not None else None, closure)
        fig.tight_layout()
        return fig

    def preshape_strip(self, grip: str, steps: int = 5):
        """A static strip of ``grip``'s preshape from open to closed (the animation, for print)."""
        fig, axes = plt.subplots(1, steps, figsize=(2.2 * steps, 2.6))
        for ax, cl in zip(axes, np.linspace(0, 1, steps)):
            draw_hand(ax, grip, float(cl), title=f"{SHORT[grip]}, closure {cl:.0%}")
        fig.tight_layout()
        return fig

    def refresh(self, events: list[str]) -> None:
        ctrl = self.state.controller
        grip = SHORT[self.classes[ctrl.grip]] if ctrl.grip is not None else "none"
        self.log.value = (f"<b>state</b> {ctrl.state} &nbsp; <b>grip</b> {grip} &nbsp; <b>closure</b> {ctrl.closure:.0%}"
                          f" &nbsp; <b>events</b> {', '.join(events) or '-'}")
        if not self.live:  # driven from code: the caller shows figure()
            return
        self.out.clear_output(wait=True)
        with self.out:
            fig = self.figure()
            plt.show()
            plt.close(fig)
