"""Anytime synthesis: refine the complex until the best cage's bounds are within a target gap.

:func:`synthesize_to_gap` builds the complex, takes the best cage, brackets its escape energy
between the certified lower bound and an escape path's upper bound, and while the relative gap
``(upper - lower) / upper`` is above the target, adds a refinement round that doubles the
samples drawn (:meth:`~ebcage.synthesis.CageComplex.refine_round`), up to a sample budget or a
time limit.  Every round is recorded in ``Result.history``; ``Result.anytime`` says which stop
ended the run.

Examples
--------
A part in a closed ring is a complete cage (no escape at any energy): the gap is 0 at once.

>>> from ebcage.library import scenes
>>> res = synthesize_to_gap(scenes.load("ring"), samples=20_000, seed=0, target_gap=0.1)
>>> res.anytime["stopped_by"], res.anytime["gap"], [row["samples"] for row in res.history]
('complete', 0.0, [20000])
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Dict, Optional, Tuple

from ._checks import check_choice, check_int, check_number, numbers_text
from .errors import ParameterError, SoundnessError
from .escape.search import PLANNERS, escape_path
from .options import MAX_SAMPLES, ComplexOptions
from .results import Cage, Result
from .scene import Scene
from .synthesis.pipeline import CageComplex, Progress
from .tolerances import SOUNDNESS_RTOL

__all__ = ["synthesize_to_gap", "STOPS", "DEFAULT_GROWTH"]

#: What can end an anytime run (``Result.anytime["stopped_by"]``).
STOPS = ("target_gap", "complete", "time_limit", "max_samples", "memory")
#: The default sample budget, as a multiple of the first pass (five doublings).
DEFAULT_GROWTH = 32


def _gap(lower: Optional[float], upper: Optional[float]) -> Optional[float]:
    """(upper - lower) / upper; 0 for a complete cage; None when either bound is missing."""
    if lower is None:
        return None
    if math.isinf(lower):
        return 0.0
    if upper is None or upper <= 0:
        return None
    return max(0.0, (upper - lower) / upper)


def synthesize_to_gap(scene: Scene, options: Optional[ComplexOptions] = None, *, target_gap: float,
                      time_limit: Optional[float] = None, max_samples: Optional[int] = None,
                      threshold: float = 0.0, top: Optional[int] = None, escape_time_limit: float = 30.0,
                      escape_planner: str = "deterministic", progress: Optional[Progress] = None,
                      on_round: Optional[Callable[[Dict[str, Any]], None]] = None, **overrides: Any) -> Result:
    """Synthesise cages, refining until the best cage's bounds are within ``target_gap``.

    The first pass draws ``options.samples`` (its own ``refine`` rounds included); each
    further round draws as many again (the total doubles, the last round is cut to the budget),
    mostly around the walls of the best cages, and rebuilds.  After every pass the best cage's
    escape path is searched (:func:`~ebcage.escape.escape_path`, stopping once it is within
    the target).  The loop ends at the first of:

    - ``"target_gap"``: ``(upper - lower) / upper <= target_gap`` for the best cage;
    - ``"complete"``: the best cage is complete (no escape at any energy: nothing to refine);
    - ``"max_samples"``: the budget is spent;
    - ``"memory"``: even an eighth of a doubling would exceed ``max_memory`` (a round that
      does not fit is halved first);
    - ``"time_limit"``: the next round (predicted from the last one) would end after
      ``time_limit`` seconds.

    With no cage, or a best cage without an escape path found, the gap is unknown and the loop
    keeps refining (more samples can only raise the certified bounds) until the budget or the
    time ends.  The rounds depend only on the scene, the options (seed included), the target
    and the budget: the same seed gives the same rounds and the same result, unless the time
    limit (the one stop that depends on the machine's speed), an escape search cut short by
    ``escape_time_limit`` (or made by OMPL, see ``escape_planner``), or the memory limit (by
    default 75 % of the machine's memory) intervenes.

    Parameters
    ----------
    scene : Scene
    options : ComplexOptions, optional
        As for :func:`~ebcage.synthesize`, with the same keyword overrides; ``samples`` is the
        first pass.
    target_gap : float
        The relative gap to reach, in (0, 1).
    time_limit : float, optional
        Seconds for the whole run (default: none).
    max_samples : int, optional
        Samples drawn in total at most (default 32 times ``samples``, at most 50 million).
    threshold, top
        As for :func:`~ebcage.synthesize`.
    escape_time_limit : float
        Seconds per escape-path search (also cut to the time left).
    escape_planner : {"deterministic", "slices", "lattice", "auto", "ompl"}
        The escape-path search (:func:`~ebcage.escape.escape_path`'s ``planner``): the free
        slices' route, then the lattices (default: deterministic, so the rounds are too), one
        of them alone, or with OMPL's planner after them (``"auto"``: its result depends on the
        time it gets, so the round that reaches the target may vary between runs).
    progress : callable, optional
        ``progress(stage, seconds)`` after each stage of each build.
    on_round : callable, optional
        ``on_round(row)`` after each pass with its history row.

    Returns
    -------
    Result
        The cages of the last pass (the best one with its ``upper``), ``history`` (one row per
        pass) and ``anytime`` (target, limits, ``stopped_by``, the final ``gap``, ``rounds``).

    Raises
    ------
    ParameterError
        For a target outside (0, 1), a time limit or escape time limit that is not positive,
        or a budget below ``samples``.
    SoundnessError
        If an escape path's energy is below a certified lower bound.
    """
    opts = ComplexOptions.merge(options, overrides)
    g = check_number(target_gap, "target_gap", positive=True)
    if not g < 1:
        raise ParameterError(f"target_gap must be in (0, 1), got {g}")
    if time_limit is not None:
        time_limit = check_number(time_limit, "time_limit", positive=True)
    escape_time_limit = check_number(escape_time_limit, "escape_time_limit", positive=True)
    escape_planner = check_choice(escape_planner, "escape_planner", PLANNERS)
    budget = min(MAX_SAMPLES, DEFAULT_GROWTH * opts.samples) if max_samples is None else \
        check_int(max_samples, "max_samples", opts.samples, MAX_SAMPLES)
    for name, f in (("progress", progress), ("on_round", on_round)):
        if f is not None and not callable(f):
            raise ParameterError(f"{name} must be callable, got {type(f).__name__}")
    t0 = time.perf_counter()

    def left() -> float:
        return math.inf if time_limit is None else time_limit - (time.perf_counter() - t0)

    memory = opts.memory_limit
    cc = CageComplex(scene, opts, progress=progress)
    bracket = _Bracket(scene, cc, g, escape_time_limit, escape_planner, opts.threads, left, t0)
    res = cc.cages(threshold=threshold, top=top)
    # the first pass's own refinement rounds (options.refine), then one row per pass of the loop;
    # the last of those rows is the first pass's final state, which gets its upper bound here
    history = res.history[:-1]
    row = bracket(res)
    history.append(row)
    if on_round:
        on_round(row)
    last_build = cc.timings["build"]
    while True:
        stop, n = _next_round(cc, row, g, budget, memory, last_build, left)
        if stop is not None:
            break
        cc.refine_round(n, progress)
        last_build = cc.timings["last_round"]
        res = cc.cages(threshold=threshold, top=top)
        row = bracket(res)
        history.append(row)
        if on_round:
            on_round(row)
    # Soundness: every row's lower bound is certified for the complex of its own round (a round
    # only adds samples, and each pass's energies are certified lower bounds of their poses), so
    # any of them, and the best over rounds, is a sound claim; the cages returned are those of
    # the last pass, certified at the final complex.
    res.history = history
    res.anytime = {"target_gap": g, "time_limit": time_limit, "max_samples": budget, "stopped_by": stop,
                   "gap": row["gap"], "rounds": len(history) - 1}
    res.timings["upper_bound"] = bracket.search_seconds
    res.timings["total"] = time.perf_counter() - t0
    return res


class _Bracket:
    """The history row of a pass: the best cage's bounds, its escape path searched once per pose
    (the upper bound depends on the pose only) while time is left.
    """

    def __init__(self, scene: Scene, cc: CageComplex, target_gap: float, escape_time_limit: float, planner: str,
                 threads: int, left: Callable[[], float], t0: float):
        self.scene, self.cc, self.g, self.threads = scene, cc, target_gap, threads
        self.escape_time_limit, self.planner, self.left, self.t0 = escape_time_limit, planner, left, t0
        self.uppers: Dict[Tuple[float, ...], Tuple[Optional[float], int]] = {}
        self.search_seconds = 0.0

    def _search(self, best: Cage, key: Tuple[float, ...]) -> None:
        t1 = time.perf_counter()
        # stop refining the route once the path alone reaches the target
        esc = escape_path(self.scene, best.pose, time_limit=min(self.escape_time_limit, self.left()),
                          good_enough=best.energy / (1.0 - self.g), threads=self.threads, refinements=1,
                          planner=self.planner)
        self.search_seconds += time.perf_counter() - t1
        slack = SOUNDNESS_RTOL * max(1.0, abs(best.energy))
        if esc.found and esc.upper is not None and esc.upper < best.energy - slack:
            raise SoundnessError(f"lower bound {best.energy} of the cage at {numbers_text(key)} is above the "
                                 f"escape path's {esc.upper}")
        self.uppers[key] = (esc.upper if esc.found else None, len(esc.path))

    def __call__(self, res: Result) -> Dict[str, Any]:
        best, cc = res.best, self.cc
        lower = None if best is None else best.energy
        upper = None
        if best is not None and not best.complete:
            key = tuple(float(v) for v in best.pose)
            if key not in self.uppers and self.left() > 0:
                self._search(best, key)
            if key in self.uppers:  # not searched when the time was up
                best.upper, best.path_length = self.uppers[key]
                upper = best.upper
        return {"round": len(cc.refinement), "samples": cc.samples, "colliding": cc.colliding, "lower": lower,
                "upper": upper, "gap": _gap(lower, upper), "seconds": time.perf_counter() - self.t0,
                "pose": None if best is None else best.pose.copy()}


def _next_round(cc: CageComplex, row: Dict[str, Any], g: float, budget: int, memory: float, last_build: float,
                left: Callable[[], float]) -> Tuple[Optional[str], int]:
    """What ends the run after the pass of ``row`` (one of :data:`STOPS`), or None and the samples
    of the next round.
    """
    if row["lower"] is not None and math.isinf(row["lower"]):
        return "complete", 0
    if row["gap"] is not None and row["gap"] <= g:
        return "target_gap", 0
    n = min(cc.samples, budget - cc.samples)
    if n <= 0:
        return "max_samples", 0

    # a round that would not fit in memory is halved, down to an eighth of a doubling (the
    # estimate is refine_round's own check, which would refuse the round)
    def fits(k: int) -> bool:
        return cc.round_memory(k).total <= memory
    while not fits(n) and n >= 2 * max(1, cc.samples // 8):
        n //= 2
    if not fits(n):
        return "memory", 0
    # a round rebuilds from all colliding samples, and its draws nearly all collide: its time
    # grows with the colliding samples it will have
    predicted = last_build * (cc.colliding + n) / max(1, cc.colliding)
    if predicted > left():
        return "time_limit", 0
    return None, n
