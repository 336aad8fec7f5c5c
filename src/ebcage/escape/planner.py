"""Escape paths planned with OMPL: certified upper bounds through narrow exits.

:func:`plan_escape` searches a path from a pose to a pose *beyond the gripper's reach*
with a sampling-based planner of OMPL (``pip install ebcage[planning]``), by bisection on
the energy level ``E``: a pose is valid when its clearance (:func:`ebcage.escape.clearance.clearance`,
a lower bound on the part-gripper distance) is at least ``margin`` and ``P(q) <= P(pose) + E``.
OMPL's motion validator is ebcage's :class:`~ebcage.escape.certificate.SegmentCertifier` (the clearance
sum rule with bisection, see :mod:`ebcage.escape`), not a discrete check, so every motion
the planner uses is certified collision-free over its whole length; the returned path is
certified once more, segment by segment, and rejected if any segment fails.  A start pose
in contact (clearance below ``margin``) first leaves by a short pure translation certified
by the exact swept-region test.  ``P`` is linear in ``x, y``, so its maximum on a segment
is at an end: ``upper = max P over the path's poses - P(pose)`` is an energy with which the
part provably escapes.

Narrow exits: pairs of gripper pieces closer than the part's diameter are *gaps*; where the
part fits through one (its width across the gap, at some angle, is below the gap's width)
the planner samples poses along the gap's axis at those angles as well as uniformly, with
PRM (a roadmap, which keeps such rare samples; OMPL's samplers are replaced through
``setValidStateSamplerAllocator``).  Without gaps RRTConnect is used.  A failed level is
no proof that no path exists there: the bisection only narrows the upper bound.

Randomness: the samplers here use NumPy's generator seeded with ``seed`` and OMPL's is
seeded by ``ompl.util.RNG.setSeed(seed + 1)`` before each call (repeated calls with one seed
gave the same paths, in one process and across processes); a planning attempt still ends at
a time limit, so a much slower or faster machine can end one elsewhere.  With a count budget
(``iterations``) no clock is read: PRM's roadmap grows by counted milestones in this thread,
every draw from the seeded sampler, so the result is the same on any machine.

Examples
--------
>>> import ebcage
>>> scene = ebcage.library.scenes.load("cup")
>>> res = plan_escape(scene, (0.0, 0.05 * np.cos(np.pi / 32), 0.0), time_limit=None, iterations=32)
>>> res.found, bool(res.upper >= 9.81 * 0.06), res.method  # u* = m g 0.06 (exact)
(True, True, 'ompl(PRM, level bisection)')
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .._checks import check_choice, check_instance, check_int, check_number, check_pose, need_extra
from ..errors import ParameterError
from ..scene import Scene
from ..tolerances import PLANNER_MARGIN_DIVISOR, ROADMAP_EDGE_FLOOR
from .certificate import SegmentCertifier, certify_path
from .lattice import LatticeEscapeSearch
from .start import PlannedEscape, SearchStart

__all__ = ["plan_escape", "narrow_gaps", "Gap", "PLANNERS"]

#: OMPL planners :func:`plan_escape` accepts ("auto": PRM with gap sampling, else RRTConnect).
PLANNERS = ("auto", "RRTConnect", "PRM", "RRTstar", "BITstar")
# Angles tried for the part's width across a gap, and deepest bisection of one motion.
_ANGLES = 1440
_MAX_DEPTH = 16
# Shortest time given to one level after the first success (seconds); most levels tried.
_MIN_ATTEMPT = 0.25
_MAX_LEVELS = 40


@dataclass(frozen=True)
class Gap:
    """A narrow exit between two gripper pieces: ``mid`` its centre, ``normal`` the unit
    vector across it, ``width`` the pieces' distance, ``angles`` part angles (radians)
    at which the part's width across the gap is below ``width`` minus twice the margin,
    ``offsets`` the centroid's offset across the gap that centres the part at each angle,
    ``span`` the interval along the gap (from ``mid``, along the normal turned +90 degrees)
    where both pieces face each other (a long channel has a long span).
    """

    mid: np.ndarray
    normal: np.ndarray
    width: float
    angles: np.ndarray
    offsets: np.ndarray
    span: Tuple[float, float] = (0.0, 0.0)


def _ompl() -> Tuple[Any, Any, Any]:
    need_extra("ompl", "planning", "planned escape paths", package="OMPL")
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou
    return ob, og, ou


def narrow_gaps(scene: Scene, margin: float = 0.0) -> List[Gap]:
    """Gaps between gripper pieces narrower than the part's diameter that the part fits through.

    Examples
    --------
    >>> import ebcage
    >>> narrow_gaps(ebcage.library.scenes.load("cup"))  # the cup's opening is wide
    []
    """
    from shapely import STRtree
    from shapely.geometry import Polygon
    from shapely.ops import nearest_points
    pieces = [Polygon(p) for p in scene.gripper_pieces]
    local = scene.local_polygon
    th = np.arange(_ANGLES) * (2.0 * math.pi / _ANGLES)
    gaps = []
    near = STRtree(pieces).query(pieces, predicate="dwithin", distance=scene.object_diameter)
    for i, j in near.T[near[0] < near[1]]:  # pairs of pieces closer than the part's diameter
        a, b = pieces[i], pieces[j]
        w = float(a.distance(b))
        if not 0.0 < w < scene.object_diameter:
            continue
        pa, pb = (np.array(p.coords[0]) for p in nearest_points(a, b))
        n = (pb - pa) / np.linalg.norm(pb - pa)
        # the part's extent along n at angle t: local points rotated by t, projected on n
        proj = (np.cos(th)[:, None] * local[:, 0] - np.sin(th)[:, None] * local[:, 1]) * n[0] + \
               (np.sin(th)[:, None] * local[:, 0] + np.cos(th)[:, None] * local[:, 1]) * n[1]
        lo, hi = proj.min(1), proj.max(1)
        fits = hi - lo < w - 2.0 * margin
        if fits.any():
            mid, tangent = 0.5 * (pa + pb), np.array([-n[1], n[0]])
            ta, tb = (np.asarray(p.exterior.coords) @ tangent - mid @ tangent for p in (a, b))
            span = (float(max(ta.min(), tb.min())), float(min(ta.max(), tb.max())))
            gaps.append(Gap(mid, n, w, th[fits], -0.5 * (lo + hi)[fits], (min(span[0], 0.0), max(span[1], 0.0))))
    return gaps


class _Problem:
    """The validity of poses at one energy level, vectorised, and the samplers' pools."""

    def __init__(self, cert: SegmentCertifier, grad: Tuple[float, float], level: float, margin: float,
                 lo: np.ndarray, hi: np.ndarray, gaps: List[Gap], rng: np.random.Generator, reach: float):
        self.cert, (self.a, self.b), self.level, self.margin = cert, grad, level, margin
        self.lo, self.hi, self.gaps, self.rng, self.reach = lo, hi, gaps, rng, reach
        self.step = 0.5 * reach  # the longest motion tried (in the certifier's length)
        self.pool = np.zeros((0, 3))

    def valid(self, q: np.ndarray) -> np.ndarray:
        ok = (self.a * q[:, 0] + self.b * q[:, 1] <= self.level) & np.all(q[:, :2] >= self.lo, 1) & \
            np.all(q[:, :2] <= self.hi, 1)
        ok[ok] = self.cert.clearance(q[ok]) >= self.margin
        return ok

    def motion(self, qa: np.ndarray, qb: np.ndarray) -> bool:
        """The straight motion qa -> qb (qb's angle unwrapped) is certified and qb is valid.

        Motions longer than ``reach`` are refused (the planners then connect near poses); 33
        evenly spaced poses must have clearance >= margin / 2, and the pieces between them are
        certified by the sum rule with bisection.
        """
        L = float(self.cert.length(qa[None], qb[None])[0])
        if L > self.step or not self.valid(qb[None])[0]:
            return False
        t = np.linspace(0.0, 1.0, 33)[:, None]
        q = (1.0 - t) * qa + t * qb
        c = self.cert.clearance(q)
        if c[1:-1].min() < 0.5 * self.margin:
            return False
        depth = int(min(_MAX_DEPTH, max(0, math.ceil(math.log2(max(L / 32, self.margin) / self.margin)) + 2)))
        return bool(self.cert.certify(q[:-1], q[1:], c[:-1], c[1:], depth).all())

    def candidates(self, n: int) -> np.ndarray:
        """Poses drawn uniformly in the bounds and, with gaps, half along the gaps' axes."""
        r = self.rng
        q = np.column_stack([r.uniform(self.lo[0], self.hi[0], n), r.uniform(self.lo[1], self.hi[1], n),
                             r.uniform(-math.pi, math.pi, n)])
        if self.gaps:
            m = n // 2
            g = r.integers(len(self.gaps), size=m)
            for k, gap in enumerate(self.gaps):
                sel = np.flatnonzero(g == k)
                j = r.integers(len(gap.angles), size=sel.size)
                th = gap.angles[j] + r.uniform(-0.5, 0.5, sel.size) * (2.0 * math.pi / _ANGLES)
                tangent = np.array([-gap.normal[1], gap.normal[0]])
                slack = 0.5 * gap.width - self.margin
                across = gap.offsets[j] + r.uniform(-1.0, 1.0, sel.size) * slack * 0.5
                along = r.uniform(gap.span[0] - self.reach, gap.span[1] + self.reach, sel.size)
                # half of them at any angle near the axis: the poses of tilting into the gap
                free = r.random(sel.size) < 0.5
                th[free] = r.uniform(-math.pi, math.pi, int(free.sum()))
                across[free] = r.uniform(-self.reach, self.reach, int(free.sum())) * 0.5
                xy = gap.mid + across[:, None] * gap.normal + along[:, None] * tangent
                q[sel] = np.column_stack([xy, np.mod(th + math.pi, 2.0 * math.pi) - math.pi])
        return q

    def draw(self) -> Optional[np.ndarray]:
        """A valid pose from the pool, refilled in vectorised batches."""
        for _ in range(20):
            if len(self.pool):
                q, self.pool = self.pool[-1], self.pool[:-1]
                return q
            c = self.candidates(512)
            self.pool = c[self.valid(c)]
        return None


def _classes(ob: Any) -> Tuple[type, type]:
    """OMPL subclasses (defined once OMPL is imported): the certified motion validator and the
    pooled valid-state sampler.
    """

    def pose(s: Any, ref: Optional[np.ndarray] = None) -> np.ndarray:
        th = s.getYaw()
        if ref is not None:  # OMPL interpolates the angle along the shorter arc
            th = ref[2] + (th - ref[2] + math.pi) % (2.0 * math.pi) - math.pi
        return np.array([s.getX(), s.getY(), th])

    class CertifiedMotions(ob.MotionValidator):
        def __init__(self, si: Any, problem: _Problem):
            super().__init__(si)
            self.problem = problem

        def checkMotion(self, s1: Any, s2: Any, *last_valid: Any) -> bool:
            if last_valid:  # the variant reporting the last valid state: not offered
                return False
            qa = pose(s1)
            return self.problem.motion(qa, pose(s2, qa))

    class PooledSampler(ob.ValidStateSampler):
        def __init__(self, si: Any, problem: _Problem):
            super().__init__(si)
            self.problem = problem

        def sample(self, s: Any) -> bool:
            q = self.problem.draw()
            if q is None:
                return False
            s.setX(float(q[0])), s.setY(float(q[1])), s.setYaw(float(q[2]))
            return True

        def sampleNear(self, s: Any, near: Any, distance: float) -> bool:
            c = pose(near) + self.problem.rng.uniform(-distance, distance, (32, 3))
            c[:, 2] = np.mod(c[:, 2] + math.pi, 2.0 * math.pi) - math.pi
            c = c[self.problem.valid(c)]
            if not len(c):
                return False
            s.setX(float(c[0, 0])), s.setY(float(c[0, 1])), s.setYaw(float(c[0, 2]))
            return True

    return CertifiedMotions, PooledSampler


def _goals(search: LatticeEscapeSearch, gaps: List[Gap], theta0: float, offset: float) -> np.ndarray:
    """Poses beyond the gripper's reach on a ring around its bounding box, at a few angles."""
    lo, hi = search.lo, search.hi
    t = (np.arange(8) + 0.5) / 8
    xs, ys = lo[0] + t * (hi[0] - lo[0]), lo[1] + t * (hi[1] - lo[1])
    pts = [np.column_stack([xs, np.full(8, lo[1] - offset)]), np.column_stack([xs, np.full(8, hi[1] + offset)]),
           np.column_stack([np.full(8, lo[0] - offset), ys]), np.column_stack([np.full(8, hi[0] + offset), ys])]
    c = offset / math.sqrt(2.0)
    pts.append(np.array([[lo[0] - c, lo[1] - c], [hi[0] + c, lo[1] - c], [hi[0] + c, hi[1] + c],
                         [lo[0] - c, hi[1] + c]]))
    xy = np.vstack(pts)
    thetas = [theta0, theta0 + 0.5 * math.pi] + [float(g.angles[len(g.angles) // 2]) for g in gaps[:4]]
    thetas = np.mod(np.asarray(thetas) + math.pi, 2.0 * math.pi) - math.pi
    q = np.column_stack([np.repeat(xy, len(thetas), 0), np.tile(thetas, len(xy))])
    return q[search.beyond(q[:, 0], q[:, 1])]


def _plan_level(problem: _Problem, start: np.ndarray, goals: np.ndarray, name: str, seconds: float,
                reach: float, milestones: Optional[int] = None) -> Optional[np.ndarray]:
    """One OMPL query at the problem's level: the simplified path (angles unwrapped) or None.

    With ``milestones`` (a count budget) the query is PRM's roadmap grown by that many
    milestones at most, in chunks, with a roadmap search after each (see :func:`_roadmap_path`):
    deterministic per seed, whatever the machine's speed.
    """
    ob, og, _ = _ompl()
    motions_cls, sampler_cls = _classes(ob)
    space = ob.SE2StateSpace()
    b = ob.RealVectorBounds(2)
    for i in range(2):
        b.setLow(i, float(problem.lo[i]))
        b.setHigh(i, float(problem.hi[i]))
    space.setBounds(b)
    space.setSubspaceWeight(1, float(problem.cert.rho))  # OMPL's distance = the certifier's length
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: bool(problem.valid(np.array([[s.getX(), s.getY(), s.getYaw()]]))[0]))
    keep: list = [motions_cls(si, problem)]  # Python owns the subclass instances: keep them alive
    si.setMotionValidator(keep[0])

    def allocate(si_: Any) -> Any:
        keep.append(sampler_cls(si_, problem))
        return keep[-1]
    si.setValidStateSamplerAllocator(allocate)
    si.setup()

    def state(q: np.ndarray) -> Any:
        s = space.allocState()
        s.setX(float(q[0])), s.setY(float(q[1])), s.setYaw(float(math.remainder(q[2], 2.0 * math.pi)))
        return s
    pdef = ob.ProblemDefinition(si)
    pdef.addStartState(state(start))
    goal = ob.GoalStates(si)
    # PRM adds goal states after the first from a second thread, which would need the GIL
    # while OMPL's solve() holds it: give PRM one goal, the one of least potential
    for q in (goals[:1] if name.startswith("PRM") else goals):
        goal.addState(state(q))
    pdef.setGoal(goal)
    planner = getattr(og, name)(si)
    if hasattr(planner, "setRange"):
        planner.setRange(0.45 * reach)
    planner.setProblemDefinition(pdef)
    planner.setup()
    if milestones is not None:
        return _roadmap_path(ob, si, planner, problem, start, milestones)
    planner.solve(float(seconds))
    if not pdef.hasExactSolution():
        return None
    path = pdef.getSolutionPath()
    og.PathSimplifier(si).simplify(path, max(0.05, 0.2 * seconds))
    out = [start.astype(float)]
    for s in path.getStates()[1:]:
        th = out[-1][2] + math.remainder(s.getYaw() - out[-1][2], 2.0 * math.pi)
        out.append(np.array([s.getX(), s.getY(), th]))
    return np.array(out)


#: Milestones added to the roadmap between two searches of it (count budgets).
_CHUNK = 64


def _roadmap_path(ob: Any, si: Any, planner: Any, problem: _Problem, start: np.ndarray,
                  milestones: int) -> Optional[np.ndarray]:
    """PRM driven by counts: ``solve(0)`` puts the start and the goal in the roadmap, then the
    roadmap grows (PRM's own ``growRoadmap``, in this thread: every draw is the problem's
    seeded sampler, every edge its certified motion) by ``_CHUNK`` milestones at a time until
    ``milestones``; after each chunk the shortest roadmap path from the start to the goal, if
    any, is shortcut greedily (certified motions) and returned.  No clock, no second thread.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra
    problem.step *= 4.0                      # PRM joins k nearest milestones: let it join farther ones
    planner.solve(0.0)                       # adds start and goal, grows nothing
    target = 0
    while target < milestones:
        target = min(milestones, target + _CHUNK)
        planner.growRoadmapPtc(ob.PlannerTerminationCondition(lambda: planner.milestoneCount() >= target + 2))
        data = ob.PlannerData(si)
        planner.getPlannerData(data)
        n = data.numVertices()
        if not (data.numStartVertices() and data.numGoalVertices()):
            return None
        q = np.array([[st.getX(), st.getY(), st.getYaw()] for st in
                      (data.getVertex(i).getState() for i in range(n))])
        rows = [(i, j) for i in range(n) for j in data.getEdges(i)]
        if not rows:
            continue
        u, v = np.array(rows).T
        length = problem.cert.length(q[u], _unwrapped(q[u], q[v])) + ROADMAP_EDGE_FLOOR
        graph = coo_matrix((length, (u, v)), shape=(n, n)).tocsr()
        first, goal = int(data.getStartIndex(0)), int(data.getGoalIndex(0))
        _, pred = dijkstra(graph, directed=False, indices=first, return_predecessors=True)
        if pred[goal] < 0:
            continue
        chain = [goal]
        while chain[-1] != first:
            chain.append(int(pred[chain[-1]]))
        path = [start.astype(float)]
        for k in chain[::-1][1:]:
            path.append(_unwrapped(path[-1][None], q[k][None])[0])
        return _shortcut(problem, np.array(path))
    return None


def _unwrapped(ref: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``q`` with its angles moved by whole turns to within pi of ``ref``'s (OMPL's shorter arc)."""
    out = np.array(q, float)
    out[:, 2] = ref[:, 2] + np.mod(out[:, 2] - ref[:, 2] + math.pi, 2.0 * math.pi) - math.pi
    return out


def _shortcut(problem: _Problem, path: np.ndarray, tries: int = 8) -> np.ndarray:
    """Greedy, deterministic shortcuts: from each kept pose, the farthest of the next ``tries``
    poses reachable by one certified motion.
    """
    out, i = [path[0]], 0
    while i < len(path) - 1:
        nxt = i + 1
        for j in range(min(len(path) - 1, i + tries), i + 1, -1):
            if problem.motion(path[i], path[j]):
                nxt = j
                break
        out.append(path[nxt])
        i = nxt
    return np.array(out)


def plan_escape(scene: Scene, pose: ArrayLike, time_limit: Optional[float] = 20.0, *, planner: str = "auto",
                seed: int = 0, margin: Optional[float] = None, threads: int = 0, lower: Optional[float] = None,
                good_enough: Optional[float] = None, tolerance: float = 0.02,
                certifier: Optional[SegmentCertifier] = None, iterations: Optional[int] = None) -> PlannedEscape:
    """Certified escape path planned with OMPL, by bisection on the energy level.

    Parameters
    ----------
    scene : Scene
    pose : sequence of 3 floats
        Collision-free start pose (touching is allowed).
    time_limit : float or None
        Wall-clock budget (seconds) of all planning attempts; None: none (with ``iterations``).
    planner : str
        One of :data:`PLANNERS`; ``"auto"``: PRM sampling along narrow gaps when the gripper
        has any (:func:`narrow_gaps`), else RRTConnect.
    seed : int
        Seed of the samplers (see the module docstring on OMPL's own generator).
    margin : float, optional
        Least clearance of the planner's poses (default ``diameter(part) / 1000``).
    threads : int
        Threads of the clearance kernel (0: all cores).
    lower : float, optional
        A lower bound on the escape energy: the bisection does not try levels below it.
    good_enough : float, optional
        Stop once the upper bound is at most this.
    tolerance : float
        Stop once the bisection's bracket is below this fraction of the upper bound.
    certifier : SegmentCertifier, optional
        Share a certifier (and its evaluation count) with a caller.
    iterations : int, optional
        A count budget instead of the clock: each level grows PRM's roadmap (with the gap
        sampling) by at most this many milestones (twice, then four times as many on the
        retries of a level above ``lower``), at most 40 levels, and the path is shortcut
        without OMPL's timed simplifier; deterministic per seed.  ``time_limit`` still stops
        between levels if given.

    Returns
    -------
    PlannedEscape

    Raises
    ------
    EbcageError
        If OMPL is not installed (``pip install ebcage[planning]``).
    ParameterError
        If ``pose`` is in collision or an argument is out of range.
    """
    t0 = time.perf_counter()
    check_instance(scene, "scene", Scene, "an ebcage.Scene")
    q0 = check_pose(pose)
    if iterations is not None:
        iterations = check_int(iterations, "iterations", 1)
    if time_limit is None and iterations is None:
        raise ParameterError("plan_escape: give a time_limit or an iterations budget")
    time_limit = math.inf if time_limit is None else check_number(time_limit, "time_limit", positive=True)
    planner = check_choice(planner, "planner", PLANNERS)
    seed = check_int(seed, "seed", 0)
    threads = check_int(threads, "threads", 0)
    tolerance = check_number(tolerance, "tolerance", positive=True, maximum=1.0)
    margin = scene.object_diameter / PLANNER_MARGIN_DIVISOR if margin is None else \
        check_number(margin, "margin", positive=True)
    _, _, ou = _ompl()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed + 1)  # (OMPL refuses 0; honoured only before its first draw in the process)
    st = SearchStart(scene, q0, "plan_escape", margin, certifier or SegmentCertifier(scene, threads))
    if st.beyond:
        return st.beyond_result(t0)
    cert, grad, p0, search = st.cert, st.grad, st.p0, st.search
    deadline = t0 + time_limit
    gaps = narrow_gaps(scene, margin)
    # counts drive PRM's roadmap growth (the other planners' loops watch the clock)
    name = ("PRM" if gaps or iterations else "RRTConnect") if planner == "auto" else planner
    if iterations is not None and name != "PRM":
        raise ParameterError(f"plan_escape: an iterations budget needs planner 'PRM' or 'auto', not {name!r}")
    method = f"ompl({name}{'+gaps' if gaps else ''}, level bisection)"
    start = q0 if cert.clearance(q0[None])[0] >= margin else cert.lift_off(q0, grad, margin)
    if start is None:
        return PlannedEscape(False, None, q0[None].copy(), "", time.perf_counter() - t0, evaluated=cert.evaluated)
    reach = 2.0 * scene.rho
    lo, hi = search.lo - (2.0 * reach + 4.0 * margin), search.hi + (2.0 * reach + 4.0 * margin)
    goals_all = _goals(search, gaps, float(q0[2]), scene.rho + 3.0 * margin)
    pg = grad[0] * goals_all[:, 0] + grad[1] * goals_all[:, 1]
    corners = np.array([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], lo[1]], [hi[0], hi[1]]])
    e_top = float(np.max(corners @ np.asarray(grad)) - p0)
    e_low = max(float(lower or 0.0), float(grad[0] * start[0] + grad[1] * start[1] - p0), 0.0)
    rng = np.random.default_rng(seed)
    best: Optional[np.ndarray] = None
    upper = math.inf
    levels: List[Tuple[float, bool, float]] = []
    t_found = math.inf  # how long the first successful attempt took: the scale of later ones
    step = 0.2
    retries, boost = 0, 1.0  # with a certified lower bound, a failed level is tried again, longer
    while True:
        left = deadline - time.perf_counter()
        if left <= 0.05 or len(levels) >= _MAX_LEVELS or (best is not None and (
                min(upper - e_low, step * upper) <= tolerance * upper or
                (good_enough is not None and upper <= good_enough))):
            break
        # below the best path, by ``step`` (halved after a failure), or midway to the lower bound
        E = e_top if best is None else max(0.5 * (e_low + upper), (1.0 - step) * upper)
        goals = goals_all[pg <= p0 + E][np.argsort(pg[pg <= p0 + E], kind="stable")]
        path = None
        if len(goals):
            problem = _Problem(cert, grad, p0 + E, margin, lo, hi, gaps, rng, reach)
            if best is None:  # the first level (the whole box): most of the time, it ends when it succeeds
                share = 0.9 * left
            else:  # lower levels are harder: a few times the first success, at most 20 % of what is left
                share = min(0.5 * left, boost * min(0.2 * left, max(_MIN_ATTEMPT, 4.0 * t_found)))
            t_level = time.perf_counter()
            path = _plan_level(problem, start, goals, name, max(0.05, share), reach,
                               None if iterations is None else int(boost * iterations))
            if path is not None:
                path = np.vstack([q0, path]) if start is not q0 else path
                if not certify_path(cert, path, 0.5 * margin).all():
                    path = None
        levels.append((E, path is not None, time.perf_counter() - t_level if len(goals) else 0.0))
        if path is not None and best is None:
            t_found = levels[-1][2]
        if path is None:
            if best is None:  # no path even at the top level: no use trying lower ones
                break
            if lower is not None and retries < 2:  # a failure is no proof: the same level, twice as long
                retries, boost = retries + 1, 2.0 * boost
                continue
            retries, boost = 0, 1.0
            e_low, step = E, 0.5 * step
            continue
        retries, boost = 0, 1.0
        u = max(0.0, float(np.max(grad[0] * path[:, 0] + grad[1] * path[:, 1]) - p0))
        if u < upper:
            best, upper = path, u
        e_top = min(e_top, upper)
    if best is None:
        return PlannedEscape(False, None, q0[None].copy(), "", time.perf_counter() - t0, evaluated=cert.evaluated,
                             levels=levels)
    return PlannedEscape(True, upper, best, method, time.perf_counter() - t0,
                         search.exit_direction(best[-1, 0], best[-1, 1]), cert.evaluated, levels)
