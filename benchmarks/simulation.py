"""Benchmark of the physics validation (ebcage.sim): trials per second.

    python -m benchmarks.simulation                    # 20 perturb trials per ratio, 100 push trials
    python -m benchmarks.simulation --trials 50 --jobs 2

Perturbation trials on the cup: at 0.5 x the certified bound every trial runs its full
simulated duration (the worst case); at 3 x most stop early when the part escapes.  Pushing
trials on v-push, from the cage pose and from random poses (baseline).  Not a test: it
prints numbers.
"""

from __future__ import annotations

import argparse
import os
import platform
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=20, help="perturbation trials per ratio (20)")
    ap.add_argument("--push-trials", type=int, default=100, help="pushing trials (100)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (1)")
    ap.add_argument("--samples", type=int, default=50_000, help="synthesis samples for the cage poses")
    args = ap.parse_args(argv)

    import pymunk

    import ebcage
    from ebcage import sim
    from ebcage.library import scenes

    print(f"# ebcage simulation benchmark, {time.strftime('%Y-%m-%d')}, "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, jobs {args.jobs}, "
          f"pymunk {pymunk.version} (chipmunk {pymunk.chipmunk_version.split('-')[0]})")
    pd, qd = sim.PERTURB_DEFAULTS, sim.PUSH_DEFAULTS
    print(f"# perturb: dt {pd['dt']} s, {pd['iterations']} iterations, {pd['duration']} s simulated; "
          f"push: dt {qd['dt']} s, {qd['iterations']} iterations, 0.15 m at {qd['speed']} m/s")
    print(f"{'mode':<22}{'trials':>8}{'seconds':>10}{'trials/s':>10}{'steps/s':>12}  result")

    cup = scenes.load("cup")
    best = ebcage.synthesize(cup, samples=args.samples, seed=0).best
    for ratio in (0.5, 3.0):
        t0 = time.perf_counter()
        (row,) = sim.perturb_trials(cup, best.pose, best.energy, [ratio], args.trials, seed=0, jobs=args.jobs)
        dt = time.perf_counter() - t0
        # simulated steps: full duration for the trials that stayed, up to the escape otherwise
        sim_time = row["successes"] * pd["duration"] + \
            (row["trials"] - row["successes"]) * (row["mean_escape_time"] or 0.0)
        steps = sim_time / pd["dt"]
        print(f"{'perturb cup x' + format(ratio, 'g'):<22}{row['trials']:>8}{dt:>10.2f}{row['trials'] / dt:>10.1f}"
              f"{steps / dt:>12.3g}  retained {row['successes']}/{row['trials']}, "
              f"max drift {row['max_drift']:.2%}")

    vp = scenes.load("v-push")
    vbest = ebcage.synthesize(vp, samples=args.samples, seed=0).best
    for baseline in (False, True):
        t0 = time.perf_counter()
        row = sim.push_trials(vp, vbest.pose, vp.potential.direction, args.push_trials, seed=0,
                              jobs=args.jobs, baseline=baseline)
        dt = time.perf_counter() - t0
        steps = row["trials"] * round(row["distance"] / qd["speed"] / qd["dt"])
        print(f"{row['mode'] + ' v-push':<22}{row['trials']:>8}{dt:>10.2f}{row['trials'] / dt:>10.1f}"
              f"{steps / dt:>12.3g}  kept {row['successes']}/{row['trials']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
