"""Built-in scenes and the shape generators they are made of.

The scenes ship as JSON files in ``ebcage/data/scenes`` (the format of
:mod:`ebcage.scene`); the generators make the same shapes with other dimensions.

Examples
--------
>>> from ebcage.library import scenes
>>> "cup" in scenes.names()
True
>>> scenes.load("cup").potential.kind
'gravity'
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any, Dict, List, Tuple

import numpy as np

from ..errors import SceneError
from ..geometry import rectangle, regular_polygon
from ..scene import Potential, Scene

__all__ = ["names", "load", "regular_polygon", "u_cup", "ring", "v_block", "cup_scene",
           "ring_scene", "frame", "frame_scene", "cup_escape_energy"]


def names() -> List[str]:
    """Names of the built-in scenes."""
    files = resources.files("ebcage") / "data" / "scenes"
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".json"))


def load(name: str) -> Scene:
    """A built-in scene by name (see :func:`names`)."""
    path = resources.files("ebcage") / "data" / "scenes" / f"{name}.json"
    if name not in names() or not path.is_file():  # a name checked first: a long one is no look-up
        raise SceneError(f"no built-in scene {name!r}; choose one of: {', '.join(names())}")
    return Scene.from_dict(json.loads(path.read_text()))


def _arrays(polygons: List[List[List[float]]]) -> Tuple[np.ndarray, ...]:
    return tuple(np.asarray(p, dtype=float) for p in polygons)


def u_cup(inner_half_width: float, wall_height: float, thickness: float) -> List[List[List[float]]]:
    """A U-shaped cup: floor top at y = 0, inner walls at x = +-inner_half_width,
    wall tops at y = wall_height; three rectangles.
    """
    w, H, t = inner_half_width, wall_height, thickness
    return [rectangle(-w - t, -t, w + t, 0.0).tolist(), rectangle(-w - t, 0.0, -w, H).tolist(),
            rectangle(w, 0.0, w + t, H).tolist()]


def ring(inner_radius: float, thickness: float, segments: int = 12) -> List[List[List[float]]]:
    """A closed ring made of ``segments`` convex trapezoids."""
    out = []
    r0, r1 = inner_radius, inner_radius + thickness
    for k in range(segments):
        a0, a1 = 2 * np.pi * k / segments, 2 * np.pi * (k + 1) / segments
        # the inner edge is a chord: push the inner radius out so the chord stays outside r0
        ri = r0 / np.cos(np.pi / segments)
        out.append([[ri * np.cos(a0), ri * np.sin(a0)], [r1 * np.cos(a0), r1 * np.sin(a0)],
                    [r1 * np.cos(a1), r1 * np.sin(a1)], [ri * np.cos(a1), ri * np.sin(a1)]])
    return out


def v_block(half_angle: float, depth: float, thickness: float) -> List[List[List[float]]]:
    """A V-shaped gripper opening upwards (+y), apex at the origin: two arms."""
    out = []
    for s in (-1.0, 1.0):
        d = np.array([s * np.sin(half_angle), np.cos(half_angle)])  # along the arm
        n = np.array([s * np.cos(half_angle), -np.sin(half_angle)])  # outward of the arm
        p0, p1 = np.zeros(2), depth * d
        q0, q1 = p0 + thickness * n, p1 + thickness * n
        poly = [p0, q0, q1, p1] if s > 0 else [p0, p1, q1, q0]
        out.append([list(map(float, v)) for v in poly])
    return out


def cup_scene(radius: float = 0.05, sides: int = 32, inner_half_width: float = 0.07,
              wall_height: float = 0.06, thickness: float = 0.02, mass: float = 1.0) -> Scene:
    """A regular ``sides``-gon "disk" resting on the floor of a U-shaped cup, under gravity."""
    r_in = radius * np.cos(np.pi / sides)
    disk = regular_polygon(sides, radius, center=(0.0, r_in), phase=-np.pi / 2 + np.pi / sides)
    return Scene(polygon=disk, gripper=_arrays(u_cup(inner_half_width, wall_height, thickness)),
                 potential=Potential("gravity"), mass=mass, name="cup")


def cup_escape_energy(scene: Scene, wall_height: float, pose_y: float, sides: int = 32,
                      radius: float = 0.05) -> float:
    """Exact minimum escape energy of the regular-polygon disk in the cup from height ``pose_y``.

    To leave, the centroid must pass over a wall top; there the whole polygon, which contains
    its inscribed circle of radius r cos(pi/n), lies above y = H, so the centroid is at
    least at H + r cos(pi/n); a path at exactly that height (flat side down) exists.
    """
    r_in = radius * np.cos(np.pi / sides)
    return scene.mass * scene.potential.g * (wall_height + r_in - pose_y)


def ring_scene(part_radius: float = 0.03, inner_radius: float = 0.05, thickness: float = 0.01) -> Scene:
    """A triangle inside a closed circular ring, free to spin (a complete cage), no potential."""
    tri = regular_polygon(3, part_radius, phase=np.pi / 2)
    return Scene(polygon=tri, gripper=_arrays(ring(inner_radius, thickness)), potential=Potential("none"),
                 name="ring-spin")


def frame(inner_width: float, inner_height: float, thickness: float) -> List[List[List[float]]]:
    """A closed rectangular frame centred at the origin: four rectangles."""
    w, h, t = inner_width / 2, inner_height / 2, thickness
    return [rectangle(-w - t, -h - t, w + t, -h).tolist(), rectangle(-w - t, h, w + t, h + t).tolist(),
            rectangle(-w - t, -h, -w, h).tolist(), rectangle(w, -h, w + t, h).tolist()]


def frame_scene(bar: Tuple[float, float] = (0.10, 0.03), inner: Tuple[float, float] = (0.12, 0.05),
                thickness: float = 0.01) -> Scene:
    """A bar inside a closed rectangular frame that is too narrow for it to turn round."""
    bw, bh = bar
    return Scene(polygon=rectangle(-bw / 2, -bh / 2, bw / 2, bh / 2),
                 gripper=_arrays(frame(inner[0], inner[1], thickness)), potential=Potential("none"),
                 name="ring")


def _write_builtins(out: Any = None) -> None:  # pragma: no cover - run by scripts/make_scenes.py
    from pathlib import Path
    out = Path(out) if out is not None else Path(__file__).parent / "data" / "scenes"
    out.mkdir(parents=True, exist_ok=True)
    scenes: Dict[str, Any] = {}
    scenes["cup"] = cup_scene().to_dict()
    scenes["ring"] = frame_scene().to_dict()
    scenes["ring-spin"] = ring_scene().to_dict()
    tri = regular_polygon(3, 0.04, center=(0.0, 0.06), phase=-np.pi / 2)
    scenes["v-push"] = Scene(polygon=tri, gripper=_arrays(v_block(np.radians(40), 0.12, 0.015)),
                             potential=Potential("push", direction=(0.0, 1.0)), name="v-push").to_dict()
    scenes["v-gravity"] = Scene(polygon=tri, gripper=_arrays(v_block(np.radians(40), 0.12, 0.015)),
                                potential=Potential("gravity"), name="v-gravity").to_dict()
    finger = regular_polygon(6, 0.03)
    scenes["finger"] = Scene(polygon=regular_polygon(4, 0.03, center=(0.08, 0.0)), gripper=(finger,),
                             potential=Potential("gravity"), name="finger").to_dict()
    for name, d in scenes.items():
        (out / f"{name}.json").write_text(json.dumps(d, indent=1) + "\n")
