"""Two-sided bounds on the escape energy of one pose: ``lower <= u* <= upper``.

The lower bound is certified from the lifted complex (the level at which the pose's
tetrahedron joins the outside, minus P(pose)); the upper bound is the highest potential
along an explicit, certified escape path (:mod:`ebcage.escape`), minus P(pose).

Examples
--------
>>> import ebcage
>>> from ebcage.library.scenes import cup_escape_energy
>>> cup = ebcage.library.scenes.load("cup")
>>> a = ebcage.analyze(cup, (0.0, 0.0498, 0.0), samples=50_000)
>>> bool(a.lower <= cup_escape_energy(cup, 0.06, 0.0498) <= a.upper)   # the exact u* there
True
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Optional, Sequence, Union

import numpy as np

from ._checks import check_bool, check_instance, check_pose
from ._files import json_text
from .errors import SoundnessError
from .escape.search import EscapePath, escape_path
from .options import ComplexOptions
from .results import Result
from .scene import Scene
from .synthesis.pipeline import CageComplex, Progress
from .tolerances import SOUNDNESS_RTOL

__all__ = ["Analysis", "analyze", "add_upper_bounds"]


@dataclass
class Analysis:
    """Two-sided bounds on the minimum escape energy u* of one pose: ``lower <= u* <= upper``.

    ``lower`` is certified from the lifted complex (``inf`` for a complete cage, ``None``
    when the pose is in collision); ``upper`` comes from an explicit, certified escape
    ``path`` (``None`` when none was found within the budget).
    """

    scene: Scene
    pose: np.ndarray
    collision_free: bool
    lower: Optional[float]
    upper: Optional[float]
    path: np.ndarray
    timings: Dict[str, float]
    escape: Optional[EscapePath] = None

    @property
    def complete(self) -> bool:
        """Whether the pose is in a complete cage (no escape at any energy: ``lower`` is infinite)."""
        return self.lower is not None and math.isinf(self.lower)

    def to_dict(self) -> Dict[str, Any]:
        """The analysis as plain JSON types (what ``ebcage analyze --out`` writes)."""
        lower = None if self.lower is None or math.isinf(self.lower) else float(self.lower)
        return {"scene": self.scene.to_dict(), "pose": [float(v) for v in self.pose],
                "collision_free": self.collision_free, "lower": lower,
                "upper": None if self.upper is None else float(self.upper),
                "complete": self.complete, "path": np.asarray(self.path, float).tolist(),
                "upper_method": None if self.escape is None or not self.escape.found else self.escape.method,
                "timings": {k: round(v, 6) for k, v in self.timings.items()}}

    def to_json(self, path: Union[None, str, Path] = None) -> str:
        """The analysis as JSON text, also written to ``path`` (atomically) when one is given."""
        return json_text(self.to_dict(), path)

    def summary(self) -> str:
        """One line: the pose, its bracket [lower, upper] and what found the upper bound."""
        x, y, th = self.pose
        head = f"pose ({x:.4g}, {y:.4g}, {th:.4f} rad): "
        if not self.collision_free:
            return head + "in collision"
        low = "complete cage (no escape at any energy)" if self.complete else f"lower bound {self.lower:.6g}"
        up = "no escape path found" if self.upper is None else \
            f"upper bound {self.upper:.6g} (escape path of {len(self.path)} poses)"
        return head + low + "; " + up

    def plot(self, path: Optional[str] = None, frames: int = 12, **options: Any) -> Any:
        """The gripper, the part along the escape path, and the bounds (options of
        :func:`ebcage.plotting.plot_escape_path`: ``size``, ``dpi``, ``unit``).
        """
        from .plotting import plot_escape_path
        return plot_escape_path(self, path=path, frames=frames, **options)

    def animate(self, path: Union[str, Path], frames: int = 60, fps: int = 15) -> None:
        """Animated GIF of the part moving along the escape path."""
        from .plotting import animate_escape_path
        animate_escape_path(self, path, frames=frames, fps=fps)


def analyze(scene: Scene, pose: Sequence[float], options: Optional[ComplexOptions] = None, *,
            upper: bool = True, time_limit: Optional[float] = 60.0,
            resolution: Union[None, float, Sequence[float]] = None,
            cage_complex: Optional["CageComplex"] = None, progress: Optional[Progress] = None,
            **overrides: Any) -> Analysis:
    """Certified lower bound and explicit upper bound on the escape energy of ``pose``.

    The lower bound is the level at which the pose's tetrahedron first joins the outside
    in the dual union-find, minus P(pose): no bisection.  The upper
    bound is the highest potential along a certified escape path (:func:`escape_path`)
    minus P(pose).

    Parameters
    ----------
    scene : Scene
    pose : (x, y, theta)
    options : ComplexOptions, optional
        As for :func:`ebcage.synthesize`, with the same keyword overrides (the lower bound
        from the same samples and seed is at least the energy that synthesis reports at its
        own poses).
    upper : bool
        Also search an escape path.
    time_limit, resolution
        Budget and first lattice of the escape-path search (:func:`~ebcage.escape.escape_path`):
        the route along the free slices, refined until the upper bound is within 10 % of the
        lower one (through fine zones at the gates nearest the angles where the lower bound's
        escape is decided, if needed); if it is not, lattices along the gripper's edges, one
        finer lattice and the OMPL planner, within the budget.  ``time_limit=None``: no clock,
        counts only (no OMPL), the same result on any machine.
    cage_complex : CageComplex, optional
        Reuse an already built complex (its parameters then apply).

    Examples
    --------
    >>> import ebcage
    >>> from ebcage.library.scenes import cup_escape_energy
    >>> cup = ebcage.library.scenes.load("cup")
    >>> a = ebcage.analyze(cup, (0.0, 0.0498, 0.0), samples=50_000)
    >>> bool(a.lower <= cup_escape_energy(cup, 0.06, 0.0498) <= a.upper)   # the exact u* there
    True
    """
    check_instance(scene, "scene", Scene, "an ebcage.Scene")
    q = check_pose(pose)
    check_bool(upper, "upper")
    if cage_complex is not None:
        check_instance(cage_complex, "cage_complex", CageComplex, "a CageComplex")
    opts = ComplexOptions.merge(options, overrides)
    threads = opts.threads
    timings: Dict[str, float] = {}
    t0 = time.perf_counter()
    free = bool(scene.collision_free(q[None, :], threads)[0])
    if not free:
        return Analysis(scene, q, False, None, None, np.zeros((0, 3)), {"total": time.perf_counter() - t0})
    cc = cage_complex or CageComplex(scene, opts, progress=progress)
    lower = cc.escape_lower_bound(q, scene, opts.filtration)
    timings["lower"] = time.perf_counter() - t0
    esc = None
    up, path = None, np.zeros((0, 3))
    if upper:
        t1 = time.perf_counter()
        esc = escape_path(scene, q, time_limit=time_limit, resolution=resolution, threads=threads,
                          good_enough=_good_enough(lower), refinements=1, planner=_planner(lower, time_limit),
                          lower=lower,
                          focus=_decisive_angles(cc, scene, q) if math.isfinite(lower) else None)
        timings["upper"] = time.perf_counter() - t1
        if esc.found:
            up, path = esc.upper, esc.path
            _check_bracket(lower, up, q)
    timings["total"] = time.perf_counter() - t0
    return Analysis(scene, q, True, lower, up, path, timings, esc)


#: An upper bound within this factor of the certified lower bound ends the escape-path search
#: early (a bracket of 10 %); otherwise finer lattices are tried within the time limit.
GOOD_ENOUGH = 1.0 / 0.9


def _decisive_angles(cc: CageComplex, scene: Scene, pose: np.ndarray) -> Optional[np.ndarray]:
    """The middle angles of the slabs where the slices' lower bound at ``pose`` is decided (None
    without slices): where the escape path's gates are refined.
    """
    graph = cc.slice_graph(scene, pose[None])
    if graph is None:
        return None
    angles = graph.decisive_angles(pose)
    return angles if len(angles) else None


def _good_enough(lower: float) -> Optional[float]:
    return lower * GOOD_ENOUGH if math.isfinite(lower) and lower > 0 else None


def _planner(lower: float, time_limit: Optional[float] = 60.0) -> str:
    """A complete cage has no escape: the lattices' exhaustive search is the cross-check (the
    planner would only spend the time limit failing).  Without a clock, the deterministic
    searches only (OMPL's budget is its time).
    """
    return "lattice" if math.isinf(lower) else "auto" if time_limit is not None else "deterministic"


def _check_bracket(lower: float, upper: Optional[float], pose: Any) -> None:
    """A certified escape path below the certified lower bound (or from a complete cage)
    would break the bound's promise (``upper`` None: no path, nothing to check).
    """
    if upper is not None and upper < lower - SOUNDNESS_RTOL * max(1.0, abs(upper)):
        what = "a complete cage" if math.isinf(lower) else f"lower bound {lower}"
        raise SoundnessError(f"{what} at pose {list(map(float, pose))} is above the escape path's upper "
                             f"bound {upper}")


def add_upper_bounds(result: Result, time_limit: float = 60.0,
                     progress: Optional[Callable[[int, int], None]] = None) -> None:
    """Search an explicit escape path from every cage of ``result``.

    Sets ``cage.upper`` (None when no path was found within ``time_limit`` seconds per cage)
    and ``cage.path_length``, and ``result.timings["upper_bound"]``.  ``progress(done, total)``
    is called after each cage.

    Raises
    ------
    SoundnessError
        If a path's highest potential is below a cage's certified lower bound.
    """
    t0 = time.perf_counter()
    for i, c in enumerate(result.cages):
        esc = escape_path(result.scene, c.pose, time_limit=time_limit, good_enough=_good_enough(c.energy),
                          refinements=1, planner=_planner(c.energy), lower=c.energy)
        c.upper, c.path_length = (esc.upper if esc.found else None), len(esc.path)
        if esc.found:
            _check_bracket(c.energy, esc.upper, c.pose)
        if progress is not None:
            progress(i + 1, len(result.cages))
    result.timings["upper_bound"] = time.perf_counter() - t0
