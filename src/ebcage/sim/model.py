"""The physics model of a scene: what every trial needs, in plain Python values.

:func:`scene_model` turns a :class:`~ebcage.scene.Scene` into a :class:`Model` (convex pieces,
mass, polar moment of inertia, the potential's constant force, the escape box), cached by the
scene's JSON so that worker processes rebuild it once.  :func:`physics_settings` merges the
physics defaults of an experiment with the caller's options and checks them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Dict, Iterable, Tuple

import numpy as np

from .._checks import check_choice, check_int, check_number
from ..errors import ParameterError
from ..geometry import polar_moment
from ..scene import Scene
from ..tolerances import SIM_SLOP_FRACTION

__all__ = ["Model", "scene_model", "scene_json", "model_from_json", "physics_settings", "push_direction",
           "trial_rng", "PERTURB_DEFAULTS", "PUSH_DEFAULTS", "MODES"]

#: Default physics settings of the perturbation trials (see :mod:`ebcage.sim.perturb`).
PERTURB_DEFAULTS: Dict[str, Any] = {"dt": 2e-4, "iterations": 200, "duration": 10.0, "slop": None}
#: Default physics settings of the pushing trials (see :mod:`ebcage.sim.push`).
PUSH_DEFAULTS: Dict[str, Any] = {"dt": 1e-3, "iterations": 30, "slop": None, "speed": 0.1,
                                 "table_friction": 0.3, "contact_friction": 0.2,
                                 "tilt": 0.1, "tilt_frequency": 1.0, "g": 9.81}
#: The trial modes and their tags in the random streams.
MODES: Dict[str, int] = {"perturb": 1, "push": 2, "push-baseline": 3}

SLOP_FRACTION = SIM_SLOP_FRACTION     # collision slop as a fraction of the part's diameter

Pieces = Tuple[Tuple[Tuple[float, float], ...], ...]


@dataclass(frozen=True)
class Model:
    """Everything a trial needs about a scene (cheap to rebuild from the scene).

    Attributes
    ----------
    scene : Scene
    object_pieces, gripper_pieces : tuple of tuple of (x, y)
        Convex pieces of the part (in its centroid frame) and of the gripper.
    mass : float
    moment : float
        Polar moment of inertia of the uniform part about its centroid.
    gradient : (float, float)
        Gradient (a, b) of the potential a x + b y: the part feels the constant force -(a, b).
    box : (x0, y0, x1, y1)
        The gripper's bounding box.
    escape_box : (x0, y0, x1, y1)
        The box grown by the part's diameter: out there the part cannot touch the gripper.
    slop : float
        Default collision slop (1e-4 of the part's diameter).
    friction_radius : float
        Mean distance of the part's area from its centroid (lever arm of the table friction).

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> m = scene_model(scenes.load("cup"))
    >>> m.mass, round(m.moment / (0.5 * 0.05 ** 2), 2)  # close to a disk's m r^2 / 2
    (1.0, 0.99)
    """

    scene: Scene
    object_pieces: Pieces
    gripper_pieces: Pieces
    mass: float
    moment: float
    gradient: Tuple[float, float]
    box: Tuple[float, float, float, float]
    escape_box: Tuple[float, float, float, float]
    slop: float
    friction_radius: float


def _pieces(pieces: Iterable[np.ndarray]) -> Pieces:
    return tuple(tuple((float(x), float(y)) for x, y in p) for p in pieces)


def _mean_radius(local: np.ndarray, n: int = 400) -> float:
    """Mean distance of the part's area from its centroid (grid quadrature): the lever arm
    of the table's friction torque at uniform pressure.
    """
    from matplotlib.path import Path as PolygonPath
    lo, hi = local.min(0), local.max(0)
    h = (hi - lo) / n
    xs = lo[0] + h[0] * (np.arange(n) + 0.5)
    ys = lo[1] + h[1] * (np.arange(n) + 0.5)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    inside = PolygonPath(local).contains_points(pts)
    return float(np.hypot(*pts[inside].T).mean())


def _build(scene: Scene) -> Model:
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0), pts.max(0)
    d = scene.object_diameter
    return Model(scene=scene, object_pieces=_pieces(scene.object_pieces),
                 gripper_pieces=_pieces(scene.gripper_pieces), mass=float(scene.mass),
                 moment=polar_moment(scene.local_polygon, scene.mass),
                 gradient=tuple(float(v) for v in scene.gradient()),  # type: ignore[arg-type]
                 box=(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])),
                 escape_box=(float(lo[0] - d), float(lo[1] - d), float(hi[0] + d), float(hi[1] + d)),
                 slop=SLOP_FRACTION * d, friction_radius=_mean_radius(scene.local_polygon))


def scene_json(scene: Scene) -> str:
    """The canonical JSON of a scene: the key of the model cache, and what workers receive."""
    return json.dumps(scene.to_dict(), sort_keys=True)


@lru_cache(maxsize=8)
def model_from_json(text: str) -> Model:
    """The :class:`Model` of a scene given as :func:`scene_json` (cached)."""
    return _build(Scene.from_dict(json.loads(text)))


def scene_model(scene: Scene) -> Model:
    """The :class:`Model` of ``scene`` (cached by the scene's JSON)."""
    if not isinstance(scene, Scene):
        raise ParameterError(f"scene must be an ebcage Scene, got {type(scene).__name__}")
    return model_from_json(scene_json(scene))


def physics_settings(scene: Scene, mode: str = "perturb", **options: Any) -> Dict[str, Any]:
    """The physics settings of a trial: the defaults of ``mode`` updated by ``options``, checked.

    Parameters
    ----------
    scene : Scene
        Gives the default collision slop (``slop=None``: 1e-4 of the part's diameter).
    mode : {"perturb", "push", "push-baseline"}
        :data:`PERTURB_DEFAULTS` for perturbation, :data:`PUSH_DEFAULTS` for pushing.
    **options
        Settings to override; an unknown name is a :class:`~ebcage.errors.ParameterError`.

    Returns
    -------
    dict
        Every setting of the mode, as plain Python numbers (JSON-serialisable).

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> s = physics_settings(scenes.load("cup"), "perturb", dt=1e-4)
    >>> s["dt"], s["iterations"], round(s["slop"], 9)
    (0.0001, 200, 1e-05)
    """
    mode = check_choice(mode, "mode", tuple(MODES))
    defaults = PERTURB_DEFAULTS if mode == "perturb" else PUSH_DEFAULTS
    unknown = set(options) - set(defaults)
    if unknown:
        raise ParameterError(f"unknown simulation option(s): {', '.join(sorted(unknown))}; "
                             f"allowed: {', '.join(defaults)}")
    s = dict(defaults, **options)
    if s["slop"] is None:
        s["slop"] = scene_model(scene).slop
    for k in ("dt", "slop", "duration", "speed", "g", "tilt_frequency"):
        if k in s:
            s[k] = check_number(s[k], k, positive=True)
    for k in ("table_friction", "contact_friction", "tilt"):
        if k in s:
            s[k] = check_number(s[k], k, nonnegative=True)
    s["iterations"] = check_int(s["iterations"], "iterations", 1)
    return s


#: How a missing push direction is asked for: the API's ``direction`` (the command line says
#: ``--direction VX,VY`` instead, see :func:`ebcage.cli.in_flags`).
GIVE_DIRECTION = "give the push direction (direction=(VX, VY))"


def push_direction(scene: Scene) -> Tuple[float, float]:
    """The push direction of a scene with a push potential (else a ParameterError).

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> push_direction(scenes.load("v-push"))
    (0.0, 1.0)
    """
    if scene.potential.kind != "push":
        raise ParameterError(f"scene {scene.name!r} has a {scene.potential.kind} potential: "
                             f"{GIVE_DIRECTION}")
    return tuple(float(v) for v in scene.potential.direction)  # type: ignore[return-value]


def trial_rng(seed: int, trial: int, mode: str) -> np.random.Generator:
    """The random stream of trial ``trial`` of ``seed`` in ``mode``: independent of every
    other trial, of the energy ratio and of the number of jobs.
    """
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(trial), MODES[mode]]))
