"""Shape helpers of the library: centred rectangles, right triangles and ellipses, and the
link rectangles and joint knuckles the multi-link grippers are made of.  Regular polygons
and corner-given rectangles are :mod:`ebcage.geometry`'s (re-exported, not copied).

Examples
--------
>>> rectangle(0.2, 0.1).tolist()
[[-0.1, -0.05], [0.1, -0.05], [0.1, 0.05], [-0.1, 0.05]]
>>> len(ellipse(0.1, 0.05, sides=16)), len(regular_polygon(6, 0.05))
(16, 6)
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry import area_centroid, regular_polygon, validate_polygon
from ..geometry import rectangle as corner_rectangle

__all__ = ["rectangle", "right_triangle", "ellipse", "regular_polygon", "segment_rectangle", "knuckle",
           "centred"]


def centred(poly: np.ndarray, what: str) -> np.ndarray:
    """The polygon validated (counter-clockwise) and moved so that its area centroid is the origin."""
    p = validate_polygon(poly, what)
    return np.ascontiguousarray(p - area_centroid(p))


def rectangle(width: float, height: float) -> np.ndarray:
    """Axis-aligned rectangle ``width`` (x) by ``height`` (y), centred at the origin."""
    return corner_rectangle(-width / 2.0, -height / 2.0, width / 2.0, height / 2.0)


def right_triangle(a: float, b: float) -> np.ndarray:
    """Right triangle with legs ``a`` along x and ``b`` along y, centred at its centroid."""
    return centred(np.array([[0.0, 0.0], [a, 0.0], [0.0, b]]), "right_triangle")


def ellipse(width: float, height: float, sides: int = 64) -> np.ndarray:
    """Ellipse of axes ``width`` (x) and ``height`` (y) as an inscribed ``sides``-gon whose
    vertices include the four axis ends (so the bounding box is exact when 4 divides sides).
    """
    t = 2.0 * np.pi * np.arange(sides) / sides
    return np.column_stack([width / 2.0 * np.cos(t), height / 2.0 * np.sin(t)])


def segment_rectangle(p: np.ndarray, q: np.ndarray, width: float) -> np.ndarray:
    """Rectangle of the given width around the segment pq (counter-clockwise): a finger link."""
    d = (q - p) / np.hypot(*(q - p))
    n = np.array([-d[1], d[0]]) * (width / 2.0)
    return np.array([p - n, q - n, q + n, p + n], float)


def knuckle(center: np.ndarray, width: float) -> np.ndarray:
    """A 12-gon circumscribing the disc of diameter ``width``: fills the wedge at a joint."""
    return regular_polygon(12, (width / 2.0) / math.cos(math.pi / 12), (float(center[0]), float(center[1])))
