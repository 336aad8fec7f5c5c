"""Exact slices of configuration space at fixed theta, for the report's theta slider.

At a fixed angle theta the part, placed with its centroid at t, collides with the gripper
exactly when t lies in the union, over pairs of a convex gripper piece G and a convex part
piece O (relative to the centroid), of the Minkowski sum G + (-R(theta) O).  For convex
polygons that sum is the convex hull of the pairwise vertex differences, so every slice is
computed from the polygons themselves (numpy for the sums, GEOS through shapely for the
hulls and the union), not from samples.

Examples
--------
>>> from ebcage.library import scenes
>>> cup = scenes.load("cup")
>>> region = collision_region(cup, 0.0)
>>> region.contains(shapely.Point(0.0, 0.0)), region.contains(shapely.Point(0.0, 0.06))
(True, False)
"""

from __future__ import annotations

from typing import Dict, List, Tuple

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry.polygon import orient

from ..scene import Scene
from ..tolerances import PAGE_QUANTUM_DIVISOR

__all__ = ["collision_region", "collision_regions", "view_box", "encode_region"]


def collision_regions(scene: Scene, thetas: ArrayLike) -> List[shapely.Geometry]:
    """The collision region of the part's centroid at each angle of ``thetas``.

    Returns
    -------
    list of shapely (Multi)Polygon
        One per angle: the union of the Minkowski sums of the convex piece pairs.  Its
        interior is exactly the set of centroid positions where the part's interior meets
        the gripper.
    """
    th = np.asarray(thetas, float).reshape(-1)
    c, s = np.cos(th), np.sin(th)
    hulls = []
    for opiece in scene.object_pieces:
        # the piece rotated to every angle: (T, m, 2)
        rot = np.stack([c[:, None] * opiece[None, :, 0] - s[:, None] * opiece[None, :, 1],
                        s[:, None] * opiece[None, :, 0] + c[:, None] * opiece[None, :, 1]], axis=-1)
        for gpiece in scene.gripper_pieces:
            diff = (gpiece[None, :, None, :] - rot[:, None, :, :]).reshape(len(th), -1, 2)
            hulls.append(shapely.convex_hull(shapely.multipoints(diff)))  # one hull per angle
    return list(shapely.union_all(np.array(hulls), axis=0))


def collision_region(scene: Scene, theta: float) -> shapely.Geometry:
    """The collision region at one angle (see :func:`collision_regions`)."""
    return collision_regions(scene, [theta])[0]


def view_box(scene: Scene) -> Tuple[float, float, float, float]:
    """The window the report draws: the gripper's bounding box grown by 1.3 part radii."""
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0) - 1.3 * scene.rho, pts.max(0) + 1.3 * scene.rho
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def encode_region(region: shapely.Geometry, box: Tuple[float, float, float, float],
                  quantum: float) -> List[List[int]]:
    """The rings of ``region`` clipped to ``box`` as flat integer lists in units of ``quantum``,
    delta-encoded to keep the page small: ``[x0, y0, x1 - x0, y1 - y0, ...]``.  Exteriors are
    counter-clockwise and holes clockwise, so that a non-zero fill draws the holes (free
    pockets) empty.
    """
    clipped = region.intersection(shapely.box(*box).buffer(quantum * 4, join_style="mitre"))
    polys = [g for g in getattr(clipped, "geoms", [clipped]) if isinstance(g, shapely.Polygon) and not g.is_empty]
    rings: List[List[int]] = []
    for poly in polys:
        poly = orient(poly, 1.0)
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            q = np.round(xy / quantum).astype(np.int64)
            keep = np.ones(len(q), bool)
            keep[1:] = np.any(q[1:] != q[:-1], axis=1)  # drop vertices that quantise onto the previous one
            q = q[keep]
            if len(q) >= 3:
                q[1:] = np.diff(q, axis=0)
                rings.append(q.ravel().tolist())
    return rings


def slices(scene: Scene, count: int = 72) -> Dict[str, object]:
    """The ``count`` slices theta = 2 pi k / count, encoded for the page."""
    box = view_box(scene)
    quantum = max(box[2] - box[0], box[3] - box[1]) / PAGE_QUANTUM_DIVISOR
    thetas = 2 * np.pi * np.arange(count) / count
    regions = collision_regions(scene, thetas)
    return {"thetas": thetas.tolist(), "quantum": quantum, "box": list(box),
            "rings": [encode_region(r, box, quantum) for r in regions]}
