"""Every numeric tolerance of the package, named, each with its reason (as trimesh keeps one ``tol``).

A tolerance here says when two computed numbers are "the same up to rounding", how far a test
leans to the sound side, or how small a floor keeps a division or a graph edge alive. Each is
documented by the string below it: what it guards, in what unit, and why that size. Relative
tolerances (``_RTOL``, ``_FRACTION``) multiply a scale named in their reason; the others are in
the unit they name.

The values are part of the bound's soundness (most lean to the safe side by a margin far above
rounding and far below any feature): change one only with the tests that guard it.
``tests/test_tolerances.py`` checks that no bare tolerance literal below 1e-3 is left elsewhere in
the package and that every constant here has its reason.

Examples
--------
>>> from ebcage.tolerances import ENERGY_RTOL, SOUNDNESS_RTOL
>>> SOUNDNESS_RTOL > ENERGY_RTOL   # a violation must exceed rounding by far more than a tie does
True
"""

from __future__ import annotations

__all__ = [
    "SOUNDNESS_RTOL", "ENERGY_RTOL", "CEIL_SLACK",
    "DEPTH_EPS_FRACTION", "COORDINATE_RTOL", "RHO_INFLATION", "WALL_DEPTH_FRACTION", "LEVEL_TIE_FRACTION",
    "AXIS_SNAP", "UNIT_NORM_ROUNDING", "SLAB_EDGE_SNAP", "TURN_SNAP_FRACTION", "ANGLE_KEY_QUANTUM",
    "CLEARANCE_BISECTIONS", "SLICE_ROUTE_CLEARANCE_DIVISOR", "PLANNER_MARGIN_DIVISOR", "ROADMAP_EDGE_FLOOR",
    "ROUTE_EDGE_FLOOR_FRACTION", "SWEEP_GROWTH_INFLATION", "SLICE_MARGIN_FRACTION", "PARTITION_AREA_RTOL",
    "REST_PULL_FRACTIONS", "DEGENERATE_BISECTOR", "SIMPLIFY_START_FRACTION", "SUM_CULL_FRACTION",
    "SLICE_BOX_PAD_FRACTION", "INSCRIBED_CIRCLE_FRACTION", "SLAB_MERGE_FRACTION", "PREVIEW_SIMPLIFY_FRACTION",
    "COLLINEAR_RTOL", "ZERO_AREA", "CONVEX_AREA_RTOL", "INSCRIBED_AREA_RTOL", "INSCRIBED_SHRINK",
    "OUTER_OFFSET_FLOOR_FRACTION", "FORCE_RTOL", "SYMMETRY_RTOL",
    "CURVE_FLATNESS", "ENDPOINT_GAP", "OUTLINE_CLOSE_RTOL", "ELLIPSE_CLOSED_RAD",
    "FACE_AREA_FRACTION", "SLIVER_AREA_FRACTION", "PINHOLE_AREA_FRACTION", "FLAT_VOLUME_FRACTION",
    "EROSION_START_FRACTION", "CORNER_NUDGE_FRACTION",
    "ON_AXIS_RTOL", "ON_AXIS_LENGTH_FLOOR", "OPENING_BRACKET_SLACK", "AFFINE_OPENING_RTOL", "OPENING_MATCH",
    "JOINT_BISECTION_WIDTH", "TOUCHING_DISTANCE", "SIM_SLOP_FRACTION", "SIM_MARKER_FRACTION",
    "SAME_RESULT_RTOL", "SAME_RESULT_ATOL", "LEVEL_LINE_SLACK", "PAGE_QUANTUM_DIVISOR",
    "TICK_RTOL", "TURNING_RAD", "NICE_STEP_RTOL", "PLOT_RANGE_FLOOR", "TINY_POSITIVE", "NORMAL_LENGTH_FLOOR",
]

# --- bounds and energies --------------------------------------------------------------------

SOUNDNESS_RTOL = 1e-9
"""How far (a fraction of max(1, |energy|), energy units) an upper bound may fall below a lower bound
before it is a soundness violation: two independent float computations of one level differ by rounding,
about 1e-15, far below this; a real violation is far above it.
"""

ENERGY_RTOL = 1e-12
"""Two potential levels (energy units) closer than this fraction of max(1, |level|) are one: a new path
must beat the best by more, a sublevel set includes its top, two rounds reaching the same level stall;
rounding of one level computed twice, a few 1e-16, stays below it.
"""

CEIL_SLACK = 1e-9
"""Subtracted (dimensionless) before the ceiling of a count that is exact up to rounding (2 pi / step, log2
of a fraction), so 64.00000000000001 steps stay 64 rather than 65.
"""

# --- penetration depths, clearance and the lattice ------------------------------------------

DEPTH_EPS_FRACTION = 1e-9
"""Default ``eps`` of the complex: penetration depths below this fraction of the scene's half width
(metres) are contact, not collision; far above the depth kernel's rounding, far below any feature.
"""

COORDINATE_RTOL = 1e-12
"""Rounding of a quantity computed from coordinates, as a fraction of the coordinates' largest magnitude
(metres): added to eps and to value margins so that a scene far from the origin keeps its guarantees.
"""

RHO_INFLATION = 1e-12
"""Relative inflation of rho (the part's reach, metres) in the segment certificate's swept-region bound, so
rounding can only over-cover the swept region (the sound side).
"""

WALL_DEPTH_FRACTION = 1e-9
"""A penetration depth below this fraction of rho (metres) on a straight start ray is rounding, not a wall
the ray passes through.
"""

LEVEL_TIE_FRACTION = 1e-9
"""The lattice search's priority queue ties levels within this fraction of one lattice step's potential
change ((|a| + |b|) h, energy units): ties expand in discovery order, rounding does not reorder them.
"""

AXIS_SNAP = 1e-15
"""Components of a unit direction below this (dimensionless) are set to exactly 0: cos(pi / 2) is 6e-17,
and a part exactly as wide as a slot may slide along an axis only if the direction is exactly the axis.
"""

UNIT_NORM_ROUNDING = 4e-16
"""A direction whose norm is within this of 1 (dimensionless, two ulps of 1.0) is unit to rounding and kept
bit for bit: normalised once, not twice.
"""

SLAB_EDGE_SNAP = 1e-12
"""An angle (radians) within this of a slab edge, or of 2 pi, is on that edge: angles mod 2 pi carry
rounding of a few 1e-16 rad, and a zero-width slab must land exactly on an equal slab's edge.
"""

TURN_SNAP_FRACTION = 1e-12
"""A pose's angle within this fraction of a full turn (2 pi rad) of a slab edge belongs to both slabs: the
same rounding as SLAB_EDGE_SNAP, said relative to the turn where the slices measure it.
"""

ANGLE_KEY_QUANTUM = 1e-9
"""Edge-pair turning angles (radians) are binned to this quantum: directions equal to rounding (1e-16 rad)
are one candidate angle, distinct directions of real edges (far more than 1e-9 rad apart) stay apart.
"""

CLEARANCE_BISECTIONS = 12
"""Halvings of the least clearing distance along each start direction: the distance found is within 1/4096
of the doubling step that bracketed it, which a route certified afterwards does not need closer.
"""

SLICE_ROUTE_CLEARANCE_DIVISOR = 4000.0
"""The free slices' route keeps the part's diameter / this (metres) from the gripper by default: small
enough to pass any gap a 1/4000 of the part wide, large enough for the segment certificate to certify
the route's steps.
"""

PLANNER_MARGIN_DIVISOR = 1000.0
"""The OMPL planner's poses keep the part's diameter / this (metres) of clearance by default: its straight
steps are certified afterwards, and a larger margin than the slices' keeps the planner's validity checks
cheap.
"""

ROADMAP_EDGE_FLOOR = 1e-12
"""Added to every roadmap edge's length (the certificate's length unit, about metres): a sparse graph drops
zero-length edges, which would disconnect coincident states.
"""

ROUTE_EDGE_FLOOR_FRACTION = 1e-12
"""A floor on the free slices' route edges, as a fraction of the slices' box size (metres): keeps zero-
length edges, which the sparse graph would drop.
"""

SWEEP_GROWTH_INFLATION = 1e-9
"""Relative inflation of the chord growth r (1 - cos(dtheta / 2)) of a slab's swept hulls, so rounding can
only grow them (the sound side).
"""

SLICE_MARGIN_FRACTION = 1e-9
"""The exact slices' default margin, as a fraction of their box size (metres): an absolute safety added to
the cores' erosion and taken from every value, so rounding in the union and the triangulation only ever
lowers the bound.
"""

PARTITION_AREA_RTOL = 1e-9
"""A partition (convex pieces, triangles of a slice) must give back its region's area within this fraction
(of the region's or the box's area, m^2); a lost piece shows as far more.
"""

SIMPLIFY_START_FRACTION = 1e-3
"""The first Douglas-Peucker tolerance of a simplification to a vertex budget (an outer approximation of a
scene, the slices' inner cores), as a fraction of the polygon's size (metres): grown step by step until
the count fits, so it starts below any feature a budget of tens of vertices can keep.
"""

SUM_CULL_FRACTION = 1e-3
"""Minkowski sums within this fraction of the slices' margin (metres) of a larger sum of their slab are
left out: far below the margin, leaving them out only shrinks the obstacles (the sound side).
"""

SLICE_BOX_PAD_FRACTION = 1e-3
"""The slices' box reaches this fraction of the gripper's extent (metres) beyond twice rho around it, so
no pose near the gripper lies on the box's edge (which is the outside).
"""

INSCRIBED_CIRCLE_FRACTION = 1e-3
"""Precision of the part's largest inscribed disc (GEOS), as a fraction of its diameter (metres): the
slab plan needs the part's thickness to a thousandth, not to rounding.
"""

SLAB_MERGE_FRACTION = 1e-3
"""Planned slab edges closer than this fraction of the finest slab's width (radians) merge: rounding at
the joins of the fine zones, not slabs of their own.
"""

REST_PULL_FRACTIONS = (1e-8, 1e-6, 1e-4)
"""How far a vertex of a free polygon is pulled into it before the exact test of a resting pose, in
fractions of the slices' box size: the contact itself touches, and the first step at which the pose is
free counts (the smallest that clears rounding, at most a ten-thousandth of the scene).
"""

DEGENERATE_BISECTOR = 1e-9
"""A sum of two unit edge normals shorter than this (dimensionless) at a free polygon's vertex is a
spike (the edges fold back): the vertex is pulled along one normal instead of their bisector.
"""

# --- polygons -------------------------------------------------------------------------------

COLLINEAR_RTOL = 1e-12
"""Collinearity test relative to the edge lengths (metres): removes only vertices that change the polygon
by a rounding error.
"""

ZERO_AREA = 1e-12
"""A polygon scaled to unit size (its extent 1) with an area below this (dimensionless: a fraction of the
extent squared) has none: rounding of a degenerate polygon's area, not a thin real one (far above it).
"""

CONVEX_AREA_RTOL = 1e-12
"""A polygon whose convex hull's area exceeds its own by at most this fraction is already convex: rounding
of the hull, not a notch.
"""

INSCRIBED_AREA_RTOL = 1e-12
"""A convex piece grown inside a polygon is inside it if the part outside has at most this fraction of the
polygon's area (m^2): shapely's rounding; the piece is then shrunk by INSCRIBED_SHRINK and verified.
"""

INSCRIBED_SHRINK = 1e-9
"""An inscribed convex piece is shrunk by this fraction about its centroid before it is verified inside the
polygon: an inscribed piece must be sound, and rounding may put its vertices a hair outside.
"""

OUTER_OFFSET_FLOOR_FRACTION = 1e-12
"""A floor on the offset of an outer approximation, as a fraction of the polygon's size (metres): a
simplification that changed nothing still grows by a hair, so the result covers the original.
"""

FORCE_RTOL = 1e-9
"""A push potential's stated force must equal mu (m_O + m_G) g within this relative tolerance: the file's
decimal rounding, not a contradiction.
"""

SYMMETRY_RTOL = 1e-6
"""Default tolerance of :func:`~ebcage.results.symmetry_order`, a fraction of rho (metres) within which
turned vertices must land on vertices: imported outlines carry decimal rounding far above 1e-12, a real
asymmetry is far above 1e-6.
"""

# --- imported files -------------------------------------------------------------------------

CURVE_FLATNESS = 1e-4
"""Default flattening tolerance of curves in outline files (metres): a tenth of a millimetre, below what a
gripper's manufacture holds (the file option ``tolerance`` changes it).
"""

ENDPOINT_GAP = 1e-6
"""Default largest distance (metres) between DXF end points joined into one outline: CAD rounding of shared
end points, a micrometre (the file option ``gap`` changes it).
"""

OUTLINE_CLOSE_RTOL = 1e-9
"""An SVG path whose end is within this fraction of max(1, |start|) (file units) of its start is closed:
the file's rounding of a repeated point.
"""

ELLIPSE_CLOSED_RAD = 1e-12
"""A DXF ellipse whose end and start parameters differ by a multiple of 2 pi within this (radians) is a
full, closed ellipse.
"""

FACE_AREA_FRACTION = 1e-14
"""Projected mesh triangles with an area below this fraction of the mesh's extent squared (m^2) are edge-
on: dropped before the union, which they cannot change.
"""

SLIVER_AREA_FRACTION = 1e-12
"""Polygons of a projected mesh's union with an area below this fraction of the union's are slivers the
union leaves along shared edges, far below any real feature.
"""

PINHOLE_AREA_FRACTION = 1e-9
"""Holes of a projected mesh's union with an area below this fraction of their polygon's are pinholes
between faces, not holes of the part.
"""

FLAT_VOLUME_FRACTION = 1e-9
"""A watertight mesh whose volume is below this fraction of its extent cubed (m^3) encloses none (it is
flat), so it has no stable pose.
"""

PREVIEW_SIMPLIFY_FRACTION = 0.002
"""Douglas-Peucker tolerance of the light outlines an imported mesh records for its preview, as a fraction
of the outline's size (metres): a fifth of a percent, invisible in a figure; never used for a bound.
"""

EROSION_START_FRACTION = 1e-5
"""The first erosion of a polygon's inner simplification, as a fraction of its size (metres), doubled until
the vertex count fits: starts below any feature so small budgets lose as little as possible.
"""

CORNER_NUDGE_FRACTION = 1e-12
"""A corner made by extending two edges is moved inward by this fraction of the polygon's scale (metres),
so rounding keeps it on the inner side (the approximation must stay inside).
"""

ON_AXIS_RTOL = 1e-9
"""A URDF finger whose footprint's centroid is within this fraction of its length (metres) of the closing
axis x = 0 lies on it.
"""

ON_AXIS_LENGTH_FLOOR = 1e-3
"""The length (metres) ON_AXIS_RTOL is taken of is at least this (a millimetre), so a tiny footprint is not
judged on its own rounding.
"""

OPENING_BRACKET_SLACK = 1e-12
"""The requested opening of a URDF gripper (metres) may lie this far outside the openings sampled at two
joint values and still be bracketed by them: rounding of the finger distance.
"""

AFFINE_OPENING_RTOL = 1e-12
"""The interpolated joint value is taken as it is if its opening matches the requested one within this
fraction: parallel prismatic fingers are affine in the joint and need no bisection.
"""

OPENING_MATCH = 1e-13
"""The bisection for a URDF gripper's opening stops when the opening is within this (metres) of the
requested one: below the distance's rounding at gripper sizes.
"""

JOINT_BISECTION_WIDTH = 1e-15
"""The bisection for a URDF gripper's opening stops when the joint interval (radians or metres) is narrower
than this: a few ulps of a joint value near 1.
"""

TOUCHING_DISTANCE = 1e-9
"""Gripper links closer than this (metres) touch and count as one body (palm and finger, knuckle and link):
shapely's rounding of a shared boundary.
"""

SIM_SLOP_FRACTION = 1e-4
"""The physics trials' collision slop (the overlap pymunk allows), as a fraction of the part's diameter
(metres): below what changes a trial's outcome, above the solver's jitter.
"""

SIM_MARKER_FRACTION = 1e-12
"""The radius of a trial's marker circle, as a fraction of its far walls' size: a point (only its position
is read) that pymunk still accepts as a shape.
"""

# --- results, reports and figures -----------------------------------------------------------

SAME_RESULT_RTOL = 1e-9
"""A report's cages match the result's if poses and energies agree within this relative tolerance: the JSON
round trip of a float, not another run.
"""

SAME_RESULT_ATOL = 1e-12
"""The absolute part of the same comparison (metres, radians, energy units), for values at zero."""

LEVEL_LINE_SLACK = 1e-12
"""A level line's end points may lie this far (metres) outside the report's view box and still be drawn:
rounding of the intersection with the box's sides.
"""

PAGE_QUANTUM_DIVISOR = 20000.0
"""Collision regions sent to a page (report, studio) are rounded to the view box's size / this (metres): a
twentieth of a pixel on a 1000-pixel view, while the integers stay short.
"""

TICK_RTOL = 1e-9
"""An axis tick within this fraction of the axis span outside its limits is shown: matplotlib's rounding of
a tick on the limit.
"""

TURNING_RAD = 1e-9
"""An escape path whose angle varies by less than this (radians) does not turn: the figure draws no angle
panel.
"""

NICE_STEP_RTOL = 1e-12
"""A round scale-bar step may exceed its target by this fraction: 0.05 computed as 5 x 10^-2 is not a hair
above 0.05.
"""

PLOT_RANGE_FLOOR = 1e-12
"""A floor on a plotted range or colour scale (its own units): a figure of all-zero values still has a non-
zero axis.
"""

TINY_POSITIVE = 1e-300
"""A positive floor (near the smallest normal double, in the units of what it floors) for a divisor or
threshold that may be zero: changes no real value, avoids a division by zero or a zero threshold.
"""

NORMAL_LENGTH_FLOOR = 1e-30
"""A floor on a mesh face normal's length in the examples' shading (dimensionless): a degenerate face is
shaded dark rather than divided by zero.
"""
