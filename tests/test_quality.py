"""Issue 12: per-pose energies, witnesses and sampling where collisions are possible."""
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely

import ebcage
from ebcage.errors import ParameterError
from ebcage.library import scenes
from ebcage.library.scenes import cup_escape_energy
from ebcage.synthesis import CageComplex
from ebcage.synthesis.sampling import reach_region, sample_collisions, sample_poses

sys.path.insert(0, str(Path(__file__).parent))
import _scenes_quality as Q  # noqa: E402

H = 0.06


def _cup_ok(scene, cage):
    return cage.energy <= cup_escape_energy(scene, H, cage.pose[1]) * (1 + 1e-12)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_per_pose_energy_is_analyze_bound_and_at_least_birth_bound(seed):
    s = scenes.load("cup")
    cc = CageComplex(s, samples=20_000, seed=seed)
    res = cc.cages()
    assert res.cages
    for c in res.cages:
        assert s.collision_free(np.array([c.pose]))[0]
        p = float(s.potential_at(c.pose))
        # the pose's own bound, what analyze certifies there, never below the void's birth bound
        assert c.energy == pytest.approx(cc.escape_lower_bound(c.pose), rel=1e-12, abs=1e-15)
        assert c.energy >= c.birth - p - 1e-12
        assert _cup_ok(s, c)


def test_nested_cage_reports_its_own_escape_level():
    s, _ = Q.v_nested()
    cc = CageComplex(s, samples=200_000, seed=0)  # the workspace's density: about 40k draws in reach
    res = cc.cages()
    pocket = [c for c in res.cages if c.pose[1] > 0.06 and c.pose[0] < 0]
    assert pocket, "the ledge's pocket is a secondary cage"
    for c in pocket:
        p = float(s.potential_at(c.pose))
        assert c.energy == pytest.approx(cc.escape_lower_bound(c.pose), rel=1e-12)
        # it must leave the V too: its bound is well above the pocket's own opening level
        assert c.energy > 2 * (c.birth - p)
    # and the pocket pose's bound is the V's escape level minus its potential, so it stays
    # below the V's best cage's level
    best = res.cages[0]
    assert best.pose[1] < 0.06
    lv = best.energy + float(s.potential_at(best.pose))
    for c in pocket:
        assert c.energy + float(s.potential_at(c.pose)) <= lv * (1 + 1e-12)


def test_witnesses_lie_in_their_tetrahedra_and_are_free():
    s, _ = Q.comb()
    cc = CageComplex(s, samples=30_000, seed=0)
    tets = cc.complex.tets[cc.graph.node_tet]
    centroid = cc.lifted.points[tets].mean(axis=1)
    wit = np.flatnonzero(np.any(np.abs(cc.centroids - centroid) > 1e-15, axis=1))
    assert len(wit) == cc.stats["witnesses"] > 0
    v = cc.lifted.points[tets[wit]]
    # barycentric coordinates of each witness in its own tetrahedron
    T = np.transpose(v[:, 1:] - v[:, :1], (0, 2, 1))
    mu = np.linalg.solve(T, (cc.centroids[wit] - v[:, 0])[:, :, None])[:, :, 0]
    bary = np.column_stack([1 - mu.sum(axis=1), mu])
    assert (bary > 0).all()
    assert s.collision_free(cc.node_poses[wit]).all()
    assert cc.graph.node_certified[wit].all()
    # and every one is outside all the balls of the samples (they lie in the collision space)
    d = np.linalg.norm(cc.centroids[wit][:, None, :] - v, axis=2)
    assert (d > cc.lifted.radii[tets[wit]]).all()


def test_comb_in_comb_has_cages_with_witnesses():
    s, level = Q.comb()
    res = ebcage.synthesize(s, samples=200_000, seed=0)  # the workspace's density: about 40k draws in reach
    assert res.cages and res.stats["witnesses"] > 0
    best = res.best
    assert s.collision_free(np.array([best.pose]))[0]
    assert 0 < best.energy


def test_reach_region_draws_only_near_the_gripper_and_loses_no_collision():
    s, _ = Q.fingers_palm()
    grip = shapely.union_all([shapely.Polygon(p) for p in s.gripper])
    q = sample_poses(s, 20_000, seed=4)
    d = shapely.distance(grip, shapely.points(q[:, :2]))
    assert (d <= s.rho * (1 + 1e-9)).all()
    assert (q[:, 2] >= 0).all() and (q[:, 2] < 2 * np.pi).all()
    # every colliding pose of the whole workspace lies in the region (up to the buffer's chords)
    wide = sample_collisions(s, 200_000, seed=5, region="workspace")
    region, fraction = reach_region(s)
    inside = shapely.intersects_xy(region, wide.poses[:, 0], wide.poses[:, 1])
    assert inside.mean() > 0.999
    # the region's share of the workspace, by Monte Carlo over the workspace draws
    w = sample_poses(s, 200_000, seed=6, region="workspace")
    mc = shapely.intersects_xy(region, w[:, 0], w[:, 1]).mean()
    assert fraction == pytest.approx(mc, abs=0.01)
    assert 0 < fraction < 0.5
    hits = sample_collisions(s, 1000, seed=1)
    assert hits.drawn == 1000 and hits.draws_saved == round(1000 / fraction - 1000)


def test_reach_sampling_is_deterministic_and_reported():
    s = scenes.load("cup")
    a, b = sample_poses(s, 5000, seed=3), sample_poses(s, 5000, seed=3)
    assert np.array_equal(a, b) and len(a) == 5000
    res = ebcage.synthesize(s, samples=15_000, seed=2, threads=1)
    res2 = ebcage.synthesize(s, samples=15_000, seed=2, threads=2)
    assert [c.energy for c in res.cages] == [c.energy for c in res2.cages]
    assert res.stats["region"] == "reach" and res.stats["draws_saved"] > 15_000 // 2  # most of the workspace
    assert all(_cup_ok(s, c) for c in res.cages)


def test_region_and_refine_options_are_checked():
    with pytest.raises(ParameterError, match="region"):
        ebcage.ComplexOptions(region="reech")
    with pytest.raises(ParameterError, match="refine"):
        ebcage.ComplexOptions(refine=-1)
    with pytest.raises(ParameterError, match="refine_share"):
        ebcage.ComplexOptions(refine_share=1.0)
