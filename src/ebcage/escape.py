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
still fails is not used.  A pure translation out of the start pose, which may touch the
gripper (clearance 0), is also accepted when the region the part sweeps along it (per
convex piece the convex hull of its two end placements) has an interior disjoint from
the gripper (exact separating-axis test, the same predicate as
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
import itertools
import math
import time
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from .clearance import translation_is_free
from .errors import ParameterError
from .scene import Scene

__all__ = ["EscapePath", "escape_path"]

# Steps of the lattice: (di, dj, dk) = +-x, +-y, +-theta.
_STEPS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.int64)
# Largest lattice (nodes) the dense search arrays may have, and the default resolution's aim.
_MAX_LATTICE = 40_000_000
_DEFAULT_LATTICE = 8_000_000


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
        beyond the gripper's reach.  Consecutive poses are joined by straight segments
        in (x, y, theta) (theta not wrapped), each certified collision-free.  Only the
        start pose when no path was found.
    found : bool
        Whether a path was found within the budget.
    expanded : int
        Lattice poses expanded by the search.
    seconds : float
        Wall-clock time of the search.
    exhausted : bool
        True when the search ran out of reachable lattice poses (not out of budget): no
        path exists on this lattice at this resolution.  This is not a proof that the
        part cannot escape.
    exit_direction : numpy.ndarray or None
        Unit vector (dx, dy): from the last pose, translating the part along this ray
        never meets the gripper and never raises the potential, so the part leaves to
        infinity at no extra energy.
    resolution : tuple of float
        The lattice spacing ``(h, dtheta)`` used.
    evaluated : int
        Poses at which the clearance was computed (lattice nodes and bisection points).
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
        h = float(resolution)  # type: ignore[arg-type]
        dth = h / scene.rho if math.isfinite(h) and h > 0 else math.nan
    else:
        vals = [float(v) for v in resolution]  # type: ignore[union-attr]
        if len(vals) != 2:
            raise ParameterError("resolution must be h or a pair (h, dtheta)")
        h, dth = vals
    if not (math.isfinite(h) and h > 0 and math.isfinite(dth) and dth > 0):
        raise ParameterError(f"resolution must be positive and finite, got {resolution!r}")
    return h, dth


def escape_path(scene: Scene, pose: Sequence[float], max_nodes: int = 2_000_000,
                time_limit: float = 60.0, resolution: Union[None, float, Sequence[float]] = None,
                threads: int = 0, min_fraction: float = 1.0 / 64.0) -> EscapePath:
    """Certified escape path of least maximal potential on a lattice of poses.

    A best-first search ordered by the highest potential met so far (levels of equal
    key are flooded breadth-first in vectorised batches) over the lattice
    ``pose + (i h, j h, k dtheta)``, theta wrapping around ``2 pi``.  Lattice nodes are
    evaluated lazily, when a neighbour is expanded; an edge is used only when certified
    collision-free (see the module docstring).  The search stops at the first node of
    least key *beyond the gripper's reach*: the part's bounding circle (radius
    ``scene.rho`` about the centroid) does not meet the bounding box of the gripper
    grown by ``h``.  From there a straight ray (``exit_direction``) leads to infinity
    without meeting the gripper and without raising the potential.

    Parameters
    ----------
    scene : Scene
    pose : sequence of 3 floats
        Start pose (x, y, theta); it must be collision-free (touching is allowed).
    max_nodes : int
        Budget of expanded lattice nodes.
    time_limit : float
        Budget of wall-clock seconds (checked between batches).
    resolution : float or (float, float), optional
        Lattice spacing ``h`` (then ``dtheta = h / rho``) or ``(h, dtheta)``.  Default:
        ``h = diameter(part) / 32``, ``dtheta = h / rho`` (so that ``rho dtheta = h``).
        ``dtheta`` is rounded down to ``2 pi / K`` for an integer ``K >= 8``.
    threads : int
        Threads of the clearance kernel (0: all cores).
    min_fraction : float
        Bisection of an edge stops at sub-segments of this fraction of its length.

    Returns
    -------
    EscapePath
        ``upper`` = max potential along the path minus ``P(pose)``; ``found=False`` and
        ``upper=None`` when the budget ran out or the reachable lattice was exhausted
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
    >>> bool(9.81 * 0.06 <= res.upper <= 1.1 * 9.81 * 0.06)
    True
    >>> res.path[0].tolist() == [0.0, 0.05 * np.cos(np.pi / 32), 0.0]
    True
    """
    t_start = time.perf_counter()
    q0 = np.asarray(pose, dtype=float).reshape(-1)
    if q0.shape != (3,) or not np.all(np.isfinite(q0)):
        raise ParameterError(f"pose must be 3 finite numbers (x, y, theta), got {pose!r}")
    if not (isinstance(max_nodes, (int, np.integer)) and max_nodes >= 1):
        raise ParameterError(f"max_nodes must be a positive integer, got {max_nodes!r}")
    if not (time_limit > 0):
        raise ParameterError(f"time_limit must be positive, got {time_limit!r}")
    if not (0 < min_fraction <= 1):
        raise ParameterError(f"min_fraction must be in (0, 1], got {min_fraction!r}")
    h, dth = _resolution(scene, resolution)
    K = max(8, int(math.ceil(2.0 * math.pi / dth - 1e-9)))
    dth = 2.0 * math.pi / K
    max_depth = max(0, int(math.ceil(math.log2(1.0 / min_fraction) - 1e-9)))

    ox, oo, gx, go = scene._packed
    rho = scene.rho * (1.0 + 1e-12)
    a, b = scene.gradient()
    x0, y0, th0 = (float(v) for v in q0)
    p0 = a * x0 + b * y0
    tol = 1e-9 * (abs(a) + abs(b)) * h  # keys closer than this form one level

    n_eval = 0

    def clear(poses: np.ndarray) -> np.ndarray:
        nonlocal n_eval
        n_eval += len(poses)
        return _core.clearance(ox, oo, gx, go, np.ascontiguousarray(poses), threads)

    depth0 = _core.penetration_depth(ox, oo, gx, go, np.ascontiguousarray(q0.reshape(1, 3)), threads)[0]
    if depth0 > 0:
        raise ParameterError(f"escape_path: the start pose {q0.tolist()} is in collision "
                             f"(penetration depth {depth0:.3g}); give a collision-free pose")

    # ---- reach box and lattice bounds
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0) - h, pts.max(0) + h

    def beyond(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        dx = np.maximum(np.maximum(lo[0] - x, x - hi[0]), 0.0)
        dy = np.maximum(np.maximum(lo[1] - y, y - hi[1]), 0.0)
        return np.hypot(dx, dy) > rho

    def exit_direction(x: float, y: float) -> np.ndarray:
        c = np.array([x, y])
        n = c - np.clip(c, lo, hi)
        n /= np.linalg.norm(n)
        g = np.array([a, b])
        if g @ n <= 0:
            return n  # moving away from the box does not raise P
        d = np.array([-g[1], g[0]]) / np.linalg.norm(g)  # level direction, away from the box
        return d if d @ n >= 0 else -d

    def result(found, path, upper=None, exhausted=False, exit_dir=None) -> EscapePath:
        return EscapePath(upper=upper, path=path, found=found, expanded=expanded,
                          seconds=time.perf_counter() - t_start, exhausted=exhausted,
                          exit_direction=exit_dir, resolution=(h, dth), evaluated=n_eval)

    expanded = 0
    if bool(beyond(np.array(x0), np.array(y0))):
        return result(True, q0.reshape(1, 3).copy(), 0.0, exit_dir=exit_direction(x0, y0))

    imin = int(math.floor((lo[0] - rho - x0) / h)) - 2
    imax = int(math.ceil((hi[0] + rho - x0) / h)) + 2
    jmin = int(math.floor((lo[1] - rho - y0) / h)) - 2
    jmax = int(math.ceil((hi[1] + rho - y0) / h)) + 2
    NI, NJ = imax - imin + 1, jmax - jmin + 1
    N = NI * NJ * K
    if N > _MAX_LATTICE:
        raise ParameterError(f"escape_path: the lattice would have {N} nodes (more than {_MAX_LATTICE}); "
                             f"use a coarser resolution than h={h:.3g}")
    xs = x0 + np.arange(imin, imax + 1) * h
    ys = y0 + np.arange(jmin, jmax + 1) * h
    goal2 = beyond(xs[:, None], ys[None, :]).ravel()  # per (i, j) cell
    pot2 = (a * xs[:, None] + b * ys[None, :]).ravel()
    SI, SJ = NJ * K, K  # id strides of i and j

    clr = np.full(N, np.nan)
    blocked = np.zeros(N, dtype=bool)
    state = np.zeros(N, dtype=np.int8)  # 0 unknown, 1 discovered, 2 expanded
    via = np.full(N, -1, dtype=np.int8)  # step code that discovered the node

    def decompose(ids):
        return ids // SI, (ids // SJ) % NJ, ids % K

    def node_poses(ids, dk=None):
        ii, jj, kk = decompose(ids)
        th = th0 + (kk if dk is None else kk + dk) * dth
        return np.column_stack([xs[ii], ys[jj], th])

    def evaluate(ids):
        ids = ids[np.isnan(clr[ids])]
        if ids.size == 0:
            return
        q = node_poses(ids)
        c = clear(q)
        clr[ids] = c
        z = c <= 0
        if z.any():
            blocked[ids[z]] = _core.penetration_depth(ox, oo, gx, go, np.ascontiguousarray(q[z]), threads) > 0

    def seg_len(qa, qb):
        d = qb - qa
        return np.hypot(d[:, 0], d[:, 1]) + rho * np.abs(d[:, 2])

    def certify(qa, qb, ca, cb, depth):
        ok = ca + cb > seg_len(qa, qb)
        bad = np.flatnonzero(~ok)
        if depth == 0 or bad.size == 0:
            return ok
        qa, qb, ca, cb = qa[bad], qb[bad], ca[bad], cb[bad]
        qm = 0.5 * (qa + qb)
        cm = clear(qm)
        left = certify(qa, qm, ca, cm, depth - 1)
        sub = np.flatnonzero(left)
        right = np.zeros_like(left)
        if sub.size:
            right[sub] = certify(qm[sub], qb[sub], cm[sub], cb[sub], depth - 1)
        ok[bad] = left & right
        return ok

    def neighbours(src):
        ii, jj, kk = decompose(src)
        s = np.repeat(src, 6)
        code = np.tile(np.arange(6, dtype=np.int8), len(src))
        di, dj, dk = (_STEPS[code, c] for c in range(3))
        ni, nj = np.repeat(ii, 6) + di, np.repeat(jj, 6) + dj
        nk = (np.repeat(kk, 6) + dk) % K
        inside = (ni >= 0) & (ni < NI) & (nj >= 0) & (nj < NJ)
        tgt = ni * SI + nj * SJ + nk
        return s[inside], tgt[inside], code[inside], dk[inside]

    def reconstruct(node) -> np.ndarray:
        codes = []
        while node != id0:
            c = int(via[node])
            codes.append(c)
            di, dj, dk = _STEPS[c]
            ii, jj, kk = decompose(node)
            node = int((ii - di) * SI + (jj - dj) * SJ + (kk - dk) % K)
        codes.reverse()
        # keep only the ends of straight runs (a run of certified unit steps is certified)
        steps = _STEPS[np.array(codes, dtype=np.int64)]
        cum = np.vstack([np.zeros((1, 3), np.int64), np.cumsum(steps, axis=0)])
        keep = np.ones(len(cum), dtype=bool)
        if len(codes) > 1:
            same = np.array(codes[1:]) == np.array(codes[:-1])
            keep[1:-1] = ~same
        cum = cum[keep]
        path = np.column_stack([x0 + cum[:, 0] * h, y0 + cum[:, 1] * h, th0 + cum[:, 2] * dth])
        path[0] = q0
        return path

    id0 = int((0 - imin) * SI + (0 - jmin) * SJ + 0)
    clr[id0] = clear(q0.reshape(1, 3))[0]
    state[id0] = 1
    # pending nodes: a heap of key-sorted chunks (head key, sequence, keys, ids, start)
    heap: list = []
    seq = itertools.count()

    def push(keys: np.ndarray, ids: np.ndarray) -> None:
        o = np.argsort(keys, kind="stable")
        heapq.heappush(heap, (float(keys[o[0]]), next(seq), keys[o], ids[o], 0))

    def pop_level(tau: float) -> np.ndarray:
        parts = []
        while heap and heap[0][0] <= tau + tol:
            _, sq, keys, ids, st = heapq.heappop(heap)
            e = int(np.searchsorted(keys, tau + tol, side="right"))
            parts.append(ids[st:e])
            if e < len(keys):
                heapq.heappush(heap, (float(keys[e]), sq, keys, ids, e))
        return np.concatenate(parts)

    push(np.array([p0]), np.array([id0], dtype=np.int64))
    first = True

    def finish(goal: int) -> EscapePath:
        path = reconstruct(goal)
        upper = float(np.max(a * path[:, 0] + b * path[:, 1]) - p0)
        return result(True, path, max(upper, 0.0), exit_dir=exit_direction(path[-1, 0], path[-1, 1]))

    while True:
        if not heap:
            return result(False, q0.reshape(1, 3).copy(), exhausted=True)
        tau = heap[0][0]
        wave = pop_level(tau)
        g = goal2[wave // K]
        if g.any():
            return finish(int(wave[np.flatnonzero(g)[0]]))
        while wave.size:
            if expanded + wave.size > max_nodes or time.perf_counter() - t_start > time_limit:
                return result(False, q0.reshape(1, 3).copy())
            state[wave] = 2
            expanded += wave.size
            src, tgt, code, dk = neighbours(wave)
            m = (state[tgt] == 0)
            src, tgt, code, dk = src[m], tgt[m], code[m], dk[m]
            evaluate(np.unique(tgt))
            m = ~blocked[tgt]
            src, tgt, code, dk = src[m], tgt[m], code[m], dk[m]
            qa = node_poses(src)
            qb = node_poses(tgt)
            qb[:, 2] = qa[:, 2] + dk * dth  # the actual (unwrapped) angle step
            ok = certify(qa, qb, clr[src], clr[tgt], max_depth)
            if first:
                # out of the start pose (which may touch the gripper): exact swept test
                first = False
                for e in np.flatnonzero(~ok & (dk == 0)):
                    ok[e] = translation_is_free(scene, qa[e], qb[e, :2] - qa[e, :2], threads)
            src, tgt, code = src[ok], tgt[ok], code[ok]
            tgt, first_idx = np.unique(tgt, return_index=True)
            code = code[first_idx]
            state[tgt] = 1
            via[tgt] = code
            cell = tgt // K
            pt = pot2[cell]
            inlevel = pt <= tau + tol
            gl = goal2[cell] & inlevel
            if gl.any():
                return finish(int(tgt[np.flatnonzero(gl)[0]]))
            out = ~inlevel
            if out.any():
                push(pt[out], tgt[out])
            wave = tgt[inlevel]
