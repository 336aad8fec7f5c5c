"""Step 1 of the slices: the part's cores over a slab of angles (see :mod:`ebcage.slices`)."""

from __future__ import annotations

import math
from typing import List, Tuple

import numpy as np

from ..tolerances import SIMPLIFY_START_FRACTION

__all__ = ["rotate_copies", "convex_cores", "eroded", "polygon_rings", "is_convex", "inner_polygon", "vertex_count"]

# Chord sagitta of GEOS's round joins (16 segments a quarter circle): eroding by r / cos(pi / 64)
# keeps every chord of the eroded outline at least r from the part's boundary.
_ARC = 1.0 / math.cos(math.pi / 64.0)


def rotate_copies(poly, angles: np.ndarray):
    """Copies of a shapely polygon rotated about the origin to each angle (one array)."""
    import shapely
    nc = int(shapely.get_num_coordinates(poly))
    copies = np.full(len(angles), poly, dtype=object)
    c = np.repeat(np.cos(angles), nc)
    s = np.repeat(np.sin(angles), nc)

    def rotate(xy: np.ndarray) -> np.ndarray:
        x, y = xy[:, 0], xy[:, 1]
        return np.column_stack([c * x - s * y, s * x + c * y])
    return shapely.transform(copies, rotate)


def convex_cores(piece: np.ndarray, angles: np.ndarray, erosion: np.ndarray) -> np.ndarray:
    """Cores of a convex part (counter-clockwise, about its reference point inside it): per row
    of ``angles``, the points at least ``erosion`` inside every rotated copy, i.e. the
    intersection of the copies' edge half-planes n . x <= h - erosion.  Those all contain the
    origin when not empty, so the intersection is the polar of the hull of the points n / h'
    (GEOS hulls, all slabs at once).
    """
    import shapely
    d = np.roll(piece, -1, axis=0) - piece
    n = np.column_stack([d[:, 1], -d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]   # outward normals
    h = np.einsum("ij,ij->i", n, piece)                                               # support values
    out = np.full(len(angles), None, dtype=object)
    hk = h[None, :] - erosion[:, None]                       # (slabs, edges)
    polar = np.all(hk > 0.0, axis=1)
    for k in np.flatnonzero(~polar):   # the origin is not that far inside: clip half-planes
        out[k] = _halfplane_core(n, hk[k], angles[k])
    rows = np.flatnonzero(polar)
    if not len(rows):
        return out
    c, s_ = np.cos(angles[rows]), np.sin(angles[rows])       # (r, copies)
    nx = c[:, :, None] * n[None, None, :, 0] - s_[:, :, None] * n[None, None, :, 1]
    ny = s_[:, :, None] * n[None, None, :, 0] + c[:, :, None] * n[None, None, :, 1]
    hh = hk[rows][:, None, :]
    pts = np.stack([nx / hh, ny / hh], axis=-1).reshape(len(rows), -1, 2)
    hulls = shapely.convex_hull(shapely.multipoints(pts.reshape(-1, 2),
                                                    indices=np.repeat(np.arange(len(rows)), pts.shape[1])))
    ring, which = shapely.get_coordinates(shapely.get_exterior_ring(hulls), return_index=True)
    for r, k in enumerate(rows):
        v = ring[which == r][:-1]
        if _signed_area2(v) < 0:
            v = v[::-1]
        p, q = v, np.roll(v, -1, axis=0)     # consecutive hull points: the core's vertex has p.x = q.x = 1
        det = p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]
        out[k] = shapely.Polygon(np.column_stack([(q[:, 1] - p[:, 1]) / det, (p[:, 0] - q[:, 0]) / det]))
    return out


def _signed_area2(v: np.ndarray) -> float:
    return float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))


def _halfplane_core(n: np.ndarray, h: np.ndarray, angles: np.ndarray):
    """The same intersection by clipping a box with each half-plane (shapely), for cores that
    may be empty or not hold the origin.
    """
    import shapely
    big = 1e3 * float(np.max(np.abs(h))) + 1.0
    region = shapely.box(-big, -big, big, big)
    for t in angles:
        c, s_ = math.cos(t), math.sin(t)
        for (nx, ny), hk in zip(n, h):
            ux, uy = c * nx - s_ * ny, s_ * nx + c * ny
            # the half-plane u . x <= hk as a large polygon
            px, py = ux * hk, uy * hk
            region = region.intersection(shapely.Polygon([
                (px - uy * big, py + ux * big), (px - uy * big - ux * big, py + ux * big - uy * big),
                (px + uy * big - ux * big, py - ux * big - uy * big), (px + uy * big, py - ux * big)]))
            if region.is_empty:
                return region
    return region


def polygon_rings(geom) -> List[Tuple[np.ndarray, List[np.ndarray]]]:
    """(shell, holes) of each polygon of a (multi)polygon, counter-clockwise shells, no closing vertex."""
    import shapely
    out = []
    for p in shapely.get_parts(shapely.orient_polygons(geom)):
        if p.geom_type != "Polygon" or p.is_empty or p.area <= 0.0:
            continue
        out.append((np.asarray(p.exterior.coords)[:-1], [np.asarray(r.coords)[:-1] for r in p.interiors]))
    return out


def is_convex(shell: np.ndarray) -> bool:
    """A counter-clockwise ring turns left (or goes straight) at every vertex."""
    d = np.roll(shell, -1, axis=0) - shell
    e = np.roll(d, -1, axis=0)
    return bool(np.all(d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0] >= 0.0))


def eroded(cores: np.ndarray, need: np.ndarray, margin: float) -> np.ndarray:
    """The cores eroded by ``need``: mitred (few vertices; the mitre lines lie outside the
    circles of the exact erosion), checked to keep ``need - margin / 2`` from the core's
    boundary, else round with chords pushed outside the circles.
    """
    import shapely
    mitred = shapely.buffer(cores, -need, join_style="mitre", mitre_limit=10.0)
    gap = shapely.distance(shapely.boundary(mitred), shapely.boundary(cores))
    ok = shapely.is_empty(mitred) | (shapely.within(mitred, cores) & (gap >= need - 0.5 * margin))
    if not np.all(ok):
        bad = ~ok
        mitred[bad] = shapely.buffer(cores[bad], -need[bad] * _ARC, quad_segs=16)
    return mitred


def vertex_count(geom) -> int:
    """Vertices of a (multi)polygon's rings, without their closing repeats."""
    import shapely
    parts = shapely.get_parts(geom)
    return int(shapely.get_num_coordinates(geom)) - int(len(parts) + np.sum(shapely.get_num_interior_rings(parts)))


def inner_polygon(poly, budget: int):
    """A (multi)polygon inside ``poly`` (holes included) with at most about ``budget`` vertices,
    or None: GEOS's mitred inward offset by t, then Douglas-Peucker with tolerance t (whose
    outline stays within t of the offset's, so inside ``poly``), t grown until the budget is met;
    the containment is checked with GEOS's exact ``covers`` predicate, never assumed.  Lower
    bounds computed with it are lower bounds for ``poly`` (a smaller part adds free space).
    """
    import shapely
    if vertex_count(poly) <= budget:
        return poly
    x0, y0, x1, y1 = poly.bounds
    tol = SIMPLIFY_START_FRACTION * max(x1 - x0, y1 - y0)
    for _ in range(24):
        inner = shapely.simplify(shapely.buffer(poly, -tol, join_style="mitre", mitre_limit=2.0), tol,
                                 preserve_topology=True)
        if not inner.is_empty and inner.is_valid and vertex_count(inner) <= budget \
                and poly.covers(inner):
            return inner
        tol *= 1.5
    return None
