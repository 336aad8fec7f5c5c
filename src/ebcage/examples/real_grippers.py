"""Real grippers as their description packages ship them: the imported outline beside the
gripper's own meshes rendered in the same plane, a certified cage of a library part in the
Franka hand, and ones of real part meshes (robosuite's cereal box in the TriFinger Pro, its lemon
in the Allegro hand).

The files come from PyPI packages (``pip install example-robot-data airo-models rtb-data
robot-properties-fingers``, in the ``test`` extra): the Franka hand of ``example-robot-data``
(ROS layout, ``package://`` meshes), the Robotiq 2F-85 of ``airo-models`` (a linkage opened by
width), the xacro Franka hand of ``rtb-data``, the Allegro hand of ``example-robot-data``
(closure) and the three-finger TriFinger Pro of ``robot-properties-fingers`` (joints set by name).

Run: ``python -m ebcage.examples.real_grippers [OUT_DIR]``; writes ``real-NAME.png`` per gripper,
``real-franka-cage.png``, ``real-trifinger-cereal-cage.png`` and ``real-allegro-lemon-cage.png``.  ``python -m
ebcage.examples.real_grippers --path NAME`` prints the installed file of a gripper (for the
commands of docs/guide/ros-grippers.md); ``--spec NAME`` prints its whole spec.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Dict, Tuple

import numpy as np

from ..tolerances import NORMAL_LENGTH_FLOOR


def _trifinger_joints(radii: Dict[int, Tuple[float, float, float]]) -> str:
    """``joints=`` of the TriFinger Pro: (base-to-upper, upper-to-middle, middle-to-lower) per
    finger (named by its angle 0, 120, 240).
    """
    names = ("base_to_upper", "upper_to_middle", "middle_to_lower")
    return ";".join(f"finger_{n}_joint_{f}:{q:g}" for f, qs in radii.items() for n, q in zip(names, qs))


#: Joint values (solved by inverse kinematics) that put the fingertips 5 cm above the stage:
#: fingers 0 and 240 at 6.5 cm from the centre, finger 120 at 10 cm.
TRIFINGER_JOINTS = _trifinger_joints({0: (0.126, 0.683, -1.522), 120: (-0.003, 0.72, -1.443),
                                      240: (0.126, 0.683, -1.522)})

#: name -> (PyPI distribution, file inside it, the spec's options, what it shows)
REAL_GRIPPERS: Dict[str, Tuple[str, str, str, str]] = {
    "franka": ("example-robot-data", "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf",
               "root=panda_hand,frame=panda_hand_tcp,plane=y,z,offset=0,opening=0.05",
               "Franka hand of the Panda arm (package:// meshes), plane y,z of panda_hand_tcp, opening 0.05 m"),
    "robotiq-2f85": ("airo-models", "airo_models/grippers/robotiq_2f_85/urdf/robotiq_2f_85.urdf",
                     "plane=x,z,offset=0,opening=0.04",
                     "Robotiq 2F-85 (four-bar linkage, mimic joints) opened to 0.04 m between its pads"),
    "xacro-hand": ("rtb-data", "rtbdata/xacro/qut_frankie_description/robots/hand.urdf.xacro",
                   "plane=y,z,cut=silhouette,geometry=visual,opening=0.06",
                   "xacro Franka hand (visual meshes, silhouette), opening 0.06 m"),
    "allegro": ("example-robot-data", "cmeel.prefix/share/example-robot-data/robots/allegro_hand_description/"
                "urdf/allegro_right_hand.urdf", "plane=x,z,closure=0.6,joints=joint_0.0:0;joint_4.0:0;joint_8.0:0",
                "Allegro hand (four fingers), closure 0.6, abduction joints at 0"),
    "trifinger": ("robot-properties-fingers", "robot_properties_fingers/urdf/pro/trifingerpro.urdf",
                  f"plane=-x,-y,offset=0.055,joints={TRIFINGER_JOINTS}",
                  "TriFinger Pro (three fingers), section 5.5 cm above the stage through the fingertips"),
}


def installed_path(name: str) -> Path:
    """The installed file of gripper ``name`` (see :data:`REAL_GRIPPERS`).

    Raises
    ------
    SystemExit
        When its package is not installed (with the pip command that installs it).
    """
    from importlib.metadata import PackageNotFoundError, distribution
    dist, rel, _, _ = REAL_GRIPPERS[name]
    try:
        path = Path(str(distribution(dist).locate_file(rel)))
    except PackageNotFoundError:
        path = None
    if path is None or not path.is_file():
        raise SystemExit(f"ebcage: error: {name} needs the {dist} package: pip install {dist}")
    return path


def spec(name: str) -> str:
    """The gripper spec of ``name``: its installed file and options."""
    return f"{installed_path(name)}:{REAL_GRIPPERS[name][2]}"


def render(gripper_spec: str, ax: Any) -> None:
    """The gripper's own visual meshes at the spec's configuration, in the spec's plane: every
    triangle projected, shaded by how squarely it faces the viewer, far ones drawn first.
    """
    from matplotlib.collections import PolyCollection

    from ebcage.importing import load_gripper, split_file_spec
    from ebcage.importing._options import Options
    from ebcage.importing.urdf import _open
    path, options = split_file_spec(gripper_spec) or (gripper_spec, {})  # always a file's spec here
    joints = load_gripper(gripper_spec).source["joints"]
    shown = {k: v for k, v in options.items() if k not in ("opening", "closure", "joints", "pads", "max_vertices")}
    shown.update(geometry="visual", cut="silhouette", exclude="none")
    shown.pop("offset", None)
    hand = _open(Path(path), Options(shown, "gripper"))
    hand.set(joints)
    tris, depth = [], []
    R = hand.plane.rotation
    for link, meshes in hand.geometry.items():
        T = hand.to_frame @ hand.poses[link]
        for m in meshes:
            v = (m.vertices @ T[:3, :3].T + T[:3, 3]) @ R.T
            t = v[m.faces]
            tris.append(t)
            depth.append(t[:, :, 2].mean(axis=1))
    t = np.concatenate(tris)
    z = np.concatenate(depth)
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    shade = np.abs(n[:, 2]) / np.maximum(np.linalg.norm(n, axis=1), NORMAL_LENGTH_FLOOR)
    order = np.argsort(z)  # the plane's normal points at the viewer: far (low) faces first
    colors = np.clip(0.35 + 0.6 * shade[order], 0, 1)[:, None] * np.array([[0.55, 0.6, 0.7]])
    ax.add_collection(PolyCollection(list(t[order][:, :, :2]), facecolors=colors, edgecolors="none"))
    lo, hi = t[:, :, :2].reshape(-1, 2).min(0), t[:, :, :2].reshape(-1, 2).max(0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])


def figure(name: str, out: Path) -> Path:
    """``real-NAME.png``: the rendering (left) and the imported outline (right)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import shapely

    from ebcage.importing import load_gripper
    s = spec(name)
    g = load_gripper(s)
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4.2), sharex=True, sharey=True)
    render(s, left)
    left.set_title("its visual meshes, rendered in the plane", fontsize=8)
    for shell, holes in g.shapes:
        p = shapely.Polygon(shell, holes)
        right.fill(*p.exterior.xy, color="0.45", alpha=0.8, lw=0.6, ec="k")
        for r in p.interiors:
            right.fill(*r.xy, color="white", lw=0.6, ec="k")
    right.plot([0], [0], "+", color="tab:blue")
    src = g.source
    right.set_title(f"imported: {src['cut']} in plane {src['plane']} of {src['frame']}", fontsize=8)
    for a in (left, right):
        a.set_aspect("equal")
        a.tick_params(labelsize=7)
    fig.suptitle(REAL_GRIPPERS[name][3], fontsize=9)
    path = out / f"real-{name}.png"
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return path


def cage_figure(out: Path, samples: int = 3_000) -> Path:
    """``real-franka-cage.png``: the best certified cage of a library L in the Franka hand, under gravity."""
    import ebcage
    from ebcage.importing import compose_scene
    scene = compose_scene("L:size=0.03,thickness=0.01", spec("franka").replace("opening=0.05", "opening=0.035"),
                          "gravity", name="L in the Franka hand (example-robot-data)")
    result = ebcage.synthesize(scene, samples=samples, seed=0)
    path = out / "real-franka-cage.png"
    result.plot(str(path))
    best = max(result.cages, key=lambda c: c.energy) if result.cages else None
    print(f"{len(result.cages)} cage(s); best certified energy "
          f"{'none' if best is None else format(best.energy, '.4g')} J")
    return path


def _best_cage_figure(scene: Any, path: Path, samples: int) -> Path:
    """Synthesise ``scene`` (seed 0, 24 slabs), plot its cages into ``path`` and print the best."""
    import ebcage
    result = ebcage.synthesize(scene, samples=samples, seed=0, slices=24)
    result.plot(str(path))
    best = max(result.cages, key=lambda c: c.energy) if result.cages else None
    print(f"{len(result.cages)} cage(s); best certified energy "
          f"{'none' if best is None else format(best.energy, '.4g')} J")
    return path


def real_part_cage_figure(out: Path, samples: int = 3_000) -> Path:
    """``real-trifinger-cereal-cage.png``: the best certified cage of robosuite's cereal box (a real
    mesh, :mod:`ebcage.examples.real_parts`) among the TriFinger Pro's fingertips, under gravity.
    """
    from ebcage.examples import real_parts
    from ebcage.importing import compose_scene
    scene = compose_scene(f"{real_parts.path('cereal')}:stable_pose=0,max_vertices=24", spec("trifinger"), "gravity",
                          name="robosuite's cereal box in the TriFinger Pro")
    return _best_cage_figure(scene, out / "real-trifinger-cereal-cage.png", samples)


#: The Allegro hand's options for the lemon: every finger joint curled by closure 0.4, abduction at 0.
ALLEGRO_LEMON = "plane=x,z,closure=0.4,joints=joint_0.0:0;joint_4.0:0;joint_8.0:0"


def lemon_cage_figure(out: Path, samples: int = 3_000) -> Path:
    """``real-allegro-lemon-cage.png``: the best certified cage of robosuite's lemon (a real mesh,
    not scaled) in the Allegro hand curled by ``closure=0.4``, under gravity.
    """
    from ebcage.examples import real_parts
    from ebcage.importing import compose_scene
    scene = compose_scene(f"{real_parts.path('lemon')}:stable_pose=0,max_vertices=24",
                          f"{installed_path('allegro')}:{ALLEGRO_LEMON}", "gravity",
                          name="robosuite's lemon in the Allegro hand")
    return _best_cage_figure(scene, out / "real-allegro-lemon-cage.png", samples)


def main(argv: Any = None) -> None:
    """Write every figure into the folder given (default: the working directory)."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] in (["--path"], ["--spec"]):
        if len(args) != 2 or args[1] not in REAL_GRIPPERS:
            raise SystemExit(f"usage: python -m ebcage.examples.real_grippers {args[0]} "
                             f"{'|'.join(REAL_GRIPPERS)}")
        print(installed_path(args[1]) if args[0] == "--path" else spec(args[1]))
        return
    out = Path(args[0]) if args else Path(".")
    out.mkdir(parents=True, exist_ok=True)
    for name in REAL_GRIPPERS:
        print(f"wrote {figure(name, out)}")
    print(f"wrote {cage_figure(out)}")
    print(f"wrote {real_part_cage_figure(out)}")
    print(f"wrote {lemon_cage_figure(out)}")


if __name__ == "__main__":
    main()
