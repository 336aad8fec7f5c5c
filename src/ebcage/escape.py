"""Explicit escape paths: certified upper bounds on the escape energy.

:func:`escape_path` searches a lattice of collision-free part poses for a path from a
given pose to a pose *beyond the gripper's reach* that minimises the highest potential
along it (a bottleneck, or minimax, path).  Every segment of the returned path is
certified collision-free over its whole length, so ``max P along the path - P(pose)`` is
an energy with which the part can provably escape: an **upper** bound on the minimum
escape energy, the counterpart of the lower bounds of :func:`ebcage.synthesize`.

Certification of a segment from ``q1`` to ``q2`` (translation ``dt``, rotation ``dth``
about the centroid): along it no point of the part moves by more than
``L = |dt| + rho |dth|`` (``rho`` the largest centroid-to-vertex distance; a chord is no
longer than its arc).  :func:`clearance` ``c(q)`` is a lower bound on the distance
between the placed part and the gripper, so every pose of the segment within motion
``c(q1)`` of ``q1`` or within ``c(q2)`` of ``q2`` is free: the segment is free if
``c(q1) + c(q2) > L`` (this contains the test ``c(q1) > L``).  Segments that fail are
bisected, each half certified the same way, down to a minimum length; a segment that
still fails is not used.  A pure translation with an end in contact (clearance 0), for
example out of a start pose that touches the gripper, is also accepted when the region
the part sweeps along it (per convex piece the convex hull of its two end placements) has
an interior disjoint from the gripper (exact separating-axis test, the same predicate as
:meth:`ebcage.Scene.collision_free`).

Examples
--------
>>> import ebcage
>>> from ebcage.escape import escape_path
>>> scene = ebcage.library.scenes.load("cup")
>>> res = escape_path(scene, (0.0, 0.05 * np.cos(np.pi / 32), 0.0))
>>> res.found, bool(res.upper >= 9.81 * 0.06)
(True, True)
"""

from __future__ import annotations

import heapq
import importlib.util
import itertools
import math
import time
from dataclasses import dataclass, replace
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._checks import check_choice, check_instance, check_int, check_number, check_pose
from .clearance import translation_is_free
from .errors import ParameterError
from .scene import Scene

__all__ = ["EscapePath", "escape_path", "Lattice", "SegmentCertifier", "LevelQueue", "LatticeEscapeSearch",
           "lattice_angles"]

# Steps of the lattice: (di, dj, dk) = +-u, +-v, +-theta (u, v: the lattice's translation axes).
_STEPS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.int64)
# Largest lattice (nodes) the dense search arrays may have, and the default resolution's aim.
_MAX_LATTICE = 40_000_000
_DEFAULT_LATTICE = 8_000_000
# Finer passes (narrow exits) only while the lattice stays below this many nodes.
_MAX_REFINED_LATTICE = 16_000_000


@dataclass(frozen=True)
class EscapePath:
    """Result of :func:`escape_path`.

    Attributes
    ----------
    upper : float or None
        ``max P along the path - P(pose)``: the part escapes with this energy, an upper
        bound on the minimum escape energy.  None when no path was found.
    path : numpy.ndarray, shape (k, 3)
        Poses ``(x, y, theta)``; ``path[0]`` is exactly the given pose, the last pose is
        beyond the gripper's reach.  Consecutive poses are joined by straight segments in
        (x, y, theta) (theta not wrapped), each certified free.  Only the start if not found.
    found : bool
        Whether a path was found within the budget.
    expanded : int
        Lattice poses expanded by the search (all passes).
    seconds : float
        Wall-clock time of the search.
    exhausted : bool
        True when the search ran out of reachable lattice poses (not out of budget): no
        path exists on these lattices.  This is not a proof that the part cannot escape.
    exit_direction : numpy.ndarray or None
        Unit vector (dx, dy): translating the part from the last pose along it never meets
        the gripper nor raises the potential (it leaves to infinity at no extra energy).
    resolution : tuple of float
        The lattice spacing ``(h, dtheta)`` of the pass that found the path (else the first).
    evaluated : int
        Poses at which the clearance was computed (lattice nodes and bisection points).
    method : str
        Which search found the path: ``"lattice(angle=45deg, h=0.0031)"`` (axis angle and
        spacing), ``"ompl(PRM+gaps, level bisection)"`` (the planner); ``""`` when none did.
    passes : int
        Lattice searches run (axis angles and spacings tried).
    """

    upper: Optional[float]
    path: np.ndarray
    found: bool
    expanded: int
    seconds: float
    exhausted: bool = False
    exit_direction: Optional[np.ndarray] = None
    resolution: Tuple[float, float] = (math.nan, math.nan)
    evaluated: int = 0
    method: str = ""
    passes: int = 1


def _resolution(scene: Scene, resolution: Union[None, float, Sequence[float]]) -> Tuple[float, float]:
    if resolution is None:
        # diameter/32, coarser only if the lattice over the reach box would pass _DEFAULT_LATTICE
        # nodes (a small part in a large gripper): nodes ~ area * 2 pi rho / h^3
        pts = np.concatenate(scene.gripper)
        span = pts.max(0) - pts.min(0) + 4.0 * scene.rho
        h_fit = (float(span[0] * span[1]) * 2.0 * math.pi * scene.rho / _DEFAULT_LATTICE) ** (1.0 / 3.0)
        h = max(scene.object_diameter / 32.0, h_fit)
        return h, h / scene.rho
    if np.ndim(resolution) == 0:
        h = check_number(resolution, "resolution", positive=True)
        return h, h / scene.rho
    vals = list(resolution)  # type: ignore[arg-type]
    if len(vals) != 2:
        raise ParameterError("resolution must be h or a pair (h, dtheta)")
    return (check_number(vals[0], "resolution h", positive=True),
            check_number(vals[1], "resolution dtheta", positive=True))


def lattice_angles(scene: Scene, most: int = 3) -> List[float]:
    """Axis angles (radians, in [0, pi/2)) for lattice searches: 0 and the directions of the
    gripper's longest edges, so that a slot at any angle has a lattice running along it.

    Examples
    --------
    >>> import ebcage
    >>> lattice_angles(ebcage.library.scenes.load("cup"))  # axis-aligned walls
    [0.0]
    """
    weight: dict = {}
    for poly in scene.gripper:
        d = np.roll(poly, -1, axis=0) - poly
        length = np.hypot(d[:, 0], d[:, 1])
        ang = np.mod(np.arctan2(d[:, 1], d[:, 0]), math.pi / 2)
        for a, w in zip(np.round(np.degrees(ang)) % 90, length):
            weight[float(a)] = weight.get(float(a), 0.0) + float(w)
    out = [0.0]
    for a, _ in sorted(weight.items(), key=lambda kv: -kv[1]):
        if len(out) >= most:
            break
        if all(min(abs(a - b), 90 - abs(a - b)) > 5.0 for b in np.degrees(out)):
            out.append(math.radians(a))
    return out


@dataclass(frozen=True)
class Lattice:
    """Poses ``origin + R(angle) (i h, j h) + (0, 0, k dth)`` with dense integer ids.

    ``i`` runs over ``[imin, imin + NI)``, ``j`` over ``[jmin, jmin + NJ)``, ``k`` over
    ``[0, K)`` with theta wrapping around ``2 pi``.  Node ``(0, 0, 0)`` is ``origin``.
    """

    origin: np.ndarray
    h: float
    dth: float
    K: int
    angle: float
    imin: int
    jmin: int
    NI: int
    NJ: int

    @classmethod
    def covering(cls, origin: np.ndarray, h: float, dth: float, angle: float, lo: np.ndarray,
                 hi: np.ndarray, margin: float) -> "Lattice":
        """The lattice whose (i, j) range covers the box ``[lo - margin, hi + margin]``."""
        K = max(8, int(math.ceil(2.0 * math.pi / dth - 1e-9)))
        corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]], float)
        c, s = math.cos(angle), math.sin(angle)
        rel = corners - origin[:2]
        u = (c * rel[:, 0] + s * rel[:, 1]) / h
        v = (-s * rel[:, 0] + c * rel[:, 1]) / h
        m = margin / h
        imin, imax = int(math.floor(u.min() - m)) - 2, int(math.ceil(u.max() + m)) + 2
        jmin, jmax = int(math.floor(v.min() - m)) - 2, int(math.ceil(v.max() + m)) + 2
        return cls(np.asarray(origin, float), float(h), 2.0 * math.pi / K, K, float(angle),
                   imin, jmin, imax - imin + 1, jmax - jmin + 1)

    @property
    def size(self) -> int:
        return self.NI * self.NJ * self.K

    @property
    def origin_id(self) -> int:
        return int((0 - self.imin) * self.NJ * self.K + (0 - self.jmin) * self.K)

    def decompose(self, ids: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Array indices (ii, jj, kk) of node ids (ii = i - imin, jj = j - jmin)."""
        return ids // (self.NJ * self.K), (ids // self.K) % self.NJ, ids % self.K

    def cell_xy(self) -> Tuple[np.ndarray, np.ndarray]:
        """World (x, y) of every (ii, jj) cell, as (NI, NJ) arrays."""
        i = (self.imin + np.arange(self.NI))[:, None] * self.h
        j = (self.jmin + np.arange(self.NJ))[None, :] * self.h
        c, s = math.cos(self.angle), math.sin(self.angle)
        return self.origin[0] + c * i - s * j, self.origin[1] + s * i + c * j

    def poses(self, ids: np.ndarray, dk: Optional[np.ndarray] = None) -> np.ndarray:
        """Poses of node ids; with ``dk`` theta is ``theta0 + (k + dk) dth`` (unwrapped)."""
        ii, jj, kk = self.decompose(ids)
        i, j = (ii + self.imin) * self.h, (jj + self.jmin) * self.h
        c, s = math.cos(self.angle), math.sin(self.angle)
        th = self.origin[2] + (kk if dk is None else kk + dk) * self.dth
        return np.column_stack([self.origin[0] + c * i - s * j, self.origin[1] + s * i + c * j, th])

    def neighbours(self, src: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Edges out of ``src``: (source, target, step code, theta step), inside the lattice."""
        ii, jj, kk = self.decompose(src)
        s = np.repeat(src, 6)
        code = np.tile(np.arange(6, dtype=np.int8), len(src))
        di, dj, dk = (_STEPS[code, c] for c in range(3))
        ni, nj = np.repeat(ii, 6) + di, np.repeat(jj, 6) + dj
        nk = (np.repeat(kk, 6) + dk) % self.K
        inside = (ni >= 0) & (ni < self.NI) & (nj >= 0) & (nj < self.NJ)
        tgt = ni * (self.NJ * self.K) + nj * self.K + nk
        return s[inside], tgt[inside], code[inside], dk[inside]

    def back(self, node: int, code: int) -> int:
        """The node from which step ``code`` leads to ``node``."""
        di, dj, dk = _STEPS[code]
        ii, jj, kk = self.decompose(np.int64(node))
        return int((ii - di) * self.NJ * self.K + (jj - dj) * self.K + (kk - dk) % self.K)

    def path_poses(self, codes: Sequence[int]) -> np.ndarray:
        """Poses along steps from the origin, keeping only the ends of straight runs."""
        steps = _STEPS[np.asarray(codes, dtype=np.int64)].reshape(-1, 3)
        cum = np.vstack([np.zeros((1, 3), np.int64), np.cumsum(steps, axis=0)])
        keep = np.ones(len(cum), dtype=bool)
        if len(codes) > 1:  # a run of certified unit steps is one certified segment
            keep[1:-1] = np.asarray(codes[1:]) != np.asarray(codes[:-1])
        cum = cum[keep]
        c, s = math.cos(self.angle), math.sin(self.angle)
        i, j = cum[:, 0] * self.h, cum[:, 1] * self.h
        path = np.column_stack([self.origin[0] + c * i - s * j, self.origin[1] + s * i + c * j,
                                self.origin[2] + cum[:, 2] * self.dth])
        path[0] = self.origin
        return path


class SegmentCertifier:
    """Certifies straight motions of the part collision-free (see the module docstring).

    Parameters
    ----------
    scene : Scene
    threads : int
        Threads of the clearance kernel.
    min_fraction : float
        Bisection stops at sub-segments of this fraction of a segment's length.
    """

    def __init__(self, scene: Scene, threads: int = 0, min_fraction: float = 1.0 / 64.0):
        self.scene, self.threads = scene, threads
        self.packed = scene._packed
        self.rho = scene.rho * (1.0 + 1e-12)
        self.max_depth = max(0, int(math.ceil(math.log2(1.0 / min_fraction) - 1e-9)))
        self.evaluated = 0

    def clearance(self, poses: np.ndarray) -> np.ndarray:
        """Lower bound on the part-gripper distance at each pose (0 when touching or overlapping)."""
        self.evaluated += len(poses)
        ox, oo, gx, go = self.packed
        return _core.clearance(ox, oo, gx, go, np.ascontiguousarray(poses), self.threads)

    def depth(self, poses: np.ndarray) -> np.ndarray:
        """Exact penetration depth at each pose (> 0: in collision)."""
        ox, oo, gx, go = self.packed
        return _core.penetration_depth(ox, oo, gx, go, np.ascontiguousarray(poses), self.threads)

    def length(self, qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
        """Largest distance any point of the part moves along each segment."""
        d = qb - qa
        return np.hypot(d[:, 0], d[:, 1]) + self.rho * np.abs(d[:, 2])

    def certify(self, qa: np.ndarray, qb: np.ndarray, ca: np.ndarray, cb: np.ndarray,
                depth: Optional[int] = None) -> np.ndarray:
        """Which segments ``qa -> qb`` (end clearances ``ca``, ``cb``) are certified free."""
        depth = self.max_depth if depth is None else depth
        ok = ca + cb > self.length(qa, qb)
        bad = np.flatnonzero(~ok)
        if depth == 0 or bad.size == 0:
            return ok
        qa, qb, ca, cb = qa[bad], qb[bad], ca[bad], cb[bad]
        qm = 0.5 * (qa + qb)
        cm = self.clearance(qm)
        left = self.certify(qa, qm, ca, cm, depth - 1)
        sub = np.flatnonzero(left)
        right = np.zeros_like(left)
        if sub.size:
            right[sub] = self.certify(qm[sub], qb[sub], cm[sub], cb[sub], depth - 1)
        ok[bad] = left & right
        return ok

    def translation(self, qa: np.ndarray, qb: np.ndarray) -> bool:
        """Exact test of a pure translation, which may start or end in contact."""
        return translation_is_free(self.scene, qa, qb[:2] - qa[:2], self.threads)


class LevelQueue:
    """Pending lattice nodes keyed by potential, popped one level (key within ``tol``) at a time.

    A heap of key-sorted chunks ``(head key, sequence, keys, ids, start)``, so that batches
    of nodes enter and leave with numpy operations.

    Examples
    --------
    >>> q = LevelQueue(tol=0.0)
    >>> q.push(np.array([2.0, 1.0, 1.0]), np.array([10, 11, 12]))
    >>> q.head, sorted(q.pop_level(1.0).tolist()), q.head
    (1.0, [11, 12], 2.0)
    """

    def __init__(self, tol: float):
        self.tol = tol
        self._heap: list = []
        self._seq = itertools.count()

    def __bool__(self) -> bool:
        return bool(self._heap)

    @property
    def head(self) -> float:
        return self._heap[0][0]

    def push(self, keys: np.ndarray, ids: np.ndarray) -> None:
        o = np.argsort(keys, kind="stable")
        heapq.heappush(self._heap, (float(keys[o[0]]), next(self._seq), keys[o], ids[o], 0))

    def pop_level(self, tau: float) -> np.ndarray:
        parts = []
        while self._heap and self._heap[0][0] <= tau + self.tol:
            _, sq, keys, ids, st = heapq.heappop(self._heap)
            e = int(np.searchsorted(keys, tau + self.tol, side="right"))
            parts.append(ids[st:e])
            if e < len(keys):
                heapq.heappush(self._heap, (float(keys[e]), sq, keys, ids, e))
        return np.concatenate(parts)


class LatticeEscapeSearch:
    """One minimax (bottleneck) search over one lattice, from one start pose.

    A best-first search ordered by the highest potential met so far; levels of equal key
    are flooded breadth-first in vectorised batches.  Nodes are evaluated lazily, when a
    neighbour is expanded; an edge is used only when certified collision-free; a pure
    translation with an end in contact is decided by the exact swept-region test.  The
    search stops at the first node of least key *beyond the gripper's reach*: the part's
    bounding circle does not meet the gripper's bounding box grown by ``h``.

    Parameters
    ----------
    scene : Scene
    pose : (x, y, theta)
        Collision-free start pose.
    h, dth : float
        Lattice spacing (``dth`` is rounded down to ``2 pi / K``).
    angle : float
        Angle of the lattice's translation axes.
    certifier : SegmentCertifier
    """

    def __init__(self, scene: Scene, pose: np.ndarray, h: float, dth: float, angle: float,
                 certifier: SegmentCertifier):
        self.scene, self.q0, self.cert = scene, np.asarray(pose, float), certifier
        pts = np.concatenate(scene.gripper)
        self.lo, self.hi = pts.min(0) - h, pts.max(0) + h
        self.a, self.b = scene.gradient()
        self.p0 = self.a * self.q0[0] + self.b * self.q0[1]
        self.lattice = Lattice.covering(self.q0, h, dth, angle, self.lo, self.hi, certifier.rho)
        self.expanded = 0

    def beyond(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether the part's bounding circle at centroid (x, y) misses the grown gripper box."""
        dx = np.maximum(np.maximum(self.lo[0] - x, x - self.hi[0]), 0.0)
        dy = np.maximum(np.maximum(self.lo[1] - y, y - self.hi[1]), 0.0)
        return np.hypot(dx, dy) > self.cert.rho

    def exit_direction(self, x: float, y: float) -> np.ndarray:
        """A ray from a pose beyond the reach that never meets the gripper nor raises P."""
        c = np.array([x, y])
        n = c - np.clip(c, self.lo, self.hi)
        n /= np.linalg.norm(n)
        g = np.array([self.a, self.b])
        if g @ n <= 0:
            return n  # moving away from the box does not raise P
        d = np.array([-g[1], g[0]]) / np.linalg.norm(g)  # level direction, away from the box
        return d if d @ n >= 0 else -d

    def run(self, max_nodes: int, deadline: float) -> Tuple[Optional[np.ndarray], bool]:
        """The path found (or None) and whether the reachable lattice was exhausted."""
        L, cert = self.lattice, self.cert
        N = L.size
        cx, cy = L.cell_xy()
        goal = self.beyond(cx, cy).ravel()
        potential = (self.a * cx + self.b * cy).ravel()
        clr = np.full(N, np.nan)
        blocked = np.zeros(N, dtype=bool)
        state = np.zeros(N, dtype=np.int8)  # 0 unknown, 1 discovered, 2 expanded
        via = np.full(N, -1, dtype=np.int8)  # step code that discovered the node
        id0 = L.origin_id
        clr[id0] = cert.clearance(self.q0.reshape(1, 3))[0]
        state[id0] = 1
        queue = LevelQueue(tol=1e-9 * (abs(self.a) + abs(self.b)) * L.h)
        queue.push(np.array([self.p0]), np.array([id0], dtype=np.int64))

        def evaluate(ids: np.ndarray) -> None:
            ids = ids[np.isnan(clr[ids])]
            if ids.size:
                q = L.poses(ids)
                c = cert.clearance(q)
                clr[ids] = c
                z = c <= 0
                if z.any():
                    blocked[ids[z]] = cert.depth(q[z]) > 0

        def reconstruct(node: int) -> np.ndarray:
            codes = []
            while node != id0:
                codes.append(int(via[node]))
                node = L.back(node, codes[-1])
            return L.path_poses(codes[::-1])

        while queue:
            tau = queue.head
            wave = queue.pop_level(tau)
            g = goal[wave // L.K]
            if g.any():
                return reconstruct(int(wave[np.flatnonzero(g)[0]])), False
            while wave.size:
                if self.expanded + wave.size > max_nodes or time.perf_counter() > deadline:
                    return None, False
                state[wave] = 2
                self.expanded += wave.size
                src, tgt, code, dk = L.neighbours(wave)
                m = state[tgt] == 0
                src, tgt, code, dk = src[m], tgt[m], code[m], dk[m]
                evaluate(np.unique(tgt))
                m = ~blocked[tgt]
                src, tgt, code, dk = src[m], tgt[m], code[m], dk[m]
                qa, qb = L.poses(src), L.poses(tgt)
                qb[:, 2] = qa[:, 2] + dk * L.dth  # the actual (unwrapped) angle step
                ok = cert.certify(qa, qb, clr[src], clr[tgt])
                # pure translations with an end in contact: the exact swept-region test
                for e in np.flatnonzero(~ok & (dk == 0) & (np.minimum(clr[src], clr[tgt]) <= 0)):
                    ok[e] = cert.translation(qa[e], qb[e])
                src, tgt, code = src[ok], tgt[ok], code[ok]
                tgt, first = np.unique(tgt, return_index=True)
                state[tgt] = 1
                via[tgt] = code[first]
                cell = tgt // L.K
                inlevel = potential[cell] <= tau + queue.tol
                gl = goal[cell] & inlevel
                if gl.any():
                    return reconstruct(int(tgt[np.flatnonzero(gl)[0]])), False
                out = ~inlevel
                if out.any():
                    queue.push(potential[cell][out], tgt[out])
                wave = tgt[inlevel]
        return None, True


def escape_path(scene: Scene, pose: Sequence[float], max_nodes: int = 2_000_000,
                time_limit: float = 60.0, resolution: Union[None, float, Sequence[float]] = None,
                threads: int = 0, min_fraction: float = 1.0 / 64.0, good_enough: Optional[float] = None,
                angles: Optional[Sequence[float]] = None, refinements: int = 2, planner: str = "auto") -> EscapePath:
    """Certified escape path of least maximal potential, searched on lattices of poses.

    Runs :class:`LatticeEscapeSearch` on a lattice with axes at each of ``angles`` (default
    :func:`lattice_angles`: 0 and the gripper's main edge directions, so that slots at any
    angle are followed), then, while budget remains and the best path is not yet
    ``good_enough``, on lattices of half the spacing (``refinements`` times, as long as the
    lattice fits in memory), so that exits narrower than the first spacing are found.
    Then, if no lattice path is ``good_enough`` (or none was found), an OMPL planner searches
    in the time left (:func:`ebcage.escape_planner.plan_escape`).  The path of lowest maximal
    potential is returned; each of its segments is certified free (see the module docstring).

    Parameters
    ----------
    scene : Scene
    pose : sequence of 3 floats
        Start pose (x, y, theta); it must be collision-free (touching is allowed).
    max_nodes : int
        Budget of expanded lattice nodes, over all searches.
    time_limit : float
        Budget of wall-clock seconds for all searches (checked between batches).
    resolution : float or (float, float), optional
        First lattice spacing ``h`` (then ``dtheta = h / rho``) or ``(h, dtheta)``.  Default:
        ``h = diameter(part) / 32``, ``dtheta = h / rho`` (so that ``rho dtheta = h``).
        ``dtheta`` is rounded down to ``2 pi / K`` for an integer ``K >= 8``.
    threads : int
        Threads of the clearance kernel (0: all cores).
    min_fraction : float
        Bisection of an edge stops at sub-segments of this fraction of its length.
    good_enough : float, optional
        Stop trying further lattices once the escape energy found is at most this (for
        example the certified lower bound times 1.1).  Default: try every angle at the first
        spacing and refine only when no path was found.
    angles : sequence of float, optional
        Axis angles of the lattices (radians).
    refinements : int
        How many times the spacing may be halved.
    planner : {"auto", "lattice", "ompl"}
        ``"auto"``: lattices in half the time limit, then OMPL if installed; or only the one.

    Returns
    -------
    EscapePath
        ``upper`` = max potential along the path minus ``P(pose)``; ``found=False`` and
        ``upper=None`` when the budget ran out or every lattice was exhausted
        (``exhausted=True``).

    Raises
    ------
    ParameterError
        If ``pose`` is in collision or not 3 finite numbers, or a budget or the
        resolution is out of range.

    Examples
    --------
    >>> import ebcage
    >>> scene = ebcage.library.scenes.load("cup")
    >>> res = escape_path(scene, (0.0, 0.05 * np.cos(np.pi / 32), 0.0))
    >>> bool(9.81 * 0.06 <= res.upper <= 1.1 * 9.81 * 0.06), res.method
    (True, 'lattice(angle=0deg, h=0.003125)')
    >>> res.path[0].tolist() == [0.0, 0.05 * np.cos(np.pi / 32), 0.0]
    True
    """
    t_start = time.perf_counter()
    check_instance(scene, "scene", Scene, "an ebcage.Scene")
    q0 = check_pose(pose)
    threads = check_int(threads, "threads", 0)
    max_nodes = check_int(max_nodes, "max_nodes", 1)
    time_limit = check_number(time_limit, "time_limit", positive=True)
    min_fraction = check_number(min_fraction, "min_fraction", positive=True, maximum=1.0)
    refinements = check_int(refinements, "refinements", 0, 6)
    planner = check_choice(planner, "planner", ("auto", "lattice", "ompl"))
    use_ompl = planner == "ompl" or (planner == "auto" and importlib.util.find_spec("ompl") is not None)
    h, dth = _resolution(scene, resolution)
    cert = SegmentCertifier(scene, threads, min_fraction)
    depth0 = cert.depth(q0.reshape(1, 3))[0]
    if depth0 > 0:
        raise ParameterError(f"escape_path: the start pose {q0.tolist()} is in collision "
                             f"(penetration depth {depth0:.3g}); give a collision-free pose")
    angles = lattice_angles(scene) if angles is None else [float(a) for a in angles]
    deadline = t_start + time_limit
    lattice_deadline = t_start + (0.0 if planner == "ompl" else 0.5 if use_ompl else 1.0) * time_limit
    best = EscapePath(upper=None, path=q0.reshape(1, 3).copy(), found=False, expanded=0, seconds=0.0,
                      resolution=(h, 2.0 * math.pi / max(8, int(math.ceil(2.0 * math.pi / dth - 1e-9)))))
    expanded, passes, exhausted = 0, 0, True
    for level in range(refinements + 1):
        scale = 0.5 ** level
        for angle in angles:
            if time.perf_counter() > lattice_deadline or expanded >= max_nodes or (
                    best.found and good_enough is not None and best.upper <= good_enough):
                break
            search = LatticeEscapeSearch(scene, q0, h * scale, dth * scale, angle, cert)
            if level == 0 and search.lattice.size > _MAX_LATTICE:
                raise ParameterError(f"escape_path: the lattice would have {search.lattice.size} nodes "
                                     f"(more than {_MAX_LATTICE}); use a coarser resolution than h={h:.3g}")
            if level > 0 and search.lattice.size > _MAX_REFINED_LATTICE:
                continue
            if bool(search.beyond(np.array(q0[0]), np.array(q0[1]))):
                return replace(best, upper=0.0, found=True, seconds=time.perf_counter() - t_start,
                               exit_direction=search.exit_direction(q0[0], q0[1]), method="start is beyond reach")
            path, done = search.run(max_nodes - expanded, lattice_deadline)
            passes += 1
            expanded += search.expanded
            exhausted &= done
            if path is not None:
                upper = max(0.0, float(np.max(search.a * path[:, 0] + search.b * path[:, 1]) - search.p0))
                if not best.found or upper < best.upper - 1e-12 * max(1.0, abs(upper)):
                    best = replace(best, upper=upper, path=path, found=True,
                                   exit_direction=search.exit_direction(path[-1, 0], path[-1, 1]),
                                   resolution=(search.lattice.h, search.lattice.dth),
                                   method=f"lattice(angle={math.degrees(angle):.0f}deg, h={search.lattice.h:.4g})")
        if best.found and good_enough is None:
            break  # the default: refine only to find a path at all
    if use_ompl and deadline - time.perf_counter() > 0.1 and not (best.found and (good_enough is None or
                                                                            best.upper <= good_enough)):
        from .escape_planner import plan_escape
        plan = plan_escape(scene, q0, deadline - time.perf_counter(), threads=threads, good_enough=good_enough,
                           certifier=cert)
        if plan.found and (not best.found or plan.upper < best.upper):  # keep the better
            best = replace(best, upper=plan.upper, path=plan.path, found=True, method=plan.method,
                           exit_direction=plan.exit_direction)
    return replace(best, expanded=expanded, seconds=time.perf_counter() - t_start, evaluated=cert.evaluated,
                   exhausted=exhausted and passes > 0 and not best.found, passes=passes)
