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
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time

from ebcage.batch.run import run
from ebcage.batch.spec import BatchSpec
from ebcage.library import compose_scene
from ebcage.synthesis import synthesize


def batch_spec(samples: int) -> dict:
    return {"name": "bench", "seed": 0, "parts": ["hex", "tri1", "L"], "grippers": ["parallel-jaw", "zymark"],
            "potentials": ["gravity"], "grid": {"gripper.opening": [0.12, 0.14]}, "options": {"samples": samples}}


def direct(spec: dict) -> float:
    t0 = time.perf_counter()
    for job in BatchSpec.from_dict(spec).jobs():
        synthesize(compose_scene(job.part, job.gripper, job.potential), samples=spec["options"]["samples"],
                   seed=job.seed, threads=1)
    return time.perf_counter() - t0


def batched(spec: dict, workers: int):
    """(seconds of the jobs, seconds of the cluster start-up) of one batch run."""
    out = tempfile.mkdtemp(prefix="ebcage-bench-")
    ready = []
    try:
        res = run(spec, out=out, workers=workers, threads=1, progress=lambda p: ready.append(p.elapsed))
        assert res.done == res.total, res
        startup = ready[0]
        return res.seconds - startup, startup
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
    t_direct = min(direct(spec) for _ in range(args.repeat))
    one = min((batched(spec, 1) for _ in range(args.repeat)), key=lambda r: r[0])
    two = min((batched(spec, 2) for _ in range(args.repeat)), key=lambda r: r[0])
    rows = [("direct (one process, in turn)", t_direct, None), ("batch, 1 worker", *one), ("batch, 2 workers", *two)]
    print(f"{'':32s}{'seconds':>9s}{'jobs/min':>10s}{'start-up s':>12s}")
    for name, sec, startup in rows:
        print(f"{name:32s}{sec:9.2f}{60 * n / sec:10.1f}" + (f"{startup:12.2f}" if startup is not None else ""))
    print(f"batch overhead, 1 worker vs direct: {100 * (one[0] - t_direct) / t_direct:+.1f} % "
          f"(target < 5 %); speed-up with 2 workers: {one[0] / two[0]:.2f} x")


if __name__ == "__main__":
    main()
