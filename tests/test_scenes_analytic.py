"""Soundness and quality on scenes whose minimum escape energy is known exactly."""
import numpy as np
import pytest

import ebcage
from ebcage.library import scenes
from ebcage.library.scenes import cup_escape_energy

H, W, R_DISK, SIDES = 0.06, 0.07, 0.05, 32


def test_cup_scene_matches_its_analytic_description():
    s = scenes.load("cup")
    r_in = R_DISK * np.cos(np.pi / SIDES)
    # the exact u* from the resting pose is m g H (derivation in cup_escape_energy)
    assert cup_escape_energy(s, H, r_in) == pytest.approx(s.mass * 9.81 * H, rel=1e-12)
    assert s.centroid == pytest.approx([0.0, r_in], abs=1e-12)
    # the part rests on the floor: free at the resting pose, in collision just below it
    assert s.collision_free(np.array([[0.0, r_in, 0.0]]))[0]
    assert not s.collision_free(np.array([[0.0, r_in - 1e-4, 0.0]]))[0]
    # and it can spin: free at every angle a little above the floor... (circumradius < W)
    th = np.linspace(0, 2 * np.pi, 50)
    assert s.collision_free(np.column_stack([np.zeros(50), np.full(50, R_DISK + 1e-6), th])).all()


def check_cup_cages(res):
    s = res.scene
    r_in = R_DISK * np.cos(np.pi / SIDES)
    for c in res.cages:
        x, y, th = c.pose
        assert not c.complete
        assert abs(x) < W and y < H + r_in, "a cage outside the cup has u* = 0"
        assert s.collision_free(np.array([c.pose]))[0]
        assert c.energy <= cup_escape_energy(s, H, y) * (1 + 1e-12)


@pytest.mark.parametrize("rule", ["sharp", "cone", "vertex"])
def test_cup_bound_sound_and_tight_at_200k(rule):
    res = ebcage.synthesize(scenes.load("cup"), samples=200_000, seed=0, filtration=rule)
    check_cup_cages(res)
    u_star = 9.81 * H
    assert res.best is not None
    if rule != "vertex":
        assert res.best.energy >= 0.8 * u_star
    assert res.best.energy == max(c.energy for c in res.cages)


@pytest.mark.parametrize("seed", [1, 2])
def test_cup_sound_for_other_seeds_and_fewer_samples(seed):
    check_cup_cages(ebcage.synthesize(scenes.load("cup"), samples=30_000, seed=seed))


def test_cup_without_periodic_identification_finds_no_cage():
    # the disk spins freely: in the finite stack it leaves through the top (notes section 5)
    res = ebcage.synthesize(scenes.load("cup"), samples=50_000, seed=0, periodic=False, slices=0)
    check_cup_cages(res)
    assert res.best is None or res.best.energy < 0.2 * 9.81 * H
    # the slices, periodic by construction, find it whatever the stack
    res = ebcage.synthesize(scenes.load("cup"), samples=50_000, seed=0, periodic=False)
    check_cup_cages(res)
    assert res.best.energy >= 0.95 * 9.81 * H


@pytest.mark.parametrize("periodic", [True, False])
def test_part_in_closed_frame_is_complete_cage(periodic):
    res = ebcage.synthesize(scenes.load("ring"), samples=100_000, seed=0, periodic=periodic)
    assert res.cages and all(c.complete for c in res.cages)
    s = res.scene
    for c in res.cages:  # inside the frame, collision-free
        assert s.collision_free(np.array([c.pose]))[0]
        assert abs(c.pose[0]) < 0.06 and abs(c.pose[1]) < 0.025


def test_part_that_spins_in_a_ring_is_complete_cage():
    res = ebcage.synthesize(scenes.load("ring-spin"), samples=100_000, seed=0)
    assert res.cages and res.best.complete
    assert np.hypot(*res.best.pose[:2]) < 0.05


@pytest.mark.parametrize("rule", ["sharp", "cone", "vertex"])
def test_part_beside_single_convex_finger_has_no_cage(rule):
    res = ebcage.synthesize(scenes.load("finger"), samples=100_000, seed=0, filtration=rule)
    assert res.cages == []


@pytest.mark.parametrize("name", scenes.names())
def test_builtin_scenes_are_valid_and_round_trip(name):
    s = scenes.load(name)
    again = ebcage.Scene.from_dict(s.to_dict())
    assert np.array_equal(again.polygon, s.polygon)
    assert len(again.gripper) == len(s.gripper)
    assert again.potential == s.potential
