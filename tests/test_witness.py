"""The compiled witness candidates (issue 12) against a NumPy statement of their definition."""

import numpy as np
import pytest

from ebcage.synthesis.lifting import witness_points


def reference(points, radii, tets, gradient):
    """Orthocentre, 1/r and 1/r^2 barycentres, centroid pushed towards each face; weights kept
    >= 1e-3; NaN inside a vertex ball; increasing potential."""
    v, r = points[tets], radii[tets]
    out = np.full((len(tets), 7, 3), np.nan)
    for i in range(len(tets)):
        d = v[i, 1:] - v[i, 0]
        rhs = 0.5 * ((d ** 2).sum(axis=1) - r[i, 1:] ** 2 + r[i, 0] ** 2)
        mu = np.linalg.solve(d.T, np.linalg.solve(d, rhs))
        bary = [np.r_[1 - mu.sum(), mu], 1 / r[i], 1 / r[i] ** 2]
        bary += [np.where(np.arange(4) == j, 0.1, 0.3) for j in range(4)]
        rows = []
        for b in bary:
            b = np.where(np.isfinite(b), b, 0.25)
            for _ in range(2):
                b = np.maximum(b, 1e-3)
                b = b / b.sum()
            c = b @ v[i]
            inside = (np.linalg.norm(c - v[i], axis=1) <= r[i]).any()
            rows.append((np.inf if inside else gradient[0] * c[0] + gradient[1] * c[1], c, inside))
        for k, (_, c, inside) in enumerate(sorted(rows, key=lambda t: t[0])):
            if not inside:
                out[i, k] = c
    return out


@pytest.mark.parametrize("seed", range(4))
def test_candidates_match_their_definition(seed):
    rng = np.random.default_rng(seed)
    points = rng.uniform(-1, 1, (40, 3))
    radii = rng.uniform(0.05, 0.9, 40)
    tets = np.array([rng.choice(40, 4, replace=False) for _ in range(60)])
    gradient = tuple(rng.normal(size=2))
    got = witness_points(points, radii, tets, gradient)
    want = reference(points, radii, tets, gradient)
    assert got.shape == (60, 7, 3)
    assert np.array_equal(np.isnan(got), np.isnan(want))
    assert np.allclose(got[np.isfinite(got)], want[np.isfinite(want)], rtol=0, atol=1e-12)
    # every candidate strictly inside its tetrahedron, outside the four balls
    v = points[tets]
    for i, k in zip(*np.nonzero(np.isfinite(got[:, :, 0]))):
        bary = np.linalg.solve(np.vstack([v[i].T, np.ones(4)]), np.r_[got[i, k], 1.0])
        assert bary.min() > 5e-4
        assert (np.linalg.norm(got[i, k] - v[i], axis=1) > radii[tets[i]]).all()


def test_bad_indices_are_refused():
    with pytest.raises(ValueError, match="out of range"):
        witness_points(np.zeros((4, 3)), np.ones(4), np.array([[0, 1, 2, 7]]))
