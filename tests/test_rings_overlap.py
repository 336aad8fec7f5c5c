"""The exact boundary test of collisions (``_core.rings_overlap``) against GEOS's relate and the
convex tilings' separating-axis test, on random polygons with holes and on the library's scenes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import _scenes_quality as Q
from ebcage import _core
from ebcage.library.scenes import load
from ebcage.scene import collision


def star(rng: np.random.Generator, n: int, r0: float, r1: float, centre=(0.0, 0.0)) -> np.ndarray:
    """A simple star-shaped polygon of n vertices (counter-clockwise)."""
    a = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
    r = rng.uniform(r0, r1, n)
    return np.column_stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)])


def placed(xy: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Vertices placed as the core places them (the same floating-point operations)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.column_stack([c * xy[:, 0] - s * xy[:, 1] + pose[0], s * xy[:, 0] + c * xy[:, 1] + pose[1]])


def random_case(seed: int):
    rng = np.random.default_rng(seed)
    part = star(rng, int(rng.integers(3, 60)), 0.3, 1.0)
    holes = [star(rng, int(rng.integers(3, 12)), 0.05, 0.2)] if rng.random() < 0.5 else []
    gripper = []
    for _ in range(int(rng.integers(1, 4))):
        centre = rng.uniform(-1.5, 1.5, 2)
        shell = star(rng, int(rng.integers(3, 40)), 0.4, 1.2, centre)
        gh = [star(rng, 6, 0.05, 0.3, centre)] if rng.random() < 0.4 else []
        if gh and not shapely.Polygon(shell, gh).is_valid:   # a hole crossing its shell: none
            gh = []
        gripper.append((shell, gh))
    return part, holes, gripper


@pytest.mark.parametrize("seed", range(12))
def test_decided_poses_agree_with_geos_interiors(seed: int) -> None:
    part, holes, gripper = random_case(seed)
    region = shapely.Polygon(part, holes)
    grips = [shapely.Polygon(s, h) for s, h in gripper]
    assert region.is_valid and all(g.is_valid for g in grips)
    rng = np.random.default_rng(100 + seed)
    poses = np.column_stack([rng.uniform(-3, 3, 400), rng.uniform(-3, 3, 400), rng.uniform(0, 2 * math.pi, 400)])
    verdict = _core.rings_overlap(*collision.rings((part, holes), gripper), poses, 1)
    assert set(np.unique(verdict)) <= {-1, 0, 1}
    decided = 0
    for q, v in zip(poses, verdict):
        moved = shapely.Polygon(placed(part, q), [placed(h, q) for h in holes])
        meets = any(shapely.relate_pattern(moved, g, "T********") for g in grips)   # interiors meet
        if v >= 0:
            decided += 1
            assert bool(v) == meets, (seed, q.tolist(), int(v))
    assert decided == len(poses)        # random poses never touch exactly
    assert 0 < int((verdict == 1).sum()) < len(poses)   # both answers occur


def test_touching_is_undecided_and_the_tilings_call_it_free() -> None:
    square = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    floor = np.array([[-2.0, -1.0], [2.0, -1.0], [2.0, 0.0], [-2.0, 0.0]])
    poses = np.array([[0.0, 0.25, 0.0], [0.0, 0.5, 0.0], [0.0, 0.6, 0.0], [0.0, -0.5, 0.0], [0.0, -3.0, 0.0],
                      [0.0, 0.7, math.pi / 4], [0.0, 0.71, math.pi / 4]])
    b = collision.rings((square, []), [(floor, [])])
    assert _core.rings_overlap(*b, poses, 0).tolist() == [1, -1, 0, -1, 0, 1, 0]   # corner down: 0.707
    free = collision.collision_free(collision.packed([square], [floor]), poses, 0, boundaries=b)
    assert free.tolist() == [False, True, True, False, True, False, True]   # resting on the floor: free


def test_a_part_inside_a_hole_of_the_gripper_and_a_gripper_inside_a_hole_of_the_part() -> None:
    ring = np.array([[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]])
    hole = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    small = 0.2 * hole
    b = collision.rings((small, []), [(ring, [hole])])
    # in the hole; in the material of the ring; far outside
    poses = np.array([[0, 0, 0.3], [1.5, 1.5, 0.3], [5, 5, 0.0]], float)
    assert _core.rings_overlap(*b, poses, 0).tolist() == [0, 1, 0]
    b = collision.rings((ring, [hole]), [(small, [])])
    assert _core.rings_overlap(*b, np.array([[0, 0, 0.3], [1.5, 0, 0.0], [9, 0, 0.0]], float), 0).tolist() == [0, 1, 0]
    # a whole gripper polygon inside the part's material, no edges meeting
    b = collision.rings((ring, []), [(small, [])])
    assert _core.rings_overlap(*b, np.array([[0.5, 0.5, 0.1]]), 0).tolist() == [1]


@pytest.mark.parametrize("name", ["sawtooth", "screw", "comb", "t-slot", "cup"])
def test_scene_collision_free_is_the_tilings_answer(name: str) -> None:
    """The scene's exact test (boundaries first for a non-convex part) gives the tilings' answer."""
    s = load("cup") if name == "cup" else Q.BUILDERS[name]()[0]
    assert (s._rings is None) == (len(s.object_pieces) < collision.BOUNDARY_TEST_MIN_PIECES) == (name == "cup")
    rng = np.random.default_rng(7)
    lo, hi = np.min(np.concatenate(s.gripper), 0) - 0.02, np.max(np.concatenate(s.gripper), 0) + 0.02
    q = np.column_stack([rng.uniform(lo[0], hi[0], 3000), rng.uniform(lo[1], hi[1], 3000),
                         rng.uniform(0, 2 * math.pi, 3000)])
    tilings = _core.overlapping(*s._packed, q, 0) == 0
    assert np.array_equal(s.collision_free(q), tilings)
    assert 0 < tilings.sum() < len(q)


def test_bad_offsets_are_refused() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="ring offsets"):
        _core.rings_overlap(square, np.array([0, 5]), square, np.array([0, 4]), np.array([0, 1]), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="polygon offsets"):
        _core.rings_overlap(square, np.array([0, 4]), square, np.array([0, 4]), np.array([0, 2]), np.zeros((1, 3)))
