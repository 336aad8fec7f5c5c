"""Grasp success under pose uncertainty (ebcage.optimize.robustness) against independent references."""
import json

import numpy as np
import pytest

from ebcage.analysis import analyze
from ebcage.cli import main
from ebcage.library import compose_scene, scenes
from ebcage.optimize.robustness import approach_free_many, sample_poses, success_probability
from ebcage.pushing import approach_is_free
from ebcage.synthesis import CageComplex


def test_closed_ring_small_noise_always_succeeds():
    ring = scenes.load("ring-spin")           # a triangle free to spin inside a closed ring
    g = success_probability(ring, (0.0, 0.0, 0.0), sigma=(0.003, 0.003, 1.0), threshold=5.0, count=2000,
                            samples=40_000, seed=2)
    assert g.successes == g.trials == 2000
    assert np.all(np.isinf(g.lower))          # a complete cage: no energy lets it out
    lo, hi = g.interval
    assert hi == 1.0 and 0.99 < lo < 1.0


def test_part_beside_one_finger_never_succeeds():
    s = scenes.load("finger")                 # gravity, a part resting beside a single finger
    g = success_probability(s, None, sigma=(0.005, 0.005, 0.04), count=2000, samples=10_000, seed=0)
    assert g.counts["in_collision"] < g.trials   # free poses exist: the 0 is not from collisions
    assert g.successes == 0 and g.probability == 0.0
    assert g.interval[0] == 0.0 and g.interval[1] < 0.005


@pytest.mark.slow
def test_matches_one_analyze_per_pose():
    s = scenes.load("cup")
    cc = CageComplex(s, samples=30_000, seed=3)
    nominal = cc.cages().best.pose
    u_t = 0.25
    g = success_probability(s, nominal, sigma=(0.01, 0.01, 0.2), threshold=u_t, count=60, seed=5, cage_complex=cc)
    ref = []
    sliced = cc.slice_graph()
    for q, lb in zip(g.poses, g.lower):
        a = analyze(s, q, upper=False, cage_complex=cc)     # one lower bound per pose, the slow way
        if a.collision_free:
            # the complex's bound and the slices' (their first pass) at this pose
            own = max(cc.escape_lower_bound(q, slices=False), float(sliced.lower_bound(np.array([q]))[0]))
            assert lb == own
            assert a.lower >= lb    # analyze also splits the slabs where this pose's escape is decided
        else:
            assert np.isnan(lb)
        ref.append(a.collision_free and lb > 0 and lb >= u_t)
    ref = np.array(ref)
    assert 0 < ref.sum() < len(ref)           # the comparison is not trivial
    assert np.array_equal(g.success, ref)


@pytest.mark.slow
def test_push_reachability_matches_approach_is_free():
    s = scenes.load("v-push")
    cc = CageComplex(s, samples=30_000, seed=1)
    nominal = cc.cages().best.pose
    g = success_probability(s, nominal, sigma=(0.02, 0.02, 0.3), threshold=0.0, count=400, seed=1, cage_complex=cc)
    nopush = success_probability(s, nominal, sigma=(0.02, 0.02, 0.3), threshold=0.0, count=400, seed=1,
                                 cage_complex=cc, reach=False)
    ref = np.array([bool(ok) and approach_is_free(s, q, s.potential.direction)
                    for q, ok in zip(g.poses, nopush.success)])
    assert np.array_equal(g.success, ref)
    # the swept-region test itself, on poses all around the gripper, many of them blocked
    rng = np.random.default_rng(0)
    q = np.column_stack([rng.uniform(-0.12, 0.12, 300), rng.uniform(-0.05, 0.15, 300), rng.uniform(0, 6.3, 300)])
    q = q[s.collision_free(q)]
    for v in ((0.0, 1.0), (0.6, 0.8)):
        fast = approach_free_many(s, q, v)
        slow = np.array([approach_is_free(s, p, v) for p in q])
        assert 0 < fast.sum() < len(fast)
        assert np.array_equal(fast, slow)


@pytest.mark.slow
def test_deterministic_per_seed():
    s = compose_scene("hex", "parallel-jaw:opening=0.13", "push:direction=0,1")
    a = success_probability(s, (0.0, 0.0, 0.0), count=1000, samples=20_000, seed=4)
    b = success_probability(s, (0.0, 0.0, 0.0), count=1000, samples=20_000, seed=4)
    c = success_probability(s, (0.0, 0.0, 0.0), count=1000, samples=20_000, seed=5)
    assert 0 < a.successes < a.trials  # the outcomes compared are not all alike
    assert np.array_equal(a.poses, b.poses) and np.array_equal(a.success, b.success)
    assert np.array_equal(a.lower, b.lower, equal_nan=True)
    assert not np.array_equal(a.poses, c.poses)
    assert np.array_equal(sample_poses((0, 0, 0), (1, 1, 1), 5, 9), sample_poses((0, 0, 0), (1, 1, 1), 5, 9))


def test_user_poses_and_bad_input():
    ring = scenes.load("ring-spin")
    poses = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 3.0]])   # the second is outside the ring
    g = success_probability(ring, initial_poses=poses, samples=40_000, seed=1)
    assert g.success.tolist() == [True, False, True]
    with pytest.raises(ValueError, match="sigma"):
        success_probability(ring, sigma=(-1, 0, 0), count=10, samples=40_000)
    with pytest.raises(ValueError, match="initial_poses"):
        success_probability(ring, initial_poses=np.zeros((3, 2)), samples=40_000)


def test_cli(tmp_path, capsys):
    out, fig = tmp_path / "r.json", tmp_path / "r.png"
    rc = main(["robustness", "ring-spin", "--sigma", "0.003,0.003,0.5", "--poses", "500", "--samples", "40000",
               "--out", str(out), "--plot", str(fig), "--quiet"])
    assert rc == 0
    d = json.loads(out.read_text())
    assert d["probability"] == 1.0 and d["counts"]["poses"] == 500
    assert fig.stat().st_size > 10_000
    assert main(["robustness", "ring-spin", "--sigma", "1,2", "--quiet"]) == 2
    assert "--sigma" in capsys.readouterr().err
    poses = tmp_path / "poses.csv"
    poses.write_text("0,0,0\n0.5,0.5,0\n0,0,3\n")   # the second is outside the ring
    out2 = tmp_path / "r2.json"
    assert main(["robustness", "ring-spin", "--poses-file", str(poses), "--samples", "40000", "--out", str(out2),
                 "--quiet"]) == 0
    d = json.loads(out2.read_text())
    assert d["counts"]["poses"] == 3 and d["counts"]["success"] == 2 and d["sigma"] is None


@pytest.mark.slow
def test_pymunk_pushes_from_the_same_poses():
    from ebcage.optimize.robustness import simulate_pushes
    s = scenes.load("v-push")
    cc = CageComplex(s, samples=20_000, seed=1)
    nominal = cc.cages().best.pose + np.array([0.0, 0.004, 0.0])   # off the contact, most poses free
    g = success_probability(s, nominal, threshold=0.005, count=500, seed=2, cage_complex=cc)
    cmp = simulate_pushes(g, trials=16, distance=0.05, seed=0)
    n = cmp["poses"]
    assert n == 16 and cmp["both"] + cmp["predicted_only"] + cmp["simulated_only"] + cmp["neither"] == n
    assert cmp["predicted"] == g.success[:n].mean()
    assert cmp["in_collision"] == int(np.count_nonzero(~g.free[:n]))
    # a certified push cage that the gripper can reach holds the part in the simulation too
    assert cmp["both"] >= 0.8 * int(g.success[:n].sum()) > 0


def test_back_off_moves_only_colliding_poses_forward_until_free():
    from ebcage.optimize.robustness import back_off
    s = scenes.load("v-push")
    q = sample_poses((0.0, 0.04, 0.0), (0.01, 0.01, 0.3), 400, seed=3)
    free = s.collision_free(q)
    assert 0 < free.sum() < len(q)
    moved = back_off(s, q, (0.0, 1.0))
    assert s.collision_free(moved).all()
    assert np.array_equal(moved[free], q[free])
    shift = moved[~free] - q[~free]
    assert np.all(shift[:, 0] == 0) and np.all(shift[:, 2] == 0) and np.all(shift[:, 1] > 0)
    step = 0.05 * s.object_diameter
    # the first free position on the lattice of steps: one step less still collides
    assert not s.collision_free(moved[~free] - [0.0, step, 0.0]).any()
