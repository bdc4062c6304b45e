"""A simulated i-limb-like hand: five proportional digits and a wrist rotator, drawn with matplotlib.

Each grip is a preshape: how far each digit is flexed before the user closes the hand, which
digits close with the user's command, where the thumb sits (opposed to the fingertips, or
along the side of the index for the lateral grip) and the wrist angle (pronated: the palm
turned down by 90 degrees).  Closing moves the active digits from their preshape towards the
grip's closed posture.  :func:`draw_hand` draws the hand from its radial (thumb) side, the
view in which the grips differ most:

* pinch: thumb and index tip to tip, the other fingers folded into the palm;
* tripod: the thumb against the index and middle fingertips, ring and little folded;
* palmar (neutral): every digit wrapped round a cylinder, thumb up;
* palmar (pronated): the same with the wrist turned palm-down;
* lateral (beyond the thesis): the fingers curled, the thumb pressing on the side of the index.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DIGITS = ("thumb", "index", "middle", "ring", "little")


@dataclass(frozen=True)
class Preshape:
    flexion: tuple[float, float, float, float, float]  # per digit, 0 open .. 1 closed, before closing
    active: tuple[bool, bool, bool, bool, bool]  # digits that close with the user's command
    wrist_deg: float = 0.0  # wrist rotator: 0 neutral, 90 pronated
    closed: tuple[float, float, float, float, float] = (1.0,) * 5  # flexion at full closure
    thumb: str = "opposed"  # "opposed" (towards the fingertips) or "lateral" (onto the index's side)
    holds: float = 0.0  # diameter (in finger lengths) of the object drawn in the grip; 0: none


PRESHAPES = {
    "pinch": Preshape((0.3, 0.25, 1.0, 1.0, 1.0), (True, True, False, False, False), closed=(0.55, 0.55, 1.0, 1.0, 1.0),
                      holds=0.08),
    "tripod": Preshape((0.3, 0.25, 0.25, 1.0, 1.0), (True, True, True, False, False), closed=(0.55, 0.5, 0.5, 1.0, 1.0),
                       holds=0.3),
    "palmar_wrist_neutral": Preshape((0.15, 0.15, 0.15, 0.15, 0.15), (True,) * 5, 0.0, closed=(0.5, 0.62, 0.62, 0.62, 0.62),
                                     holds=1.0),
    "palmar_wrist_pronated": Preshape((0.15, 0.15, 0.15, 0.15, 0.15), (True,) * 5, 90.0,
                                      closed=(0.5, 0.62, 0.62, 0.62, 0.62), holds=1.0),
    "lateral": Preshape((0.0, 0.75, 0.85, 0.9, 0.95), (True, False, False, False, False), closed=(0.7, 0.75, 0.85, 0.9, 0.95),
                        thumb="lateral", holds=0.05),
    "open": Preshape((0.0,) * 5, (True,) * 5, 0.0),
}


def digit_flexion(grip: str | None, closure: float) -> np.ndarray:
    """Flexion of the five digits for ``grip`` (None: open hand) at ``closure`` in [0, 1]."""
    p = PRESHAPES[grip or "open"]
    f = np.array(p.flexion, float)
    act = np.array(p.active)
    target = np.array(p.closed, float)
    f[act] = f[act] + (target[act] - f[act]) * float(np.clip(closure, 0, 1))
    return f


# Radial-side view: the palm faces +x, the fingers point up (+y) and flex towards +x.
_FINGER_BASE = {"index": (0.0, 1.0), "middle": (0.08, 1.05), "ring": (0.16, 1.0), "little": (0.24, 0.9)}
_LENGTHS = {"thumb": (0.55, 0.42, 0.35), "index": (0.62, 0.4, 0.3), "middle": (0.68, 0.44, 0.32),
            "ring": (0.64, 0.4, 0.3), "little": (0.5, 0.32, 0.26)}
_SHADES = {"thumb": "#b89a80", "index": "#d8c3ad", "middle": "#cdb79f", "ring": "#c2ab92", "little": "#b7a086"}


def digit_points(digit: str, flexion: float, thumb: str = "opposed") -> np.ndarray:
    """The joints of one digit (4, 2) in the radial-side view at ``flexion`` in [0, 1]."""
    lengths = _LENGTHS[digit]
    if digit == "thumb":
        if thumb == "lateral":  # adducted: up along the palm, its pad onto the side of the curled index
            base, heading, bends, sign = np.array([0.35, 0.25]), np.deg2rad(75 - 35 * flexion), (0.15, 0.2, 0.2), 1.0
        else:  # opposed: swings from beside the palm towards the fingertips
            base, heading, bends, sign = np.array([0.35, 0.25]), np.deg2rad(75 - 28 * flexion), (0.1, 0.15, 0.15), -1.0
    else:
        base, heading, bends, sign = np.array(_FINGER_BASE[digit]), np.deg2rad(90.0), (0.9, 1.0, 0.7), -1.0
    pts = [base]
    for seg, b in zip(lengths, bends):
        heading = heading + sign * b * flexion * np.deg2rad(90)
        pts.append(pts[-1] + seg * np.array([np.cos(heading), np.sin(heading)]))
    return np.array(pts)


def draw_hand(ax, grip: str | None, closure: float = 0.0, title: str | None = None) -> None:
    """Draw the hand from its thumb side: forearm and wrist rotator, palm, the four fingers
    (the nearer darker), the thumb, and the object the grip holds when closed."""
    import matplotlib.patches as mpatches
    import matplotlib.transforms as mtransforms

    p = PRESHAPES[grip or "open"]
    f = digit_flexion(grip, closure)
    ax.clear()
    turn = mtransforms.Affine2D().rotate_deg_around(0.15, -0.6, -p.wrist_deg) + ax.transData
    ax.add_patch(mpatches.Rectangle((-0.25, -1.6), 0.75, 0.9, fc="#8d99a6", ec="#4d5966", transform=ax.transData))
    ax.add_patch(mpatches.Circle((0.125, -0.7), 0.22 if p.wrist_deg else 0.16, fc="#5b6b7b", ec="#2d3844",
                                 transform=ax.transData))
    ax.add_patch(mpatches.FancyBboxPatch((-0.15, -0.55), 0.55, 1.5, boxstyle="round,pad=0.08", fc="#c9b8a6",
                                         ec="#6b5a4a", lw=1.2, transform=turn))
    if p.holds and closure > 0.5:  # the object the closed grip holds, between thumb and fingertips
        index = digit_points("index", f[1])
        thumb_tip = digit_points("thumb", f[0], p.thumb)[-1]
        c = ((index[-1] + thumb_tip) / 2 if p.holds < 0.5 else np.array([0.75, 0.95])) if grip != "lateral" else \
            (index[2] + thumb_tip) / 2
        r = max(0.05, 0.35 * p.holds)
        shape = (mpatches.Rectangle((c[0] - 0.02, c[1] - 0.25), 0.04, 0.5, fc="#6a8caf", ec="k", lw=0.5, transform=turn)
                 if grip == "lateral" else mpatches.Circle(c, r, fc="#6a8caf", ec="k", lw=0.5, alpha=0.8, transform=turn))
        ax.add_patch(shape)
    for d in ("little", "ring", "middle", "index", "thumb"):  # far to near
        k = DIGITS.index(d)
        pts = digit_points(d, f[k], p.thumb)
        ax.plot(pts[:, 0], pts[:, 1], "-", lw=8 if d != "little" else 7, color=_SHADES[d], solid_capstyle="round",
                transform=turn)
        ax.plot(pts[:, 0], pts[:, 1], "o", ms=2.5, color="#6b5a4a", transform=turn)
    ax.set_xlim(-1.4, 2.2)
    ax.set_ylim(-1.7, 2.4)
    ax.set_aspect("equal")
    ax.axis("off")
    label = (grip or "open").replace("_", " ")
    ax.set_title(title or f"{label}\nclosure {closure:.0%}, wrist {p.wrist_deg:.0f}°", fontsize=9)
