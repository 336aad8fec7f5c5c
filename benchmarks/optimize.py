"""Benchmark of design optimisation (ebcage.optimize): evaluations per minute, and the best
objective against evaluations for Optuna's TPE and for a grid sweep on two problems.

    python -m benchmarks.optimize                      # writes docs/optimize.png
    python -m benchmarks.optimize --samples 10000 --grid 9 --trials 40

Problems (hex part, push along +y with F = 1 N, so energies are distances in m):

* ``parallel-jaw``: grasp success probability (pose noise 5 mm, 5 mm, 0.04 rad about the
  pocket centre, u_t = 0.03, 2000 poses) over opening in [0.11, 0.16] m and finger length in
  [0.04, 0.12] m, both on a 5 mm lattice;
* ``four-disc``: certified energy of the best push-reachable cage over disc radius in
  [0.01, 0.04] m and ring radius in [0.07, 0.12] m (a narrow ridge where the front gap is just
  too small for the part).

The grid sweep visits its K x K points in a seeded random order (so its best-so-far curve does
not depend on the corner it starts from); TPE runs ``--trials`` evaluations for each of
``--tpe-seeds`` seeds.  Not a test: it prints numbers and draws the figure.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

PROBLEMS = {
    "parallel-jaw": dict(gripper="parallel-jaw", objective="success", threshold=0.03, poses=2000,
                         ranges={"opening": (0.11, 0.16, 0.005), "finger_length": (0.04, 0.12, 0.005)}),
    "four-disc": dict(gripper="four-disc", ranges={"disc_radius": (0.01, 0.04), "ring_radius": (0.07, 0.12)}),
}
TITLES = {"parallel-jaw": "parallel-jaw: P(success) over opening, finger length",
          "four-disc": "four-disc: certified energy over disc, ring radius"}


def _problem(name: str, samples: int):
    from ebcage.optimize.space import Range
    from ebcage.optimize.study import Problem
    kw = dict(PROBLEMS[name])
    kw["ranges"] = {k: Range(v[0], v[1], step=v[2] if len(v) > 2 else None) for k, v in kw["ranges"].items()}
    return Problem(parts=["hex"], samples=samples, **kw)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=4000, help="samples per complex (4000)")
    ap.add_argument("--grid", type=int, default=7, help="grid points per parameter (7)")
    ap.add_argument("--trials", type=int, default=None, help="TPE evaluations per seed (default: the grid's)")
    ap.add_argument("--tpe-seeds", type=int, default=2, help="TPE seeds (2)")
    ap.add_argument("--throughput", type=int, default=8, help="evaluations timed for the rate (8)")
    ap.add_argument("--figure", default=str(Path(__file__).resolve().parents[1] / "docs" / "optimize.png"))
    args = ap.parse_args(argv)
    args.trials = args.trials or args.grid ** 2

    from ebcage.optimize.study import Problem, evaluate, run_study
    from ebcage.plotting.optimize import plot_curves

    print(f"# ebcage optimize benchmark, {time.strftime('%Y-%m-%d')}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, {args.samples} samples per evaluation, part hex, push +y")
    # throughput: one process (all core threads), and two processes of one thread each
    p = Problem("parallel-jaw", {"opening": (0.11, 0.16)}, parts=["hex"], samples=args.samples)
    designs = [{"opening": 0.11 + 0.05 * i / max(1, args.throughput - 1), "finger_length": 0.08}
               for i in range(args.throughput)]
    t0 = time.perf_counter()
    for d in designs:
        evaluate(p, d)
    serial = time.perf_counter() - t0
    with ProcessPoolExecutor(2) as ex:
        list(ex.map(evaluate, [p], [designs[0]], [1]))   # start the workers before timing
        t0 = time.perf_counter()
        list(ex.map(evaluate, [p] * len(designs), designs, [1] * len(designs)))
        pooled = time.perf_counter() - t0
    print(f"evaluations per minute: {60 * len(designs) / serial:.1f} (1 process), "
          f"{60 * len(designs) / pooled:.1f} (2 processes x 1 thread)")

    curves, rows = [], []
    for name in PROBLEMS:
        prob = _problem(name, args.samples)
        t0 = time.perf_counter()
        grid = run_study(prob, args.grid ** 2, sampler="grid", grid_points=args.grid, seed=0, threads=1)
        g_sec = time.perf_counter() - t0
        _, g_best = grid.history()
        curves.append((name, f"grid {args.grid}x{args.grid}", g_best))
        first = next(i + 1 for i, v in enumerate(g_best) if v >= g_best[-1])
        rows.append((name, f"grid {args.grid}x{args.grid}", len(g_best), float(g_best[-1]), g_sec,
                     f"{grid.best_spec}; its best after {first} evaluations"))
        for seed in range(args.tpe_seeds):
            t0 = time.perf_counter()
            tpe = run_study(prob, args.trials, sampler="tpe", seed=seed, threads=1)
            t_sec = time.perf_counter() - t0
            _, t_best = tpe.history()
            curves.append((name, f"TPE seed {seed}", t_best))
            # evaluations TPE needed to reach the grid's best, and its own final best
            hit = next((i + 1 for i, v in enumerate(t_best) if v >= g_best[-1]), None)
            own = next(i + 1 for i, v in enumerate(t_best) if v >= t_best[-1])
            rows.append((name, f"TPE seed {seed}", len(t_best), float(t_best[-1]), t_sec,
                         f"{tpe.best_spec}; its best after {own}, the grid's best "
                         + (f"after {hit} evaluations" if hit else "not reached")))
    print(f"{'problem':<14}{'search':<14}{'evals':>6}{'best':>10}{'seconds':>9}  design")
    for r in rows:
        print(f"{r[0]:<14}{r[1]:<14}{r[2]:>6}{r[3]:>10.4f}{r[4]:>9.1f}  {r[5]}")
    plot_curves(curves, args.figure, titles=TITLES)
    print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
