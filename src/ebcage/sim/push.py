"""Pushing trials: a top-down table, the gripper pushing the part from the cage pose.

The part lies on the table with Coulomb friction (pymunk's top-down idiom, a ``PivotJoint``
and a ``GearJoint`` to a static body with ``max_bias = 0`` and ``max_force`` = the friction
force and torque), the gripper is a *kinematic* body moving at constant speed along the push
direction for a given distance, starting from the cage pose perturbed by Gaussian pose noise,
while a slow sinusoidal lateral force disturbs the part.  Success: the part's centroid is
still inside the gripper's (moving) bounding box at the end.  ``baseline=True`` pushes from
random gripper poses around the part.

Settings (:data:`~ebcage.sim.model.PUSH_DEFAULTS`): ``dt = 1e-3`` s, 30 iterations, gripper
speed 0.1 m/s (so 0.15 m take 1.5 s), table friction coefficient 0.3 (force mu m g at the
centroid, torque mu m g r_f with r_f the mean distance of the part's area from its centroid:
uniform pressure), gripper-part friction 0.2 (Chipmunk multiplies the shapes' coefficients;
the part's are 1), restitution 0.  Disturbance: a lateral force m g sin(A sin(2 pi f t +
phase)) perpendicular to the push, A = 0.1 rad, f = 1 Hz, phase uniform per trial, i.e. the
in-plane gravity component of a support tilting +-0.1 rad about the push axis (standing in
for the robot study's +-0.1 rad support oscillation; the 0.5 % loss of normal force is
neglected).  Pose noise: the gripper is rotated by N(0, noise_theta^2) about the part's
centroid and shifted by N(0, noise_xy^2) in x and y; if that makes it overlap the part it is
backed off along the push direction until free, i.e. it starts just behind the part.
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .._checks import check_bool, check_int, check_number, check_pose, check_vector
from ..errors import ParameterError
from ..scene import Scene
from .chipmunk import load_pymunk, stepper
from .model import Model, model_from_json, physics_settings, scene_json, scene_model, trial_rng
from .perturb import check_free
from .pool import MAX_TRIALS, Progress, run_chunks
from .statistics import wilson_interval
from .trajectory import Recorder, Trajectory

__all__ = ["push_trials", "push_one", "unit_direction"]

Pose = Tuple[float, float, float]


def _rot(th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


def unit_direction(direction: Any, name: str = "direction") -> Tuple[float, float]:
    """A non-zero 2-vector, normalised.

    Examples
    --------
    >>> unit_direction((0, 2))
    (0.0, 1.0)
    """
    v = check_vector(direction, name, 2)
    n = float(np.hypot(*v))
    if n == 0:
        raise ParameterError(f"{name} must be a non-zero [vx, vy], got {direction!r}")
    v = v / n
    return float(v[0]), float(v[1])


def _random_free_pose(model: Model, rng: np.random.Generator) -> Pose:
    """A uniformly random collision-free part pose with its centroid in the gripper's box."""
    x0, y0, x1, y1 = model.box
    for _ in range(10_000):
        q = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)), float(rng.uniform(0, 2 * math.pi)))
        if model.scene.collision_free(np.array([q]))[0]:
            return q
    raise ParameterError("no collision-free part pose inside the gripper's bounding box")  # pragma: no cover


def _push_setup(model: Model, pose: Optional[Pose], rng: np.random.Generator, direction: np.ndarray,
                noise_xy: float, noise_theta: float) -> Tuple[Pose, Pose, Dict[str, Any]]:
    """World poses of the part and of the gripper at the start of a push.

    The world frame is the scene's (nominal gripper) frame.  The part sits at ``pose`` (or, for
    the baseline, ``pose=None``, at a uniformly random collision-free pose with its centroid in
    the gripper's bounding box); the gripper body is rotated by d_theta ~ N(0, noise_theta)
    about the part's centroid and shifted by N(0, noise_xy^2 I).  When the noisy gripper
    overlaps the part it is backed off along the push direction until it is free (it starts
    behind the part).
    """
    scene = model.scene
    info: Dict[str, Any] = {}
    if pose is None:
        pose = _random_free_pose(model, rng)
        info["baseline_pose"] = list(pose)
    dxy = rng.normal(0.0, 1.0, 2) * noise_xy
    dth = float(rng.normal(0.0, 1.0)) * noise_theta
    info["noise"] = [float(dxy[0]), float(dxy[1]), dth]
    c = np.array(pose[:2])
    R = _rot(dth)
    gpos = c - R @ c + dxy          # gripper body origin: rotate about c, then shift
    # the part's pose in the gripper's frame; back the gripper off along -v until free
    rel = R.T @ (c - gpos)
    back = 0.0
    step = 0.05 * scene.object_diameter
    for _ in range(2000):
        q = np.array([[rel[0] + back * direction[0], rel[1] + back * direction[1], pose[2] - dth]])
        if scene.collision_free(q)[0]:
            break
        back += step
    else:  # pragma: no cover
        raise ParameterError("cannot place the gripper behind the part without overlap")
    gpos = gpos - back * (R @ direction)
    info["backoff"] = back
    return (float(c[0]), float(c[1]), float(pose[2])), (float(gpos[0]), float(gpos[1]), dth), info


def push_one(model: Model, pose: Optional[Pose], direction: Tuple[float, float],
             distance: float, noise_xy: float, noise_theta: float, seed: int, trial: int,
             baseline: bool, dt: float, iterations: int, slop: float, speed: float,
             table_friction: float, contact_friction: float, tilt: float, tilt_frequency: float,
             g: float, record_every: int = 0) -> Tuple[bool, Optional[Trajectory]]:
    """One pushing trial: (success, trajectory when ``record_every`` > 0 else None).

    ``baseline=True`` draws a random start pose of the part (``pose`` is ignored).
    """
    pymunk = load_pymunk()
    mode = "push-baseline" if baseline else "push"
    rng = trial_rng(seed, trial, mode)
    v = np.asarray(direction, float)
    part, grip, info = _push_setup(model, None if baseline else pose, rng, v, noise_xy, noise_theta)
    phase = float(rng.uniform(0.0, 2 * math.pi))
    info["phase"] = phase
    m = model.mass

    space = pymunk.Space()
    space.iterations = iterations
    space.collision_slop = slop
    space.damping = 1.0
    space.gravity = (0.0, 0.0)
    table = space.static_body
    body = pymunk.Body(m, model.moment)
    body.position = part[:2]
    body.angle = part[2]
    shapes = []
    for piece in model.object_pieces:
        sh = pymunk.Poly(body, piece)
        sh.elasticity, sh.friction = 0.0, 1.0   # Chipmunk multiplies the two shapes' friction
        shapes.append(sh)
    space.add(body, *shapes)
    pivot = pymunk.PivotJoint(table, body, (0.0, 0.0), (0.0, 0.0))
    pivot.max_bias = 0.0                              # no positional correction: pure friction
    pivot.max_force = table_friction * m * g          # Coulomb force at the centroid
    gear = pymunk.GearJoint(table, body, 0.0, 1.0)
    gear.max_bias = 0.0
    gear.max_force = table_friction * m * g * model.friction_radius  # friction torque
    space.add(pivot, gear)
    gb = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    gb.position = grip[:2]
    gb.angle = grip[2]
    gshapes = []
    for piece in model.gripper_pieces:
        sh = pymunk.Poly(gb, piece)
        sh.elasticity, sh.friction = 0.0, contact_friction
        gshapes.append(sh)
    space.add(gb, *gshapes)
    R = _rot(grip[2])
    vw = R @ v
    gb.velocity = (speed * float(vw[0]), speed * float(vw[1]))
    lat = R @ np.array([-v[1], v[0]])  # lateral axis of the push
    lx, ly = float(lat[0]), float(lat[1])
    mg = m * g
    w2 = 2 * math.pi * tilt_frequency

    steps = int(round(distance / speed / dt))
    rec = Recorder(record_every) if record_every else None

    def kin() -> float:
        u = body.velocity
        return 0.5 * m * (u.x * u.x + u.y * u.y) + 0.5 * model.moment * body.angular_velocity ** 2

    if rec:
        rec.add(0.0, body, gb, kin())
    step = stepper(space)
    lateral = mg * np.sin(tilt * np.sin(w2 * dt * np.arange(steps) + phase))
    forces = [(f * lx, f * ly) for f in lateral.tolist()]
    for k in range(steps):
        body.force = forces[k]   # Chipmunk resets the force after each step
        step(dt)
        if rec and (k + 1) % rec.every == 0:
            rec.add((k + 1) * dt, body, gb, kin())
    c = gb.world_to_local(body.position)
    x0, y0, x1, y1 = model.box
    ok = bool(x0 <= c.x <= x1 and y0 <= c.y <= y1)
    traj = None
    if rec:
        if rec.t[-1] != steps * dt:
            rec.add(steps * dt, body, gb, kin())
        traj = rec.result(mode, trial, seed, ok, steps * dt, info)
    return ok, traj


def _push_chunk(scene_text: str, tasks: List[Tuple[Any, ...]], settings: Dict[str, Any]) -> List[Any]:
    """Pool worker: the success of each (pose, seed, trial) task."""
    model = model_from_json(scene_text)
    return [push_one(model, pose, seed=seed, trial=trial, **settings)[0] for pose, seed, trial in tasks]


def push_trials(scene: Scene, pose: Optional[Sequence[float]], direction: Sequence[float], trials: int,
                distance: float = 0.15, noise_xy: float = 0.005, noise_theta: float = 0.04, seed: int = 0,
                jobs: int = 1, baseline: bool = False, cage: Optional[int] = None,
                progress: Optional[Progress] = None, **options: Any) -> Dict[str, Any]:
    """Top-down pushing trials: does the gripper keep the part while pushing it on a table?

    Parameters
    ----------
    scene : Scene
        The scene; its potential is not used (the table gives friction, the gripper pushes).
    pose : array_like, shape (3,) or None
        The part's pose in the gripper frame at the start (the cage pose).  Ignored, and may be
        None, with ``baseline=True``.
    direction : array_like, shape (2,)
        Push direction in the gripper frame (normalised here).
    trials : int
        Number of trials.
    distance : float
        Distance the gripper travels (scene units, m).
    noise_xy, noise_theta : float
        Standard deviations of the Gaussian noise on the gripper's start pose relative to the
        part (position; angle in radians, a rotation about the part's centroid).
    seed, jobs, progress
        As in :func:`~ebcage.sim.perturb.perturb_trials`.
    baseline : bool
        Start from random gripper poses around the part instead: the part uniformly at random
        in the gripper's bounding box, any orientation, collision-free.
    cage : int, optional
        Cage index, copied into the row.
    **options
        Physics settings, see :data:`~ebcage.sim.model.PUSH_DEFAULTS`: ``dt``, ``iterations``,
        ``slop``, ``speed``, ``table_friction``, ``contact_friction``, ``tilt`` (disturbance
        amplitude, rad), ``tilt_frequency`` (Hz), ``g``.

    Returns
    -------
    dict
        One row: ``mode`` ("push" or "push-baseline"), ``cage``, ``trials``, ``successes``,
        ``rate``, ``ci_low``, ``ci_high``, ``failed_trials``, ``distance``, ``direction``,
        ``noise_xy``, ``noise_theta``, ``seed``.

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> s = scenes.load("v-push")
    >>> row = push_trials(s, None, (0, 1), trials=2, baseline=True, distance=0.01)
    >>> row["mode"], row["trials"]
    ('push-baseline', 2)
    """
    scene_model(scene)  # checks the scene (and builds the model once)
    baseline = check_bool(baseline, "baseline")
    q = None
    if not baseline:
        cq = check_pose(pose)
        q = (float(cq[0]), float(cq[1]), float(cq[2]))
    v = unit_direction(direction)
    trials = check_int(trials, "trials", 1, MAX_TRIALS)
    seed = check_int(seed, "seed", 0)
    jobs = check_int(jobs, "jobs", 1)
    distance = check_number(distance, "distance", positive=True)
    noise_xy = check_number(noise_xy, "noise_xy", nonnegative=True)
    noise_theta = check_number(noise_theta, "noise_theta", nonnegative=True)
    s = physics_settings(scene, "push", **options)
    if q is not None:
        check_free(scene, q, s["slop"])
    kw = dict(s, direction=v, distance=distance, noise_xy=noise_xy, noise_theta=noise_theta, baseline=baseline)
    tasks = [(q, seed, i) for i in range(trials)]
    mode = "push-baseline" if baseline else "push"
    out = run_chunks(_push_chunk, scene_json(scene), tasks, kw, jobs, progress)
    n_ok = int(sum(out))
    lo, hi = wilson_interval(n_ok, trials)
    return {"mode": mode, "scene": scene.name, "cage": None if baseline else cage, "trials": trials,
            "successes": n_ok, "rate": n_ok / trials, "ci_low": lo, "ci_high": hi,
            "failed_trials": [i for i, ok in enumerate(out) if not ok], "distance": distance,
            "direction": [v[0], v[1]], "noise_xy": noise_xy, "noise_theta": noise_theta,
            "seed": seed}
