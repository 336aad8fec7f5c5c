"""Quality per second (issue 12): best certified energy over a reference value against time,
for the sampled complex alone, the defaults (complex and exact slices) and refined sampling,
at equal total samples, on scenes of the hard kinds.

The reference is the lower of the potential of a closed-form escape path minus the pose's (the
cup's is exact; see tests/_scenes_quality.py) and the certified escape-path upper bound
(:func:`ebcage.escape.escape_path`: the route along the free slices, then lattices and the OMPL
planner if it is not within 2 % of the lower bound) from the best cage's pose.  Ratios are
therefore at most 1 when the bound is sound, and understate the quality where the reference is
only an upper bound of u*.  ``gap`` is the bracket that ``analyze`` gives at its defaults at the
best cage's pose: (upper - lower) / lower, at least (upper - lower) / u*.  For the nested-V scene
the secondary (ledge) cage is also compared with what ``analyze`` certifies at its pose from the
same complex.

Each row ends with the run's time over CGAL's regular triangulation of its own lifted set in
the same run (``x tri``) and the seconds of each stage (sampling, triangulation, alpha,
filtration, persistence, extraction, slices), so that a loaded machine's figures can still be
read as proportions; ``cpu s`` is the process's CPU time (both threads), ``cages`` the
cages reported and ``cplx`` those whose energy the complex's own bound gives (the slices'
is lower there: what fewer samples would lose).

Run: ``python -m benchmarks.quality [--samples 50000,200000] [--scenes cup,comb] [--seeds 0] [--modes default]``.
Prints a table; it is not a timed test.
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
from ebcage.analysis import analyze  # noqa: E402
from ebcage.synthesis import CageComplex  # noqa: E402


def reference(scene, level, pose, time_limit: float, lower: float) -> "tuple[Optional[float], str]":
    """(reference u* at ``pose``, where it comes from): the lower of the closed-form path's
    level and the certified escape path's (lattices, then the OMPL planner, whose level
    bisection starts at the certified ``lower``)."""
    from ebcage.escape import escape_path
    p = float(scene.potential_at(np.asarray(pose)))
    best, src = None, "none found"
    if level is not None:
        L = level(np.asarray(pose))
        if L is not None:
            best, src = L - p, "path (closed form)"
    esc = escape_path(scene, pose, time_limit=time_limit, good_enough=1.02 * lower, lower=lower)
    if esc.found and (best is None or esc.upper < best):
        best, src = esc.upper, f"escape path ({esc.method})"
    return best, src


def _extra_scenes() -> dict:
    """Scenes beyond the quality kinds: the demo's cup is one of those; a free-spinning complete
    cage (which the complex finds), the parallel-jaw push scene of the L, and the MIT butter part
    (637 vertices, from ../shared/data when it is there) pushed in parallel jaws."""
    from ebcage.library import scenes
    from ebcage.library.specs import compose_scene
    out = {"ring-spin": lambda: (scenes.load("ring-spin"), None),
           "L-push": lambda: (compose_scene("L:size=0.08", "parallel-jaw", "push:direction=0,1"), None)}
    butter = Path(__file__).resolve().parents[2] / "shared" / "data" / "mit-push-butter.json"
    if butter.exists():
        def butter_push():
            import json

            from ebcage.scene import Scene
            s = compose_scene("L:size=0.08", "parallel-jaw", "push:direction=0,1")
            poly = np.asarray(json.loads(butter.read_text())["polygon"], float)
            return Scene(poly - poly.mean(axis=0), s.gripper, s.potential, s.mass, "butter-push"), None
        out["butter-push"] = butter_push
    return out


BUILDERS = {**Q.BUILDERS, **_extra_scenes()}
MODES = {"complex": dict(slices=0), "default": {}, "refine": dict(slices=0)}
STAGES = ("sampling", "triangulation", "alpha", "filtration", "persistence", "extraction", "slices")


def stages(timings: dict, total: float) -> str:
    """The run over its triangulation, and each stage's seconds."""
    tri = timings.get("triangulation", 0.0)
    ratio = f"x{total / tri:.1f}" if tri > 0 else "x n/a"
    return ratio + " " + "/".join(f"{timings.get(k, 0.0):.2f}" for k in STAGES)


def run(names: List[str], budgets: List[int], seeds: List[int], refine: int, share: float,
        time_limit: float, modes: List[str]) -> None:
    print(f"{'scene':13s} {'mode':9s} {'samples':>8s} {'seed':>4s} {'colliding':>9s} {'seconds':>8s} {'cpu s':>7s} "
          f"{'cages':>5s} {'cplx':>4s} {'best':>10s} {'reference':>10s} {'ratio':>6s} {'by':>8s} {'gap':>6s}  "
          f"reference from; gap: "
          f"(upper - lower) / lower of `analyze` at its defaults, at the best pose; x tri; stages "
          f"({', '.join(STAGES)})")
    for name in names:
        scene, level = BUILDERS[name]()
        for n in budgets:
            for seed in seeds:
                for mode in modes:
                    opts = dict(MODES[mode], refine=refine if mode == "refine" else 0, refine_share=share)
                    label = f"refine={refine}" if mode == "refine" else mode
                    t0, c0 = time.perf_counter(), time.process_time()
                    cc = CageComplex(scene, samples=n, seed=seed, **opts)
                    res = cc.cages()
                    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
                    b = res.best
                    # the cages the complex's own bound certifies best (the slices miss or underrate them)
                    by_complex = sum(c.certified_by == "complex" and c.energy > 0 for c in res.cages)
                    head = (f"{name:13s} {label:9s} {n:8d} {seed:4d} {cc.colliding:9d} {dt:8.2f} {cpu:7.2f} "
                            f"{len(res.cages):5d} {by_complex:4d}")
                    times = stages(res.timings, dt)
                    if b is None or b.complete:
                        print(f"{head} {'none' if b is None else 'complete':>10s}  {times}", flush=True)
                        continue
                    ref, src = reference(scene, level, b.pose, time_limit, b.energy)
                    ratio = f"{b.energy / ref:6.3f}" if ref else "   n/a"
                    refs = f"{ref:10.4g}" if ref else f"{'n/a':>10s}"
                    a = analyze(scene, b.pose, cage_complex=cc)
                    gap = f"{(a.upper - a.lower) / a.lower:6.1%}" if a.upper is not None and a.lower > 0 else "   n/a"
                    print(f"{head} {b.energy:10.4g} {refs} {ratio} {b.certified_by:>8s} {gap}  {src}; {times}",
                          flush=True)
                    if name == "v-nested":
                        pocket = [c for c in res.cages if c.pose[1] > 0.06 and c.pose[0] < 0]
                        for c in pocket[:1]:
                            a = cc.escape_lower_bound(c.pose)
                            print(f"{'':13s} {'  ledge':9s} {'':8s} {'':4s} {'':9s} {'':8s} {'':7s} {'':5s} {'':4s} "
                                  f"{c.energy:10.4g} "
                                  f"{a:10.4g} {c.energy / a:6.3f}  analyze at the ledge cage's pose")


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", default="200000", help="comma-separated total budgets (default 200000)")
    ap.add_argument("--scenes", default=",".join(Q.BUILDERS),
                    help="comma-separated scene names (default the quality kinds; also "
                    f"{', '.join(_extra_scenes())})")
    ap.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
    ap.add_argument("--refine", type=int, default=1, help="rounds of the refined runs (default 1)")
    ap.add_argument("--share", type=float, default=0.4, help="refinement share of the budget (default 0.4)")
    ap.add_argument("--time-limit", type=float, default=30.0, help="escape-path search budget (s)")
    ap.add_argument("--modes", default="complex,default,refine",
                    help="comma-separated: complex (slices off), default (the defaults: complex and slices), "
                         "refine (slices off, --refine rounds)")
    a = ap.parse_args(argv)
    run(a.scenes.split(","), [int(v) for v in a.samples.split(",")], [int(v) for v in a.seeds.split(",")],
        a.refine, a.share, a.time_limit, a.modes.split(","))
    return 0


if __name__ == "__main__":
    sys.exit(main())
