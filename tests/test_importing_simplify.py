"""Sound simplification of a noisy 5,000-vertex outline: the simplified polygon lies inside the
original, its certified energies stay below an upper bound on the real u*, its cage poses are
free for the original geometry, its collision test is the original's, and it is faster."""


import numpy as np
import pytest
import shapely

import ebcage
from ebcage.importing import compose_scene, simplify_inner

GRIPPER = "parallel-jaw:opening=0.09,finger_length=0.08"  # finger tips at y = 0.04, faces at x = +-0.045
TIP, HALF_OPENING, MASS, G = 0.04, 0.045, 0.2, 9.81


def _noisy_outline(n=5000, seed=3):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 0.03 * (1 + 0.15 * np.cos(3 * t)) + rng.normal(0, 0.0003, n)
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    path = tmp_path_factory.mktemp("noisy") / "noisy.wkt"
    path.write_text(shapely.Polygon(_noisy_outline()).wkt)
    simple = compose_scene(f"{path}:mass={MASS},max_vertices=80", GRIPPER, "gravity")
    full = compose_scene(f"{path}:mass={MASS},max_vertices=0", GRIPPER, "gravity")
    return simple, full


def test_simplified_polygon_is_inside_and_recorded(scenes):
    simple, full = scenes
    assert len(full.polygon) == 5000 and len(simple.polygon) <= 80
    assert shapely.Polygon(full.polygon).covers(shapely.Polygon(simple.polygon))
    d = simple.to_dict()
    assert len(d["original"]["object"]["polygon"]) == 5000
    rec = d["source"]["simplification"]
    assert rec["object"]["vertices"] == [5000, len(simple.polygon)] and 0 < rec["tolerance"] < 0.005
    # the reference frame is the original part's: centroid and mass
    np.testing.assert_allclose(simple.centroid, full.centroid, atol=1e-15)
    assert simple.mass == full.mass == MASS and simple.rho >= full.rho
    again = ebcage.Scene.from_dict(d)
    assert again.original is not None and len(again.original.polygon) == 5000


def test_inner_simplification_of_holes_grows_them():
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    hole = np.column_stack([0.5 * np.cos(t), 0.5 * np.sin(t)])
    shell, holes, h = simplify_inner(np.array([[-2, -2], [2, -2], [2, 2], [-2, 2]], float), [hole], 20)
    assert len(shell) + len(holes[0]) <= 20
    assert shapely.Polygon(holes[0]).covers(shapely.Polygon(hole))  # the hole grew: the part shrank
    assert shapely.Polygon(shell, holes).area < shapely.Polygon(shell, [hole]).area and h > 0


def test_collision_test_is_the_originals(scenes, rng):
    simple, full = scenes
    q = np.column_stack([rng.uniform(-0.08, 0.08, 300), rng.uniform(-0.08, 0.08, 300),
                         rng.uniform(0, 2 * np.pi, 300)])
    np.testing.assert_array_equal(simple.collision_free(q), full.collision_free(q))
    assert simple._packed_outer is not None  # the outer-approximation filter is in use


def _u_star_upper(full, pose):
    """An upper bound on the real u* of a pose in the pocket, from an explicit escape path: slide
    the part to x = 0 and lift it (it fits between the fingers in every orientation), turn it to
    the grid angle whose lowest point is nearest below the centroid, raise that point to the
    finger tips, move sideways and away.  Its highest potential is m g (tip + drop)."""
    v = full.local_polygon
    th = np.linspace(0, 2 * np.pi, 20_000, endpoint=False)
    drop = (-(np.sin(th)[:, None] * v[:, 0] + np.cos(th)[:, None] * v[:, 1])).max(axis=1)
    return MASS * G * (TIP + drop.min() - pose[1])


@pytest.mark.slow
def test_bounds_stay_below_the_real_u_star_on_far_fewer_vertices(scenes, rng):
    simple, full = scenes
    assert 2 * full.rho < 2 * HALF_OPENING  # the escape path of _u_star_upper exists
    samples = 20_000
    res = ebcage.synthesize(simple, samples=samples, seed=0)
    assert res.cages
    original = shapely.Polygon(full.polygon)
    grip = shapely.union_all([shapely.Polygon(g) for g in full.gripper])
    for c in res.cages:
        x, y, th = c.pose
        if abs(x) < HALF_OPENING and y < TIP:
            assert c.energy <= _u_star_upper(full, c.pose) + 1e-12
        # free for the ORIGINAL part and gripper, tested exactly
        placed = shapely.affinity.translate(shapely.affinity.rotate(original, th, origin=(0, 0), use_radians=True),
                                            x, y)
        assert placed.intersection(grip).area <= 1e-15
    # cheaper than the unsimplified run (counted, not timed: a loaded machine cannot fail it): the
    # collision tests run on far fewer vertices
    ref = ebcage.synthesize(full, samples=samples, seed=0)
    assert len(simple.polygon) * 5 < len(full.polygon)
    for c in ref.cages:  # the unsimplified bounds obey the same u* bound
        if abs(c.pose[0]) < HALF_OPENING and c.pose[1] < TIP:
            assert c.energy <= _u_star_upper(full, c.pose) + 1e-12


def test_a_budget_too_small_to_hold_a_polygon_is_one_warning_line(tmp_path, capsys):
    """Sound but useless: a budget its holes eat up leaves the shell a sliver (the xacro Franka
    hand's palm at max_vertices=16 kept 8 % of its area); the import says so in one line, with
    the measured fraction, and a budget that keeps most of it says nothing."""
    t = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    r = 0.05 * (1 + 0.45 * np.cos(12 * t))                            # a 12-pointed star
    star = shapely.Polygon(np.column_stack([r * np.cos(t), r * np.sin(t)]))
    holes = [shapely.Point(0.012 * np.cos(a), 0.012 * np.sin(a)).buffer(0.003, 2) for a in (0, 2.1, 4.2)]
    path = tmp_path / "star.wkt"
    path.write_text(star.difference(shapely.union_all(holes)).wkt)
    tight = compose_scene("hex", f"{path}:max_vertices=12", "gravity")
    err = capsys.readouterr().err.strip().splitlines()
    kept = tight.source["simplification"]["gripper"]["0"]["area_kept"]
    exact = shapely.Polygon(tight.original.gripper[0], tight.original.gripper_holes[0]).area
    approx = shapely.Polygon(tight.gripper[0], tight.gripper_holes[0]).area
    assert kept == pytest.approx(approx / exact) and kept < 0.5
    assert len(err) == 1 and err[0].startswith("ebcage: warning: max_vertices=12 keeps ")
    assert f"{100 * kept:.0f} % of gripper polygon 0's area" in err[0]
    roomy = compose_scene("hex", f"{path}:max_vertices=100", "gravity")
    assert roomy.source["simplification"]["gripper"]["0"]["area_kept"] >= 0.5
    assert capsys.readouterr().err == ""
