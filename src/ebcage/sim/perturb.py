"""Perturbation trials: random impulses at a cage pose inside the static gripper.

The part starts at rest at a cage pose and receives a random impulse whose kinetic energy is
exactly ``ratio x energy`` (``energy``: the certified lower bound of the cage).  It then moves
under the scene's potential only: gravity, the constant pushing force ``-F v`` of a push
potential (in the gripper frame), or no force, with elastic (restitution 1) frictionless
contacts and no damping, so mechanical energy is conserved up to the integrator's error.  The
trial counts as an *escape* when the part's reference point (its area centroid) leaves the
gripper's bounding box grown by the part's diameter.  Out there the part cannot touch the
gripper in any orientation, so it has reached the unbounded free component of configuration
space with a total energy at least its current potential: an escape in the sense of the
certificate.  With ``ratio < 1`` an escape therefore contradicts the certified bound; it is
logged as a warning (logger ``ebcage.sim``) with the seed and trial index so that
:func:`~ebcage.sim.replay.replay_trial` can reproduce it, and listed in the row's
``contradictions``.

Physics set-up (:data:`~ebcage.sim.model.PERTURB_DEFAULTS`; every one is a keyword argument):
fixed time step ``dt = 2e-4`` s, ``iterations = 200`` solver iterations, ``duration = 10`` s
of simulated time (50 000 steps; a trial stops as soon as it escapes), collision slop
``1e-4 x`` the part's diameter (10 um for the cup), restitution 1, friction 0, no damping.  The
part is one dynamic body made of its convex pieces, with mass ``scene.mass`` and the polar
moment of inertia of the uniform polygon about its centroid; the gripper is made of static
convex pieces.  The potential is applied as the space's gravity ``-(a, b) / m``, i.e. the
constant force ``-(a, b)`` at the centroid.

Energy drift (``max_drift`` in the rows: the largest |E(t) - E(0)| sampled every 50 steps,
relative to the kick).  Cup, 200 trials per ratio: at most 0.8 % (ratio 0.25) and 1.6 %
(ratio 0.8) of the kick, typically 0.3-0.5 %, most of it the bounded oscillation of the
semi-implicit Euler integrator in flight (about m g |v| dt).  Chipmunk's sequential-impulse
restitution is what gains energy at multi-point contacts when it is not converged: at 0.8 x
the bound (30 trials, 3 s) the largest drift was 53 % of the kick with pymunk's default 10
iterations, 6 % with 30 and 0.4 % with 200.  Iterations are cheap here (the step cost is
dominated by the call overhead), so 200 are used.  Penetration is corrected through
Chipmunk's bias velocities, which do not enter the kinetic energy.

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

Complete cages (``energy`` None or inf) have no energy scale: their ``ratios`` are then used
as absolute kinetic energies (in the scene's units, joules for the built-ins) and the rows say
``"absolute": true``.
"""

from __future__ import annotations

import logging
import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .._checks import check_int, check_number, check_pose, numbers_text
from ..errors import ParameterError
from ..scene import Scene
from ..tolerances import SIM_MARKER_FRACTION
from .chipmunk import load_pymunk, stepper
from .model import Model, model_from_json, physics_settings, scene_json, scene_model, trial_rng
from .pool import MAX_TRIALS, Progress, run_chunks
from .statistics import wilson_interval
from .trajectory import Recorder, Trajectory

__all__ = ["perturb_trials", "perturb_one", "kinetic_energies"]

log = logging.getLogger("ebcage.sim")

DRIFT_EVERY = 50                      # steps between energy-drift measurements
_SOLID, _SENSOR = 0b01, 0b10          # collision categories: bodies / escape detection
_MARKER_TYPE, _OUTSIDE_TYPE = 1, 2    # collision types of the escape sensors

Pose = Tuple[float, float, float]


def _impulse(model: Model, rng: np.random.Generator, kinetic: float) -> Tuple[float, float, float]:
    """A velocity (vx, vy, w) of kinetic energy exactly ``kinetic``, in a direction uniform on
    the unit sphere of the kinetic-energy metric: u uniform on S^2, v = sqrt(2E/m) (u0, u1),
    w = sqrt(2E/I) u2.  The translation share 1 - u2^2 has mean 2/3 (equipartition).
    """
    u = rng.standard_normal(3)
    u /= math.sqrt(float(u @ u))
    vs = math.sqrt(2.0 * kinetic / model.mass)
    ws = math.sqrt(2.0 * kinetic / model.moment)
    return (vs * float(u[0]), vs * float(u[1]), ws * float(u[2]))


def _escape_detector(pymunk: Any, space: Any, body: Any, box: Tuple[float, float, float, float]) -> List[int]:
    """Detect, inside Chipmunk, the step at which the part's centroid leaves ``box``.

    A point-sized sensor circle at the centroid and four wide static sensor slabs covering the
    plane outside the box, in a collision category of their own: the slabs' ``begin``
    callback fires in the step the centroid first enters them.  Cheaper than reading the
    position back into Python every step.  Returns the list the callback appends to.
    """
    x0, y0, x1, y1 = box
    big = 1e3 * max(x1 - x0, y1 - y0)
    marker = pymunk.Circle(body, SIM_MARKER_FRACTION * big)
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

    def begin(arbiter: Any, space: Any, data: Any) -> None:
        flag.append(1)
    space.on_collision(_MARKER_TYPE, _OUTSIDE_TYPE, begin=begin)
    return flag


def perturb_one(model: Model, pose: Pose, kinetic: float, seed: int, trial: int, dt: float,
                iterations: int, duration: float, slop: float,
                record_every: int = 0) -> Tuple[bool, float, float, Optional[Trajectory]]:
    """One perturbation trial: (stayed, escape time or nan, max relative energy drift,
    trajectory when ``record_every`` > 0 else None).
    """
    pymunk = load_pymunk()
    rng = trial_rng(seed, trial, "perturb")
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
    rec = Recorder(record_every) if record_every else None
    if rec:
        rec.add(0.0, body, None, e0)
    x0, y0, x1, y1 = model.escape_box
    steps = int(round(duration / dt))
    step = stepper(space)
    escaped_at = math.nan
    done = 0
    p = body.position
    if not (x0 < p.x < x1 and y0 < p.y < y1):
        escaped_at = 0.0
    else:
        # blocks of steps between energy reads (drift, frames); the reads do not touch the state
        block = rec.every if rec else DRIFT_EVERY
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


def _perturb_chunk(scene_text: str, tasks: List[Tuple[Any, ...]], settings: Dict[str, Any]) -> List[Any]:
    """Pool worker: (stayed, escape time, drift) of each (pose, kinetic, seed, trial) task."""
    model = model_from_json(scene_text)
    out = []
    for pose, kinetic, seed, trial in tasks:
        stayed, when, drift, _ = perturb_one(model, pose, kinetic, seed, trial, **settings)
        out.append((stayed, when, drift))
    return out


def _is_complete(energy: Optional[float]) -> bool:
    return energy is None or (isinstance(energy, (int, float, np.floating)) and math.isinf(energy))


def kinetic_energies(energy: Optional[float], ratios: Sequence[float]) -> Tuple[List[float], List[float], bool]:
    """(ratios, kinetic energies of the kicks, absolute): the kicks are ``ratio x energy``, or
    the ratios themselves (absolute) for a complete cage (``energy`` None or inf).

    Examples
    --------
    >>> kinetic_energies(0.5, [0.5, 2])
    ([0.5, 2.0], [0.25, 1.0], False)
    >>> kinetic_energies(None, [0.05])
    ([0.05], [0.05], True)
    """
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
    e = check_number(energy, "energy", positive=True)
    return rs, [r * e for r in rs], False


def _pose(pose: Any) -> Pose:
    q = check_pose(pose)
    return float(q[0]), float(q[1]), float(q[2])


def check_free(scene: Scene, pose: Pose, slop: float) -> None:
    """Refuse a start pose deeper in collision than ten collision slops."""
    depth = float(scene.penetration_depth(np.array([pose]))[0])
    if depth > 10 * slop:
        raise ParameterError(f"pose {numbers_text(pose, 6)} is in collision (depth {depth:.3g})")


def _report_contradiction(scene: Scene, cage: Optional[int], pose: Pose, energy: Optional[float],
                          row: Dict[str, Any]) -> None:
    contra, r, ke, absolute = row["contradictions"], row["ratio"], row["kinetic"], row["absolute"]
    bar = "!" * 78
    what = (f"kick {ke:.6g} (absolute) at a COMPLETE cage" if absolute else
            f"kick {ke:.6g} = {r:g} x certified energy {energy:.6g}")
    if absolute:
        why = "!! a complete cage admits no escape: tunnelling at this speed (try a smaller dt) or a wrong cage"
    elif r * (1.0 + row["max_drift"]) >= 1.0:
        why = "!! NOTE: within the measured energy drift, may be numerical (try a smaller dt)"
    else:
        why = "!! the energy drift does not explain it: the bound, the cage pose or the physics set-up is wrong"
    seed, trials = row["seed"], row["trials"]
    msg = [bar, f"!! CERTIFIED BOUND CONTRADICTED: scene {scene.name!r}, cage {cage}, pose {numbers_text(pose, 6)}",
           f"!! {what}: {len(contra)} of {trials} trials escaped "
           f"(max energy drift {row['max_drift']:.3g} of the kick)",
           f"!! seed {seed}, trial index(es) {numbers_text(contra[:20])}{' ...' if len(contra) > 20 else ''}", why,
           f"!! replay: ebcage.sim.replay_trial(scene, {numbers_text(pose)}, {int(contra[0])}, seed={int(seed)}, "
           f"energy={None if energy is None else float(energy)!r}, ratio={float(r)!r})", bar]
    log.warning("\n".join(msg))


def perturb_trials(scene: Scene, pose: ArrayLike, energy: Optional[float], ratios: Sequence[float],
                   trials: int, seed: int = 0, jobs: int = 1, cage: Optional[int] = None,
                   progress: Optional[Progress] = None, warn: bool = True,
                   **options: Any) -> List[Dict[str, Any]]:
    """Random-impulse trials at a cage pose: how often does the part stay in the gripper?

    Parameters
    ----------
    scene : Scene
        The scene (gripper, part, potential).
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
        Trial ``i`` draws from ``SeedSequence([seed, i, mode])``.
    jobs : int
        Worker processes; the rows do not depend on it.
    cage : int, optional
        Cage index, copied into the rows.
    progress : callable, optional
        ``progress(done, total)`` with the number of finished trials.
    warn : bool
        Log escapes below the certified bound (ratio < 1) as a warning of the ``ebcage.sim``
        logger (default; with no logging set up, Python prints warnings to stderr).
    **options
        Physics settings, see :data:`~ebcage.sim.model.PERTURB_DEFAULTS`: ``dt``,
        ``iterations``, ``duration``, ``slop`` (None: 1e-4 of the part's diameter).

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
    scene_model(scene)  # checks the scene (and builds the model once)
    q = _pose(pose)
    trials = check_int(trials, "trials", 1, MAX_TRIALS)
    seed = check_int(seed, "seed", 0)
    jobs = check_int(jobs, "jobs", 1)
    rs, kinetic, absolute = kinetic_energies(energy, ratios)
    if trials * len(kinetic) > MAX_TRIALS:
        raise ParameterError(f"trials: {trials} x {len(kinetic)} ratios = {trials * len(kinetic):,} trials, above "
                             f"the {MAX_TRIALS:,} one run may take")
    s = physics_settings(scene, "perturb", **options)
    check_free(scene, q, s["slop"])
    tasks = [(q, ke, seed, i) for ke in kinetic for i in range(trials)]
    out = run_chunks(_perturb_chunk, scene_json(scene), tasks, s, jobs, progress)
    rows = []
    for j, (r, ke) in enumerate(zip(rs, kinetic)):
        res = out[j * trials:(j + 1) * trials]
        esc = [i for i, x in enumerate(res) if not x[0]]
        n_ok = trials - len(esc)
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
            _report_contradiction(scene, cage, q, energy, row)
    return rows
