"""Benchmark suite of the EBCS-2D pipeline (issue 6).

    python -m benchmarks.run            # full suite: cup and v-gravity, s = 12.5k .. 1M (~4 min, 2 cores)
    python -m benchmarks.run --quick    # cup only, s = 50k, 200k, 400k (~1.5 min)
    python -m benchmarks.run --sizes 50000,200000 --scenes v-gravity --no-gudhi --no-efficiency

Every measurement runs in a fresh subprocess so that its peak resident memory (ru_maxrss)
is its own.  Sections:

1. Pipeline table: per-stage wall times of the default pipeline (periodic, ``sharp``),
   colliding and lifted points, tetrahedra, voids, best energy, peak memory; plus the
   floor: CGAL's regular triangulation alone of the same lifted weighted points, timed
   separately through the core (``_core.regular_complex(...).seconds_triangulation``,
   after the pipeline's own complex has been freed); "x floor" = end-to-end / floor.
2. GUDHI baseline (``benchmarks/gudhi_pipeline.py``) at s <= --gudhi-max (400k), against
   ``ebcage.synthesize(..., periodic=False)`` on the same samples and seed (GUDHI has no
   periodic identification).  Both best energies must agree within 1e-9 relative and both
   H2 diagrams must agree, else the run fails (exit status 1).
3. Sample efficiency: best energy at each s over its value at the largest s of the
   efficiency sizes (<= --eff-max, 200k), per seed, averaged over --seeds (5).
4. Speed targets, PASS/FAIL with the measured numbers.
5. Profile: cProfile of the pipeline runs at --profile-sizes (top functions by own time),
   with the stages split into their parts.

Results: ``--json`` (default ``benchmarks/results/latest.json``), a markdown table for the
README (``latest.md`` beside it) and ``efficiency.png``.  Not a test: it prints numbers.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Dict, List, Optional

STAGES = ("sampling", "triangulation", "alpha", "filtration", "persistence", "extraction", "total")
FULL_SIZES = "12500,25000,50000,100000,200000,400000,1000000"
QUICK_SIZES = "50000,200000,400000"
RESULTS = Path(__file__).resolve().parent / "results"
ROOT = Path(__file__).resolve().parent.parent
REL_TOL = 1e-9

TARGET_200K_SECONDS = 4.0
TARGET_FLOOR_RATIO = 2.5
TARGET_GUDHI_SPEEDUP = 20.0
TARGET_1M_MB = 8 * 1024.0


# ----------------------------------------------------------------------------- workers
def _peak_mb() -> float:
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB


def _energy(cage) -> Optional[float]:
    """JSON-safe energy: None for no cage, "inf" for a complete cage."""
    if cage is None:
        return None
    return "inf" if math.isinf(cage.energy) else float(cage.energy)


def _profile_top(prof, n: int = 14) -> List[Dict[str, Any]]:
    import pstats
    st = pstats.Stats(prof)
    rows = []
    for (file, line, fn), (cc, nc, tt, ct, _) in st.stats.items():
        if "_imp." in fn or "importlib" in file or "<frozen" in file:
            continue  # lazy imports
        where = fn if file == "~" else f"{Path(file).name}:{line}({fn})"
        rows.append({"function": where, "calls": nc, "tottime": tt, "cumtime": ct})
    rows.sort(key=lambda r: -r["tottime"])
    return rows[:n]


def worker_pipeline(scene: str, samples: int, seed: int, rule: str, periodic: bool, floor: bool,
                    profile: bool, diagram: Optional[str], repeat: int = 1) -> Dict[str, Any]:
    """End-to-end runs (what ``ebcage.synthesize`` does: a CageComplex and its cages), best of
    ``repeat`` (the machine is shared); peak memory is that of the first run."""
    import gc

    import numpy as np

    from ebcage import _core
    from ebcage.library import scenes
    from ebcage.synthesis import CageComplex
    s = scenes.load(scene)
    best = None
    walls = []
    for i in range(max(1, repeat)):
        prof = None
        if profile and i == 0:
            import cProfile
            prof = cProfile.Profile()
            prof.enable()
        t0, c0 = time.perf_counter(), time.process_time()
        # the sampled complex's pipeline (the slice certificate, sample-independent, is timed
        # by benchmarks/quality.py)
        cc = CageComplex(s, samples=samples, seed=seed, periodic=periodic, slices=0)
        res = cc.cages(rule=rule)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if prof is not None:
            prof.disable()
        walls.append(res.timings["total"])
        out: Dict[str, Any] = {
            "scene": scene, "samples": samples, "seed": seed, "filtration": rule, "periodic": periodic,
            "timings": res.timings, "wall": wall, "cpu": cpu,
            "parts": {"dual_graph": cc.timings["dual_graph"], "centroids": cc.timings["centroids"],
                      "core_triangulation": cc.complex.seconds_triangulation,
                      "core_alpha": cc.complex.seconds_alpha},
            "colliding": res.stats["colliding"], "lifted": res.stats["lifted_points"],
            "tetrahedra": res.stats["tetrahedra"], "nodes": res.stats["nodes"], "edges": res.stats["edges"],
            "voids": res.stats["voids"], "cages": len(res.cages), "best_energy": _energy(res.best)}
        if i == 0:
            peak = _peak_mb()
            if prof is not None:
                prof_top = _profile_top(prof)
            if diagram:
                p = res.pairs
                keep = p.persistence > 0
                np.savez(diagram, birth=p.birth[keep], death=p.death[keep])
        if best is None or out["timings"]["total"] < best["timings"]["total"]:
            best = out
        if floor or i + 1 < repeat:
            pts, w = cc.lifted.points, cc.lifted.weights
            del res, cc
            gc.collect()
    best["peak_mb"] = peak
    best["repeats"] = walls
    if profile:
        best["profile"] = prof_top
    if floor:
        fl = []
        for i in range(max(1, repeat)):
            t1 = time.perf_counter()
            core = _core.regular_complex(pts, w, 0)
            fl.append({"seconds_triangulation": core.seconds_triangulation,
                       "seconds_alpha": core.seconds_alpha, "wall": time.perf_counter() - t1,
                       "tetrahedra": int(len(core.tets))})
            del core
        best["floor"] = min(fl, key=lambda f: f["seconds_triangulation"])
        best["floor"]["repeats"] = [f["seconds_triangulation"] for f in fl]
    return best


def worker_gudhi(scene: str, samples: int, seed: int, diagram: Optional[str]) -> Dict[str, Any]:
    import numpy as np

    from benchmarks import gudhi_pipeline
    from ebcage.library import scenes
    from ebcage.synthesis.lifting import lift
    from ebcage.synthesis.sampling import region_draws, sample_collisions
    s = scenes.load(scene)
    t0 = time.perf_counter()
    # the draws and the lift of CageComplex's defaults: copies 2, lambda 1, eps 1e-9 l, nu 0.99
    hits = sample_collisions(s, region_draws(s, samples), seed, 0)
    lifted = lift(hits.poses, hits.depth, s.rho, 1.0, 2, 1e-9 * s.half_width, 0.99)
    sampling = time.perf_counter() - t0
    r = gudhi_pipeline.run(s, lifted, (0.0, lifted.height))
    birth, death = r.pop("diagram")
    if diagram:
        keep = birth - death > 0
        np.savez(diagram, birth=birth[keep], death=death[keep])
    r["timings"] = dict(sampling=sampling, **r["timings"])
    r["timings"]["total"] += sampling
    r["by_dim"] = None if r["by_dim"] is None else [int(x) for x in r["by_dim"]]
    be = r["best_energy"]
    r.update(scene=scene, samples=samples, seed=seed, lifted=int(len(lifted.points)),
             colliding=int(len(hits.poses)), peak_mb=_peak_mb(),
             best_energy=None if be is None else ("inf" if math.isinf(be) else float(be)))
    return r


def worker_efficiency(scene: str, sizes: List[int], seeds: List[int], rule: str) -> Dict[str, Any]:
    import ebcage
    from ebcage.library import scenes
    s = scenes.load(scene)
    out = {}
    for seed in seeds:
        out[str(seed)] = [_energy(ebcage.synthesize(s, samples=n, seed=seed, filtration=rule, slices=0).best)
                          for n in sizes]
    return {"scene": scene, "sizes": sizes, "energies": out}


# ----------------------------------------------------------------------------- driver
PUSH_SAMPLES = 200_000


def worker_push(samples: int, seed: int) -> Dict[str, Any]:
    """Push sweep on v-push: the shared build against the per-direction work."""
    from ebcage.library import scenes
    from ebcage.pushing import push_sweep
    res = push_sweep(scenes.load("v-push"), directions=5, samples=samples, seed=seed, slices=0)
    return {"build": res.timings["build"], "per_direction": res.timings["per_direction"],
            "total": res.timings["total"], "cages": len(res.cages)}


def spawn(args: List[str]) -> Dict[str, Any]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    p = subprocess.run([sys.executable, "-m", "benchmarks.run", *args], capture_output=True, text=True,
                       cwd=str(ROOT), env=env)
    if p.returncode != 0:
        tail = (p.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise RuntimeError(f"worker {' '.join(args)} failed: {tail}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def kilo(n: int) -> str:
    return f"{n / 1000:g}k" if n < 1_000_000 else f"{n / 1e6:g}M"


def loadavg() -> Optional[List[float]]:
    try:
        return [float(x) for x in Path("/proc/loadavg").read_text().split()[:3]]
    except (OSError, ValueError):
        return None


def fmt_u(u) -> str:
    if u is None:
        return "-"
    return "inf" if u == "inf" else f"{u:.4f}"


def as_float(u) -> float:
    if u is None:
        return float("nan")
    return math.inf if u == "inf" else float(u)


def fit_exponent(rows: List[Dict[str, Any]], smin: int = 0) -> Optional[float]:
    import numpy as np
    rs = [r for r in rows if r["samples"] >= smin]
    if len(rs) < 2:
        return None
    return float(np.polyfit(np.log([r["samples"] for r in rs]),
                            np.log([r["timings"]["total"] for r in rs]), 1)[0])


def energies_agree(a, b) -> bool:
    if a is None or b is None or a == "inf" or b == "inf":
        return a == b
    return abs(a - b) <= REL_TOL * max(abs(a), abs(b), 1e-300)


def diagram_difference(b1, e1, b2, e2, rel_tol: float = REL_TOL) -> str:
    """'' when two H2 diagrams (births, deaths; pairs of positive persistence) agree, else why not.

    Robust to rounding: births equal within ``rel_tol`` (of the diagrams' scale) form one
    cluster (clustered on both diagrams together), and within a cluster the sorted deaths are
    compared, so two births that differ in the 13th digit cannot pair a point with the wrong
    death.  A real difference (a missing, extra or moved point) still shows.
    """
    import numpy as np
    b1, e1, b2, e2 = (np.asarray(v, float) for v in (b1, e1, b2, e2))
    if len(b1) != len(b2):
        return f"{len(b1)} pairs in ebcage, {len(b2)} in GUDHI"
    if len(b1) == 0:
        return ""
    finite = np.concatenate([b1, b2, e1, e2])
    finite = finite[np.isfinite(finite)]
    tol = rel_tol * max(float(np.abs(finite).max()) if finite.size else 1.0, 1e-300) + 1e-12
    births = np.concatenate([b1, b2])
    order = np.argsort(births, kind="stable")
    sb = births[order]
    gap = np.ones(len(sb), dtype=bool)
    with np.errstate(invalid="ignore"):  # inf - inf: equal births, caught by ==
        gap[1:] = ~((sb[1:] == sb[:-1]) | (np.abs(sb[1:] - sb[:-1]) <= tol))
    cluster = np.empty(len(births), dtype=np.int64)
    cluster[order] = np.cumsum(gap)
    c1, c2 = cluster[:len(b1)], cluster[len(b1):]
    o1, o2 = np.lexsort((e1, c1)), np.lexsort((e2, c2))
    if not np.array_equal(c1[o1], c2[o2]):
        bad = int(np.count_nonzero(c1[o1] != c2[o2]))
        return f"{bad} of {len(b1)} births differ"
    d1, d2 = e1[o1], e2[o2]
    with np.errstate(invalid="ignore"):
        close = (d1 == d2) | (np.abs(d1 - d2) <= tol)
    if not close.all():
        return f"{int(np.count_nonzero(~close))} of {len(b1)} deaths differ"
    return ""


def diagrams_agree(f_ebcage: str, f_gudhi: str) -> str:
    """'' when the two H2 diagrams stored in ``.npz`` files agree, else why not."""
    import numpy as np
    d = []
    for f in (f_ebcage, f_gudhi):
        z = np.load(f)
        b, e = z["birth"], z["death"]
        keep = (b - e) > 1e-12 * np.maximum(1.0, np.abs(np.where(np.isinf(b), e, b)))
        d.append((b[keep], e[keep]))
    (b1, e1), (b2, e2) = d
    return diagram_difference(b1, e1, b2, e2)


def text_table(cols: List[str], lines: List[List[str]]) -> List[str]:
    """Fixed-width columns, so that rows printed one by one line up."""
    w = [10] + [max(len(c), 9) for c in cols[1:]]
    fmt = lambda c: " ".join(x.ljust(w[0]) if i == 0 else x.rjust(w[i]) for i, x in enumerate(c))  # noqa: E731
    return [fmt(cols)] + [fmt(c) for c in lines]


def pipeline_table(rows: List[Dict[str, Any]], md: bool) -> List[str]:
    cols = ["scene", "samples", "colliding", "lifted", "tets", "voids"] + \
           [k if k != "total" else "total s" for k in STAGES] + ["cpu/wall", "floor", "x floor", "peak MB", "best u"]
    lines = []
    for r in rows:
        t = r["timings"]
        fl = r.get("floor", {}).get("seconds_triangulation")
        lines.append([r["scene"], f"{r['samples']:,}", f"{r['colliding']:,}", f"{r['lifted']:,}",
                      f"{r['tetrahedra']:,}", f"{r['voids']:,}"] + [f"{t[k]:.3f}" for k in STAGES] +
                     [f"{r['cpu'] / r['wall']:.2f}", "-" if fl is None else f"{fl:.3f}",
                      "-" if fl is None else f"{t['total'] / fl:.2f}",
                      f"{r['peak_mb']:.0f}", fmt_u(r["best_energy"])])
    if md:
        out = ["| " + " | ".join(cols) + " |", "|" + "|".join(["---"] + ["--:"] * (len(cols) - 1)) + "|"]
        return out + ["| " + " | ".join(c) + " |" for c in lines]
    return text_table(cols, lines)


def gudhi_table(pairs: List[Dict[str, Any]], md: bool) -> List[str]:
    cols = ["scene", "samples", "tets", "H2 pairs", "GUDHI alpha", "read", "values", "tree", "persist.",
            "extract", "GUDHI total", "GUDHI MB", "ebcage np s", "ebcage np MB", "GUDHI/np",
            "GUDHI/periodic", "best u (np)", "agree"]
    lines = []
    for p in pairs:
        g, e = p["gudhi"], p["ebcage_np"]
        t = g["timings"]
        per = p.get("ebcage_periodic_total")
        lines.append([p["scene"], f"{p['samples']:,}", f"{g['tetrahedra']:,}", f"{g['pairs_h2']:,}",
                      f"{t['alpha_complex']:.2f}", f"{t['read_tree']:.2f}", f"{t['filtration_values']:.2f}",
                      f"{t['simplex_tree']:.2f}", f"{t['persistence']:.2f}", f"{t['extraction']:.2f}",
                      f"{t['total']:.2f}", f"{g['peak_mb']:.0f}", f"{e['timings']['total']:.3f}",
                      f"{e['peak_mb']:.0f}", f"{t['total'] / e['timings']['total']:.1f}",
                      "-" if per is None else f"{t['total'] / per:.1f}", fmt_u(e["best_energy"]),
                      "yes" if p["ok"] else "NO"])
    if md:
        out = ["| " + " | ".join(cols) + " |", "|" + "|".join(["---"] + ["--:"] * (len(cols) - 1)) + "|"]
        return out + ["| " + " | ".join(c) + " |" for c in lines]
    return text_table(cols, lines)


def efficiency_summary(eff: List[Dict[str, Any]]) -> Dict[str, Any]:
    import numpy as np
    out = {}
    for e in eff:
        sizes = e["sizes"]
        U = np.array([[as_float(u) for u in e["energies"][k]] for k in sorted(e["energies"], key=int)])
        ratio = U / U[:, -1:]
        out[e["scene"]] = {"sizes": sizes, "seeds": [int(k) for k in sorted(e["energies"], key=int)],
                           "energies": U.tolist(), "mean_energy": np.nanmean(U, axis=0).tolist(),
                           "ratio_mean": np.nanmean(ratio, axis=0).tolist(),
                           "ratio_std": np.nanstd(ratio, axis=0).tolist(),
                           "ratio_min": np.nanmin(ratio, axis=0).tolist(),
                           "ratio_max": np.nanmax(ratio, axis=0).tolist()}
    return out


def plot_efficiency(summary: Dict[str, Any], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(figsize=(6, 4))
    for scene, s in summary.items():
        x = np.array(s["sizes"], float)
        m, lo, hi = (np.array(s[k]) for k in ("ratio_mean", "ratio_min", "ratio_max"))
        ax.errorbar(x, m, yerr=[m - lo, hi - m], marker="o", capsize=3,
                    label=f"{scene} ({len(s['seeds'])} seeds, min-max)")
    ax.set_xscale("log")
    sizes = sorted({n for s in summary.values() for n in s["sizes"]})
    ax.set_xticks(sizes, [kilo(n) for n in sizes])
    ax.minorticks_off()
    ax.set_xlabel("samples s")
    ax.set_ylabel(f"best energy / best energy at s = {max(max(s['sizes']) for s in summary.values()):,}")
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_title("EBCS-2D sample efficiency (periodic, sharp)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help=f"cup only, s = {QUICK_SIZES}")
    ap.add_argument("--sizes", default=None, help=f"comma-separated sample counts (default {FULL_SIZES})")
    ap.add_argument("--scenes", default=None, help="comma-separated built-in scenes (default cup,v-gravity)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--filtration", default="sharp")
    ap.add_argument("--json", default=str(RESULTS / "latest.json"), help="write everything here (JSON)")
    ap.add_argument("--md", default=None, help="markdown tables (default: latest.md beside --json)")
    ap.add_argument("--gudhi-max", type=int, default=400_000, help="largest s for the GUDHI baseline")
    ap.add_argument("--no-gudhi", action="store_true")
    ap.add_argument("--eff-max", type=int, default=200_000, help="largest s of the efficiency study")
    ap.add_argument("--seeds", type=int, default=5, help="seeds of the efficiency study")
    ap.add_argument("--no-efficiency", action="store_true")
    ap.add_argument("--profile-sizes", default="200000,1000000", help="sizes profiled with cProfile")
    ap.add_argument("--repeat", type=int, default=None,
                    help="best of N runs per size (default 3 for s <= 200k, 2 for s <= 400k, else 1)")
    # internal: worker modes
    ap.add_argument("--one", nargs=2, metavar=("SCENE", "SAMPLES"), help=argparse.SUPPRESS)
    ap.add_argument("--nonperiodic", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--floor", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--profile", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--diagram", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--gudhi-one", nargs=2, metavar=("SCENE", "SAMPLES"), help=argparse.SUPPRESS)
    ap.add_argument("--eff-one", nargs=3, metavar=("SCENE", "SIZES", "SEEDS"), help=argparse.SUPPRESS)
    ap.add_argument("--push-one", type=int, metavar="SAMPLES", help=argparse.SUPPRESS)
    ap.add_argument("--no-push", action="store_true", help="skip the push-direction overhead measurement")
    args = ap.parse_args(argv)
    if args.push_one:
        print(json.dumps(worker_push(args.push_one, args.seed)))
        return 0

    if args.one:
        print(json.dumps(worker_pipeline(args.one[0], int(args.one[1]), args.seed, args.filtration,
                                         not args.nonperiodic, args.floor, args.profile, args.diagram,
                                         args.repeat or 1)))
        return 0
    if args.gudhi_one:
        print(json.dumps(worker_gudhi(args.gudhi_one[0], int(args.gudhi_one[1]), args.seed, args.diagram)))
        return 0
    if args.eff_one:
        print(json.dumps(worker_efficiency(args.eff_one[0], [int(x) for x in args.eff_one[1].split(",")],
                                           [int(x) for x in args.eff_one[2].split(",")], args.filtration)))
        return 0

    sizes = [int(float(x)) for x in (args.sizes or (QUICK_SIZES if args.quick else FULL_SIZES)).split(",")]
    scene_names = (args.scenes or ("cup" if args.quick else "cup,v-gravity")).split(",")
    profile_sizes = {int(float(x)) for x in args.profile_sizes.split(",") if x}
    reps = lambda n: args.repeat or (3 if n <= 200_000 else 2 if n <= 400_000 else 1)  # noqa: E731
    json_path = Path(args.json)
    md_path = Path(args.md) if args.md else json_path.with_suffix(".md")
    json_path.parent.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    failures: List[str] = []
    meta = {"date": time.strftime("%Y-%m-%d %H:%M"), "machine": platform.processor() or platform.machine(),
            "cores": os.cpu_count(), "python": platform.python_version(), "filtration": args.filtration,
            "seed": args.seed, "sizes": sizes, "scenes": scene_names, "loadavg_start": loadavg()}
    try:
        import ebcage
        meta["ebcage"] = ebcage.__version__
        import gudhi
        meta["gudhi"] = gudhi.__version__
    except ImportError:
        pass
    print(f"# ebcage benchmark {meta['date']}, {meta['machine']}, {meta['cores']} cores, "
          f"filtration {args.filtration}, seed {args.seed}; times in seconds (best of --repeat), memory = peak "
          f"RSS per process; load average at start {meta['loadavg_start']}")

    # 1. pipeline + floor -------------------------------------------------------------
    print("\n## 1. Pipeline (periodic) and triangulation floor")
    rows: List[Dict[str, Any]] = []
    printed = 0
    for scene in scene_names:
        for n in sizes:
            extra = ["--floor", "--repeat", str(reps(n))] + (["--profile"] if n in profile_sizes else [])
            try:
                r = spawn(["--one", scene, str(n), "--seed", str(args.seed), "--filtration", args.filtration,
                           *extra])
            except RuntimeError as e:
                failures.append(str(e))
                print(f"{scene} {n}: {e}", flush=True)
                continue
            rows.append(r)
            tab = pipeline_table(rows, md=False)
            if printed == 0:
                print(tab[0])
            print(tab[-1], flush=True)
            printed += 1
    exps = {}
    for scene in scene_names:
        rs = [r for r in rows if r["scene"] == scene]
        exps[scene] = {"all": fit_exponent(rs), "s>=100k": fit_exponent(rs, 100_000)}
        if exps[scene]["all"] is not None:
            k100 = exps[scene]["s>=100k"]
            print(f"# {scene}: runtime ~ s^{exps[scene]['all']:.2f} over all sizes"
                  + ("" if k100 is None else f", s^{k100:.2f} over s >= 100k"))

    # 2. GUDHI baseline ---------------------------------------------------------------
    gpairs: List[Dict[str, Any]] = []
    if not args.no_gudhi:
        try:
            import gudhi  # noqa: F401
        except ImportError:
            print("\n## 2. GUDHI baseline: skipped, gudhi is not installed")
            args.no_gudhi = True
    if not args.no_gudhi:
        gs = [n for n in sizes if n <= args.gudhi_max]
        skipped = [n for n in sizes if n > args.gudhi_max]
        print(f"\n## 2. GUDHI baseline (non-periodic, s <= {args.gudhi_max:,})"
              + (f"; skipped at s = {', '.join(f'{n:,}' for n in skipped)} (--gudhi-max: its memory and"
                 " time grow like ebcage's x 10-20; about 1 GB at 200k)" if skipped else ""))
        with tempfile.TemporaryDirectory(prefix="ebcage-bench-") as tmp:
            for scene in scene_names:
                for n in gs:
                    fe, fg = os.path.join(tmp, f"e{scene}{n}.npz"), os.path.join(tmp, f"g{scene}{n}.npz")
                    try:
                        e = spawn(["--one", scene, str(n), "--seed", str(args.seed), "--filtration", "sharp",
                                   "--nonperiodic", "--diagram", fe, "--repeat", str(reps(n))])
                        g = spawn(["--gudhi-one", scene, str(n), "--seed", str(args.seed), "--diagram", fg])
                    except RuntimeError as err:
                        failures.append(str(err))
                        print(f"{scene} {n}: {err}", flush=True)
                        continue
                    why = []
                    if g["lifted"] != e["lifted"]:
                        why.append(f"lifted points differ ({g['lifted']} vs {e['lifted']})")
                    if not energies_agree(e["best_energy"], g["best_energy"]):
                        why.append(f"best energy: ebcage {e['best_energy']}, GUDHI {g['best_energy']}")
                    d = diagrams_agree(fe, fg)
                    if d:
                        why.append(f"H2 diagrams: {d}")
                    per = next((r["timings"]["total"] for r in rows
                                if r["scene"] == scene and r["samples"] == n), None)
                    p = {"scene": scene, "samples": n, "gudhi": g, "ebcage_np": e, "ebcage_periodic_total": per,
                         "ok": not why, "mismatch": why}
                    gpairs.append(p)
                    tab = gudhi_table(gpairs, md=False)
                    if len(gpairs) == 1:
                        print(tab[0])
                    print(tab[-1], flush=True)
                    if why:
                        msg = f"GUDHI MISMATCH at {scene} s={n}: " + "; ".join(why)
                        print("!!! " + msg, flush=True)
                        failures.append(msg)
        if gpairs:
            print("# GUDHI/np: GUDHI pipeline total over ebcage.synthesize(periodic=False) total, same samples;"
                  " GUDHI/periodic: over the default periodic pipeline (section 1).  Both include sampling.")
            print("# GUDHI stages: alpha = AlphaComplex + create_simplex_tree; read = tets and A out of the tree"
                  " (Python loop); values = our sharp filtration; tree = insert_batch; persist. ="
                  " compute_persistence + H2 pairs; extract = void search (Python BFS).")

    # 3. sample efficiency ------------------------------------------------------------
    eff_summary: Dict[str, Any] = {}
    if not args.no_efficiency:
        es = [n for n in sizes if n <= args.eff_max]
        seeds = list(range(args.seeds))
        print(f"\n## 3. Sample efficiency: best energy / best energy at s = {max(es):,}, "
              f"mean over seeds {seeds} (periodic, {args.filtration})")
        effs = []
        for scene in scene_names:
            try:
                effs.append(spawn(["--eff-one", scene, ",".join(map(str, es)), ",".join(map(str, seeds)),
                                   "--filtration", args.filtration]))
            except RuntimeError as err:
                failures.append(str(err))
                print(f"{scene}: {err}")
        eff_summary = efficiency_summary(effs)
        print(f"{'scene':<10}" + "".join(f"{n:>11,}" for n in es))
        for scene, s in eff_summary.items():
            print(f"{scene:<10}" + "".join(f"{m:>7.3f}±{d:<3.2f}" for m, d in zip(s["ratio_mean"], s["ratio_std"])))
            print(f"{'  mean u':<10}" + "".join(f"{u:>11.4f}" for u in s["mean_energy"]))
        if eff_summary:
            plot_efficiency(eff_summary, json_path.parent / "efficiency.png")
            print(f"# plot: {json_path.parent / 'efficiency.png'}")

    # 4. targets ----------------------------------------------------------------------
    print("\n## 4. Speed targets")
    targets = []

    def target(name, ok, detail):
        status = "SKIP" if ok is None else ("PASS" if ok else "FAIL")
        targets.append({"target": name, "status": status, "detail": detail})
        print(f"{status}  {name}: {detail}")

    r200 = [r for r in rows if r["samples"] == 200_000]
    target(f"s = 200k end to end <= {TARGET_200K_SECONDS:g} s",
           all(r["timings"]["total"] <= TARGET_200K_SECONDS for r in r200) if r200 else None,
           ", ".join(f"{r['scene']} {r['timings']['total']:.2f} s" for r in r200) or "not measured")
    big = [r for r in rows if r["samples"] >= 200_000 and "floor" in r]
    ratio = lambda r: r["timings"]["total"] / r["floor"]["seconds_triangulation"]  # noqa: E731
    target(f"end to end <= {TARGET_FLOOR_RATIO:g} x triangulation floor for s >= 200k",
           all(ratio(r) <= TARGET_FLOOR_RATIO for r in big) if big else None,
           ", ".join(f"{r['scene']} {kilo(r['samples'])} {ratio(r):.2f}x" for r in big) or "not measured")
    gok = [p for p in gpairs if p["ok"]]
    if gok:
        top = max(p["samples"] for p in gok)
        at = [p for p in gok if p["samples"] == top]
        sp = lambda p: p["gudhi"]["timings"]["total"] / p["ebcage_np"]["timings"]["total"]  # noqa: E731
        spp = lambda p: (p["gudhi"]["timings"]["total"] / p["ebcage_periodic_total"]  # noqa: E731
                         if p["ebcage_periodic_total"] else float("nan"))
        target(f">= {TARGET_GUDHI_SPEEDUP:g} x faster than the GUDHI pipeline at the largest size both run",
               all(sp(p) >= TARGET_GUDHI_SPEEDUP for p in at),
               ", ".join(f"{p['scene']} {kilo(top)}: {sp(p):.1f}x like for like (non-periodic), "
                         f"{spp(p):.1f}x vs the periodic pipeline" for p in at))
    else:
        target(f">= {TARGET_GUDHI_SPEEDUP:g} x faster than the GUDHI pipeline", None, "not measured")
    r1m = [r for r in rows if r["samples"] == 1_000_000]
    target(f"s = 1M within {TARGET_1M_MB / 1024:g} GB peak",
           all(r["peak_mb"] <= TARGET_1M_MB for r in r1m) if r1m else None,
           ", ".join(f"{r['scene']} {r['peak_mb'] / 1024:.2f} GB" for r in r1m) or "not measured")
    ks = {s: e["s>=100k"] for s, e in exps.items() if e["s>=100k"] is not None}
    target("runtime about linear in s (fitted exponent over s >= 100k, PASS if <= 1.15)",
           all(k <= 1.15 for k in ks.values()) if ks else None,
           ", ".join(f"{s} s^{k:.2f} (all sizes s^{exps[s]['all']:.2f})" for s, k in ks.items()) or "not measured")

    # 5. profile ----------------------------------------------------------------------
    prof_rows = [r for r in rows if "profile" in r]
    push = None
    if not args.no_push:
        print("\n## 6. Push sweep: shared build against each extra direction (v-push, 5 directions)")
        push = spawn(["--push-one", str(PUSH_SAMPLES), "--seed", str(args.seed)])
        per = push["per_direction"]
        print(f"s = {PUSH_SAMPLES:,}: shared build {push['build']:.3f} s, per direction {min(per):.3f}-"
              f"{max(per):.3f} s (mean {sum(per) / len(per):.3f} s = {100 * sum(per) / len(per) / push['build']:.0f} % "
              f"of the build); total {push['total']:.3f} s for {len(per)} directions")
    if prof_rows:
        print("\n## 5. Where the time goes")
        for r in prof_rows:
            t, pt = r["timings"], r["parts"]
            print(f"{r['scene']} s = {r['samples']:,} ({r['lifted']:,} lifted points, {r['tetrahedra']:,} tets, "
                  f"{r['nodes']:,} nodes, {r['edges']:,} edges), total {t['total']:.2f} s:")
            split = [("sampling", t["sampling"]), ("triangulation (CGAL insert)", t["triangulation"]),
                     ("alpha: core numbering + classification", pt["core_alpha"]),
                     ("alpha: numpy copies out of the core", t["alpha"] - pt["core_alpha"]),
                     ("dual graph (periodic keys)", pt["dual_graph"]),
                     ("union-find", t["persistence"] - pt["dual_graph"]),
                     ("filtration (sharp kernel)", t["filtration"]),
                     ("centroids + collision test", pt["centroids"]),
                     ("extract", t["extraction"] - pt["centroids"])]
            for name, sec in split:
                print(f"   {name:<42}{sec:>8.3f} s {100 * sec / t['total']:>5.1f} %")
            print("   cProfile, top functions by own time:")
            for p in r["profile"][:10]:
                print(f"     {p['tottime']:>8.3f} s {p['calls']:>6}  {p['function']}")

    elapsed = time.perf_counter() - t_start
    meta["elapsed_seconds"] = elapsed
    meta["loadavg_end"] = loadavg()
    doc = {"meta": meta, "rows": rows, "exponents": exps, "gudhi": gpairs, "efficiency": eff_summary,
           "targets": targets, "push": push, "failures": failures}
    json_path.write_text(json.dumps(doc, indent=1, default=float) + "\n")
    md = [f"ebcage {meta.get('ebcage', '?')}, {meta['date'][:10]}, {meta['cores']} cores, filtration "
          f"{args.filtration}, seed {args.seed}; times in seconds, peak RSS per process.", ""]
    md += pipeline_table(rows, md=True)
    if gpairs:
        md += ["", "GUDHI pipeline vs `synthesize(..., periodic=False)` on the same samples:", ""]
        md += gudhi_table(gpairs, md=True)
    if eff_summary:
        es = next(iter(eff_summary.values()))["sizes"]
        md += ["", f"Sample efficiency: best energy / best energy at s = {max(es):,}, mean ± std over "
               f"{args.seeds} seeds (periodic, {args.filtration}):", "",
               "| scene | " + " | ".join(f"{n:,}" for n in es) + " |", "|---|" + "--:|" * len(es)]
        md += [f"| {sc} | " + " | ".join(f"{m:.3f} ± {d:.3f}" for m, d in zip(v["ratio_mean"], v["ratio_std"]))
               + " |" for sc, v in eff_summary.items()]
    if targets:
        md += ["", "| target | status | measured |", "|---|---|---|"]
        md += [f"| {t['target']} | {t['status']} | {t['detail']} |" for t in targets]
    if push:
        per = push["per_direction"]
        md += ["", f"Push sweep (v-push, s = {PUSH_SAMPLES:,}, 5 directions): shared build {push['build']:.2f} s, "
               f"then {sum(per) / len(per):.3f} s per direction."]
    md_path.write_text("\n".join(md) + "\n")
    print(f"\n# wrote {json_path}, {md_path}; {elapsed:.0f} s in all; load average at end {meta['loadavg_end']}")
    if failures:
        print("\nFAILED:\n  " + "\n  ".join(failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
