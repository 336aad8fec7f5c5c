"""``ebcage simulate``: physics validation of the cages of a result (pymunk)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any, Dict, List, Tuple

from .._files import write_text_atomic
from .._version import __version__
from ..errors import ParameterError
from ..simulation import (
    PERTURB_DEFAULTS,
    PUSH_DEFAULTS,
    _model,
    _push_direction,
    _settings,
    format_table,
    load_result,
    parse_ratios,
    perturb_trials,
    plot_retention,
    push_trials,
    replay_trial,
    save_video,
)
from ._common import nonneg_int, positive_int


def register(subparsers: "argparse._SubParsersAction") -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "simulate", help="validate cages of a result in a physics simulation (pymunk)",
        description="Physics validation of the cages of a result file. perturb: random impulses of "
                    "kinetic energy ratio x certified bound at each cage pose, static gripper, "
                    "elastic frictionless contacts; retention = trials the part stays. push: "
                    "top-down pushing on a table with friction, pose noise and a lateral "
                    "disturbance; success = the part is still in the gripper at the end.")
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
    p.add_argument("--distance", type=float, default=0.15, metavar="D", help="push: distance pushed (0.15)")
    p.add_argument("--baseline", action="store_true",
                   help="push: also push from random gripper poses around the part, for comparison")
    p.add_argument("--out", metavar="FILE.json", help="write the rows as JSON")
    p.add_argument("--plot", metavar="FIG.png", help="write a figure (retention against energy ratio)")
    p.add_argument("--video", metavar="OUT.gif",
                   help="write an animated GIF of one trial of the first cage (perturb: the first "
                        "escape at the highest ratio, else trial 0; push: the first failure, else trial 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p


def parse_direction(text: str) -> Tuple[float, float]:
    try:
        vx, vy = (float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"bad --direction {text!r}: expected VX,VY") from None
    if not (math.isfinite(vx) and math.isfinite(vy)) or (vx == 0 and vy == 0):
        raise ParameterError(f"bad --direction {text!r}: must be finite and non-zero")
    return vx, vy


def run(args: argparse.Namespace) -> int:
    """Handler of ``ebcage simulate``; returns the exit code (0; 1 when a certified bound was
    contradicted).
    """
    ratios = parse_ratios(args.energy_ratio) if args.mode == "perturb" else []
    scene, cages = load_result(args.result)
    if not cages:
        raise ParameterError(f"{Path(args.result).name}: the result has no cages to simulate")
    cages = cages[:args.cages]
    progress = not args.quiet
    rows: List[Dict[str, Any]] = []
    if args.mode == "perturb":
        for k, c in enumerate(cages):
            rows.extend(perturb_trials(scene, c["pose"], c["energy"], ratios, args.trials, seed=args.seed,
                                       jobs=args.jobs, cage=k, progress=progress))
    else:
        direction = parse_direction(args.direction) if args.direction else _push_direction(scene)
        if not (math.isfinite(args.distance) and args.distance > 0):
            raise ParameterError(f"--distance must be positive, got {args.distance}")
        for k, c in enumerate(cages):
            rows.append(push_trials(scene, c["pose"], direction, args.trials, distance=args.distance,
                                    seed=args.seed, jobs=args.jobs, cage=k, progress=progress))
        if args.baseline:
            rows.append(push_trials(scene, None, direction, args.trials, distance=args.distance,
                                    seed=args.seed, jobs=args.jobs, baseline=True, progress=progress))
    print(format_table(rows))
    if args.out:
        settings = _settings(PERTURB_DEFAULTS if args.mode == "perturb" else PUSH_DEFAULTS, _model(scene), {})
        doc = {"ebcage": __version__, "result": str(args.result), "scene": scene.name, "mode": args.mode,
               "seed": args.seed, "settings": settings, "rows": rows}
        write_text_atomic(args.out, json.dumps(doc, indent=1) + "\n")
        print(f"wrote {args.out}")
    if args.plot:
        import matplotlib.pyplot as plt
        fig = plot_retention(rows, args.plot)
        plt.close(fig)
        print(f"wrote {args.plot}")
    if args.video:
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
        save_video(scene, traj, args.video)
        print(f"wrote {args.video} (trial {trial})")
    return 1 if any(r.get("contradictions") for r in rows) else 0
