"""Stage 1: uniform pose samples in the workspace and their penetration depth."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import check_int
from .options import MAX_SAMPLES
from .scene import Scene

__all__ = ["CollisionSamples", "sample_poses", "sample_collisions"]



@dataclass
class CollisionSamples:
    """Sampled poses in collision and their penetration-depth lower bounds."""

    poses: np.ndarray   # (k, 3) x, y, theta in [0, 2 pi)
    depth: np.ndarray   # (k,) > 0
    drawn: int          # number of poses drawn in the workspace


def sample_poses(scene: Scene, samples: int, seed: int = 0) -> np.ndarray:
    """Uniform poses in W = [-l, l]^2 x [0, 2 pi) centred on the gripper.

    ``l = diam(G) + diam(O)``.  Deterministic for a seed, whatever the thread count.

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> sample_poses(scenes.load("cup"), 4, seed=1).shape
    (4, 3)
    """
    n = check_int(samples, "samples", 1, MAX_SAMPLES)
    rng = np.random.default_rng(seed)
    l = scene.half_width
    q = rng.random((n, 3))
    q[:, 0] = scene.gripper_center[0] + l * (2.0 * q[:, 0] - 1.0)
    q[:, 1] = scene.gripper_center[1] + l * (2.0 * q[:, 1] - 1.0)
    q[:, 2] *= 2.0 * np.pi
    return q


def sample_collisions(scene: Scene, samples: int, seed: int = 0, threads: int = 0) -> CollisionSamples:
    """Draw poses and keep those in collision with their penetration depth."""
    q = sample_poses(scene, samples, seed)
    depth = scene.penetration_depth(q, threads)
    hit = depth > 0
    return CollisionSamples(poses=q[hit], depth=depth[hit], drawn=len(q))
