"""What the loaders return: a planar part and a planar gripper, with where they came from."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Sequence, Tuple

import numpy as np

from ..geometry import validate_polygon_with_holes

__all__ = ["PlanarPart", "PlanarGripper", "Shape", "shapes_from_shapely"]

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
    """A gripper's polygons, each with its holes, plus metadata for the scene's ``source``."""

    shapes: List[Shape]
    source: Dict[str, Any] = field(default_factory=dict)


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
