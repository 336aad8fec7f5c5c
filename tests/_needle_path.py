"""An explicit escape path of the 100 x 1 mm needle out of the slot-bar box through its 1.02 mm
floor slot (issue 24), built by hand from the geometry, not by ebcage's planners: an independent
upper reference on u* once tests/_certify.py has certified it.

The needle (length L, width w, centroid pose) lifts by d, pivots about its lower left corner C
on the floor up to 80 degrees, slides C to the slot's right edge, pivots on to vertical while C
dips into the slot just enough to keep its top end below the lid (the box is exactly L tall),
then drops straight through the slot.
"""
from __future__ import annotations

import numpy as np


def needle_slot_path(length=0.1, width=0.001, s_half=0.00051, height=0.10, d=4e-6, steps=400):
    L, w = length, width
    local_c = np.array([-L / 2, -w / 2])         # the corner C in the needle's frame (about its centroid)

    def pose(cx, cy, th):
        c, s = np.cos(th), np.sin(th)
        off = np.array([c * local_c[0] - s * local_c[1], s * local_c[0] + c * local_c[1]])
        return np.array([cx - off[0], cy - off[1], th])

    rest = np.array([0.0, w / 2, 0.0])
    poses = [rest, rest + [0.0, d, 0.0]]
    cx0 = -L / 2
    a = np.radians(80.0)
    poses += [pose(cx0, d, th) for th in np.linspace(0.0, a, steps)[1:]]
    cx1 = s_half - 2 * d
    poses.append(pose(cx1, d, a))
    for th in np.linspace(a, np.pi / 2, steps)[1:]:
        top = L * np.sin(th) + w * np.cos(th)            # the needle's extent above C
        poses.append(pose(cx1, min(d, height - 3 * d - top), th))
    last = poses[-1]
    poses += [last + [0.0, -y, 0.0] for y in np.linspace(0.0, 0.3, 100)[1:]]   # down through the slot, away
    return np.array(poses)
