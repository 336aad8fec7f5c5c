"""Planar geometry: polygon validation, convex decomposition, centroid, rho, diameter.

Polygons are ``(n, 2)`` float arrays of vertices.  After :func:`validate_polygon`
they are simple, counter-clockwise, finite, of non-zero area, and free of
repeated and collinear consecutive vertices.  A polygon with holes is a shell and a tuple of
holes, each a polygon of that form (counter-clockwise too: a hole is stored as the region it
removes); :func:`validate_polygon_with_holes` checks that the holes lie strictly inside the
shell and are pairwise disjoint.
"""

from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import numpy as np
import shapely
import shapely.geometry.polygon
import shapely.ops
from numpy.typing import ArrayLike

from . import _core
from ._checks import MAX_COORDINATE
from .errors import GeometryError
from .tolerances import (
    COLLINEAR_RTOL,
    CONVEX_AREA_RTOL,
    INSCRIBED_AREA_RTOL,
    INSCRIBED_SHRINK,
    PARTITION_AREA_RTOL,
    ZERO_AREA,
)

__all__ = [
    "convex_hull",
    "regular_polygon",
    "rectangle",
    "validate_polygon",
    "signed_area",
    "area_centroid",
    "polar_moment",
    "convex_pieces",
    "pack_pieces",
    "diameter",
    "transform_polygon",
    "inscribed_convex",
    "depth_pieces",
    "validate_polygon_with_holes",
    "area_with_holes",
    "area_centroid_with_holes",
    "convex_pieces_with_holes",
    "to_shapely",
]


def regular_polygon(n: int, radius: float, center: Tuple[float, float] = (0.0, 0.0),
                    phase: float = 0.0) -> np.ndarray:
    """Regular n-gon with circumradius ``radius`` (counter-clockwise)."""
    t = phase + 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([center[0] + radius * np.cos(t), center[1] + radius * np.sin(t)])


def rectangle(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """Axis-aligned rectangle with corners (x0, y0) and (x1, y1), counter-clockwise."""
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of points (GEOS), counter-clockwise, without collinear vertices.

    Its vertices are input points, unchanged.  Collinear or coincident input gives fewer
    than three points.
    """
    hull = shapely.MultiPoint(np.asarray(points, float)).convex_hull
    if hull.geom_type != "Polygon":
        return np.asarray(hull.coords, float)
    ring = np.asarray(shapely.geometry.polygon.orient(hull, 1.0).exterior.coords)[:-1]
    return _drop_collinear(ring)

def signed_area(poly: np.ndarray) -> float:
    """Signed area of a polygon (positive when counter-clockwise).

    Examples
    --------
    >>> signed_area(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float))
    1.0
    """
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def area_centroid(poly: np.ndarray) -> np.ndarray:
    """Area centroid (centre of mass at uniform density) of a simple polygon.

    Examples
    --------
    >>> area_centroid(np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float))
    array([1., 1.])
    """
    # shift to the first vertex for accuracy far from the origin
    o = poly[0]
    p = poly - o
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = cross.sum() / 2.0
    cx = ((x + xn) * cross).sum() / (6.0 * a)
    cy = ((y + yn) * cross).sum() / (6.0 * a)
    return np.array([cx, cy]) + o


def polar_moment(poly: np.ndarray, mass: float = 1.0) -> float:
    """Polar moment of inertia about the origin of a uniform polygon of mass ``mass``.

    Give the vertices relative to the centroid for the moment about the centroid.

    Examples
    --------
    >>> round(polar_moment(np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)), 12)  # (a^2 + b^2)/12
    0.666666666667
    """
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    j = ((x * x + x * xn + xn * xn + y * y + y * yn + yn * yn) * cross).sum() / 12.0
    return float(mass * j / area)


def diameter(points: np.ndarray) -> float:
    """Largest distance between two of the given points, in O(n log n).

    Rotating calipers on the convex hull: every farthest pair is an antipodal pair of hull
    vertices, and walking the edges once visits each antipodal vertex.

    Examples
    --------
    >>> diameter(np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [1.0, 1.0]]))
    5.0
    """
    pts = np.asarray(points, float).reshape(-1, 2)
    if len(pts) < 2:
        return 0.0
    hull = convex_hull(pts)
    if len(hull) < 3:  # collinear or coincident: the extreme points
        d = hull[:, None, :] - hull[None, :, :]
        return float(np.sqrt((d * d).sum(-1)).max())
    h = hull.tolist()
    m = len(h)

    def twice_area(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    def dist2(a, b):
        return (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2

    best, j = 0.0, 1
    for i in range(m):
        p, q = h[i], h[(i + 1) % m]
        # advance to the vertex farthest from the edge pq (the height grows, then falls)
        while twice_area(p, q, h[(j + 1) % m]) > twice_area(p, q, h[j]):
            j = (j + 1) % m
        r = h[(j + 1) % m]  # a parallel opposite edge: its far end is antipodal too
        best = max(best, dist2(p, h[j]), dist2(q, h[j]), dist2(p, r), dist2(q, r))
    return float(np.sqrt(best))


def _has_bool(points: object, kinds: tuple = (bool, np.bool_)) -> bool:
    """True if a coordinate is a boolean (NumPy would read it as 0 or 1), or of ``kinds``."""
    if isinstance(points, np.ndarray):
        return points.dtype == bool or points.dtype.kind in "USO" and any(
            isinstance(c, kinds) for c in points.ravel().tolist())
    if not isinstance(points, (list, tuple)):
        return False
    return any(isinstance(c, kinds) for v in points if isinstance(v, (list, tuple, np.ndarray))
               for c in (v.tolist() if isinstance(v, np.ndarray) else v))


def validate_polygon(points: object, what: str = "polygon") -> np.ndarray:
    """Check a polygon and return it normalised.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Vertices in order (either orientation).
    what : str
        Name used in error messages, e.g. ``"object.polygon"``.

    Returns
    -------
    numpy.ndarray
        Counter-clockwise vertices without a repeated closing vertex, repeated
        consecutive vertices or collinear runs.

    Raises
    ------
    GeometryError
        If the polygon has fewer than 3 vertices, non-finite coordinates, zero area
        or self-intersections.

    Examples
    --------
    >>> validate_polygon([[0, 0], [0, 1], [1, 1], [1, 0]]).tolist()  # made CCW
    [[1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]]
    """
    if _has_bool(points):
        raise GeometryError(f"{what}: coordinates must be numbers, not true/false")
    if _has_bool(points, (str, bytes)):  # NumPy would read "0.1" as a number
        raise GeometryError(f"{what}: coordinates must be numbers, not strings")
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise GeometryError(f"{what}: vertices must be a list of [x, y] numbers") from None
    except OverflowError:
        raise GeometryError(f"{what}: a coordinate is too large for a float") from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise GeometryError(f"{what}: vertices must be a list of [x, y] pairs")
    if not np.all(np.isfinite(arr)):
        raise GeometryError(f"{what}: coordinates must be finite (found NaN or infinity)")
    if arr.size and np.abs(arr).max() > MAX_COORDINATE:
        raise GeometryError(f"{what}: a coordinate is {np.abs(arr).max():.3g}, too large (a scene lies "
                            f"within {MAX_COORDINATE:g})")
    if len(arr) >= 2 and np.array_equal(arr[0], arr[-1]):
        arr = arr[:-1]
    # repeated consecutive vertices
    keep = np.any(arr != np.roll(arr, 1, axis=0), axis=1)
    arr = arr[keep] if keep.any() else arr[:1]
    arr = _drop_collinear(arr)
    if len(arr) < 3:
        raise GeometryError(f"{what}: needs at least 3 distinct, non-collinear vertices")
    if not shapely.LinearRing(arr).is_simple:
        raise GeometryError(f"{what}: polygon is self-intersecting (not simple)")
    scale = float(np.ptp(arr, axis=0).max())
    # relative to a local origin and scale: no cancellation far from the origin, no overflow
    area = signed_area((arr - arr[0]) / scale) if scale > 0 else 0.0
    if not abs(area) > ZERO_AREA:
        raise GeometryError(f"{what}: polygon has zero area")
    if area < 0:
        arr = arr[::-1].copy()
    return np.ascontiguousarray(arr)


def to_shapely(shell: np.ndarray, holes: Sequence[np.ndarray] = ()) -> "shapely.Polygon":
    """The shapely Polygon of a shell and its holes."""
    return shapely.Polygon(shell, [np.asarray(h) for h in holes])


def validate_polygon_with_holes(shell: object, holes: Sequence[object] = (),
                                what: str = "polygon") -> Tuple[np.ndarray, Tuple[np.ndarray, ...]]:
    """Check a polygon with holes and return ``(shell, holes)`` normalised.

    Each ring is validated like :func:`validate_polygon` (and made counter-clockwise); every
    hole must lie strictly inside the shell and the holes must be pairwise disjoint (no
    touching), so that the region is an open set bounded by disjoint simple rings.

    Raises
    ------
    GeometryError
        For an invalid ring, a hole reaching or crossing the shell, or touching holes.

    Examples
    --------
    >>> sq = [[0, 0], [4, 0], [4, 4], [0, 4]]
    >>> shell, holes = validate_polygon_with_holes(sq, [[[1, 1], [1, 2], [2, 2], [2, 1]]])
    >>> len(holes), signed_area(holes[0])
    (1, 1.0)
    >>> validate_polygon_with_holes(sq, [[[3, 3], [5, 3], [5, 5], [3, 5]]])
    Traceback (most recent call last):
    ...
    ebcage.errors.GeometryError: polygon.holes[0]: hole is not strictly inside the shell
    """
    if not isinstance(holes, (list, tuple, np.ndarray)):
        raise GeometryError(f"{what}: holes must be a list of polygons, got {type(holes).__name__}")
    outer = validate_polygon(shell, what if not len(holes) else f"{what} (shell)")
    if isinstance(holes, np.ndarray) and holes.ndim == 2:
        raise GeometryError(f"{what}: holes must be a list of polygons, got one polygon")
    rings = tuple(validate_polygon(h, f"{what}.holes[{i}]") for i, h in enumerate(holes))
    if rings:
        shell_poly = shapely.Polygon(outer)
        boundary = shell_poly.exterior
        hole_polys = [shapely.Polygon(h) for h in rings]
        for i, h in enumerate(hole_polys):
            if not shell_poly.contains(h) or boundary.distance(h) <= 0:
                raise GeometryError(f"{what}.holes[{i}]: hole is not strictly inside the shell")
        tree = shapely.STRtree(hole_polys)
        for i, j in zip(*tree.query(hole_polys, predicate="intersects")):
            if i < j:
                raise GeometryError(f"{what}.holes[{i}] and holes[{j}] overlap or touch")
    return outer, rings


def area_with_holes(shell: np.ndarray, holes: Sequence[np.ndarray] = ()) -> float:
    """Area of a validated polygon with holes (shell area minus the holes' areas)."""
    return signed_area(shell) - sum(signed_area(h) for h in holes)


def area_centroid_with_holes(shell: np.ndarray, holes: Sequence[np.ndarray] = ()) -> np.ndarray:
    """Area centroid of a validated polygon with holes.

    Examples
    --------
    >>> sq = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    >>> area_centroid_with_holes(sq, [np.array([[2, 0.5], [3.5, 0.5], [3.5, 3.5], [2, 3.5]])]).round(4).tolist()
    [1.7065, 2.0]
    """
    if not len(holes):
        return area_centroid(shell)
    areas = [signed_area(shell)] + [-signed_area(h) for h in holes]
    cents = [area_centroid(shell)] + [area_centroid(h) for h in holes]
    # moments about the shell's first vertex, for accuracy far from the origin
    o = shell[0]
    m = sum(a * (c - o) for a, c in zip(areas, cents))
    return m / sum(areas) + o


def convex_pieces_with_holes(shell: np.ndarray, holes: Sequence[np.ndarray] = (),
                             method: str = "auto") -> List[np.ndarray]:
    """Convex pieces that tile a validated polygon with holes exactly.

    Without holes this is :func:`convex_pieces` (CGAL).  With holes: GEOS's constrained
    Delaunay triangulation of the region (no Steiner points: the pieces' vertices are the
    input vertices), then Hertel-Mehlhorn merging, removing a diagonal whenever the two pieces
    it separates form a convex polygon; the area of the pieces is checked against the region's.

    Examples
    --------
    >>> sq = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    >>> hole = np.array([[1, 1], [3, 1], [3, 3], [1, 3]], float)
    >>> pieces = convex_pieces_with_holes(sq, [hole])
    >>> len(pieces) <= 8, sum(signed_area(p) for p in pieces)
    (True, 12.0)
    """
    if not len(holes):
        return convex_pieces(shell, method)
    region = to_shapely(shell, holes)
    tris = shapely.constrained_delaunay_triangles(region)
    index: dict = {}
    verts: List[Tuple[float, float]] = []

    def vid(xy) -> int:
        key = (float(xy[0]), float(xy[1]))
        if key not in index:
            index[key] = len(verts)
            verts.append(key)
        return index[key]

    pieces: dict = {}
    for k, t in enumerate(shapely.get_parts(tris)):
        c = np.asarray(t.exterior.coords)[:3]
        if (c[1, 0] - c[0, 0]) * (c[2, 1] - c[0, 1]) - (c[1, 1] - c[0, 1]) * (c[2, 0] - c[0, 0]) < 0:
            c = c[::-1]
        pieces[k] = [vid(v) for v in c]
    xy = np.asarray(verts, float)
    owner = {}  # directed edge -> piece holding it
    for k, cyc in pieces.items():
        for a, b in zip(cyc, cyc[1:] + cyc[:1]):
            owner[(a, b)] = k
    diagonals = sorted({(a, b) for (a, b) in owner if (b, a) in owner and a < b},
                       key=lambda e: -float(np.hypot(*(xy[e[0]] - xy[e[1]]))))

    def convex_at(prev: int, at: int, nxt: int) -> bool:
        u, v = xy[at] - xy[prev], xy[nxt] - xy[at]
        return u[0] * v[1] - u[1] * v[0] >= 0.0

    for a, b in diagonals:
        p, q = owner.get((a, b)), owner.get((b, a))
        if p is None or q is None or p == q:
            continue
        P, Q = pieces[p], pieces[q]
        i, j = P.index(a), Q.index(b)
        # P runs a -> b; walk P from b round to a, then Q from a round to b
        p_path = P[(i + 1):] + P[:(i + 1)]      # b ... a
        q_path = Q[(j + 1):] + Q[:(j + 1)]      # a ... b
        merged = p_path + q_path[1:-1]
        m = len(merged)
        ia, ib = len(p_path) - 1, 0
        if not (convex_at(merged[ia - 1], merged[ia], merged[(ia + 1) % m])
                and convex_at(merged[ib - 1], merged[ib], merged[(ib + 1) % m])):
            continue
        del pieces[q]
        del owner[(a, b)], owner[(b, a)]
        pieces[p] = merged
        for u, v in zip(merged, merged[1:] + merged[:1]):
            owner[(u, v)] = p
    out = [_drop_collinear(np.ascontiguousarray(xy[cyc])) for cyc in pieces.values()]
    total = sum(signed_area(c) for c in out)
    if not abs(total - region.area) <= PARTITION_AREA_RTOL * region.area:
        raise GeometryError(f"convex decomposition lost area ({total} of {region.area}); "
                            "the polygon is too degenerate")
    return out


def _drop_collinear(arr: np.ndarray) -> np.ndarray:
    while len(arr) >= 3:
        prev, nxt = np.roll(arr, 1, axis=0), np.roll(arr, -1, axis=0)
        a, b = arr - prev, nxt - arr
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        la, lb = np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1])
        # collinear and continuing forward (a spike that reverses is kept: it is not simple)
        drop = (np.abs(cross) <= COLLINEAR_RTOL * la * lb) & ((a * b).sum(1) > 0)
        if not drop.any():
            break
        # drop one of each run at a time so that neighbours are re-tested
        idx = int(np.flatnonzero(drop)[0])
        arr = np.delete(arr, idx, axis=0)
    return arr


def convex_pieces(poly: np.ndarray, method: str = "auto") -> List[np.ndarray]:
    """Convex decomposition of a validated polygon with CGAL Partition_2.

    Parameters
    ----------
    poly : numpy.ndarray
        Counter-clockwise simple polygon (see :func:`validate_polygon`).
    method : {"auto", "optimal", "greene", "hertel-mehlhorn"}
        ``"optimal"`` (fewest pieces, O(n^4)) is used by ``"auto"`` up to 40 vertices,
        Hertel-Mehlhorn above.

    Examples
    --------
    >>> L = validate_polygon([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]])
    >>> len(convex_pieces(L))
    2
    """
    if method == "auto":
        method = "optimal" if len(poly) <= 40 else "hertel-mehlhorn"
    if method not in ("optimal", "greene", "hertel-mehlhorn"):
        raise GeometryError(f"unknown convex partition method {method!r}")
    return [np.ascontiguousarray(p) for p in _core.convex_partition(np.ascontiguousarray(poly, float), method)]


def pack_pieces(pieces: Sequence[np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
    """Stack convex pieces into one vertex array and offsets, the core's layout."""
    xy = np.ascontiguousarray(np.concatenate(pieces, axis=0), dtype=float)
    off = np.zeros(len(pieces) + 1, dtype=np.int64)
    off[1:] = np.cumsum([len(p) for p in pieces])
    return xy, off


def transform_polygon(local: np.ndarray, pose: ArrayLike) -> np.ndarray:
    """Place vertices given relative to the reference point at pose (x, y, theta)."""
    x, y, th = (float(v) for v in np.asarray(pose, dtype=float).reshape(3))
    c, s = np.cos(th), np.sin(th)
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.array([x, y])


def inscribed_convex(poly: np.ndarray) -> Optional[np.ndarray]:
    """A large convex polygon inside a counter-clockwise simple polygon, or None.

    Starts from the convex hull and cuts it, at each vertex of the polygon that lies inside
    it (reflex vertices first), along the line of one of that vertex's edges, keeping the
    polygon's side (the cut that keeps more area); then along any edge still crossing it.
    The result is verified to lie in the polygon (after shrinking it by a relative 1e-9), so
    it can serve as an extra convex piece for depth bounds: any convex subset of the part
    overlapping a convex subset of the gripper by depth d proves a collision for every
    motion smaller than d.
    """
    outer = shapely.Polygon(poly)
    P = outer.convex_hull
    if P.area <= outer.area * (1 + CONVEX_AREA_RTOL):
        return None  # already convex
    n = len(poly)
    big = 4.0 * float(np.ptp(poly, axis=0).max())

    def left_of(a, b):  # the half-plane left of the directed line a -> b
        d = (b - a) / np.linalg.norm(b - a)
        m = np.array([-d[1], d[0]])
        return shapely.Polygon([a - big * d, a + big * d, a + big * d + big * m, a - big * d + big * m])

    prev, nxt = np.roll(poly, 1, axis=0), np.roll(poly, -1, axis=0)
    turn = (poly[:, 0] - prev[:, 0]) * (nxt[:, 1] - poly[:, 1]) - (poly[:, 1] - prev[:, 1]) * (nxt[:, 0] - poly[:, 0])
    order = np.argsort(turn >= 0, kind="stable")  # reflex (right turn) first
    for _round in range(3):
        for i in order:
            if not P.contains(shapely.Point(poly[i])) or P.exterior.distance(shapely.Point(poly[i])) == 0:
                continue
            best = None
            for a, b in ((prev[i], poly[i]), (poly[i], nxt[i])):
                Q = P.intersection(left_of(a, b))
                if Q.geom_type == "Polygon" and not Q.is_empty and (best is None or Q.area > best.area):
                    best = Q
            if best is not None:
                P = best
        for i in range(n):  # edges still crossing the piece
            a, b = poly[i], poly[(i + 1) % n]
            if shapely.LineString([a, b]).crosses(P):
                Q = P.intersection(left_of(a, b))
                if Q.geom_type == "Polygon" and not Q.is_empty:
                    P = Q
        if P.difference(outer).area <= INSCRIBED_AREA_RTOL * outer.area:
            break
    if P.is_empty or P.geom_type != "Polygon":
        return None
    return _shrunk_inside(P, outer)


def _avoid_holes(piece: np.ndarray, shell: np.ndarray, holes: Sequence[np.ndarray]) -> Optional[np.ndarray]:
    """Cut a convex piece inside ``shell`` so that it misses every hole, verified in the region."""
    P = shapely.Polygon(piece)
    big = 4.0 * float(np.ptp(shell, axis=0).max())
    for h in holes:
        H = shapely.Polygon(h)
        if not P.intersects(H):
            continue
        hull = convex_hull(h)  # the hole lies left of each hull edge: keep the right side
        best = None
        for a, b in zip(hull, np.roll(hull, -1, axis=0)):
            d = (b - a) / np.linalg.norm(b - a)
            m = np.array([d[1], -d[0]])
            half = shapely.Polygon([a - big * d, a + big * d, a + big * d + big * m, a - big * d + big * m])
            Q = P.intersection(half)
            if Q.geom_type == "Polygon" and not Q.is_empty and (best is None or Q.area > best.area):
                best = Q
        if best is None:
            return None
        P = best
    return _shrunk_inside(P, to_shapely(shell, holes))


def depth_pieces(poly: np.ndarray, pieces: Sequence[np.ndarray],
                 holes: Sequence[np.ndarray] = ()) -> List[np.ndarray]:
    """The convex pieces used for penetration-depth bounds: the tiling ``pieces`` plus, when
    it is much larger than every piece, a large inscribed convex polygon.

    Depth bounds may use any convex subsets of the polygons (they need not tile); the
    collision tests keep to the tiling.  With ``holes``, the inscribed piece of the shell is
    cut clear of every hole (along an edge of the hole's convex hull) and verified to lie in
    the region.
    """
    extra = inscribed_convex(poly) if len(pieces) > 1 else None
    if extra is None and len(holes) and len(pieces) > 1:
        extra = np.ascontiguousarray(poly) if len(convex_hull(poly)) == len(poly) else None
    if extra is not None and len(holes):
        extra = _avoid_holes(extra, poly, holes)
    if extra is None:
        return list(pieces)
    largest = max(abs(signed_area(p)) for p in pieces)
    return list(pieces) + [extra] if signed_area(extra) > 1.5 * largest else list(pieces)


def _shrunk_inside(P, outer) -> Optional[np.ndarray]:
    """The convex polygon ``P`` shrunk by a relative 1e-9 about its centroid, as vertices,
    if it is valid and verified inside ``outer``; else None (an inscribed piece must be sound).
    """
    c = np.array(P.centroid.coords[0])
    verts = np.asarray(shapely.geometry.polygon.orient(P, 1.0).exterior.coords)[:-1]
    verts = c + (verts - c) * (1 - INSCRIBED_SHRINK)
    try:
        verts = validate_polygon(verts, "inscribed convex piece")
    except GeometryError:
        return None
    if not outer.contains(shapely.Polygon(verts)):
        return None
    return np.ascontiguousarray(verts)
