"""``ebcage batch``: run a batch file (parts x grippers x parameters) on Dask, or summarise results."""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Optional

from .._workers import interrupt_status
from ..batch.run import BatchInterrupted, Progress, check_scheduler_address, run, summary
from ..batch.spec import BatchSpec
from ..batch.store import load
from ..errors import ParameterError
from ._common import (
    add_connect_timeout_option,
    add_figure_options,
    figure_options,
    finite_float,
    positive_int,
    positive_options,
)

#: --out names the results folder
OUTPUT_FOLDERS = ("out",)


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("batch", help="run a batch of jobs (parts x grippers x parameters) on Dask, resumably")
    p.add_argument("batch", nargs="?", metavar="BATCH.yaml", help="the batch file (YAML or JSON)")
    p.add_argument("--out", metavar="DIR", help="results folder (default: the batch file's 'out')")
    p.add_argument("--scheduler", metavar="ADDR", help="a running Dask scheduler, tcp://HOST:PORT "
                   "(default: a local cluster, or the batch file's 'cluster')")
    add_connect_timeout_option(p)
    p.add_argument("--workers", type=positive_int, default=None, metavar="N",
                   help="workers of the local cluster (default: cores)")
    p.add_argument("--threads", type=positive_int, default=None, metavar="T",
                   help="core threads per job (default: cores per worker)")
    p.add_argument("--job-timeout", type=finite_float, default=None, metavar="SEC",
                   help="a job running longer is killed and recorded as failed")
    p.add_argument("--job-memory", type=finite_float, default=None, metavar="GB",
                   help="a job using more resident memory is killed and recorded as failed")
    p.add_argument("--retry-failed", action="store_true", help="run again the jobs that failed before")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--summary", metavar="DIR", help="print the summary of a results folder (runs nothing)")
    p.add_argument("--plot", metavar="FIG.png", help="with --summary: write the summary figure")
    add_figure_options(p)
    p.set_defaults(func=run_command)


def _clock(seconds: Optional[float]) -> str:
    if seconds is None:
        return "?"
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


def progress_bar(quiet: bool, stream=None) -> Optional[Callable[[Progress], None]]:
    """A progress callback: a bar redrawn in place on a terminal, else one line per finished job."""
    if quiet:
        return None
    stream = stream or sys.stderr
    tty = stream.isatty()
    last = {"n": -1}

    def show(p: Progress) -> None:
        n = p.done + p.failed
        if not tty and n == last["n"]:
            return
        last["n"] = n
        todo = n + p.remaining
        width = 24
        fill = int(width * n / todo) if todo else width
        line = (f"[{'#' * fill}{'.' * (width - fill)}] {n}/{todo} run: {p.done} done, {p.failed} failed, "
                f"{p.remaining} left" + (f", {p.skipped} skipped" if p.skipped else "") +
                f", {_clock(p.elapsed)} elapsed, ETA {_clock(p.eta) if p.remaining else '0:00:00'}")
        if tty:
            stream.write("\r" + line + ("\n" if not p.remaining else ""))
        else:
            stream.write(line + "\n")
        stream.flush()
    return show


def run_command(args: argparse.Namespace) -> int:
    if args.summary:
        if args.batch:
            raise ParameterError("give a batch file to run or --summary DIR, not both")
        print(summary(args.summary))
        if args.plot:
            from ..plotting.batch import plot_batch_summary
            plot_batch_summary(load(args.summary), args.plot, **figure_options(args))
            print(f"wrote {args.plot}")
        return 0
    if args.plot:
        raise ParameterError("--plot goes with --summary DIR")
    if not args.batch:
        raise ParameterError("no batch file: ebcage batch BATCH.yaml --out DIR, or ebcage batch --summary DIR")
    positive_options(args, "job_timeout", "job_memory", "connect_timeout")
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    spec = BatchSpec.from_file(args.batch)
    out = args.out or spec.data.get("out")
    if not out:
        raise ParameterError("no results folder: give --out DIR (or 'out' in the batch file)")
    try:
        res = run(spec, out=out, workers=args.workers, scheduler=args.scheduler, job_timeout=args.job_timeout,
                  job_memory=None if args.job_memory is None else args.job_memory * 1e9,
                  retry_failed=args.retry_failed, threads=args.threads, progress=progress_bar(args.quiet),
                  connect_timeout=args.connect_timeout)
    except BatchInterrupted as e:
        r = e.run
        word, status = interrupt_status(e)  # SIGTERM 143, Ctrl-C 130, as every command
        print(f"\nebcage: {word}; {r.done + r.failed} job(s) finished in this run are kept in {r.out} "
              "(run the same command again to resume)", file=sys.stderr)
        return status
    jobs = load(out)
    failed = int((jobs["status"] != "done").sum())
    print(f"ebcage batch: {res.total} job(s): {res.done + res.failed} run ({res.done} done, {res.failed} failed), "
          f"{res.skipped} already in {out}, in {res.seconds:.1f} s; tables {out}/jobs.parquet, {out}/cages.parquet")
    if failed:
        print(f"ebcage batch: {failed} job(s) failed (see 'ebcage batch --summary {out}'; "
              "--retry-failed runs them again)", file=sys.stderr)
        return 1
    return 0
