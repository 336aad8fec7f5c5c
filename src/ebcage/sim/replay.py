"""Replaying one trial of a batch, recorded frame by frame."""

from __future__ import annotations

from typing import Any, Optional, Sequence

from .._checks import check_choice, check_int, check_number, check_pose
from ..scene import Scene
from .model import MODES, physics_settings, push_direction, scene_model
from .perturb import kinetic_energies, perturb_one
from .push import push_one, unit_direction
from .trajectory import Trajectory

__all__ = ["replay_trial"]


def replay_trial(scene: Scene, pose: Optional[Sequence[float]], trial: int, seed: int = 0, *,
                 mode: str = "perturb", energy: Optional[float] = None, ratio: float = 1.0,
                 direction: Optional[Sequence[float]] = None, distance: float = 0.15,
                 noise_xy: float = 0.005, noise_theta: float = 0.04, record_every: int = 1,
                 **options: Any) -> Trajectory:
    """Re-run one trial of :func:`~ebcage.sim.perturb_trials` or :func:`~ebcage.sim.push_trials`
    and record it.

    The trial is identified by ``(seed, trial)`` and the arguments of the original call; the
    replay is bitwise identical to the trial inside the batch (same outcome) and to any other
    replay.

    Parameters
    ----------
    scene, pose, seed
        As in the batch call (``pose`` may be None for ``mode="push-baseline"``).
    trial : int
        Trial index.
    mode : {"perturb", "push", "push-baseline"}
        The experiment.
    energy, ratio
        Perturbation: the kick is ``ratio x energy`` (``ratio`` alone, absolute, when
        ``energy`` is None or inf).
    direction, distance, noise_xy, noise_theta
        Pushing: as in :func:`~ebcage.sim.push_trials` (``direction`` defaults to the scene's
        push direction).
    record_every : int
        Record a frame every this many steps.
    **options
        Physics settings as in the batch call.

    Returns
    -------
    Trajectory
        The recorded frames, the outcome and the trial's random draws.

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> tr = replay_trial(scenes.load("cup"), [0, 0.0499, 0], 0, energy=0.5886, ratio=0.5,
    ...                   duration=0.05, record_every=50)
    >>> tr.success, tr.poses.shape
    (True, (6, 3))
    """
    model = scene_model(scene)
    mode = check_choice(mode, "mode", tuple(MODES))
    trial = check_int(trial, "trial", 0)
    seed = check_int(seed, "seed", 0)
    record_every = check_int(record_every, "record_every", 1)
    if mode == "perturb":
        s = physics_settings(scene, mode, **options)
        _, (ke,), _ = kinetic_energies(energy, [ratio])
        q = check_pose(pose)
        _, _, _, traj = perturb_one(model, (float(q[0]), float(q[1]), float(q[2])), ke, seed, trial,
                                    record_every=record_every, **s)
    else:
        s = physics_settings(scene, mode, **options)
        v = unit_direction(direction if direction is not None else push_direction(scene))
        baseline = mode == "push-baseline"
        start = None
        if not baseline:
            q = check_pose(pose)
            start = (float(q[0]), float(q[1]), float(q[2]))
        _, traj = push_one(model, start, v, check_number(distance, "distance", positive=True),
                           check_number(noise_xy, "noise_xy", nonnegative=True),
                           check_number(noise_theta, "noise_theta", nonnegative=True), seed, trial,
                           baseline, record_every=record_every, **s)
    if traj is None:  # pragma: no cover - record_every >= 1 always records
        raise RuntimeError("the trial recorded no frames")
    return traj
