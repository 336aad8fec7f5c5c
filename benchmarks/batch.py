"""Batch throughput and overhead: jobs per minute on a LocalCluster of 1 and 2 workers, and the
batch machinery's overhead against the same runs called directly (target: under 5 %).

    .venv/bin/python -m benchmarks.batch                 # 12 jobs at 100k samples
    .venv/bin/python -m benchmarks.batch --samples 50000 --repeat 1

Direct: ``ebcage.synthesize(compose_scene(part, gripper, potential), samples, seed=job seed,
threads=1)`` for every job, one after the other, in this process.  Batch: ``ebcage.batch.run``
on a fresh LocalCluster with ``threads=1`` per job (the same work), each job forked in its
worker, its outcome committed to the results folder (JSON + Parquet part) as it arrives.  The
overhead is (batch time - direct time) / direct time with 1 worker, the cluster's start-up
(reported apart) excluded; best of ``--repeat`` runs for each.

On a shared machine wall times follow the load, so the overhead is also measured in CPU
seconds: this process's and its waited children's (scheduler, nannies, workers, counted when
the cluster has shut down) plus the jobs' own (``cpu_job``, measured in the job processes, which
their workers end without waiting for them), minus the CPU of starting and stopping a cluster
for one tiny job; and as the wall time of the 1-worker run outside the jobs' own time
(``time_job``).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import tempfile
import time

from ebcage.batch.run import run
from ebcage.batch.spec import BatchSpec
from ebcage.batch.store import load
from ebcage.library import compose_scene
from ebcage.synthesis import synthesize


def batch_spec(samples: int) -> dict:
    return {"name": "bench", "seed": 0, "parts": ["hex", "tri1", "L"], "grippers": ["parallel-jaw", "zymark"],
            "potentials": ["gravity"], "grid": {"gripper.opening": [0.12, 0.14]}, "options": {"samples": samples}}


def cpu() -> float:
    """CPU seconds of this process and of its waited-for children (user + system)."""
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def direct(spec: dict):
    """(wall seconds, CPU seconds) of the jobs called directly, one after the other."""
    t0, c0 = time.perf_counter(), cpu()
    for job in BatchSpec.from_dict(spec).jobs():
        synthesize(compose_scene(job.part, job.gripper, job.potential), samples=spec["options"]["samples"],
                   seed=job.seed, threads=1)
    return time.perf_counter() - t0, cpu() - c0


def batched(spec: dict, workers: int):
    """(wall seconds of the jobs, seconds of the cluster start-up, CPU seconds of all) of a batch run."""
    out = tempfile.mkdtemp(prefix="ebcage-bench-")
    ready = []
    try:
        c0 = cpu()
        res = run(spec, out=out, workers=workers, threads=1, progress=lambda p: ready.append(p.elapsed))
        assert res.done == res.total, res
        startup = ready[0]
        table = load(out)
        inside = float(table["time_job"].sum())  # wall seconds the jobs themselves took
        # the job processes outlive the run's bookkeeping (their workers end them, unwaited for):
        # their CPU is what the jobs measured, added to this process's and its waited children's
        return res.seconds - startup, startup, cpu() - c0 + float(table["cpu_job"].sum()), inside
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    spec = batch_spec(args.samples)
    n = len(BatchSpec.from_dict(spec).jobs())
    print(f"{n} jobs (3 parts x 2 grippers x 2 openings) at {args.samples} samples, threads=1 per job, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    synthesize(compose_scene("hex", "parallel-jaw", "gravity"), samples=10_000, threads=1)  # warm caches
    tiny = dict(spec, parts=["hex"], grippers=["parallel-jaw"], grid={}, options={"samples": 1000})
    fixed_cpu = min(batched(tiny, 1)[2] for _ in range(args.repeat))  # start and stop a cluster
    d = [direct(spec) for _ in range(args.repeat)]
    one = [batched(spec, 1) for _ in range(args.repeat)]
    two = [batched(spec, 2) for _ in range(args.repeat)]
    t_direct, c_direct = min(x[0] for x in d), min(x[1] for x in d)
    t_one, t_two = min(x[0] for x in one), min(x[0] for x in two)
    c_one = min(x[2] for x in one) - fixed_cpu
    print(f"{'':32s}{'seconds':>9s}{'jobs/min':>10s}{'start-up s':>12s}{'CPU s':>8s}")
    print(f"{'direct (one process, in turn)':32s}{t_direct:9.2f}{60 * n / t_direct:10.1f}{'':12s}{c_direct:8.2f}")
    for name, runs in (("batch, 1 worker", one), ("batch, 2 workers", two)):
        best = min(runs, key=lambda r: r[0])
        print(f"{name:32s}{best[0]:9.2f}{60 * n / best[0]:10.1f}{best[1]:12.2f}{min(r[2] for r in runs):8.2f}")
    print(f"cluster start + stop (one tiny job): {fixed_cpu:.2f} CPU s")
    gaps = min(r[0] - r[3] for r in one)
    print(f"1 worker: wall time outside the jobs (fork, Dask, commit) {gaps:.2f} s = "
          f"{100 * gaps / min(r[3] for r in one):.1f} % of the jobs' own time")
    print(f"batch overhead, 1 worker vs direct: wall {100 * (t_one - t_direct) / t_direct:+.1f} %, "
          f"CPU {100 * (c_one - c_direct) / c_direct:+.1f} % without the cluster start (target < 5 %); "
          f"speed-up with 2 workers: {t_one / t_two:.2f} x")
    print(f"load average now {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
