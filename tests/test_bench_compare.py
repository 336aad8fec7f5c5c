"""The benchmark's GUDHI cross-check compares diagrams so that rounding cannot break it and a
real difference still fails it (issue 11)."""

import numpy as np
import pytest
from benchmarks.run import diagram_difference


def _diagram(rng, n=500):
    birth = np.round(rng.uniform(0, 1, n), 3)  # many equal births, as in the real diagrams
    death = birth - rng.uniform(0.001, 0.5, n)
    birth[:5] = np.inf
    return birth, death


def test_rounding_in_the_13th_digit_does_not_break_the_comparison():
    rng = np.random.default_rng(0)
    b, e = _diagram(rng)
    wobble = 1 + rng.choice([-1, 1], len(b)) * 3e-13
    assert diagram_difference(b, e, b * wobble, e) == ""
    p = rng.permutation(len(b))
    assert diagram_difference(b, e, b[p], e[p]) == ""


def test_a_real_difference_is_found():
    rng = np.random.default_rng(1)
    b, e = _diagram(rng)
    moved = e.copy()
    moved[100] -= 0.01
    assert "deaths differ" in diagram_difference(b, e, b, moved)
    b2 = b.copy()
    b2[200] += 0.05
    assert diagram_difference(b, e, b2, e) != ""
    assert "pairs" in diagram_difference(b, e, b[:-1], e[:-1])


@pytest.mark.slow
def test_gudhi_baseline_finds_the_best_energy_ebcage_reports():
    """The independent pipeline (GUDHI persistence, BFS voids, escape levels from a minimum
    spanning tree) and ebcage's non-periodic run agree on the best energy, also where nested
    voids make it exceed the void's birth (v-gravity)."""
    pytest.importorskip("gudhi")
    pytest.importorskip("scipy")
    from benchmarks.run import energies_agree, worker_gudhi

    import ebcage
    from ebcage.library import scenes
    for name in ("v-gravity", "cup"):
        res = ebcage.synthesize(scenes.load(name), samples=25_000, seed=0, periodic=False, filtration="sharp",
                                slices=0)
        ours = None if res.best is None else float(res.best.energy)
        theirs = worker_gudhi(name, 25_000, 0, None)["best_energy"]
        assert energies_agree(ours, theirs), (name, ours, theirs)
