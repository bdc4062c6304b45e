"""The muscles of the control loop (thesis 3.4.7, 3.4.8): a two-channel surface-EMG simulator,
the thesis's EMG processing (Eq 3.1) and threshold calibration.

Muscle activations in [0, 1] (0 rest, 1 the comfortable contraction level, about 10 to 15 % of
the maximum voluntary contraction) drive band-limited noise whose amplitude follows them, as
surface EMG does.  Processing follows 3.4.7: band-pass 20 to 450 Hz, sampled at 2 kHz,
rectified, a 500 ms rectangular window every 100 ms, normalised by the comfortable level.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy import signal

FS = 2000.0  # Hz, Trigno sampling rate
WINDOW_S = 0.5  # Eq 3.1: 500 ms rectangular window
STEP_S = 0.1  # a control value every 100 ms
CHANNELS = ("flexor", "extensor")
# standard deviation of unit white noise after the simulator's 30-300 Hz band-pass at 2 kHz
# (measured on 2 million samples: 0.523), a constant, so that the
# amplitude of a sample does not depend on how long the simulated signal is
NOISE_STD = 0.523


@functools.lru_cache(maxsize=8)
def _butter_bandpass(low: float, high: float, fs: float) -> np.ndarray:
    return signal.butter(4, [low, high], btype="bandpass", fs=fs, output="sos")


def bandpass(low: float, high: float, fs: float) -> np.ndarray:
    """The 4th-order Butterworth band-pass ``low``-``high`` Hz at ``fs`` as second-order
    sections: designed once per process (the simulated user filters thousands of signals with
    the same two designs), a fresh copy for every caller."""
    return _butter_bandpass(float(low), float(high), float(fs)).copy()


@dataclass
class EMGSimulator:
    """Two surface-EMG channels (wrist flexor, extensor) from muscle activations.

    Each channel is Gaussian noise band-limited to 30-300 Hz (the bulk of surface EMG power),
    scaled by ``rest + gain * activation``; ``crosstalk`` mixes a fraction of each channel
    into the other; ``fatigue`` (per second of activity) lowers the amplitude over a trial;
    ``electrode_shift`` multiplies a channel's gain (a displaced electrode).  Each channel's
    noise comes from its own random stream, so the first seconds of a longer simulation are the
    same as those of a shorter one (a signal can be extended as a trial goes on)."""

    fs: float = FS
    gain: tuple[float, float] = (1.0, 0.8)  # mV at the comfortable level
    rest: float = 0.03
    crosstalk: float = 0.08
    fatigue: float = 0.0
    electrode_shift: tuple[float, float] = (1.0, 1.0)
    seed: int = 0

    def simulate(self, activation: np.ndarray) -> np.ndarray:
        """Raw EMG (2, n) in mV for activations (2, n) sampled at ``fs``."""
        a = np.clip(np.asarray(activation, float), 0, None)
        if a.ndim != 2 or a.shape[0] != 2:
            raise ValueError(f"activation must be (2, n) for flexor and extensor, got {a.shape}")
        sos = bandpass(30.0, 300.0, float(self.fs))
        white = np.stack([np.random.default_rng([self.seed, k]).normal(size=a.shape[1]) for k in range(2)])
        noise = signal.sosfilt(sos, white, axis=1) / NOISE_STD
        effort = np.cumsum(a, axis=1) / self.fs
        fatigue = 1.0 / (1.0 + self.fatigue * effort)
        g = np.asarray(self.gain)[:, None] * np.asarray(self.electrode_shift)[:, None]
        amp = (self.rest + g * a) * fatigue
        emg = noise * amp
        mixed = emg + self.crosstalk * emg[::-1]
        return mixed


def activation_profile(events: list[tuple[str, float, float, float]], duration: float, fs: float = FS) -> np.ndarray:
    """Activations (2, n) from ``(channel, start_s, stop_s, level)`` events, with 50 ms ramps."""
    n = int(round(duration * fs))
    t = np.arange(n) / fs
    a = np.zeros((2, n))
    for ch, start, stop, level in events:
        k = CHANNELS.index(ch)
        ramp = 0.05
        up = np.clip((t - start) / ramp, 0, 1)
        down = np.clip((stop - t) / ramp, 0, 1)
        a[k] = np.maximum(a[k], level * np.minimum(up, down))
    return a


def preprocess_emg(emg: np.ndarray, fs: float = FS) -> np.ndarray:
    """Band-pass 20-450 Hz (4th-order Butterworth, causal as in real time) and rectify."""
    return np.abs(signal.sosfilt(bandpass(20.0, 450.0, float(fs)), np.asarray(emg, float), axis=-1))


def control_signal(emg: np.ndarray, alpha: np.ndarray | float = 1.0, fs: float = FS,
                   window_s: float = WINDOW_S, step_s: float = STEP_S) -> tuple[np.ndarray, np.ndarray]:
    """Eq 3.1: ``c_k = alpha_k * mean |EMG_k|`` over the last 500 ms, every 100 ms, clipped
    to [0, 1].  Returns the times (s) and the control values (2, m).  (The mean is Eq 3.1's
    sum divided by the window length, folded into ``alpha``.)"""
    rect = preprocess_emg(emg, fs)
    w, s = int(round(window_s * fs)), int(round(step_s * fs))
    csum = np.concatenate([np.zeros((rect.shape[0], 1)), np.cumsum(rect, axis=1)], axis=1)
    ends = np.arange(w, rect.shape[1] + 1, s)
    means = (csum[:, ends] - csum[:, ends - w]) / w
    c = np.clip(np.asarray(alpha, float).reshape(-1, 1) * means, 0, 1)
    return ends / fs, c


@dataclass
class Calibration:
    """Per-channel normalisation ``alpha`` (1 / comfortable level) and thresholds in [0, 1]."""

    alpha: np.ndarray
    thresholds: np.ndarray

    @classmethod
    def from_block(cls, sim: EMGSimulator, rest_s: float = 3.0, contract_s: float = 3.0,
                   threshold_fraction: float = 0.3, fs: float = FS) -> "Calibration":
        """Rest, then a comfortable contraction of each muscle in turn, as in 3.4.8: alpha puts
        the contraction at 1, each threshold sits ``threshold_fraction`` of the way from rest to it."""
        total = rest_s + 2 * contract_s + 1.0
        events = [("flexor", rest_s, rest_s + contract_s, 1.0),
                  ("extensor", rest_s + contract_s + 0.5, rest_s + 2 * contract_s + 0.5, 1.0)]
        emg = sim.simulate(activation_profile(events, total, fs))
        t, c = control_signal(emg, 1.0, fs)
        rest = c[:, (t > 0.6) & (t < rest_s)].mean(axis=1)
        level = np.array([c[0, (t > rest_s + 0.7) & (t < rest_s + contract_s)].mean(),
                          c[1, (t > rest_s + contract_s + 1.2) & (t < rest_s + 2 * contract_s + 0.5)].mean()])
        alpha = 1.0 / level
        thresholds = np.clip(alpha * (rest + threshold_fraction * (level - rest)), 0.05, 0.95)
        return cls(alpha=alpha, thresholds=thresholds)
