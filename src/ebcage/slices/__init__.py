"""Exact slices of the configuration space: a second certified lower bound, and cages of its own.

The sampled complex certifies what its balls cover; where the free space is thin (a slot a
fraction of a millimetre wider than the part, fingertips far from a palm) it needs many samples
near the walls.  Slices certify the same quantity from the exact polygons, whatever the samples:

1. **Cores.** The circle of angles is cut into slabs [a, b].  The part's *core* over a slab is
   the intersection of its copies rotated to the middles of ``sub`` equal parts of [a, b] (width
   h), eroded by rho h / 2: within h / 2 of one of those angles every point of the part moves at
   most rho h / 2, so the core lies inside the part at every angle of the slab (after Varava,
   Kragic and Pokorny's epsilon-cores for path non-existence).
2. **Free slices.** A translation t puts the part in collision at every angle of the slab when
   the core, placed at t, overlaps the gripper: t in the interior of G + (-core), a union of
   Minkowski sums of convex pieces (CGAL partition, GEOS union).  Its complement F in a box
   around the gripper's reach holds every free translation of every angle of the slab.
3. **Sublevel connectivity.** P is linear, so the sublevel sets of F are connected as the
   lower-star subgraph of any triangulation of F without Steiner points (GEOS constrained
   Delaunay): nodes are F's vertices at their potential, edges the triangulation's edges at the
   higher of their ends.  Consecutive slabs meet at their common angle: a path crossing there
   does so at a point of F_k and F_k+1, and every sublevel component of their intersection
   contains one of its vertices, so each vertex of the intersection joins, at its potential,
   the nodes of the triangles that hold it in both slabs.  The box's corners join the outside.
4. **Union-find.** The same elder-rule sweep as the complex's dual graph gives each node the
   level at which it joins the outside, the voids of the slice graph, and per void its
   lowest-potential collision-free witness (candidate poses inside its triangles, each tested
   exactly).

5. **Resting poses.** At one angle the exact free translations are a polygon; its vertices
   that are local minima of the potential are where the part comes to rest.  Pulled into the
   polygon and tested exactly, they are cage candidates of the voids that hold none
   (:func:`rest_cages`), each worth the graph's certified bound at that pose.

A pose's bound is the escape level of the nodes of the triangles that hold it, minus P(pose).
Sound because F only grows (cores, erosion margins, point location within a tolerance, values
lowered by rounding margins): every collision-free escape path is a path in the slices' union.
Tight as the slabs narrow.  A count of slabs is placed by :func:`slab_plan`: equal for a
compact part; for a part long over its thickness, fine ones (keeping its cores near its whole
length) at the angles where its edges lie parallel to the gripper's, widening away from them.
:meth:`SliceGraph.refined` splits the slabs where a pose's escape is decided.

Examples
--------
>>> from ebcage.library.scenes import cup_scene
>>> s = cup_scene()
>>> g = SliceGraph(s, slabs=32)
>>> pose = np.array([0.0, 0.05, 0.0])     # the disk resting in the cup
>>> bool(0.5 < g.lower_bound(pose[None])[0] <= s.mass * 9.81 * 0.06)
True
"""

from __future__ import annotations

import numpy as np  # noqa: F401 - the example above

from ._free import FreeSliceGraph, SliceRoute, alignment_angles
from ._graph import DEFAULT_SLABS, DEFAULT_SUB, MAX_PART_VERTICES, MAX_PIECE_PAIRS, SliceGraph
from ._plan import fine_width, part_thickness, slab_plan
from ._rest import boundary_vertices, free_vertex_poses, rest_cages, resting_poses

__all__ = ["SliceGraph", "FreeSliceGraph", "SliceRoute", "alignment_angles", "DEFAULT_SLABS", "DEFAULT_SUB",
           "MAX_PART_VERTICES", "MAX_PIECE_PAIRS", "slab_plan", "fine_width", "part_thickness", "rest_cages",
           "resting_poses", "boundary_vertices", "free_vertex_poses"]
