"""``ebcage sweep``: the best certified energy against one gripper parameter."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Tuple

import numpy as np

from .._files import write_text_atomic
from ..errors import ParameterError
from ..library import compose_scene
from ..synthesis import synthesize
from ._common import add_run_options, add_scene_options, complex_options


def register(sub: "argparse._SubParsersAction") -> None:
    w = sub.add_parser("sweep", help="best certified energy against one gripper parameter")
    add_scene_options(w)
    w.add_argument("--param", required=True, metavar="NAME=START:STOP:COUNT",
                   help="gripper parameter and its values, e.g. opening=0.08:0.16:9")
    add_run_options(w, 100_000)
    w.add_argument("--out", metavar="SWEEP.json")
    w.add_argument("--plot", metavar="FIG.png")
    w.set_defaults(func=run)


def parse_param_range(text: str) -> Tuple[str, np.ndarray]:
    """NAME=START:STOP:COUNT -> (name, values)."""
    name, sep, rng = text.partition("=")
    parts = rng.split(":")
    if not sep or not name or len(parts) != 3:
        raise ParameterError(f"--param must be NAME=START:STOP:COUNT, got {text!r}")
    try:
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ParameterError(f"--param must be NAME=START:STOP:COUNT with numbers, got {text!r}") from None
    if n < 1 or not (np.isfinite(a) and np.isfinite(b)):
        raise ParameterError(f"--param needs finite bounds and COUNT >= 1, got {text!r}")
    return name.strip(), np.linspace(a, b, n)


def run(args: argparse.Namespace) -> int:
    if not (args.object and args.gripper):
        raise ParameterError("sweep needs --object PART and --gripper SPEC (the parameter is the gripper's)")
    name, values = parse_param_range(args.param)
    options = complex_options(args)
    base = args.gripper
    rows = []
    if not args.quiet:
        print(f"ebcage: sweep of {name} over {len(values)} values, {args.samples} samples each", file=sys.stderr)
    for i, v in enumerate(values):
        spec = f"{base}{',' if ':' in base else ':'}{name}={v:.12g}"
        scene = compose_scene(args.object, spec, args.potential or "none")
        res = synthesize(scene, options, threshold=args.threshold)
        best = res.best
        energy = None if best is None else (float("inf") if best.complete else best.energy)
        rows.append({"value": float(v), "gripper": spec, "best_energy": energy, "cages": len(res.cages),
                     "pose": None if best is None else [float(x) for x in best.pose],
                     "seconds": res.timings["total"]})
        if not args.quiet:
            print(f"\r  {i + 1}/{len(values)}", end="", file=sys.stderr, flush=True)
    if not args.quiet:
        print(file=sys.stderr)
    print(f"{name:>12s}  {'best energy':>14s}  cages")
    for r in rows:
        e = "-" if r["best_energy"] is None else ("complete" if r["best_energy"] == float("inf")
                                                   else f"{r['best_energy']:.6g}")
        print(f"{r['value']:>12.6g}  {e:>14s}  {r['cages']:>5d}")
    if args.out:
        clean = [dict(r, best_energy=None if r["best_energy"] == float("inf") else r["best_energy"],
                      complete=r["best_energy"] == float("inf")) for r in rows]
        write_text_atomic(args.out, json.dumps({"parameter": name, "object": args.object, "gripper": base,
                                                "potential": args.potential or "none",
                                                "samples": args.samples, "seed": args.seed, "rows": clean},
                                               indent=1) + "\n")
        print(f"wrote {args.out}")
    if args.plot:
        from ..plotting import plot_sweep
        plot_sweep(name, rows, args.plot, title=f"{args.object} in {base}")
        print(f"wrote {args.plot}")
    return 0
