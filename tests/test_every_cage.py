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
