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
from typing import List, Optional, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike

from .._checks import check_choice, check_instance, check_int, check_number, check_pose
from ..scene import Scene
from ..slices import FreeSliceGraph, SliceGraph, alignment_angles, part_thickness
from ..tolerances import ENERGY_RTOL, SLAB_EDGE_SNAP, SLICE_ROUTE_CLEARANCE_DIVISOR, TINY_POSITIVE
from .certificate import SegmentCertifier, certify_path
from .start import PlannedEscape, SearchStart

__all__ = ["slice_escape", "slab_edges", "gate_edges", "decisive_angles"]

#: Equal slabs of the first route, the most zero-width slabs at alignment angles, the most slabs
#: the rounds may reach, and how often every slab is halved when there is no route.
DEFAULT_SLABS = 180
ALIGNMENTS = 32
MAX_ROUTE_SLABS = 4000
MAX_HALVINGS = 2
#: The rounds stop after STALL_ROUNDS of them without lowering the bound by a fraction STALL, or
#: SAME_ROUNDS whose route reaches the same level (its highest point is where no slab is).
STALL, STALL_ROUNDS, SAME_ROUNDS = 1e-3, 16, 4
#: A gate the part barely fits (say 1 % of its thickness t wider than it) is passed only over
#: slabs across which its far end (at the reach rho) moves less than the slack: fine slabs of
#: GATE_FINE t / rho, GATE_HALF t / rho either side of the gate's critical angle (where the
#: part's extent across the gate changes by less than t), at a clearance of at most
#: GATE_CLEARANCE t; at most GATE_ZONES such zones.
GATE_FINE, GATE_HALF, GATE_CLEARANCE, GATE_ZONES = 0.005, 1.25, 0.001, 4


def slab_edges(slabs: "int | np.ndarray", zero: ArrayLike) -> np.ndarray:
    """Edges of ``slabs`` equal slabs of [0, 2 pi] (or the given increasing edges) with a slab of
    zero width at each of ``zero``.
    """
    edges = np.linspace(0.0, 2.0 * math.pi, slabs + 1) if np.ndim(slabs) == 0 else np.asarray(slabs, float)
    z = np.mod(np.asarray(zero, float), 2.0 * math.pi)
    z[z >= 2.0 * math.pi - SLAB_EDGE_SNAP] = 0.0
    near = np.abs(z[:, None] - edges[None, :]) <= SLAB_EDGE_SNAP
    z = np.where(near.any(axis=1), edges[np.argmax(near, axis=1)], z)   # onto an equal slab's edge
    z = np.unique(z)
    out = np.sort(np.concatenate([edges, z, z[~np.isin(z, edges)]]))
    return out


def gate_edges(scene: Scene, edges: np.ndarray, centres: ArrayLike, zero: ArrayLike) -> np.ndarray:
    """``edges`` with fine slabs (:data:`GATE_FINE`) over :data:`GATE_HALF` either side of each
    of ``centres``, and slabs of zero width at ``centres`` and ``zero``: where a gate the part
    barely fits opens.
    """
    fine, half = _gate_scale(scene)
    c = np.mod(np.asarray(centres, float), 2.0 * math.pi)
    zones = [np.mod(a + np.arange(-half, half + 0.5 * fine, fine), 2.0 * math.pi) for a in c]
    inner = np.unique(np.concatenate([np.asarray(edges, float)[1:-1]] + zones))
    inner = inner[(inner > SLAB_EDGE_SNAP) & (inner < 2.0 * math.pi - SLAB_EDGE_SNAP)]
    return slab_edges(np.concatenate([[0.0], inner, [2.0 * math.pi]]), np.concatenate([c, np.asarray(zero, float)]))


def _gate_scale(scene: Scene) -> Tuple[float, float]:
    """The gate zones' slab width and half width (radians)."""
    turn = part_thickness(scene) / max(float(scene.rho), TINY_POSITIVE)
    return GATE_FINE * turn, min(GATE_HALF * turn, 0.25)


def decisive_angles(scene: Scene, pose: ArrayLike) -> np.ndarray:
    """The angles where the slices' lower bound at ``pose`` is decided (the middle angles of
    its :meth:`~ebcage.slices.SliceGraph.decisive_slabs`; empty when the pose's component of the
    slices does not join the outside or the scene is too large for them): the gates an escape
    route should be refined at.  The slabs' geometry is shared with a synthesis of the scene.

    Examples
    --------
    >>> import ebcage
    >>> cup = ebcage.library.scenes.load("cup")
    >>> len(decisive_angles(cup, (0.0, 0.05, 0.0))) > 0
    True
    """
    if SliceGraph.too_large(scene) is not None:
        return np.zeros(0)
    return SliceGraph(scene).decisive_angles(check_pose(pose))


def _focus_of(scene: Scene, pose: np.ndarray, focus: Union[None, str, ArrayLike]) -> np.ndarray:
    """``focus`` as angles: ``"auto"`` reads them off the slices' lower bound (:func:`decisive_angles`)."""
    if isinstance(focus, str):
        return decisive_angles(scene, pose)
    return np.zeros(0) if focus is None else np.atleast_1d(np.asarray(focus, float))


def gate_centres(scene: Scene, focus: ArrayLike) -> np.ndarray:
    """The critical angles to refine: per ``focus`` angle (where the lower bound's escape is
    decided), the nearest alignment angle within two zones' half width, else the angle itself;
    at most :data:`GATE_ZONES`.
    """
    aligned = alignment_angles(scene, ALIGNMENTS)
    _, half = _gate_scale(scene)
    out: List[float] = []
    for f in np.mod(np.atleast_1d(np.asarray(focus, float)), 2.0 * math.pi):
        d = np.abs((aligned - f + math.pi) % (2.0 * math.pi) - math.pi) if len(aligned) else np.zeros(0)
        c = float(aligned[np.argmin(d)]) if len(d) and d.min() <= 2.0 * half else float(f)
        if all(abs((c - o + math.pi) % (2.0 * math.pi) - math.pi) > half for o in out):
            out.append(c)
    return np.asarray(out[:GATE_ZONES])


def slice_escape(scene: Scene, pose: ArrayLike, time_limit: Optional[float] = 10.0, *, slabs: int = DEFAULT_SLABS,
                 rounds: int = 64, clearance: Optional[float] = None, threads: int = 0,
                 good_enough: Optional[float] = None, certifier: Optional[SegmentCertifier] = None,
                 focus: Union[None, str, ArrayLike] = "auto") -> PlannedEscape:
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
    focus : "auto", array_like or None
        Angles where the pose's escape is decided (for example the lower bound's decisive
        slabs, as :func:`ebcage.analyze` gives them); ``"auto"`` (default): read off the slices'
        lower bound at the pose (:func:`decisive_angles`) when needed; None: no gate zones.
        With them, when the first graph has no
        route or none ``good_enough``, a graph with fine zones at the gates' critical angles
        nearest them (:func:`gate_edges`, :func:`gate_centres`), at a clearance of at most
        ``GATE_CLEARANCE`` times the part's thickness, is tried once: how a part passes a gate
        it barely fits.  If it has no route either, the search ends.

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
    if isinstance(focus, str):
        check_choice(focus, "focus", ("auto",))
    delta = scene.object_diameter / SLICE_ROUTE_CLEARANCE_DIVISOR if clearance is None else \
        check_number(clearance, "clearance", positive=True)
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
    graph = FreeSliceGraph(scene, slab_edges(slabs, zero), delta, threads=threads)
    best: Optional[np.ndarray] = None
    upper, used = math.inf, graph.slabs
    levels: List[Tuple[float, bool, float]] = []
    gated = False                   # whether the gates' fine zones were added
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
            same = same + 1 if abs(u - last) <= ENERGY_RTOL * max(1.0, abs(u)) else 0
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
        if gated and route is None:
            break                       # not even through the gates' fine zones
        if focus is not None and r == 0 and (best is None or good_enough is not None):
            # no route, or none good enough: once, fine zones at the gates' critical angles
            delta = min(delta, GATE_CLEARANCE * part_thickness(scene))
            centres = gate_centres(scene, _focus_of(scene, q0, focus))
            if len(centres):
                graph = FreeSliceGraph(scene, gate_edges(scene, graph.edges, centres, zero), delta,
                                       threads=threads)
                stalled = same = halvings = 0
                gated = True
                continue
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
