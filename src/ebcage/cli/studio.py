"""``ebcage studio``: a local web page to design a gripper with certified energies that update as you drag."""

from __future__ import annotations

import argparse

from ..errors import ParameterError
from ._common import finite_float, nonneg_int, positive_int


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("studio", help="design a gripper interactively in the browser (certified energies as you drag)",
                       description="Start a local web server (127.0.0.1 only) with a page that edits the part, the "
                                   "gripper, the potential and the part's pose, and shows, as each change is "
                                   "recomputed: the exact slices' certified cages, then the sampled complex's (what "
                                   "'ebcage synth' reports), an escape path of the selected cage and its success "
                                   "probability under pose noise. Needs ebcage[studio]. Ctrl-C stops it.")
    p.add_argument("scene", nargs="?", help="scene or result JSON file, or the name of a built-in scene")
    p.add_argument("--object", metavar="PART", help="a library part or a part file, e.g. hex or part.stl:units=mm")
    p.add_argument("--gripper", metavar="SPEC", help="a library gripper or a gripper file, e.g. "
                   "parallel-jaw:opening=0.12")
    p.add_argument("--potential", metavar="SPEC", help="none, gravity or push:direction=0,1 (default: the scene's, "
                                                       "or none)")
    p.add_argument("--pose", nargs=3, type=finite_float, metavar=("X", "Y", "THETA"),
                   help="the part's pose to start with (default: its placement in the scene)")
    p.add_argument("--samples", type=positive_int, default=None, metavar="N", help="samples of each run (20000)")
    p.add_argument("--seed", type=nonneg_int, default=None, metavar="S", help="random seed (0)")
    p.add_argument("--slices", type=nonneg_int, default=None, metavar="K", help="slabs of the exact slices (90)")
    p.add_argument("--port", type=nonneg_int, default=0, help="port on 127.0.0.1 (default: a free one, printed)")
    p.add_argument("--no-browser", dest="browser", action="store_false", help="do not open the page in a browser")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..studio import StudioState, serve
    from ..studio import _require as require_extra
    if args.port > 65535:
        raise ParameterError(f"--port must be in [0, 65535], got {args.port}")
    require_extra()
    options = {k: getattr(args, k) for k in ("samples", "seed", "slices") if getattr(args, k) is not None}
    if args.scene and args.scene.lower().endswith(".json"):  # a result file: its run's options, unless given
        from pathlib import Path

        from ..studio.server import load
        recorded = load({"path": args.scene, "as": "scene"}, Path.cwd())["state"].get("options", {})
        options = {**recorded, **options}
    initial = {"scene": args.scene, "object": args.object, "gripper": args.gripper, "potential": args.potential,
               "pose": list(args.pose) if args.pose else None, "options": options}
    if args.object and not args.scene and not args.gripper or args.gripper and not args.scene and not args.object:
        raise ParameterError("--object and --gripper are both needed to compose a scene")
    _, errors = StudioState.from_request(initial).build()  # a bad start is refused here, in one line
    if errors:
        raise ParameterError(next(iter(errors.values())))
    serve(initial, port=args.port, open_browser=args.browser, announce=lambda text: print(text, flush=True))
    return 0
