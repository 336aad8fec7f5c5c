"""The built-in parts: the MIT planar-pushing objects and the parametric non-convex parts.

Each part generator returns ``(polygon, mass)``, the polygon counter-clockwise and centred
at its area centroid.  The MIT objects (Yu, Bauza, Fazeli, Rodriguez, "More than a million
ways to be pushed", IROS 2016), ``rect1``-``rect3``, ``tri1``-``tri3``, ``ellip1``-``ellip3``
and ``hex``, have their published dimensions and masses and take no parameters; their
masses give an areal density of about 103 kg/m^2 (rect1: 0.8374 kg / (90 mm)^2), and the
ellipses, whose masses are not published, are *assumed* to have rect1's density,
:data:`AREAL_DENSITY`.  The non-convex parts ``L``, ``T``, ``star``, ``hook`` and ``random``
take a ``density`` (default :data:`AREAL_DENSITY`).

Examples
--------
>>> poly, mass = mit_part("hex")
>>> len(poly), mass
(6, 0.9827)
>>> len(star(points=6)[0])
12
"""

from __future__ import annotations

import math
from typing import Callable, Dict, Optional, Tuple

import numpy as np

from ..errors import ParameterError
from ..geometry import regular_polygon, signed_area
from ._params import Param, Part, parametric, require
from .shapes import centred, ellipse, rectangle, right_triangle

__all__ = ["AREAL_DENSITY", "ELLIPSE_SIDES", "MIT_PARTS", "mit_part", "l_shape", "t_shape", "star", "hook",
           "random_polygon"]

#: Areal density of the MIT pushing objects, from rect1: 0.8374 kg / (0.09 m)^2 (kg/m^2).
AREAL_DENSITY = 0.8374 / (0.09 * 0.09)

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
    poly = centred(poly, name)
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
    parametric("part", _name, _mit_description(_name))(_make())
del _name, _make


def _with_mass(poly: np.ndarray, density: float, what: str) -> Part:
    p = centred(poly, what)
    return p, float(density * signed_area(p))


_DENSITY = Param("density", "areal density: mass = density x area", 0.0, low_open=True, unit="kg/m^2")


@parametric(
    "part", "L", "L shape: two legs of equal length (non-convex)",
    Param("size", "outer length of each leg", 0.0, low_open=True),
    Param("thickness", "leg thickness", 0.0, low_open=True, also="< size"),
    _DENSITY,
)
def l_shape(size: float = 0.08, thickness: float = 0.03, density: float = AREAL_DENSITY) -> Part:
    """An L: legs of outer length ``size`` and width ``thickness`` along +x and +y.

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
    require(thickness < size, "part 'L'", f"thickness must be < size = {size:g}, got {thickness:g}")
    s, t = size, thickness
    return _with_mass(np.array([[0, 0], [s, 0], [s, t], [t, t], [t, s], [0, s]], float), density, "L")


@parametric(
    "part", "T", "T shape: a bar on a centred stem (non-convex)",
    Param("width", "width of the top bar", 0.0, low_open=True),
    Param("height", "overall height", 0.0, low_open=True),
    Param("thickness", "thickness of bar and stem", 0.0, low_open=True, also="< width and < height"),
    _DENSITY,
)
def t_shape(width: float = 0.09, height: float = 0.09, thickness: float = 0.03,
            density: float = AREAL_DENSITY) -> Part:
    """A T: a bar ``width`` by ``thickness`` on top of a centred stem, ``height`` overall.

    Examples
    --------
    >>> poly, mass = t_shape()
    >>> len(poly), [round(float(v), 3) for v in np.ptp(poly, axis=0)]
    (8, [0.09, 0.09])
    """
    require(thickness < width, "part 'T'", f"thickness must be < width = {width:g}, got {thickness:g}")
    require(thickness < height, "part 'T'", f"thickness must be < height = {height:g}, got {thickness:g}")
    w, h, t = width / 2.0, height, thickness
    poly = np.array([[-t / 2, 0], [t / 2, 0], [t / 2, h - t], [w, h - t], [w, h], [-w, h], [-w, h - t],
                     [-t / 2, h - t]], float)
    return _with_mass(poly, density, "T")


@parametric(
    "part", "star", "star polygon (non-convex)",
    Param("points", "number of points", 3, 64, integer=True, unit=""),
    Param("outer_radius", "radius of the points", 0.0, low_open=True),
    Param("inner_radius", "radius of the notches between points", 0.0, low_open=True, also="< outer_radius"),
    _DENSITY,
)
def star(points: int = 5, outer_radius: float = 0.05, inner_radius: float = 0.025,
         density: float = AREAL_DENSITY) -> Part:
    """A star with ``points`` points at ``outer_radius`` and notches at ``inner_radius``,
    the first point along +y.

    Examples
    --------
    >>> poly, mass = star(points=6)
    >>> len(poly), round(float(np.hypot(*poly.T).max()), 6)
    (12, 0.05)
    """
    require(inner_radius < outer_radius, "part 'star'",
            f"inner_radius must be < outer_radius = {outer_radius:g}, got {inner_radius:g}")
    t = np.pi / 2 + np.pi * np.arange(2 * points) / points
    r = np.where(np.arange(2 * points) % 2 == 0, outer_radius, inner_radius)
    return _with_mass(np.column_stack([r * np.cos(t), r * np.sin(t)]), density, "star")


@parametric(
    "part", "hook", "J-shaped hook: a shaft, a foot and an upturned tip (non-convex)",
    Param("length", "shaft length (overall height)", 0.0, low_open=True),
    Param("width", "overall width of the foot", 0.0, low_open=True),
    Param("tip", "height of the upturned tip", 0.0, low_open=True, also="> thickness and < length"),
    Param("thickness", "thickness of shaft, foot and tip", 0.0, low_open=True, also="< width/2"),
    _DENSITY,
)
def hook(length: float = 0.10, width: float = 0.05, tip: float = 0.03, thickness: float = 0.012,
         density: float = AREAL_DENSITY) -> Part:
    """A J-shaped hook: a shaft along +y, a foot along +x and an upturned tip.

    Examples
    --------
    >>> poly, _ = hook()
    >>> len(poly), [round(float(v), 3) for v in np.ptp(poly, axis=0)]
    (8, [0.05, 0.1])
    """
    label = "part 'hook'"
    require(2.0 * thickness < width, label, f"thickness must be < width/2 = {width / 2:g}, got {thickness:g}")
    require(thickness < tip, label, f"tip must be > thickness = {thickness:g}, got {tip:g}")
    require(tip < length, label, f"tip must be < length = {length:g}, got {tip:g}")
    w, t, L = width, thickness, length
    poly = np.array([[0, 0], [w, 0], [w, tip], [w - t, tip], [w - t, t], [t, t], [t, L], [0, L]], float)
    return _with_mass(poly, density, "hook")


@parametric(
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

