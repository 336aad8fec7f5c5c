"""``ebcage show``: the preview figure of a scene."""

from __future__ import annotations

import argparse

from .._checks import check_pose
from .._files import check_output_path
from ..errors import ParameterError
from ._common import PLOT_SUFFIXES, add_scene_options, finite_float, note_written, scene_from_args


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("show", help="preview a scene: gripper, part, sampling window, potential, stable poses")
    add_scene_options(p, "scene JSON file (file references allowed), or the name of a built-in scene")
    p.add_argument("--pose", nargs=3, type=finite_float, metavar=("X", "Y", "THETA"),
                   help="draw the part at this pose (default: as given)")
    p.add_argument("--out", metavar="FIG.png", help="write the figure (without it, open a window)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.out:
        check_output_path(args.out, "--out", suffixes=PLOT_SUFFIXES)
    scene = scene_from_args(args)
    pose = None if args.pose is None else tuple(check_pose(args.pose, "--pose"))
    if args.out:
        scene.plot(args.out, pose=pose)
        note_written(args.out)
        return 0
    import matplotlib
    import matplotlib.pyplot as plt
    if matplotlib.get_backend().lower() == "agg":
        raise ParameterError("no display to show the figure on: give --out FIG.png")
    scene.plot(pose=pose)
    plt.show()
    return 0
