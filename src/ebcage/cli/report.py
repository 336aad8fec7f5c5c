"""``ebcage report``: one self-contained, interactive HTML report of a result file or a batch folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._files import check_output_path, exists, is_dir
from ..errors import ParameterError
from ._common import nonneg_int, positive_int


def register(subparsers: "argparse._SubParsersAction") -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "report", help="write an interactive HTML report of a result file or a batch folder",
        description="One HTML file that opens from disk with no network: the cages in the scene, the "
                    "persistence diagram linked to them, the exact configuration-space slice under a theta "
                    "slider, provenance, timings, escape paths and simulation rows. Given a batch results "
                    "folder: the jobs table, best energy per part and gripper, trends and failures.")
    p.add_argument("result", metavar="RESULT.json|BATCH_DIR",
                   help="a result written by 'ebcage synth --out', or a batch results folder")
    p.add_argument("--out", required=True, metavar="REPORT.html", help="the HTML file to write")
    p.add_argument("--scene", metavar="SCENE",
                   help="scene file or built-in name (needed for old results that do not record their scene)")
    p.add_argument("--simulation", metavar="SIM.json", help="rows of 'ebcage simulate --out' to show")
    p.add_argument("--escape-paths", type=nonneg_int, default=0, metavar="K",
                   help="search certified escape paths from the K best cages and animate them (0)")
    p.add_argument("--time-limit", type=float, default=10.0, metavar="SEC",
                   help="seconds per escape-path search (10)")
    p.add_argument("--slices", type=positive_int, default=72, metavar="N",
                   help="configuration-space slices of the theta slider (72)")
    p.add_argument("--no-rerun", dest="rerun", action="store_false",
                   help="do not recompute the complex for the full persistence diagram (a result file keeps "
                        "only the reported pairs; the rerun uses the file's seed and options)")
    p.add_argument("--job-reports", action="store_true",
                   help="batch: also write a report per finished job beside the batch report")
    p.add_argument("--convergence", type=nonneg_int, default=0, metavar="K",
                   help="a result without a history: rerun it at K smaller sample counts (halving; same seed and "
                        "options) and plot the bound against samples (0)")
    p.add_argument("--threads", type=nonneg_int, default=0, help="threads of the rerun (default: all cores)")
    p.set_defaults(func=run)
    return p


def _check_output(out: Path, inputs: list) -> None:
    """Refuse to overwrite an input, and fail before any work on an unwritable or non-HTML target."""
    check_output_path(out, "--out", inputs=[i for i in inputs if i is not None], suffixes=(".html", ".htm"))


def _rerun_printer(args: argparse.Namespace):
    """One stderr line per --convergence rerun."""
    def say(done: int, total: int, row: dict) -> None:
        low = "no cage" if row["lower"] is None and not row["complete"] else \
            ("complete cage" if row["complete"] else f"lower {row['lower']:.6g}")
        print(f"  convergence {done}/{total}: {row['samples']} samples, {low} ({row['seconds']:.1f} s)",
              file=sys.stderr, flush=True)
    return say


def run(args: argparse.Namespace) -> int:
    """Handler of ``ebcage report``; returns the exit code."""
    src, out = Path(args.result), Path(args.out)
    if not exists(src):
        raise ParameterError(f"no result file or batch folder {str(src)!r}")
    _check_output(out, [args.result, args.scene, args.simulation])
    if not (args.time_limit > 0):
        raise ParameterError(f"--time-limit must be positive, got {args.time_limit}")
    command = ["ebcage", *sys.argv[1:]] if sys.argv and "ebcage" in Path(sys.argv[0]).name else None
    if is_dir(src):
        from ..report.batch import batch_report
        written = batch_report(src, out, job_reports=args.job_reports, command=command)
        print(f"wrote {out}" + (f" and {len(written) - 1} job report(s)" if len(written) > 1 else ""))
        return 0
    from ..report import report_file
    report_file(src, out, scene=args.scene, rerun=args.rerun, escape_paths=args.escape_paths,
                simulation=args.simulation, slices=args.slices, command=command, threads=args.threads,
                time_limit=args.time_limit, convergence=args.convergence, progress=_rerun_printer(args))
    print(f"wrote {out}")
    return 0
