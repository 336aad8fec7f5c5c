"""``ebcage synth``: energy-bounded cages of a scene."""

from __future__ import annotations

import argparse
import sys

from ..analysis import add_upper_bounds
from ..results import Result
from ..scene import Scene
from ..synthesis import synthesize
from ._common import (
    add_figure_options,
    add_run_options,
    add_scene_options,
    complex_options,
    count_printer,
    positive_int,
    progress_printer,
    scene_from_args,
    write_outputs,
)


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("synth", help="synthesise energy-bounded cages of a scene")
    add_scene_options(p)
    add_run_options(p, 200_000)
    p.add_argument("--out", metavar="RESULT.json", help="write the result as JSON")
    p.add_argument("--plot", metavar="FIG.png", help="write a figure of the cages and the diagram")
    p.add_argument("--show", type=positive_int, default=5, help="cages printed (default 5)")
    p.add_argument("--upper-bound", action="store_true",
                   help="also search an escape path from every reported cage (upper bound)")
    add_figure_options(p, ("cages", "diagram"))
    p.set_defaults(func=run)


def run_synthesis(args: argparse.Namespace, scene: Scene) -> Result:
    """Synthesis with a command's options (shared by synth and demo)."""
    if not args.quiet:
        print(f"ebcage: {scene.name}: {args.samples} samples, seed {args.seed}", file=sys.stderr)
    return synthesize(scene, complex_options(args), threshold=args.threshold, top=args.top,
                      progress=progress_printer(args.quiet))


def run(args: argparse.Namespace) -> int:
    res = run_synthesis(args, scene_from_args(args))
    if args.upper_bound:
        add_upper_bounds(res, progress=count_printer("escape paths", args.quiet))
    print(res.summary(top=args.show))
    write_outputs(args, res)
    return 0
