"""Escape paths read from slices: certified upper bounds that follow the exact free space.

:func:`slice_escape` builds a :class:`~ebcage.slices.FreeSliceGraph` (translations at which the
part keeps a small clearance from the gripper at every angle of a slab, from exact Minkowski
sums), takes its route of least highest potential from the pose to the box around the reach,
and certifies every segment of it with the clearance rule of :mod:`ebcage.escape` (bisected
down to a fraction of the clearance); only a certified route counts.  Then, ``rounds`` times
while time is left, the slabs where the route reaches its highest potential are split in four
(finer slabs sweep less, so the route can pass lower) and the route is taken again; the best
certified route is returned.  Besides equal slabs, slabs of zero width at the start's angle and
at the angles where an edge of the part is parallel to an edge of the gripper
(:func:`~ebcage.slices.alignment_angles`) let the route slide through slots barely wider than
the part, in any direction, at that exact angle.

A start pose in contact first leaves by a short pure translation certified by the exact
swept-region test.  Deterministic: no random draws.

Examples
--------
>>> import ebcage
>>> scene = ebcage.library.scenes.load("cup")
>>> res = slice_escape(scene, (0.0, 0.05 * np.cos(np.pi / 32), 0.0))
>>> res.found, bool(9.81 * 0.06 <= res.upper <= 1.02 * 9.81 * 0.06)   # u* = m g 0.06
(True, True)
"""

from __future__ import annotations

import math
import time
from typing import List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from ._checks import check_instance, check_int, check_number, check_pose
from .escape_lattice import SegmentCertifier, certify_path
from .escape_planner import PlannedEscape, SearchStart
from .scene import Scene
from .slices import FreeSliceGraph, alignment_angles

__all__ = ["slice_escape", "slab_edges"]

#: Equal slabs of the first route, the most zero-width slabs at alignment angles, the most slabs
#: the rounds may reach, and how often every slab is halved when there is no route.
DEFAULT_SLABS = 180
ALIGNMENTS = 32
MAX_ROUTE_SLABS = 4000
MAX_HALVINGS = 2
#: The rounds stop after STALL_ROUNDS of them without lowering the bound by a fraction STALL, or
#: SAME_ROUNDS whose route reaches the same level (its highest point is where no slab is).
STALL, STALL_ROUNDS, SAME_ROUNDS = 1e-3, 16, 4


def slab_edges(slabs: int, zero: ArrayLike) -> np.ndarray:
    """Edges of ``slabs`` equal slabs of [0, 2 pi] with a slab of zero width at each of ``zero``."""
    edges = np.linspace(0.0, 2.0 * math.pi, slabs + 1)
    z = np.mod(np.asarray(zero, float), 2.0 * math.pi)
    z[z >= 2.0 * math.pi - 1e-12] = 0.0
    near = np.abs(z[:, None] - edges[None, :]) <= 1e-12
    z = np.where(near.any(axis=1), edges[np.argmax(near, axis=1)], z)   # onto an equal slab's edge
    z = np.unique(z)
    out = np.sort(np.concatenate([edges, z, z[~np.isin(z, edges)]]))
    return out


def slice_escape(scene: Scene, pose: ArrayLike, time_limit: Optional[float] = 10.0, *, slabs: int = DEFAULT_SLABS,
                 rounds: int = 64, clearance: Optional[float] = None, threads: int = 0,
                 good_enough: Optional[float] = None, certifier: Optional[SegmentCertifier] = None
                 ) -> PlannedEscape:
    """Certified escape path along the free slices (see the module docstring).

    Parameters
    ----------
    scene : Scene
    pose : sequence of 3 floats
        Collision-free start pose (touching is allowed).
    time_limit : float or None
        Wall-clock budget (seconds); checked between rounds.  None: only ``rounds`` (and the
        stall rules) end the search, deterministically.
    slabs : int
        Equal slabs of the first route (at least 8).
    rounds : int
        Times the decisive slabs are split in four.
    clearance : float, optional
        Distance the route keeps from the gripper (default ``diameter(part) / 4000``).
    threads : int
        Threads of the clearance kernel (0: all cores).
    good_enough : float, optional
        Stop once the upper bound is at most this.
    certifier : SegmentCertifier, optional
        Share a certifier (and its evaluation count) with a caller.

    Returns
    -------
    PlannedEscape
        ``method`` ``"slices(N slabs)"``; ``levels`` one ``(upper or inf, certified, seconds)``
        per route taken.

    Raises
    ------
    ParameterError
        If ``pose`` is in collision or an argument is out of range.
    """
    t0 = time.perf_counter()
    check_instance(scene, "scene", Scene, "an ebcage.Scene")
    q0 = check_pose(pose)
    time_limit = math.inf if time_limit is None else check_number(time_limit, "time_limit", positive=True)
    slabs = check_int(slabs, "slabs", 8, 20_000)
    rounds = check_int(rounds, "rounds", 0, 256)
    threads = check_int(threads, "threads", 0)
    delta = scene.object_diameter / 4000.0 if clearance is None else check_number(clearance, "clearance",
                                                                                positive=True)
    st = SearchStart(scene, q0, "slice_escape", delta, certifier or SegmentCertifier(scene, threads))
    if st.beyond:
        return st.beyond_result(t0)
    cert, grad, p0, search = st.cert, st.grad, st.p0, st.search
    # the route keeps delta from the gripper: a start nearer leaves by a certified translation first
    start = q0 if cert.clearance(q0[None])[0] >= 2.0 * delta else \
        cert.lift_off(q0, grad, 2.0 * delta, farthest=scene.gripper_diameter)
    if start is None:
        return PlannedEscape(False, None, q0[None].copy(), "", time.perf_counter() - t0, evaluated=cert.evaluated)
    zero = np.concatenate([[start[2]], alignment_angles(scene, ALIGNMENTS)])
    graph = FreeSliceGraph(scene, slab_edges(slabs, zero), delta)
    best: Optional[np.ndarray] = None
    upper, used = math.inf, graph.slabs
    levels: List[Tuple[float, bool, float]] = []
    stalled = same = halvings = 0   # rounds since the bound fell by STALL; at one level; without a route
    last = math.nan
    for r in range(rounds + 1):
        t_round = time.perf_counter()
        route = graph.route(start)
        if route is None:
            levels.append((math.inf, False, time.perf_counter() - t_round))
            decisive = np.flatnonzero(np.diff(graph.edges) > 0)      # no route: every slab, halved
            parts, halvings = 2, halvings + 1
        else:
            path = route.poses if start is q0 else np.vstack([q0, route.poses])
            u = max(0.0, float(np.max(grad[0] * path[:, 0] + grad[1] * path[:, 1]) - p0))
            ok = u < upper and bool(certify_path(cert, path, 0.25 * delta).all())   # only a better one counts
            levels.append((u, ok, time.perf_counter() - t_round))
            same = same + 1 if abs(u - last) <= 1e-12 * max(1.0, abs(u)) else 0
            last = u
            if ok:
                stalled = 0 if u < (1.0 - STALL) * upper else stalled + 1
                best, upper, used = path, u, graph.slabs
            else:
                stalled += 1
            decisive, parts = route.decisive, 4
        left = t0 + time_limit - time.perf_counter()
        if r == rounds or stalled >= STALL_ROUNDS or same >= SAME_ROUNDS or halvings > MAX_HALVINGS or \
                left <= 2.0 * (time.perf_counter() - t_round) or (good_enough is not None and upper <= good_enough):
            break
        if parts == 4:   # and their neighbours, through which the route turns to them
            decisive = np.unique(np.concatenate([decisive - 1, decisive, decisive + 1]) % graph.slabs)
        decisive = decisive[np.diff(graph.edges)[decisive] > 0]
        if not len(decisive) or graph.slabs + (parts - 1) * len(decisive) > MAX_ROUTE_SLABS:
            break
        graph = graph.refined(decisive, parts)
    if best is None:
        return PlannedEscape(False, None, q0[None].copy(), "", time.perf_counter() - t0, evaluated=cert.evaluated,
                             levels=levels)
    return PlannedEscape(True, upper, best, f"slices({used} slabs)", time.perf_counter() - t0,
                         search.exit_direction(best[-1, 0], best[-1, 1]), cert.evaluated, levels)
