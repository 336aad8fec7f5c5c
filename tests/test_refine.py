"""Issue 12: adaptive refinement under one total budget stays sound and deterministic."""
import numpy as np
import pytest

import ebcage
from ebcage.library import scenes
from ebcage.library.scenes import cup_escape_energy
from ebcage.synthesis import CageComplex

H = 0.06


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_refined_cup_is_sound_and_spends_exactly_the_budget(seed):
    s = scenes.load("cup")
    cc = CageComplex(s, samples=24_000, seed=seed, refine=2, refine_share=0.5)
    res = cc.cages()
    rounds = res.stats["refinement"]
    assert len(rounds) == 2 and all(r["targets"] > 0 for r in rounds)
    # the first pass draws 12,000 workspace-equivalent samples (in the reach region), the rounds the rest
    assert cc.drawn == round(12_000 * cc.region_fraction) + sum(r["drawn"] for r in rounds)
    assert sum(r["drawn"] for r in rounds) == 12_000
    assert res.cages
    for c in res.cages:
        assert s.collision_free(np.array([c.pose]))[0]
        assert c.energy <= cup_escape_energy(s, H, c.pose[1]) * (1 + 1e-12)
        assert c.energy == pytest.approx(cc.escape_lower_bound(c.pose), rel=1e-12)


def test_refinement_is_deterministic_per_seed_and_thread_count():
    s = scenes.load("cup")
    a = ebcage.synthesize(s, samples=16_000, seed=3, refine=1, threads=1)
    b = ebcage.synthesize(s, samples=16_000, seed=3, refine=1, threads=2)
    assert [(c.energy, tuple(c.pose)) for c in a.cages] == [(c.energy, tuple(c.pose)) for c in b.cages]
    assert a.stats["refinement"] == b.stats["refinement"]


@pytest.mark.parametrize("name", ["finger", "ring-spin"])
def test_refined_runs_keep_the_exact_answers(name):
    res = ebcage.synthesize(scenes.load(name), samples=40_000, seed=0, refine=1)
    if name == "finger":  # u* = 0 beside a single convex finger
        assert res.cages == []
    else:  # a part spinning in a closed ring: a complete cage
        assert res.cages and res.best.complete
