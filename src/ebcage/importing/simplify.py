"""Sound simplification: inner approximations of polygons (with holes) to a vertex budget.

The rings are oriented with the region on their left (shell counter-clockwise, holes
clockwise).  Two moves each remove one triangle T from the region and nothing else:

- *ear removal* at a convex vertex v between u and w (a left turn) replaces uv, vw by the
  chord uw: T = uvw.  When the closed T holds no other vertex of any ring, T lies in the
  region (no edge can enter it without a vertex inside: uv and vw are boundary edges and a
  segment cannot cross uw twice).
- *edge collapse* of an edge bc between two reflex vertices (right turns; a concave run of
  the shell, or any stretch of a convex hole) replaces a-b-c-d by a-x-d, x where the lines
  ab and dc meet beyond b and c: T = bxc, which lies in the region when it holds no other
  vertex and no edge crosses bx or xc.  x is nudged by a relative 1e-12 to the region side of
  both lines, so rounding can only remove a little more.

Smallest triangles first (Visvalingam's order), until the budget is met.  The result is a
region inside the original (checked with shapely): the shell moves inwards and holes grow.

Why it is sound: with a part O' inside O and a gripper G' inside G, every pose free for
(O, G) is free for (O', G'), so escaping the simplified scene is no harder than escaping the
real one and its certified lower bounds are lower bounds for the real scene.  The simplified
scene keeps the original part's centroid and mass as its reference and does its exact
collision tests on the original geometry (:class:`~ebcage.scene.Scene` ``original``), so the
cage poses it reports are collision-free for the real part and gripper.
"""

from __future__ import annotations

import heapq
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import shapely

from ..errors import GeometryError
from ..geometry import to_shapely, validate_polygon_with_holes
from ..scene import Scene
from ..tolerances import CORNER_NUDGE_FRACTION, EROSION_START_FRACTION

__all__ = ["DEFAULT_MAX_VERTICES", "simplify_inner", "simplify_scene_geometry", "shrink_warnings"]

#: vertices per polygon (shell and holes together) above which imported polygons are simplified
DEFAULT_MAX_VERTICES = 120


def _cross(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> float:
    return float((v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]))


#: polygons with more vertices than this are first reduced by an eroded, simplified copy
PRE_REDUCE = 4000


def _pre_reduce(shell: np.ndarray, holes: Sequence[np.ndarray]) -> Tuple[np.ndarray, Sequence[np.ndarray]]:
    """A copy of a large polygon with at most about :data:`PRE_REDUCE` vertices that lies
    inside it: eroded by d, then simplified (Douglas-Peucker, which moves the boundary by less
    than d / 2), with d doubled from 1e-5 of the size until the count fits; checked with
    shapely's ``covers`` and returned unchanged when no such copy is found (a thin part that
    the erosion would split).
    """
    region = to_shapely(shell, holes)
    size = float(np.ptp(np.asarray(shell, float), axis=0).max())
    d = EROSION_START_FRACTION * size
    for _ in range(16):
        copy = shapely.simplify(region.buffer(-d, quad_segs=2, join_style="mitre"), 0.45 * d,
                                preserve_topology=True)
        if not isinstance(copy, shapely.Polygon) or copy.is_empty or not copy.is_valid:
            break
        n = len(copy.exterior.coords) - 1 + sum(len(r.coords) - 1 for r in copy.interiors)
        if n <= PRE_REDUCE and region.covers(copy):
            try:
                return validate_polygon_with_holes(np.asarray(copy.exterior.coords)[:-1],
                                                   [np.asarray(r.coords)[:-1] for r in copy.interiors],
                                                   "simplified polygon")
            except GeometryError:
                break
        d *= 2.0
    return shell, holes


class _Near:
    """Indices of the vertices in a box: an STRtree over the vertices at its last build, plus
    those added since (checked directly; the tree is rebuilt when they become many), so each
    query costs what is near the box, not the whole polygon.
    """

    REBUILD = 256

    def __init__(self, pts: np.ndarray, count: int) -> None:
        self.pts = pts
        self._build(count)

    def _build(self, count: int) -> None:
        self.tree = shapely.STRtree(shapely.points(self.pts[:count]))
        self.built = count

    def query(self, lo: np.ndarray, hi: np.ndarray, count: int) -> np.ndarray:
        if count - self.built > self.REBUILD:
            self._build(count)
        idx = self.tree.query(shapely.box(lo[0], lo[1], hi[0], hi[1]))
        if count > self.built:
            extra = np.arange(self.built, count)
            q = self.pts[extra]
            idx = np.concatenate([idx, extra[np.all((q >= lo) & (q <= hi), axis=1)]])
        return idx


class _InnerSimplifier:
    """The rings of a region as linked vertices, and the two moves that shrink it (see the module
    docstring): a heap of candidate triangles, smallest first, each applied only when the region
    keeps it outside (no vertex inside, no edge across the new segments).
    """

    def __init__(self, rings: List[np.ndarray], tolerance: Optional[float]):
        n0 = sum(len(r) for r in rings)
        cap = 2 * n0  # edge collapses add one vertex and remove two
        self.pts = np.zeros((cap, 2))
        self.pts[:n0] = np.concatenate(rings)
        self.ring_of = np.zeros(cap, int)
        self.ring_of[:n0] = np.concatenate([np.full(len(r), k) for k, r in enumerate(rings)])
        start = np.cumsum([0] + [len(r) for r in rings])
        self.nxt = np.arange(cap) + 1
        self.prv = np.arange(cap) - 1
        for k in range(len(rings)):
            self.nxt[start[k + 1] - 1] = start[k]
            self.prv[start[k]] = start[k + 1] - 1
        self.alive = np.zeros(cap, bool)
        self.alive[:n0] = True
        self.rings, self.n0, self.count = len(rings), n0, n0
        self.size = np.diff(start).copy()
        self.total = int(self.size.sum())
        self.version = np.zeros(cap, int)
        self.tol = np.inf if tolerance is None else float(tolerance)
        self.scale = float(np.ptp(self.pts[:n0], axis=0).max())
        self.near = _Near(self.pts, n0)
        edge = np.hypot(*(self.pts[self.nxt[:n0]] - self.pts[:n0]).T)
        self.longest = float(edge.max()) if n0 else 0.0  # an upper bound on every edge's length

    def turn(self, v: int) -> float:
        return _cross(self.pts[self.prv[v]], self.pts[v], self.pts[self.nxt[v]])

    def collapse_point(self, b: int) -> Optional[np.ndarray]:
        """x for collapsing the edge b -> nxt[b], or None."""
        pts = self.pts
        a, c = self.prv[b], self.nxt[b]
        d = self.nxt[c]
        if d == a or self.turn(b) >= 0 or self.turn(c) >= 0:
            return None
        u, w = pts[b] - pts[a], pts[c] - pts[d]
        den = u[0] * w[1] - u[1] * w[0]
        if den == 0:
            return None
        r = pts[c] - pts[b]
        s_ = (r[0] * w[1] - r[1] * w[0]) / den   # x = b + s u = c + t w
        t_ = (r[0] * u[1] - r[1] * u[0]) / den
        if not (s_ > 0 and t_ > 0):
            return None
        x = pts[b] + s_ * u
        nu = np.array([-u[1], u[0]]) / np.hypot(*u)          # left of a -> b
        nw = np.array([w[1], -w[0]]) / np.hypot(*w)          # left of c -> d
        return x + CORNER_NUDGE_FRACTION * self.scale * (nu + nw)

    def candidates(self, v: int) -> List[Tuple[float, int, int]]:
        """(area, vertex, move) for removing v (move 0) or collapsing the edge v -> next (move 1)."""
        out = []
        c = self.turn(v)
        if c > 0:
            out.append((0.5 * c, 0))
        x = self.collapse_point(v)
        if x is not None:
            out.append((0.5 * abs(_cross(self.pts[v], x, self.pts[self.nxt[v]])), 1))
        return [(area, v, move) for area, move in out]

    def _alive_near(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        idx = self.near.query(lo, hi, self.count)
        return idx[self.alive[idx]]

    def _crossed(self, lo: np.ndarray, hi: np.ndarray, cuts: Sequence[Tuple[np.ndarray, np.ndarray]]) -> bool:
        """Whether a boundary edge crosses one of the segments ``cuts`` (inside the box lo, hi)."""
        # an edge crossing a cut has its start within the longest edge's length of the cut's box
        idx = self._alive_near(lo - self.longest, hi + self.longest)
        p, r = self.pts[idx], self.pts[self.nxt[idx]]
        for s0, s1 in cuts:
            e = s1 - s0
            o1 = e[0] * (p[:, 1] - s0[1]) - e[1] * (p[:, 0] - s0[0])
            o2 = e[0] * (r[:, 1] - s0[1]) - e[1] * (r[:, 0] - s0[0])
            f = r - p
            o3 = f[:, 0] * (s0[1] - p[:, 1]) - f[:, 1] * (s0[0] - p[:, 0])
            o4 = f[:, 0] * (s1[1] - p[:, 1]) - f[:, 1] * (s1[0] - p[:, 0])
            hit = (o1 * o2 < 0) & (o3 * o4 < 0)
            if hit.any():
                return True
        return False

    def clear(self, tri: np.ndarray, skip: Sequence[int], cuts: Sequence[Tuple[np.ndarray, np.ndarray]]) -> bool:
        """Whether the closed triangle holds no vertex but ``skip`` and no edge crosses ``cuts``."""
        lo, hi = tri.min(axis=0), tri.max(axis=0)
        idx = self._alive_near(lo, hi)
        q = self.pts[idx]
        a, b, c = tri
        d1 = (b[0] - a[0]) * (q[:, 1] - a[1]) - (b[1] - a[1]) * (q[:, 0] - a[0])
        d2 = (c[0] - b[0]) * (q[:, 1] - b[1]) - (c[1] - b[1]) * (q[:, 0] - b[0])
        d3 = (a[0] - c[0]) * (q[:, 1] - c[1]) - (a[1] - c[1]) * (q[:, 0] - c[0])
        sgn = 1.0 if _cross(a, b, c) > 0 else -1.0
        inside = (sgn * d1 >= 0) & (sgn * d2 >= 0) & (sgn * d3 >= 0)
        if inside.any() and not set(idx[inside].tolist()) <= set(skip):
            return False
        # no boundary edge may cross the new segments
        return not (cuts and self._crossed(lo, hi, cuts))

    def remove_vertex(self, v: int) -> Optional[List[int]]:
        """Ear removal at v: the vertices whose moves changed, [] when v is no longer convex, or
        None when the ear is blocked (too deep for the tolerance, or not clear).
        """
        pts, prv, nxt = self.pts, self.prv, self.nxt
        u, w = prv[v], nxt[v]
        if self.turn(v) <= 0:
            return []
        chord = float(np.hypot(*(pts[w] - pts[u])))
        if chord == 0 or self.turn(v) / chord > self.tol or not self.clear(pts[[u, v, w]], [u, v, w], []):
            return None
        self.alive[v] = False
        nxt[u], prv[w] = w, u
        self.longest = max(self.longest, chord)
        self.size[self.ring_of[v]] -= 1
        self.total -= 1
        return [u, w]

    def collapse_edge(self, v: int) -> Optional[List[int]]:
        """Edge collapse of v -> nxt[v]: as :meth:`remove_vertex`."""
        pts, prv, nxt = self.pts, self.prv, self.nxt
        b, c = v, nxt[v]
        a, d = prv[b], nxt[c]
        x = self.collapse_point(b)
        if x is None or self.size[self.ring_of[b]] <= 3:
            return []
        bc = float(np.hypot(*(pts[c] - pts[b])))
        if bc == 0 or abs(_cross(pts[b], pts[c], x)) / bc > self.tol \
                or not self.clear(np.array([pts[b], x, pts[c]]), [a, b, c, d], [(pts[b], x), (x, pts[c])]):
            return None
        k = self.count
        self.count += 1
        pts[k], self.ring_of[k], self.alive[k] = x, self.ring_of[b], True
        self.alive[b] = self.alive[c] = False
        nxt[a], prv[k], nxt[k], prv[d] = k, a, d, k
        self.longest = max(self.longest, float(np.hypot(*(x - pts[a]))), float(np.hypot(*(x - pts[d]))))
        self.size[self.ring_of[k]] -= 1
        self.total -= 1
        return [a, k, d]

    def _push(self, heap: List[Tuple[float, int, int, int]], v: int) -> None:
        for area, _, move in self.candidates(v):
            heapq.heappush(heap, (area, v, move, self.version[v]))

    def run(self, max_vertices: int) -> None:
        """Apply the smallest clear moves until the rings have ``max_vertices`` in all, or no move
        is left; a blocked move is tried again once another move has changed the rings.
        """
        heap: List[Tuple[float, int, int, int]] = []
        for v in range(self.n0):
            for area, _, move in self.candidates(v):
                heap.append((area, v, move, 0))
        heapq.heapify(heap)
        blocked: List[int] = []
        removed_since = 0
        while self.total > max_vertices:
            if not heap:
                if not blocked or removed_since == 0:
                    break
                for v in set(blocked):
                    if self.alive[v]:
                        self._push(heap, v)
                blocked, removed_since = [], 0
                continue
            _, v, move, ver = heapq.heappop(heap)
            if not self.alive[v] or ver != self.version[v] or self.size[self.ring_of[v]] <= 3:
                continue
            touched = self.remove_vertex(v) if move == 0 else self.collapse_edge(v)
            if touched is None:
                blocked.append(v)
                continue
            if not touched:
                continue
            removed_since += 1
            for y in touched:
                self.version[y] += 1
                for z in (y, self.prv[y]):  # the moves at y and the edge collapse ending at y
                    self._push(heap, z)

    def rings_left(self) -> List[np.ndarray]:
        """The rings as they are now, in the order and orientation they were given."""
        out = []
        for k in range(self.rings):
            v0 = int(np.flatnonzero(self.alive & (self.ring_of == k))[0])
            ring, v = [v0], self.nxt[v0]
            while v != v0:
                ring.append(v)
                v = self.nxt[v]
            out.append(self.pts[ring])
        return out


def simplify_inner(shell: np.ndarray, holes: Sequence[np.ndarray] = (), max_vertices: int = 64,
                   tolerance: Optional[float] = None) -> Tuple[np.ndarray, Tuple[np.ndarray, ...], float]:
    """An inner approximation of a validated polygon with holes, with at most ``max_vertices``
    vertices in all (if reachable: every ring keeps at least 3), or fewer when every further
    removal would move the boundary by more than ``tolerance``.

    Returns
    -------
    (shell, holes, hausdorff)
        The simplified region (validated) and its Hausdorff distance to the original.

    Raises
    ------
    GeometryError
        If the result is not inside the original (never expected; checked with shapely).

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    >>> disc = np.column_stack([np.cos(t), np.sin(t)])
    >>> shell, holes, h = simplify_inner(disc, (), 24)
    >>> len(shell), shapely.Polygon(disc).covers(shapely.Polygon(shell)), h < 0.05
    (24, True, True)
    """
    original = (shell, holes)
    if _count(shell, holes) > PRE_REDUCE and max_vertices < PRE_REDUCE:
        shell, holes = _pre_reduce(shell, holes)
    # rings oriented with the region on their left: shell CCW, holes CW
    rings = [np.asarray(shell, float)] + [np.asarray(h, float)[::-1] for h in holes]
    work = _InnerSimplifier(rings, tolerance)
    work.run(max_vertices)
    out = work.rings_left()
    new_shell, new_holes = validate_polygon_with_holes(out[0], [h[::-1] for h in out[1:]], "simplified polygon")
    before, after = to_shapely(*original), to_shapely(new_shell, new_holes)
    if not before.covers(after):
        raise GeometryError("simplified polygon is not inside the original (a bug; simplify with max_vertices=0)")
    return new_shell, new_holes, float(shapely.hausdorff_distance(before.boundary, after.boundary))


def _count(shell: np.ndarray, holes: Sequence[np.ndarray]) -> int:
    return len(shell) + sum(len(h) for h in holes)


def _area_kept(before: Tuple[np.ndarray, Sequence[np.ndarray]], after: Tuple[np.ndarray, Sequence[np.ndarray]]
               ) -> float:
    """The fraction of a polygon's area its inner approximation keeps."""
    return float(to_shapely(*after).area / max(to_shapely(*before).area, np.finfo(float).tiny))


#: An inner approximation keeping less of a polygon's area than this gets a warning line: the
#: bounds stay sound but the polygon no longer holds much (a budget too small for its holes, say).
AREA_KEPT_WARNING = 0.5


def shrink_warnings(record: Dict[str, Any]) -> List[str]:
    """The warning lines of a simplification ``record`` (:func:`simplify_scene_geometry`'s): one
    per polygon whose inner approximation keeps less than :data:`AREA_KEPT_WARNING` of its area.

    Examples
    --------
    >>> shrink_warnings({"max_vertices": {"object": 0, "gripper": 16},
    ...                  "gripper": {"0": {"vertices": [226, 18], "area_kept": 0.085}}})
    ["max_vertices=16 keeps 8 % of gripper polygon 0's area (226 -> 18 vertices): raise max_vertices"]
    """
    lines = []
    entries = [("object", "the part", record.get("object"))]
    entries += [("gripper", f"gripper polygon {i}", e) for i, e in record.get("gripper", {}).items()]
    for key, what, entry in entries:
        if entry is not None and entry.get("area_kept", 1.0) < AREA_KEPT_WARNING:
            n, m = entry["vertices"]
            lines.append(f"max_vertices={record['max_vertices'][key]} keeps {100 * entry['area_kept']:.0f} % of "
                         f"{what}'s area ({n} -> {m} vertices): raise max_vertices")
    return lines


def simplify_scene_geometry(exact: Scene, part_budget: int, gripper_budget: int
                            ) -> Optional[Tuple[Tuple[np.ndarray, Tuple[np.ndarray, ...]],
                                                List[Tuple[np.ndarray, Tuple[np.ndarray, ...]]], Dict[str, Any]]]:
    """Inner approximations of the part and each gripper polygon over their budgets (0: no
    limit), with a record of what changed; None when nothing needs simplifying.
    """
    record: Dict[str, Any] = {"method": "inner ear removal (simplified polygons lie inside the originals)",
                              "max_vertices": {"object": part_budget, "gripper": gripper_budget}}
    changed = False
    part = (exact.polygon, exact.holes)
    if part_budget and _count(*part) > part_budget:
        shell, holes, h = simplify_inner(*part, part_budget)
        record["object"] = {"vertices": [_count(*part), _count(shell, holes)], "hausdorff": h,
                            "area_kept": _area_kept(part, (shell, holes))}
        part, changed = (shell, holes), True
    shapes = []
    for i, (g, gh) in enumerate(zip(exact.gripper, exact.gripper_holes)):
        if gripper_budget and _count(g, gh) > gripper_budget:
            shell, holes, h = simplify_inner(g, gh, gripper_budget)
            record.setdefault("gripper", {})[str(i)] = {"vertices": [_count(g, gh), _count(shell, holes)],
                                                        "hausdorff": h,
                                                        "area_kept": _area_kept((g, gh), (shell, holes))}
            shapes.append((shell, holes))
            changed = True
        else:
            shapes.append((g, gh))
    if not changed:
        return None
    record["tolerance"] = max([record.get("object", {}).get("hausdorff", 0.0)]
                              + [r["hausdorff"] for r in record.get("gripper", {}).values()])
    return part, shapes, record
