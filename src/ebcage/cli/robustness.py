"""``ebcage robustness``: probability of a certified grasp under pose uncertainty."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .._files import is_file, write_text_atomic
from ..errors import ParameterError
from ..optimize.robustness import DEFAULT_SIGMA, simulate_pushes, success_probability
from ..synthesis.pipeline import CageComplex
from ._common import (
    add_run_options,
    add_scene_options,
    add_style_option,
    complex_options,
    nonneg_int,
    note_written,
    positive_int,
    progress_printer,
    scene_from_args,
)


def _numbers(text: str, count: int, what: str) -> np.ndarray:
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError:
        raise ParameterError(f"{what} must be {count} comma-separated numbers, got {text!r}") from None
    if len(vals) != count or not np.all(np.isfinite(vals)):
        raise ParameterError(f"{what} must be {count} comma-separated finite numbers, got {text!r}")
    return np.array(vals)


def _read_poses(path: str) -> np.ndarray:
    """Poses from a .npy file or a comma-separated text file (one x, y, theta row per pose)."""
    p = Path(path)
    if not is_file(p):
        raise ParameterError(f"--poses-file: no such file {path!r}")
    try:
        q = np.load(p) if p.suffix == ".npy" else np.loadtxt(p, delimiter=",", ndmin=2)
    except (ValueError, OSError) as e:
        raise ParameterError(f"--poses-file {p.name}: cannot read poses ({e})") from None
    q = np.asarray(q, float)
    if q.ndim != 2 or q.shape[1] != 3:
        raise ParameterError(f"--poses-file {p.name}: expected rows of x, y, theta, got shape {q.shape}")
    return q


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("robustness", help="probability that a noisy initial pose is in a certified cage",
                       description="Draw noisy initial poses of the part about a nominal pose and count those "
                                   "that are collision-free, in a cage of certified energy >= the threshold "
                                   "and (push potential) reachable by pushing; all from one complex.")
    add_scene_options(p)
    p.add_argument("--sigma", default=",".join(f"{v:g}" for v in DEFAULT_SIGMA), metavar="SX,SY,STH",
                   help="standard deviations of the pose noise, m, m, rad (default %(default)s)")
    p.add_argument("--pose", default=None, metavar="X,Y,TH|best",
                   help="nominal pose (default: the scene's placement, theta 0; 'best': the best cage's pose)")
    p.add_argument("--poses", type=positive_int, default=10_000, metavar="N", help="noisy poses drawn (10000)")
    p.add_argument("--poses-file", default=None, metavar="F.npy|F.csv",
                   help="use these initial poses (rows x, y, theta) instead of drawing them")
    add_run_options(p, 50_000)
    p.add_argument("--no-reach", action="store_true", help="push: do not require the approach to be free")
    p.add_argument("--backoff", action="store_true",
                   help="push: move poses in collision forward along the push until free (the gripper "
                        "starts behind the part, as in the pymunk trials)")
    p.add_argument("--simulate", type=nonneg_int, nargs="?", const=200, default=0, metavar="N",
                   help="also push the first N noisy poses in pymunk and compare (default N 200)")
    p.add_argument("--distance", type=float, default=0.15, metavar="D", help="simulated push distance (0.15)")
    p.add_argument("--jobs", type=positive_int, default=1, metavar="J", help="simulation processes (1)")
    p.add_argument("--out", metavar="FILE.json", help="write the estimate (and comparison) as JSON")
    p.add_argument("--plot", metavar="FIG.png", help="figure of the caged region at the nominal theta")
    add_style_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    scene = scene_from_args(args)
    sigma = _numbers(args.sigma, 3, "--sigma")
    if np.any(sigma < 0):
        raise ParameterError(f"--sigma must be non-negative, got {args.sigma}")
    if args.simulate and scene.potential.kind != "push":
        raise ParameterError("--simulate compares with pushing trials: the scene needs a push potential")
    initial = _read_poses(args.poses_file) if args.poses_file else None  # before any work
    if not args.quiet:
        print(f"ebcage: {scene.name}: {args.poses} noisy poses, {args.samples} samples", file=sys.stderr)
    cc = CageComplex(scene, complex_options(args), progress=progress_printer(args.quiet))
    if args.pose is None:
        nominal = None
    elif args.pose.strip() == "best":
        best = cc.cages().best
        if best is None:
            raise ParameterError("--pose best: the scene has no cage at these settings")
        nominal = best.pose
    else:
        nominal = _numbers(args.pose, 3, "--pose")
    g = success_probability(scene, nominal, sigma, args.threshold, args.poses, args.seed, cage_complex=cc,
                            initial_poses=initial,
                            reach=not args.no_reach, backoff=args.backoff)
    print(g.summary())
    out = g.to_dict()
    if args.simulate:
        cmp = simulate_pushes(g, trials=args.simulate, distance=args.distance, jobs=args.jobs, seed=args.seed)
        out["simulation"] = cmp
        print(f"  pymunk pushes from the first {cmp['poses']} poses: simulated {cmp['simulated']:.3f} "
              f"[{cmp['simulated_ci'][0]:.3f}, {cmp['simulated_ci'][1]:.3f}], predicted {cmp['predicted']:.3f} "
              f"[{cmp['predicted_ci'][0]:.3f}, {cmp['predicted_ci'][1]:.3f}]; both {cmp['both']}, "
              f"predicted only {cmp['predicted_only']}, simulated only {cmp['simulated_only']}, "
              f"neither {cmp['neither']}")
    if args.out:
        write_text_atomic(args.out, json.dumps(out, indent=1) + "\n")
        note_written(args.out)
    if args.plot:
        from ..plotting.robustness import plot_success
        plot_success(g, args.plot, cage_complex=cc, style=args.style)
        note_written(args.plot)
    return 0
