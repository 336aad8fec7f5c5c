"""What the loaders return: a planar part and a planar gripper, with where they came from."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..geometry import validate_polygon_with_holes

__all__ = ["PlanarPart", "PlanarGripper", "Shape", "shapes_from_shapely", "shapes_from_rings"]

#: a polygon with holes: (shell, (hole, ...)), each an (n, 2) array
Shape = Tuple[np.ndarray, Tuple[np.ndarray, ...]]


@dataclass
class PlanarPart:
    """A part's footprint: shell, holes and mass (kg), plus metadata for the scene's ``source``.

    ``alternatives`` holds other stable poses of a mesh (probability and footprint) for the preview.
    """

    polygon: np.ndarray
    holes: Tuple[np.ndarray, ...] = ()
    mass: float = 1.0
    source: Dict[str, Any] = field(default_factory=dict)
    alternatives: List[Dict[str, Any]] = field(default_factory=list)


@dataclass
class PlanarGripper:
    """A gripper's polygons, each with its holes, plus metadata for the scene's ``source``.

    ``files`` lists every file read to make it (the file itself, xacro includes, meshes).
    """

    shapes: List[Shape]
    source: Dict[str, Any] = field(default_factory=dict)
    files: List[Any] = field(default_factory=list)


def shapes_from_shapely(geom: Any, what: str) -> List[Shape]:
    """The validated polygons (with holes) of a shapely Polygon or MultiPolygon."""
    import shapely

    from ..errors import GeometryError
    if isinstance(geom, shapely.Polygon):
        parts: Sequence[Any] = [geom]
    elif isinstance(geom, shapely.MultiPolygon):
        parts = list(geom.geoms)
    elif isinstance(geom, shapely.GeometryCollection):
        parts = [g for g in geom.geoms if isinstance(g, shapely.Polygon)]
    else:
        raise GeometryError(f"{what}: expected a Polygon or MultiPolygon, got a {geom.geom_type}")
    parts = [p for p in parts if not p.is_empty and p.area > 0]
    if not parts:
        raise GeometryError(f"{what}: no polygon with non-zero area")
    out = []
    for i, p in enumerate(parts):
        label = what if len(parts) == 1 else f"{what} polygon {i}"
        out.append(validate_polygon_with_holes(np.asarray(p.exterior.coords),
                                               [np.asarray(r.coords) for r in p.interiors], label))
    return out


def shapes_from_rings(rings: Sequence[np.ndarray], what: str, margins: Optional[Sequence[float]] = None
                      ) -> List[Shape]:
    """Polygons with holes from closed rings by nesting (even-odd): a ring inside an even number
    of others is a shell, one inside an odd number a hole of the smallest ring around it.

    ``margins[i] > 0`` marks ring i as a flattened curve within that distance of the true one:
    it is moved by the margin into the material side's complement (a shell shrinks, a hole
    grows, mitred), so the polygon lies inside the drawn region.
    """
    import shapely

    from ..errors import GeometryError
    polys, margin = [], []
    for i, r in enumerate(rings):
        r = np.asarray(r, float)
        if len(r) < 3:
            continue
        p = shapely.Polygon(r)
        if not p.is_valid:
            reason = shapely.is_valid_reason(p)
            raise GeometryError(f"{what}: outline {i} is self-intersecting ({reason})")
        if p.area > 0:
            polys.append(p)
            margin.append(0.0 if margins is None else float(margins[i]))
    if not polys:
        raise GeometryError(f"{what}: no closed outline with non-zero area")
    order = sorted(range(len(polys)), key=lambda k: -polys[k].area)
    polys, margin = [polys[k] for k in order], [margin[k] for k in order]
    parent: List[int] = []
    depth: List[int] = []
    for k, p in enumerate(polys):
        par = -1
        for j in range(k - 1, -1, -1):  # the smallest larger ring that contains it
            if polys[j].contains(p):
                par = j
                break
            if polys[j].overlaps(p):
                raise GeometryError(f"{what}: two outlines cross each other")
        parent.append(par)
        depth.append(0 if par < 0 else depth[par] + 1)
    shells = [k for k in range(len(polys)) if depth[k] % 2 == 0]

    def moved(k: int, grow: bool) -> np.ndarray:
        p = polys[k]
        if margin[k] > 0:
            p = p.buffer(margin[k] if grow else -margin[k], join_style="mitre", mitre_limit=10.0)
            if p.geom_type != "Polygon" or p.is_empty:
                raise GeometryError(f"{what}: an outline is thinner than the flattening tolerance")
        return np.asarray(p.exterior.coords)

    out: List[Shape] = []
    for k in shells:
        holes = [moved(j, True) for j in range(len(polys)) if parent[j] == k]
        out.append(validate_polygon_with_holes(moved(k, False), holes,
                                               what if len(shells) == 1 else f"{what} polygon {len(out)}"))
    return out
