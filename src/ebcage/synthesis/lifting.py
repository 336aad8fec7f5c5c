"""Stage 2: lift SE(2) samples to R^3 as weighted points ("What the numbers mean", section 2, in the docs).

A pose (x, y, theta) maps to (x, y, lambda rho theta); 2R + 1 copies are stacked at
z offsets 2 pi lambda rho n, n = -R..R.  The ball of radius r around a lifted sample
must lie in the collision space.  Every point of a convex piece moves by at most
|dt| + rho |dtheta| under a pose change, and a motion moving every point by less
than the pair's penetration depth keeps the pair overlapping.  A Euclidean ball of
radius r in the lifted coordinates contains pose changes with |dt| + rho |dtheta| up
to r sqrt(1 + 1/lambda^2), hence the sound radius

    r = nu * max(depth - eps, 0) / sqrt(1 + 1 / lambda^2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from .. import _core
from ..errors import ParameterError

__all__ = ["LiftedSamples", "sound_radius", "lift", "lifted_to_pose", "witness_points"]


def sound_radius(depth: np.ndarray, lam: float, eps: float, nu: float) -> np.ndarray:
    """Radius of a lifted ball that provably lies in the collision space.

    Examples
    --------
    >>> float(sound_radius(np.array([1.0]), lam=1.0, eps=0.0, nu=1.0)[0])  # 1/sqrt(2)
    0.7071067811865475
    """
    return nu * np.maximum(np.asarray(depth, float) - eps, 0.0) / np.sqrt(1.0 + 1.0 / lam ** 2)


@dataclass
class LiftedSamples:
    """Weighted points of the lifted stack, copy-major: index = (n + R) * k + i."""

    points: np.ndarray    # (k (2R + 1), 3)
    radii: np.ndarray     # (k (2R + 1),)
    samples: int          # k
    copies: int           # R
    lam: float
    rho: float

    @property
    def weights(self) -> np.ndarray:
        """The weights of the lifted points, their radii squared (the regular triangulation's weights)."""
        return self.radii ** 2

    @property
    def height(self) -> float:
        """Period along z: one full turn, 2 pi lambda rho."""
        return 2.0 * np.pi * self.lam * self.rho


def check_lift_parameters(lam: float, copies: int, eps: float, nu: float) -> None:
    if not (np.isfinite(lam) and lam > 0):
        raise ParameterError(f"lambda must be positive, got {lam}")
    if isinstance(copies, bool) or not isinstance(copies, (int, np.integer)) or not 0 <= copies <= 10:
        raise ParameterError(f"copies must be an integer in 0..10, got {copies!r}")
    if not (np.isfinite(eps) and eps >= 0):
        raise ParameterError(f"eps must be non-negative, got {eps}")
    if not (0 < nu <= 1):
        raise ParameterError(f"nu must be in (0, 1], got {nu}")


def lift(poses: np.ndarray, depth: np.ndarray, rho: float, lam: float = 1.0, copies: int = 2,
         eps: float = 0.0, nu: float = 0.99) -> LiftedSamples:
    """Lift colliding poses to weighted points with sound radii.

    Samples whose sound radius is zero are dropped.
    """
    check_lift_parameters(lam, copies, eps, nu)
    r = sound_radius(depth, lam, eps, nu)
    keep = r > 0
    q, r = poses[keep], r[keep]
    k = len(q)
    h = 2.0 * np.pi * lam * rho
    base = np.column_stack([q[:, 0], q[:, 1], lam * rho * np.mod(q[:, 2], 2.0 * np.pi)])
    shifts = h * np.arange(-copies, copies + 1, dtype=float)
    pts = np.repeat(base[None, :, :], 2 * copies + 1, axis=0)
    pts[:, :, 2] += shifts[:, None]
    return LiftedSamples(points=np.ascontiguousarray(pts.reshape(-1, 3)),
                         radii=np.ascontiguousarray(np.tile(r, 2 * copies + 1)),
                         samples=k, copies=copies, lam=lam, rho=rho)


def lifted_to_pose(xyz: np.ndarray, lam: float, rho: float) -> np.ndarray:
    """Project lifted points back to poses (x, y, theta in [0, 2 pi))."""
    p = np.asarray(xyz, float).reshape(-1, 3)
    return np.column_stack([p[:, 0], p[:, 1], np.mod(p[:, 2] / (lam * rho), 2.0 * np.pi)])


def witness_points(points: np.ndarray, radii: np.ndarray, tets: np.ndarray,
                   gradient: Tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """Candidate collision-free points inside tetrahedra whose centroid collides, shape (m, K, 3).

    Per tetrahedron: its orthocentre (the point of equal power to the four weighted vertices,
    farthest from the balls in power distance), points pulled away from the larger balls
    (barycentric weights 1/r and 1/r^2), and the centroid pushed towards each face (not the
    centroid itself, which the caller found in collision); every barycentric coordinate is
    kept at least 1e-3, so each candidate lies strictly inside its own tetrahedron.
    Candidates inside one of the four vertex balls (certainly in collision) are NaN; the rest
    must still be tested exactly.  Ordered by increasing potential a x + b y within each row
    (``gradient``), so the first free one is the best.  Computed in the compiled core.

    Examples
    --------
    >>> p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    >>> w = witness_points(p, np.array([0.4, 0.2, 0.2, 0.2]), np.array([[0, 1, 2, 3]]))
    >>> w.shape, bool(np.isfinite(w).any())
    ((1, 7, 3), True)
    """
    pts = np.ascontiguousarray(points, dtype=float)
    r = np.ascontiguousarray(radii, dtype=float)
    t = np.ascontiguousarray(np.asarray(tets).reshape(-1, 4), dtype=np.int32)
    a, b = gradient
    return _core.witness_candidates(pts, r, t, float(a), float(b))
