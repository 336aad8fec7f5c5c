"""Benchmark of the EBCS-2D pipeline: per-stage wall times, peak memory, sizes, best energy.

Each size runs in a fresh subprocess so that the peak resident memory is that run's own.

    python -m benchmarks.run                 # cup: s = 50k, 200k, 400k
    python -m benchmarks.run --sizes 12500,25000,50000,100000,200000,400000,1000000 --scenes cup,v-gravity
    python -m benchmarks.run --json out.json

Not a test: it prints numbers.  The triangulation "floor" is the CGAL insertion time of the
same lifted weighted points inside the run; "x floor" is end-to-end time over it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time

STAGES = ("sampling", "triangulation", "alpha", "filtration", "persistence", "extraction", "total")


def one_run(scene: str, samples: int, seed: int, rule: str) -> dict:
    import resource

    import ebcage
    from ebcage import scenes
    s = scenes.load(scene)
    t0 = time.perf_counter()
    res = ebcage.synthesize(s, samples=samples, seed=seed, filtration=rule)
    wall = time.perf_counter() - t0
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    best = res.best
    return {"scene": scene, "samples": samples, "seed": seed, "filtration": rule,
            "timings": res.timings, "wall": wall, "peak_mb": peak_kb / 1024.0,
            "colliding": res.stats["colliding"], "lifted": res.stats["lifted_points"],
            "tetrahedra": res.stats["tetrahedra"], "voids": res.stats["voids"],
            "cages": len(res.cages),
            "best_energy": None if best is None else (None if best.complete else best.energy)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="50000,200000,400000")
    ap.add_argument("--scenes", default="cup")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--filtration", default="sharp")
    ap.add_argument("--json", default=None, help="also write the rows as JSON here")
    ap.add_argument("--one", nargs=2, metavar=("SCENE", "SAMPLES"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(one_run(args.one[0], int(args.one[1]), args.seed, args.filtration)))
        return 0
    sizes = [int(float(x)) for x in args.sizes.split(",")]
    rows = []
    head = (f"{'scene':<10}{'samples':>9}{'collid.':>8}{'lifted':>8}{'tets':>9}" +
            "".join(f"{k[:6]:>8}" for k in STAGES) + f"{'x floor':>8}{'peak MB':>9}{'best u':>9}")
    print(f"# ebcage benchmark, {time.strftime('%Y-%m-%d')}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, filtration {args.filtration}; times in seconds")
    print(head)
    for scene in args.scenes.split(","):
        for n in sizes:
            p = subprocess.run([sys.executable, "-m", "benchmarks.run", "--one", scene, str(n),
                                "--seed", str(args.seed), "--filtration", args.filtration],
                               capture_output=True, text=True)
            if p.returncode != 0:
                print(f"{scene:<10}{n:>9}  failed: {p.stderr.strip().splitlines()[-1:]}")
                continue
            r = json.loads(p.stdout.strip().splitlines()[-1])
            rows.append(r)
            t = r["timings"]
            floor = t["triangulation"]
            be = "-" if r["best_energy"] is None else f"{r['best_energy']:.4f}"
            print(f"{scene:<10}{n:>9}{r['colliding']:>8}{r['lifted']:>8}{r['tetrahedra']:>9}" +
                  "".join(f"{t[k]:>8.3f}" for k in STAGES) + f"{t['total'] / floor:>8.2f}"
                  f"{r['peak_mb']:>9.0f}{be:>9}", flush=True)
    if len(rows) >= 2:
        import numpy as np
        for scene in args.scenes.split(","):
            rs = [r for r in rows if r["scene"] == scene]
            if len(rs) >= 2:
                k = np.polyfit(np.log([r["samples"] for r in rs]), np.log([r["timings"]["total"] for r in rs]), 1)[0]
                print(f"# {scene}: runtime ~ s^{k:.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"date": time.strftime("%Y-%m-%d"), "cores": os.cpu_count(), "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
