"""Where the slabs go: finer where a long thin part's escape is decided (see :func:`slab_plan`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Iterator, List, Tuple

import numpy as np

from .._checks import check_int
from ..tolerances import CEIL_SLACK, INSCRIBED_CIRCLE_FRACTION, SLAB_MERGE_FRACTION, TINY_POSITIVE

if TYPE_CHECKING:  # pragma: no cover
    from ..scene import Scene

__all__ = ["slab_plan", "part_thickness", "fine_width", "FINE_LOSS", "FINE_GROWTH", "FINE_CENTRES"]

#: The finest slab keeps the part's cores within about FINE_LOSS of its thickness (over a slab
#: of width w a point at the reach rho moves rho w: the copies' intersection loses about that);
#: slabs widen by FINE_GROWTH each step away from an alignment angle; at most FINE_CENTRES
#: alignment angles (the longest pairs of parallel edges) get fine slabs.
FINE_LOSS = 0.5
FINE_GROWTH = 1.5
FINE_CENTRES = 8


def part_thickness(scene: "Scene") -> float:
    """The diameter of the largest disc inside the part (GEOS, to 1e-3 of its diameter): what a
    slab's rotated copies of it must keep.
    """
    import shapely
    part = shapely.Polygon(scene.local_polygon, list(scene.local_holes))
    circle = shapely.maximum_inscribed_circle(part, INSCRIBED_CIRCLE_FRACTION * scene.object_diameter)
    return 2.0 * float(circle.length)


def fine_width(scene: "Scene") -> float:
    """The slab width at which the part's cores keep about ``1 - FINE_LOSS`` of its thickness:
    ``FINE_LOSS * thickness / reach`` (radians).
    """
    return FINE_LOSS * part_thickness(scene) / max(float(scene.rho), TINY_POSITIVE)


def slab_plan(scene: "Scene", slabs: int, centres: "np.ndarray | None" = None, fine: "float | None" = None
              ) -> np.ndarray:
    """Slab edges over [0, 2 pi]: ``slabs`` equal slabs for a compact part; for a part whose
    reach is long over its thickness (:func:`fine_width` below 2 pi / slabs), slabs of the fine
    width at each of ``centres`` (default: the alignment angles, where a part edge lies
    parallel to a gripper edge: where a long part lies flat against a wall and where it passes
    a gate it barely fits), widening geometrically (by :data:`FINE_GROWTH`) up to the equal
    slabs' width away from them.  ``fine`` overrides the finest width.

    The lower bound is sound for any edges; this only puts them where a thin part's cores
    would otherwise be short rhombi (a 100 x 1 mm needle over a 4-degree slab keeps about
    28 mm of its length).

    Examples
    --------
    >>> from ebcage.library.scenes import cup_scene
    >>> len(slab_plan(cup_scene(), 90)) - 1        # a compact disc: the equal slabs
    90
    """
    from ._free import alignment_angles
    k = check_int(slabs, "slabs", 1)
    wide = 2.0 * math.pi / k
    equal = np.linspace(0.0, 2.0 * math.pi, k + 1)
    fine = fine_width(scene) if fine is None else float(fine)
    if fine >= wide / FINE_GROWTH:
        return equal
    c = alignment_angles(scene, FINE_CENTRES) if centres is None else np.asarray(centres, float)
    c = np.unique(np.mod(c, 2.0 * math.pi))
    if not len(c):
        return equal
    return _edges(c, fine, wide)


def _windows(c: np.ndarray, fine: float, width: float) -> Iterator[Tuple[float, float, np.ndarray]]:
    """Per centre: its gap to the next, and the fine slabs' widths on each side of it."""
    gaps = np.diff(np.append(c, c[0] + 2.0 * math.pi))
    reach = np.cumsum(_widening(fine, width))
    for start, gap in zip(c, gaps):
        n = int(np.searchsorted(reach, 0.5 * gap, side="right"))
        yield start, gap, reach[:n]


def _middle_slabs(angle: float, width: float) -> int:
    return max(1, math.ceil(angle / width - CEIL_SLACK))


def _edges(c: np.ndarray, fine: float, width: float) -> np.ndarray:
    """Fine slabs out of each centre and into the next one, equal ones (at most ``width``) between."""
    edges: List[float] = []
    for start, gap, side in _windows(c, fine, width):
        last = side[-1] if len(side) else 0.0
        middle = np.linspace(start + last, start + gap - last, _middle_slabs(gap - 2.0 * last, width) + 1)
        edges += [start, *(start + side), *middle, *(start + gap - side[::-1])]
    e = np.mod(np.asarray(edges), 2.0 * math.pi)
    # edges closer than a thousandth of the fine width merge (rounding at the joins)
    tol = SLAB_MERGE_FRACTION * fine
    e = np.unique(e)
    e = e[(e > tol) & (e < 2.0 * math.pi - tol)]
    e = e[np.append(True, np.diff(e) > tol)] if len(e) else e
    return np.concatenate([[0.0], e, [2.0 * math.pi]])


def _widening(fine: float, wide: float) -> np.ndarray:
    """Widths fine, fine g, fine g^2, ... below ``wide``."""
    n = max(0, math.ceil(math.log(wide / fine) / math.log(FINE_GROWTH)))
    return fine * FINE_GROWTH ** np.arange(n)
