"""``ebcage optimize``: gripper design optimisation on certified energies (Optuna)."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import sys
from pathlib import Path
from typing import Any, Dict, List

from .._files import is_file
from ..errors import ParameterError
from ..optimize.robustness import DEFAULT_SIGMA
from ..optimize.space import parse_ranges
from ..optimize.study import AGGREGATES, OBJECTIVES, SAMPLERS, Problem, run_study
from ..optimize.winner import bracket, write_outputs
from ._common import (
    add_connect_timeout_option,
    add_style_option,
    finite_float,
    nonneg_int,
    note_written,
    positive_int,
    positive_options,
)

#: --out is a folder (the output check of every command reads this)
OUTPUT_FOLDERS = ("out",)


def _numbers(text: str, what: str, count: int = 0) -> List[float]:
    try:
        vals = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise ParameterError(f"{what} must be comma-separated numbers, got {text!r}") from None
    if count and len(vals) != count:
        raise ParameterError(f"{what} must be {count} comma-separated numbers, got {text!r}")
    return vals


def _fixed(text: str) -> Dict[str, float]:
    out = {}
    for item in (t.strip() for t in text.split(",") if t.strip()):
        key, sep, value = item.partition("=")
        if not sep:
            raise ParameterError(f"--fixed {item!r}: expected name=value")
        out[key.strip().replace("-", "_")] = _numbers(value, f"--fixed {key}", 1)[0]
    return out


def _load_module(spec: str) -> None:
    """Import a Python module (a name, or a .py file) that registers parametric grippers."""
    if spec.endswith(".py"):
        path = Path(spec)
        if not is_file(path):
            raise ParameterError(f"--register {spec}: no such file")
        mod_spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(mod_spec)  # type: ignore[arg-type]
        sys.modules[path.stem] = module  # so worker processes can unpickle its functions
        mod_spec.loader.exec_module(module)  # type: ignore[union-attr]
    else:
        try:
            importlib.import_module(spec)
        except ImportError as e:
            raise ParameterError(f"--register {spec}: {e}") from None


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("optimize", help="optimise gripper parameters on certified energies (Optuna)",
                       description="Maximise the certified energy of the best cage (worst case or mean over "
                                   "parts and push directions) or the grasp success probability over the "
                                   "parameters of a parametric gripper, with Optuna; evaluations run on local "
                                   "processes or a Dask cluster; the study resumes from its storage.")
    p.add_argument("--gripper", default="parallel-jaw",
                   help="library or registered gripper, or a URDF, xacro or mesh file with options (parallel-jaw)")
    p.add_argument("--param", default=None, metavar="NAME=LO:HI[:STEP],...",
                   help="parameters searched and their ranges (default: every parameter, library ranges)")
    p.add_argument("--fixed", default="", metavar="NAME=V,...", help="gripper parameters held fixed")
    p.add_argument("--part", action="append", default=None, metavar="SPEC",
                   help="a library part, a file with options (part.stl:units=mm) or a scene file "
                        "(its part); repeat for several (default hex)")
    p.add_argument("--potential", default="push:direction=0,1", metavar="SPEC",
                   help="potential spec (push:direction=0,1)")
    p.add_argument("--directions", default="0", metavar="DEG,...",
                   help="push directions, degrees from the nominal (0)")
    p.add_argument("--objective", choices=OBJECTIVES, default="energy",
                   help="energy: best cage's certified energy; success: grasp success probability")
    p.add_argument("--aggregate", choices=AGGREGATES, default="worst", help="over parts x directions (worst)")
    p.add_argument("--threshold", type=finite_float, default=0.0, metavar="U", help="u_t (0)")
    p.add_argument("--sigma", default=",".join(f"{v:g}" for v in DEFAULT_SIGMA), metavar="SX,SY,STH",
                   help="success: pose noise (%(default)s)")
    p.add_argument("--poses", type=positive_int, default=2000, metavar="N", help="success: noisy poses (2000)")
    p.add_argument("--nominal", default="0,0,0", metavar="X,Y,TH", help="success: nominal pose (0,0,0)")
    p.add_argument("--min-gap", type=finite_float, default=None, metavar="G", help="narrowest gripper gap >= G")
    p.add_argument("--max-opening", type=finite_float, default=None, metavar="O", help="widest gripper gap <= O")
    p.add_argument("--reachable", action="store_true", help="every part must have a (push-reachable) cage")
    p.add_argument("--register", action="append", default=[], metavar="MODULE|FILE.py",
                   help="import a module that calls ebcage.optimize.space.register_gripper")
    p.add_argument("--trials", type=positive_int, default=50, metavar="N", help="finished trials wanted (50)")
    p.add_argument("--sampler", choices=SAMPLERS, default="tpe", help="Optuna sampler (tpe)")
    p.add_argument("--grid-points", type=positive_int, default=5, metavar="K", help="grid: values per parameter")
    p.add_argument("--samples", type=positive_int, default=20_000, metavar="N", help="samples per complex (20000)")
    p.add_argument("--seed", type=nonneg_int, default=0, metavar="S", help="sampler and complex seed (0)")
    p.add_argument("--seeds", type=positive_int, default=1, metavar="K", help="complexes averaged per design (1)")
    p.add_argument("--storage", default=None, metavar="URL", help="Optuna storage, e.g. sqlite:///study.db")
    p.add_argument("--study-name", default=None, metavar="NAME", help="study to create or resume")
    p.add_argument("--jobs", type=positive_int, default=1, metavar="J", help="evaluations in parallel (1)")
    p.add_argument("--scheduler", default=None, metavar="ADDR|local",
                   help="run evaluations on this Dask scheduler (tcp://HOST:PORT), or 'local': a Dask "
                        "LocalCluster of --jobs workers (the batch executor)")
    add_connect_timeout_option(p)
    p.add_argument("--threads", type=nonneg_int, default=0, help="core threads per evaluation (0: all)")
    p.add_argument("--out", default=None, metavar="DIR", help="write spec, scene, trials, report and figures")
    p.add_argument("--no-bracket", action="store_true", help="skip upper bounds and simulation of the winner")
    p.add_argument("--ratios", default="0.5,1,2", metavar="R,...", help="bracket: kinetic energy ratios")
    p.add_argument("--sim-trials", type=positive_int, default=20, metavar="N", help="bracket: trials per ratio")
    p.add_argument("--time-limit", type=finite_float, default=20.0, metavar="SEC", help="bracket: path search")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_style_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    for spec in args.register:
        _load_module(spec)
    if args.storage is not None and args.study_name is None:
        raise ParameterError("--storage needs --study-name (the study to create or resume)")
    problem = Problem(args.gripper, None if args.param is None else parse_ranges(args.param),
                      parts=args.part or ["hex"], potential=args.potential, fixed=_fixed(args.fixed),
                      directions=_numbers(args.directions, "--directions"), objective=args.objective,
                      aggregate=args.aggregate, threshold=args.threshold, samples=args.samples, seeds=args.seeds,
                      seed=args.seed, sigma=_numbers(args.sigma, "--sigma", 3), poses=args.poses,
                      nominal=_numbers(args.nominal, "--nominal", 3), min_gap=args.min_gap,
                      max_opening=args.max_opening, reachable=args.reachable)
    ratios = _numbers(args.ratios, "--ratios")
    if not args.quiet:
        names = ", ".join(f"{k} in [{r.low:g}, {r.high:g}]" for k, r in (problem.ranges or {}).items())
        print(f"ebcage: optimize {problem.gripper} ({names}) for {', '.join(problem.parts)}: "
              f"{args.trials} trials, {args.sampler}", file=sys.stderr)

    def say(done: int, total: int, best: Any) -> None:
        b = "none feasible" if best is None else f"{best:.6g}"
        print(f"\r  trials {done}/{total}  best {b}   ", end="\n" if done >= total else "", file=sys.stderr,
              flush=True)

    with contextlib.ExitStack() as stack:
        executor, threads = None, args.threads
        if args.scheduler is not None:
            from ..batch.run import check_scheduler_address, dask_executor
            local = args.scheduler == "local"
            if not local:
                check_scheduler_address(args.scheduler)
            positive_options(args, "connect_timeout")
            executor, cluster_threads = stack.enter_context(dask_executor(
                scheduler=None if local else args.scheduler, workers=args.jobs if local else None,
                connect_timeout=args.connect_timeout))
            threads = args.threads or cluster_threads
        result = run_study(problem, args.trials, sampler=args.sampler, seed=args.seed, storage=args.storage,
                           study_name=args.study_name, executor=executor,
                           jobs=args.jobs if args.scheduler is None else max(args.jobs, 2), threads=threads,
                           grid_points=args.grid_points, progress=None if args.quiet else say)
    print(result.summary())
    errors = [t.user_attrs.get("error") for t in result.study.trials if t.state.name == "FAIL"]
    if result.study.trials and len(errors) == len(result.study.trials):
        raise ParameterError(f"every trial failed; the first: {errors[0]}")
    brackets = None
    if result.best_params is not None and not args.no_bracket:
        brackets = bracket(problem, result.best_params, ratios=ratios,
                           trials=args.sim_trials, time_limit=args.time_limit, seed=args.seed, jobs=args.jobs)
        for b in brackets:
            lo = "complete" if b["complete"] else ("no cage" if b["lower"] is None else f"{b['lower']:.6g}")
            up = "none found" if b["upper"] is None else f"{b['upper']:.6g}"
            ret = ", ".join(f"{r['ratio']:g}x: {r['rate']:.2f}" for r in b["retention"])
            print(f"  {b['part']}: energy in [{lo}, {up}]" + (f"; retention {ret}" if ret else ""))
    if args.out:
        written = write_outputs(result, args.out, brackets)
        from ..plotting.optimize import plot_design, plot_history, plot_importance
        out = Path(args.out)
        plot_history(result, out / "history.png", style=args.style)
        written.append(out / "history.png")
        imp = result.importances()
        if imp:
            plot_importance(imp, out / "importance.png", style=args.style)
            written.append(out / "importance.png")
        if brackets:
            plot_design(brackets, out / "best.png", title=result.best_spec or "", style=args.style)
            written.append(out / "best.png")
        for w in written:
            note_written(w)
    return 0
