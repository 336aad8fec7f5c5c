"""Escape paths: certified upper bounds on the escape energy of a pose.

:func:`escape_path` (in :mod:`ebcage.escape.search`) runs the searches of this room: the route
along the free slices (:mod:`ebcage.escape.slice_route`), bottleneck searches over lattices of
poses (:mod:`ebcage.escape.lattice`) and OMPL's planners through narrow exits
(:mod:`ebcage.escape.planner`); every segment of a path is certified collision-free by the
clearance rule of :mod:`ebcage.escape.clearance`.
"""

from .search import (
    PLANNERS,
    EscapePath,
    Lattice,
    LatticeEscapeSearch,
    LevelQueue,
    SegmentCertifier,
    escape_path,
    lattice_angles,
)

__all__ = ["EscapePath", "escape_path", "PLANNERS", "Lattice", "SegmentCertifier", "LevelQueue", "LatticeEscapeSearch",
           "lattice_angles"]
