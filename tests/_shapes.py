"""Shapes shared by several test modules."""

import numpy as np


def random_convex(rng, n=8, scale=1.0, center=(0.0, 0.0)):
    """Counter-clockwise convex polygon: the hull of random points."""
    import shapely
    from shapely.geometry.polygon import orient
    pts = rng.normal(size=(n, 2)) * scale + np.asarray(center)
    hull = orient(shapely.MultiPoint(pts).convex_hull, 1.0)
    return np.ascontiguousarray(np.asarray(hull.exterior.coords)[:-1])
