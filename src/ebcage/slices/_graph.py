"""Steps 2-4 of the slices: free slices, their lower-star graph, seams and the union-find (see
:mod:`ebcage.slices`).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Optional, Sequence, Tuple, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from .. import _core
from .._checks import check_int, check_poses
from ..errors import ParameterError, SoundnessError
from ..geometry import convex_pieces, convex_pieces_with_holes, pack_pieces
from ..options import MAX_SLABS, MAX_THREADS, ComplexOptions, thread_count
from ..persistence import VoidPairs, extract
from ..tolerances import (
    COORDINATE_RTOL,
    PARTITION_AREA_RTOL,
    SLICE_BOX_PAD_FRACTION,
    SLICE_MARGIN_FRACTION,
    SUM_CULL_FRACTION,
    TURN_SNAP_FRACTION,
)
from ._cores import convex_cores, eroded, inner_polygon, is_convex, polygon_rings, rotate_copies, vertex_count
from ._plan import slab_plan

if TYPE_CHECKING:  # pragma: no cover
    from ..scene import Scene

__all__ = ["SliceGraph", "minkowski_sums", "DEFAULT_SLABS", "DEFAULT_SUB", "MAX_PART_VERTICES", "MAX_PIECE_PAIRS"]

#: Slabs over the full turn (the synthesis's default) and rotated copies per slab of a convex part
#: and of any other (the copies' intersection of a non-convex part has many reflex vertices, so
#: many convex pieces; with one copy its erosion, rho (b - a) / 2, opened false gaps: on the random
#: L part of tests/test_slices.py seed 30, 0.78 of the escape route's level with one, 0.999 with two).
DEFAULT_SLABS = ComplexOptions.slices
DEFAULT_SUB = 8
NONCONVEX_SUB = 2
#: Beyond these the lower-bound slices use inner approximations: of the part (at most
#: PART_BUDGET vertices) when it has more than MAX_PART_VERTICES, and of each gripper polygon of
#: more than GRIPPER_BUDGET vertices when the pairs of convex pieces exceed MAX_PIECE_PAIRS.  The
#: synthesis skips the slices (and says so in ``stats``) only if they are still beyond both.
MAX_PART_VERTICES = 400
MAX_PIECE_PAIRS = 1000
PART_BUDGET = 160
GRIPPER_BUDGET = 64
_SHAPES: "OrderedDict[Tuple, _Shapes]" = OrderedDict()
#: The slices' own thread pool: at most this many workers (GEOS's vectorised calls and the core
#: release the GIL, so slabs in contiguous chunks build side by side), and only for at least
#: PARALLEL_MIN slabs or angles and PARALLEL_MIN_SUMS sums of convex pieces (a convex part's
#: few sums a slab leave its time in numpy, under the GIL: the cup's first graph was slower in
#: two threads than in one), in CHUNKS_PER_WORKER chunks a worker.
MAX_SLICE_THREADS = 4
PARALLEL_MIN = 8
PARALLEL_MIN_SUMS = 2000
CHUNKS_PER_WORKER = 3
_T = TypeVar("_T")


def slice_workers(threads: Optional[int]) -> int:
    """Workers of the slices' pool for a thread count (0 or None: the machine's cores), at most
    :data:`MAX_SLICE_THREADS`.

    Examples
    --------
    >>> slice_workers(1), slice_workers(3), slice_workers(64)
    (1, 3, 4)
    """
    n = thread_count(check_int(0 if threads is None else threads, "threads", 0, MAX_THREADS))
    return max(1, min(n, MAX_SLICE_THREADS))


def chunked(count: int, workers: int, run: Callable[[int, int], _T]) -> List[_T]:
    """``run(a, b)`` over contiguous chunks ``[a, b)`` of ``range(count)``, results in order: one
    chunk (this thread) for one worker or fewer than :data:`PARALLEL_MIN` items, else
    :data:`CHUNKS_PER_WORKER` chunks a worker in a pool of ``workers`` threads (slabs differ in
    cost: smaller chunks even the load out).

    Examples
    --------
    >>> parts = chunked(10, 2, lambda a, b: list(range(a, b)))
    >>> len(parts), sum(parts, []) == list(range(10))
    (6, True)
    >>> chunked(10, 1, lambda a, b: (a, b))
    [(0, 10)]
    """
    if workers <= 1 or count < PARALLEL_MIN:
        return [run(0, count)]
    cuts = np.linspace(0, count, min(CHUNKS_PER_WORKER * workers, count) + 1).round().astype(int)
    with ThreadPoolExecutor(min(workers, len(cuts) - 1), thread_name_prefix="ebcage-slabs") as pool:
        futures = [pool.submit(run, int(a), int(b)) for a, b in zip(cuts[:-1], cuts[1:])]
        return [f.result() for f in futures]


@dataclass(frozen=True)
class _Shapes:
    """The polygons a slice graph uses, in the part's frame and the gripper's: the part (shapely),
    its convex pieces, the gripper's convex pieces, and what was simplified (None: nothing).
    """

    part: Any
    part_pieces: List[np.ndarray]
    gripper_pieces: List[np.ndarray]
    simplified: Optional[str] = None


#: Polygons without holes of up to this many vertices are tiled for the slices by CGAL's optimal
#: convex partition (O(n^4): about 0.1 s at 100 vertices, once per scene; the scene's own tilings
#: use it up to 40): the sums per slab grow with the product of the pieces, and a 50-vertex
#: sawtooth has 46 pieces by Hertel-Mehlhorn, 25 optimal.
OPTIMAL_VERTICES = 100


def fewest_pieces(shell: np.ndarray, holes: Sequence[np.ndarray], tiling: List[np.ndarray]) -> List[np.ndarray]:
    """``tiling`` of the polygon, or CGAL's optimal convex partition where it has fewer pieces
    (polygons without holes of 41 to :data:`OPTIMAL_VERTICES` vertices).

    Examples
    --------
    >>> from ebcage.geometry import convex_pieces
    >>> t = np.linspace(0.0, 2.0 * np.pi, 60, endpoint=False)
    >>> star = np.column_stack([np.cos(t), np.sin(t)]) * (1.0 - 0.3 * (np.arange(60) % 2))[:, None]
    >>> len(fewest_pieces(star, [], convex_pieces(star, "hertel-mehlhorn"))) <= len(convex_pieces(star, "optimal"))
    True
    """
    from ..geometry import convex_pieces
    if len(holes) or len(tiling) <= 2 or not 40 < len(shell) <= OPTIMAL_VERTICES:
        return tiling
    best = convex_pieces(shell, "optimal")
    return best if len(best) < len(tiling) else tiling


def slice_shapes(scene: "Scene") -> _Shapes:
    """The scene's own polygons, or inner approximations of them beyond the limits above (sound:
    a part and a gripper inside the real ones only add free space; cached for the last few).
    """
    import shapely
    key = (scene.local_polygon.tobytes(), tuple(h.tobytes() for h in scene.local_holes),
           tuple(g.tobytes() for g in scene.gripper), tuple(h.tobytes() for gh in scene.gripper_holes for h in gh))
    with _CACHE_LOCK:
        if key in _SHAPES:
            return _SHAPES[key]
    part = shapely.Polygon(scene.local_polygon, list(scene.local_holes))
    part_pieces, notes = fewest_pieces(scene.local_polygon, scene.local_holes, scene._own_object_pieces), []
    n = vertex_count(part)
    if n > MAX_PART_VERTICES:
        inner = inner_polygon(part, PART_BUDGET)
        if inner is not None:
            part = inner
            part_pieces = [p for shell, holes in polygon_rings(inner) for p in convex_pieces_with_holes(shell, holes)]
            notes.append(f"part {n} -> {vertex_count(inner)} vertices")
    grip = [p for g, gh, tiling in zip(scene.gripper, scene.gripper_holes, scene._own_gripper_tilings)
            for p in fewest_pieces(g, gh, tiling)]
    if len(part_pieces) * len(grip) > MAX_PIECE_PAIRS:
        grip = []
        for i, (g, gh, tiling) in enumerate(zip(scene.gripper, scene.gripper_holes, scene._own_gripper_tilings)):
            poly = shapely.Polygon(g, list(gh))
            inner = inner_polygon(poly, GRIPPER_BUDGET) if len(tiling) > 1 else None
            if inner is None or inner is poly:
                grip += tiling
                continue
            grip += [p for shell, holes in polygon_rings(inner) for p in convex_pieces_with_holes(shell, holes)]
            notes.append(f"gripper polygon {i} {vertex_count(poly)} -> {vertex_count(inner)} vertices")
    out = _Shapes(part, part_pieces, grip, "; ".join(notes) or None)
    with _CACHE_LOCK:
        _SHAPES[key] = out
        while len(_SHAPES) > _CACHE_SCENES:
            _SHAPES.popitem(last=False)
    return out
_CACHE_LOCK = threading.Lock()
_WITNESS_LOCK = threading.Lock()
# Slabs and seams of the last few geometries, so that other potentials (push sweeps), other
# seeds and refinement rounds of the same part and gripper reuse them.
_CACHE: "OrderedDict[Tuple, Dict]" = OrderedDict()
_CACHE_SCENES = 8
# Refined graphs already built (SliceGraph._with_edges), the last few.
_REFINED: "OrderedDict[Tuple, Tuple[Any, Tuple]]" = OrderedDict()
_REFINED_GRAPHS = 16


def _geometry_cache(key: Tuple) -> Dict:
    with _CACHE_LOCK:
        if key in _CACHE:
            _CACHE.move_to_end(key)
        else:
            _CACHE[key] = {}
            while len(_CACHE) > _CACHE_SCENES:
                _CACHE.popitem(last=False)
        return _CACHE[key]


@dataclass
class _Slab:
    """One slab's free slice F (shapely) and what the graph needs of it, all independent of the
    potential: the triangles (t, 3, 2), the distinct vertices (v, 2), each triangle's vertex
    numbers (t, 3), the triangulation's edges (e, 2), the vertices on the box (the outside), and
    the collision-free candidate poses (w, 3) with the triangle holding each.
    """

    lo: float
    hi: float
    free: object
    triangles: np.ndarray
    vertices: np.ndarray = None  # type: ignore[assignment]
    corners: np.ndarray = None  # type: ignore[assignment]
    edges: np.ndarray = None  # type: ignore[assignment]
    on_box: np.ndarray = None  # type: ignore[assignment]
    witness: np.ndarray = None  # type: ignore[assignment]
    witness_triangle: np.ndarray = None  # type: ignore[assignment]
    #: triangles whose witnesses were already constructed from the exact free translations
    #: (:meth:`SliceGraph._add_exact_witnesses`; the same answer for every graph sharing the slab)
    searched: Any = None
    _tree: Any = None  # a shapely STRtree, built on first use

    def tables(self, box_lo: np.ndarray, box_hi: np.ndarray) -> None:
        tri = self.triangles
        flat = np.ascontiguousarray(tri.reshape(-1, 2))
        key = flat.view(np.dtype((np.void, 16))).ravel()   # vertices are shared bit for bit
        _, first, inv = np.unique(key, return_index=True, return_inverse=True)
        self.vertices = flat[first]
        self.corners = inv.reshape(-1, 3).astype(np.int64)
        c = self.corners
        e = np.sort(np.concatenate([c[:, [0, 1]], c[:, [1, 2]], c[:, [0, 2]]]), axis=1)
        self.edges = np.unique(e, axis=0) if len(e) else np.zeros((0, 2), np.int64)
        v = self.vertices
        self.on_box = np.flatnonzero(np.any(v == box_lo, axis=1) | np.any(v == box_hi, axis=1))

    def locate(self, xy: np.ndarray, margin: float) -> Tuple[np.ndarray, np.ndarray]:
        """(point, triangle) pairs: the triangles within ``margin`` of each point."""
        import shapely
        if not len(xy) or not len(self.triangles):
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        if self._tree is None:
            lo, hi = self.triangles.min(axis=1), self.triangles.max(axis=1)
            self._tree = shapely.STRtree(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
        m = margin
        p, t = self._tree.query(shapely.box(xy[:, 0] - m, xy[:, 1] - m, xy[:, 0] + m, xy[:, 1] + m))
        v, q = self.triangles[t], xy[p]
        d = np.roll(v, -1, axis=1) - v
        cross = d[:, :, 0] * (q[:, None, 1] - v[:, :, 1]) - d[:, :, 1] * (q[:, None, 0] - v[:, :, 0])
        orient = np.sign(d[:, 0, 0] * d[:, 1, 1] - d[:, 0, 1] * d[:, 1, 0])
        inside = np.all(cross * orient[:, None] >= -m * np.hypot(d[:, :, 0], d[:, :, 1]), axis=1)
        return p[inside], t[inside]


def _witnesses(slabs: List[_Slab], collision_free: Callable[[np.ndarray], np.ndarray]) -> None:
    """Each slab's candidate poses strictly inside its triangles, tested exactly (all slabs in
    one query): near each corner (the lowest one is the void's best pose for any potential) and
    the centre at the slab's middle angle; only triangles with none free try the others
    (farther in, at the slab's ends).
    """
    counts = [len(sl.triangles) for sl in slabs]
    tri = np.concatenate([sl.triangles for sl in slabs]) if sum(counts) else np.zeros((0, 3, 2))
    lo = np.repeat([sl.lo for sl in slabs], counts)
    hi = np.repeat([sl.hi for sl in slabs], counts)
    centre = tri.mean(axis=1)
    mid = 0.5 * (lo + hi)
    first = [(tri[:, j] + 0.01 * (centre - tri[:, j]), mid) for j in range(3)] + [(centre, mid)]
    later = [(tri[:, j] + 0.1 * (centre - tri[:, j]), mid) for j in range(3)]
    later += [(p, t) for p, _ in first for t in (lo, hi)]
    found_q, found_t = [], []
    todo = np.arange(len(tri))
    for batch in (first, later):
        if not len(todo):
            break
        q = np.concatenate([np.column_stack([p[todo], t[todo]]) for p, t in batch])
        owner = np.tile(todo, len(batch))
        free = collision_free(q)
        found_q.append(q[free])
        found_t.append(owner[free])
        todo = np.setdiff1d(todo, owner[free])
    q = np.concatenate(found_q) if found_q else np.zeros((0, 3))
    t = np.concatenate(found_t) if found_t else np.zeros(0, np.int64)
    start = np.concatenate([[0], np.cumsum(counts)])
    which = np.searchsorted(start, t, side="right") - 1      # the slab of each witness's triangle
    for k, sl in enumerate(slabs):
        mine = which == k
        sl.witness, sl.witness_triangle = q[mine], t[mine] - start[k]


def minkowski_sums(clouds: List[np.ndarray], group: ArrayLike, groups: int, pieces: List[np.ndarray],
                   cull_tol: float = -1.0, threads: int = 0) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The sums ``g - a`` of every convex piece g and every point cloud a (their convex hull),
    cloud by cloud in its group (slab), computed by the core in one call: (shapely polygons, the
    group of each, the cloud of each).  Their vertices are the rounded differences themselves
    (exact orientation tests, as GEOS's hulls of the same clouds), so the union covers no more.
    With ``cull_tol >= 0`` sums within ``cull_tol`` of a larger one of their group are left
    out (the union loses at most that sliver: the obstacles only shrink).  ``threads``: the
    core's, over the groups (0: every core; the result does not depend on it).

    Examples
    --------
    >>> sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> polys, group, cloud = minkowski_sums([sq, 0.5 * sq], [0, 0], 1, [sq], cull_tol=0.0)
    >>> [round(p.area, 3) for p in polys], group.tolist(), cloud.tolist()    # the smaller sum lies inside
    ([4.0], [0], [0])
    """
    import shapely
    if not clouds or not pieces:
        empty = np.zeros(0, np.int64)
        return np.zeros(0, dtype=object), empty, empty
    xy, off = pack_pieces(clouds)
    pxy, poff = pack_pieces(pieces)
    out = _core.convex_sums(xy, off, np.ascontiguousarray(group, np.int64), int(groups), pxy, poff, float(cull_tol),
                           int(threads))
    start = np.asarray(out.offsets)
    if len(start) < 2:
        empty = np.zeros(0, np.int64)
        return np.zeros(0, dtype=object), empty, empty
    # the polygons straight from closed rings (each first vertex repeated at its end): the same
    # geometries as linearrings then polygons, in one pass
    v = np.asarray(out.vertices)
    closed = np.insert(v, start[1:], v[start[:-1]], axis=0)
    count = len(start) - 1
    polygons = shapely.from_ragged_array(shapely.GeometryType.POLYGON, closed,
                                         (start + np.arange(count + 1), np.arange(count + 1)))
    return polygons, np.array(out.group), np.array(out.cloud)


def _core_pieces(shell: np.ndarray, holes: Sequence[np.ndarray]) -> List[np.ndarray]:
    """Convex pieces tiling a core: :func:`~ebcage.geometry.convex_pieces_with_holes`, except that
    a core without holes of more than 40 vertices (Hertel-Mehlhorn by default) takes Greene's
    partition when it has fewer pieces (both CGAL, both of the core's own vertices, well under a
    millisecond at 100 vertices): the sums per slab grow with the pieces, and Greene's has fewer
    for 46 of the screw's 90 cores (63.9 -> 59.4 pieces on average; CGAL's optimal partition would
    give 37, but takes 70 ms a core).
    """
    pieces = convex_pieces_with_holes(shell, holes)
    if len(holes) or len(shell) <= 40:
        return pieces
    greene = convex_pieces(shell, "greene")
    return greene if len(greene) < len(pieces) else pieces


def _union_rows(hulls: np.ndarray, owner: np.ndarray, n: int) -> np.ndarray:
    """Per row 0..n-1, the union of the polygons ``hulls[owner == row]`` (None where there are none):
    GEOS's cascaded union over a grid of rows, one call.
    """
    import shapely
    union = np.full(n, None, dtype=object)
    if len(hulls):
        order = np.argsort(owner, kind="stable")
        per = np.bincount(owner, minlength=n)
        grid = np.full((n, max(1, int(per.max()))), None, dtype=object)
        col = np.arange(len(order)) - np.repeat(np.cumsum(per) - per, per)
        grid[owner[order], col] = hulls[order]
        union = shapely.union_all(grid, axis=1)
        union[per == 0] = None
    return union


def _staged_union(hulls: np.ndarray, owner: np.ndarray, base: np.ndarray, stages: Sequence[float],
                  least: ArrayLike) -> np.ndarray:
    """Per row (slab) k, a polygon U_k with ``base[k] - U_k`` = ``base[k]`` minus the union of
    ``hulls[owner == k]`` (the same set up to GEOS's rounding), or None when nothing is to be taken.

    Rows of at least ``least`` polygons (a count, or one per row) are united in stages: each
    stage unites, with what is united already, the fraction ``stages[i]`` of the remaining ones,
    largest first; then a remaining polygon that does not meet ``base - union`` lies in the
    union already (or outside the base) and is dropped.  The last stage unites what is left.
    Every polygon united is one of the row's, and one dropped adds nothing to ``base - union``,
    so the difference is the plain one's (U_k itself may lack parts of the dropped polygons
    that lie outside the base).
    """
    import shapely
    n = len(base)
    per = np.bincount(owner, minlength=n)
    big = per >= np.broadcast_to(np.asarray(least, float), (n,))
    staged = big[owner]
    if not stages or not staged.any():
        return _union_rows(hulls, owner, n)
    rows = np.flatnonzero(big)
    done = np.full(n, None, dtype=object)
    alive = np.flatnonzero(staged)
    area = shapely.area(hulls)
    for frac in stages:
        o = owner[alive]
        order = np.lexsort((-area[alive], o))          # per row, largest first
        count = np.bincount(o, minlength=n)
        rank = np.empty(len(alive), np.int64)
        rank[order] = np.arange(len(alive)) - np.repeat(np.cumsum(count) - count, count)
        take = rank < np.ceil(frac * count[o])
        have = rows[np.array([done[r] is not None for r in rows], bool)]
        united = _union_rows(np.concatenate([done[have], hulls[alive[take]]]),
                             np.concatenate([have, o[take]]), n)
        done[rows] = united[rows]
        alive = alive[~take]
        if not len(alive):
            break
        # what the union so far leaves free of each row's base: private, so it may be prepared
        free = np.full(n, None, dtype=object)
        free[rows] = shapely.difference(base[rows], done[rows])
        shapely.prepare(free[rows])
        alive = alive[shapely.intersects(free[owner[alive]], hulls[alive])]
    rest = np.concatenate([np.flatnonzero(~staged), alive])
    have = rows[np.array([done[r] is not None for r in rows], bool)]
    return _union_rows(np.concatenate([hulls[rest], done[have]]), np.concatenate([owner[rest], have]), n)


@dataclass
class _Seam:
    """Where two consecutive slabs meet: the vertices of F_a & F_b, and the triangles of each
    slab holding them ((point, triangle) pairs).
    """

    points: np.ndarray
    in_a: Tuple[np.ndarray, np.ndarray]
    in_b: Tuple[np.ndarray, np.ndarray]


_G = TypeVar("_G", bound="SliceGraph")


class SliceGraph:
    """The slice graph of a scene for its potential (see the module docstring).

    Parameters
    ----------
    scene : Scene
    slabs : int or array_like
        The number of slabs over [0, 2 pi), placed by :func:`~ebcage.slices.slab_plan` (equal
        for a compact part; for a long thin one, more: fine ones where its edges lie parallel
        to the gripper's), or the increasing slab edges (first 0, last 2 pi).
    sub : int
        Rotated copies per slab (the erosion is rho (b - a) / (2 sub)); default
        :data:`DEFAULT_SUB` (8) for a convex part, :data:`NONCONVEX_SUB` (2) otherwise.
    margin : float, optional
        Absolute safety added to the erosion and taken from every value (default 1e-9 of
        the box size).
    threads : int, optional
        Threads of the build (default and 0: the machine's cores; 1: this thread alone, as
        :attr:`ComplexOptions.threads <ebcage.options.ComplexOptions>` asks): the slabs are
        built in contiguous chunks side by side by at most :data:`MAX_SLICE_THREADS` workers,
        and so are the exact free translations a witness search needs.  The graph does not
        depend on it.
    """

    def __init__(self, scene: "Scene", slabs: "int | ArrayLike" = DEFAULT_SLABS, sub: Optional[int] = None,
                 margin: Optional[float] = None, _cache: Optional[Dict[Tuple[Any, ...], Any]] = None,
                 threads: Optional[int] = None):
        import shapely
        self.scene = scene
        #: the thread count asked for (0: every core) and the workers of the slices' pool
        self.threads = check_int(0 if threads is None else threads, "threads", 0, MAX_THREADS)
        self.workers = slice_workers(self.threads)
        self._core_threads = self.threads   # the core's threads in the current step (1 inside a chunk)
        shapes = self._shapes_of(scene)
        self.simplified = shapes.simplified
        self._part_list = shapes.part_pieces
        convex_part = shapes.part.geom_type == "Polygon" and not len(shapes.part.interiors) \
            and len(shapes.part_pieces) == 1
        # a convex part's cores are half-plane intersections (exact erosion, no GEOS overlay)
        self._convex = np.asarray(shapes.part_pieces[0], float) if convex_part else None
        self.sub = (DEFAULT_SUB if convex_part else NONCONVEX_SUB) if sub is None else check_int(sub, "sub", 1, 64)
        if np.ndim(slabs) == 0:
            k = check_int(slabs, "slabs", 1, MAX_SLABS)
            edges = slab_plan(scene, k) if self._planned else np.linspace(0.0, 2.0 * math.pi, k + 1)
        else:
            edges = np.asarray(slabs, float)
            if edges.ndim != 1 or len(edges) < 2 or edges[0] != 0.0 or edges[-1] != 2.0 * math.pi \
                    or np.any(np.diff(edges) < 0.0) or (not self._zero_width and np.any(np.diff(edges) == 0.0)):
                raise ParameterError("slabs must be a count or increasing edges from 0 to 2 pi")
        self.edges = edges
        # a simplified scene's own polygons lie inside the originals: sound, and far fewer
        # vertices; so do the inner approximations beyond the limits (the erosion keeps the
        # true part's reach rho, which bounds the smaller part's)
        self._part = shapes.part
        self._rho = float(scene.rho)
        self._gripper = [np.asarray(p, float) for p in shapes.gripper_pieces]
        true = scene.original if scene.original is not None else scene
        pts = np.concatenate(true.gripper + scene.gripper)
        grow = 2.0 * self._rho + SLICE_BOX_PAD_FRACTION * float(np.ptp(pts, axis=0).max())
        self.box_lo, self.box_hi = pts.min(0) - grow, pts.max(0) + grow
        size = float(np.max(self.box_hi - self.box_lo))
        self.margin = SLICE_MARGIN_FRACTION * size if margin is None else float(margin)
        self._box = shapely.box(*self.box_lo, *self.box_hi)
        self._cache = _geometry_cache(self._cache_key()) if _cache is None else _cache
        self._build_slabs()
        self._build_graph()

    #: Whether slabs of zero width (repeated edges) are allowed.
    _zero_width = False
    #: Whether a count of slabs is placed by :func:`~ebcage.slices.slab_plan` (finer at the
    #: alignment angles for a part long over its thickness) rather than cut equal.
    _planned = True

    @staticmethod
    def _gripper_pieces(scene: "Scene") -> List[np.ndarray]:
        # a simplified scene's own polygons lie inside the originals: sound, and fewer vertices
        return scene._own_gripper_pieces

    @staticmethod
    def _part_pieces(scene: "Scene") -> List[np.ndarray]:
        return scene._own_object_pieces

    @classmethod
    def _shapes_of(cls, scene: "Scene") -> _Shapes:
        """The polygons this graph uses (:func:`slice_shapes`)."""
        return slice_shapes(scene)

    def _fallback(self) -> object:
        """What replaces a slice whose triangles do not cover it: the box holds every free point."""
        return self._box

    @classmethod
    def too_large(cls, scene: "Scene") -> Optional[str]:
        """Why the slices would be slow for this scene (None: they are not): the Minkowski sums
        per slab grow with the part's and the gripper's convex pieces.
        """
        shapes = cls._shapes_of(scene)
        pieces = len(shapes.part_pieces) * len(shapes.gripper_pieces)
        vertices = vertex_count(shapes.part)
        if vertices > MAX_PART_VERTICES or pieces > MAX_PIECE_PAIRS:
            return (f"the part has {vertices} vertices and {pieces} pairs of convex pieces with the gripper "
                    f"(at most {MAX_PART_VERTICES} and {MAX_PIECE_PAIRS}"
                    f"{', after inner approximation' if shapes.simplified else ''}): simplify it")
        return None

    @classmethod
    def slab_count(cls, scene: "Scene", slabs: int) -> int:
        """How many slabs a graph of ``slabs`` builds on ``scene``: 0 when ``slabs`` is 0 or the
        scene is :meth:`too_large`; otherwise the count :func:`~ebcage.slices.slab_plan` places
        (more than ``slabs`` for a part long over its thickness), what the memory estimate counts.

        Examples
        --------
        >>> from ebcage.library.scenes import cup_scene
        >>> SliceGraph.slab_count(cup_scene(), 90), SliceGraph.slab_count(cup_scene(), 0)
        (90, 0)
        """
        k = check_int(slabs, "slabs", 0, MAX_SLABS)
        if k == 0 or cls.too_large(scene) is not None:
            return 0
        return len(slab_plan(scene, k)) - 1 if cls._planned else k

    def _cache_key(self) -> Tuple:
        """What the slabs' geometry depends on (not the potential)."""
        return (self._part.wkb, tuple(g.tobytes() for g in self._gripper), self._rho, self.sub, self.margin,
                self.box_lo.tobytes(), self.box_hi.tobytes())

    # ------------------------------------------------------------------ geometry
    def _build_slabs(self) -> None:
        lo, hi = self.edges[:-1], self.edges[1:]
        todo = [i for i in range(len(lo)) if (lo[i], hi[i]) not in self._cache]
        if todo:
            lo_t, hi_t = lo[todo], hi[todo]
            outer = self._outer_slices(lo_t, hi_t)
            # contiguous chunks of slabs side by side (each slab's slice, triangles and
            # witnesses depend on that slab alone: the same as one chunk), the core's own
            # threads then one per chunk
            pool = self._pool_size(len(todo))
            self._core_threads = 1 if pool > 1 else self.threads
            try:
                made = [slab for part in chunked(len(todo), pool, lambda a, b: self._made_slabs(
                    lo_t[a:b], hi_t[a:b], outer[a:b])) for slab in part]
            finally:
                self._core_threads = self.threads
            self._check_outside(made)
            for i, slab in zip(todo, made):
                self._cache[(lo[i], hi[i])] = slab
                self._cache.setdefault(("slab keys",), []).append((lo[i], hi[i]))
        self._slabs = [self._cache[(lo[i], hi[i])] for i in range(len(lo))]
        self._seams = self._build_seams()

    def _pool_size(self, count: int) -> int:
        """Workers for ``count`` slabs or angles (1: this thread): :attr:`workers` if there are
        at least :data:`PARALLEL_MIN` of them and :data:`PARALLEL_MIN_SUMS` sums of pieces
        (estimated as the part's pieces times the gripper's a slab), else 1.  Inside the pool
        the core's own calls use one thread each; in this thread, the graph's :attr:`threads`.
        """
        sums = count * len(self._part_list) * len(self._gripper)
        return self.workers if count >= PARALLEL_MIN and sums >= PARALLEL_MIN_SUMS else 1

    def _made_slabs(self, lo: np.ndarray, hi: np.ndarray, outer: np.ndarray) -> List[_Slab]:
        """The slabs [lo_i, hi_i] built (their obstacles, free slices inside ``outer``, triangles,
        tables and witnesses), not yet checked nor cached.
        """
        hulls, owner = self._obstacles(lo, hi)
        free = self._free_slices(hulls, owner, outer)
        tc, index = self._triangulated(free)
        split = np.searchsorted(index, np.arange(len(lo) + 1))
        made = []
        for j in range(len(lo)):
            slab = _Slab(lo[j], hi[j], free[j], tc[split[j]:split[j + 1]])
            slab.tables(self.box_lo, self.box_hi)
            made.append(slab)
        self._finish_slabs(made)
        return made

    #: Whether a slab inside one already built starts from that one's free slice (sound for
    #: the lower bound: see :meth:`_outer_slices`; the routes' inner obstacles must not).
    _nested_reuse = True

    def _outer_slices(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Per slab [lo_i, hi_i], the free slice of the narrowest slab already built that holds
        it (a refined graph's split slabs: their parent), or None.  Sound: a translation free
        at some angle of the slab is free at an angle of the larger slab, so it lies in that
        slab's free slice; the new slice is that one minus the new obstacles.
        """
        out = np.full(len(lo), None, dtype=object)
        keys = self._cache.get(("slab keys",)) if self._nested_reuse else None
        if not keys:
            return out
        known = np.asarray(keys, float)
        inside = (known[None, :, 0] <= lo[:, None]) & (known[None, :, 1] >= hi[:, None]) & \
            ((known[None, :, 0] < lo[:, None]) | (known[None, :, 1] > hi[:, None]))
        width = np.where(inside, (known[:, 1] - known[:, 0])[None, :], np.inf)
        best = np.argmin(width, axis=1)
        for j in np.flatnonzero(inside.any(axis=1)):
            out[j] = self._cache[keys[best[j]]].free
        return out

    #: The staged union's batches (issue 24): per slab, this fraction of the sums not yet united,
    #: the largest by area, is united with what is already, and of the others only those that
    #: meet what that leaves free are kept (the rest lie in the obstacles already); then the
    #: kept ones are united.  Only slabs of at least STAGED_MIN sums are staged (on smaller ones
    #: the plain union is as fast), and only against the box: the sums that meet an outer slice
    #: mostly meet the free slice too, and staging them was slower (exact_free on the screw
    #: 0.75 -> 0.88 s).  Measured in docs/guide/slices-speed.md.
    STAGES = (0.15, 0.3, 0.5)
    STAGED_MIN = 32

    def _free_slices(self, hulls: np.ndarray, owner: np.ndarray, outer: np.ndarray) -> np.ndarray:
        """Each slab's free slice: the box (or the slab's ``outer`` slice, a superset of its
        free translations) minus the union of its obstacles.  Against an outer slice, only the
        obstacles that meet it are united: the others lie in its complement already (the same
        set, less union work).  Against the box the union is staged (:attr:`STAGES`): the same
        set, since a sum that misses what a batch's union leaves free lies inside that union.
        """
        import shapely
        base = np.array([self._box if o is None else o for o in outer], dtype=object)
        has = np.array([o is not None for o in outer], bool)
        if len(hulls):
            if has.any():
                # private prepared copies (bit for bit, through WKB): the outer slices are cached
                # and shared with other graphs, possibly in other threads
                base[has] = shapely.from_wkb(shapely.to_wkb(base[has]))
                shapely.prepare(base[has])
                keep = ~has[owner]
                rows = np.flatnonzero(has[owner])
                keep[rows] = shapely.intersects(base[owner[rows]], hulls[rows])
                hulls, owner = hulls[keep], owner[keep]
        union = _staged_union(hulls, owner, base, self.STAGES, np.where(has, np.inf, self.STAGED_MIN))
        return np.array([b if u is None or u.is_empty else shapely.difference(b, u)
                         for b, u in zip(base, union)], dtype=object)

    def _obstacles(self, lo: np.ndarray, hi: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Convex polygons (shapely) whose union is where the part collides at every angle of
        each slab (the sums g + (-p) of the cores' convex pieces p and the gripper's g), and the
        slab (row of ``lo``) of each.
        """
        import shapely
        cores, erosion = self.cores(lo, hi)
        pieces: List[np.ndarray] = []
        owner: List[int] = []
        for j, core in enumerate(cores):
            for shell, holes in polygon_rings(core):
                if not holes and is_convex(shell):
                    # Douglas-Peucker keeps a subset of the vertices: inside a convex core
                    kept = shapely.simplify(shapely.Polygon(shell), 0.5 * erosion[j], preserve_topology=False)
                    mine = [np.asarray(kept.exterior.coords)[:-1]] if kept.area > 0 else [shell]
                else:
                    mine = _core_pieces(shell, holes)
                pieces += mine
                owner += [j] * len(mine)
        # sums inside another one of their slab add nothing to the union; leaving out those
        # within a sliver far below the margin only shrinks the obstacles
        hulls, group, _ = minkowski_sums(pieces, owner, len(lo), self._gripper,
                                         cull_tol=SUM_CULL_FRACTION * self.margin, threads=self._core_threads)
        return hulls, group

    def _check_outside(self, made: List[_Slab]) -> None:
        """The outside is reached only through vertices exactly on the box: if GEOS moved the
        box's corners (every slice holds them: the obstacles stay 2 rho inside the box), every
        pose would look caged.  Fail loudly rather than certify that.
        """
        corners = np.array([[self.box_lo[0], self.box_lo[1]], [self.box_hi[0], self.box_lo[1]],
                            [self.box_hi[0], self.box_hi[1]], [self.box_lo[0], self.box_hi[1]]])
        for sl in made:
            found = (sl.vertices[None, :, :] == corners[:, None, :]).all(axis=2).any(axis=1)
            if not found.all():
                raise SoundnessError(
                    f"slices: the slab [{sl.lo:.6g}, {sl.hi:.6g}] has {int(found.sum())} of the box's 4 corners "
                    "among its vertices, so its outside would not be reached (a bug; run with slices=0 and "
                    "report the scene)")

    def _finish_slabs(self, made: List[_Slab]) -> None:
        """Per slab, its collision-free candidate poses (the voids' witnesses)."""
        _witnesses(made, lambda q: self._collision_free(q, self._core_threads))

    def _collision_free(self, q: np.ndarray, threads: Optional[int] = None) -> np.ndarray:
        """The scene's exact test (its boundaries first: fast on a many-vertex part whose convex
        tiling is long slivers, where the slices use an inner approximation of it), with the
        graph's :attr:`threads` unless told.
        """
        return self.scene.collision_free(q, self.threads if threads is None else threads)

    def _build_seams(self) -> List[Optional[_Seam]]:
        """The seam after each slab (None for a single slab: it meets itself)."""
        import shapely
        k = len(self._slabs)
        if k == 1:
            return [None]
        keys = [(self._slabs[i].lo, self._slabs[i].hi, self._slabs[(i + 1) % k].lo, self._slabs[(i + 1) % k].hi)
                for i in range(k)]
        todo = [i for i in range(k) if ("seam",) + keys[i] not in self._cache]
        if todo:
            a = np.array([self._slabs[i].free for i in todo], dtype=object)
            b = np.array([self._slabs[(i + 1) % k].free for i in todo], dtype=object)
            pts, which = shapely.get_coordinates(shapely.intersection(a, b), return_index=True)
            split = np.searchsorted(which, np.arange(len(todo) + 1))
            for j, i in enumerate(todo):
                xy = np.unique(pts[split[j]:split[j + 1]], axis=0)
                self._cache[("seam",) + keys[i]] = _Seam(xy, self._slabs[i].locate(xy, self.margin),
                                                         self._slabs[(i + 1) % k].locate(xy, self.margin))
        return [self._cache[("seam",) + keys[i]] for i in range(k)]

    def cores(self, a: np.ndarray, b: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """The part's cores over the slabs [a_i, b_i] (shapely) and their erosions (step 1)."""
        import shapely
        a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
        frac = (np.arange(self.sub) + 0.5) / self.sub      # the middles of sub equal parts
        angles = a[:, None] + (b - a)[:, None] * frac[None, :]
        erosion = self._rho * (b - a) / (2.0 * self.sub) + self.margin
        if self._convex is not None:
            return convex_cores(self._convex, angles, erosion), erosion
        cores = shapely.intersection_all(rotate_copies(self._part, angles.ravel()).reshape(len(a), -1), axis=1)
        return eroded(cores, erosion, self.margin), erosion

    def _triangulated(self, free: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """GEOS's constrained Delaunay triangles of each free slice (t, 3, 2) and their slice.
        A slice whose triangles do not cover it (their area differs) is replaced by
        :meth:`_fallback`: here the whole box (the graph must hold every free point, and the box
        holds them all); the free slices' routes use none.
        """
        import shapely
        tris, index = shapely.get_parts(shapely.constrained_delaunay_triangles(free), return_index=True)
        tc = shapely.get_coordinates(tris).reshape(-1, 4, 2)[:, :3]
        d1, d2 = tc[:, 1] - tc[:, 0], tc[:, 2] - tc[:, 0]
        area = np.bincount(index, np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / 2.0, minlength=len(free))
        want = shapely.area(free)
        bad = np.flatnonzero(np.abs(area - want) > PARTITION_AREA_RTOL * self._box.area)
        if len(bad):
            free[bad] = self._fallback()
            return self._triangulated(free)
        return tc, index

    def _build_graph(self) -> None:
        a, b = self.scene.gradient()
        slabs, k = self._slabs, len(self._slabs)
        n_vert = np.array([len(sl.vertices) for sl in slabs])
        offset = np.concatenate([[0], np.cumsum(n_vert)])
        xy = np.concatenate([sl.vertices for sl in slabs])
        value = a * xy[:, 0] + b * xy[:, 1]
        def stacked(arrays: List[np.ndarray]) -> np.ndarray:   # per-slab vertex numbers made global
            return np.concatenate(arrays) + np.repeat(offset[:-1], [len(x) for x in arrays]).reshape(
                (-1,) + (1,) * (arrays[0].ndim - 1))
        corners = stacked([sl.corners for sl in slabs])
        n_tri = np.array([len(sl.corners) for sl in slabs])
        tri_offset = np.concatenate([[0], np.cumsum(n_tri)])
        low = corners[np.arange(len(corners)), np.argmin(value[corners], axis=1)]   # each triangle's lowest vertex
        lows = [low[tri_offset[i]:tri_offset[i + 1]] for i in range(k)]
        edges = stacked([sl.edges for sl in slabs])
        on_box = stacked([sl.on_box for sl in slabs])
        src: List[np.ndarray] = [edges[:, 0], on_box]      # the box's corners join the outside (-1)
        dst: List[np.ndarray] = [edges[:, 1], np.full(len(on_box), -1)]
        aux_value: List[np.ndarray] = []
        aux_xy: List[np.ndarray] = [xy]
        aux_slab: List[int] = []
        n_nodes = len(value)
        for i, seam in enumerate(self._seams):
            if seam is None:
                continue
            # every vertex of F_i & F_i+1 joins, at its potential, the triangles holding it on
            # both sides (through an auxiliary node of that value)
            aux = n_nodes + np.arange(len(seam.points))
            aux_value.append(a * seam.points[:, 0] + b * seam.points[:, 1])
            aux_xy.append(seam.points)
            aux_slab += [i] * len(seam.points)
            for side, (p, t) in ((i, seam.in_a), ((i + 1) % k, seam.in_b)):
                src.append(aux[p])
                dst.append(lows[side][t])
            n_nodes += len(seam.points)
        tol = self._value_margin()
        self.node_value = np.concatenate([value] + aux_value) - tol
        edge_node = np.concatenate(src).astype(np.int32)
        edge_other = np.concatenate(dst).astype(np.int32)
        # an edge opens at the higher of its ends (the core raises it to its nodes' values)
        edge_value = np.full(len(edge_node), -np.inf)
        self.n_vertex_nodes = len(value)
        # each node's translation and slab (an auxiliary node's: the first of its two)
        self.node_xy = np.concatenate(aux_xy)
        self.node_slab = np.concatenate([np.repeat(np.arange(k), n_vert), np.asarray(aux_slab, np.int64)])
        self._lows = lows
        self._low, self._tri_offset, self._tol = low, tri_offset, tol
        self._edge_node, self._edge_other, self._edge_value = edge_node, edge_other, edge_value
        self.__dict__.pop("_orders", None)    # the sweep's orders are this graph's
        self._persist()
        if self._exact_search:
            self._exact_witness_pass()

    def _persist(self) -> None:
        """The union-find, with per node the lowest collision-free candidate pose of the
        triangles it is lowest of (the voids' witnesses).  The escape levels do not depend on
        the candidates, only each void's best node does.
        """
        a, b = self.scene.gradient()
        slabs = self._slabs
        cand = np.full(len(self.node_value), np.inf)
        self.node_pose = np.full((len(self.node_value), 3), np.nan)
        with _WITNESS_LOCK:   # another graph (a synthesis's slice thread) may be adding to the cached slabs
            pairs_of = [(sl.witness, sl.witness_triangle) for sl in slabs]
        wq = np.concatenate([w for w, _ in pairs_of])
        owner = self._low[np.concatenate([t for _, t in pairs_of]) +
                          np.repeat(self._tri_offset[:-1], [len(w) for w, _ in pairs_of])]
        if len(wq):
            pv = a * wq[:, 0] + b * wq[:, 1]
            order = np.lexsort((pv, owner))
            first = order[np.unique(owner[order], return_index=True)[1]]
            cand[owner[first]] = pv[first] - self._tol
            self.node_pose[owner[first]] = wq[first]
        order_nodes, order_edges = self._sweep_orders()
        out = _core.void_persistence(np.ascontiguousarray(self.node_value), self._edge_node, self._edge_other,
                                     self._edge_value, cand, order_nodes, order_edges)
        self.pairs = VoidPairs.from_core(out)

    def _sweep_orders(self) -> Tuple[np.ndarray, np.ndarray]:
        """The union-find's orders, which the witness rounds do not change (they only add
        candidates): the nodes by (value, index) and the edges by (opening level, index), each
        the level at which the core opens it (the highest of its value and its nodes').  Kept
        for the reruns; the core checks them and sorts itself if they are not exactly that.
        """
        orders = self.__dict__.get("_orders")
        if orders is None:
            value, node, other = self.node_value, self._edge_node, self._edge_other
            level = np.maximum(self._edge_value, value[node])
            level = np.where(other >= 0, np.maximum(level, value[np.maximum(other, 0)]), level)
            orders = (np.argsort(value, kind="stable").astype(np.int32),
                      np.argsort(level, kind="stable").astype(np.int32))
            self._orders = orders
        return orders

    #: Whether voids without a witness get one constructed from the exact free translations.
    _exact_search = True
    #: The witnesses its slabs held when it was built (:meth:`_witness_state`; refined graphs).
    _built_state: Optional[Tuple[Any, ...]] = None

    def _exact_witness_pass(self, rounds: int = 4, batch: int = 24) -> None:
        """Voids that hold free poses but no witness, or only one high in the void (thin free
        space: every candidate near a triangle's corners collides) get one constructed, not
        guessed: the lowest nodes of the
        void (its nodes share its escape level), lowest first, have their triangles cut by
        the exact free translations of the part at the slab's ends (:meth:`exact_free`), whose
        vertices, pulled slightly inwards, are tested exactly.
        Found poses join their slab's witnesses (cached: they do not depend on the potential).
        """
        tried = np.zeros(len(self.node_value), bool)
        nv = self.n_vertex_nodes
        a, b = self.scene.gradient()
        for _ in range(rounds):
            pairs = self.pairs
            at = self.node_pose[np.maximum(pairs.best, 0)]
            # no witness, or only one above the lowest quarter of the void's range (caged little or not at all)
            high = a * at[:, 0] + b * at[:, 1] > pairs.death + 0.25 * (pairs.birth - pairs.death)
            lacking = np.flatnonzero(((pairs.best < 0) | high) & (pairs.persistence > 0))
            if not len(lacking):
                return
            levels = np.unique(pairs.escape_level[pairs.node[lacking]])
            member = np.isin(self.pairs.escape_level[:nv], levels) & ~tried[:nv]
            nodes = np.flatnonzero(member)
            if not len(nodes):
                return
            # per void level, its lowest untried nodes
            lev = self.pairs.escape_level[nodes]
            order = np.lexsort((self.node_value[nodes], lev))
            nodes, lev = nodes[order], lev[order]
            rank = np.arange(len(nodes)) - np.searchsorted(lev, lev)
            nodes = nodes[rank < batch]
            tried[nodes] = True
            work = [(int(k), np.flatnonzero(np.isin(self._lows[k], nodes[self.node_slab[nodes] == k])))
                    for k in np.unique(self.node_slab[nodes])]
            if self._add_exact_witnesses_many(work):
                self._persist()

    def exact_free(self, theta: float) -> object:
        """The translations at which the part, at angle ``theta``, misses the gripper (the
        box minus the union of the sums g + (-p) of the scene's own convex pieces; shapely,
        cached per geometry).  Used to construct witnesses, which are then tested exactly,
        and resting poses: never as a certificate.
        """
        return self.exact_free_many([theta])[0]

    def exact_free_many(self, thetas: "Sequence[float] | np.ndarray") -> List[object]:
        """:meth:`exact_free` at each of ``thetas``: those not cached yet computed together (one
        vectorised union of a grid of rows, in contiguous chunks side by side; the same
        polygons as one angle at a time).
        """
        keys = [("exact", float(t)) for t in np.atleast_1d(np.asarray(thetas, float))]
        missing = np.array(sorted({k[1] for k in keys if k not in self._cache}), float)
        if len(missing):
            pool = self._pool_size(len(missing))
            threads = 1 if pool > 1 else self.threads
            polys = [p for part in chunked(len(missing), pool,
                                           lambda a, b: self._exact_free_batch(missing[a:b], threads)) for p in part]
            for t, poly in zip(missing, polys):
                self._cache.setdefault(("exact", float(t)), poly)
        return [self._cache[k] for k in keys]

    def _exact_free_batch(self, thetas: np.ndarray, threads: int) -> List[object]:
        """The exact free translations at each of ``thetas`` (uncached; ``threads``: the core's)."""
        n = len(self._part_list)
        placed = []
        for theta in thetas:
            c, s_ = math.cos(theta), math.sin(theta)
            rot = np.array([[c, -s_], [s_, c]])
            placed += [np.asarray(p, float) @ rot.T for p in self._part_list]
        sums, group, _ = minkowski_sums(placed, np.repeat(np.arange(len(thetas)), n), len(thetas), self._gripper,
                                        cull_tol=SUM_CULL_FRACTION * self.margin, threads=threads)
        # the slab holding theta: its obstacles lie inside these (its core inside the part
        # at theta), so its free slice holds the answer and only the sums meeting it count
        outer = np.full(len(thetas), None, dtype=object)
        if self._nested_reuse:
            for j, k in enumerate(self.slab_of(np.asarray(thetas, float))):
                outer[j] = self._slabs[int(k)].free
        return list(self._free_slices(sums, group, outer))

    def _add_exact_witnesses(self, k: int, tri: np.ndarray) -> int:
        """Witnesses for triangles ``tri`` of slab ``k`` from the exact free translations (see
        :meth:`_exact_witness_pass`); returns how many triangles got one.
        """
        return self._add_exact_witnesses_many([(k, tri)])

    def _add_exact_witnesses_many(self, work: List[Tuple[int, np.ndarray]]) -> int:
        """:meth:`_add_exact_witnesses` for each (slab, triangles) of ``work`` (distinct slabs):
        the exact free translations at their ends computed together, the searches side by side,
        their witnesses added in the order of ``work``.  Returns how many triangles got one.
        """
        todo = []
        with _WITNESS_LOCK:   # a refined graph shares its unchanged slabs: their searches are done
            for k, tri in work:
                sl = self._slabs[k]
                if sl.searched is not None:
                    tri = tri[~sl.searched[tri]]
                if len(tri):
                    todo.append((sl, tri))
        if not todo:
            return 0
        # the slabs' ends (each shared with a neighbour), all at once
        self.exact_free_many([t for sl, _ in todo for t in (sl.lo, sl.hi)])
        pool = self._pool_size(len(todo))
        self._core_threads = 1 if pool > 1 else self.threads
        try:
            found = [f for part in chunked(len(todo), pool, lambda a, b: [
                self._witness_candidates(sl, tri) for sl, tri in todo[a:b]]) for f in part]
        finally:
            self._core_threads = self.threads
        count = 0
        with _WITNESS_LOCK:
            for (sl, tri), (q, t) in zip(todo, found):
                if len(q):
                    sl.witness = np.concatenate([sl.witness, q])
                    sl.witness_triangle = np.concatenate([sl.witness_triangle, t])
                    count += int(len(np.unique(t)))
                if sl.searched is None:
                    sl.searched = np.zeros(len(sl.triangles), bool)
                sl.searched[tri] = True
        return count

    def _construct_witnesses(self, sl: _Slab, tri: np.ndarray) -> int:
        """The search of :meth:`_add_exact_witnesses` in slab ``sl``'s triangles ``tri``: its
        witnesses added, how many triangles got one returned.
        """
        q, t = self._witness_candidates(sl, tri)
        if not len(q):
            return 0
        with _WITNESS_LOCK:
            sl.witness = np.concatenate([sl.witness, q])
            sl.witness_triangle = np.concatenate([sl.witness_triangle, t])
        return int(len(np.unique(t)))

    def _witness_candidates(self, sl: _Slab, tri: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """The collision-free poses constructed in slab ``sl``'s triangles ``tri`` and the
        triangle of each (see :meth:`_exact_witness_pass`; the exact test with the core's
        threads of the current step).
        """
        import shapely
        polys = shapely.polygons(np.concatenate([sl.triangles[tri], sl.triangles[tri][:, :1]], axis=1))
        qs, ts = [], []
        for theta in (sl.lo, sl.hi):     # the slab's ends: each shared with a neighbour (cached)
            parts, which = shapely.get_parts(shapely.intersection(polys, self.exact_free(theta)), return_index=True)
            keep = shapely.area(parts) > 0.0
            parts, which = parts[keep], which[keep]
            if not len(parts):
                continue
            xy, owner = shapely.get_coordinates(parts, return_index=True)
            inner = shapely.get_coordinates(shapely.point_on_surface(parts))
            # vertices (the lowest is the lowest free point for any linear potential), pulled
            # towards a point inside, and that point itself
            xy = np.concatenate([xy + 1e-3 * (inner[owner] - xy), inner])
            owner = np.concatenate([owner, np.arange(len(parts))])
            qs.append(np.column_stack([xy, np.full(len(xy), theta)]))
            ts.append(tri[which[owner]])
        if not qs:
            return np.zeros((0, 3)), np.zeros(0, np.int64)
        q, t = np.concatenate(qs), np.concatenate(ts)
        free = self._collision_free(q, self._core_threads)
        return q[free], t[free]

    def _value_margin(self) -> float:
        a, b = self.scene.gradient()
        scale = float(np.max(np.abs(np.concatenate([self.box_lo, self.box_hi]))))
        return (abs(a) + abs(b)) * (self.margin + COORDINATE_RTOL * scale)

    # ------------------------------------------------------------------ queries
    def slab_of(self, theta: np.ndarray) -> np.ndarray:
        """Index of the slab holding each angle (mod 2 pi)."""
        t = np.mod(theta, 2.0 * math.pi)
        return np.clip(np.searchsorted(self.edges, t, side="right") - 1, 0, len(self.edges) - 2)

    def _pose_nodes(self, poses: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """(pose index, node) pairs: the lowest vertices of the triangles holding each pose, in
        its slab and in the neighbour whose edge is within rounding of its angle.
        """
        t = np.mod(poses[:, 2], 2.0 * math.pi)
        k = self.slab_of(t)
        n = len(self.edges) - 1
        idx = [np.arange(len(poses))]
        slab = [k]
        near_lo = np.abs(t - self.edges[k]) <= TURN_SNAP_FRACTION * 2 * math.pi
        near_hi = np.abs(self.edges[k + 1] - t) <= TURN_SNAP_FRACTION * 2 * math.pi
        near_hi |= np.abs(t - 2 * math.pi) <= TURN_SNAP_FRACTION * 2 * math.pi   # 2 pi - tiny is also 0
        idx += [np.flatnonzero(near_lo), np.flatnonzero(near_hi)]
        slab += [(k[near_lo] - 1) % n, (k[near_hi] + 1) % n]
        pi, si = np.concatenate(idx), np.concatenate(slab)
        out_p: List[np.ndarray] = []
        out_n: List[np.ndarray] = []
        for k_ in np.unique(si):
            rows = np.flatnonzero(si == k_)
            p, t = self._slabs[k_].locate(poses[pi[rows], :2], self.margin)
            out_p.append(pi[rows[p]])
            out_n.append(self._lows[k_][t])
        if not out_p:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.concatenate(out_p), np.concatenate(out_n)

    def escape_levels(self, poses: np.ndarray) -> np.ndarray:
        """Certified level each pose must reach to escape (inf: complete cage; -inf: not located)."""
        q = check_poses(poses)
        p, node = self._pose_nodes(q)
        level = np.full(len(q), np.inf)
        np.minimum.at(level, p, self.pairs.escape_level[node])
        level[np.setdiff1d(np.arange(len(q)), p)] = -np.inf
        return level

    def lower_bound(self, poses: np.ndarray) -> np.ndarray:
        """Certified lower bound on u* at each collision-free pose (inf: complete cage)."""
        q = check_poses(poses)
        with np.errstate(invalid="ignore"):
            u = self.escape_levels(q) - self.scene.potential_at(q)
        return np.where(np.isnan(u), 0.0, np.maximum(u, 0.0))

    def voids_of(self, poses: np.ndarray) -> np.ndarray:
        """The outermost void of the slice graph holding each pose: the component of its node
        just before it joins the outside, named by its elder node (-1: none).  Nested voids
        share their host's: two poses with the same void escape together.
        """
        q = check_poses(poses)
        p, node = self._pose_nodes(q)
        out = np.full(len(q), -1, np.int64)
        best = np.full(len(q), np.inf)
        outside = len(self.node_value)
        parent, merge, level = self.pairs.parent, self.pairs.merge_level, self.pairs.escape_level
        assert parent is not None and merge is not None  # the core's union-find gives its merge forest
        for i, v in zip(p, node):
            a = int(v)
            if level[a] > best[i]:
                continue
            while 0 <= parent[a] < outside and merge[a] < level[v]:
                a = int(parent[a])
            out[i], best[i] = a, level[v]
        return out

    def cages(self, threshold: float = 0.0) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The slice graph's own cages, highest energy first: (poses (n, 3), energies, pair indices).

        One per void with a collision-free witness, as the complex's voids are read
        (:func:`~ebcage.persistence.extract`).
        """
        idx, energy = extract(self.pairs, self.node_pose, self.scene.gradient(), threshold)
        poses = self.node_pose[self.pairs.best[idx]]
        if len(idx):   # a pose near a triangle's edge is also located in its neighbour: the lower
            energy = np.minimum(energy, self.lower_bound(poses))
        keep = energy > threshold
        return poses[keep], energy[keep], idx[keep]

    def refined_for(self: _G, poses: np.ndarray, rounds: int, parts: int = 4) -> _G:
        """Split, ``rounds`` times, the slabs where the poses' escapes are decided."""
        g = self
        for _ in range(check_int(rounds, "rounds", 0, 64)):
            slabs = g.refinement_slabs(poses)
            if not len(slabs):
                break
            g = g.refined(slabs, parts)
        return g

    def refinement_slabs(self, poses: np.ndarray) -> np.ndarray:
        """The slabs one round of :meth:`refined_for` splits: every pose's :meth:`decisive_slabs`."""
        per_pose = [self.decisive_slabs(q) for q in check_poses(poses)]
        return np.unique(np.concatenate(per_pose)) if per_pose else np.zeros(0, np.int64)

    def decisive_slabs(self, pose: np.ndarray) -> np.ndarray:
        """Slabs of the edge at which the pose's component joins the outside (empty if none)."""
        p, node = self._pose_nodes(check_poses(np.asarray(pose, float)[None]))
        if not len(node):
            return np.zeros(0, np.int64)
        v = int(node[np.argmin(self.pairs.escape_level[node])])
        if not np.isfinite(self.pairs.escape_level[v]):
            return np.zeros(0, np.int64)
        # up the merge forest to the component that joins the outside; its pair holds the edge
        parent, merge, outside = self.pairs.parent, self.pairs.merge_level, len(self.node_value)
        assert parent is not None and merge is not None  # the core's union-find gives its merge forest
        a = v
        while 0 <= parent[a] < outside and merge[a] < self.pairs.escape_level[v]:
            a = int(parent[a])
        hit = np.flatnonzero((self.pairs.node == a) & (self.pairs.edge >= 0))
        slabs: List[int] = []
        for e in self.pairs.edge[hit]:
            for end in (self._edge_node[e], self._edge_other[e]):
                if 0 <= end < self.n_vertex_nodes:
                    slabs.append(int(self.node_slab[end]))
                elif end >= self.n_vertex_nodes:   # an auxiliary node: the slabs on both sides
                    nb = self._edge_other[self._edge_node == end]
                    slabs += [int(self.node_slab[w]) for w in nb if 0 <= w < self.n_vertex_nodes]
        return np.unique(np.asarray(slabs, np.int64))

    def decisive_angles(self, pose: np.ndarray) -> np.ndarray:
        """The middle angles of the :meth:`decisive_slabs` of ``pose`` (empty if none): where
        an escape route's gates are worth refining.
        """
        k = self.decisive_slabs(pose)
        return 0.5 * (self.edges[k] + self.edges[k + 1])

    def refined(self: _G, slabs: np.ndarray, parts: int = 4) -> _G:
        """A new graph with the given slabs split into ``parts`` equal slabs (others reused)."""
        return self._with_edges(self.refined_edges(slabs, parts))

    def refined_edges(self, slabs: np.ndarray, parts: int = 4) -> np.ndarray:
        """The edges of :meth:`refined`'s graph."""
        edges = [self.edges[:1]]
        split = set(int(s) for s in np.atleast_1d(slabs))
        for i in range(len(self.edges) - 1):
            a, b = self.edges[i], self.edges[i + 1]
            edges.append(np.linspace(a, b, parts + 1)[1:] if i in split and b > a else np.array([b]))
        return np.concatenate(edges)

    def _with_edges(self: _G, edges: np.ndarray) -> _G:
        """The same kind of graph over other slabs, sharing this one's geometry cache; one built
        before for the same scene object, potential and cache is reused while its slabs are the
        cache's and hold the witnesses they held when it was built (a rebuild would give the same
        graph), and its own witness search ran to its end.
        """
        key = (type(self), np.asarray(edges, float).tobytes(), tuple(self.scene.gradient()), id(self.scene),
               self.sub, self.margin, id(self._cache))
        with _CACHE_LOCK:
            hit = _REFINED.get(key)
            if hit is not None:
                _REFINED.move_to_end(key)
        if hit is not None and hit[0].scene is self.scene and hit[0]._cache is self._cache \
                and hit[1] == hit[0]._witness_state():
            return hit[0]
        graph = type(self)(self.scene, edges, self.sub, self.margin, _cache=self._cache, threads=self.threads)
        graph._built_state = graph._witness_state()
        graph._remember()
        return graph

    def _remember(self) -> None:
        """Keep this graph for :meth:`_with_edges` (not one built on a speculative overlay of the
        cache, nor one a rebuild would not repeat: see :meth:`_search_settled`).
        """
        if getattr(self._cache, "speculative", False):
            return
        state = self._witness_state()
        if state != self._built_state or not self._settled(state):   # witnesses added since, or to search
            return
        key = (type(self), self.edges.tobytes(), tuple(self.scene.gradient()), id(self.scene), self.sub,
               self.margin, id(self._cache))
        with _CACHE_LOCK:
            _REFINED[key] = (self, state)
            while len(_REFINED) > _REFINED_GRAPHS:
                _REFINED.popitem(last=False)

    def _settled(self, state: Optional[Tuple[Any, ...]] = None) -> bool:
        """:meth:`_search_settled`, kept for the witness state it was found for."""
        state = self._witness_state() if state is None else state
        memo = self.__dict__.get("_settled_memo")
        if memo is None or memo[0] != state:
            memo = self.__dict__["_settled_memo"] = (state, self._search_settled())
        return bool(memo[1])

    def _search_settled(self, rounds: int = 4, batch: int = 24) -> bool:
        """Whether a graph built now on the same slabs would be this one: it starts from the
        witnesses this one ended with, so it differs only if its :meth:`_exact_witness_pass`
        would search a triangle not searched yet (the lowest ``rounds * batch`` nodes of each
        escape level of a void still lacking a witness, when nothing more is found).
        """
        if not self._exact_search:
            return True
        pairs, nv = self.pairs, self.n_vertex_nodes
        a, b = self.scene.gradient()
        at = self.node_pose[np.maximum(pairs.best, 0)]
        high = a * at[:, 0] + b * at[:, 1] > pairs.death + 0.25 * (pairs.birth - pairs.death)
        lacking = np.flatnonzero(((pairs.best < 0) | high) & (pairs.persistence > 0))
        if not len(lacking):
            return True
        nodes = np.flatnonzero(np.isin(pairs.escape_level[:nv], np.unique(pairs.escape_level[pairs.node[lacking]])))
        lev = pairs.escape_level[nodes]
        order = np.lexsort((self.node_value[nodes], lev))
        nodes, lev = nodes[order], lev[order]
        nodes = nodes[np.arange(len(nodes)) - np.searchsorted(lev, lev) < rounds * batch]
        for k in np.unique(self.node_slab[nodes]):
            tri = np.flatnonzero(np.isin(self._lows[k], nodes[self.node_slab[nodes] == k]))
            done = self._slabs[k].searched
            if len(tri) and (done is None or not done[tri].all()):
                return False
        return True

    def _witness_state(self) -> Tuple[Any, ...]:
        """Whether this graph's slabs are still the cache's, with the witnesses it saw."""
        owned = [self._cache.get((sl.lo, sl.hi)) is sl for sl in self._slabs]
        with _WITNESS_LOCK:
            return tuple((own, len(sl.witness), -1 if sl.searched is None else int(np.count_nonzero(sl.searched)))
                         for own, sl in zip(owned, self._slabs))

    @property
    def slabs(self) -> int:
        """Slabs of angles the turn is cut into."""
        return len(self.edges) - 1

    @property
    def triangles(self) -> int:
        """Triangles of the free slices over every slab."""
        return int(sum(len(sl.triangles) for sl in self._slabs))
