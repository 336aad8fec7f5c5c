"""Seconds of the exact slices alone (issue 24): a :class:`~ebcage.slices.SliceGraph` built at
the defaults (90 slabs) on interlocking non-convex parts and on a 2,000-vertex part against a
500-vertex gripper, with the bound it gives at the part's resting pose.

Each row: the scene, its part and gripper vertices, the convex pieces the slices use (after
any inner approximation, which is named), the process CPU seconds and wall seconds of the
build (the graph's slabs, seams, witnesses and union-find), its triangles and the lower bound
at the resting pose.  CPU seconds are the figure to compare on a loaded machine.

Run: ``python -m benchmarks.slices_speed [--scenes sawtooth,screw,comb,cup,big] [--slabs 90] [--threads 0]``
(``--threads 1``: the slices in one thread; 0, the default: their pool on every core).
Not a timed test: it prints a table.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import List, Optional

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import _scenes_quality as Q  # noqa: E402
from ebcage.slices import SliceGraph  # noqa: E402
from ebcage.slices._graph import slice_shapes  # noqa: E402


def scene_of(name: str):
    """A quality scene by name, or ``big``: the 2,000-vertex star in the 500-vertex wavy cup."""
    if name == "big":
        from test_slices_sizes import big_scene
        return big_scene()
    return Q.BUILDERS[name]()[0]


def run(names: List[str], slabs: int, threads: int = 0) -> None:
    print(f"{'scene':10s} {'part':>5s} {'grip':>5s} {'pieces':>9s} {'cpu s':>7s} {'wall s':>7s} {'triangles':>9s} "
          f"{'bound at rest':>13s}  simplified")
    for name in names:
        s = scene_of(name)
        shapes = slice_shapes(s)
        c0, w0 = time.process_time(), time.perf_counter()
        g = SliceGraph(s, slabs, threads=threads)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        c = s.centroid
        u = g.lower_bound(np.array([[c[0], c[1] + 1e-6, 0.0]]))[0]
        pieces = f"{len(shapes.part_pieces)}x{len(shapes.gripper_pieces)}"
        grip = sum(len(p) for p in s.gripper)
        print(f"{name:10s} {len(s.polygon):5d} {grip:5d} {pieces:>9s} {cpu:7.2f} {wall:7.2f} {g.triangles:9d} "
              f"{u:13.5g}  {shapes.simplified or '-'}", flush=True)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="sawtooth,screw,comb,cup,big",
                    help="comma-separated scene names (big: 2,000 vs 500 vertices)")
    ap.add_argument("--slabs", type=int, default=90, help="slabs over the turn (default 90, the synthesis's)")
    ap.add_argument("--threads", type=int, default=0, help="threads of the slices (default 0: every core)")
    a = ap.parse_args(argv)
    run(a.scenes.split(","), a.slabs, a.threads)
    return 0


if __name__ == "__main__":
    sys.exit(main())
