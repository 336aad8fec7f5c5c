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

import importlib.util
import math
import time
from dataclasses import dataclass, replace
from typing import Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike

from .._checks import check_choice, check_instance, check_int, check_number, check_pose
from ..errors import ParameterError
from ..scene import Scene
from ..slices import FreeSliceGraph
from ..tolerances import CEIL_SLACK, ENERGY_RTOL
from .certificate import SegmentCertifier
from .lattice import (
    MAX_LATTICE,
    MAX_REFINED_LATTICE,
    Lattice,
    LatticeEscapeSearch,
    LevelQueue,
    lattice_angles,
    lattice_resolution,
)
from .planner import plan_escape
from .slice_route import slice_escape

# the lattice search's pieces are part of this room's interface
#: The searches :func:`escape_path` can run (its ``planner``).
PLANNERS = ("auto", "deterministic", "slices", "lattice", "ompl")

__all__ = ["EscapePath", "escape_path", "PLANNERS", "Lattice", "SegmentCertifier", "LevelQueue", "LatticeEscapeSearch",
           "lattice_angles"]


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


def _meets(upper: Optional[float], good_enough: Optional[float]) -> bool:
    """Whether a found path's bound ``upper`` is good enough (``good_enough`` None: any path is)."""
    return upper is not None and (good_enough is None or upper <= good_enough)


def escape_path(scene: Scene, pose: ArrayLike, max_nodes: int = 2_000_000,
                time_limit: Optional[float] = 60.0, resolution: Union[None, float, Sequence[float]] = None,
                threads: int = 0, min_fraction: float = 1.0 / 64.0, good_enough: Optional[float] = None,
                angles: Optional[Sequence[float]] = None, refinements: int = 2, planner: str = "auto",
                lower: Optional[float] = None, iterations: Optional[int] = None,
                focus: Union[None, str, ArrayLike] = "auto") -> EscapePath:
    """Certified escape path of least maximal potential: along the free slices, then on
    lattices of poses, then planned.

    First takes the route along the free slices (:func:`ebcage.escape.slice_route.slice_escape`,
    exact Minkowski sums; refined where its highest potential is reached) in up to half the
    time limit; if it is ``good_enough`` (or found, without ``good_enough``) it is returned.
    Otherwise runs :class:`LatticeEscapeSearch` on a lattice with axes at each of ``angles`` (default
    :func:`lattice_angles`: 0 and the gripper's main edge directions, so that slots at any
    angle are followed), then, while budget remains and the best path is not yet
    ``good_enough``, on lattices of half the spacing (``refinements`` times, as long as the
    lattice fits in memory), so that exits narrower than the first spacing are found.
    Then, if no lattice path is ``good_enough`` (or none was found), an OMPL planner searches
    in the time left (:func:`ebcage.escape.planner.plan_escape`).  The path of lowest maximal
    potential is returned; each of its segments is certified free (see the module docstring).

    Parameters
    ----------
    scene : Scene
    pose : sequence of 3 floats
        Start pose (x, y, theta); it must be collision-free (touching is allowed).
    max_nodes : int
        Budget of expanded lattice nodes, over all searches.
    time_limit : float or None
        Budget of wall-clock seconds for all searches (checked between batches).  None: no
        clock, only counts (the slices' rounds, ``max_nodes``, the planner's ``iterations``),
        so the result is the same on any machine.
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
    planner : {"auto", "deterministic", "slices", "lattice", "ompl"}
        ``"auto"``: the slices, then lattices in half the time left, then OMPL if installed;
        ``"deterministic"``: the slices, then lattices (no random draws); or only the one.
    lower : float, optional
        A certified lower bound on u* at ``pose``: the planner's level bisection starts there.
    iterations : int, optional
        The OMPL planner's count budget (roadmap milestones per level, see
        :func:`~ebcage.escape.planner.plan_escape`); needed without ``time_limit``.
    focus : "auto", array_like or None
        Angles where the pose's escape is decided (the lower bound's decisive slabs): the
        slices' route refines the gates nearest them when its first graph has no route or
        none ``good_enough`` (:func:`~ebcage.escape.slice_route.slice_escape`).  ``"auto"``
        (default): read off the slices' lower bound at the pose when needed
        (:func:`~ebcage.escape.slice_route.decisive_angles`); None: no gate zones.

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
    >>> bool(9.81 * 0.06 <= res.upper <= 1.01 * 9.81 * 0.06), res.method   # u* = m g 0.06
    (True, 'slices(243 slabs)')
    >>> escape_path(scene, (0.0, 0.05 * np.cos(np.pi / 32), 0.0), planner="lattice").method
    'lattice(angle=0deg, h=0.003125)'
    >>> res.path[0].tolist() == [0.0, 0.05 * np.cos(np.pi / 32), 0.0]
    True
    """
    t_start = time.perf_counter()
    check_instance(scene, "scene", Scene, "an ebcage.Scene")
    q0 = check_pose(pose)
    threads = check_int(threads, "threads", 0)
    max_nodes = check_int(max_nodes, "max_nodes", 1)
    time_limit = math.inf if time_limit is None else check_number(time_limit, "time_limit", positive=True)
    min_fraction = check_number(min_fraction, "min_fraction", positive=True, maximum=1.0)
    refinements = check_int(refinements, "refinements", 0, 6)
    planner = check_choice(planner, "planner", PLANNERS)
    use_ompl = planner == "ompl" or (planner == "auto" and importlib.util.find_spec("ompl") is not None)
    if math.isinf(time_limit) and use_ompl and iterations is None:
        raise ParameterError("escape_path: without a time_limit the OMPL planner needs an iterations budget")
    h, dth = lattice_resolution(scene, resolution)
    cert = SegmentCertifier(scene, threads, min_fraction)
    depth0 = cert.depth(q0.reshape(1, 3))[0]
    if depth0 > 0:
        raise ParameterError(f"escape_path: the start pose {q0.tolist()} is in collision "
                             f"(penetration depth {depth0:.3g}); give a collision-free pose")
    angles = lattice_angles(scene) if angles is None else [float(a) for a in angles]
    deadline = t_start + time_limit
    best = EscapePath(upper=None, path=q0.reshape(1, 3).copy(), found=False, expanded=0, seconds=0.0,
                      resolution=(h, 2.0 * math.pi / max(8, int(math.ceil(2.0 * math.pi / dth - CEIL_SLACK)))))
    if planner in ("auto", "deterministic", "slices") and FreeSliceGraph.too_large(scene) is None:
        budget = time_limit if planner == "slices" else 0.5 * time_limit
        routed = slice_escape(scene, q0, None if math.isinf(budget) else budget, threads=threads,
                              good_enough=good_enough, certifier=cert, focus=focus)
        if routed.found:
            best = replace(best, upper=routed.upper, path=routed.path, found=True, method=routed.method,
                           exit_direction=routed.exit_direction)
        if planner == "slices" or (routed.found and _meets(routed.upper, good_enough)):
            return replace(best, seconds=time.perf_counter() - t_start, evaluated=cert.evaluated, passes=0)
    now = time.perf_counter()
    share = 0.0 if planner == "ompl" else 0.5 if use_ompl else 1.0
    lattice_deadline = now if share == 0.0 else now + share * (deadline - now)   # (inf without a clock)
    expanded, passes, exhausted = 0, 0, True
    for level in range(refinements + 1):
        scale = 0.5 ** level
        for angle in angles:
            if time.perf_counter() > lattice_deadline or expanded >= max_nodes or (
                    best.found and good_enough is not None and _meets(best.upper, good_enough)):
                break
            search = LatticeEscapeSearch(scene, q0, h * scale, dth * scale, angle, cert)
            if level == 0 and search.lattice.size > MAX_LATTICE:
                raise ParameterError(f"escape_path: the lattice would have {search.lattice.size} nodes "
                                     f"(more than {MAX_LATTICE}); use a coarser resolution than h={h:.3g}")
            if level > 0 and search.lattice.size > MAX_REFINED_LATTICE:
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
                if not best.found or best.upper is None or upper < best.upper - ENERGY_RTOL * max(1.0, abs(upper)):
                    best = replace(best, upper=upper, path=path, found=True,
                                   exit_direction=search.exit_direction(path[-1, 0], path[-1, 1]),
                                   resolution=(search.lattice.h, search.lattice.dth),
                                   method=f"lattice(angle={math.degrees(angle):.0f}deg, h={search.lattice.h:.4g})")
        if best.found and good_enough is None:
            break  # the default: refine only to find a path at all
    if use_ompl and deadline - time.perf_counter() > 0.1 and not (best.found and _meets(best.upper, good_enough)):
        left = deadline - time.perf_counter()
        plan = plan_escape(scene, q0, None if math.isinf(left) else left, threads=threads, good_enough=good_enough,
                           certifier=cert, lower=lower if lower is not None and math.isfinite(lower) else None,
                           iterations=iterations)
        if plan.found and plan.upper is not None and (
                not best.found or best.upper is None or plan.upper < best.upper):  # keep the better
            best = replace(best, upper=plan.upper, path=plan.path, found=True, method=plan.method,
                           exit_direction=plan.exit_direction)
    return replace(best, expanded=expanded, seconds=time.perf_counter() - t_start, evaluated=cert.evaluated,
                   exhausted=exhausted and passes > 0 and not best.found, passes=passes)
