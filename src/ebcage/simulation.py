"""Physics validation of cages with the pymunk (Chipmunk 2D) rigid-body engine.

Two experiments, both reproducible trial by trial:

**Perturbation trials** (:func:`perturb_trials`).  The part starts at rest at a cage pose
inside the *static* gripper and receives a random impulse whose kinetic energy is exactly
``ratio x energy`` (``energy``: the certified lower bound of the cage).  It then moves under
the scene's potential only: gravity, the constant pushing force ``-F v`` of a push potential
(in the gripper frame), or no force, with elastic (restitution 1) frictionless contacts and no
damping, so mechanical energy is conserved up to the integrator's error.  The trial counts as
an *escape* when the part's reference point (its area centroid) leaves the gripper's bounding
box grown by the part's diameter.  Out there the part cannot touch the gripper in any
orientation, so it has reached the unbounded free component of configuration space with a
total energy at least its current potential: an escape in the sense of the certificate.
With ``ratio < 1`` an escape therefore contradicts the certified bound; it is reported loudly
on stderr with the seed and trial index so that :func:`replay_trial` can reproduce it.

**Pushing trials** (:func:`push_trials`).  A top-down table: the part lies on it with Coulomb
friction (pymunk's top-down idiom, a ``PivotJoint`` and a ``GearJoint`` to a static body with
``max_bias = 0`` and ``max_force`` = the friction force and torque), the gripper is a
*kinematic* body moving at constant speed along the push direction for a given distance,
starting from the cage pose perturbed by Gaussian pose noise, while a slow sinusoidal lateral
force disturbs the part.  Success: the part's centroid is still inside the gripper's (moving)
bounding box at the end.  ``baseline=True`` pushes from random gripper poses around the part.

Physics set-up (the defaults; every one is a keyword argument)
---------------------------------------------------------------
Perturbation (:data:`PERTURB_DEFAULTS`): fixed time step ``dt = 2e-4`` s, ``iterations = 200``
solver iterations, ``duration = 10`` s of simulated time (50 000 steps; a trial stops as soon
as it escapes), collision slop ``1e-4 x`` the part's diameter (10 um for the cup),
restitution 1, friction 0, no damping.  The part is one dynamic body made of its convex
pieces, with mass ``scene.mass`` and the polar moment of inertia of the uniform polygon about
its centroid; the gripper is made of static convex pieces.  The potential is applied as the
space's gravity ``-(a, b) / m``, i.e. the constant force ``-(a, b)`` at the centroid.

Energy drift (``max_drift`` in the rows: the largest |E(t) - E(0)| sampled every 50 steps,
relative to the kick).  Cup, 200 trials per ratio: at most 0.8 % (ratio 0.25) and 1.6 %
(ratio 0.8) of the kick, typically 0.3-0.5 %, most of it the bounded oscillation of the
semi-implicit Euler integrator in flight (about m g |v| dt).  Chipmunk's sequential-impulse
restitution is what gains energy at multi-point contacts when it is not converged: at 0.8 x
the bound (30 trials, 3 s) the largest drift was 53 % of the kick with pymunk's default 10
iterations, 6 % with 30 and 0.4 % with 200.  Iterations are cheap here (the step cost is
dominated by the call overhead), so 200 are used.  Penetration is corrected
through Chipmunk's bias velocities, which do not enter the kinetic energy.

Duration: above the true escape energy, escaping needs energy to move from the spin and the
sideways motion into the vertical motion, which happens only through the corners of the
polygon and takes seconds: in the cup at 1.35 x the certified bound (1.2 x the true u*), of
200 trials 41 had escaped after 3 s, 79 after 5 s and 151 after 10 s.  Retention above u*
therefore means "within ``duration``"; below the certified bound it is 100 % at any duration.

Impulse: a velocity (vx, vy, w) uniformly distributed in direction on the ellipsoid
1/2 m |v|^2 + 1/2 I w^2 = E (u uniform on the unit sphere, v = sqrt(2E/m) (u0, u1),
w = sqrt(2E/I) u2): the translation direction is uniform and, on average, two thirds of the
energy is translational.  Escape is detected inside Chipmunk (a point sensor at the centroid
entering sensor slabs outside the escape box), at the step it happens.

Pushing (:data:`PUSH_DEFAULTS`): ``dt = 1e-3`` s, 30 iterations, gripper speed 0.1 m/s (so
0.15 m take 1.5 s), table friction coefficient 0.3 (force mu m g at the centroid, torque
mu m g r_f with r_f the mean distance of the part's area from its centroid: uniform
pressure), gripper-part friction 0.2 (Chipmunk multiplies the shapes' coefficients; the part's
are 1), restitution 0.  Disturbance: a lateral force m g sin(A sin(2 pi f t + phase))
perpendicular to the push, A = 0.1 rad, f = 1 Hz, phase uniform per trial, i.e. the in-plane
gravity component of a support tilting +-0.1 rad about the push axis (standing in for the
robot study's +-0.1 rad support oscillation; the 0.5 % loss of normal force is neglected).
Pose noise: the gripper is rotated by N(0, noise_theta^2) about the part's centroid and
shifted by N(0, noise_xy^2) in x and y; if that makes it overlap the part it is backed off
along the push direction until free, i.e. it starts just behind the part.

Randomness: trial ``i`` of seed ``s`` draws from ``numpy.random.default_rng(SeedSequence([s,
i, mode]))``, so it does not depend on the other trials, on the ratio (the same trial index
gets the same impulse direction at every ratio: common random numbers) or on ``jobs``.

Complete cages (``energy`` None or inf) have no energy scale: their ``ratios`` are then used
as absolute kinetic energies (in the scene's units, joules for the built-ins) and the rows say
``"absolute": true``.
"""

from __future__ import annotations

import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from ._files import read_json
from .errors import ParameterError, SceneError
from .scene import Scene

__all__ = ["perturb_trials", "push_trials", "replay_trial", "Trajectory", "wilson_interval",
           "format_table", "plot_retention", "save_video", "parse_ratios", "load_result",
           "PERTURB_DEFAULTS", "PUSH_DEFAULTS"]

#: Default physics settings of the perturbation trials (see the module docstring).
PERTURB_DEFAULTS: Dict[str, Any] = {"dt": 2e-4, "iterations": 200, "duration": 10.0, "slop": None}
#: Default physics settings of the pushing trials (see the module docstring).
PUSH_DEFAULTS: Dict[str, Any] = {"dt": 1e-3, "iterations": 30, "slop": None, "speed": 0.1,
                                 "table_friction": 0.3, "contact_friction": 0.2,
                                 "tilt": 0.1, "tilt_frequency": 1.0, "g": 9.81}

_TAG = {"perturb": 1, "push": 2, "push-baseline": 3}
_SLOP_FRACTION = 1e-4     # collision slop as a fraction of the part's diameter
_DRIFT_EVERY = 50         # steps between energy-drift measurements
_Z95 = 1.959963984540054
_SOLID, _SENSOR = 0b01, 0b10          # collision categories: bodies / escape detection
_MARKER_TYPE, _OUTSIDE_TYPE = 1, 2    # collision types of the escape sensors


# ---------------------------------------------------------------------- helpers
def _pymunk():
    try:
        import pymunk
    except ImportError:  # pragma: no cover - depends on the environment
        raise ParameterError("physics validation needs pymunk: pip install pymunk") from None
    return pymunk


def wilson_interval(successes: int, trials: int, z: float = _Z95) -> Tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default).

    Examples
    --------
    >>> lo, hi = wilson_interval(200, 200)
    >>> round(lo, 4), hi
    (0.9812, 1.0)
    """
    if trials <= 0:
        return (0.0, 1.0)
    p = successes / trials
    z2 = z * z
    den = 1.0 + z2 / trials
    mid = (p + z2 / (2 * trials)) / den
    half = z * math.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / den
    lo = 0.0 if successes <= 0 else max(0.0, mid - half)
    hi = 1.0 if successes >= trials else min(1.0, mid + half)
    return (lo, hi)


def _polygon_moment(local: np.ndarray, mass: float) -> float:
    """Polar moment of inertia of a uniform polygon about its centroid (vertices relative
    to the centroid).
    """
    x, y = local[:, 0], local[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    j = ((x * x + x * xn + xn * xn + y * y + y * yn + yn * yn) * cross).sum() / 12.0
    return float(mass * j / area)


def _mean_radius(local: np.ndarray, n: int = 400) -> float:
    """Mean distance of the part's area from its centroid (grid quadrature): the lever arm
    of the table's friction torque at uniform pressure.
    """
    from matplotlib.path import Path as MplPath
    lo, hi = local.min(0), local.max(0)
    h = (hi - lo) / n
    xs = lo[0] + h[0] * (np.arange(n) + 0.5)
    ys = lo[1] + h[1] * (np.arange(n) + 0.5)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    inside = MplPath(local).contains_points(pts)
    return float(np.hypot(*pts[inside].T).mean())


def _check_pose(pose: Any, what: str = "pose") -> Tuple[float, float, float]:
    try:
        q = np.asarray(pose, float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"{what} must be [x, y, theta], got {pose!r}") from None
    if q.shape != (3,) or not np.all(np.isfinite(q)):
        raise ParameterError(f"{what} must be three finite numbers [x, y, theta], got {pose!r}")
    return float(q[0]), float(q[1]), float(q[2])


def _check_count(v: Any, what: str, minimum: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < minimum:
        raise ParameterError(f"{what} must be an integer >= {minimum}, got {v!r}")
    return int(v)


def _check_positive(v: Any, what: str, zero: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
            or not math.isfinite(v) or v < 0 or (v == 0 and not zero):
        raise ParameterError(f"{what} must be a {'non-negative' if zero else 'positive'} finite "
                             f"number, got {v!r}")
    return float(v)


def _rng(seed: int, trial: int, mode: str) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(trial), _TAG[mode]]))


# ------------------------------------------------------------------- the model
@dataclass(frozen=True)
class _Model:
    """Everything a trial needs about a scene, in plain Python values (cheap to rebuild)."""

    scene: Scene
    object_pieces: Tuple[Tuple[Tuple[float, float], ...], ...]
    gripper_pieces: Tuple[Tuple[Tuple[float, float], ...], ...]
    mass: float
    moment: float
    gradient: Tuple[float, float]
    box: Tuple[float, float, float, float]        # gripper bounding box (x0, y0, x1, y1)
    escape_box: Tuple[float, float, float, float]  # grown by the part's diameter
    slop: float
    friction_radius: float


def _pieces(pieces: Iterable[np.ndarray]) -> Tuple[Tuple[Tuple[float, float], ...], ...]:
    return tuple(tuple((float(x), float(y)) for x, y in p) for p in pieces)


def _model_of(scene: Scene) -> _Model:
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0), pts.max(0)
    d = scene.object_diameter
    return _Model(scene=scene, object_pieces=_pieces(scene.object_pieces),
                  gripper_pieces=_pieces(scene.gripper_pieces), mass=float(scene.mass),
                  moment=_polygon_moment(scene.local_polygon, scene.mass),
                  gradient=tuple(float(v) for v in scene.gradient()),
                  box=(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])),
                  escape_box=(float(lo[0] - d), float(lo[1] - d), float(hi[0] + d), float(hi[1] + d)),
                  slop=_SLOP_FRACTION * d, friction_radius=_mean_radius(scene.local_polygon))


@lru_cache(maxsize=8)
def _model_cached(scene_json: str) -> _Model:
    return _model_of(Scene.from_dict(json.loads(scene_json)))


def _model(scene: Scene) -> _Model:
    return _model_cached(json.dumps(scene.to_dict(), sort_keys=True))


def _scene_json(scene: Scene) -> str:
    return json.dumps(scene.to_dict(), sort_keys=True)


# ---------------------------------------------------------------- trajectories
@dataclass
class Trajectory:
    """A recorded trial.

    Attributes
    ----------
    mode : str
        ``"perturb"``, ``"push"`` or ``"push-baseline"``.
    trial, seed : int
    t : ndarray, shape (n,)
        Simulated time of each frame (s).
    poses : ndarray, shape (n, 3)
        The part's pose (x, y, theta) in the world frame.
    gripper : ndarray, shape (n, 3)
        The gripper's pose (x, y, theta): identity for the static gripper of the perturbation
        trials; the kinematic gripper's body pose when pushing.
    energy : ndarray, shape (n,)
        Mechanical energy (kinetic + potential) for perturbation trials; kinetic energy of the
        part when pushing.
    success : bool
        Perturbation: the part stayed (did not escape).  Pushing: the part is in the gripper
        at the end.
    time : float
        Escape time (perturbation; nan when it stayed) or push duration.
    info : dict
        The trial's random draws (impulse, noise, baseline pose) and measured drift.
    """

    mode: str
    trial: int
    seed: int
    t: np.ndarray
    poses: np.ndarray
    gripper: np.ndarray
    energy: np.ndarray
    success: bool
    time: float
    info: Dict[str, Any] = field(default_factory=dict)


class _Recorder:
    def __init__(self, every: int):
        self.every = max(1, int(every))
        self.t: List[float] = []
        self.q: List[Tuple[float, float, float]] = []
        self.g: List[Tuple[float, float, float]] = []
        self.e: List[float] = []

    def add(self, t: float, body, grip, energy: float) -> None:
        p = body.position
        self.t.append(t)
        self.q.append((p.x, p.y, body.angle))
        if grip is None:
            self.g.append((0.0, 0.0, 0.0))
        else:
            gp = grip.position
            self.g.append((gp.x, gp.y, grip.angle))
        self.e.append(energy)

    def result(self, mode, trial, seed, success, time, info) -> Trajectory:
        return Trajectory(mode=mode, trial=trial, seed=seed, t=np.array(self.t), poses=np.array(self.q),
                          gripper=np.array(self.g), energy=np.array(self.e), success=bool(success),
                          time=float(time), info=info)


# -------------------------------------------------------------- perturbation
def _impulse(model: _Model, rng: np.random.Generator, kinetic: float) -> Tuple[float, float, float]:
    """A velocity (vx, vy, w) of kinetic energy exactly ``kinetic``, in a direction uniform on
    the unit sphere of the kinetic-energy metric: u uniform on S^2, v = sqrt(2E/m) (u0, u1),
    w = sqrt(2E/I) u2.  The translation share 1 - u2^2 has mean 2/3 (equipartition).
    """
    u = rng.standard_normal(3)
    u /= math.sqrt(float(u @ u))
    vs = math.sqrt(2.0 * kinetic / model.mass)
    ws = math.sqrt(2.0 * kinetic / model.moment)
    return (vs * float(u[0]), vs * float(u[1]), ws * float(u[2]))


def _stepper(space):
    """``space.step``, or once the space is checked, Chipmunk's ``cpSpaceStep`` called directly
    (the same computation without pymunk's per-call bookkeeping, which only matters when
    callbacks add or remove objects; ours do not).
    """
    try:
        from pymunk._chipmunk_cffi import lib
        raw = space._space
        fast = lib.cpSpaceStep
    except (ImportError, AttributeError):  # pragma: no cover - another pymunk layout
        return space.step
    first = [True]

    def step(dt: float) -> None:
        if first[0]:
            first[0] = False
            space.step(dt)   # validates the bodies
        else:
            fast(raw, dt)
    return step


def _escape_detector(pymunk, space, body, box: Tuple[float, float, float, float]) -> List[int]:
    """Detect, inside Chipmunk, the step at which the part's centroid leaves ``box``.

    A point-sized sensor circle at the centroid and four wide static sensor slabs covering the
    plane outside the box, in a collision category of their own: the slabs' ``begin``
    callback fires in the step the centroid first enters them.  Cheaper than reading the
    position back into Python every step.  Returns the list the callback appends to.
    """
    x0, y0, x1, y1 = box
    big = 1e3 * max(x1 - x0, y1 - y0)
    marker = pymunk.Circle(body, 1e-12 * big)
    slabs = [pymunk.Poly(space.static_body, v) for v in (
        [(x0 - big, y0 - big), (x0, y0 - big), (x0, y1 + big), (x0 - big, y1 + big)],
        [(x1, y0 - big), (x1 + big, y0 - big), (x1 + big, y1 + big), (x1, y1 + big)],
        [(x0, y0 - big), (x1, y0 - big), (x1, y0), (x0, y0)],
        [(x0, y1), (x1, y1), (x1, y1 + big), (x0, y1 + big)])]
    flt = pymunk.ShapeFilter(categories=_SENSOR, mask=_SENSOR)
    for sh, ct in [(marker, _MARKER_TYPE)] + [(s, _OUTSIDE_TYPE) for s in slabs]:
        sh.sensor, sh.collision_type, sh.filter = True, ct, flt
    space.add(marker, *slabs)
    flag: List[int] = []

    def begin(arbiter, space, data) -> None:
        flag.append(1)
    space.on_collision(_MARKER_TYPE, _OUTSIDE_TYPE, begin=begin)
    return flag


def _perturb_one(model: _Model, pose: Tuple[float, float, float], kinetic: float, seed: int,
                 trial: int, dt: float, iterations: int, duration: float, slop: float,
                 record_every: int = 0) -> Tuple[bool, float, float, Optional[Trajectory]]:
    """One perturbation trial: (stayed, escape time or nan, max relative energy drift, trajectory)."""
    pymunk = _pymunk()
    rng = _rng(seed, trial, "perturb")
    vx, vy, w = _impulse(model, rng, kinetic)
    a, b = model.gradient
    m, inertia = model.mass, model.moment

    space = pymunk.Space()
    space.iterations = iterations
    space.collision_slop = slop
    space.damping = 1.0
    space.gravity = (-a / m, -b / m)  # the potential's constant force -(a, b) at the centroid
    solid = pymunk.ShapeFilter(categories=_SOLID, mask=_SOLID)
    for piece in model.gripper_pieces:
        sh = pymunk.Poly(space.static_body, piece)
        sh.elasticity, sh.friction, sh.filter = 1.0, 0.0, solid
        space.add(sh)
    body = pymunk.Body(m, inertia)
    body.position = (pose[0], pose[1])
    body.angle = pose[2]
    shapes = []
    for piece in model.object_pieces:
        sh = pymunk.Poly(body, piece)
        sh.elasticity, sh.friction, sh.filter = 1.0, 0.0, solid
        shapes.append(sh)
    space.add(body, *shapes)
    escaped = _escape_detector(pymunk, space, body, model.escape_box)
    body.velocity = (vx, vy)
    body.angular_velocity = w

    def energy() -> float:
        v = body.velocity
        p = body.position
        return 0.5 * m * (v.x * v.x + v.y * v.y) + 0.5 * inertia * body.angular_velocity ** 2 \
            + a * p.x + b * p.y

    e0 = energy()
    scale = kinetic if kinetic > 0 else 1.0
    drift = 0.0
    rec = _Recorder(record_every) if record_every else None
    if rec:
        rec.add(0.0, body, None, e0)
    x0, y0, x1, y1 = model.escape_box
    steps = int(round(duration / dt))
    step = _stepper(space)
    escaped_at = math.nan
    done = 0
    p = body.position
    if not (x0 < p.x < x1 and y0 < p.y < y1):
        escaped_at = 0.0
    else:
        # blocks of steps between energy reads (drift, frames); the reads do not touch the state
        block = rec.every if rec else _DRIFT_EVERY
        while done < steps:
            i = 0
            for i in range(1, min(block, steps - done) + 1):
                step(dt)
                if escaped:
                    break
            done += i
            e = energy()
            drift = max(drift, abs(e - e0) / scale)
            if rec:
                rec.add(done * dt, body, None, e)
            if escaped:
                escaped_at = done * dt
                break
    stayed = math.isnan(escaped_at)
    traj = None
    if rec:
        traj = rec.result("perturb", trial, seed, stayed, escaped_at,
                          {"velocity": [vx, vy, w], "kinetic": kinetic, "max_drift": drift})
    return stayed, escaped_at, drift, traj


# ------------------------------------------------------------------- pushing
def _rot(th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


def _push_setup(model: _Model, pose: Optional[Tuple[float, float, float]], rng: np.random.Generator,
                baseline: bool, direction: np.ndarray, noise_xy: float, noise_theta: float
                ) -> Tuple[Tuple[float, float, float], Tuple[float, float, float], Dict[str, Any]]:
    """World poses of the part and of the gripper at the start of a push.

    The world frame is the scene's (nominal gripper) frame.  The part sits at ``pose`` (or, for
    the baseline, at a uniformly random collision-free pose with its centroid in the gripper's
    bounding box); the gripper body is rotated by d_theta ~ N(0, noise_theta) about the part's
    centroid and shifted by N(0, noise_xy^2 I).  When the noisy gripper overlaps the part it is
    backed off along the push direction until it is free (it starts behind the part).
    """
    scene = model.scene
    info: Dict[str, Any] = {}
    if baseline:
        x0, y0, x1, y1 = model.box
        for _ in range(10_000):
            q = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)), float(rng.uniform(0, 2 * math.pi)))
            if scene.collision_free(np.array([q]))[0]:
                break
        else:  # pragma: no cover - a gripper box without free space
            raise ParameterError("no collision-free part pose inside the gripper's bounding box")
        pose = q
        info["baseline_pose"] = list(q)
    assert pose is not None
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


def _push_one(model: _Model, pose: Optional[Tuple[float, float, float]], direction: Tuple[float, float],
              distance: float, noise_xy: float, noise_theta: float, seed: int, trial: int,
              baseline: bool, dt: float, iterations: int, slop: float, speed: float,
              table_friction: float, contact_friction: float, tilt: float, tilt_frequency: float,
              g: float, record_every: int = 0) -> Tuple[bool, Optional[Trajectory]]:
    """One pushing trial: (success, trajectory)."""
    pymunk = _pymunk()
    mode = "push-baseline" if baseline else "push"
    rng = _rng(seed, trial, mode)
    v = np.asarray(direction, float)
    part, grip, info = _push_setup(model, pose, rng, baseline, v, noise_xy, noise_theta)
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
    rec = _Recorder(record_every) if record_every else None

    def kin() -> float:
        u = body.velocity
        return 0.5 * m * (u.x * u.x + u.y * u.y) + 0.5 * model.moment * body.angular_velocity ** 2

    if rec:
        rec.add(0.0, body, gb, kin())
    step = _stepper(space)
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


# ------------------------------------------------------------- batch running
def _run_chunk(kind: str, scene_json: str, tasks: List[Tuple[Any, ...]], kwargs: Dict[str, Any]) -> List[Any]:
    model = _model_cached(scene_json)
    out = []
    for t in tasks:
        if kind == "perturb":
            pose, kinetic, seed, trial = t
            stayed, when, drift, _ = _perturb_one(model, pose, kinetic, seed, trial, **kwargs)
            out.append((stayed, when, drift))
        else:
            pose, seed, trial = t
            ok, _ = _push_one(model, pose, seed=seed, trial=trial, **kwargs)
            out.append(ok)
    return out


class _Progress:
    def __init__(self, total: int, label: str, enabled: bool):
        self.total, self.label, self.enabled, self.done = total, label, enabled, 0

    def update(self, n: int) -> None:
        self.done += n
        if self.enabled:
            w = 30
            k = int(w * self.done / max(1, self.total))
            sys.stderr.write(f"\r{self.label} [{'#' * k}{'.' * (w - k)}] {self.done}/{self.total} trials")
            if self.done >= self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


def _run(kind: str, scene: Scene, tasks: List[Tuple[Any, ...]], kwargs: Dict[str, Any], jobs: int,
         progress: bool, label: str) -> List[Any]:
    """Run ``tasks`` in chunks, in this process (jobs=1) or in ``jobs`` processes; the results
    come back in task order whatever ``jobs``.
    """
    sj = _scene_json(scene)
    bar = _Progress(len(tasks), label, progress)
    if jobs <= 1 or len(tasks) <= 1:
        out: List[Any] = []
        chunk = max(1, min(25, len(tasks) // 20 or 1))
        for i in range(0, len(tasks), chunk):
            out.extend(_run_chunk(kind, sj, tasks[i:i + chunk], kwargs))
            bar.update(len(tasks[i:i + chunk]))
        return out
    chunk = max(1, math.ceil(len(tasks) / (jobs * 8)))
    pieces = [tasks[i:i + chunk] for i in range(0, len(tasks), chunk)]
    results: List[Optional[List[Any]]] = [None] * len(pieces)
    with ProcessPoolExecutor(max_workers=jobs) as ex:
        futs = {ex.submit(_run_chunk, kind, sj, p, kwargs): i for i, p in enumerate(pieces)}
        for f in as_completed(futs):
            i = futs[f]
            results[i] = f.result()
            bar.update(len(pieces[i]))
    return [r for part in results for r in part]  # type: ignore[union-attr]


def _settings(defaults: Dict[str, Any], model: _Model, options: Dict[str, Any]) -> Dict[str, Any]:
    unknown = set(options) - set(defaults)
    if unknown:
        raise ParameterError(f"unknown simulation option(s): {', '.join(sorted(unknown))}")
    s = dict(defaults, **options)
    if s["slop"] is None:
        s["slop"] = model.slop
    for k in ("dt", "slop", "duration", "speed", "g", "tilt_frequency"):
        if k in s:
            s[k] = _check_positive(s[k], k)
    for k in ("table_friction", "contact_friction", "tilt"):
        if k in s:
            s[k] = _check_positive(s[k], k, zero=True)
    s["iterations"] = _check_count(s["iterations"], "iterations")
    return s


def _is_complete(energy: Optional[float]) -> bool:
    return energy is None or (isinstance(energy, (int, float, np.floating)) and math.isinf(energy))


def _kinetic_energies(energy: Optional[float], ratios: Sequence[float]) -> Tuple[List[float], List[float], bool]:
    try:
        rs = [float(r) for r in np.atleast_1d(np.asarray(ratios, float))]
    except (TypeError, ValueError):
        raise ParameterError(f"ratios must be numbers, got {ratios!r}") from None
    if not rs:
        raise ParameterError("ratios is empty")
    for r in rs:
        if not (math.isfinite(r) and r > 0):
            raise ParameterError(f"energy ratios must be positive finite numbers, got {r}")
    if _is_complete(energy):
        return rs, rs, True
    e = _check_positive(energy, "energy")
    return rs, [r * e for r in rs], False


def perturb_trials(scene: Scene, pose: Sequence[float], energy: Optional[float], ratios: Sequence[float],
                   trials: int, seed: int = 0, jobs: int = 1, cage: Optional[int] = None,
                   progress: bool = False, warn: bool = True, **options: Any) -> List[Dict[str, Any]]:
    """Random-impulse trials at a cage pose: how often does the part stay in the gripper?

    Parameters
    ----------
    scene : Scene
    pose : array_like, shape (3,)
        The cage pose (x, y, theta) the part starts from, at rest.
    energy : float or None
        The cage's certified escape-energy lower bound; ``None`` or ``inf`` for a complete cage
        (then ``ratios`` are absolute kinetic energies).
    ratios : sequence of float
        Kinetic energy of the impulse, as a multiple of ``energy``.
    trials : int
        Trials per ratio.  Trial ``i`` gets the same random impulse direction at every ratio.
    seed : int
    jobs : int
        Worker processes; the rows do not depend on it.
    cage : int, optional
        Cage index, copied into the rows.
    progress : bool
        One-line progress counter on stderr.
    warn : bool
        Print escapes below the certified bound (ratio < 1) to stderr (default).
    **options
        Physics settings, see :data:`PERTURB_DEFAULTS`: ``dt``, ``iterations``, ``duration``,
        ``slop`` (None: 1e-4 of the part's diameter).

    Returns
    -------
    list of dict
        One row per ratio: ``mode`` ("perturb"), ``cage``, ``ratio``, ``kinetic`` (the impulse's
        kinetic energy), ``absolute``, ``trials``, ``successes`` (trials the part stayed),
        ``rate``, ``ci_low``, ``ci_high`` (95 % Wilson), ``escaped_trials`` (indices),
        ``contradictions`` (escaped indices where an escape is impossible: ratio < 1 on a finite
        bound, any escape from a complete cage), ``max_drift``
        (largest |energy change| / kick over the trials), ``mean_escape_time``, ``seed``.

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> s = scenes.load("cup")
    >>> rows = perturb_trials(s, [0, 0.0499, 0], 0.5886, [0.5], trials=2, duration=0.2)
    >>> rows[0]["successes"]
    2
    """
    if not isinstance(scene, Scene):
        raise ParameterError("scene must be an ebcage.Scene")
    q = _check_pose(pose)
    trials = _check_count(trials, "trials")
    seed = _check_count(seed, "seed", 0)
    jobs = _check_count(jobs, "jobs")
    rs, kinetic, absolute = _kinetic_energies(energy, ratios)
    model = _model(scene)
    s = _settings(PERTURB_DEFAULTS, model, options)
    depth = float(scene.penetration_depth(np.array([q]))[0])
    if depth > 10 * s["slop"]:
        raise ParameterError(f"pose {list(q)} is in collision (depth {depth:.3g})")
    tasks = [(q, ke, seed, i) for ke in kinetic for i in range(trials)]
    out = _run("perturb", scene, tasks, s, jobs, progress, "perturb")
    rows = []
    for j, (r, ke) in enumerate(zip(rs, kinetic)):
        res = out[j * trials:(j + 1) * trials]
        stayed = [x[0] for x in res]
        esc = [i for i, x in enumerate(res) if not x[0]]
        n_ok = int(sum(stayed))
        lo, hi = wilson_interval(n_ok, trials)
        times = [x[1] for x in res if not x[0]]
        # below a finite bound, or from a complete cage at any energy, an escape is impossible
        contra = esc if (absolute or r < 1.0) else []
        row = {"mode": "perturb", "scene": scene.name, "cage": cage, "ratio": r, "kinetic": ke,
               "energy": None if absolute else float(energy),  # type: ignore[arg-type]
               "absolute": absolute, "trials": trials, "successes": n_ok, "rate": n_ok / trials,
               "ci_low": lo, "ci_high": hi, "escaped_trials": esc, "contradictions": contra,
               "max_drift": float(max(x[2] for x in res)),
               "mean_escape_time": float(np.mean(times)) if times else None, "seed": seed}
        rows.append(row)
        if contra and warn:
            bar = "!" * 78
            what = (f"kick {ke:.6g} (absolute) at a COMPLETE cage" if absolute else
                    f"kick {ke:.6g} = {r:g} x certified energy {energy:.6g}")
            if absolute:
                why = "!! a complete cage admits no escape: tunnelling at this speed (try a smaller dt) or a wrong cage"
            elif r * (1.0 + row["max_drift"]) >= 1.0:
                why = "!! NOTE: within the measured energy drift, may be numerical (try a smaller dt)"
            else:
                why = "!! the energy drift does not explain it: the bound, the cage pose or the physics set-up is wrong"
            msg = [bar, f"!! CERTIFIED BOUND CONTRADICTED: scene {scene.name!r}, cage {cage}, pose {list(q)}",
                   f"!! {what}: {len(contra)} of {trials} trials escaped "
                   f"(max energy drift {row['max_drift']:.3g} of the kick)",
                   f"!! seed {seed}, trial index(es) {contra[:20]}{' ...' if len(contra) > 20 else ''}", why,
                   f"!! replay: ebcage.simulation.replay_trial(scene, {list(q)}, {contra[0]}, seed={seed}, "
                   f"energy={energy!r}, ratio={r!r})", bar]
            print("\n".join(msg), file=sys.stderr, flush=True)
    return rows


def push_trials(scene: Scene, pose: Optional[Sequence[float]], direction: Sequence[float], trials: int,
                distance: float = 0.15, noise_xy: float = 0.005, noise_theta: float = 0.04, seed: int = 0,
                jobs: int = 1, baseline: bool = False, cage: Optional[int] = None,
                progress: bool = False, **options: Any) -> Dict[str, Any]:
    """Top-down pushing trials: does the gripper keep the part while pushing it on a table?

    Parameters
    ----------
    scene : Scene
    pose : array_like, shape (3,) or None
        The part's pose in the gripper frame at the start (the cage pose).  Ignored, and may be
        None, with ``baseline=True``.
    direction : array_like, shape (2,)
        Push direction in the gripper frame (normalised here).
    trials : int
    distance : float
        Distance the gripper travels (scene units, m).
    noise_xy, noise_theta : float
        Standard deviations of the Gaussian noise on the gripper's start pose relative to the
        part (position; angle in radians, a rotation about the part's centroid).
    seed, jobs, progress
        As in :func:`perturb_trials`.
    baseline : bool
        Start from random gripper poses around the part instead: the part uniformly at random
        in the gripper's bounding box, any orientation, collision-free.
    cage : int, optional
        Cage index, copied into the row.
    **options
        Physics settings, see :data:`PUSH_DEFAULTS`: ``dt``, ``iterations``, ``slop``, ``speed``,
        ``table_friction``, ``contact_friction``, ``tilt`` (disturbance amplitude, rad),
        ``tilt_frequency`` (Hz), ``g``.

    Returns
    -------
    dict
        One row: ``mode`` ("push" or "push-baseline"), ``cage``, ``trials``, ``successes``,
        ``rate``, ``ci_low``, ``ci_high``, ``failed_trials``, ``distance``, ``direction``,
        ``noise_xy``, ``noise_theta``, ``seed``.
    """
    if not isinstance(scene, Scene):
        raise ParameterError("scene must be an ebcage.Scene")
    q = None if baseline else _check_pose(pose)
    try:
        v = np.asarray(direction, float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"direction must be [vx, vy], got {direction!r}") from None
    if v.shape != (2,) or not np.all(np.isfinite(v)) or np.hypot(*v) == 0:
        raise ParameterError(f"direction must be a non-zero [vx, vy], got {direction!r}")
    v = v / np.hypot(*v)
    trials = _check_count(trials, "trials")
    seed = _check_count(seed, "seed", 0)
    jobs = _check_count(jobs, "jobs")
    distance = _check_positive(distance, "distance")
    noise_xy = _check_positive(noise_xy, "noise_xy", zero=True)
    noise_theta = _check_positive(noise_theta, "noise_theta", zero=True)
    model = _model(scene)
    s = _settings(PUSH_DEFAULTS, model, options)
    if q is not None:
        depth = float(scene.penetration_depth(np.array([q]))[0])
        if depth > 10 * s["slop"]:
            raise ParameterError(f"pose {list(q)} is in collision (depth {depth:.3g})")
    kw = dict(s, direction=(float(v[0]), float(v[1])), distance=distance, noise_xy=noise_xy,
              noise_theta=noise_theta, baseline=bool(baseline))
    tasks = [(q, seed, i) for i in range(trials)]
    mode = "push-baseline" if baseline else "push"
    out = _run("push", scene, tasks, kw, jobs, progress, mode)
    n_ok = int(sum(out))
    lo, hi = wilson_interval(n_ok, trials)
    return {"mode": mode, "scene": scene.name, "cage": None if baseline else cage, "trials": trials,
            "successes": n_ok, "rate": n_ok / trials, "ci_low": lo, "ci_high": hi,
            "failed_trials": [i for i, ok in enumerate(out) if not ok], "distance": distance,
            "direction": [float(v[0]), float(v[1])], "noise_xy": noise_xy, "noise_theta": noise_theta,
            "seed": seed}


def replay_trial(scene: Scene, pose: Optional[Sequence[float]], trial: int, seed: int = 0, *,
                 mode: str = "perturb", energy: Optional[float] = None, ratio: float = 1.0,
                 direction: Optional[Sequence[float]] = None, distance: float = 0.15,
                 noise_xy: float = 0.005, noise_theta: float = 0.04, record_every: int = 1,
                 **options: Any) -> Trajectory:
    """Re-run one trial of :func:`perturb_trials` or :func:`push_trials` and record it.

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
    energy, ratio
        Perturbation: the kick is ``ratio x energy`` (``ratio`` alone, absolute, when
        ``energy`` is None or inf).
    direction, distance, noise_xy, noise_theta
        Pushing: as in :func:`push_trials` (``direction`` defaults to the scene's push
        direction).
    record_every : int
        Record a frame every this many steps.
    **options
        Physics settings as in the batch call.

    Returns
    -------
    Trajectory
    """
    if mode not in _TAG:
        raise ParameterError(f"mode must be 'perturb', 'push' or 'push-baseline', got {mode!r}")
    trial = _check_count(trial, "trial", 0)
    seed = _check_count(seed, "seed", 0)
    record_every = _check_count(record_every, "record_every")
    model = _model(scene)
    if mode == "perturb":
        s = _settings(PERTURB_DEFAULTS, model, options)
        _, (ke,), _ = _kinetic_energies(energy, [ratio])
        _, _, _, traj = _perturb_one(model, _check_pose(pose), ke, seed, trial, record_every=record_every, **s)
    else:
        s = _settings(PUSH_DEFAULTS, model, options)
        v = np.asarray(direction if direction is not None else _push_direction(scene), float)
        v = v / np.hypot(*v)
        q = None if mode == "push-baseline" else _check_pose(pose)
        _, traj = _push_one(model, q, (float(v[0]), float(v[1])), float(distance), float(noise_xy),
                            float(noise_theta), seed, trial, mode == "push-baseline",
                            record_every=record_every, **s)
    assert traj is not None
    return traj


def _push_direction(scene: Scene) -> Tuple[float, float]:
    if scene.potential.kind != "push":
        raise ParameterError(f"scene {scene.name!r} has a {scene.potential.kind} potential: "
                             "give the push direction (--direction VX,VY)")
    return scene.potential.direction


# --------------------------------------------------------------------- output
def format_table(rows: Sequence[Dict[str, Any]]) -> str:
    """The rows as a text table (rates in per cent with their 95 % Wilson interval).

    Examples
    --------
    >>> print(format_table([{"mode": "push", "cage": 0, "trials": 10, "successes": 9, "rate": 0.9,
    ...                      "ci_low": 0.596, "ci_high": 0.982}]))
    mode          cage   ratio    kinetic  trials  success   rate      95% CI
    push             0       -          -      10        9  90.0%  [59.6, 98.2]
    """
    head = f"{'mode':<13s}{'cage':>5s}{'ratio':>8s}{'kinetic':>11s}{'trials':>8s}{'success':>9s}" \
           f"{'rate':>7s}{'95% CI':>12s}"
    lines = [head]
    for r in rows:
        cage = "-" if r.get("cage") is None else str(r["cage"])
        ratio = "-" if r.get("ratio") is None else f"{r['ratio']:.3g}"
        ke = "-" if r.get("kinetic") is None else f"{r['kinetic']:.4g}"
        lines.append(f"{r['mode']:<13s}{cage:>5s}{ratio:>8s}{ke:>11s}{r['trials']:>8d}{r['successes']:>9d}"
                     f"{100 * r['rate']:>6.1f}%  [{100 * r['ci_low']:.1f}, {100 * r['ci_high']:.1f}]")
    return "\n".join(lines)


def plot_retention(rows: Sequence[Dict[str, Any]], path: Union[str, Path, None] = None):
    """Figure: retention (perturbation rows) against the energy ratio, one line per cage, with
    95 % Wilson intervals; pushing rows appear as bars of their success rate.

    Returns the matplotlib Figure (Agg backend); written to ``path`` when given.
    """
    from .plotting import _mpl
    plt = _mpl()
    pert = [r for r in rows if r["mode"] == "perturb"]
    push = [r for r in rows if r["mode"] != "perturb"]
    ncols = int(bool(pert)) + int(bool(push))
    if ncols == 0:
        raise ParameterError("no rows to plot")
    fig, axes = plt.subplots(1, ncols, figsize=(5.2 * ncols, 3.8), squeeze=False)
    k = 0
    if pert:
        ax = axes[0, k]
        k += 1
        cages = sorted({r.get("cage") for r in pert}, key=lambda c: (c is None, c or 0))
        absolute = any(r.get("absolute") for r in pert)
        for c in cages:
            rs = sorted((r for r in pert if r.get("cage") == c), key=lambda r: r["ratio"])
            x = np.array([r["ratio"] for r in rs])
            y = np.array([r["rate"] for r in rs])
            lo = np.maximum(0.0, y - np.array([r["ci_low"] for r in rs]))
            hi = np.maximum(0.0, np.array([r["ci_high"] for r in rs]) - y)
            ax.errorbar(x, 100 * y, yerr=100 * np.vstack([lo, hi]), marker="o", capsize=3,
                        label=f"cage {c}" if c is not None else None)
        if not absolute:
            ax.axvline(1.0, color="tab:red", ls="--", lw=1, label="certified bound")
        ax.set_xlabel("impulse kinetic energy" + (" (absolute)" if absolute else " / certified bound"))
        ax.set_ylabel("retained (%)")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"perturbation: {pert[0].get('scene', '')}, {pert[0]['trials']} trials/point", fontsize=9)
    if push:
        ax = axes[0, k]
        labels = [("random" if r["mode"] == "push-baseline" else f"cage {r.get('cage')}") for r in push]
        y = np.array([r["rate"] for r in push])
        err = np.maximum(0.0, np.vstack([y - np.array([r["ci_low"] for r in push]),
                                         np.array([r["ci_high"] for r in push]) - y]))
        ax.bar(range(len(push)), 100 * y, yerr=100 * err, capsize=4,
               color=["0.6" if r["mode"] == "push-baseline" else "tab:blue" for r in push])
        ax.set_xticks(range(len(push)), labels)
        ax.set_ylabel("part kept (%)")
        ax.set_ylim(0, 105)
        ax.set_title(f"pushing: {push[0].get('scene', '')}, {push[0]['trials']} trials/bar", fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def save_video(scene: Scene, trajectory: Trajectory, path: Union[str, Path], fps: int = 25,
               max_frames: int = 150) -> None:
    """Write an animated GIF of a recorded trial (matplotlib animation, PillowWriter).

    Frames are taken at simulated-time intervals of 1/fps (real time) unless that gives more
    than ``max_frames``, in which case the trial is sped up.
    """
    from matplotlib import animation
    from matplotlib.patches import Polygon as Patch

    from .geometry import transform_polygon
    from .plotting import _mpl
    plt = _mpl()
    t = trajectory.t
    if len(t) == 0:
        raise ParameterError("empty trajectory")
    n = int(min(max_frames, max(2, math.ceil((t[-1] - t[0]) * fps) + 1)))
    want = np.linspace(t[0], t[-1], n)
    idx = np.minimum(np.searchsorted(t, want), len(t) - 1)
    grip_local = [np.asarray(g, float) for g in scene.gripper]
    allpts = [transform_polygon(g, gp) for g in grip_local for gp in trajectory.gripper[idx[[0, -1]]]]
    allpts.append(trajectory.poses[idx, :2])
    pts = np.concatenate(allpts)
    pad = scene.object_diameter * 0.7
    lo, hi = pts.min(0) - pad, pts.max(0) + pad

    fig, ax = plt.subplots(figsize=(4.5, 4.5 * (hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-12) + 0.4))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    gpatches = [ax.add_patch(Patch(g, closed=True, facecolor="0.55", edgecolor="0.2")) for g in grip_local]
    part = ax.add_patch(Patch(scene.object_at(trajectory.poses[0]), closed=True, facecolor="tab:blue",
                              alpha=0.5, edgecolor="tab:blue"))
    label = ax.set_title("", fontsize=8)
    outcome = ("stayed" if trajectory.success else "escaped") if trajectory.mode == "perturb" else \
        ("kept" if trajectory.success else "lost")

    def draw(j):
        i = idx[j]
        part.set_xy(scene.object_at(trajectory.poses[i]))
        for gp, g in zip(gpatches, grip_local):
            gp.set_xy(transform_polygon(g, trajectory.gripper[i]))
        label.set_text(f"{trajectory.mode} trial {trajectory.trial} (seed {trajectory.seed}): "
                       f"t = {t[i]:.2f} s, {outcome}")
        return [part, label, *gpatches]

    anim = animation.FuncAnimation(fig, draw, frames=n, blit=False)
    anim.save(str(path), writer=animation.PillowWriter(fps=fps))
    plt.close(fig)


# ------------------------------------------------------------------------ CLI
def parse_ratios(text: str) -> List[float]:
    """Energy ratios from ``a:b:k`` (k values evenly spaced from a to b), a comma list or a
    single number.

    Examples
    --------
    >>> parse_ratios("0.25:3:6")
    [0.25, 0.8, 1.35, 1.9, 2.45, 3.0]
    >>> parse_ratios("0.5,1")
    [0.5, 1.0]
    """
    text = str(text).strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            a, b, k = float(parts[0]), float(parts[1]), int(parts[2])
            if k < 1 or (k == 1 and a != b):
                raise ParameterError(f"bad --energy-ratio {text!r}: k must be >= 1 (and a = b when k = 1)")
            vals = [float(v) for v in np.round(np.linspace(a, b, k), 12)]
        else:
            vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise ParameterError(f"bad --energy-ratio {text!r}: expected a:b:k (e.g. 0.25:3:6), "
                             "a comma list or a number") from None
    for v in vals:
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"bad --energy-ratio {text!r}: ratios must be positive and finite")
    return vals


def load_result(path: Union[str, Path]) -> Tuple[Scene, List[Dict[str, Any]]]:
    """The scene and the cages (dicts with ``pose``, ``energy``: float or None) of a result JSON
    written by ``ebcage synth --out``.

    Raises
    ------
    SceneError
        If the file cannot be read, is not JSON or is not an ebcage result.
    """
    p = Path(path)
    d = read_json(p, "result file")
    if not isinstance(d, dict) or "scene" not in d or "cages" not in d:
        raise SceneError(f"{p.name}: not an ebcage result (needs 'scene' and 'cages'; "
                         "write one with 'ebcage synth SCENE --out RESULT.json')")
    try:
        scene = Scene.from_dict(d["scene"])
    except SceneError as e:
        raise SceneError(f"{p.name}: scene: {e}") from None
    cages = d["cages"]
    if not isinstance(cages, list):
        raise SceneError(f"{p.name}: 'cages' must be a list")
    out = []
    for i, c in enumerate(cages):
        if not isinstance(c, dict) or "pose" not in c:
            raise SceneError(f"{p.name}: cages[{i}] has no 'pose'")
        try:
            pose = _check_pose(c["pose"], f"cages[{i}].pose")
        except ParameterError as e:
            raise SceneError(f"{p.name}: {e}") from None
        e = c.get("energy")
        if e is not None and (isinstance(e, bool) or not isinstance(e, (int, float)) or not e > 0):
            raise SceneError(f"{p.name}: cages[{i}].energy must be a positive number or null, got {e!r}")
        out.append({"pose": list(pose), "energy": None if e is None else float(e)})
    return scene, out
