"""``ebcage analyze``: lower and upper bounds on the escape energy of one pose."""

from __future__ import annotations

import argparse
import sys

from ..analysis import analyze
from ._common import (
    add_run_options,
    add_scene_options,
    complex_options,
    finite_float,
    progress_printer,
    scene_from_args,
    write_outputs,
)


def register(sub: "argparse._SubParsersAction") -> None:
    a = sub.add_parser("analyze", help="lower and upper bounds on the escape energy of one pose")
    add_scene_options(a)
    a.add_argument("--pose", type=finite_float, nargs=3, required=True, metavar=("X", "Y", "THETA"))
    add_run_options(a, 200_000)
    a.add_argument("--no-upper", action="store_true", help="skip the escape-path search")
    a.add_argument("--time-limit", type=finite_float, default=60.0, metavar="SEC",
                   help="budget of the escape-path search (default 60 s)")
    a.add_argument("--out", metavar="FILE.json", help="write pose, bounds and path as JSON")
    a.add_argument("--plot", metavar="FIG.png", help="draw the escape path")
    a.add_argument("--animate", metavar="OUT.gif", help="animate the escape path")
    a.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    scene = scene_from_args(args)
    if not args.quiet:
        print(f"ebcage: {scene.name}: analysing pose {args.pose} with {args.samples} samples", file=sys.stderr)
    a = analyze(scene, args.pose, complex_options(args), upper=not args.no_upper, time_limit=args.time_limit,
                progress=progress_printer(args.quiet))
    print(a.summary())
    print(f"time: lower {a.timings.get('lower', 0):.2f} s, upper {a.timings.get('upper', 0):.2f} s")
    write_outputs(args, a)
    return 0
