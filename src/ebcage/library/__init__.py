"""A library of parametric grippers, built-in parts and potentials, and a spec language.

Grippers, parts and potentials are named by short *specs*, the form the command line
takes: ``NAME`` or ``NAME:key=value,key=value`` (a push direction takes two numbers,
``push:direction=1,0,force=2``).  :func:`compose_scene` turns three specs into a
:class:`~ebcage.scene.Scene`; :func:`list_library` describes everything available.

Units are metres and kilograms (so energies are in joules); gripper joint angles are in
degrees.

Gripper frame
-------------
Every gripper is drawn in the same frame: its palm (or back) is on the ``-y`` side and its
fingers point towards ``+y``; ``x = 0`` is its axis of symmetry and the origin is the
nominal grasp point, roughly the middle of the region the fingers enclose.  The nominal push
direction is therefore ``+y``: under ``Potential("push", direction=(0, 1), force=F)``,
P = F y, the gripper pushes the part along +y, the part is pressed back against the palm
and fingers, and it escapes by moving forward along +y, out of the fingers' mouth.  Under
``gravity`` (P = m g y) the same frame holds the gripper palm down.

:func:`compose_scene` puts the part's area centroid at the origin (the parts are generated
centred at their centroid).  That placement only fixes the scene's reference point:
synthesis samples every pose of the part around the gripper whatever the initial
placement, which may even overlap the gripper.

Grippers
--------
Each gripper is a function returning a tuple of counter-clockwise polygons ((n, 2) arrays,
metres), with keyword parameters validated on every call (:class:`~ebcage.errors.ParameterError`):

``parallel-jaw`` (:func:`parallel_jaw`), ``zymark`` (:func:`zymark`), ``barrett``
(:func:`barrett`), ``four-disc`` (:func:`four_disc`), ``yumi`` (:func:`yumi`).

Parts
-----
Each part is a function returning ``(polygon, mass)``, the polygon centred at its area
centroid.  The MIT planar-pushing objects (Yu, Bauza, Fazeli, Rodriguez, "More than a
million ways to be pushed", IROS 2016) are generated from their published dimensions and
masses: ``rect1``-``rect3``, ``tri1``-``tri3``, ``ellip1``-``ellip3``, ``hex``.  Their masses
give an areal density of about 103 kg/m^2 (rect1: 0.8374 kg / (90 mm)^2 = 103.38 kg/m^2;
the others agree within 2 %).  The ellipses' masses are not published: they are *assumed*
to have rect1's areal density, :data:`AREAL_DENSITY`, times the exact ellipse area.  The
non-convex parts ``L``, ``T``, ``star``, ``hook`` and ``random`` take their mass from a
``density`` parameter (default :data:`AREAL_DENSITY`).

Examples
--------
>>> from ebcage import library
>>> scene = library.compose_scene("hex", "four-disc:ring_radius=0.085", "none")
>>> scene.name, len(scene.gripper), round(scene.mass, 4)
('hex in four-disc:ring_radius=0.085', 4, 0.9827)
>>> pot = library.parse_potential_spec("push:direction=0,1,friction=0.3,gripper_mass=0.5",
...                                    object_mass=1.0)
>>> round(pot.force, 6)  # 0.3 * (1.0 + 0.5) * 9.81
4.4145
"""

from __future__ import annotations

import functools
import inspect
import math
from dataclasses import dataclass, replace
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np

from ..errors import ParameterError
from ..geometry import area_centroid, signed_area, validate_polygon
from ..geometry import rectangle as _rect
from ..geometry import regular_polygon as _ngon
from ..scene import Potential, Scene
from . import scenes  # noqa: F401 - ebcage.library.scenes

__all__ = [
    "Param", "GRIPPERS", "PARTS", "AREAL_DENSITY", "G",
    "parallel_jaw", "zymark", "barrett", "four_disc", "yumi",
    "YUMI_FINGER_WIDTH", "YUMI_FINGER_LENGTH", "YUMI_MAX_TRAVEL",
    "MIT_PARTS", "mit_part", "rectangle", "right_triangle", "ellipse", "regular_polygon",
    "l_shape", "t_shape", "star", "hook", "random_polygon",
    "gripper_names", "part_names", "parse_gripper_spec", "parse_part_spec",
    "parse_potential_spec", "push_force", "compose_scene", "list_library",
]

#: Standard gravity used by the friction form of the push potential (m/s^2).
G = 9.81

#: Areal density of the MIT pushing objects, from rect1: 0.8374 kg / (0.09 m)^2 (kg/m^2).
AREAL_DENSITY = 0.8374 / (0.09 * 0.09)

Polygons = Tuple[np.ndarray, ...]
Part = Tuple[np.ndarray, float]


# ---------------------------------------------------------------- parameters
@dataclass(frozen=True)
class Param:
    """A validated numeric parameter of a gripper or part generator.

    ``low``/``high`` bound the value (``low_open``/``high_open`` make the bound strict);
    ``integer`` requires an integral value.  ``default`` is filled in from the generator's
    signature.
    """

    name: str
    doc: str
    low: Optional[float] = None
    high: Optional[float] = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    unit: str = "m"
    default: Any = None

    def range_text(self) -> str:
        lo = "" if self.low is None else f"{'>' if self.low_open else '>='} {self.low:g}"
        hi = "" if self.high is None else f"{'<' if self.high_open else '<='} {self.high:g}"
        if lo and hi:
            return f"in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}{')' if self.high_open else ']'}"
        return lo or hi or "any"

    def check(self, value: Any, label: str) -> Union[int, float]:
        """The value as a float (int when ``integer``), or a ParameterError naming it."""
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ParameterError(f"{label}: {self.name} must be a number, got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise ParameterError(f"{label}: {self.name} must be finite, got {value!r}")
        if self.integer and not v.is_integer():
            raise ParameterError(f"{label}: {self.name} must be an integer, got {value!r}")
        bad = ((self.low is not None and (v <= self.low if self.low_open else v < self.low))
               or (self.high is not None and (v >= self.high if self.high_open else v > self.high)))
        if bad:
            shown = int(v) if self.integer else value
            raise ParameterError(f"{label}: {self.name} must be {self.range_text()}, got {shown}")
        return int(v) if self.integer else v


#: CLI name -> gripper function (each returns a tuple of polygons).
GRIPPERS: Dict[str, Callable[..., Polygons]] = {}
#: CLI name -> part function (each returns (polygon centred at its centroid, mass)).
PARTS: Dict[str, Callable[..., Part]] = {}
_SUMMARY: Dict[str, str] = {}


def _parametric(kind: str, name: str, summary: str, *params: Param) -> Callable:
    """Register a generator under ``name`` and validate its keyword parameters on each call."""
    registry = GRIPPERS if kind == "gripper" else PARTS
    label = f"{kind} {name!r}"

    def deco(fn: Callable) -> Callable:
        sig = inspect.signature(fn)
        if [p.name for p in params] != list(sig.parameters):  # pragma: no cover - programming error
            raise AssertionError(f"{fn.__name__}: Param list does not match the signature")
        full = tuple(replace(p, default=sig.parameters[p.name].default) for p in params)

        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            try:
                bound = sig.bind(*args, **kwargs)
            except TypeError as e:
                raise ParameterError(f"{label}: {e}") from None
            bound.apply_defaults()
            values = {p.name: p.check(bound.arguments[p.name], label) for p in full}
            return fn(**values)

        wrapper.params = full  # type: ignore[attr-defined]
        wrapper.label = label  # type: ignore[attr-defined]
        registry[name] = wrapper
        _SUMMARY[f"{kind}:{name}"] = summary
        return wrapper
    return deco


def _require(ok: bool, label: str, message: str) -> None:
    if not ok:
        raise ParameterError(f"{label}: {message}")


# -------------------------------------------------------------- polygon kit
def _segment_rect(p: np.ndarray, q: np.ndarray, width: float) -> np.ndarray:
    """Rectangle of the given width around the segment pq (counter-clockwise)."""
    d = (q - p) / np.hypot(*(q - p))
    n = np.array([-d[1], d[0]]) * (width / 2.0)
    return np.array([p - n, q - n, q + n, p + n], float)


def _knuckle(center: np.ndarray, width: float) -> np.ndarray:
    """A 12-gon circumscribing the disc of diameter ``width``: fills the wedge at a joint."""
    return _ngon(12, (width / 2.0) / math.cos(math.pi / 12), center)


def _centred(poly: np.ndarray, what: str) -> np.ndarray:
    p = validate_polygon(poly, what)
    return np.ascontiguousarray(p - area_centroid(p))


# ================================================================= grippers
@_parametric(
    "gripper", "parallel-jaw", "parallel jaws: two rectangular fingers on a palm",
    Param("opening", "gap between the two finger faces", 0.0, low_open=True),
    Param("finger_width", "finger thickness along x", 0.0, low_open=True),
    Param("finger_length", "finger length along +y, from the palm face", 0.0, low_open=True),
    Param("palm_thickness", "palm thickness along y", 0.0, low_open=True),
)
def parallel_jaw(opening: float = 0.12, finger_width: float = 0.02, finger_length: float = 0.10,
                 palm_thickness: float = 0.02) -> Polygons:
    """A parallel-jaw gripper: two rectangular fingers standing on a palm (three rectangles).

    The finger faces are at ``x = +-opening/2``; the palm's front face is at
    ``y = -finger_length/2`` and the finger tips at ``y = +finger_length/2``, so the origin is
    the centre of the pocket.

    Parameters
    ----------
    opening : float
        Gap between the finger faces (m), > 0.
    finger_width : float
        Finger thickness along x (m), > 0.
    finger_length : float
        Finger length along +y from the palm face (m), > 0.
    palm_thickness : float
        Palm thickness along y (m), > 0; the palm spans the full width of the gripper.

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
    return (_rect(-h - w, y0 - palm_thickness, h + w, y0), _rect(-h - w, y0, -h, y0 + L),
            _rect(h, y0, h + w, y0 + L))


@_parametric(
    "gripper", "zymark", "parallel gripper with inward finger-tip pads, in the style of the Zymark Zymate",
    Param("opening", "gap between the finger faces (behind the pads)", 0.0, low_open=True),
    Param("finger_width", "finger thickness along x", 0.0, low_open=True),
    Param("finger_length", "finger length along +y, from the palm face", 0.0, low_open=True),
    Param("palm_thickness", "palm thickness along y", 0.0, low_open=True),
    Param("pad_depth", "how far each pad protrudes inwards (along x)", 0.0, low_open=True),
    Param("pad_width", "pad extent along y, at the finger tip", 0.0, low_open=True),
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

    Parameters
    ----------
    opening : float
        Gap between the finger faces behind the pads (m), > 2 pad_depth.
    finger_width, finger_length, palm_thickness : float
        As for :func:`parallel_jaw` (m), > 0.
    pad_depth : float
        Inward protrusion of each pad (m), > 0.
    pad_width : float
        Extent of each pad along y (m), 0 < pad_width < finger_length.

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
    _require(2.0 * pad_depth < opening, label,
             f"pad_depth must be < opening/2 = {opening / 2:g} (the pads would close the mouth), got {pad_depth:g}")
    _require(pad_width < finger_length, label,
             f"pad_width must be < finger_length = {finger_length:g}, got {pad_width:g}")
    palm, left, right = parallel_jaw(opening, finger_width, finger_length, palm_thickness)
    h, top = opening / 2.0, finger_length / 2.0
    return (palm, left, right, _rect(-h, top - pad_width, -h + pad_depth, top),
            _rect(h - pad_depth, top - pad_width, h, top))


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
    return [_knuckle(base, width), _segment_rect(base, joint, width), _knuckle(joint, width),
            _segment_rect(joint, tip, width)]


@_parametric(
    "gripper", "barrett", "three-finger hand in a fixed preshape, in the style of the Barrett hand",
    Param("palm_width", "palm width along x; F1 and F2 stand at its ends", 0.0, low_open=True),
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

    Parameters
    ----------
    palm_width, palm_thickness : float
        Palm size (m), > 0.
    link_width : float
        Width of every finger link (m), > 0.
    proximal_length, distal_length : float
        F1/F2 link lengths (m), > 0.
    proximal_angle : float
        F1/F2 proximal link angle from +y (degrees), positive inwards, in [-90, 90].
    distal_angle : float
        F1/F2 bend at the distal joint (degrees), positive inwards, in [-90, 150].
    thumb_proximal_length, thumb_distal_length : float
        F3 link lengths (m), > 0.
    thumb_angle : float
        F3 bend at its distal joint (degrees), positive towards +x, in [-150, 150].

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
    _require(palm_width > link_width, "gripper 'barrett'",
             f"palm_width must be > link_width = {link_width:g}, got {palm_width:g}")
    # origin: halfway between the thumb tip and the F1/F2 tips (on their centre lines)
    a1, a2 = math.radians(proximal_angle), math.radians(proximal_angle + distal_angle)
    tips = proximal_length * math.cos(a1) + distal_length * math.cos(a2)
    thumb = thumb_proximal_length + thumb_distal_length * math.cos(math.radians(thumb_angle))
    y0 = -(tips + thumb) / 2.0
    palm = _rect(-palm_width / 2.0, y0 - palm_thickness, palm_width / 2.0, y0)
    bx = palm_width / 2.0 - link_width / 2.0
    out = [palm]
    for side in (-1.0, 1.0):  # F1 on the left, F2 on the right
        out += _finger(np.array([side * bx, y0]), side, (proximal_length, distal_length),
                       (proximal_angle, distal_angle), link_width)
    # the thumb: straight up, distal link bent towards +x by thumb_angle (side -1 bends to +x)
    out += _finger(np.array([0.0, y0]), -1.0, (thumb_proximal_length, thumb_distal_length),
                   (0.0, thumb_angle), link_width)
    return tuple(out)


@_parametric(
    "gripper", "four-disc", "four disc fingers on a ring (two behind the part, two in front)",
    Param("disc_radius", "radius of each disc finger", 0.0, low_open=True),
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

    Parameters
    ----------
    disc_radius : float
        Disc radius (m), > 0, < ring_radius.
    ring_radius : float
        Distance of the disc centres from the origin (m), > 0.
    sides : int
        Vertices per disc, 8 to 1024.

    Examples
    --------
    >>> discs = four_disc(disc_radius=0.02, ring_radius=0.085)
    >>> [round(float(np.hypot(*d.mean(axis=0))), 6) for d in discs]
    [0.085, 0.085, 0.085, 0.085]
    """
    _require(disc_radius < ring_radius, "gripper 'four-disc'",
             f"disc_radius must be < ring_radius = {ring_radius:g} (the discs would cover the origin), "
             f"got {disc_radius:g}")
    out = []
    for k in range(4):
        a = math.pi / 4.0 + k * math.pi / 2.0
        out.append(_ngon(sides, disc_radius, (ring_radius * math.cos(a), ring_radius * math.sin(a))))
    return tuple(out)


#: YuMi-style finger footprint: 10.9 mm along x (the closing direction), 21.2 mm along y.
YUMI_FINGER_WIDTH = 0.0109
YUMI_FINGER_LENGTH = 0.0212
#: Travel of each YuMi finger from the closed position (m).
YUMI_MAX_TRAVEL = 0.025
_YUMI_CHAMFER = 0.002


@_parametric(
    "gripper", "yumi", "two ABB YuMi-style finger footprints (10.9 x 21.2 mm) at a finger travel",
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

    Parameters
    ----------
    travel : float
        Travel of each finger from the closed position (m), 0 to 0.025.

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


# ==================================================================== parts
def rectangle(width: float, height: float) -> np.ndarray:
    """Axis-aligned rectangle ``width`` (x) by ``height`` (y), centred at the origin."""
    return _rect(-width / 2.0, -height / 2.0, width / 2.0, height / 2.0)


def right_triangle(a: float, b: float) -> np.ndarray:
    """Right triangle with legs ``a`` along x and ``b`` along y, centred at its centroid."""
    return _centred(np.array([[0.0, 0.0], [a, 0.0], [0.0, b]]), "right_triangle")


def ellipse(width: float, height: float, sides: int = 64) -> np.ndarray:
    """Ellipse of axes ``width`` (x) and ``height`` (y) as an inscribed ``sides``-gon whose
    vertices include the four axis ends (so the bounding box is exact when 4 divides sides).
    """
    t = 2.0 * np.pi * np.arange(sides) / sides
    return np.column_stack([width / 2.0 * np.cos(t), height / 2.0 * np.sin(t)])


def regular_polygon(n: int, radius: float, phase: float = 0.0) -> np.ndarray:
    """Regular n-gon of circumradius ``radius`` centred at the origin, first vertex at ``phase``."""
    return _ngon(n, radius, phase=phase)


#: Vertices of the ellipse parts ellip1-3.
ELLIPSE_SIDES = 64

#: The MIT planar-pushing objects: name -> (shape, dimensions in m, mass in kg or None).
MIT_PARTS: Dict[str, Tuple[str, Tuple[float, ...], Optional[float]]] = {
    "rect1": ("rectangle", (0.090, 0.090), 0.8374),
    "rect2": ("rectangle", (0.08991, 0.11258), 1.045),
    "rect3": ("rectangle", (0.13501, 0.08994), 1.2508),
    "tri1": ("right triangle", (0.12587, 0.12590), 0.8028),
    "tri2": ("right triangle", (0.12587, 0.15100), 0.9826),
    "tri3": ("right triangle", (0.12561, 0.17650), 1.1326),
    "ellip1": ("ellipse", (0.105, 0.105), None),
    "ellip2": ("ellipse", (0.105, 0.13089), None),
    "ellip3": ("ellipse", (0.105, 0.157), None),
    "hex": ("hexagon", (0.0605,), 0.9827),
}


def mit_part(name: str) -> Part:
    """An MIT planar-pushing object by name: ``(polygon centred at its centroid, mass)``.

    Rectangles are ``width x height`` (x by y); right triangles have their legs along +x and
    +y (right angle at the lower left); ellipses are 64-gons with the given axes along x and
    y, and mass ``AREAL_DENSITY * pi * a * b`` (an assumption: the dataset gives none); the
    hexagon is regular with circumradius 60.5 mm and vertices at 0, 60, ... degrees.

    Examples
    --------
    >>> poly, mass = mit_part("rect2")
    >>> [round(float(v), 5) for v in np.ptp(poly, axis=0)], mass
    ([0.08991, 0.11258], 1.045)
    """
    if name not in MIT_PARTS:
        raise ParameterError(f"unknown MIT part {name!r}; choose one of: {', '.join(MIT_PARTS)}")
    shape, dims, mass = MIT_PARTS[name]
    if shape == "rectangle":
        poly = rectangle(*dims)
    elif shape == "right triangle":
        poly = right_triangle(*dims)
    elif shape == "ellipse":
        poly = ellipse(dims[0], dims[1], ELLIPSE_SIDES)
        mass = AREAL_DENSITY * math.pi * dims[0] * dims[1] / 4.0
    else:
        poly = regular_polygon(6, dims[0])
    poly = _centred(poly, name)
    return poly, float(mass)  # type: ignore[arg-type]


def _mit_description(name: str) -> str:
    shape, dims, mass = MIT_PARTS[name]
    mm = " x ".join(f"{1000 * d:g}" for d in dims)
    if shape == "right triangle":
        what = f"right triangle, legs {mm} mm"
    elif shape == "hexagon":
        what = f"regular hexagon, circumradius {mm} mm"
    elif shape == "ellipse":
        what = (f"circle, diameter {1000 * dims[0]:g} mm" if dims[0] == dims[1] else f"ellipse {mm} mm")
        what += f" ({ELLIPSE_SIDES}-gon)"
    else:
        what = f"rectangle {mm} mm"
    m = mit_part(name)[1]
    return f"MIT pushing object: {what}, {m:.5g} kg" + (" (assumed: rect1's density)" if mass is None else "")


for _name in MIT_PARTS:
    def _make(_n: str = _name) -> Callable[[], Part]:
        def part() -> Part:
            return mit_part(_n)
        part.__name__ = part.__qualname__ = _n
        part.__doc__ = f"The MIT pushing object {_n!r}: see :func:`mit_part`."
        return part
    _parametric("part", _name, _mit_description(_name))(_make())
del _name, _make


def _with_mass(poly: np.ndarray, density: float, what: str) -> Part:
    p = _centred(poly, what)
    return p, float(density * signed_area(p))


_DENSITY = Param("density", "areal density (kg/m^2): mass = density x area", 0.0, low_open=True, unit="kg/m^2")


@_parametric(
    "part", "L", "L shape: two legs of equal length (non-convex)",
    Param("size", "outer length of each leg", 0.0, low_open=True),
    Param("thickness", "leg thickness", 0.0, low_open=True),
    _DENSITY,
)
def l_shape(size: float = 0.08, thickness: float = 0.03, density: float = AREAL_DENSITY) -> Part:
    """An L: legs of outer length ``size`` and width ``thickness`` along +x and +y.

    Parameters
    ----------
    size : float
        Outer length of each leg (m), > thickness.
    thickness : float
        Width of the legs (m), > 0.
    density : float
        Areal density (kg/m^2); the default is the MIT objects' (rect1's).

    Returns
    -------
    (numpy.ndarray, float)
        The polygon centred at its centroid, and its mass.

    Examples
    --------
    >>> poly, mass = l_shape(size=0.08, thickness=0.03)
    >>> len(poly), round(mass / AREAL_DENSITY, 6)  # area 0.08 * 0.03 * 2 - 0.03 ** 2
    (6, 0.0039)
    """
    _require(thickness < size, "part 'L'", f"thickness must be < size = {size:g}, got {thickness:g}")
    s, t = size, thickness
    return _with_mass(np.array([[0, 0], [s, 0], [s, t], [t, t], [t, s], [0, s]], float), density, "L")


@_parametric(
    "part", "T", "T shape: a bar on a centred stem (non-convex)",
    Param("width", "width of the top bar", 0.0, low_open=True),
    Param("height", "overall height", 0.0, low_open=True),
    Param("thickness", "thickness of bar and stem", 0.0, low_open=True),
    _DENSITY,
)
def t_shape(width: float = 0.09, height: float = 0.09, thickness: float = 0.03,
            density: float = AREAL_DENSITY) -> Part:
    """A T: a bar ``width`` by ``thickness`` on top of a centred stem, ``height`` overall.

    Parameters
    ----------
    width : float
        Width of the bar (m), > thickness.
    height : float
        Overall height (m), > thickness.
    thickness : float
        Thickness of bar and stem (m), > 0.
    density : float
        Areal density (kg/m^2).

    Examples
    --------
    >>> poly, mass = t_shape()
    >>> len(poly), [round(float(v), 3) for v in np.ptp(poly, axis=0)]
    (8, [0.09, 0.09])
    """
    _require(thickness < width, "part 'T'", f"thickness must be < width = {width:g}, got {thickness:g}")
    _require(thickness < height, "part 'T'", f"thickness must be < height = {height:g}, got {thickness:g}")
    w, h, t = width / 2.0, height, thickness
    poly = np.array([[-t / 2, 0], [t / 2, 0], [t / 2, h - t], [w, h - t], [w, h], [-w, h], [-w, h - t],
                     [-t / 2, h - t]], float)
    return _with_mass(poly, density, "T")


@_parametric(
    "part", "star", "star polygon (non-convex)",
    Param("points", "number of points", 3, 64, integer=True, unit=""),
    Param("outer_radius", "radius of the points", 0.0, low_open=True),
    Param("inner_radius", "radius of the notches between points", 0.0, low_open=True),
    _DENSITY,
)
def star(points: int = 5, outer_radius: float = 0.05, inner_radius: float = 0.025,
         density: float = AREAL_DENSITY) -> Part:
    """A star with ``points`` points at ``outer_radius`` and notches at ``inner_radius``,
    the first point along +y.

    Parameters
    ----------
    points : int
        Number of points, 3 to 64.
    outer_radius : float
        Radius of the points (m), > inner_radius.
    inner_radius : float
        Radius of the notches (m), > 0.
    density : float
        Areal density (kg/m^2).

    Examples
    --------
    >>> poly, mass = star(points=6)
    >>> len(poly), round(float(np.hypot(*poly.T).max()), 6)
    (12, 0.05)
    """
    _require(inner_radius < outer_radius, "part 'star'",
             f"inner_radius must be < outer_radius = {outer_radius:g}, got {inner_radius:g}")
    t = np.pi / 2 + np.pi * np.arange(2 * points) / points
    r = np.where(np.arange(2 * points) % 2 == 0, outer_radius, inner_radius)
    return _with_mass(np.column_stack([r * np.cos(t), r * np.sin(t)]), density, "star")


@_parametric(
    "part", "hook", "J-shaped hook: a shaft, a foot and an upturned tip (non-convex)",
    Param("length", "shaft length (overall height)", 0.0, low_open=True),
    Param("width", "overall width of the foot", 0.0, low_open=True),
    Param("tip", "height of the upturned tip", 0.0, low_open=True),
    Param("thickness", "thickness of shaft, foot and tip", 0.0, low_open=True),
    _DENSITY,
)
def hook(length: float = 0.10, width: float = 0.05, tip: float = 0.03, thickness: float = 0.012,
         density: float = AREAL_DENSITY) -> Part:
    """A J-shaped hook: a shaft along +y, a foot along +x and an upturned tip.

    Parameters
    ----------
    length : float
        Overall height of the shaft (m), > tip.
    width : float
        Overall width of the foot (m), > 2 thickness.
    tip : float
        Overall height of the upturned tip (m), thickness < tip < length.
    thickness : float
        Thickness of the strokes (m), > 0.
    density : float
        Areal density (kg/m^2).

    Examples
    --------
    >>> poly, _ = hook()
    >>> len(poly), [round(float(v), 3) for v in np.ptp(poly, axis=0)]
    (8, [0.05, 0.1])
    """
    label = "part 'hook'"
    _require(2.0 * thickness < width, label, f"thickness must be < width/2 = {width / 2:g}, got {thickness:g}")
    _require(thickness < tip, label, f"tip must be > thickness = {thickness:g}, got {tip:g}")
    _require(tip < length, label, f"tip must be < length = {length:g}, got {tip:g}")
    w, t, L = width, thickness, length
    poly = np.array([[0, 0], [w, 0], [w, tip], [w - t, tip], [w - t, t], [t, t], [t, L], [0, L]], float)
    return _with_mass(poly, density, "hook")


@_parametric(
    "part", "random", "seeded random star-shaped simple polygon",
    Param("seed", "random seed", 0, integer=True, unit=""),
    Param("n", "number of vertices", 3, 1000, integer=True, unit=""),
    Param("radius", "largest vertex distance from the star centre", 0.0, low_open=True),
    Param("irregularity", "radii are drawn in [radius (1 - irregularity), radius]", 0.0, 0.9, unit=""),
    _DENSITY,
)
def random_polygon(seed: int = 0, n: int = 12, radius: float = 0.05, irregularity: float = 0.5,
                   density: float = AREAL_DENSITY) -> Part:
    """A random simple polygon, reproducible from ``seed``.

    Vertex k is at angle ``2 pi (k + 1/2 + 0.8 (u_k - 1/2)) / n`` and radius
    ``radius (1 - irregularity v_k)`` with u, v uniform in [0, 1) from
    ``numpy.random.default_rng(seed)``.  The angles increase strictly and consecutive gaps
    are below ``3.6 pi / n``, less than pi for n >= 4, so every edge lies inside the sector of
    its two end angles: the polygon is star-shaped about the origin, hence simple (a triangle
    always is).

    Parameters
    ----------
    seed : int
        Random seed, >= 0.
    n : int
        Number of vertices, 3 to 1000.
    radius : float
        Largest possible vertex radius (m), > 0.
    irregularity : float
        Spread of the radii, 0 (a regular polygon up to the angle jitter) to 0.9.
    density : float
        Areal density (kg/m^2).

    Examples
    --------
    >>> a, _ = random_polygon(seed=3, n=12)
    >>> b, _ = random_polygon(seed=3, n=12)
    >>> len(a), bool(np.array_equal(a, b))
    (12, True)
    """
    rng = np.random.default_rng(seed)
    u, v = rng.random(n), rng.random(n)
    t = 2.0 * np.pi * (np.arange(n) + 0.5 + 0.8 * (u - 0.5)) / n
    r = radius * (1.0 - irregularity * v)
    return _with_mass(np.column_stack([r * np.cos(t), r * np.sin(t)]), density, f"random:seed={seed}")


# =============================================================== spec parsing
def gripper_names() -> List[str]:
    """Names of the built-in grippers (the keys of :data:`GRIPPERS`)."""
    return list(GRIPPERS)


def part_names() -> List[str]:
    """Names of the built-in parts (the keys of :data:`PARTS`)."""
    return list(PARTS)


def _split_spec(spec: Any, kind: str) -> Tuple[str, List[Tuple[str, List[str]]]]:
    """``"name:k=v,k=v1,v2"`` -> ("name", [("k", ["v"]), ("k", ["v1", "v2"])]).

    A comma-separated item without ``=`` continues the previous key's value (for vectors).
    """
    if not isinstance(spec, str):
        raise ParameterError(f"{kind} spec must be a string, got {type(spec).__name__}")
    name, sep, rest = spec.strip().partition(":")
    name = name.strip()
    if not name:
        raise ParameterError(f"empty {kind} spec {spec!r}: expected NAME or NAME:key=value,...")
    items: List[Tuple[str, List[str]]] = []
    if sep:
        if not rest.strip():
            raise ParameterError(f"{kind} {name!r}: nothing after ':' in {spec!r} (expected key=value,...)")
        for token in rest.split(","):
            token = token.strip()
            if "=" in token:
                key, _, value = token.partition("=")
                key = key.strip().replace("-", "_")
                if not key:
                    raise ParameterError(f"{kind} {name!r}: missing parameter name before '=' in {spec!r}")
                if any(k == key for k, _ in items):
                    raise ParameterError(f"{kind} {name!r}: parameter {key!r} given twice")
                items.append((key, [value.strip()]))
            elif items and token:
                items[-1][1].append(token)
            else:
                raise ParameterError(f"{kind} {name!r}: expected key=value, got {token!r} in {spec!r}")
    return name, items


def _to_number(text: str, key: str, label: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ParameterError(f"{label}: {key} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{label}: {key} must be finite, got {text!r}")
    return v


def _call_spec(spec: Any, kind: str, registry: Dict[str, Callable]) -> Any:
    name, items = _split_spec(spec, kind)
    if name not in registry:
        raise ParameterError(f"unknown {kind} {name!r}; choose one of: {', '.join(registry)}")
    fn = registry[name]
    params = {p.name: p for p in fn.params}
    label = fn.label
    kwargs: Dict[str, float] = {}
    for key, values in items:
        if key not in params:
            known = ", ".join(params) if params else "none (it takes no parameters)"
            raise ParameterError(f"{label}: unknown parameter {key!r}; parameters: {known}")
        if len(values) != 1:
            raise ParameterError(f"{label}: {key} takes one number, got {','.join(values)!r}")
        kwargs[key] = _to_number(values[0], key, label)
    return fn(**kwargs)


def parse_gripper_spec(spec: str) -> Polygons:
    """The gripper polygons of a spec ``NAME[:param=value,...]`` (see :func:`list_library`).

    Raises
    ------
    ParameterError
        For an unknown gripper or parameter, a non-numeric value or one out of range; the
        message names the gripper and the parameter.

    Examples
    --------
    >>> len(parse_gripper_spec("parallel-jaw:opening=0.12,finger_length=0.05"))
    3
    >>> parse_gripper_spec("parallel-jaw:opening=-1")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: gripper 'parallel-jaw': opening must be > 0, got -1.0
    """
    return _call_spec(spec, "gripper", GRIPPERS)


def parse_part_spec(spec: str) -> Part:
    """``(polygon centred at its centroid, mass)`` of a part spec ``NAME[:param=value,...]``.

    Examples
    --------
    >>> poly, mass = parse_part_spec("hex")
    >>> len(poly), mass
    (6, 0.9827)
    >>> len(parse_part_spec("L:size=0.08")[0]), len(parse_part_spec("random:seed=3,n=12")[0])
    (6, 12)
    """
    return _call_spec(spec, "part", PARTS)


def push_force(friction: float, object_mass: float, gripper_mass: float = 0.0, g: float = G) -> float:
    """Pushing force F = mu (m_O + m_G) g.

    Quasi-static pushing on a horizontal support with Coulomb friction coefficient mu and a
    uniform pressure distribution: the support's friction on the sliding part has magnitude at
    most mu m_O g (exactly that in pure translation; the pressure distribution shapes only its
    moment), and on the gripper, which slides on the same support, at most mu m_G g.  With
    inertia negligible, the force needed to move part and gripper at constant velocity is
    therefore bounded by mu (m_O + m_G) g, and that bound is the F of the push potential
    P = F v.(x, y) (section 2 of Mahler et al., "Energy-bounded caging: formal definition and
    2-D energy lower bound algorithm based on weighted alpha shapes", WAFR 2016 / RA-L 2016).

    Examples
    --------
    >>> round(push_force(0.3, 1.0, 0.5), 6)
    4.4145
    """
    return float(Potential.friction_force(friction, object_mass, gripper_mass, g))


_POTENTIAL_KEYS = {"none": (), "gravity": ("g",),
                   "push": ("direction", "force", "friction", "gripper_mass", "g")}


def parse_potential_spec(spec: str, object_mass: Optional[float] = None) -> Potential:
    """A :class:`~ebcage.scene.Potential` from a spec.

    Forms: ``none``; ``gravity`` or ``gravity:g=9.81``; ``push`` with
    ``direction=vx,vy`` (default ``0,1``, the library's nominal +y; normalised) and either
    ``force=F`` (default 1 N) or ``friction=mu`` with optional ``gripper_mass=m_G`` (default
    0 kg) and ``g`` (default 9.81), which give F = mu (m_O + m_G) g (see :func:`push_force`)
    and need the part's mass ``object_mass``.

    Raises
    ------
    ParameterError
        For an unknown kind or parameter, a bad value, both force and friction, gripper_mass
        without friction, or friction without ``object_mass``.

    Examples
    --------
    >>> p = parse_potential_spec("push:direction=1,0,force=2")
    >>> p.kind, p.direction, p.force
    ('push', (1.0, 0.0), 2.0)
    >>> p = parse_potential_spec("push:direction=0,1,friction=0.3,gripper_mass=0.5", object_mass=1.0)
    >>> round(p.force, 6), p.friction, p.gripper_mass
    (4.4145, 0.3, 0.5)
    >>> parse_potential_spec("gravity:g=9.81").kind, parse_potential_spec("none").kind
    ('gravity', 'none')
    """
    kind, items = _split_spec(spec, "potential")
    if kind not in _POTENTIAL_KEYS:
        raise ParameterError(f"unknown potential {kind!r}; choose one of: {', '.join(_POTENTIAL_KEYS)}")
    label = f"potential {kind!r}"
    allowed = _POTENTIAL_KEYS[kind]
    values: Dict[str, List[float]] = {}
    for key, texts in items:
        if key not in allowed:
            known = ", ".join(allowed) if allowed else "none (it takes no parameters)"
            raise ParameterError(f"{label}: unknown parameter {key!r}; parameters: {known}")
        want = 2 if key == "direction" else 1
        if len(texts) != want:
            raise ParameterError(f"{label}: {key} takes {'two numbers vx,vy' if want == 2 else 'one number'}, "
                                 f"got {','.join(texts)!r}")
        values[key] = [_to_number(t, key, label) for t in texts]

    def positive(key: str, default: float, strict: bool = True) -> float:
        v = values[key][0] if key in values else default
        if not (v > 0 if strict else v >= 0):
            raise ParameterError(f"{label}: {key} must be {'> 0' if strict else '>= 0'}, got {v:g}")
        return v

    if kind == "none":
        return Potential("none")
    if kind == "gravity":
        return Potential("gravity", g=positive("g", G))
    vx, vy = values.get("direction", [0.0, 1.0])
    norm = math.hypot(vx, vy)
    if norm == 0:
        raise ParameterError(f"{label}: direction must be non-zero, got {vx:g},{vy:g}")
    direction = (vx / norm, vy / norm)
    if "friction" in values:
        if "force" in values:
            raise ParameterError(f"{label}: give either force or friction (with gripper_mass), not both")
        if object_mass is None:
            raise ParameterError(f"{label}: friction needs the part's mass (object_mass) to compute "
                                 "F = friction (m_O + gripper_mass) g")
        m_o = float(object_mass)
        if not (math.isfinite(m_o) and m_o > 0):
            raise ParameterError(f"{label}: object_mass must be > 0, got {object_mass!r}")
        mu = positive("friction", 0.0)
        m_g = positive("gripper_mass", 0.0, strict=False)
        g = positive("g", G)
        return Potential("push", g=g, direction=direction, force=push_force(mu, m_o, m_g, g),
                         friction=mu, gripper_mass=m_g)
    else:
        for key in ("gripper_mass", "g"):
            if key in values:
                raise ParameterError(f"{label}: {key} is only used with friction (F = friction (m_O + "
                                     "gripper_mass) g); give friction or drop it")
        force = positive("force", 1.0)
    return Potential("push", direction=direction, force=force)


def compose_scene(object_spec: str, gripper_spec: str, potential_spec: Union[str, Potential],
                  name: Optional[str] = None) -> Scene:
    """A scene from a part spec, a gripper spec and a potential spec (or a Potential).

    The part keeps its centroid at the origin, the gripper frame's nominal grasp point; its
    mass comes from the part (and feeds a friction-based push force).

    Examples
    --------
    >>> s = compose_scene("L:size=0.08", "parallel-jaw", "push:direction=0,1")
    >>> s.name, s.potential.kind, [round(float(v), 12) for v in s.centroid]
    ('L:size=0.08 in parallel-jaw', 'push', [0.0, 0.0])
    """
    polygon, mass = parse_part_spec(object_spec)
    gripper = parse_gripper_spec(gripper_spec)
    if isinstance(potential_spec, Potential):
        potential = potential_spec
    else:
        potential = parse_potential_spec(potential_spec, object_mass=mass)
    if name is None:
        name = f"{object_spec.strip()} in {gripper_spec.strip()}"
    return Scene(polygon=polygon, gripper=gripper, potential=potential, mass=mass, name=name)


def _fmt(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def list_library() -> str:
    """A human-readable listing of the grippers (parameters, defaults, ranges), the parts and
    the potential specs, for ``ebcage scenes``.

    Examples
    --------
    >>> text = list_library()
    >>> "parallel-jaw" in text and "opening" in text and "hex" in text
    True
    """
    lines = ["Grippers (NAME[:param=value,...]; lengths in m, angles in degrees; palm at -y, "
             "fingers towards +y):"]
    for name, fn in GRIPPERS.items():
        lines.append(f"  {name:<13s} {_SUMMARY['gripper:' + name]}")
        for p in fn.params:
            unit = f" {p.unit}" if p.unit else ""
            lines.append(f"      {p.name:<22s} {_fmt(p.default) + unit:<16s} {p.range_text():<18s} {p.doc}")
    lines.append("Parts (NAME[:param=value,...]; centred at the area centroid; m, kg):")
    for name, fn in PARTS.items():
        lines.append(f"  {name:<13s} {_SUMMARY['part:' + name]}")
        for p in fn.params:
            unit = f" {p.unit}" if p.unit else ""
            lines.append(f"      {p.name:<22s} {_fmt(p.default) + unit:<16s} {p.range_text():<18s} {p.doc}")
    lines += ["Potentials:",
              "  none                         no potential: classical caging (complete cages only)",
              "  gravity[:g=9.81]             P = m g y",
              "  push[:direction=vx,vy][,force=F]",
              "                               P = F v.(x, y); default direction 0,1 (+y), force 1 N",
              "  push:direction=vx,vy,friction=mu[,gripper_mass=m_G][,g=9.81]",
              "                               F = mu (m_O + m_G) g (quasi-static pushing, Coulomb friction)"]
    return "\n".join(lines)
