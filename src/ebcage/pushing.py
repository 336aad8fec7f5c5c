"""Push-grasp synthesis (the push-grasps tutorial of the docs): a sweep of push directions over one complex.

A gripper pushing the part at constant velocity along v (quasi-static, Coulomb
friction with the table) presses the part back with a force of at most
F = mu (m_O + m_G) g; in the gripper frame that is the potential P = F v.(x, y).  The
samples, triangulation and alpha shape do not depend on v: they are built once and only
the filtration and persistence are redone per direction.  A cage is reported only if the
gripper can arrive there: the part's straight approach relative to the gripper, the ray
from the cage pose along +v at fixed theta, is collision-free (checked exactly on the
swept convex hulls of the part's pieces).
"""

from __future__ import annotations

import math
import time
from typing import Any, List, Optional

import numpy as np

from ._checks import check_instance, check_int, check_number
from .errors import ParameterError
from .escape.clearance import translation_is_free
from .options import ComplexOptions
from .results import Cage, PushCage, Result
from .scene import Scene
from .synthesis.pipeline import CageComplex, Progress

__all__ = ["push_sweep", "approach_is_free"]

#: How a push potential is shown, as the API writes it (the command line says
#: ``--potential push:direction=0,1`` instead, see :func:`ebcage.cli.in_flags`).
PUSH_POTENTIAL = "potential='push:direction=0,1'"

MAX_DIRECTIONS = 10_000


def approach_is_free(scene: Scene, pose, direction, threads: int = 0) -> bool:
    """Exact test that the part can arrive at ``pose`` from far along ``+direction``.

    The ray from ``pose`` along the unit ``direction`` (theta fixed) is followed until
    the part's bounding circle is past every gripper vertex; the region swept meanwhile
    is tested exactly.
    """
    v = np.asarray(direction, float)
    v = v / np.linalg.norm(v)
    pts = np.concatenate(scene.gripper)
    reach = float(np.max((pts - np.asarray(pose[:2], float)) @ v)) + 2.0 * scene.rho
    return translation_is_free(scene, np.asarray(pose, float), v * max(reach, scene.rho), threads)


def push_sweep(scene: Scene, directions: int = 5, angle_limit: float = math.pi / 4,
               options: Optional[ComplexOptions] = None, *, threshold: float = 0.0, top: Optional[int] = None,
               progress: Optional[Progress] = None, cage_complex: Optional[CageComplex] = None,
               **overrides: Any) -> Result:
    """Push-grasp synthesis over ``directions`` push directions in [nominal - phi, nominal + phi].

    ``scene`` must have a push potential; its direction is the nominal one.  Returns a
    :class:`~ebcage.synthesis.Result` whose cages are :class:`PushCage` (only reachable
    ones), ranked by energy over all directions, and whose ``timings`` include
    ``per_direction`` (seconds of filtration + persistence + extraction, each direction).

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> res = push_sweep(scenes.load("v-push"), directions=3, samples=30_000)
    >>> all(c.reachable for c in res.cages)
    True
    """
    check_instance(scene, "scene", Scene, "an ebcage.Scene")
    if scene.potential.kind != "push":
        raise ParameterError("push synthesis needs a scene with a push potential "
                             f"(potential kind 'push', e.g. {PUSH_POTENTIAL})")
    directions = check_int(directions, "directions", 1, MAX_DIRECTIONS)
    angle_limit = check_number(angle_limit, "angle_limit", minimum=0.0, maximum=math.pi)
    t0 = time.perf_counter()
    cc = cage_complex or CageComplex(scene, options, progress=progress, **overrides)
    threads, filtration = cc.threads, overrides.get("filtration", cc.options.filtration)
    build = time.perf_counter() - t0
    angles = np.linspace(-angle_limit, angle_limit, directions) if directions > 1 else np.zeros(1)
    cages: List[PushCage] = []
    per_direction, unreachable = [], 0
    reported: List[Result] = []
    for a in angles:
        t1 = time.perf_counter()
        scene_a = scene.with_potential(scene.potential.rotated(float(a)))
        res = cc.cages(scene_a, threshold=threshold, rule=filtration)
        v = np.asarray(scene_a.potential.direction)
        for c in res.cages:
            ok = approach_is_free(scene, c.pose, v, threads)
            if not ok:
                unreachable += 1
                continue
            cages.append(PushCage(pose=c.pose, energy=c.energy, birth=c.birth, death=c.death, node=c.node,
                                  direction=v, angle=float(a), force=scene.potential.force, reachable=True,
                                  certified_by=c.certified_by, found_by=c.found_by))
        per_direction.append(time.perf_counter() - t1)
        if progress:
            progress(f"direction {math.degrees(a):+.1f} deg", per_direction[-1])
        reported.append(res)
    first = reported[0]
    cages.sort(key=lambda c: (-c.energy, c.angle, c.node))
    if top is not None:
        cages = cages[:top]
    # the persistence diagram shown is that of the best cage's direction
    shown = reported[int(np.argmin(np.abs(angles - cages[0].angle)))] if cages else first
    timings = dict(first.timings)
    timings["per_direction"] = per_direction
    timings["total"] = time.perf_counter() - t0
    timings["build"] = build
    stats = dict(first.stats, directions=int(directions), unreachable=unreachable)
    params = dict(first.parameters, directions=int(directions), angle_limit=float(angle_limit))
    reported_cages: List[Cage] = list(cages)
    return Result(scene=scene, cages=reported_cages, parameters=params, stats=stats, timings=timings, pairs=shown.pairs,
                  reported_pairs=shown.reported_pairs, sweep=[(float(a), r) for a, r in zip(angles, reported)])
