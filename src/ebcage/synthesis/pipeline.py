"""Stage 6: EBCS-2D end to end, from a scene to energy-bounded cages ranked by energy.

Functional entry point :func:`synthesize`; :class:`CageComplex` keeps the sampled,
lifted and triangulated stack so that several potentials (push directions) or pose
queries reuse it.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Dict, List, Optional, Set, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .. import _core
from .._checks import check_choice, check_int, check_number, check_pose
from ..errors import ParameterError
from ..options import FILTRATIONS, ComplexOptions, MemoryEstimate, check_memory, memory_estimate, thread_count
from ..persistence import VoidPairs, extract
from ..results import Cage, Result, refinement_history, symmetric_duplicates_dropped
from ..scene import Scene
from ..slices import SliceGraph, alignment_angles, free_vertex_poses, rest_cages
from ..slices._ahead import adopt, on_overlay
from ..slices._rest import boundary_vertices_of
from ..tolerances import COORDINATE_RTOL, DEPTH_EPS_FRACTION
from .complex import DualGraph, WeightedComplex, build_complex, dual_graph
from .filtration import _FACE_ROWS, Filtration, filtration_values, void_pairs
from .lifting import LiftedSamples, lift, lifted_to_pose, witness_points
from .sampling import CollisionSamples, region_draws, sample_collisions, sample_near

__all__ = ["CageComplex", "synthesize"]

Progress = Callable[[str, float], None]


class CageComplex:
    """The sampled, lifted and triangulated configuration space of a scene.

    Built once; :meth:`cages` then runs filtration, persistence and extraction for any
    linear potential, which is what a push-direction sweep needs.

    Parameters
    ----------
    scene : Scene
    options : ComplexOptions, optional
        Samples, seed, copies, lambda, eps, nu, filtration, periodic, threads, max_memory
        (see :class:`~ebcage.options.ComplexOptions`); keyword arguments of the same names
        override single fields.
    progress : callable, optional
        Called as ``progress(stage, seconds)`` after each stage.
    """

    def __init__(self, scene: Scene, options: Optional[ComplexOptions] = None, *,
                 progress: Optional[Progress] = None, **overrides: Any):
        if not isinstance(scene, Scene):
            raise ParameterError(f"scene must be an ebcage.Scene, got {type(scene).__name__}")
        opts = ComplexOptions.merge(options, overrides)
        self.scene, self.options = scene, opts
        self.samples, self.seed, self.copies = opts.samples, opts.seed, opts.copies
        self.lam, self.nu, self.periodic, self.threads = opts.lam, opts.nu, opts.periodic, opts.threads
        # rounding of depths grows with the coordinates' magnitude, not only the scene's size
        far = float(np.abs(np.concatenate([scene.polygon, *scene.gripper])).max())
        self.eps = DEPTH_EPS_FRACTION * scene.half_width + COORDINATE_RTOL * far if opts.eps is None else opts.eps
        if self.eps >= scene.object_diameter:  # no penetration depth exceeds the part's diameter
            raise ParameterError(f"eps ({self.eps:g}) is too large: at least the largest possible penetration "
                                 f"depth (the part's diameter, {scene.object_diameter:g}); take eps far smaller "
                                 "(default 1e-9 of the workspace)")
        if progress is not None and not callable(progress):
            raise ParameterError(f"progress must be callable (stage, seconds), got {type(progress).__name__}")
        self.timings: Dict[str, float] = {}
        # the slices do not depend on the samples: build them in a thread while the complex is
        # sampled and triangulated (GEOS and the core release the GIL)
        self._slices_ahead: "Optional[Future[Tuple[SliceGraph, float]]]" = None
        # then, in the same thread, what the first graph will be asked for (_speculate)
        self._speculation: "Optional[Future[_Ahead]]" = None
        self._ahead: Optional[_Ahead] = None    # what it builds, as it goes
        self._stop = threading.Event()    # set: the speculation stops at its next step
        # the slabs the slices will hold at the complex's peak (a thin part's plan has more)
        self.slab_count = SliceGraph.slab_count(scene, opts.slices)
        say = progress or (lambda stage, seconds: None)
        limit = opts.memory_limit
        copies = self.copies
        check_memory(memory_estimate(self.samples, 0, copies, scene, opts.periodic, opts.refine, self.slab_count),
                     limit, "sampling")
        if self.slab_count and opts.threads != 1:    # threads=1: one thread, the slices after the complex
            pool = ThreadPoolExecutor(1, thread_name_prefix="ebcage-slices")
            self._slices_ahead = pool.submit(_timed_slices, scene, opts.slices, opts.threads)
            if self._speculate:
                self._ahead = _Ahead()
                self._speculation = pool.submit(_speculate, self._slices_ahead, opts.slice_rounds, self._stop,
                                                self._ahead)
            pool.shutdown(wait=False)
        try:
            self._build_all(scene, opts, say)
        except BaseException:
            self._stop.set()          # a Ctrl-C or an error: the thread ends with the first graph
            raise

    #: Whether the slices' thread goes on, after the first graph, to what the synthesis will ask
    #: of it (its own cages, resting poses, the refined graphs at the cages it alone would
    #: choose): the same answers either way, the slices' cost off the main thread where it can.
    _speculate = True

    def _build_all(self, scene: Scene, opts: ComplexOptions, say: Progress) -> None:
        """Sampling, the complex and its refinement rounds (the first pass of ``__init__``)."""
        t0 = time.perf_counter()
        self.region, self.refine_rounds = opts.region, opts.refine
        first = self.samples if opts.refine == 0 else max(1, int(round(self.samples * (1 - opts.refine_share))))
        # `samples` counts draws over the whole workspace: the reach region gets the same density,
        # so a run keeps the colliding samples (and the time) of a workspace run, with fewer draws
        hits = sample_collisions(scene, region_draws(scene, first, opts.region), self.seed, self.threads, opts.region)
        self.drawn, self.region_fraction = hits.drawn, hits.region_fraction
        self.refinement: List[Dict[str, Any]] = []  # per round: drawn, colliding, targets
        # per round: the best cage's bound before it, and its seconds (history)
        self.round_bounds: List[Tuple[Optional[float], float]] = []
        self._build(hits, say, t0)
        if opts.refine:
            self._refine(hits, first, say)
        self.timings["build"] = time.perf_counter() - t0

    def _triangulation_threads(self) -> int:
        """CGAL's parallel triangulation leaves one core to the slices' thread while that runs:
        sharing a core with it, the triangulation took 2-3 times as long (its threads wait on
        each other's locks; the demo's 0.50 s against 0.24 s on one thread, docs/guide/defaults.md).
        """
        busy = [f for f in (self._slices_ahead, self._speculation) if f is not None and not f.done()]
        if not busy:
            return self.threads
        return max(1, thread_count(self.threads) - 1)

    def _refine(self, hits: CollisionSamples, first: int, say: Progress) -> None:
        """Adaptive refinement within the budget: ``options.refine`` rounds share the draws
        left after the first pass.
        """
        rounds, left = self.options.refine, self.samples - first
        for r in range(rounds):
            n_r = left // (rounds - r)
            left -= n_r
            self._round(n_r, say)

    def round_memory(self, samples: int) -> MemoryEstimate:
        """Estimated peak memory of a :meth:`refine_round` of ``samples`` draws (what it checks
        against the memory limit; its draws are counted as colliding, as nearly all are).
        """
        return memory_estimate(self.samples + samples, self.colliding + samples, self.copies, self.scene,
                               self.periodic, 1, self.slab_count)

    def refine_round(self, samples: int, progress: Optional[Progress] = None) -> Dict[str, Any]:
        """One more refinement round of ``samples`` draws beyond the budget (anytime use, e.g.
        until an upper bound is close enough); returns its record (also in ``stats``).

        Examples
        --------
        >>> from ebcage.library import scenes
        >>> cc = CageComplex(scenes.load("cup"), samples=8_000, seed=1, filtration="sharp")
        >>> cc.refine_round(4_000)["drawn"], cc.samples
        (4000, 12000)
        """
        n = check_int(samples, "samples", 1)
        check_memory(self.round_memory(n), self.options.memory_limit, "refinement")
        self.samples += n
        rec = self._round(n, progress or (lambda stage, seconds: None))
        self.timings["build"] += self.timings["last_round"]
        return rec

    def _round(self, n: int, say: Progress) -> Dict[str, Any]:
        """Draw ``n`` poses around the lowest walls of the best cages (the triangle that opens
        at a cage's escape level and those about to open above it) and rebuild the complex
        from all colliding samples; with nothing to refine around, draw them uniformly.
        """
        t_r = time.perf_counter()
        r = len(self.refinement)
        seed = [self.seed, r + 1]
        tris, level = self._refine_targets(n)
        # a quarter of the round (all of it with nothing to refine around) stays uniform: a
        # hedge against a first pass whose best cage is not the one that matters
        n_near = n - n // 4 if len(tris) else 0
        parts = []
        if n_near:
            # larger triangles (sparser samples) get more draws
            size = np.linalg.norm(tris - np.roll(tris, 1, axis=1), axis=2).max(axis=1)
            parts.append(sample_near(self.scene, tris, n_near, seed, self.lam, threads=self.threads,
                                     weights=size ** 2))
        if n - n_near:
            parts.append(sample_collisions(self.scene, n - n_near,
                                           int(np.random.SeedSequence(seed).generate_state(1)[0]),
                                           self.threads, self.region))
        new = CollisionSamples(np.concatenate([np.zeros((0, 3))] + [h.poses for h in parts]),
                               np.concatenate([np.zeros(0)] + [h.depth for h in parts]),
                               sum(h.drawn for h in parts))
        self.drawn += new.drawn
        rec = {"round": r + 1, "drawn": int(new.drawn), "colliding": int(len(new.poses)),
               "targets": int(len(tris)), "level": level}
        self.refinement.append(rec)
        hits = self.hits
        hits = CollisionSamples(np.concatenate([hits.poses, new.poses]), np.concatenate([hits.depth, new.depth]),
                                hits.drawn + new.drawn, hits.region_fraction)
        self._build(hits, say, time.perf_counter())
        self.timings["last_round"] = time.perf_counter() - t_r
        self.timings["refinement"] = self.timings.get("refinement", 0.0) + self.timings["last_round"]
        self.round_bounds.append((self._lower_before, self.timings["last_round"]))
        return rec

    def _refine_targets(self, budget: int, cages: int = 3, per_target: int = 100) -> Tuple[np.ndarray, Optional[float]]:
        """Lifted triangles (m, 3, 3) to refine around, and the best cage's escape level.

        For each of the best ``cages`` finite cages of the scene's potential: its region is
        the set of nodes that join the outside at its escape level L (its component just
        before it opens), its walls the dual edges leaving that region, all of value >= L.
        The lowest walls that block by their own triangle value are the bottleneck (value L)
        and the voids about to open; ``budget / per_target`` of them are returned.
        """
        gradient = self.scene.gradient()
        filt, pairs, _ = self.persistence(gradient)
        idx, energy = extract(pairs, self.centroids, gradient, 0.0)
        # the best cage's bound, for the history: as the result reports it (with the slices)
        self._lower_before = float(energy[0]) if len(energy) else None
        if self.options.slices:
            top = [Cage(pose=self.node_poses[pairs.best[i]], energy=float(energy[k]), birth=float(pairs.birth[i]),
                        death=float(pairs.death[i])) for k, i in enumerate(idx[:5])]
            ranked, _, _ = self._sliced(top, idx[:5], self.scene, 0.0)
            self._lower_before = ranked[0].energy if ranked else None
        fin = np.isfinite(energy)
        if not fin.any():
            return np.zeros((0, 3, 3)), None
        levels: List[float] = []
        for L in pairs.escape_level[pairs.best[idx[fin]]]:
            if L not in levels:
                levels.append(float(L))
            if len(levels) == cages:
                break
        g = self.graph
        nv = filt.node_value
        other = g.edge_other
        ev = np.maximum(filt.edge_value, nv[g.edge_node])
        ev = np.where(other >= 0, np.maximum(ev, nv[np.maximum(other, 0)]), ev)
        m = max(1, budget // per_target)
        chosen = []
        for L in levels:
            region = pairs.escape_level == L
            wall = region[g.edge_node] != np.where(other >= 0, region[np.maximum(other, 0)], False)
            # a wall that blocks by its own value (not a node that is simply above the level)
            wall &= (filt.edge_value >= ev) & np.isfinite(ev)
            w = np.flatnonzero(wall)
            chosen.append(w[np.argsort(ev[w], kind="stable")[: max(1, m // len(levels))]])
        e = np.unique(np.concatenate(chosen))
        node_tets = self.complex.tets[g.node_tet]
        rows = node_tets[g.edge_node[e][:, None], _FACE_ROWS[g.edge_face[e]]][:, :3]
        return self.lifted.points[rows], levels[0]

    def _build(self, hits: CollisionSamples, say: Progress, t0: float) -> None:
        """Lift, triangulate and index ``hits``; node points and their witnesses."""
        scene, copies, limit = self.scene, self.copies, self.options.memory_limit
        self.hits = hits
        self.colliding = len(hits.poses)
        self.lifted: LiftedSamples = lift(hits.poses, hits.depth, scene.rho, self.lam, copies, self.eps, self.nu)
        check_memory(memory_estimate(self.samples, self.lifted.samples, copies, scene, self.periodic,
                                     len(self.refinement), self.slab_count), limit, "triangulation")
        self.timings["sampling"] = time.perf_counter() - t0
        say("sampling", self.timings["sampling"])

        t1 = time.perf_counter()
        self.complex: WeightedComplex = build_complex(self.lifted, self._triangulation_threads())
        self.timings["triangulation"] = self.complex.seconds_triangulation
        self.timings["alpha"] = time.perf_counter() - t1 - self.complex.seconds_triangulation
        say("triangulation", self.timings["triangulation"])
        say("alpha", self.timings["alpha"])

        t1 = time.perf_counter()
        self.graph: DualGraph = dual_graph(self.complex, self.lifted, self.periodic)
        self.timings["dual_graph"] = time.perf_counter() - t1

        # node points (centroids, or witnesses where the centroid collides) and their collision
        # status do not depend on the potential
        t2 = time.perf_counter()
        node_tets = self.complex.tets[self.graph.node_tet]
        # candidate poses: every node of the quotient; in the plain stack only the middle copy's
        # (the others repeat them)
        if self.periodic:
            pick = np.arange(len(node_tets))
        else:
            z = self.lifted.points[node_tets, 2].mean(axis=1)
            pick = np.flatnonzero((z >= 0) & (z < self.lifted.height))
        self.centroids = np.zeros((len(node_tets), 3))
        self.centroids[pick] = self.lifted.points[node_tets[pick]].mean(axis=1)
        self.node_poses = lifted_to_pose(self.centroids, self.lam, scene.rho)
        self.node_free = np.zeros(len(node_tets), dtype=bool)
        self.node_free[pick] = scene.collision_free(self.node_poses[pick], self.threads)
        self._constructed: Set[int] = set()    # nodes whose point _constructed_witnesses built
        self.witnesses = self._find_witnesses(pick[~self.node_free[pick]], node_tets)
        self.timings["centroids"] = time.perf_counter() - t2
        self._node_lookup: Optional[Tuple[np.ndarray, np.ndarray]] = None  # for nodes_at

    def _find_witnesses(self, nodes: np.ndarray, node_tets: np.ndarray) -> int:
        """Collision-free points inside the certified node tetrahedra whose centroid collides
        (a void of thin free space can have all its centroids in collision).  Updates
        the node points; returns how many were found.
        """
        nodes = nodes[self.graph.node_certified[nodes]]
        if len(nodes) == 0:
            return 0
        cand = witness_points(self.lifted.points, self.lifted.radii, node_tets[nodes], self.scene.gradient())
        m, k = cand.shape[:2]
        flat = cand.reshape(-1, 3)
        test = np.flatnonzero(np.isfinite(flat[:, 0]))
        free = np.zeros(m * k, dtype=bool)
        if len(test):
            free[test] = self.scene.collision_free(lifted_to_pose(flat[test], self.lam, self.scene.rho),
                                                   self.threads)
        free = free.reshape(m, k)
        found = free.any(axis=1)
        first = np.argmax(free, axis=1)  # candidates are sorted by potential: the first free is best
        hit = nodes[found]
        self.centroids[hit] = cand[np.flatnonzero(found), first[found]]
        self.node_poses[hit] = lifted_to_pose(self.centroids[hit], self.lam, self.scene.rho)
        self.node_free[hit] = True
        return int(len(hit))

    @property
    def stats(self) -> Dict[str, Any]:
        """Counts of the complex: samples, points, tetrahedra, dual nodes and edges, the periodic
        identification's misses, witnesses, the sampling region and the refinement rounds.
        """
        return {"colliding": self.colliding, "lifted_points": int(len(self.lifted.points)),
                "hidden_points": self.complex.hidden_points,
                "tetrahedra": int(len(self.complex.tets)), "nodes": int(len(self.graph.node_tet)),
                "edges": int(len(self.graph.edge_node)),
                "missing_translates": self.graph.missing_translates,
                "uncertified": self.graph.uncertified, "witnesses": self.witnesses,
                "region": self.region, "region_fraction": round(self.region_fraction, 6),
                "draws_saved": int(round(self.drawn / self.region_fraction - self.drawn)),
                "refinement": list(self.refinement)}

    def persistence(self, gradient: Tuple[float, float], rule: Optional[str] = None
                    ) -> Tuple[Filtration, VoidPairs, Dict[str, float]]:
        """Filtration values and H2 pairs for the potential a x + b y (``rule``: default the
        options' filtration).
        """
        rule = self.options.filtration if rule is None else check_choice(rule, "filtration", FILTRATIONS)
        t0 = time.perf_counter()
        filt = filtration_values(self.graph, self.complex, self.lifted, gradient, rule, self.threads)
        t1 = time.perf_counter()
        pairs = self._void_pairs(filt, gradient)
        t2 = time.perf_counter()
        return filt, pairs, {"filtration": t1 - t0, "persistence": t2 - t1}

    def _void_pairs(self, filt: Filtration, gradient: Tuple[float, float]) -> VoidPairs:
        """The H2 pairs of a filtration, with the node points' potentials as candidates."""
        a, b = gradient
        # a centroid is a candidate only in a tetrahedron certified to belong to the periodic
        # triangulation: elsewhere its node need not be the pose's true cell
        ok = self.node_free & self.graph.node_certified
        cand = np.where(ok, a * self.centroids[:, 0] + b * self.centroids[:, 1], np.inf)
        return void_pairs(self.graph, filt, cand)

    def _constructed_witnesses(self, first: SliceGraph, pairs: VoidPairs, filt: Filtration, threshold: float,
                               most: int = 8, most_angles: int = 12) -> int:
        """Witnesses for the complex's voids that hold no collision-free node point (the
        ``most`` most persistent), constructed from the exact free translations: at the slice
        graph's slab edges and alignment angles within the theta range of the void's lowest
        tetrahedra (or, if none falls there, at their middles), the vertices of the free polygon
        inside the tetrahedra's xy extent, pulled in and tested exactly, become the node points
        of the void's tetrahedra that hold them.  Node points do not depend on the potential, so
        they stay; returns how many nodes got one.
        """
        import shapely

        lacking = np.flatnonzero((pairs.best < 0) & (pairs.persistence > threshold))
        if not len(lacking):
            return 0
        # each node's outermost void (the root it hangs below until its escape level); the
        # largest voids first: pockets of collision space between the balls are small
        root = _outermost(pairs)
        size = np.bincount(root, minlength=len(root))
        lacking = lacking[root[pairs.node[lacking]] == pairs.node[lacking]]
        lacking = lacking[np.argsort(-size[pairs.node[lacking]], kind="stable")][:most]
        value = filt.node_value
        grid = np.unique(np.concatenate([first.edges[:-1], alignment_angles(self.scene)]))
        turn, lam_rho = 2.0 * np.pi, self.lam * self.scene.rho
        node_tets = self.complex.tets[self.graph.node_tet]
        scale = float(np.max(first.box_hi - first.box_lo))
        open_ = ~self.node_free & self.graph.node_certified
        # the (void, angle) searches, then all their polygons' vertices tested at once
        searches: List[Tuple[np.ndarray, float, Any]] = []     # (the void's members, theta, region)
        for i in lacking:
            members = np.flatnonzero((root == pairs.node[i]) & open_)
            members = members[np.argsort(value[members], kind="stable")][:4000]
            if not len(members):
                continue
            corners = self.lifted.points[node_tets[members]]                 # (m, 4, 3), lowest first
            lo, hi = corners[:, :, 2].min(axis=1) / lam_rho, corners[:, :, 2].max(axis=1) / lam_rho
            shifted = grid[None, :] + turn * np.ceil((lo[:, None] - grid[None, :]) / turn)
            inside = shifted <= hi[:, None]                                  # (m, angles)
            hit = np.flatnonzero(inside.any(axis=0))
            if len(hit):
                first_member = np.argmax(inside[:, hit], axis=0)
                angles = grid[hit[np.argsort(first_member, kind="stable")][:most_angles]]
            else:
                angles = np.unique(np.mod(0.5 * (lo + hi), turn)[:most_angles // 3])
            xy_lo, xy_hi = corners[:, :, :2].min(axis=1), corners[:, :, :2].max(axis=1)
            for theta in angles:
                at = inside[:, np.searchsorted(grid, theta)] if len(hit) else np.ones(len(members), bool)
                searches.append((members, float(theta),
                                 shapely.box(*xy_lo[at].min(axis=0), *xy_hi[at].max(axis=0))))
        if not searches:
            return 0
        frees = shapely.intersection(np.array(first.exact_free_many([t for _, t, _ in searches]), dtype=object),
                                     np.array([r for _, _, r in searches], dtype=object))
        # per search its free polygon's vertices, then a point inside each of its parts
        xy, inward, of = boundary_vertices_of(frees, self.scene.gradient(), False, first.box_lo, first.box_hi)
        parts, part_of = shapely.get_parts(frees, return_index=True)
        inner, inner_of = shapely.get_coordinates(shapely.point_on_surface(parts), return_index=True)
        of = np.concatenate([of, part_of[inner_of]])
        order = np.lexsort((np.r_[np.zeros(len(xy)), np.ones(len(inner))], of))
        xy, inward, of = np.concatenate([xy, inner])[order], np.concatenate([inward, np.zeros_like(inner)])[order], \
            of[order]
        theta = np.array([t for _, t, _ in searches])[of]
        q, vertex = free_vertex_poses(xy, inward, theta, scale, first._collision_free)
        if not len(q):
            return 0
        where, certified = self.nodes_at(q)
        ok = certified.copy()
        for k in np.unique(of[vertex]):
            rows = np.flatnonzero(of[vertex] == k)
            ok[rows] &= np.isin(where[rows], searches[k][0])
        q, where = q[ok], where[ok]
        if not len(q):
            return 0
        a, b = self.scene.gradient()
        order = np.lexsort((a * q[:, 0] + b * q[:, 1], where))        # per node its lowest pose
        first_row = order[np.unique(where[order], return_index=True)[1]]
        hit = where[first_row]
        self.node_poses[hit] = q[first_row]
        self.centroids[hit] = np.column_stack([q[first_row, :2], lam_rho * np.mod(q[first_row, 2], turn)])
        self.node_free[hit] = True
        self._constructed.update(hit.tolist())
        return int(len(hit))

    def node_at(self, pose: ArrayLike) -> Tuple[int, bool]:
        """Dual-graph node whose tetrahedron contains the lifted ``pose``, and whether that
        tetrahedron is certified to belong to the triangulation of the infinite periodic stack.

        Returns (-1, False) when the pose lies outside every node tetrahedron.
        """
        nodes, certified = self.nodes_at(check_pose(pose)[None, :])
        return int(nodes[0]), bool(certified[0])

    def nodes_at(self, poses: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
        """:meth:`node_at` of each row of ``poses`` (n, 3): node indices (-1: none) and
        certified flags, located in parallel in the compiled core.
        """
        q = np.asarray(poses, dtype=float)
        if q.ndim != 2 or q.shape[1] != 3 or not np.isfinite(q).all():
            raise ParameterError(f"poses must be an (n, 3) array of finite x, y, theta, got shape {q.shape}")
        z = self.lam * self.scene.rho * np.mod(q[:, 2], 2.0 * np.pi)
        cells = self.complex.core.locate_many(np.column_stack([q[:, 0], q[:, 1], z]), self.threads)
        nodes = np.full(len(q), -1, dtype=np.int64)
        inside = np.flatnonzero(cells >= 0)
        if self._node_lookup is None:
            self._node_lookup = self._build_node_lookup()
        if not self.periodic:
            nodes[inside] = self._node_lookup[0][cells[inside]]
            return nodes, nodes >= 0
        # a cell's node is the one whose tetrahedron has the same translation-class key
        sorted_keys, order = self._node_lookup
        keys = self._key_rows(self._class_keys(self.complex.tets[cells[inside]]))
        if len(sorted_keys):
            at = np.minimum(np.searchsorted(sorted_keys, keys), len(sorted_keys) - 1)
            found = sorted_keys[at] == keys
            nodes[inside[found]] = order[at[found]]
        certified = (nodes >= 0) & self.graph.node_certified[np.maximum(nodes, 0)]
        return nodes, certified

    def _build_node_lookup(self) -> Tuple[np.ndarray, np.ndarray]:
        """Plain stack: (node of each tetrahedron, -1 if none).  Periodic: the nodes' class keys
        sorted, and the node of each sorted key.
        """
        if not self.periodic:
            node_of = np.full(len(self.complex.tets), -1, dtype=np.int64)
            node_of[self.graph.node_tet] = np.arange(len(self.graph.node_tet))
            return node_of, np.empty(0, dtype=np.int64)
        keys = self._key_rows(self._class_keys(self.complex.tets[self.graph.node_tet]))
        order = np.argsort(keys, kind="stable")
        return keys[order], order

    @staticmethod
    def _key_rows(keys: np.ndarray) -> np.ndarray:
        """Rows of an int64 (m, 4) key array as single comparable items, for sorting and search."""
        return np.ascontiguousarray(keys, dtype=np.int64).view(np.dtype((np.void, 32))).ravel()

    def _class_keys(self, tets: np.ndarray) -> np.ndarray:
        """Translation-class keys of tetrahedra (m, 4): the core's canonical key, the one its
        periodic dual graph identifies translates by.
        """
        return _core.class_keys(np.ascontiguousarray(tets, dtype=np.int32), self.lifted.samples, self.copies)

    def escape_lower_bound(self, pose: ArrayLike, scene: Optional[Scene] = None,
                           rule: Optional[str] = None, slices: bool = True) -> float:
        """Certified lower bound on the minimum escape energy of a collision-free ``pose``:
        the level at which its tetrahedron first joins the outside, minus P(pose), or, if
        higher and ``slices`` (and ``options.slices``), the slice
        certificate's with its slabs split where this pose's escape is decided; ``inf`` for a
        complete cage, 0 when nothing can be certified.
        """
        scene = self.scene if scene is None else scene
        if not scene.collision_free(np.array([pose], float))[0]:
            raise ParameterError(f"pose {np.asarray(pose, dtype=float).tolist()} is in collision")
        node, certified = self.node_at(pose)
        q = np.array([pose], float)
        sliced = self.slice_graph(scene, q) if slices else None
        own = 0.0 if sliced is None else float(sliced.lower_bound(q)[0])
        if node < 0 or not certified:
            return own
        gradient = scene.gradient()
        _, pairs, _ = self.persistence(gradient, rule)
        level = float(pairs.escape_level[node])
        p0 = float(scene.potential_at(np.array(pose, float)))
        return max(0.0, level - p0, own)

    def slice_graph(self, scene: Optional[Scene] = None, poses: Optional[np.ndarray] = None
                    ) -> Optional[SliceGraph]:
        """The exact slice certificate for ``scene``'s potential (:mod:`ebcage.slices`; None
        when ``options.slices`` is 0), its slabs split ``options.slice_rounds`` times where
        the escapes of ``poses`` (default: none) are decided.  The slabs' geometry is kept for
        the last few scenes and shared by every potential.
        """
        if self.options.slices == 0 or SliceGraph.too_large(self.scene if scene is None else scene):
            return None
        self._speculated(stop=True)
        graph = self._first_graph(scene)
        if poses is not None and len(poses) and self.options.slice_rounds:
            graph = graph.refined_for(poses, self.options.slice_rounds)
        return graph

    def _speculated(self, stop: bool) -> "Optional[_Ahead]":
        """What the slices' thread built ahead (:func:`_speculate`), waited for; with ``stop``
        (it is not what will be asked) stopped at its next step and dropped.  None once taken.
        """
        spec, self._speculation = self._speculation, None
        if spec is None:
            return None
        if stop:
            self._stop.set()
        try:
            ahead = spec.result()
        except BaseException:
            self._stop.set()
            raise
        self.timings["slices_speculation"] = ahead.seconds
        return None if stop else ahead

    def _first_graph(self, scene: Optional[Scene]) -> SliceGraph:
        """The slices' first graph for ``scene``'s potential: the thread's for the built scene."""
        if scene is self.scene:
            scene = None
        ahead, self._slices_ahead = self._slices_ahead, None
        if ahead is not None and scene is None:
            graph, self.timings["slices_ahead"] = ahead.result()
        else:
            if ahead is not None:     # another potential: the thread's slabs are in the cache
                ahead.result()
            graph = SliceGraph(self.scene if scene is None else scene, self.options.slices, threads=self.threads)
        return graph

    def _asks_for_the_guess(self, first: SliceGraph, focus: np.ndarray) -> bool:
        """Whether the refinement at ``focus`` starts as the thread's does (its first round's
        edges): if not, its graphs will not be taken, and it is stopped rather than waited for.
        """
        ahead = self._ahead
        if ahead is None or ahead.first is not first or ahead.first_edges is None \
                or not len(focus) or not self.options.slice_rounds:
            return False
        slabs = first.refinement_slabs(focus)
        return bool(len(slabs)) and np.array_equal(first.refined_edges(slabs), ahead.first_edges)

    def _refined(self, first: SliceGraph, focus: np.ndarray, ahead: "Optional[_Ahead]") -> SliceGraph:
        """``first.refined_for(focus, slice_rounds)``, taking the graphs the thread built ahead
        where they are exactly the ones asked for (the same slab edges round after round).
        """
        rounds = self.options.slice_rounds
        chain = ahead.chain if ahead is not None and ahead.first is first and ahead.complete else []
        if not chain:
            return first.refined_for(focus, rounds)
        g, used = first, 0
        for _ in range(rounds):
            slabs = g.refinement_slabs(focus)
            if not len(slabs):
                break
            edges = g.refined_edges(slabs)
            if used < len(chain):
                if not np.array_equal(chain[used].edges, edges):
                    return first.refined_for(focus, rounds)     # another focus: built now
                g, used = chain[used], used + 1
                continue
            if chain:        # every graph ahead was used: they are the first rounds of these
                if adopt(chain) is None:
                    return first.refined_for(focus, rounds)
                chain = []
            g = g._with_edges(edges)
        if used < len(chain) or (chain and adopt(chain) is None):
            return first.refined_for(focus, rounds)
        return g

    def _sliced(self, cages: List[Cage], idx: np.ndarray, scene: Scene, threshold: float,
                first: Optional[SliceGraph] = None) -> Tuple[List[Cage], np.ndarray, Dict[str, Any]]:
        """The complex's cages with the slice certificate: each energy raised to the slices'
        bound at its pose, and the best cage of each outermost void of the slices that holds no
        reported cage added (pair index -1).  Sorted by energy, highest first.
        """
        why = SliceGraph.too_large(scene) if self.options.slices else None
        if why:
            return cages, idx, {"slices_skipped": why}
        first = self.slice_graph(scene) if first is None else first
        if first is None:
            return cages, idx, {}
        if scene is not self.scene:
            self._speculated(stop=True)
        elif self._speculation is not None and self._ahead is not None:
            self._ahead.planned.wait()          # the first graph's own cages and resting poses are done
        own_poses, own_energy, _, own_voids = _own_cages(first, threshold)
        known = np.array([c.pose for c in cages], float).reshape(-1, 3)
        bound = first.lower_bound(known) if len(known) else np.zeros(0)
        raised = np.maximum([c.energy for c in cages], bound) if cages else np.zeros(0)
        # resting poses of the deepest voids (most useful where they hold no cage yet), on the first graph
        known_voids = first.voids_of(known) if len(known) else np.zeros(0, np.int64)
        rest_poses, rest_energy, _ = rest_cages(first, _held(first, known, np.concatenate([raised, own_energy]),
                                                             np.concatenate([known_voids, own_voids])), threshold)
        # split the slabs where the best few escapes (of any list) are decided
        every = np.concatenate([known, own_poses, rest_poses])
        best = np.concatenate([raised, own_energy, rest_energy])
        focus = every[np.argsort(-best, kind="stable")[:3]]
        ahead = self._speculated(stop=not self._asks_for_the_guess(first, focus))
        graph = self._refined(first, focus, ahead) if len(focus) else first
        if graph is not first:
            own_poses, own_energy, _, own_voids = _own_cages(graph, threshold)
            bound = graph.lower_bound(known) if len(known) else np.zeros(0)
        out = []
        for c, u in zip(cages, bound):
            if u > c.energy:
                c = replace(c, energy=float(u), certified_by="slices")
            out.append(c)
        if graph is not first:
            known_voids = graph.voids_of(known) if len(known) else np.zeros(0, np.int64)
        # a witness constructed for a void of the complex yields to the slices' own cage of the
        # same void where that one is at least as good (it was built for voids nothing else found)
        own_best = _held(graph, own_poses, own_energy, own_voids)
        keep = [k for k, c in enumerate(out)
                if c.node not in self._constructed or own_best.get(int(known_voids[k]), -1.0) < c.energy]
        if len(keep) < len(out):
            out, known_voids = [out[k] for k in keep], known_voids[keep]
            idx = np.asarray(idx)[keep]
        voids = set(known_voids.tolist())
        pair = graph.pairs
        birth_of = dict(zip(pair.node.tolist(), pair.birth.tolist()))
        added: Dict[int, int] = {}       # void -> its slice cage's row in out
        for q, u, v in zip(own_poses, own_energy, own_voids):  # highest energy first
            if v < 0 or v in voids:
                continue
            voids.add(int(v))
            added[int(v)] = len(out)
            out.append(Cage(pose=np.asarray(q, float), energy=float(u), birth=float(birth_of.get(int(v), np.inf)),
                            death=float(graph.node_value[v]), certified_by="slices", found_by="slices"))
        # a resting pose replaces a void's slice cage it beats, and joins a void's complex cages it
        # beats by more than 1 %
        held = _held(graph, np.array([c.pose for c in out], float).reshape(-1, 3), np.array([c.energy for c in out]),
                     np.concatenate([known_voids, np.fromiter(added, np.int64, len(added))]))
        rested = 0
        for q, u, v in zip(*rest_cages(graph, held, threshold)):
            cage = Cage(pose=np.asarray(q, float), energy=float(u), birth=float(birth_of.get(int(v), np.inf)),
                        death=float(graph.node_value[v]), certified_by="slices", found_by="slices")
            if int(v) in added:
                out[added[int(v)]] = cage
            elif u <= 1.01 * held.get(int(v), -1.0):
                continue      # the complex's cages of this void are nearly as good: no near-duplicate
            else:
                added[int(v)] = len(out)
                out.append(cage)
            rested += 1
        added_count = len(added)
        rows = np.concatenate([np.asarray(idx, dtype=int), np.full(added_count, -1, dtype=int)])
        order = sorted(range(len(out)), key=lambda k: (-out[k].energy, k))
        stats: Dict[str, Any] = {
            "slabs": graph.slabs, "slice_triangles": graph.triangles, "slice_cages_added": added_count,
            "rest_cages": rested,
            "slice_raised": int(sum(c.certified_by == "slices" for c in out[:len(cages)]))}
        if graph.simplified:   # inner approximations beyond the size limits (sound)
            stats["slices_simplified"] = graph.simplified
        return [out[k] for k in order], rows[order], stats

    def cages(self, scene: Optional[Scene] = None, threshold: float = 0.0, rule: Optional[str] = None,
              top: Optional[int] = None) -> Result:
        """Energy-bounded cages for ``scene``'s potential (default: the built scene's)."""
        scene = self.scene if scene is None else scene
        if scene is not self.scene:
            self._speculated(stop=True)      # built ahead for the built scene's potential
        try:
            return self._cages(scene, threshold, rule, top)
        except BaseException:
            self._stop.set()
            raise

    def _cages(self, scene: Scene, threshold: float, rule: Optional[str], top: Optional[int]) -> Result:
        threshold = check_number(threshold, "threshold", nonnegative=True)
        if top is not None:
            top = check_int(top, "top", 1)
        rule = self.options.filtration if rule is None else check_choice(rule, "filtration", FILTRATIONS)
        gradient = scene.gradient()
        filt, pairs, times = self.persistence(gradient, rule)
        t_ahead = time.perf_counter()
        # the slices' first graph (waited for here), and with it witnesses constructed for the
        # complex's voids that hold no free node point
        first = self._first_graph(scene) if self.options.slices and not SliceGraph.too_large(scene) else None
        constructed = self._constructed_witnesses(first, pairs, filt, threshold) if first is not None else 0
        if constructed:
            pairs = self._void_pairs(filt, gradient)
        t0 = time.perf_counter()
        t_ahead = t0 - t_ahead
        idx, energy = extract(pairs, self.centroids, gradient, threshold)
        cages = [Cage(pose=self.node_poses[pairs.best[i]], energy=float(energy[k]),
                      birth=float(pairs.birth[i]), death=float(pairs.death[i]), node=int(pairs.best[i]))
                 for k, i in enumerate(idx)]
        t_slices = time.perf_counter()
        cages, idx, slice_stats = self._sliced(cages, idx, scene, threshold, first)
        t_slices = time.perf_counter() - t_slices
        if first is not None:
            slice_stats["constructed_witnesses"] = constructed
        # one report per physical grasp: poses a symmetry of the part maps onto each other
        keep = symmetric_duplicates_dropped(cages, scene)
        cages, idx = [cages[k] for k in keep], np.asarray(idx)[keep]
        if top is not None:
            cages, idx = cages[:top], idx[:top]
        extraction = time.perf_counter() - t0 - t_slices
        timings = {"sampling": self.timings["sampling"], "triangulation": self.timings["triangulation"],
                   "alpha": self.timings["alpha"], "filtration": times["filtration"],
                   "persistence": self.timings["dual_graph"] + times["persistence"],
                   "extraction": self.timings["centroids"] + extraction}
        if "refinement" in self.timings:  # the earlier passes and rounds, rebuilds included
            timings["refinement"] = self.timings["refinement"]
        if self.options.slices:
            timings["slices"] = t_ahead + t_slices      # what the slices added after the complex (waiting included)
            if "slices_ahead" in self.timings:   # the first graph's own seconds, in its thread
                timings["slices_thread"] = self.timings["slices_ahead"]
            if "slices_speculation" in self.timings:   # then what it built ahead (_speculate)
                timings["slices_speculation"] = self.timings["slices_speculation"]
        timings["total"] = self.timings["build"] + times["filtration"] + times["persistence"] + extraction + \
            t_ahead + t_slices
        stats = dict(self.stats, voids=int(np.count_nonzero(pairs.persistence > 0)),
                     complete_voids=int(np.count_nonzero(pairs.complete)), **slice_stats)
        params = {"samples": self.samples, "seed": self.seed, "copies": self.copies, "lam": self.lam,
                  "eps": self.eps, "nu": self.nu, "filtration": rule, "periodic": self.periodic,
                  "threshold": float(threshold), "region": self.region, "refine": self.refine_rounds,
                  "slices": self.options.slices, "slice_rounds": self.options.slice_rounds}
        history = refinement_history(self.refinement, self.round_bounds, self.samples, self.colliding,
                                     cages[0].energy if cages else None, timings["total"]) \
            if self.refinement and scene is self.scene and rule == self.options.filtration else []
        return Result(scene=scene, cages=cages, parameters=params, stats=stats, timings=timings,
                      pairs=pairs, reported_pairs=np.asarray(idx, dtype=int), history=history)


def _outermost(pairs: VoidPairs) -> np.ndarray:
    """Per node of the merge forest, the root of the component it belongs to just before that
    component joins the outside (its outermost void; a complete void's own root).
    """
    parent, merge, level = pairs.parent, pairs.merge_level, pairs.escape_level
    assert parent is not None and merge is not None  # the core's union-find gives its merge forest
    n = len(level)
    at = np.arange(n)
    while True:
        up = parent[at]
        move = (up >= 0) & (up < n) & (merge[at] < level)
        if not move.any():
            return at
        at = np.where(move, up, at)


def _held(graph: SliceGraph, poses: np.ndarray, energy: np.ndarray, voids: Optional[np.ndarray] = None
          ) -> Dict[int, float]:
    """The best energy reported in each outermost void of the slice graph (its elder node)."""
    held: Dict[int, float] = {}
    of = (graph.voids_of(poses) if len(poses) else np.zeros(0, np.int64)) if voids is None else voids
    for v, u in zip(of.tolist(), np.asarray(energy, float).tolist()):
        if v >= 0 and u > held.get(v, -1.0):
            held[v] = u
    return held


def _timed_slices(scene: Scene, slabs: int, threads: int) -> Tuple[SliceGraph, float]:
    t0 = time.perf_counter()
    graph = SliceGraph(scene, slabs, threads=threads)
    return graph, time.perf_counter() - t0


def _own_cages(graph: SliceGraph, threshold: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``graph.cages(threshold)`` and the void of each cage, kept on the graph (they depend on
    nothing else).
    """
    memo: Dict[float, Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = \
        graph.__dict__.setdefault("_own_memo", {})
    if threshold not in memo:
        poses, energy, idx = graph.cages(threshold)
        memo[threshold] = (poses, energy, idx, graph.voids_of(poses) if len(poses) else np.zeros(0, np.int64))
    return memo[threshold]


@dataclass
class _Ahead:
    """What the slices' thread builds after the first graph: the refined graphs (on an overlay
    of the geometry cache, see :mod:`ebcage.slices._ahead`) at the focus the slices alone would
    choose, and whether that chain is complete; the first round's edges it chose (None: no
    refinement), set with ``planned`` once its own cages and resting poses are done.
    """

    first: Optional[SliceGraph] = None
    chain: List[SliceGraph] = field(default_factory=list)
    complete: bool = False
    seconds: float = 0.0
    first_edges: Optional[np.ndarray] = None
    planned: threading.Event = field(default_factory=threading.Event)


def _speculate(first_future: "Future[Tuple[SliceGraph, float]]", rounds: int, stop: threading.Event,
               ahead: Optional[_Ahead] = None) -> _Ahead:
    """In the slices' thread once its first graph is built, what :meth:`CageComplex._sliced`
    will ask of it with no cage of the complex: its own cages and resting poses, the refined
    graphs at the best three of those, and theirs (threshold 0).  The resting poses are kept per
    angle and the cages per graph, so the synthesis finds them whatever the complex adds; the
    refined graphs are taken only where it asks for exactly them.  Stops between steps once
    ``stop`` is set.
    """
    t0 = time.perf_counter()
    ahead = _Ahead() if ahead is None else ahead
    try:
        ahead.first, _ = first_future.result()
        first = ahead.first
        if stop.is_set():
            return ahead
        own_poses, own_energy, _, own_voids = _own_cages(first, 0.0)
        rest_poses, rest_energy, _ = rest_cages(first, _held(first, own_poses, own_energy, own_voids), 0.0)
        every = np.concatenate([own_poses, rest_poses])
        focus = every[np.argsort(-np.concatenate([own_energy, rest_energy]), kind="stable")[:3]]
        if not len(focus) or not rounds:
            return ahead
        slabs = first.refinement_slabs(focus)
        ahead.first_edges = first.refined_edges(slabs) if len(slabs) else None
        ahead.planned.set()
        g = on_overlay(first)
        for _ in range(rounds):
            if stop.is_set():
                return ahead
            slabs = g.refinement_slabs(focus)
            if not len(slabs):
                break
            g = g.refined(slabs)
            ahead.chain.append(g)
        ahead.complete = True
        if not ahead.chain or stop.is_set():
            return ahead
        for built in ahead.chain:    # whether each could be kept once taken (SliceGraph._remember)
            state = built._witness_state()
            if state == built._built_state:
                built._settled(state)
        # the refined graph's own cages, and its resting poses for the voids they leave
        own_poses, own_energy, _, own_voids = _own_cages(g, 0.0)
        _, first_of = np.unique(own_voids, return_index=True)
        added = np.sort(first_of[own_voids[first_of] >= 0])
        rest_cages(g, _held(g, own_poses[added], own_energy[added], own_voids[added]), 0.0)
        return ahead
    finally:
        ahead.seconds = time.perf_counter() - t0
        ahead.planned.set()


def synthesize(scene: Scene, options: Optional[ComplexOptions] = None, *, threshold: float = 0.0,
               top: Optional[int] = None, progress: Optional[Progress] = None, **overrides: Any) -> Result:
    """Synthesise energy-bounded cages of ``scene`` with EBCS-2D.

    Every reported ``energy`` is a certified lower bound on the minimum escape energy of
    its pose (``inf`` for a complete cage), in the scene's units (m g y for gravity, F x
    distance for pushing).

    Parameters
    ----------
    scene : Scene
    options : ComplexOptions, optional
        How the complex is built (samples, seed, copies, lam, eps, nu, filtration,
        periodic, threads, max_memory); keyword arguments of those names override single
        fields, e.g. ``synthesize(scene, samples=50_000, seed=1)``; the defaults are
        :class:`~ebcage.options.ComplexOptions`'.  ``filtration`` picks the triangle values:
        ``"cone"`` (default) the minimum of P over the triangle minus its vertex balls, raised
        by the larger, still certified double-cone collision regions of the tetrahedron's
        vertices; ``"sharp"`` that minimum alone (faster); ``"vertex"`` the papers' vertex
        minimum.  All are sound.
    threshold : float
        Report only cages with energy above this value (u_t).
    top : int, optional
        Keep only the best ``top`` cages.
    progress : callable, optional
        Called as ``progress(stage, seconds)`` after each stage.

    Returns
    -------
    Result

    Raises
    ------
    ParameterError
        For an option out of range, or a run whose estimated memory exceeds ``max_memory``.

    Examples
    --------
    >>> from ebcage import synthesize
    >>> from ebcage.library import scenes
    >>> res = synthesize(scenes.load("cup"), samples=20_000, seed=1)
    >>> res.best.energy <= 9.81 * 0.06  # the cup's walls are 6 cm high
    True
    """
    cc = CageComplex(scene, options, progress=progress, **overrides)
    res = cc.cages(threshold=threshold, top=top)
    if progress:
        for k in ("filtration", "persistence", "extraction", "slices"):
            if k in res.timings:
                progress(k, res.timings[k])
    return res
