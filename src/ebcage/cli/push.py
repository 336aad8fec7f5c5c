"""``ebcage push``: push-grasp synthesis over a sweep of push directions."""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from ..pushing import push_sweep
from ..results import PushCage
from ._common import (
    add_figure_options,
    add_run_options,
    add_scene_options,
    complex_options,
    finite_float,
    positive_int,
    progress_printer,
    scene_from_args,
    write_outputs,
)


def register(sub: "argparse._SubParsersAction") -> None:
    pp = sub.add_parser("push", help="push-grasp synthesis over a sweep of push directions")
    add_scene_options(pp, "scene JSON file with a push potential, or a built-in scene name")
    pp.add_argument("--directions", type=positive_int, default=5, metavar="P",
                    help="push directions in [nominal - PHI, nominal + PHI] (default 5)")
    pp.add_argument("--angle-limit", type=finite_float, default=0.7853981633974483, metavar="PHI",
                    help="half-width of the sweep in radians (default pi/4)")
    add_run_options(pp)
    pp.add_argument("--out", metavar="RESULT.json")
    pp.add_argument("--plot", metavar="FIG.png")
    pp.add_argument("--show", type=positive_int, default=5, help="cages printed (default 5)")
    add_figure_options(pp, ("cages", "diagram"))
    pp.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    scene = scene_from_args(args)
    if not args.quiet:
        print(f"ebcage: {scene.name}: push sweep of {args.directions} directions within "
              f"+-{args.angle_limit:.4g} rad ({math.degrees(args.angle_limit):.1f} deg), "
              f"{args.samples} samples", file=sys.stderr)
    res = push_sweep(scene, args.directions, args.angle_limit, complex_options(args), threshold=args.threshold,
                     top=args.top, progress=progress_printer(args.quiet))
    f = scene.potential.force
    print(f"{scene.name}: {len(res.cages)} reachable push cage(s), force F = {f:.4g}, "
          f"{res.stats['unreachable']} unreachable dropped, {res.timings['total']:.2f} s "
          f"(shared build {res.timings['build']:.2f} s, per direction "
          f"{np.mean(res.timings['per_direction']):.3f} s)")
    push_cages = [c for c in res.cages if isinstance(c, PushCage)]  # all of a push sweep's
    for i, c in enumerate(push_cages[:args.show]):
        e = "complete cage" if c.complete else f"energy >= {c.energy:.6g} (u/F = {c.normalized_energy:.6g})"
        print(f"  #{i + 1}: push angle {math.degrees(c.angle):+.1f} deg, pose ({c.pose[0]:.4g}, {c.pose[1]:.4g}, "
              f"{c.pose[2]:.4f} rad)  {e}")
    write_outputs(args, res)
    return 0
