"""Lattice searches for escape paths (used by :func:`ebcage.escape.escape_path` and the planner
of :mod:`ebcage.escape.planner`): bottleneck searches over a lattice of poses, every step
certified by :class:`~ebcage.escape.certificate.SegmentCertifier`.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from .._checks import check_number
from ..errors import ParameterError
from ..scene import Scene
from ..tolerances import CEIL_SLACK, LEVEL_TIE_FRACTION
from .certificate import SegmentCertifier

__all__ = ["Lattice", "LevelQueue", "LatticeEscapeSearch", "lattice_angles",
           "lattice_resolution", "MAX_LATTICE", "MAX_REFINED_LATTICE"]

# Steps of the lattice: (di, dj, dk) = +-u, +-v, +-theta (u, v: the lattice's translation axes).
_STEPS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.int64)
# Largest lattice (nodes) the dense search arrays may have, and the default resolution's aim.
MAX_LATTICE = 40_000_000
_DEFAULT_LATTICE = 8_000_000
# Finer passes (narrow exits) only while the lattice stays below this many nodes.
MAX_REFINED_LATTICE = 16_000_000


def lattice_resolution(scene: Scene, resolution: Union[None, float, Sequence[float]]) -> Tuple[float, float]:
    """The lattice's spacing: (h, dtheta) with rho dtheta = h.

    Parameters
    ----------
    scene : Scene
    resolution : float or (float, float), optional
        ``h`` (then dtheta = h / rho) or ``(h, dtheta)``; by default diam(O)/32, coarser only where
        the lattice over the gripper's reach box would be too large to search.

    Returns
    -------
    (float, float)
    """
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
        K = max(8, int(math.ceil(2.0 * math.pi / dth - CEIL_SLACK)))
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
        """Nodes of the lattice."""
        return self.NI * self.NJ * self.K

    @property
    def origin_id(self) -> int:
        """The id of the lattice's node at the start pose."""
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
        """The lowest level queued."""
        return self._heap[0][0]

    def push(self, keys: np.ndarray, ids: np.ndarray) -> None:
        """Queue the nodes ``ids`` at the levels ``keys`` (one sorted run per call)."""
        o = np.argsort(keys, kind="stable")
        heapq.heappush(self._heap, (float(keys[o[0]]), next(self._seq), keys[o], ids[o], 0))

    def pop_level(self, tau: float) -> np.ndarray:
        """Remove and return every queued node whose level is at most ``tau`` (within the queue's tolerance)."""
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
        queue = LevelQueue(tol=LEVEL_TIE_FRACTION * (abs(self.a) + abs(self.b)) * L.h)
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
