"""The exact slice certificate (ebcage.slices): its pieces checked against shapely, its bounds
against analytic escape energies and certified escape paths, and its use by the synthesis.
"""
import math

import numpy as np
import pytest
import shapely

import ebcage
from _scenes_quality import BUILDERS
from ebcage.geometry import rectangle, regular_polygon
from ebcage.library import scenes
from ebcage.library.scenes import cup_escape_energy
from ebcage.scene import Potential, Scene
from ebcage.slices import SliceGraph

H, R_DISK, SIDES = 0.06, 0.05, 32


def _rotated_part(scene, theta):
    c, s = math.cos(theta), math.sin(theta)
    R = np.array([[c, -s], [s, c]])
    return shapely.Polygon(scene.local_polygon @ R.T, [h @ R.T for h in scene.local_holes])


def _free_poses(scene, n, rng, box=None):
    pts = np.concatenate(scene.gripper)
    lo, hi = box if box is not None else (pts.min(0) - scene.rho, pts.max(0) + scene.rho)
    q = np.column_stack([rng.uniform(lo[0], hi[0], n), rng.uniform(lo[1], hi[1], n), rng.uniform(0, 2 * np.pi, n)])
    return q[scene.collision_free(q)]


@pytest.mark.parametrize("name", ["comb", "t-slot", "slot-bar"])
def test_every_free_pose_lies_in_its_slabs_free_slice(name):
    # F_k must hold every collision-free translation of every angle of slab k (shapely, exact
    # collision tests); a pose outside it would let the graph miss part of the free space
    scene, _ = BUILDERS[name]()
    g = SliceGraph(scene, 24)
    q = _free_poses(scene, 40_000, np.random.default_rng(0))
    assert len(q) > 1000
    k = g.slab_of(q[:, 2])
    free = np.array([g._slabs[i].free for i in k], dtype=object)
    d = shapely.distance(free, shapely.points(q[:, :2]))
    assert np.all(d <= g.margin), f"{np.count_nonzero(d > g.margin)} free poses outside their slab's slice"


def _off_centre():
    # a convex part whose reference point lies 1e-4 inside an edge: its cores do not hold it
    box = rectangle(-0.02, -0.01, 0.02, 0.01)
    return Scene(polygon=box, gripper=(rectangle(-0.1, -0.05, 0.1, -0.04),), reference=np.array([0.0, 0.0099]),
                 potential=Potential("gravity")), None


@pytest.mark.parametrize("name", ["comb", "fingers-palm", "t-slot", "cup", "off-centre"])
def test_cores_lie_inside_the_part_at_every_angle_of_their_slab(name):
    # the disks are convex: half-plane cores (clipped ones for the off-centre box); the others GEOS's
    scene, _ = _off_centre() if name == "off-centre" else BUILDERS[name]()
    g = SliceGraph(scene, 48)
    for i in (0, 5, 11, 30):
        a, b = g.edges[i], g.edges[i + 1]
        core = g.cores(a, b)[0][0]
        assert not core.is_empty and core.area > 0
        for th in np.linspace(a, b, 41):
            assert _rotated_part(scene, th).buffer(1e-12).covers(core), (i, th)


def test_cup_bounds_are_sound_and_tight():
    s = scenes.load("cup")
    g = SliceGraph(s, 90)
    rng = np.random.default_rng(1)
    q = _free_poses(s, 20_000, rng, (np.array([-0.07, 0.0]), np.array([0.07, 0.11])))
    u = g.lower_bound(q)
    exact = np.maximum(0.0, [cup_escape_energy(s, H, y) for y in q[:, 1]])  # above the rim: 0
    assert np.all(u <= exact * (1 + 1e-12) + 1e-12), "a bound above the cup's exact u*"
    rest = np.array([[0.0, R_DISK * math.cos(math.pi / SIDES), 0.3]])
    assert g.lower_bound(rest)[0] >= 0.98 * s.mass * 9.81 * H


@pytest.mark.parametrize("name", ["fingers-palm", "comb", "t-slot", "needle-trough", "comb-push"])
def test_bounds_stay_below_explicit_escape_paths(name):
    # the quality scenes' closed-form levels are potentials of explicit escape paths
    scene, level = BUILDERS[name]()
    g = SliceGraph(scene, 60)
    q = _free_poses(scene, 30_000, np.random.default_rng(2))
    u = g.lower_bound(q)
    p = scene.potential_at(q)
    checked = 0
    for qi, ui, pi in zip(q, u, p):
        L = level(qi)
        if L is None or (name == "t-slot" and not -0.02 < qi[2] < 0.02 and not 2 * np.pi - 0.02 < qi[2]):
            continue
        checked += 1
        assert ui <= max(0.0, L - pi) + 1e-9, (qi, ui, L - pi)  # the path up from qi, then out
    assert checked > 50


def test_refined_bounds_stay_below_the_routes_path_on_the_slot_bar():
    from ebcage.escape import escape_path
    scene, _ = BUILDERS["slot-bar"]()
    pose = np.array([0.0271, 0.0052, 0.0001])
    g = SliceGraph(scene, 90).refined_for(pose[None], 3)
    u = g.lower_bound(pose[None])[0]
    esc = escape_path(scene, pose, time_limit=None, planner="slices")   # certified, deterministic
    assert esc.found
    assert 0.29 <= u <= esc.upper
    # and above the closed-form bound's neighbourhood: the lying bar must stand up to drop
    assert u >= 0.95 * 0.305


def test_a_spinning_part_in_four_discs_is_a_complete_cage():
    # gaps of 0.013 between the discs (the part is 0.02 wide), 0.033 free about the centre (its
    # half diagonal is 0.0316): it spins but cannot leave
    discs = tuple(regular_polygon(48, 0.057, c) for c in [(0.09, 0), (-0.09, 0), (0, 0.09), (0, -0.09)])
    s = Scene(polygon=rectangle(-0.03, -0.01, 0.03, 0.01), gripper=discs, potential=Potential("none"))
    assert s.collision_free(np.column_stack([np.zeros(20), np.zeros(20), np.linspace(0, 6.3, 20)])).all()
    g = SliceGraph(s, 60)
    assert np.isinf(g.lower_bound(np.array([[0.0, 0.0, 0.4]]))[0])
    # opened by moving one disc away: no longer complete
    s2 = Scene(polygon=s.polygon, gripper=discs[:3] + (regular_polygon(48, 0.057, (0, -0.3)),),
               potential=Potential("none"))
    assert SliceGraph(s2, 60).lower_bound(np.array([[0.0, 0.0, 0.4]]))[0] == 0.0


def test_angles_on_slab_edges_and_at_two_pi_agree():
    s = scenes.load("cup")
    g = SliceGraph(s, 16)
    y = R_DISK * math.cos(math.pi / SIDES) + 1e-4
    a = g.lower_bound(np.array([[0, y, 0.0], [0, y, 2 * np.pi], [0, y, 2 * np.pi - 1e-15], [0, y, g.edges[3]]]))
    assert np.all(a > 0.5 * s.mass * 9.81 * H)
    assert a[0] == a[1] == a[2]


def test_synthesis_reports_which_certificate_gave_each_energy():
    s = scenes.load("cup")
    plain = ebcage.synthesize(s, samples=30_000, seed=0, slices=0)
    both = ebcage.synthesize(s, samples=30_000, seed=0)
    assert all(c.certified_by == "complex" for c in plain.cages)
    assert both.best.energy >= plain.best.energy
    assert both.best.certified_by == "slices"
    assert both.best.energy >= 0.98 * s.mass * 9.81 * H
    d = both.to_dict()
    assert d["cages"][0]["certified_by"] == "slices" and d["slices"] == 90
    assert ebcage.Result.from_dict(d).best.certified_by == "slices"


def test_slices_find_the_cage_the_samples_miss():
    # a small disk on two fingertips far from a palm: no cage at 50k samples from the complex
    scene, level = BUILDERS["fingers-palm"]()
    plain = ebcage.synthesize(scene, samples=50_000, seed=0, slices=0)
    both = ebcage.synthesize(scene, samples=50_000, seed=0)
    assert plain.best is None or plain.best.energy < 0.5 * level(plain.best.pose)
    b = both.best
    assert b is not None and scene.collision_free(np.array([b.pose]))[0]
    ref = level(b.pose) - float(scene.potential_at(np.array(b.pose)))
    assert 0.9 * ref <= b.energy <= ref


def test_bad_slab_edges_are_refused():
    s = scenes.load("cup")
    for bad in ([0.0, 1.0], [0.0, 3.0, 2.0, 2 * np.pi], [[0.0, 2 * np.pi]]):
        with pytest.raises(ebcage.ParameterError, match="slabs"):
            SliceGraph(s, bad)
    with pytest.raises(ebcage.ParameterError, match="slices"):
        ebcage.ComplexOptions(slices=-1)


def _random_scene(seed):
    """A random part (convex, or an L) in a random pocket of rectangles and convex blobs."""
    from _shapes import random_convex
    rng = np.random.default_rng(seed)
    if seed % 2:
        part = random_convex(rng, 7, 0.012)
    else:
        a, b = rng.uniform(0.015, 0.03, 2)
        part = np.array([[0, 0], [a, 0], [a, 0.008], [0.008, 0.008], [0.008, b], [0, b]], float)
    w = rng.uniform(0.03, 0.05)
    grip = [rectangle(-w - 0.01, -0.01, w + 0.01, 0.0), rectangle(-w - 0.01, 0.0, -w, 0.04),
            rectangle(w, 0.0, w + 0.01, rng.uniform(0.01, 0.05))]
    grip += [random_convex(rng, 6, 0.006, (rng.uniform(-w, w), rng.uniform(0.01, 0.04))) for _ in range(2)]
    pot = Potential("gravity") if seed % 3 else Potential("push", direction=(rng.normal(), 1.0))
    return Scene(polygon=part, gripper=tuple(grip), potential=pot, name=f"random-{seed}")


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_bounds_below_certified_escape_paths_on_random_scenes(seed):
    # an independent reference: every certified escape path (the lattices' exact segment checks)
    # has an energy at least u*, so at least any sound lower bound.  The two most caged poses of
    # each scene (the ones a wrong bound would show), each scene an item of its own; seeds 0-5
    # are the six kinds of _random_scene (seed % 2: convex or L, seed % 3: push or gravity), and
    # test_escape_slices.py checks 24 of its scenes against independently certified routes
    from ebcage.escape import escape_path
    checked = 0
    s = _random_scene(seed)
    g = SliceGraph(s, 45)
    q = _free_poses(s, 4000, np.random.default_rng(100 + seed))
    u = g.lower_bound(q)
    for i in np.argsort(-u)[:2]:
        if not np.isfinite(u[i]) or u[i] <= 0:
            continue
        u2 = g.refined_for(q[i][None], 2).lower_bound(q[i][None])[0]
        esc = escape_path(s, q[i], time_limit=None, planner="lattice")   # a count budget: no clock
        if esc.found:
            checked += 1
            assert u[i] <= esc.upper + 1e-12 and u2 <= esc.upper + 1e-12, (seed, q[i], u[i], u2, esc.upper)
    assert checked >= 1   # the scenes are built so that caged poses also escape
