"""The parametric grippers: ``parallel-jaw``, ``zymark``, ``barrett``, ``four-disc``, ``yumi``.

Each returns a tuple of counter-clockwise polygons ((n, 2) arrays, metres) in the library's
gripper frame (palm on the -y side, fingers towards +y, origin at the nominal grasp point),
and checks its keyword parameters on every call (:class:`~ebcage.errors.ParameterError`
naming the gripper and the parameter).  Their "Parameters" docstring sections are written
from the registered :class:`~ebcage.library._params.Param` lists.

Examples
--------
>>> len(parallel_jaw()), len(barrett()), len(yumi())
(3, 13, 2)
"""

from __future__ import annotations

import math
from typing import List, Tuple

import numpy as np

from ..geometry import rectangle as corner_rectangle
from ..geometry import regular_polygon
from ._params import Param, Polygons, parametric, require
from .shapes import knuckle, segment_rectangle

__all__ = ["parallel_jaw", "zymark", "barrett", "four_disc", "yumi",
           "YUMI_FINGER_WIDTH", "YUMI_FINGER_LENGTH", "YUMI_MAX_TRAVEL"]


@parametric(
    "gripper", "parallel-jaw", "parallel jaws: two rectangular fingers on a palm",
    Param("opening", "gap between the two finger faces", 0.0, low_open=True),
    Param("finger_width", "finger thickness along x", 0.0, low_open=True),
    Param("finger_length", "finger length along +y, from the palm face", 0.0, low_open=True),
    Param("palm_thickness", "palm thickness along y; the palm spans the gripper's full width", 0.0,
          low_open=True),
)
def parallel_jaw(opening: float = 0.12, finger_width: float = 0.02, finger_length: float = 0.10,
                 palm_thickness: float = 0.02) -> Polygons:
    """A parallel-jaw gripper: two rectangular fingers standing on a palm (three rectangles).

    The finger faces are at ``x = +-opening/2``; the palm's front face is at
    ``y = -finger_length/2`` and the finger tips at ``y = +finger_length/2``, so the origin is
    the centre of the pocket.

    Returns
    -------
    tuple of numpy.ndarray
        (palm, left finger, right finger), counter-clockwise.

    Examples
    --------
    >>> palm, left, right = parallel_jaw(opening=0.1)
    >>> float(right[:, 0].min() - left[:, 0].max())
    0.1
    """
    h, w, L = opening / 2.0, finger_width, finger_length
    y0 = -L / 2.0
    return (corner_rectangle(-h - w, y0 - palm_thickness, h + w, y0), corner_rectangle(-h - w, y0, -h, y0 + L),
            corner_rectangle(h, y0, h + w, y0 + L))


@parametric(
    "gripper", "zymark", "parallel jaws with inward pads at the finger tips, in the style of the Zymark Zymate",
    Param("opening", "gap between the finger faces (behind the pads)", 0.0, low_open=True),
    Param("finger_width", "finger thickness along x", 0.0, low_open=True),
    Param("finger_length", "finger length along +y, from the palm face", 0.0, low_open=True),
    Param("palm_thickness", "palm thickness along y", 0.0, low_open=True),
    Param("pad_depth", "how far each pad protrudes inwards (along x)", 0.0, low_open=True, also="< opening/2"),
    Param("pad_width", "pad extent along y, at the finger tip", 0.0, low_open=True, also="< finger_length"),
)
def zymark(opening: float = 0.12, finger_width: float = 0.015, finger_length: float = 0.11,
           palm_thickness: float = 0.02, pad_depth: float = 0.015, pad_width: float = 0.015) -> Polygons:
    """A parallel gripper whose finger tips carry inward pads, in the style of the Zymark
    Zymate gripper (dimensions chosen here, not the manufacturer's).

    Like :func:`parallel_jaw` (finger faces at ``x = +-opening/2``, palm face at
    ``y = -finger_length/2``, tips at ``+finger_length/2``), plus a rectangular pad on each
    finger tip that protrudes ``pad_depth`` inwards over the last ``pad_width`` of the finger.
    The mouth between the pads is ``opening - 2 pad_depth`` wide (90 mm by default), narrower
    than the pocket behind it (120 mm), so a part inside must squeeze out between the pads.

    Returns
    -------
    tuple of numpy.ndarray
        (palm, left finger, right finger, left pad, right pad).

    Examples
    --------
    >>> g = zymark()
    >>> float(g[4][:, 0].min() - g[3][:, 0].max())  # the mouth between the pads
    0.09
    """
    label = "gripper 'zymark'"
    require(2.0 * pad_depth < opening, label,
            f"pad_depth must be < opening/2 = {opening / 2:g} (the pads would close the mouth), got {pad_depth:g}")
    require(pad_width < finger_length, label,
            f"pad_width must be < finger_length = {finger_length:g}, got {pad_width:g}")
    palm, left, right = parallel_jaw(opening, finger_width, finger_length, palm_thickness)
    h, top = opening / 2.0, finger_length / 2.0
    return (palm, left, right, corner_rectangle(-h, top - pad_width, -h + pad_depth, top),
            corner_rectangle(h - pad_depth, top - pad_width, h, top))


def _finger(base: np.ndarray, side: float, lengths: Tuple[float, float], angles_deg: Tuple[float, float],
            width: float) -> List[np.ndarray]:
    """Two links from ``base``; angles from +y, positive towards the hand's axis (side -1:
    a left finger bending towards +x).  Links are rectangles; knuckles fill the joints.
    """
    a1 = math.radians(angles_deg[0])
    a2 = a1 + math.radians(angles_deg[1])
    d1 = np.array([-side * math.sin(a1), math.cos(a1)])
    d2 = np.array([-side * math.sin(a2), math.cos(a2)])
    joint = base + lengths[0] * d1
    tip = joint + lengths[1] * d2
    return [knuckle(base, width), segment_rectangle(base, joint, width), knuckle(joint, width),
            segment_rectangle(joint, tip, width)]


@parametric(
    "gripper", "barrett",
    "three two-link fingers in a fixed preshape (F1, F2 at the palm ends, thumb F3 in the middle), "
    "in the style of the Barrett hand",
    Param("palm_width", "palm width along x; F1 and F2 stand at its ends", 0.0, low_open=True,
          also="> link_width"),
    Param("palm_thickness", "palm thickness along y", 0.0, low_open=True),
    Param("link_width", "width of every finger link", 0.0, low_open=True),
    Param("proximal_length", "F1/F2 proximal link length (joint to joint)", 0.0, low_open=True),
    Param("distal_length", "F1/F2 distal link length (joint to tip)", 0.0, low_open=True),
    Param("proximal_angle", "F1/F2 proximal link angle from +y, positive inwards", -90.0, 90.0, unit="deg"),
    Param("distal_angle", "F1/F2 distal joint bend, positive inwards", -90.0, 150.0, unit="deg"),
    Param("thumb_proximal_length", "F3 (thumb) proximal link length", 0.0, low_open=True),
    Param("thumb_distal_length", "F3 (thumb) distal link length", 0.0, low_open=True),
    Param("thumb_angle", "F3 distal joint bend, positive towards +x", -150.0, 150.0, unit="deg"),
)
def barrett(palm_width: float = 0.20, palm_thickness: float = 0.025, link_width: float = 0.02,
            proximal_length: float = 0.08, distal_length: float = 0.06, proximal_angle: float = 0.0,
            distal_angle: float = 40.0, thumb_proximal_length: float = 0.02,
            thumb_distal_length: float = 0.015, thumb_angle: float = 0.0) -> Polygons:
    """A planar three-finger hand in a fixed preshape, in the style of the Barrett hand
    (a palm and three two-link fingers; dimensions chosen here, not the manufacturer's).

    The palm is a rectangle on the -y side.  Fingers F1 and F2 stand at its two ends (their
    base joints ``link_width/2`` in from the palm's corners) and curl inwards: the proximal
    link leaves the palm at ``proximal_angle`` from +y, the distal link bends a further
    ``distal_angle`` (degrees, positive towards the hand's axis).  F3, the thumb, stands at
    the middle of the palm along +y, its distal link bent by ``thumb_angle``; in the plane it
    is the third contact, the rest the part is pushed back onto.  The origin is halfway (along
    y) between the thumb's tip and the tips of F1 and F2 (on the links' centre lines).

    Defaults (chosen to hold the ~100 mm MIT parts): palm 200 x 25 mm, links 20 mm wide,
    F1/F2 links 80 mm and 60 mm with the proximal links straight (0 deg) and the distal
    links bent 40 deg inwards, thumb links 20 mm and 15 mm straight.  The pocket between the
    proximal links is 160 mm wide and the mouth between the distal tips 87.5 mm, so ``ellip1``
    (105 mm) and ``hex`` (104.8 mm across the flats) fit inside but cannot pass the mouth.
    Every link is a rectangle, and a 12-gon "knuckle" of diameter ``link_width`` fills each
    joint.

    Returns
    -------
    tuple of numpy.ndarray
        The palm, then for F1, F2 and F3 in turn: base knuckle, proximal link, joint
        knuckle, distal link (13 convex polygons).

    Examples
    --------
    >>> len(barrett()), len(barrett(distal_angle=30.0))
    (13, 13)
    """
    require(palm_width > link_width, "gripper 'barrett'",
            f"palm_width must be > link_width = {link_width:g}, got {palm_width:g}")
    # origin: halfway between the thumb tip and the F1/F2 tips (on their centre lines)
    a1, a2 = math.radians(proximal_angle), math.radians(proximal_angle + distal_angle)
    tips = proximal_length * math.cos(a1) + distal_length * math.cos(a2)
    thumb = thumb_proximal_length + thumb_distal_length * math.cos(math.radians(thumb_angle))
    y0 = -(tips + thumb) / 2.0
    palm = corner_rectangle(-palm_width / 2.0, y0 - palm_thickness, palm_width / 2.0, y0)
    bx = palm_width / 2.0 - link_width / 2.0
    out = [palm]
    for side in (-1.0, 1.0):  # F1 on the left, F2 on the right
        out += _finger(np.array([side * bx, y0]), side, (proximal_length, distal_length),
                       (proximal_angle, distal_angle), link_width)
    # the thumb: straight up, distal link bent towards +x by thumb_angle (side -1 bends to +x)
    out += _finger(np.array([0.0, y0]), -1.0, (thumb_proximal_length, thumb_distal_length),
                   (0.0, thumb_angle), link_width)
    return tuple(out)


@parametric(
    "gripper", "four-disc",
    "four disc fingers (32-gons by default) at 45, 135, 225 and 315 deg on a ring: two behind the "
    "part, two in front",
    Param("disc_radius", "radius of each disc finger", 0.0, low_open=True, also="< ring_radius"),
    Param("ring_radius", "distance of the disc centres from the origin", 0.0, low_open=True),
    Param("sides", "vertices of each disc polygon", 8, 1024, integer=True, unit=""),
)
def four_disc(disc_radius: float = 0.02, ring_radius: float = 0.09, sides: int = 32) -> Polygons:
    """Four disc fingers with centres on a circle of radius ``ring_radius`` about the origin,
    at 45, 135, 225 and 315 degrees: the two at -y play the palm, the two at +y close the front.

    Each disc is a regular ``sides``-gon (32 by default) with circumradius ``disc_radius``
    and a vertex at angle 0.  Adjacent discs leave a gap of
    ``sqrt(2) ring_radius - 2 disc_radius`` between them (87.3 mm by default; a part whose
    width exceeds it in every direction, such as ``hex``, 104.8 mm across its flats, cannot
    pass).

    Examples
    --------
    >>> discs = four_disc(disc_radius=0.02, ring_radius=0.085)
    >>> [round(float(np.hypot(*d.mean(axis=0))), 6) for d in discs]
    [0.085, 0.085, 0.085, 0.085]
    """
    require(disc_radius < ring_radius, "gripper 'four-disc'",
            f"disc_radius must be < ring_radius = {ring_radius:g} (the discs would cover the origin), "
            f"got {disc_radius:g}")
    out = []
    for k in range(4):
        a = math.pi / 4.0 + k * math.pi / 2.0
        out.append(regular_polygon(sides, disc_radius, (ring_radius * math.cos(a), ring_radius * math.sin(a))))
    return tuple(out)


#: YuMi-style finger footprint: 10.9 mm along x (the closing direction), 21.2 mm along y.
YUMI_FINGER_WIDTH = 0.0109
YUMI_FINGER_LENGTH = 0.0212
#: Travel of each YuMi finger from the closed position (m).
YUMI_MAX_TRAVEL = 0.025
_YUMI_CHAMFER = 0.002


@parametric(
    "gripper", "yumi", "two ABB YuMi-style finger footprints (10.9 x 21.2 mm, generated outline) at a finger travel",
    Param("travel", "travel of each finger from closed (opening = 2 travel)", 0.0, YUMI_MAX_TRAVEL),
)
def yumi(travel: float = 0.0125) -> Polygons:
    """Two finger footprints in the style of the ABB YuMi smart gripper's standard fingers.

    The outline is generated here (not manufacturer data): a convex hexagon of bounding box
    10.9 mm (x) by 21.2 mm (y) with a flat gripping face and the two outer corners chamfered
    by 2 mm.  The gripping faces are at ``x = +-travel``, so the fingers touch at
    ``travel = 0`` and are 50 mm apart at the maximum travel of 25 mm per finger; the
    footprints are centred on ``y = 0``.  There is no palm: the gripper body is out of the
    plane.

    Examples
    --------
    >>> left, right = yumi(travel=0.01)
    >>> [round(float(v), 4) for v in np.ptp(right, axis=0)], float(right[:, 0].min())
    ([0.0109, 0.0212], 0.01)
    """
    w, h, c = YUMI_FINGER_WIDTH, YUMI_FINGER_LENGTH / 2.0, _YUMI_CHAMFER
    right = np.array([[travel, -h], [travel + w - c, -h], [travel + w, -h + c], [travel + w, h - c],
                      [travel + w - c, h], [travel, h]], float)
    left = right[::-1] * np.array([-1.0, 1.0])  # mirror and keep counter-clockwise
    return (np.ascontiguousarray(left), right)

