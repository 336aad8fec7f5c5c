"""End to end: the default synthesis of each scene in a fresh process, against CGAL's
triangulation of its 200k-sample lifted set (issue 24's target: at most 1.5 x).

    python -m benchmarks.end_to_end --scenes cup,L-push --repeat 2

Per scene, the fastest of ``--repeat`` fresh processes (nothing cached: each is a first run) of
``ebcage.synthesize(scene, seed=0)``: its wall and CPU seconds (both threads), ``timings["slices"]``
(what the slices add after the complex) and the slices' thread in brackets, the faster of two
triangulations of a 200k-sample run (``slices=0``) in the same process, and the best energy.
Scenes: ``benchmarks.quality.BUILDERS``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from typing import Dict, List, Optional


def one(name: str) -> Dict[str, object]:
    """One fresh run of ``name`` (in this process)."""
    sys.path[:0] = [".", "tests"]
    import ebcage
    from benchmarks.quality import BUILDERS
    scene, _ = BUILDERS[name]()
    c0, t0 = time.process_time(), time.perf_counter()
    res = ebcage.synthesize(scene, seed=0)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    tri = min(ebcage.synthesize(scene, seed=0, samples=200_000, slices=0).timings["triangulation"] for _ in range(2))
    return {"scene": name, "wall": wall, "cpu": cpu, "slices": res.timings.get("slices", 0.0),
            "thread": res.timings.get("slices_thread", 0.0), "triangulation": tri,
            "best": res.best.energy if res.cages else None}


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default="cup,L-push,butter-push,v-nested,comb-push,needle-trough")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.one)))
        return 0
    print("| scene | wall s | CPU s | slices after the complex s (thread) | 200k triangulation s | ratio | best |")
    print("|---|--:|--:|--:|--:|--:|--:|")
    for name in args.scenes.split(","):
        runs = [json.loads(subprocess.run([sys.executable, "-m", "benchmarks.end_to_end", "--one", name],
                                          check=True, capture_output=True, text=True).stdout.splitlines()[-1])
                for _ in range(args.repeat)]
        low = {k: min(r[k] for r in runs) for k in ("wall", "cpu", "slices", "thread", "triangulation")}
        best = "-" if runs[0]["best"] is None else f"{runs[0]['best']:.6g}"
        print(f"| {name} | {low['wall']:.2f} | {low['cpu']:.2f} | {low['slices']:.3f} ({low['thread']:.2f}) | "
              f"{low['triangulation']:.2f} | {low['wall'] / low['triangulation']:.2f} | {best} |",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
