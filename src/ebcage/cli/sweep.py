"""``ebcage sweep``: the best certified energy against one parameter of the part or the gripper."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Optional

from .._files import json_text
from ..errors import ParameterError
from ..library.sweep import (
    MAX_SWEEP_RUNS,
    MAX_SWEEP_SEEDS,
    MAX_SWEEP_VALUES,
    SweepResult,
    parameter_sweep,
    parse_sweep_param,
)
from ..options import ComplexOptions
from ._common import (
    add_figure_options,
    add_run_options,
    complex_options,
    count_printer,
    figure_options,
    finite_float,
    load_scene,
    note_written,
    positive_int,
)

DEFAULT_SAMPLES = ComplexOptions.samples   # synth's: chosen by quality per second (docs/guide/defaults.md)

EPILOG = f"""\
The swept parameter: --param [gripper.|part.]NAME=START:STOP:COUNT takes COUNT evenly spaced
values from START to STOP (COUNT <= {MAX_SWEEP_VALUES}); a plain NAME is the gripper's, as before.
Examples: --param gripper.opening=0.08:0.16:9, --param part.size=0.06:0.10:5,
--param part.seed=0:9:10 (ten random polygons).

The scene: --object PART and --gripper SPEC are library specs (see 'ebcage scenes'); the swept
one must be a spec. A SCENE (file or built-in name) may stand in for the other one and gives
the potential unless --potential is given: 'ebcage sweep my-scene.json --gripper parallel-jaw
--param opening=0.08:0.16:5' sweeps the gripper around the file's part. A push potential
given by friction keeps F = mu (m_O + m_G) g with each part's own mass.

Seeds: each value runs --seeds K syntheses (seeds S, S+1, ...; at most {MAX_SWEEP_SEEDS}, and
at most {MAX_SWEEP_RUNS} syntheses in all). The table, the JSON (--out) and the plot (--plot;
FIG.png, .pdf or .svg) give the mean, standard deviation, minimum and maximum over the seeds of
the best certified energy (0 when a run finds no cage; complete cages are counted apart); the
plot's bars span min to max and its energy axis starts at zero.

Under a push potential a cage counts only if the gripper can arrive there, as in 'ebcage
push': the part's straight approach along the push direction must be collision-free; the
unreachable cages are dropped and counted.

Samples: {DEFAULT_SAMPLES} per synthesis by default, as synth's.
"""


def register(sub: "argparse._SubParsersAction") -> None:
    w = sub.add_parser("sweep", help="best certified energy against one parameter of the part or gripper",
                       description="Best certified energy against one parameter of the part or the "
                                   "gripper, over several seeds.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    w.add_argument("scene", nargs="?",
                   help="scene JSON file or built-in scene name giving the part or the gripper that is "
                        "not a spec (and the potential, unless --potential)")
    w.add_argument("--object", metavar="PART", help="library part spec, e.g. L:size=0.08")
    w.add_argument("--gripper", metavar="SPEC", help="library gripper spec, e.g. parallel-jaw:finger_length=0.05")
    w.add_argument("--potential", metavar="SPEC",
                   help="none, gravity or push:direction=0,1 (default: the scene's, else none)")
    w.add_argument("--param", required=True, metavar="[gripper.|part.]NAME=START:STOP:COUNT",
                   help="the swept parameter and its values, e.g. gripper.opening=0.08:0.16:9")
    w.add_argument("--seeds", type=positive_int, default=1, metavar="K",
                   help="seeds per value, S to S+K-1 (default 1)")
    add_run_options(w, DEFAULT_SAMPLES, cage_options=False)  # no --top: a sweep keeps each run's best cage
    w.add_argument("--threshold", type=finite_float, default=0.0, metavar="U",
                   help="count only cages with energy above U (default 0)")
    w.add_argument("--out", metavar="SWEEP.json", help="write the rows as JSON")
    w.add_argument("--plot", metavar="FIG.png", help="write the figure; format by extension (.png, .pdf, .svg)")
    add_figure_options(w)
    w.set_defaults(func=run)


def _energy(value: Optional[float], digits: int = 6) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def print_table(result: SweepResult) -> None:
    """The sweep as a table on stdout."""
    d = result.to_dict()
    k = len(result.seeds)
    pot = result.potential.get("kind", "none")
    print(f"sweep of {result.parameter.label}" + (f" ({result.unit})" if result.unit else "")
          + f": {len(result.rows)} value(s) x {k} seed(s) {result.seeds[0]}..{result.seeds[-1]}, "
          f"{result.samples} samples each; {result.part} in {result.gripper}, potential {pot}"
          + ("; unreachable push cages dropped" if pot == "push" else ""))
    name = result.parameter.label
    if k == 1:
        print(f"{name:>16s}  {'best energy':>14s}  {'cages':>5s}  {'unreachable':>11s}")
    else:
        print(f"{name:>16s}  {'mean':>11s}  {'std':>10s}  {'min':>10s}  {'max':>10s}  {'complete':>8s}  "
              f"{'cages':>5s}  {'unreachable':>11s}")
    for r, raw in zip(d["rows"], result.rows):
        cages = sum(run["cages"] for run in r["runs"])
        dropped = sum(run["unreachable"] for run in r["runs"])
        if k == 1:
            e = raw["runs"][0]["best_energy"]
            shown = ("complete" if math.isinf(e) else f"{e:.6g}" if cages else
                     "0 (none reachable)" if dropped else "0 (no cage)")
            print(f"{r['value']:>16.6g}  {shown:>14s}  {cages:>5d}  {dropped:>11d}")
        else:
            print(f"{r['value']:>16.6g}  {_energy(r['mean']):>11s}  {_energy(r['std'], 4):>10s}  "
                  f"{_energy(r['min']):>10s}  {_energy(r['max']):>10s}  {r['complete_seeds']:>4d}/{k:<3d}  "
                  f"{cages:>5d}  {dropped:>11d}")


def run(args: argparse.Namespace) -> int:
    param = parse_sweep_param(args.param, "--param")
    if args.seeds > MAX_SWEEP_SEEDS:
        raise ParameterError(f"--seeds must be at most {MAX_SWEEP_SEEDS}, got {args.seeds}")
    if args.scene and args.object and args.gripper:
        raise ParameterError("give a SCENE for the part or the gripper, or both --object and --gripper, "
                             "not all three")
    base = load_scene(args.scene) if args.scene else None
    if args.out and args.plot and Path(args.out).resolve() == Path(args.plot).resolve():
        raise ParameterError("--out and --plot name the same file")
    if not args.quiet:
        print(f"ebcage: sweep of {param.label} over {len(param.values)} value(s) x {args.seeds} seed(s), "
              f"{args.samples} samples each", file=sys.stderr)
    from ..importing import FileSpecs  # part and gripper files as well as library specs
    result = parameter_sweep(param, args.object, args.gripper, args.potential, base=base,
                             options=complex_options(args), seeds=args.seeds, threshold=args.threshold,
                             progress=count_printer("runs", args.quiet), specs=FileSpecs())
    print_table(result)
    if args.out:
        json_text(result.to_dict(), args.out)
        note_written(args.out)
    if args.plot:
        from ..plotting.sweep import plot_sweep
        plot_sweep(result, args.plot, **figure_options(args))
        note_written(args.plot)
    return 0
