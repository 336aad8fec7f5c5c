"""Collision kernels of a scene: its convex tilings in the core's layout, and the exact tests on them.

The part and the gripper are tiled by convex pieces (:mod:`ebcage.geometry`); the compiled
core's separating-axis kernels run over every pair of a part's piece and a gripper's piece.
:func:`penetration_depth` is a lower bound on the part's translational penetration depth (the
largest exact depth of a pair; 0 exactly when no pair overlaps), run on the tilings plus large
inscribed convex pieces (:func:`depth_tilings`: sharper bounds, still sound). :func:`collision_free`
decides a simplified scene for its original geometry: an overlap of the simplified (inner)
polygons is an overlap of the originals, no overlap of outer approximations
(:func:`outer_tilings`, which contain the originals) proves the originals apart, and only the
poses left are tested on the original tilings.

Examples
--------
>>> import numpy as np
>>> from ebcage.scene.collision import packed, penetration_depth
>>> square = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
>>> floor = np.array([[-2.0, -1.0], [2.0, -1.0], [2.0, 0.0], [-2.0, 0.0]])
>>> penetration_depth(packed([square], [floor]), np.array([[0.0, 0.25, 0.0], [0.0, 0.5, 0.0]]), 0).tolist()
[0.25, 0.0]
"""

from __future__ import annotations

from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from ..errors import SceneError
from ..geometry import convex_pieces_with_holes, depth_pieces, pack_pieces, to_shapely, validate_polygon_with_holes
from ..tolerances import OUTER_OFFSET_FLOOR_FRACTION, SIMPLIFY_START_FRACTION

__all__ = ["Packed", "Rings", "BOUNDARY_TEST_MIN_PIECES", "rings", "packed", "depth_tilings", "outer_approximation",
           "outer_tilings", "penetration_depth", "collision_free"]

#: Convex pieces of the part and of the gripper in the core's layout (vertices and offsets of each).
Packed = Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

#: The part's rings (vertices, ring offsets) and the gripper's (vertices, ring offsets, polygon
#: offsets into the rings), outer rings first: the boundaries the exact test reads.
Rings = Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]

#: Parts tiled by at least this many convex pieces are tested from their boundaries first
#: (:func:`collision_free`); a convex part's one piece is faster by the separating axis alone
#: (a 4-vertex box among three 115-vertex fingertips: 1.1 against 3.4 microseconds a pose; a
#: 50-vertex sawtooth of 46 pieces: 3.9 against 0.6).
BOUNDARY_TEST_MIN_PIECES = 2

#: A polygon with its holes.
Shape = Tuple[np.ndarray, Sequence[np.ndarray]]


def rings(part: "Shape", gripper: Sequence["Shape"]) -> Rings:
    """The part's and the gripper's polygons with holes in the layout of ``_core.rings_overlap``.

    Examples
    --------
    >>> square = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    >>> xy, ring_off, gxy, grip_rings, grip_polygons = rings((square, []), [(2 * square, [square])])
    >>> ring_off.tolist(), grip_rings.tolist(), grip_polygons.tolist()
    ([0, 4], [0, 4, 8], [0, 2])
    """
    def flat(loops: List[np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
        off = np.concatenate([[0], np.cumsum([len(r) for r in loops])]).astype(np.int64)
        return np.ascontiguousarray(np.concatenate(loops), float), off
    part_loops = [np.asarray(part[0], float)] + [np.asarray(h, float) for h in part[1]]
    grip_loops: List[np.ndarray] = []
    polygons = [0]
    for shell, holes in gripper:
        grip_loops += [np.asarray(shell, float)] + [np.asarray(h, float) for h in holes]
        polygons.append(len(grip_loops))
    return flat(part_loops) + flat(grip_loops) + (np.asarray(polygons, np.int64),)


def packed(part_pieces: Sequence[np.ndarray], gripper_pieces: Sequence[np.ndarray]) -> Packed:
    """The part's and the gripper's convex pieces in the core's layout."""
    return pack_pieces(list(part_pieces)) + pack_pieces(list(gripper_pieces))


def depth_tilings(part: np.ndarray, part_tiling: List[np.ndarray], part_holes: Sequence[np.ndarray],
                  gripper: Sequence[np.ndarray], gripper_holes: Sequence[Sequence[np.ndarray]],
                  gripper_tilings: Sequence[List[np.ndarray]]) -> Packed:
    """Tilings plus large inscribed convex pieces (:func:`ebcage.geometry.depth_pieces`): sharper
    penetration-depth bounds.
    """
    obj = depth_pieces(part, part_tiling, part_holes)
    grip = [p for g, h, tiling in zip(gripper, gripper_holes, gripper_tilings) for p in depth_pieces(g, tiling, h)]
    return packed(obj, grip)


def outer_approximation(shell: np.ndarray, holes: Sequence[np.ndarray], budget: int
                        ) -> Optional[Tuple[np.ndarray, Tuple[np.ndarray, ...]]]:
    """A polygon (with holes) that covers ``shell`` minus ``holes``, with about ``budget``
    vertices: shapely's Douglas-Peucker outline grown by a mitred buffer until it covers the
    region (checked with shapely's exact predicate).  None if one cannot be made.
    """
    import shapely

    region = to_shapely(shell, holes)
    size = float(np.ptp(shell, axis=0).max())
    tol = SIMPLIFY_START_FRACTION * size
    for _ in range(12):
        simple = region.simplify(tol, preserve_topology=True)
        if len(simple.exterior.coords) <= budget + 1 or tol > 0.2 * size:
            break
        tol *= 1.6
    d = max(float(shapely.hausdorff_distance(simple.boundary, region.boundary, densify=0.25)),
            OUTER_OFFSET_FLOOR_FRACTION * size)
    for _ in range(30):
        grown = simple.buffer(d, join_style="mitre", mitre_limit=4.0)
        if grown.geom_type == "Polygon" and grown.covers(region):
            break
        d *= 1.5
    else:
        return None
    try:
        got = validate_polygon_with_holes(np.asarray(grown.exterior.coords),
                                          [np.asarray(r.coords) for r in grown.interiors], "outer")
    except SceneError:
        return None
    return got if to_shapely(*got).covers(region) else None  # still, after normalising


def outer_tilings(part: Shape, part_budget: int, gripper: Sequence[Shape], original_gripper: Sequence[Shape]
                  ) -> Optional[Packed]:
    """Tilings of outer approximations of a simplified scene's original part (``part``, in the
    simplified scene's frame, of about ``part_budget`` vertices) and of the originals of its
    simplified gripper polygons (each of about three times its simplified polygon's vertices;
    a polygon left as it was is tiled as it is).  None if one cannot be made.
    """
    approx = outer_approximation(part[0], part[1], part_budget)
    if approx is None:
        return None
    grip: List[np.ndarray] = []
    for (g, gh), (og, ogh) in zip(gripper, original_gripper):
        if g.shape == og.shape and np.array_equal(g, og):
            grip += convex_pieces_with_holes(og, ogh)
            continue
        outer = outer_approximation(og, ogh, 3 * (len(g) + sum(len(h) for h in gh)))
        if outer is None:
            return None
        grip += convex_pieces_with_holes(*outer)
    return packed(convex_pieces_with_holes(*approx), grip)


def penetration_depth(tilings: Packed, poses: np.ndarray, threads: int) -> np.ndarray:
    """The largest exact depth (separating axis theorem) of a pair of pieces at each pose."""
    return _core.penetration_depth(*tilings, poses, threads)


def collision_free(exact: Packed, poses: np.ndarray, threads: int, inner: Optional[Packed] = None,
                   outer: Optional[Callable[[], Optional[Packed]]] = None,
                   boundaries: Optional[Rings] = None) -> np.ndarray:
    """True where no piece of ``exact`` overlaps (touching is free).

    With the same polygons' ``boundaries``, each pose is first decided from them exactly
    (``_core.rings_overlap``: edges crossing, or one polygon inside the other), and only poses
    where the boundaries touch go to the tilings: a many-vertex part's tiling is long slivers
    that each meet most of the gripper (2,000 vertices: about 50 times faster).  With a
    simplified scene's own (``inner``) tilings and its outer approximations (``outer``, made when
    first needed), the poses the inner tilings already refute and those the outer ones prove
    free are not tested on the exact geometry.
    """
    if inner is None:
        return _exact_free(exact, boundaries, poses, threads)
    free = _free_of(inner, poses, threads)
    idx = np.flatnonzero(free)
    outer_tiles = outer() if len(idx) and outer is not None else None
    if len(idx) and outer_tiles is not None:
        idx = idx[~_free_of(outer_tiles, np.ascontiguousarray(poses[idx]), threads)]
    if len(idx):
        free[idx] = _exact_free(exact, boundaries, np.ascontiguousarray(poses[idx]), threads)
    return free


def _exact_free(exact: Packed, boundaries: Optional[Rings], poses: np.ndarray, threads: int) -> np.ndarray:
    """The exact test: from the boundaries where they decide, else on the tilings."""
    if boundaries is None:
        return _free_of(exact, poses, threads)
    verdict = _core.rings_overlap(*boundaries, poses, threads)
    free: np.ndarray = verdict == 0
    touching = np.flatnonzero(verdict < 0)
    if len(touching):
        free[touching] = _free_of(exact, np.ascontiguousarray(poses[touching]), threads)
    return free


def _free_of(tilings: Packed, poses: np.ndarray, threads: int) -> np.ndarray:
    """True where no pair of pieces overlaps; the core stops at the first overlapping pair (its
    broad-phase grid finds the candidates).
    """
    free: np.ndarray = _core.overlapping(*tilings, poses, threads) == 0
    return free
