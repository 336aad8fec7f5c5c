"""The scene preview (``ebcage show``, ``Scene.plot()``, a scene in Jupyter): the gripper, the
part at its nominal pose, the sampling window, the potential's arrow and, for a mesh part,
its other stable poses.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike

from ._common import force_arrow, label_axes, pyplot, save_figure, tidy

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..scene import Scene

__all__ = ["region_patch", "draw_scene", "plot_scene", "plot_scene_preview", "scene_png"]


def region_patch(shell: np.ndarray, holes: Sequence[np.ndarray] = (), **style: Any):
    """A matplotlib patch of a polygon with holes, the holes left empty (matplotlib fills by the
    non-zero winding rule, so the holes are drawn clockwise against a counter-clockwise shell).
    """
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MPath

    from ..geometry import signed_area
    verts, codes = [], []
    rings = [np.asarray(shell, float)] + [np.asarray(h, float) for h in holes]
    for k, ring in enumerate(rings):
        if (signed_area(ring) > 0) == (k > 0):
            ring = ring[::-1]
        verts += list(ring) + [ring[0]]
        codes += [MPath.MOVETO] + [MPath.LINETO] * (len(ring) - 1) + [MPath.CLOSEPOLY]
    return PathPatch(MPath(np.asarray(verts, float), codes), **style)


def draw_scene(scene: "Scene", ax: "Axes", pose: Optional[ArrayLike] = None, part: bool = True) -> None:
    """Gripper (grey, with holes) and the part at ``pose`` (default: its nominal pose, as given).

    A simplified scene shows the original outlines dashed over the simplified polygons.
    """
    for g, gh in zip(scene.gripper, scene.gripper_holes):
        ax.add_patch(region_patch(g, gh, facecolor="0.55", edgecolor="0.2", lw=0.8, zorder=2))
    q = np.array([scene.centroid[0], scene.centroid[1], 0.0]) if pose is None else np.asarray(pose, dtype=float)
    if part:
        ax.add_patch(region_patch(scene.object_at(q), scene.holes_at(q), facecolor="tab:blue", alpha=0.35,
                                  edgecolor="tab:blue", lw=1.0, zorder=3))
        ax.plot([q[0]], [q[1]], "+", color="tab:blue", ms=7, zorder=4)
    if scene.original is not None:  # the originals of the simplified polygons, dashed
        o = scene.original
        rec = (scene.source or {}).get("simplification", {})
        for k, (g, gh) in enumerate(zip(o.gripper, o.gripper_holes)):
            if str(k) in rec.get("gripper", {}):
                ax.add_patch(region_patch(g, gh, fill=False, edgecolor="k", lw=0.6, ls="--", zorder=5))
        if part and "object" in rec:
            from ..geometry import transform_polygon
            shift = o.centroid - scene.centroid
            placed = [transform_polygon(r + shift, q) for r in [o.local_polygon, *o.local_holes]]
            ax.add_patch(region_patch(placed[0], placed[1:], fill=False, edgecolor="navy", lw=0.6, ls="--",
                                      zorder=5))
    ax.set_aspect("equal")


def _window(scene: "Scene", ax: "Axes") -> None:
    from matplotlib.patches import Rectangle
    c, l = scene.gripper_center, scene.half_width
    ax.add_patch(Rectangle((c[0] - l, c[1] - l), 2 * l, 2 * l, fill=False, ls=":", edgecolor="tab:green",
                           lw=1.0, zorder=1))


def _limits(ax: "Axes", pts: np.ndarray, pad: float = 0.08, right: float = 1.0) -> None:
    lo, hi = pts.min(0), pts.max(0)
    p = pad * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - p, hi[0] + p * right)
    ax.set_ylim(lo[1] - p, hi[1] + p)


def plot_scene(scene: "Scene", ax: "Axes", pose: Optional[ArrayLike] = None) -> None:
    """Draw the gripper (grey, with its holes) and, if ``pose`` is given, the part there."""
    draw_scene(scene, ax, pose, part=pose is not None)


def plot_scene_preview(scene: "Scene", path: Union[str, Path, None] = None, ax: Optional["Axes"] = None,
                       pose: Optional[ArrayLike] = None) -> "Figure":
    """The preview figure of a scene; written to ``path`` if given.

    With ``path`` (or for notebooks) the figure is built without pyplot, so no window opens
    and nothing is left open; without it the figure belongs to pyplot and ``plt.show()``
    shows it.  With ``ax``, only the main panel is drawn there.
    """
    alts = ((scene.source or {}).get("object") or {}).get("stable_poses") or []
    from matplotlib.figure import Figure
    small: list = []
    if ax is not None:
        drawn_on = ax.figure
        fig = drawn_on if isinstance(drawn_on, Figure) else drawn_on.figure  # a subfigure's root figure
        main, side = ax, None
    else:
        if path is not None:
            fig = Figure(figsize=(10.5, 5.2))
        else:
            fig = pyplot().figure(figsize=(10.5, 5.2))
        rows = 2 if alts else 1
        gs = fig.add_gridspec(rows, 3, width_ratios=[2.2, 1, 1], height_ratios=[1, 1][:rows])
        main = fig.add_subplot(gs[:, 0])
        side = fig.add_subplot(gs[0, 1:]) if not alts else fig.add_subplot(gs[0, 1])
        if alts:
            slots = [gs[0, 2], gs[1, 1], gs[1, 2]]
            small = [fig.add_subplot(slots[k]) for k in range(min(len(alts), len(slots)))]
    draw_scene(scene, main, pose)
    force_arrow(scene, main)
    pts = np.concatenate(list(scene.gripper) + [scene.object_at(pose if pose is not None else (*scene.centroid, 0.0))])
    _limits(main, pts, right=3.0 if scene.potential.kind != "none" else 1.0)
    src = scene.source or {}
    title = f"{scene.name}"
    obj = src.get("object") or {}
    if "stable_pose" in obj:
        title += f"\nstable pose {obj['stable_pose']} (p = {obj.get('probability', float('nan')):.2f}), " \
                 f"{obj.get('footprint', '')}"
        if "section_height" in obj:
            title += f" at {obj['section_height']:g} m"
    grip = src.get("gripper") or {}
    if "plane" in grip:  # a 3-D gripper: the grasp plane chosen, its frame and configuration
        title += f"\ngripper: plane {grip['plane']}" + (f" of {grip['frame']}" if grip.get("frame") else "") + \
            (f", section at offset {grip['offset']:g} m" if grip.get("cut") == "section" else ", silhouette")
        if "opening" in grip:
            title += f", opening {grip['opening']:g} m"
        elif "closure" in grip:
            title += f", closure {grip['closure']:g}"
        if grip.get("excluded"):
            title += f", without {', '.join(grip['excluded'])}"
    if scene.original is not None:
        rec = src.get("simplification", {})
        title += f"\nsimplified inside the original (dashed), tolerance {rec.get('tolerance', float('nan')):.2g} m"
    main.set_title(title, fontsize=8)
    main.tick_params(labelsize=7)
    if side is not None:
        draw_scene(scene, side, pose)
        _window(scene, side)
        c, l = scene.gripper_center, scene.half_width
        side.set_xlim(c[0] - 1.05 * l, c[0] + 1.05 * l)
        side.set_ylim(c[1] - 1.05 * l, c[1] + 1.05 * l)
        side.set_title(f"sampling window (+-{l:.3g} around the gripper)", fontsize=7)
        side.tick_params(labelsize=6)
    for a, alt in zip(small, alts):
        polys = alt.get("polygons", [])
        for poly in polys:
            a.add_patch(region_patch(np.asarray(poly["polygon"], float),
                                     [np.asarray(h, float) for h in poly.get("holes", [])],
                                     facecolor="tab:purple", alpha=0.35, edgecolor="tab:purple"))
        allp = np.concatenate([np.asarray(p["polygon"], float) for p in polys] or [np.zeros((1, 2))])
        _limits(a, allp, pad=0.15)
        a.set_aspect("equal")
        a.set_title(f"stable pose {alt.get('stable_pose')}: p = {alt.get('probability', 0):.2f}", fontsize=7)
        a.tick_params(labelsize=6)
    for a in [main, side, *small]:
        if a is not None:
            label_axes(a)
    if ax is None:
        tidy(fig)
    if path is not None:
        save_figure(fig, path)
    return fig


def scene_png(scene: "Scene", dpi: int = 80) -> bytes:
    """The preview as PNG bytes (no pyplot, no window): what Jupyter shows for a scene."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(10.5, 5.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(111)
    plot_scene_preview(scene, ax=ax)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
