"""A simulated i-limb-like hand: five proportional digits and a wrist rotator, drawn with matplotlib.

Each grip is a preshape (how far each digit is flexed before the user closes the hand) and a
wrist angle (pronated: the palm turned down by 90 degrees).  Closing moves the digits that take
part in the grip from their preshape towards full flexion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DIGITS = ("thumb", "index", "middle", "ring", "little")


@dataclass(frozen=True)
class Preshape:
    flexion: tuple[float, float, float, float, float]  # per digit, 0 open .. 1 closed
    active: tuple[bool, bool, bool, bool, bool]  # digits that close with the user's command
    wrist_deg: float = 0.0  # wrist rotator: 0 neutral, 90 pronated


PRESHAPES = {
    "pinch": Preshape((0.35, 0.35, 1.0, 1.0, 1.0), (True, True, False, False, False)),
    "tripod": Preshape((0.3, 0.3, 0.3, 1.0, 1.0), (True, True, True, False, False)),
    "palmar_wrist_neutral": Preshape((0.2, 0.15, 0.15, 0.15, 0.15), (True,) * 5, 0.0),
    "palmar_wrist_pronated": Preshape((0.2, 0.15, 0.15, 0.15, 0.15), (True,) * 5, 90.0),
    "open": Preshape((0.0,) * 5, (True,) * 5, 0.0),
}


def digit_flexion(grip: str | None, closure: float) -> np.ndarray:
    """Flexion of the five digits for ``grip`` (None: open hand) at ``closure`` in [0, 1]."""
    p = PRESHAPES[grip or "open"]
    f = np.array(p.flexion, float)
    act = np.array(p.active)
    f[act] = f[act] + (1.0 - f[act]) * float(np.clip(closure, 0, 1))
    return f


def draw_hand(ax, grip: str | None, closure: float = 0.0, title: str | None = None) -> None:
    """Draw the hand from the back: palm, digits bent by their flexion, and the wrist angle."""
    import matplotlib.patches as mpatches
    import matplotlib.transforms as mtransforms

    p = PRESHAPES[grip or "open"]
    f = digit_flexion(grip, closure)
    ax.clear()
    rot = mtransforms.Affine2D().rotate_deg_around(0, 0, -p.wrist_deg * 0.6) + ax.transData
    ax.add_patch(mpatches.FancyBboxPatch((-1.0, -1.2), 2.0, 2.0, boxstyle="round,pad=0.1", fc="#c9b8a6",
                                         ec="#6b5a4a", lw=1.5, transform=rot))
    ax.add_patch(mpatches.Rectangle((-0.6, -2.4), 1.2, 1.1, fc="#8d99a6", ec="#4d5966", transform=rot))
    bases = {"thumb": (-1.05, -0.5), "index": (-0.75, 0.85), "middle": (-0.25, 0.9), "ring": (0.25, 0.85), "little": (0.7, 0.75)}
    lengths = {"thumb": (0.6, 0.5, 0.4), "index": (0.7, 0.45, 0.35), "middle": (0.75, 0.5, 0.35),
               "ring": (0.7, 0.45, 0.33), "little": (0.55, 0.35, 0.3)}
    for k, d in enumerate(DIGITS):
        x, y = bases[d]
        heading = np.deg2rad(150 if d == "thumb" else 90)
        pts = [(x, y)]
        for seg in lengths[d]:
            bend = f[k] * np.deg2rad(75)  # each joint flexes up to 75 degrees; drawn as shortening towards the palm
            heading = heading - bend if d != "thumb" else heading - bend * 0.8
            x, y = x + seg * np.cos(heading) * (1 - 0.35 * f[k]), y + seg * np.sin(heading) * (1 - 0.35 * f[k])
            pts.append((x, y))
        pts = np.array(pts)
        ax.plot(pts[:, 0], pts[:, 1], "-", lw=9, color="#c9b8a6", solid_capstyle="round", transform=rot)
        ax.plot(pts[:, 0], pts[:, 1], "o", ms=3, color="#6b5a4a", transform=rot)
    ax.set_xlim(-2.5, 2.5)
    ax.set_ylim(-2.7, 3.0)
    ax.set_aspect("equal")
    ax.axis("off")
    label = (grip or "open").replace("_", " ")
    ax.set_title(title or f"{label}\nclosure {closure:.0%}, wrist {p.wrist_deg:.0f}°", fontsize=9)
