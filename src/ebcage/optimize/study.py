"""Gripper design optimisation on certified energies, with Optuna.

A :class:`Problem` names a parametric gripper (library or :func:`~ebcage.optimize.space.register_gripper`),
the ranges of the parameters searched, the parts, the potential and push directions, and the
objective:

* ``objective="energy"``: the certified energy of the best cage (push potential: the best
  push-reachable cage), per part and push direction;
* ``objective="success"``: the probability that a noisy initial pose about ``nominal`` is in a
  cage of certified energy >= ``threshold`` (:func:`~ebcage.optimize.robustness.success_probability`);

aggregated over parts x directions by ``aggregate="worst"`` (minimum) or ``"mean"``, after
averaging each case over ``seeds`` complexes (seeds ``seed, seed + 1, ...``, the same for every
design: common random numbers).  A complete cage scores ``inf`` (Optuna ranks it above every
finite value).
Constraints: ``min_gap`` (narrowest gap between two gripper polygons), ``max_opening`` (widest),
``reachable`` (every case has a cage, push-reachable with a push potential); a design that
violates a geometric constraint is not evaluated and scores 0.

:func:`run_study` drives an Optuna study (TPE by default, seeded; ``"random"``, ``"grid"``)
by ask and tell, running the evaluations on an executor (``jobs`` local processes, or any
``concurrent.futures.Executor`` such as the Dask one of :func:`ebcage.batch.run.dask_executor`),
and resumes a study kept in an Optuna storage (``sqlite:///study.db``) under its name.
"""

from __future__ import annotations

import contextlib
import json
import math
import time
import warnings
from concurrent.futures import FIRST_COMPLETED, Executor, wait
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .._checks import check_choice, check_int, check_number, did_you_mean, need_extra
from .._workers import process_pool
from ..errors import ParameterError
from ..scene import Scene
from ..synthesis.pipeline import CageComplex
from .robustness import DEFAULT_SIGMA, success_probability
from .space import Range, build_gripper, default_ranges, gap_and_opening, gripper_function, gripper_spec

__all__ = ["Problem", "StudyResult", "evaluate", "run_study", "SAMPLERS", "OBJECTIVES", "AGGREGATES"]

#: How a study of another problem asks for a new name: the API's ``study_name`` (the command line
#: says ``--study-name`` instead, see :func:`ebcage.cli.in_flags`).
OTHER_STUDY = "use another study_name"

SAMPLERS = ("tpe", "random", "grid")
OBJECTIVES = ("energy", "success")
AGGREGATES = ("worst", "mean")


@dataclass
class Problem:
    """What to optimise; see the module docstring.  ``ranges`` default to
    :func:`~ebcage.optimize.space.default_ranges` of every parameter not in ``fixed``.

    Examples
    --------
    >>> p = Problem("parallel-jaw", {"opening": (0.11, 0.16)}, parts=["hex"], samples=5_000)
    >>> p.ranges["opening"].high, p.objective, p.aggregate
    (0.16, 'energy', 'worst')
    """

    gripper: str = "parallel-jaw"
    ranges: Optional[Dict[str, Any]] = None
    parts: Sequence[str] = ("hex",)
    potential: str = "push:direction=0,1"
    fixed: Dict[str, float] = field(default_factory=dict)
    directions: Sequence[float] = (0.0,)
    objective: str = "energy"
    aggregate: str = "worst"
    threshold: float = 0.0
    samples: int = 20_000
    seeds: int = 1
    seed: int = 0
    sigma: Sequence[float] = DEFAULT_SIGMA
    poses: int = 2_000
    nominal: Sequence[float] = (0.0, 0.0, 0.0)
    min_gap: Optional[float] = None
    max_opening: Optional[float] = None
    reachable: bool = False
    options: Dict[str, Any] = field(default_factory=dict)
    function: Optional[Callable[..., Any]] = field(default=None, repr=False)

    def __post_init__(self) -> None:
        fn = gripper_function(self.gripper)
        from ..library import GRIPPERS
        if self.gripper not in GRIPPERS:
            self.function = fn  # shipped with the problem: a worker process has no registry
        raw = default_ranges(self.gripper) if self.ranges is None else self.ranges
        if self.ranges is None:
            raw = {k: v for k, v in raw.items() if k not in self.fixed}
        self.ranges = {k: v if isinstance(v, Range) else Range(float(v[0]), float(v[1])) for k, v in raw.items()}
        if not self.ranges:
            raise ParameterError("nothing to optimise: no parameter ranges")
        overlap = set(self.ranges) & set(self.fixed)
        if overlap:
            raise ParameterError(f"parameter(s) {sorted(overlap)} are both searched and fixed")
        import inspect
        known = [p.name for p in fn.params] if hasattr(fn, "params") else list(inspect.signature(fn).parameters)
        for name in [*self.ranges, *self.fixed]:
            if name not in known:
                raise ParameterError(f"gripper {self.gripper!r} has no parameter {name!r}; parameters: "
                                     f"{', '.join(known)}{did_you_mean(name, known)}")
        if isinstance(self.parts, str):
            self.parts = [self.parts]
        if not self.parts:
            raise ParameterError("parts is empty")
        self.parts = list(self.parts)
        from ..library import parse_potential_spec
        for part in self.parts:  # a bad spec or file fails here, not in every trial
            if not isinstance(part, str):
                raise ParameterError(f"parts must be library specs or files with options, got {part!r}")
            parse_potential_spec(self.potential, object_mass=_part(part).mass)
        self.directions = [check_number(d, "directions", minimum=-180.0, maximum=180.0) for d in self.directions]
        check_choice(self.objective, "objective", OBJECTIVES)
        check_choice(self.aggregate, "aggregate", AGGREGATES)
        self.threshold = check_number(self.threshold, "threshold", nonnegative=True)
        self.samples = check_int(self.samples, "samples", 100)
        self.seeds = check_int(self.seeds, "seeds", 1, 100)
        self.seed = check_int(self.seed, "seed", 0)
        self.poses = check_int(self.poses, "poses", 1)
        for k in ("min_gap", "max_opening"):
            if getattr(self, k) is not None:
                setattr(self, k, check_number(getattr(self, k), k, positive=True))

    def scene(self, part: str, params: Dict[str, Any], direction: float = 0.0) -> Scene:
        """The scene of ``part`` in the design ``params`` (push direction turned by ``direction`` degrees)."""
        from ..importing import PlanarGripper, scene_from_parts
        from ..library import parse_potential_spec
        planar = _part(part)
        pot = parse_potential_spec(self.potential, object_mass=planar.mass)
        if pot.kind == "push" and direction:
            pot = pot.rotated(math.radians(direction))
        grip = build_gripper(self.gripper, {**self.fixed, **params}, self.function)
        spec = gripper_spec(self.gripper, {**self.fixed, **params})
        gripper = PlanarGripper([(np.asarray(g, float), ()) for g in grip], source={"library": spec})
        return scene_from_parts(planar, gripper, pot, name=f"{part} in {spec}")

    def key(self) -> Dict[str, Any]:
        """The problem as JSON-able data: a resumed study must be of the same problem."""
        d = {k: v for k, v in asdict(self).items() if k != "function"}
        d["ranges"] = {k: asdict(v) for k, v in self.ranges.items()}  # type: ignore[union-attr]
        d["parts"], d["directions"] = list(self.parts), list(self.directions)
        d["sigma"], d["nominal"] = [float(v) for v in self.sigma], [float(v) for v in self.nominal]
        return json.loads(json.dumps(d, sort_keys=True))


@lru_cache(maxsize=64)
def _part(spec: str) -> Any:
    """The planar part of a library spec, a file with options or a scene file (read once per
    process: every trial of a study uses the same parts).
    """
    from ..importing import load_part
    return load_part(spec)


def evaluate(problem: Problem, params: Dict[str, Any], threads: int = 0) -> Dict[str, Any]:
    """Objective, constraint values and per-case details of one design (runs in a worker).

    ``constraints`` are Optuna's (feasible when all are <= 0): min_gap - gap,
    opening - max_opening, and the number of cases without a (reachable) cage.
    """
    from ..pushing import push_sweep
    t0 = time.perf_counter()
    full = {**problem.fixed, **params}
    polys = build_gripper(problem.gripper, full, problem.function)
    gap, opening = gap_and_opening(polys)
    geometric = []
    if problem.min_gap is not None:
        geometric.append(problem.min_gap - gap)
    if problem.max_opening is not None:
        geometric.append(opening - problem.max_opening)
    out: Dict[str, Any] = {"gap": gap if math.isfinite(gap) else None, "opening": opening,
                           "spec": gripper_spec(problem.gripper, full)}
    if any(c > 0 for c in geometric):
        out.update(value=0.0, feasible=False, constraints=geometric + ([0.0] if problem.reachable else []),
                   cases=[], seconds=time.perf_counter() - t0)
        return out
    cases = []
    opts = dict(problem.options)
    opts.setdefault("threads", threads)
    for part in problem.parts:
        base = problem.scene(part, params)
        for k in range(problem.seeds):
            cc = CageComplex(base, samples=problem.samples, seed=problem.seed + k, **opts)
            for d in problem.directions:
                scene = problem.scene(part, params, d) if d else base
                row: Dict[str, Any] = {"part": part, "direction": d, "seed": problem.seed + k}
                if problem.objective == "success":
                    g = success_probability(scene, problem.nominal, problem.sigma, problem.threshold, problem.poses,
                                            problem.seed + k, cage_complex=cc)
                    row.update(value=g.probability, reached=g.successes > 0, ci=list(g.interval))
                else:
                    if scene.potential.kind == "push":
                        res = push_sweep(scene, 1, 0.0, cage_complex=cc, threshold=problem.threshold)
                    else:
                        res = cc.cages(scene, threshold=problem.threshold)
                    best = res.best
                    energy = 0.0 if best is None else float(best.energy)
                    row.update(value=energy,
                               energy=None if math.isinf(energy) else energy, complete=math.isinf(energy),
                               reached=best is not None,
                               pose=None if best is None else [float(v) for v in best.pose])
                cases.append(row)
    # each case (part, direction) averaged over the seeds, then the worst or the mean case
    per_case: Dict[Tuple[str, float], List[float]] = {}
    for r in cases:
        per_case.setdefault((r["part"], r["direction"]), []).append(r["value"])
    means = [float(np.mean(v)) for v in per_case.values()]
    value = min(means) if problem.aggregate == "worst" else float(np.mean(means))
    unreached = sum(1 for key in per_case if not any(r["reached"] for r in cases
                                                      if (r["part"], r["direction"]) == key))
    constraints = geometric + ([float(unreached)] if problem.reachable else [])
    out.update(value=value, feasible=all(c <= 0 for c in constraints), constraints=constraints or [0.0],
               cases=cases, seconds=time.perf_counter() - t0)
    return out


def _constraints(trial: Any) -> Sequence[float]:
    return trial.user_attrs.get("constraints", [0.0])


def _optuna() -> Any:
    optuna = need_extra("optuna", "optimize", "design optimisation", package="Optuna")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def _distributions(problem: Problem) -> Dict[str, Any]:
    optuna = _optuna()
    out = {}
    for k, r in problem.ranges.items():  # type: ignore[union-attr]
        if r.integer:
            out[k] = optuna.distributions.IntDistribution(int(r.low), int(r.high), log=r.log,
                                                          step=int(r.step or 1))
        else:
            out[k] = optuna.distributions.FloatDistribution(r.low, r.high, log=r.log, step=r.step)
    return out


def _sampler(kind: str, problem: Problem, seed: int, trials: int, grid_points: int) -> Any:
    optuna = _optuna()
    if kind == "tpe":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # multivariate TPE is marked experimental
            return optuna.samplers.TPESampler(seed=seed, multivariate=True, constraints_func=_constraints,
                                              n_startup_trials=max(3, min(10, trials // 3)))
    # grid: a seeded sampler for the record, the grid points themselves are enqueued (_grid_points)
    return optuna.samplers.RandomSampler(seed=seed)


def _grid_points(problem: Problem, grid_points: int, seed: int) -> List[Dict[str, Any]]:
    """Every point of the grid, in a seeded random order (a sweep whose best-so-far curve does
    not depend on which corner it starts from).  Optuna's GridSampler stops the study from its
    callback, which ask-and-tell cannot use; enqueued trials run the same points.
    """
    import itertools
    names = list(problem.ranges)  # type: ignore[arg-type]
    axes = [problem.ranges[k].grid(grid_points) for k in names]  # type: ignore[index]
    points = [dict(zip(names, combo)) for combo in itertools.product(*axes)]
    order = np.random.default_rng(seed).permutation(len(points))
    return [points[i] for i in order]


@dataclass
class StudyResult:
    """A finished (or resumed) study: the best feasible design and every trial."""

    problem: Problem
    study: Any = field(repr=False)
    best_params: Optional[Dict[str, Any]]
    best_value: Optional[float]
    best: Optional[Dict[str, Any]]
    evaluated: int
    seconds: float

    @property
    def best_spec(self) -> Optional[str]:
        """The best design as a gripper spec (``NAME:key=value,...``), ``None`` before any feasible trial."""
        p = self.problem
        return None if self.best_params is None else gripper_spec(p.gripper, {**p.fixed, **self.best_params})

    def rows(self) -> List[Dict[str, Any]]:
        """One row per trial: number, state, value, parameters, gap, opening, feasible, seconds."""
        out = []
        for t in self.study.trials:
            r: Dict[str, Any] = {"trial": t.number, "state": t.state.name, "value": t.value}
            r.update({f"param_{k}": v for k, v in t.params.items()})
            for k in ("feasible", "gap", "opening", "seconds", "spec", "error"):
                r[k] = t.user_attrs.get(k)
            out.append(r)
        return out

    def table(self) -> Any:
        """The trials as a pandas DataFrame."""
        return need_extra("pandas", "batch", "the trials table").DataFrame(self.rows())

    def history(self) -> Tuple[np.ndarray, np.ndarray]:
        """Objective per finished trial in order (0 where infeasible or failed) and the best so far."""
        vals = np.array([(r["value"] if r["state"] == "COMPLETE" and r["feasible"] else 0.0) or 0.0
                         for r in self.rows() if r["state"] in ("COMPLETE", "FAIL")], float)
        return vals, np.maximum.accumulate(vals) if len(vals) else vals

    def importances(self) -> Dict[str, float]:
        """Parameter importances (``optuna.importance``; empty with fewer than 2 parameters or trials)."""
        optuna = _optuna()
        done = [t for t in self.study.trials if t.state.name == "COMPLETE"]
        if len(self.problem.ranges) < 2 or len(done) < 4:  # type: ignore[arg-type]
            return {}
        try:
            return dict(optuna.importance.get_param_importances(self.study))
        except (RuntimeError, ValueError):  # e.g. every trial with the same value
            return {}

    def summary(self) -> str:
        """A few lines: the trials run, the best design and its objective."""
        head = f"{self.problem.gripper}: {len(self.study.trials)} trial(s), {self.evaluated} evaluated now " \
               f"in {self.seconds:.1f} s"
        if self.best_params is None:
            return head + "; no feasible design"
        return head + f"; best {self.best_value:.6g} at {self.best_spec}"


def _best(study: Any) -> Tuple[Optional[Dict[str, Any]], Optional[float], Optional[Dict[str, Any]]]:
    done = [t for t in study.trials if t.state.name == "COMPLETE" and t.user_attrs.get("feasible")]
    if not done:
        return None, None, None
    t = max(done, key=lambda t: (t.value, -t.number))
    return dict(t.params), float(t.value), {"trial": t.number, **{k: t.user_attrs.get(k) for k in
                                                                  ("cases", "gap", "opening", "spec")}}


def run_study(problem: Problem, trials: int = 50, *, sampler: str = "tpe", seed: int = 0,
              storage: Optional[str] = None, study_name: Optional[str] = None,
              executor: Optional[Executor] = None, jobs: int = 1, threads: int = 0, grid_points: int = 5,
              progress: Optional[Callable[[int, int, Optional[float]], None]] = None) -> StudyResult:
    """Maximise ``problem``'s objective until the study holds ``trials`` finished trials.

    Parameters
    ----------
    problem : Problem
    trials : int
        Finished trials the study should hold (a resumed study runs only the rest); a grid
        study stops at its grid's size.
    sampler : {"tpe", "random", "grid"}
        Optuna sampler, seeded with ``seed`` (``grid``: ``grid_points`` values per parameter,
        or the parameter's step lattice when coarser).
    storage, study_name : str, optional
        Optuna storage URL (e.g. ``sqlite:///study.db``) and study name: an existing study of
        that name is resumed (it must be of the same problem).
    executor : concurrent.futures.Executor, optional
        Where evaluations run (e.g. a Dask client's ``get_executor()``); default ``jobs`` local
        processes, or in this process when ``jobs`` is 1.
    jobs : int
        Evaluations in flight at once.  With 1 the study is deterministic per ``seed``.
    threads : int
        Core threads per evaluation (0: all cores).
    progress : callable, optional
        ``progress(done, total, best_value)`` after each finished trial.

    Returns
    -------
    StudyResult
    """
    optuna = _optuna()
    trials = check_int(trials, "trials", 1, 1_000_000)
    jobs = check_int(jobs, "jobs", 1, 4096)
    seed = check_int(seed, "seed", 0)
    check_choice(sampler, "sampler", SAMPLERS)
    grid_points = check_int(grid_points, "grid_points", 2, 1000)
    t0 = time.perf_counter()
    key = problem.key()
    try:
        study = optuna.create_study(direction="maximize", storage=storage, study_name=study_name,
                                    sampler=_sampler(sampler, problem, seed, trials, grid_points),
                                    load_if_exists=True)
    except Exception as e:  # a bad URL: SQLAlchemy's and Optuna's own errors
        raise ParameterError(f"storage {storage!r}: {type(e).__name__}: {str(e).splitlines()[0]}") from None
    old = study.user_attrs.get("problem")
    if old is not None and old != key:
        raise ParameterError(f"study {study.study_name!r} in {storage} was made for another problem "
                             f"(gripper, ranges, parts or objective differ); {OTHER_STUDY}")
    study.set_user_attr("problem", key)
    study.set_user_attr("sampler", sampler)
    finished = sum(1 for t in study.trials if t.state.name in ("COMPLETE", "FAIL"))
    todo = trials - finished
    if sampler == "grid":
        seen = [t.params for t in study.trials if t.state.name in ("COMPLETE", "FAIL")]
        left = [q for q in _grid_points(problem, grid_points, seed) if q not in seen]
        todo = min(todo, len(left))
        for q in left[:todo]:
            study.enqueue_trial(q, skip_if_exists=True)
    dists = _distributions(problem)
    workers = contextlib.ExitStack()  # a pool of our own ends with the trials (at once if they raise)
    if executor is None and jobs > 1:
        executor = workers.enter_context(process_pool(jobs))
    parallel = jobs if executor is not None else 1
    evaluated = 0

    def tell(trial: Any, outcome: Optional[Dict[str, Any]], error: Optional[BaseException]) -> None:
        nonlocal finished, evaluated
        if error is not None or outcome is None:
            trial.set_user_attr("error", f"{type(error).__name__}: {error}")
            n = (problem.min_gap is not None) + (problem.max_opening is not None) + bool(problem.reachable)
            trial.set_user_attr("constraints", [1.0] * max(1, n))   # as many as a finished trial's
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
        else:
            for k in ("feasible", "gap", "opening", "seconds", "spec", "constraints", "cases"):
                trial.set_user_attr(k, outcome[k])
            study.tell(trial, outcome["value"])
        finished += 1
        evaluated += 1
        if progress:
            progress(finished, trials, _best(study)[1])

    with workers:
        if executor is None:
            for _ in range(max(0, todo)):
                t = study.ask(dists)
                try:
                    out, err = evaluate(problem, t.params, threads), None
                except Exception as e:  # a design the generator rejects, or a run that fails
                    out, err = None, e
                tell(t, out, err)
        else:
            pending: Dict[Any, Any] = {}
            asked = 0
            while asked < todo or pending:
                while len(pending) < parallel and asked < todo:
                    t = study.ask(dists)
                    pending[executor.submit(evaluate, problem, t.params, threads)] = t
                    asked += 1
                done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
                for f in sorted(done, key=lambda f: pending[f].number):
                    t = pending.pop(f)
                    failure = f.exception()
                    tell(t, None if failure else f.result(), failure)
    params, value, best = _best(study)
    return StudyResult(problem=problem, study=study, best_params=params, best_value=value, best=best,
                       evaluated=evaluated, seconds=time.perf_counter() - t0)
