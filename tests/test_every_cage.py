"""Every caged pose reported (issue 24 item 3): where the free space of a void is a thin sliver
(every candidate point near the slices' triangle corners collides), a witness is constructed
from the exact free translations at the slab's angles instead of guessed.  Before, these scenes
got no cage at all although `analyze` certified their resting poses."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import ebcage
from ebcage.scene import Scene
from ebcage.slices import SliceGraph

sys.path.insert(0, str(Path(__file__).parent))
import _scenes_quality as Q  # noqa: E402

SAMPLES = 5_000   # the slices carry these cages; the complex only needs a triangulation


def needle_trough() -> Scene:
    return Q.needle_trough()[0]


def comb_oblique() -> Scene:
    return Q.comb_push()[0]


def tight_box() -> Scene:
    return Q.tight_box()[0]


def _cages_against_analyze(scene):
    res = ebcage.synthesize(scene, samples=SAMPLES, seed=0)
    assert res.cages, "a caged resting pose must be reported"
    for c in res.cages[:2]:
        assert scene.collision_free(np.asarray(c.pose)[None])[0]
        a = ebcage.analyze(scene, c.pose, samples=SAMPLES, seed=0, upper=False)
        if math.isinf(a.lower):
            assert math.isinf(c.energy)
        else:
            assert c.energy >= 0.9 * a.lower > 0, (c, a.lower)
    return res


def test_needle_in_a_trough_is_caged_at_its_rest():
    scene = needle_trough()
    res = _cages_against_analyze(scene)
    mg = scene.mass * 9.81
    for c in res.cages:
        x, y, th = c.pose
        assert abs(math.sin(th)) < 0.1       # it lies (nearly) flat: a 200 mm needle in a 210 mm trough
        # sound: lifted straight up until its underside clears the walls, it slides out sideways
        if abs(math.sin(th)) < 1e-9:
            assert c.energy <= mg * (0.015 + 0.0015 - y) + 1e-12
    # the best pose lies within a millimetre of the floor, caged at >= 0.9 of u* = m g 0.015
    best = res.cages[0]
    assert best.pose[1] < 0.0015 + 0.001 and best.energy >= 0.9 * mg * (0.015 + 0.0015 - best.pose[1])


def test_comb_in_a_comb_under_an_oblique_push_is_caged():
    scene = comb_oblique()
    res = _cages_against_analyze(scene)
    assert np.isfinite(res.cages[0].energy)


def test_rectangle_in_a_tight_box_is_a_complete_cage():
    res = _cages_against_analyze(tight_box())
    assert math.isinf(res.cages[0].energy)


@pytest.mark.parametrize("build", [needle_trough, comb_oblique, tight_box], ids=["needle", "comb", "box"])
def test_the_slices_construct_the_witness_exactly(build):
    """The slice graph alone: with the exact search its void has a free witness, without it none
    low in the void (what the synthesis dropped before)."""
    scene = build()
    g = SliceGraph(scene, _cache={})
    poses, energy, _ = g.cages()
    assert len(poses) and scene.collision_free(poses).all()
    assert np.all(energy <= g.lower_bound(poses))

    class Guessing(SliceGraph):
        _exact_search = False
    before, _, _ = Guessing(scene, _cache={}).cages()
    assert len(before) == 0 or before[:, 1].min() > poses[:, 1].min()


def test_thin_needle_over_a_slot_is_caged_near_its_escape_energy():
    """A 100 x 1 mm needle lying over a floor slot 1.02 mm wide (issue 24 item 4): it must stand
    up to drop through, u* in [0.475, 0.486] J.  The unsplit slabs' cores are short rhombi
    (0.07 J at the rest pose); the exact witness puts a cage at the rest, and the splitting
    where its escape is decided brings the default synthesis to >= 0.9 of u*."""
    from test_escape_planner import slot_bar_lower_bound
    scene, _ = Q.needle_slot()
    res = ebcage.synthesize(scene, samples=SAMPLES, seed=0)
    assert res.cages
    best = res.cages[0]
    x, y, th = best.pose
    assert abs(math.sin(th)) < 1e-9 and y < 0.0006            # lying on the floor
    lower = slot_bar_lower_bound(scene, best.pose, length=0.1, width=0.001, slot=0.00102)   # <= u* (closed form)
    assert best.energy >= 0.94 * lower                          # so >= 0.9 of u* <= 0.486 J


def tilted_cup(tilt: float = 0.0412, a: float = 0.04, b: float = 0.02, clearance: float = 0.00001,
               wall: float = 0.03, t: float = 0.01) -> Scene:
    """A 40 x 20 mm rectangle in a U cup 0.02 mm wider than it, the cup turned by ``tilt``
    (2.36 degrees: inside a slab of the default 90, and off the quarter-splits of the refinement),
    under gravity.  Lying on the floor the rectangle fits only within about 0.06 degrees of the
    cup's own angle, so no slab end and no sampled point is free there: only the exact free
    translations at the angle where its long edge lies flat on the floor hold that rest."""
    from ebcage.geometry import rectangle
    from ebcage.scene import Potential
    A = a / 2 + clearance
    grip = [rectangle(-A - t, -b / 2 - t, A + t, -b / 2), rectangle(-A - t, -b / 2, -A, -b / 2 + wall),
            rectangle(A, -b / 2, A + t, -b / 2 + wall)]
    c, s = math.cos(tilt), math.sin(tilt)
    grip = [np.asarray(g) @ np.array([[c, -s], [s, c]]).T for g in grip]
    return Scene(polygon=rectangle(-a / 2, -b / 2, a / 2, b / 2), gripper=grip, potential=Potential("gravity"),
                 name="tilted-cup")


def _slid_out_level(scene: Scene, pose: np.ndarray, tilt: float, wall: float) -> float:
    """Potential, above P(pose), of a free escape path from a pose aligned with the cup: slide
    along the walls (parallel to the part's long sides) until the part is above every gripper
    point, then sideways at that height.  An upper bound on u* at ``pose``."""
    up = np.array([-math.sin(tilt), math.cos(tilt)])
    rot = np.array([[math.cos(pose[2]), -math.sin(pose[2])], [math.sin(pose[2]), math.cos(pose[2])]])
    part = np.asarray(scene.local_polygon) @ rot.T
    top = max(float(np.asarray(g)[:, 1].max()) for g in scene.gripper)
    d = wall + (top - (part + pose[:2] + wall * up)[:, 1].min()) / up[1]    # past the walls, then above all
    path = pose[:2] + np.linspace(0.0, d, 200)[:, None] * up
    assert scene.collision_free(np.column_stack([path, np.full(len(path), pose[2])])).all()
    return scene.mass * 9.81 * d * up[1]


def test_only_the_resting_pose_search_finds_the_rectangle_lying_in_a_tilted_cup(monkeypatch):
    """Issue 24 item 3: resting poses (local minima of P on the exact free translations at the
    slabs' ends and at the angles where a part edge lies parallel to a gripper edge) as cage
    candidates.  Without them the best cage is the rectangle standing upright; with them it lies
    on the floor, certified at >= 0.9 of `analyze` there and below a free path's level."""
    from ebcage.synthesis import pipeline
    tilt, wall = 0.0412, 0.03
    scene = tilted_cup(tilt, wall=wall)
    res = ebcage.synthesize(scene, samples=SAMPLES, seed=0)
    best = res.cages[0]
    assert res.stats["rest_cages"] >= 1 and best.found_by == "slices"
    assert abs(best.pose[2] - tilt) < 1e-9                      # its long edge flat on the floor
    assert scene.collision_free(np.asarray(best.pose)[None])[0]
    a = ebcage.analyze(scene, best.pose, samples=SAMPLES, seed=0, upper=False)
    assert best.energy >= 0.9 * a.lower > 0
    assert best.energy <= _slid_out_level(scene, np.asarray(best.pose), tilt, wall)

    monkeypatch.setattr(pipeline, "rest_cages", lambda *args, **kw: (np.zeros((0, 3)), np.zeros(0),
                                                                         np.zeros(0, np.int64)))
    without = ebcage.synthesize(scene, samples=SAMPLES, seed=0)
    assert without.stats["rest_cages"] == 0
    assert all(abs(math.sin(c.pose[2] - tilt)) > 0.5 or c.energy < 0.5 * best.energy for c in without.cages)


def test_resting_poses_are_the_free_polygons_local_minima():
    """The candidates at one angle: the lowest vertices of each pocket of the exact free
    translations, pulled inside and free; under a push, the vertex farthest along it."""
    from ebcage.slices import resting_poses
    scene = tilted_cup()
    g = SliceGraph(scene, _cache={})
    rest = resting_poses(g, np.array([0.0412]))
    assert len(rest) and scene.collision_free(rest).all()
    cup = rest[np.hypot(rest[:, 0], rest[:, 1]) < 0.03]
    low = cup[np.argmin(cup[:, 1])]
    assert abs(low[0]) < 2e-5 and abs(low[1]) < 2e-5            # centred on the floor
    # P = F d . (x, y): the push moves the part towards -d, here down and to the left
    d = np.array([0.3, 1.0]) / np.hypot(0.3, 1.0)
    pushed = resting_poses(SliceGraph(scene.with_potential(ebcage.Potential("push", direction=tuple(d))),
                                      _cache={}), np.array([0.0412]))
    inside = pushed[np.hypot(pushed[:, 0], pushed[:, 1]) < 0.03]
    low = inside[np.argmin(inside[:, :2] @ d)]
    assert -2e-5 < low[0] < 0.0 and abs(low[1]) < 2e-5          # in the floor's left corner


def _complexs_complete_cages(cc, scene):
    """The complex's own complete cages: (node, pose) of each complete void with a free point."""
    from ebcage.persistence import extract
    _, pairs, _ = cc.persistence(scene.gradient())
    idx, energy = extract(pairs, cc.centroids, scene.gradient(), 0.0)
    return [(int(pairs.best[i]), cc.node_poses[pairs.best[i]]) for k, i in enumerate(idx) if math.isinf(energy[k])]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_complexs_void_without_a_free_point_gets_a_constructed_witness(seed, monkeypatch):
    """Issue 24 item 3, the complex's side: the tight box's complete void in the sampled complex
    holds no free centroid or witness point (its free space is 0.02 mm thin); the exact free
    translations at the slab angles within its tetrahedra's theta range give one, inside one
    of its certified tetrahedra, so the complex certifies the complete cage itself (the report
    keeps the slices' cage of the same void, as good)."""
    from ebcage.synthesis import CageComplex
    scene = tight_box()
    cc = CageComplex(scene, samples=10_000, seed=seed)
    res = cc.cages()
    assert res.stats["constructed_witnesses"] >= 1
    assert res.cages and math.isinf(res.cages[0].energy)
    own = _complexs_complete_cages(cc, scene)
    assert own
    for node, pose in own:
        assert scene.collision_free(np.asarray(pose)[None])[0] and np.hypot(pose[0], pose[1]) < 3e-5
        assert cc.node_at(pose) == (node, True)               # inside the void's own certified tetrahedron

    monkeypatch.setattr(CageComplex, "_constructed_witnesses", lambda self, *args, **kw: 0)
    cc = CageComplex(scene, samples=10_000, seed=seed)
    cc.cages()
    assert not _complexs_complete_cages(cc, scene)
