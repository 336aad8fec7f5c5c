"""``ebcage synth``: energy-bounded cages of a scene."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, Any, Callable, Dict, Optional

from ..errors import ParameterError
from ._common import (
    add_figure_options,
    add_run_options,
    add_scene_options,
    complex_options,
    count_printer,
    finite_float,
    positive_int,
    progress_printer,
    scene_from_args,
    write_outputs,
)

if TYPE_CHECKING:  # pragma: no cover - the synthesis is imported when a run needs it
    from ..results import Result
    from ..scene import Scene


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("synth", help="synthesise energy-bounded cages of a scene",
                       description="Synthesise energy-bounded cages of a scene.  --save-scene writes the "
                                   "(composed) scene before the synthesis starts; with --scene-only the "
                                   "command stops there (ebcage import ... --out scene.json also writes "
                                   "scenes, from mesh, CAD and URDF files).")
    add_scene_options(p)
    p.add_argument("--scene-only", action="store_true",
                   help="with --save-scene: write the scene and exit without synthesising")
    add_run_options(p)
    p.add_argument("--out", metavar="RESULT.json", help="write the result as JSON")
    p.add_argument("--plot", metavar="FIG.png", help="write a figure of the cages and the diagram")
    p.add_argument("--show", type=positive_int, default=5, help="cages printed (default 5)")
    p.add_argument("--upper-bound", action="store_true",
                   help="also search an escape path from every reported cage (upper bound)")
    p.add_argument("--target-gap", type=finite_float, default=None, metavar="G",
                   help="anytime: refine (doubling the samples) until the best cage's (upper - lower) / upper <= G, "
                        "G in (0, 1), or --time-limit or --max-samples")
    p.add_argument("--time-limit", type=finite_float, default=None, metavar="SEC",
                   help="with --target-gap: start no round that would end after SEC seconds (default none)")
    p.add_argument("--max-samples", type=positive_int, default=None, metavar="N",
                   help="with --target-gap: samples drawn in total at most (default 32 times --samples)")
    add_figure_options(p, ("cages", "diagram"))
    p.set_defaults(func=run)


def check_anytime(args: argparse.Namespace) -> None:
    """--target-gap in (0, 1); --time-limit (positive) and --max-samples only with it."""
    gap, limit = getattr(args, "target_gap", None), getattr(args, "time_limit", None)
    if gap is None:
        for flag, v in (("--time-limit", limit), ("--max-samples", getattr(args, "max_samples", None))):
            if v is not None:
                raise ParameterError(f"{flag} applies to the anytime mode: give --target-gap G too")
        return
    if not 0 < gap < 1:
        raise ParameterError(f"--target-gap must be in (0, 1), got {gap:g}")
    if limit is not None and not limit > 0:
        raise ParameterError(f"--time-limit must be positive, got {limit:g}")
    if args.max_samples is not None and args.max_samples < args.samples:
        raise ParameterError(f"--max-samples ({args.max_samples}) is below --samples ({args.samples})")


def round_printer(quiet: bool) -> Optional[Callable[[Dict[str, Any]], None]]:
    """One stderr line per pass of the anytime loop: samples, bounds, gap, seconds."""
    if quiet:
        return None

    def say(row: Dict[str, Any]) -> None:
        low = row["lower"]
        low = "no cage" if low is None else ("complete cage" if math.isinf(low) else f"lower {low:.6g}")
        up = "" if row["upper"] is None else f", upper {row['upper']:.6g}"
        gap = "" if row["gap"] is None else f", gap {100 * row['gap']:.3g} %"
        print(f"  round {row['round']}: {row['samples']} samples, {low}{up}{gap} ({row['seconds']:.1f} s)",
              file=sys.stderr, flush=True)
    return say


def run_synthesis(args: argparse.Namespace, scene: Scene) -> Result:
    """Synthesis with a command's options (shared by synth and demo)."""
    from ..synthesis.pipeline import synthesize
    options = complex_options(args)  # the synthesis checks the memory estimate before any work
    if not args.quiet:
        print(f"ebcage: {scene.name}: {args.samples} samples, seed {args.seed}", file=sys.stderr)
    if getattr(args, "target_gap", None) is not None:
        from ..anytime import synthesize_to_gap
        return synthesize_to_gap(scene, options, target_gap=args.target_gap,
                                 time_limit=args.time_limit, max_samples=args.max_samples,
                                 threshold=args.threshold, top=args.top, on_round=round_printer(args.quiet))
    return synthesize(scene, options, threshold=args.threshold, top=args.top,
                      progress=progress_printer(args.quiet))


def check_scene_only(args: argparse.Namespace) -> None:
    """--scene-only needs --save-scene and takes no result option."""
    if not args.scene_only:
        return
    if not args.save_scene:
        raise ParameterError("--scene-only writes the scene of --save-scene FILE.json: give --save-scene too")
    for flag in ("out", "plot", "upper_bound", "target_gap"):
        if getattr(args, flag, None):
            raise ParameterError(f"--scene-only runs no synthesis, so --{flag.replace('_', '-')} does not "
                                 "apply; drop one of them")


def run(args: argparse.Namespace) -> int:
    check_anytime(args)
    check_scene_only(args)
    scene = scene_from_args(args)  # writes --save-scene now, so an interrupted run keeps it
    if args.scene_only:
        return 0
    res = run_synthesis(args, scene)
    if args.upper_bound:
        best = res.best
        kept = None if best is None or best.upper is None else (best.upper, best.path_length)
        from ..analysis import add_upper_bounds
        add_upper_bounds(res, progress=count_printer("escape paths", args.quiet))
        # the anytime search's tighter path
        if best is not None and kept and (best.upper is None or kept[0] < best.upper):
            best.upper, best.path_length = kept
    print(res.summary(top=args.show))
    write_outputs(args, res)
    return 0
