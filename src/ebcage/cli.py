"""Command-line interface: ``ebcage synth``, ``ebcage demo``, ``ebcage scenes``."""

from __future__ import annotations

import argparse
import sys

import numpy as np
from pathlib import Path
from typing import List, NoReturn, Optional

from . import __version__
from .errors import EbcageError, SceneError

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        self.exit(EXIT_USAGE, f"ebcage: error: {message} (see 'ebcage {self.prog.split()[-1]} --help')\n"
                  if " " in self.prog else f"ebcage: error: {message}\n")


def _int_at_least(minimum: int, what: str):
    """An argparse type: an integer >= ``minimum``, described as ``what`` in errors."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text}")
        return v
    return parse


_positive_int = _int_at_least(1, "a positive integer")
_nonneg_int = _int_at_least(0, "a non-negative integer")


def _float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
    return v


def _add_run_options(p: argparse.ArgumentParser, samples: int) -> None:
    p.add_argument("--samples", type=_positive_int, default=samples, metavar="N",
                   help=f"poses drawn in the workspace (default {samples})")
    p.add_argument("--copies", type=_nonneg_int, default=2, metavar="R",
                   help="copies of the samples above and below along theta (default 2)")
    p.add_argument("--seed", type=_nonneg_int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--threshold", type=_float, default=0.0, metavar="U",
                   help="report cages with energy above U (default 0)")
    p.add_argument("--top", type=_positive_int, default=None, metavar="K", help="keep the K best cages")
    p.add_argument("--lambda", dest="lam", type=_float, default=1.0, metavar="L",
                   help="theta scale of the lift, z = L rho theta (default 1)")
    p.add_argument("--eps", type=_float, default=None, help="depth margin (default 1e-9 of the workspace)")
    p.add_argument("--nu", type=_float, default=0.99, help="radius factor in (0, 1] (default 0.99)")
    p.add_argument("--filtration", choices=("sharp", "cone", "vertex"), default="sharp",
                   help="triangle values: sharp (default, notes 5b), cone (tighter, slower) or vertex (papers)")
    p.add_argument("--no-periodic", dest="periodic", action="store_false",
                   help="do not identify the theta copies (the papers' finite stack)")
    p.add_argument("--threads", type=_nonneg_int, default=0, help="threads (default: all cores)")
    p.add_argument("--max-memory", type=_float, default=None, metavar="GB",
                   help="refuse runs estimated above this memory (default 75%% of RAM)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def _gb(value):
    if value is None:
        return None
    if value <= 0:
        from .errors import ParameterError
        raise ParameterError(f"--max-memory must be positive, got {value}")
    return value * 1e9


def _progress(quiet: bool):
    if quiet:
        return None

    def say(stage: str, seconds: float) -> None:
        print(f"  {stage:<14s}{seconds:8.3f} s", file=sys.stderr, flush=True)
    return say


def _scene_from_args(args: argparse.Namespace):
    """The scene of a command: a file or built-in name, or --object/--gripper/--potential specs."""
    specs = [getattr(args, k, None) for k in ("object", "gripper", "potential")]
    if any(specs):
        if getattr(args, "scene", None):
            raise SceneError("give either a scene (file or name) or --object/--gripper/--potential, not both")
        if not (specs[0] and specs[1]):
            raise SceneError("--object and --gripper are both needed to compose a scene")
        from .library import compose_scene
        scene = compose_scene(specs[0], specs[1], specs[2] or "none")
    elif getattr(args, "scene", None):
        scene = _load_scene(args.scene)
    else:
        raise SceneError("no scene: give a scene file or built-in name, or --object and --gripper")
    if getattr(args, "save_scene", None):
        import json
        from .io import write_text_atomic
        write_text_atomic(args.save_scene, json.dumps(scene.to_dict(), indent=1) + "\n")
        print(f"wrote {args.save_scene}")
    return scene


def _add_scene_options(p: argparse.ArgumentParser, what: str = "scene JSON file, or the name of a built-in scene") -> None:
    p.add_argument("scene", nargs="?", help=what)
    p.add_argument("--object", metavar="PART", help="compose: a library part, e.g. hex or L:size=0.08")
    p.add_argument("--gripper", metavar="SPEC", help="compose: e.g. parallel-jaw:opening=0.12,finger_length=0.05")
    p.add_argument("--potential", metavar="SPEC", help="compose: none, gravity or push:direction=0,1 (default none)")
    p.add_argument("--save-scene", metavar="FILE.json", help="write the (composed) scene as JSON")


def _load_scene(spec: str):
    from . import scenes
    from .scene import Scene
    p = Path(spec)
    if p.exists() or spec.endswith(".json"):
        return Scene.from_json(p)
    if spec in scenes.names():
        return scenes.load(spec)
    raise SceneError(f"no scene file {spec!r} and no built-in scene of that name "
                     f"(built-ins: {', '.join(scenes.names())})")


def _complex_options(args: argparse.Namespace) -> dict:
    """Keyword arguments of the sampled complex shared by every command."""
    return dict(samples=args.samples, seed=args.seed, copies=args.copies, lam=args.lam, eps=args.eps,
                nu=args.nu, periodic=args.periodic, threads=args.threads, max_memory=_gb(args.max_memory))


def _synthesis_options(args: argparse.Namespace) -> dict:
    return dict(_complex_options(args), threshold=args.threshold, filtration=args.filtration, top=args.top,
                progress=_progress(args.quiet))


def _write_outputs(args: argparse.Namespace, result) -> None:
    """--out, --plot and (where the command has it) --animate."""
    for flag, write in (("out", "to_json"), ("plot", "plot"), ("animate", "animate")):
        target = getattr(args, flag, None)
        if target:
            getattr(result, write)(target)
            print(f"wrote {target}")


def _run(args: argparse.Namespace, scene):
    from .synthesis import synthesize
    if not args.quiet:
        print(f"ebcage: {scene.name}: {args.samples} samples, seed {args.seed}", file=sys.stderr)
    return synthesize(scene, **_synthesis_options(args))


def cmd_synth(args: argparse.Namespace) -> int:
    scene = _scene_from_args(args)
    res = _run(args, scene)
    if args.upper_bound:
        res.add_upper_bounds(progress=not args.quiet)
    print(res.summary(top=args.show))
    _write_outputs(args, res)
    return 0


def cmd_push(args: argparse.Namespace) -> int:
    import math
    from .pushing import push_sweep
    scene = _scene_from_args(args)
    if not args.quiet:
        print(f"ebcage: {scene.name}: push sweep of {args.directions} directions within "
              f"+-{math.degrees(args.angle_limit):.1f} deg, {args.samples} samples", file=sys.stderr)
    res = push_sweep(scene, directions=args.directions, angle_limit=args.angle_limit, **_synthesis_options(args))
    f = scene.potential.force
    print(f"{scene.name}: {len(res.cages)} reachable push cage(s), force F = {f:.4g}, "
          f"{res.stats['unreachable']} unreachable dropped, {res.timings['total']:.2f} s "
          f"(shared build {res.timings['build']:.2f} s, per direction "
          f"{np.mean(res.timings['per_direction']):.3f} s)")
    for i, c in enumerate(res.cages[:args.show]):
        e = "complete cage" if c.complete else f"energy >= {c.energy:.6g} (u/F = {c.normalized_energy:.6g})"
        print(f"  #{i + 1}: push angle {math.degrees(c.angle):+.1f} deg, pose ({c.pose[0]:.4g}, {c.pose[1]:.4g}, "
              f"{c.pose[2]:.4f} rad)  {e}")
    _write_outputs(args, res)
    return 0


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis import analyze
    scene = _scene_from_args(args)
    if not args.quiet:
        print(f"ebcage: {scene.name}: analysing pose {args.pose} with {args.samples} samples", file=sys.stderr)
    a = analyze(scene, args.pose, filtration=args.filtration, upper=not args.no_upper,
                time_limit=args.time_limit, progress=_progress(args.quiet), **_complex_options(args))
    print(a.summary())
    print(f"time: lower {a.timings.get('lower', 0):.2f} s, upper {a.timings.get('upper', 0):.2f} s")
    _write_outputs(args, a)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from . import scenes
    scene = scenes.load("cup")
    res = _run(args, scene)
    out = Path(args.out)
    res.to_json(out / "cup-result.json")
    res.plot(out / "cup.png")
    print(res.summary())
    u_star = scene.mass * scene.potential.g * 0.06
    if res.best is not None and not res.best.complete:
        print(f"analytic escape energy of the resting disk: m g H = {u_star:.4f} J; "
              f"best certified lower bound {res.best.energy:.4f} J ({res.best.energy / u_star:.0%})")
    print(f"wrote {out / 'cup-result.json'} and {out / 'cup.png'}")
    return 0


def cmd_scenes(args: argparse.Namespace) -> int:
    from . import scenes
    from .library import list_library
    print("Built-in scenes (use the name in place of a scene file):")
    for name in scenes.names():
        s = scenes.load(name)
        print(f"  {name:<12s} part {len(s.polygon)} vertices, {len(s.gripper)} gripper polygon(s), "
              f"potential {s.potential.kind}")
    print()
    print(list_library())
    print("Compose with: ebcage synth --object PART --gripper SPEC --potential SPEC [--save-scene F.json]")
    return 0


def _parse_param_range(text: str):
    """NAME=START:STOP:COUNT -> (name, values)."""
    from .errors import ParameterError
    name, sep, rng = text.partition("=")
    parts = rng.split(":")
    if not sep or not name or len(parts) != 3:
        raise ParameterError(f"--param must be NAME=START:STOP:COUNT, got {text!r}")
    try:
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ParameterError(f"--param must be NAME=START:STOP:COUNT with numbers, got {text!r}") from None
    if n < 1 or not (np.isfinite(a) and np.isfinite(b)):
        raise ParameterError(f"--param needs finite bounds and COUNT >= 1, got {text!r}")
    return name.strip(), np.linspace(a, b, n)


def cmd_sweep(args: argparse.Namespace) -> int:
    """Best certified energy per value of one gripper parameter."""
    import json
    from .library import compose_scene
    from .errors import ParameterError
    from .synthesis import synthesize
    if not (args.object and args.gripper):
        raise ParameterError("sweep needs --object PART and --gripper SPEC (the parameter is the gripper's)")
    name, values = _parse_param_range(args.param)
    base = args.gripper
    rows = []
    if not args.quiet:
        print(f"ebcage: sweep of {name} over {len(values)} values, {args.samples} samples each", file=sys.stderr)
    for i, v in enumerate(values):
        spec = f"{base}{',' if ':' in base else ':'}{name}={v:.12g}"
        scene = compose_scene(args.object, spec, args.potential or "none")
        res = synthesize(scene, threshold=args.threshold, filtration=args.filtration, **_complex_options(args))
        best = res.best
        energy = None if best is None else (float("inf") if best.complete else best.energy)
        rows.append({"value": float(v), "gripper": spec, "best_energy": energy, "cages": len(res.cages),
                     "pose": None if best is None else [float(x) for x in best.pose],
                     "seconds": res.timings["total"]})
        if not args.quiet:
            print(f"\r  {i + 1}/{len(values)}", end="", file=sys.stderr, flush=True)
    if not args.quiet:
        print(file=sys.stderr)
    print(f"{name:>12s}  {'best energy':>14s}  cages")
    for r in rows:
        e = "-" if r["best_energy"] is None else ("complete" if r["best_energy"] == float("inf")
                                                   else f"{r['best_energy']:.6g}")
        print(f"{r['value']:>12.6g}  {e:>14s}  {r['cages']:>5d}")
    if args.out:
        from .io import write_text_atomic
        clean = [dict(r, best_energy=None if r["best_energy"] == float("inf") else r["best_energy"],
                      complete=r["best_energy"] == float("inf")) for r in rows]
        write_text_atomic(args.out, json.dumps({"parameter": name, "object": args.object, "gripper": base,
                                                "potential": args.potential or "none",
                                                "samples": args.samples, "seed": args.seed, "rows": clean},
                                               indent=1) + "\n")
        print(f"wrote {args.out}")
    if args.plot:
        from .plotting import plot_sweep
        plot_sweep(name, rows, args.plot, title=f"{args.object} in {base}")
        print(f"wrote {args.plot}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="ebcage", description="Energy-bounded caging grasps for planar grippers (EBCS-2D).")
    ap.add_argument("--version", action="version", version=f"ebcage {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=_Parser)
    p = sub.add_parser("synth", help="synthesise energy-bounded cages of a scene")
    _add_scene_options(p)
    _add_run_options(p, 200_000)
    p.add_argument("--out", metavar="RESULT.json", help="write the result as JSON")
    p.add_argument("--plot", metavar="FIG.png", help="write a figure of the cages and the diagram")
    p.add_argument("--show", type=_positive_int, default=5, help="cages printed (default 5)")
    p.add_argument("--upper-bound", action="store_true",
                   help="also search an escape path from every reported cage (upper bound)")
    p.set_defaults(func=cmd_synth)
    d = sub.add_parser("demo", help="run the built-in cup scene and write a result and a figure")
    _add_run_options(d, 200_000)
    d.add_argument("--out", default="demo-output", metavar="DIR", help="output folder (default demo-output)")
    d.set_defaults(func=cmd_demo)
    pp = sub.add_parser("push", help="push-grasp synthesis over a sweep of push directions")
    _add_scene_options(pp, "scene JSON file with a push potential, or a built-in scene name")
    pp.add_argument("--directions", type=_positive_int, default=5, metavar="P",
                    help="push directions in [nominal - PHI, nominal + PHI] (default 5)")
    pp.add_argument("--angle-limit", type=_float, default=0.7853981633974483, metavar="PHI",
                    help="half-width of the sweep in radians (default pi/4)")
    _add_run_options(pp, 200_000)
    pp.add_argument("--out", metavar="RESULT.json")
    pp.add_argument("--plot", metavar="FIG.png")
    pp.add_argument("--show", type=_positive_int, default=5, help="cages printed (default 5)")
    pp.set_defaults(func=cmd_push)
    a = sub.add_parser("analyze", help="lower and upper bounds on the escape energy of one pose")
    _add_scene_options(a)
    a.add_argument("--pose", type=_float, nargs=3, required=True, metavar=("X", "Y", "THETA"))
    _add_run_options(a, 200_000)
    a.add_argument("--no-upper", action="store_true", help="skip the escape-path search")
    a.add_argument("--time-limit", type=_float, default=60.0, metavar="SEC",
                   help="budget of the escape-path search (default 60 s)")
    a.add_argument("--out", metavar="FILE.json", help="write pose, bounds and path as JSON")
    a.add_argument("--plot", metavar="FIG.png", help="draw the escape path")
    a.add_argument("--animate", metavar="OUT.gif", help="animate the escape path")
    a.set_defaults(func=cmd_analyze)
    w = sub.add_parser("sweep", help="best certified energy against one gripper parameter")
    _add_scene_options(w)
    w.add_argument("--param", required=True, metavar="NAME=START:STOP:COUNT",
                   help="gripper parameter and its values, e.g. opening=0.08:0.16:9")
    _add_run_options(w, 100_000)
    w.add_argument("--out", metavar="SWEEP.json")
    w.add_argument("--plot", metavar="FIG.png")
    w.set_defaults(func=cmd_sweep)
    from .simulation import add_cli as add_simulate
    add_simulate(sub)
    s = sub.add_parser("scenes", help="list the built-in scenes, grippers and parts")
    s.set_defaults(func=cmd_scenes)
    return ap


def main(argv: Optional[List[str]] = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if not getattr(args, "func", None):
        ap.print_help()
        return EXIT_USAGE
    try:
        return args.func(args)
    except EbcageError as e:
        print(f"ebcage: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # output piped into e.g. head
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("ebcage: interrupted; no result written", file=sys.stderr)
        return 130
    except MemoryError:
        print("ebcage: error: out of memory; take fewer samples", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
