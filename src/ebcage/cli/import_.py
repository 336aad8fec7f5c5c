"""``ebcage import``: a self-contained scene file from mesh, CAD, URDF or library sources."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._files import check_output_path, json_text
from ..errors import ParameterError
from ._common import PLOT_SUFFIXES, nonneg_int, note_written


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("import", help="write a self-contained scene from part and gripper files",
                       description="Read a part (mesh, DXF, SVG, WKT, GeoJSON or a library part) and a gripper "
                                   "(URDF, mesh, 2-D file or a library gripper), each as FILE[:key=value,...], "
                                   "or a scene file with file references, and write one scene JSON with the "
                                   "polygons in it.")
    p.add_argument("files", nargs="*", metavar="FILE",
                   help="the part, then the gripper (or one scene JSON with file references)")
    p.add_argument("--object", metavar="PART", help="the part: a file with options, e.g. part.stl:units=mm, or a "
                                                   "library part")
    p.add_argument("--gripper", metavar="SPEC", help="the gripper: e.g. hand.urdf:opening=0.06,height=0.01 or "
                                                    "parallel-jaw:opening=0.12")
    p.add_argument("--potential", metavar="SPEC", default="none", help="none, gravity or push:direction=0,1 "
                                                                        "(default none)")
    p.add_argument("--name", help="the scene's name (default: PART in GRIPPER)")
    p.add_argument("--max-vertices", type=nonneg_int, default=None, metavar="N",
                   help="vertex budget per polygon for sources that give none (0: keep all)")
    p.add_argument("--out", required=True, metavar="SCENE.json", help="the scene file to write")
    p.add_argument("--plot", metavar="FIG.png", help="also write the preview figure")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..importing.compose import compose_scene, load_scene
    check_output_path(args.out, "--out", inputs=[f.split(":", 1)[0] for f in args.files], suffixes=(".json",))
    if args.plot:
        check_output_path(args.plot, "--plot", suffixes=PLOT_SUFFIXES)
    files = list(args.files)
    if len(files) == 1 and files[0].lower().endswith(".json") and not (args.object or args.gripper):
        scene = load_scene(files[0])
    else:
        if len(files) > 2:
            raise ParameterError(f"give at most two files (the part, then the gripper), got {len(files)}")
        part = args.object or (files.pop(0) if files else None)
        gripper = args.gripper or (files.pop(0) if files else None)
        if files:
            raise ParameterError(f"{files[0]!r} is extra: --object and --gripper are already given")
        if not (part and gripper):
            raise ParameterError("a part and a gripper are needed (FILE FILE, or --object and --gripper)")
        scene = compose_scene(part, gripper, args.potential, name=args.name, max_vertices=args.max_vertices)
    if args.name and scene.name != args.name:
        from dataclasses import replace
        scene = replace(scene, name=args.name)
    json_text(scene.to_dict(), args.out)
    note_written(args.out)
    rec = (scene.source or {}).get("simplification")
    holes = sum(len(h) for h in scene.gripper_holes)
    print(f"{scene.name}: part {len(scene.polygon)} vertices, {len(scene.holes)} hole(s), mass {scene.mass:.6g} kg; "
          f"gripper {len(scene.gripper)} polygon(s), {holes} hole(s)"
          + (f"; simplified inside the originals (tolerance {rec['tolerance']:.3g} m)" if rec else ""),
          file=sys.stderr)
    if args.plot:
        scene.plot(Path(args.plot))
        note_written(args.plot)
    return 0
