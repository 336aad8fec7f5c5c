"""``ebcage analyze``: lower and upper bounds on the escape energy of one pose."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Sequence, Tuple

from .._checks import numbers_text
from .._files import is_file
from ..errors import ParameterError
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

if TYPE_CHECKING:  # pragma: no cover - the analysis is imported when a run needs it
    from ..scene import Scene


def register(sub: "argparse._SubParsersAction") -> None:
    a = sub.add_parser("analyze", help="lower and upper bounds on the escape energy of one pose")
    add_scene_options(a, "scene JSON file, the name of a built-in scene, or a result file (with --cage)")
    a.add_argument("--pose", type=finite_float, nargs=3, metavar=("X", "Y", "THETA"),
                   help="the pose to analyse (x, y in the scene's units, theta in radians)")
    a.add_argument("--cage", type=positive_int, metavar="K",
                   help="with a result file: analyse its K-th cage (as numbered in its summary), at full precision")
    add_run_options(a, cage_options=False)
    a.add_argument("--no-upper", action="store_true", help="skip the escape-path search")
    a.add_argument("--time-limit", type=finite_float, default=60.0, metavar="SEC",
                   help="budget of the escape-path search (default 60 s)")
    a.add_argument("--out", metavar="FILE.json", help="write pose, bounds and path as JSON")
    a.add_argument("--plot", metavar="FIG.png", help="draw the escape path")
    a.add_argument("--animate", metavar="OUT.gif", help="animate the escape path")
    add_figure_options(a, ())
    a.set_defaults(func=run)


def scene_and_pose(args: argparse.Namespace) -> Tuple[Scene, Sequence[float]]:
    """The scene and pose: --pose on a scene, or --cage K of a result file."""
    if args.cage is None:
        if args.pose is None:
            raise ParameterError("give --pose X Y THETA, or a result file and --cage K")
        return scene_from_args(args), args.pose
    if args.pose is not None:
        raise ParameterError("give either --pose or --cage, not both")
    if not args.scene or not is_file(args.scene):
        raise ParameterError("--cage K needs a result file (written by 'ebcage synth --out')")
    from ..results import Result
    result = Result.from_json(args.scene)
    if args.cage > len(result.cages):
        raise ParameterError(f"--cage {args.cage}: {Path(args.scene).name} has {len(result.cages)} cage(s)")
    return result.scene, result.cages[args.cage - 1].pose


def run(args: argparse.Namespace) -> int:
    from ..analysis import analyze
    scene, pose = scene_and_pose(args)
    if not args.quiet:
        print(f"ebcage: {scene.name}: analysing pose {numbers_text(pose, 6)} with {args.samples} samples",
              file=sys.stderr)
    a = analyze(scene, pose, complex_options(args), upper=not args.no_upper, time_limit=args.time_limit,
                progress=progress_printer(args.quiet))
    print(a.summary())
    print(f"time: lower {a.timings.get('lower', 0):.2f} s, upper {a.timings.get('upper', 0):.2f} s")
    write_outputs(args, a)
    return 0
