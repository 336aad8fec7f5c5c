"""geometry.diameter (rotating calipers on the hull) against the brute-force maximum."""

import numpy as np
import pytest

from ebcage.geometry import diameter


def brute(pts):
    d = pts[:, None, :] - pts[None, :, :]
    return float(np.sqrt((d * d).sum(-1)).max())


@pytest.mark.parametrize("seed", range(40))
def test_matches_brute_force_on_random_sets(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 400))
    kind = seed % 4
    if kind == 0:
        pts = rng.normal(size=(n, 2))
    elif kind == 1:  # all on a circle: every point is a hull vertex
        t = rng.uniform(0, 2 * np.pi, n)
        pts = np.column_stack([np.cos(t), np.sin(t)]) * rng.uniform(0.1, 10)
    elif kind == 2:  # integer grid: collinear, parallel edges and duplicates
        pts = rng.integers(-3, 4, (n, 2)).astype(float)
    else:  # a long thin set, far from the origin
        pts = rng.uniform(-1, 1, (n, 2)) * [1000.0, 0.01] + [1e4, -3e3]
    assert diameter(pts) == pytest.approx(brute(pts), rel=1e-12, abs=1e-12)


def test_regular_polygons_and_rectangles():
    for k in (3, 4, 5, 6, 7, 8, 101, 1000):
        t = 2 * np.pi * np.arange(k) / k
        pts = np.column_stack([np.cos(t), np.sin(t)])
        assert diameter(pts) == pytest.approx(brute(pts), rel=1e-12)
    rect = np.array([[0, 0], [4, 0], [4, 3], [0, 3]], float)
    assert diameter(rect) == pytest.approx(5.0)


def test_degenerate_inputs():
    assert diameter(np.zeros((0, 2))) == 0.0
    assert diameter(np.array([[1.0, 2.0]])) == 0.0
    assert diameter(np.array([[1.0, 2.0], [1.0, 2.0]])) == 0.0
    assert diameter(np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0]])) == pytest.approx(np.sqrt(18))


def test_large_polygon():
    """100k hull vertices: a quadratic method would need 80 GB for the distance matrix."""
    t = np.linspace(0, 2 * np.pi, 100_000, endpoint=False)
    pts = np.column_stack([np.cos(t), 0.5 * np.sin(t)])
    assert diameter(pts) == pytest.approx(2.0, rel=1e-9)
