"""``ebcage simulate``: physics validation of the cages of a result (pymunk)."""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

from .._files import check_output_path, write_text_atomic
from .._version import __version__
from .._workers import interrupt_status
from ..errors import ParameterError
from ..plotting.simulation import VIDEO_FORMATS, check_figure_path, check_video_path, plot_retention, save_video
from ..sim import (
    format_table,
    load_result,
    parse_ratios,
    perturb_trials,
    physics_settings,
    push_direction,
    push_trials,
    replay_trial,
)
from ._common import count_printer, nonneg_int, positive_int


def register(subparsers: "argparse._SubParsersAction") -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "simulate", help="validate cages of a result in a physics simulation (pymunk)",
        description="Physics validation of the cages of a result file. perturb: random impulses of "
                    "kinetic energy ratio x certified bound at each cage pose, static gripper, "
                    "elastic frictionless contacts; retention = trials the part stays. push: "
                    "top-down pushing on a table with friction, pose noise and a lateral "
                    "disturbance; success = the part is still in the gripper at the end. "
                    "Every output path is checked before the trials run; a symbolic link given as "
                    "an output is followed (its target is replaced), an input file is never "
                    "overwritten.")
    p.add_argument("result", metavar="RESULT.json", help="result written by 'ebcage synth --out'")
    p.add_argument("--mode", choices=("perturb", "push"), default="perturb", help="experiment (perturb)")
    p.add_argument("--trials", type=positive_int, default=100, metavar="N",
                   help="trials per cage and ratio (100)")
    p.add_argument("--energy-ratio", dest="energy_ratio", default="0.25:3:6", metavar="A:B:K",
                   help="perturb: K kinetic energies from A to B times the certified bound, or a comma "
                        "list (0.25:3:6); absolute energies for complete cages")
    p.add_argument("--seed", type=nonneg_int, default=0, metavar="S", help="random seed (0)")
    p.add_argument("--jobs", type=positive_int, default=1, metavar="J",
                   help="worker processes; results do not depend on it (1)")
    p.add_argument("--cages", type=positive_int, default=1, metavar="K", help="simulate the K best cages (1)")
    p.add_argument("--direction", default=None, metavar="VX,VY",
                   help="push: push direction in the gripper frame (default: the scene's push direction)")
    p.add_argument("--distance", type=float, default=0.15, metavar="D", help="push: distance pushed in m (0.15)")
    p.add_argument("--baseline", action="store_true",
                   help="push: also push from random gripper poses around the part, for comparison")
    p.add_argument("--out", metavar="FILE.json", help="write the rows and the physics settings as JSON")
    p.add_argument("--plot", metavar="FIG.png",
                   help="write a figure (retention against energy ratio; push success rates); the "
                        "format follows the extension: .png, .pdf, .svg, ...")
    p.add_argument("--video", metavar="OUT.gif",
                   help="write an animation of one trial of the first cage (perturb: the first "
                        "escape at the highest ratio, else trial 0; push: the first failure, else "
                        f"trial 0), with a scale bar and the force arrow: {', '.join(VIDEO_FORMATS)}")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)
    return p


def parse_direction(text: str) -> Tuple[float, float]:
    """``VX,VY`` as two finite numbers, not both zero."""
    try:
        vx, vy = (float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"bad --direction {text!r}: expected VX,VY") from None
    if not (math.isfinite(vx) and math.isfinite(vy)) or (vx == 0 and vy == 0):
        raise ParameterError(f"bad --direction {text!r}: must be finite and non-zero")
    return vx, vy


def _outputs(args: argparse.Namespace) -> Dict[str, Path]:
    """Every output path of the command, checked before any work (formats included), by option:
    see :func:`~ebcage._files.check_output_path` (a symbolic link is followed, an input file
    is never overwritten).
    """
    outputs: Dict[str, Path] = {}
    for flag in ("out", "plot", "video"):
        text = getattr(args, flag)
        if text is None:
            continue
        if flag == "plot":
            check_figure_path(text, "--plot")
        elif flag == "video":
            check_video_path(text, "--video", require_writer=True)
        target = check_output_path(text, f"--{flag}", inputs=[args.result])
        for other, path in outputs.items():
            if path == target:
                raise ParameterError(f"--{flag} and --{other} name the same file {text!r}")
        outputs[flag] = target
    return outputs


def run(args: argparse.Namespace) -> int:
    """Handler of ``ebcage simulate``; returns the exit code (0; 1 when a certified bound was
    contradicted; 130 after a Ctrl-C, 143 after SIGTERM).
    """
    ratios = parse_ratios(args.energy_ratio) if args.mode == "perturb" else []
    direction: Optional[Tuple[float, float]] = parse_direction(args.direction) if args.direction else None
    if not (math.isfinite(args.distance) and args.distance > 0):
        raise ParameterError(f"--distance must be positive, got {args.distance}")
    outputs = _outputs(args)
    scene, cages = load_result(args.result)
    if not cages:
        raise ParameterError(f"{Path(args.result).name}: the result has no cages to simulate")
    cages = cages[:args.cages]
    if args.mode == "push" and direction is None:
        direction = push_direction(scene)
    # a contradicted bound is logged by ebcage.sim: show it on stderr whatever the logging set-up
    loud = logging.StreamHandler(sys.stderr)
    loud.setFormatter(logging.Formatter("%(message)s"))
    logging.getLogger("ebcage.sim").addHandler(loud)
    try:
        rows = _trials(args, scene, cages, ratios, direction)
    finally:
        logging.getLogger("ebcage.sim").removeHandler(loud)
    print(format_table(rows))
    written: List[str] = []
    try:
        _write(args, outputs, scene, cages, rows, written)
    except KeyboardInterrupt as e:
        what = f"wrote {', '.join(written)} only" if written else "no output file written"
        word, status = interrupt_status(e)
        print(f"ebcage: {word}; {what}", file=sys.stderr)
        return status
    return 1 if any(r.get("contradictions") for r in rows) else 0


def _trials(args: argparse.Namespace, scene: Any, cages: List[Dict[str, Any]], ratios: List[float],
            direction: Optional[Tuple[float, float]]) -> List[Dict[str, Any]]:
    rows: List[Dict[str, Any]] = []
    if args.mode == "perturb":
        for k, c in enumerate(cages):
            rows.extend(perturb_trials(scene, c["pose"], c["energy"], ratios, args.trials, seed=args.seed,
                                       jobs=args.jobs, cage=k,
                                       progress=count_printer(f"perturb cage {k}: trials", args.quiet)))
    else:
        assert direction is not None  # the push mode's direction is always set (the scene's by default)
        for k, c in enumerate(cages):
            rows.append(push_trials(scene, c["pose"], direction, args.trials, distance=args.distance,
                                    seed=args.seed, jobs=args.jobs, cage=k,
                                    progress=count_printer(f"push cage {k}: trials", args.quiet)))
        if args.baseline:
            rows.append(push_trials(scene, None, direction, args.trials, distance=args.distance,
                                    seed=args.seed, jobs=args.jobs, baseline=True,
                                    progress=count_printer("push from random poses: trials", args.quiet)))
    return rows


def _write(args: argparse.Namespace, outputs: Dict[str, Path], scene: Any, cages: List[Dict[str, Any]],
           rows: List[Dict[str, Any]], written: List[str]) -> None:
    if "out" in outputs:
        settings = physics_settings(scene, args.mode)
        doc = {"ebcage": __version__, "result": str(args.result), "scene": scene.name, "mode": args.mode,
               "seed": args.seed, "settings": settings, "rows": rows}
        write_text_atomic(outputs["out"], json.dumps(doc, indent=1) + "\n")
        written.append(args.out)
        print(f"wrote {args.out}")
    if "plot" in outputs:
        plot_retention(rows, outputs["plot"])
        written.append(args.plot)
        print(f"wrote {args.plot}")
    if "video" in outputs:
        c = cages[0]
        if args.mode == "perturb":
            row = [r for r in rows if r["cage"] == 0][-1]
            trial = row["escaped_trials"][0] if row["escaped_trials"] else 0
            traj = replay_trial(scene, c["pose"], trial, args.seed, mode="perturb", energy=c["energy"],
                                ratio=row["ratio"], record_every=20)
        else:
            row = rows[0]
            trial = row["failed_trials"][0] if row["failed_trials"] else 0
            traj = replay_trial(scene, c["pose"], trial, args.seed, mode="push", direction=row["direction"],
                                distance=args.distance, record_every=10)
        save_video(scene, traj, outputs["video"])
        written.append(args.video)
        print(f"wrote {args.video} (trial {trial})")
