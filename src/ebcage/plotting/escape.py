"""Figures of one pose's bounds: the escape path in the gripper, the configuration-space
slice with the path coloured by its angle, and the potential along the path against the two
bounds; an animation of the path with a scale bar and the force arrow.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Union

import numpy as np

from .._files import write_bytes_atomic
from ..tolerances import TURNING_RAD
from ._common import Size, figure, force_arrow, gif_frames, label_axes, save_figure, styled, tidy
from .scene import draw_scene, region_patch

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..analysis import Analysis
    from ..scene import Scene

__all__ = ["plot_cspace_slice", "plot_escape_path", "animate_escape_path", "path_length"]


def path_length(scene: "Scene", path: np.ndarray) -> np.ndarray:
    """Cumulative motion along a path, |dt| + rho |dtheta| (the largest distance any point of
    the part moved), from 0 at its start.
    """
    if len(path) < 2:
        return np.zeros(len(path))
    d = np.diff(path, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1]) + scene.rho * np.abs(d[:, 2])
    return np.concatenate([[0.0], np.cumsum(seg)])


def _frames(scene: "Scene", path: np.ndarray, frames: int) -> np.ndarray:
    """Poses at equal motion along the path."""
    if len(path) < 2:
        return path
    s = path_length(scene, path)
    t = np.linspace(0.0, s[-1], frames)
    return np.column_stack([np.interp(t, s, path[:, k]) for k in range(3)])


def plot_cspace_slice(scene: "Scene", theta: float, ax: "Axes", resolution: int = 300, unit: str = "m") -> None:
    """The slice of configuration space at fixed ``theta``: the centroid positions where the part
    would collide (grey), computed exactly at each grid point.
    """
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0) - scene.rho * 1.3, pts.max(0) + scene.rho * 1.3
    xs, ys = np.linspace(lo[0], hi[0], resolution), np.linspace(lo[1], hi[1], resolution)
    X, Y = np.meshgrid(xs, ys)
    q = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, theta)])
    blocked = (scene.penetration_depth(q) > 0).reshape(X.shape)
    ax.contourf(X, Y, blocked.astype(float), levels=[0.5, 1.5], colors=["0.75"])
    label_axes(ax, unit)
    ax.set_title(f"C-space slice at theta = {theta:.3f} rad (grey: collision)", fontsize=8)


@styled
def plot_escape_path(analysis: "Analysis", path: Union[str, Path, None] = None, frames: int = 12,
                     size: Size = None, dpi: Optional[float] = None,
                     unit: str = "m", *, style: Optional[str] = None) -> "Figure":
    """Three panels: the part along the escape path in the gripper; the C-space slice at the
    pose's angle with the centroid's track coloured by theta; the potential above the start
    along the path, with the certified lower bound and the path's upper bound.
    """
    scene = analysis.scene
    fig, (ax, cax, eax) = figure(size, (16, 5.0), ncols=3)
    draw_scene(scene, ax, None, part=False)
    track = np.asarray(analysis.path, float)
    ax.add_patch(region_patch(scene.object_at(analysis.pose), scene.holes_at(analysis.pose),
                              facecolor="tab:blue", alpha=0.45, edgecolor="tab:blue", zorder=4, label="pose"))
    if len(track):
        for k, q in enumerate(_frames(scene, track, frames)[1:]):
            ax.add_patch(region_patch(scene.object_at(q), scene.holes_at(q), fill=False, edgecolor="tab:orange",
                                      alpha=0.25 + 0.6 * k / max(1, frames - 1), lw=0.8, zorder=3))
        ax.plot(track[:, 0], track[:, 1], "-", color="tab:red", lw=1.2, zorder=5, label="escape path (centroid)")
        peak = int(np.argmax(scene.potential_at(track)))
        ax.plot(*track[peak, :2], "o", color="tab:red", ms=5, zorder=6, label="highest potential")
    force_arrow(scene, ax)
    pts = np.concatenate(list(scene.gripper) + [scene.object_at(q) for q in
                                                (track if len(track) else [analysis.pose])])
    lo, hi = pts.min(0), pts.max(0)
    pad = 0.08 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + 3.0 * pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    label_axes(ax, unit)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.16), ncol=3, borderaxespad=0)
    ax.set_title(analysis.summary().replace("; ", "\n"), fontsize=8)

    plot_cspace_slice(scene, float(analysis.pose[2]), cax, unit=unit)
    cax.plot(analysis.pose[0], analysis.pose[1], "o", color="tab:blue", ms=5)
    if len(track) > 1:
        dense = _frames(scene, track, 400)
        turns = float(np.ptp(dense[:, 2])) > TURNING_RAD
        if turns:
            sc = cax.scatter(dense[:, 0], dense[:, 1], c=dense[:, 2], s=3, cmap="viridis", zorder=4)
            fig.colorbar(sc, ax=cax, label="theta along the path (rad)", pad=0.01)
        else:
            cax.plot(dense[:, 0], dense[:, 1], "-", color="tab:red", lw=1.2, zorder=4)
        cax.set_title(f"C-space slice at the pose's theta = {analysis.pose[2]:.3f} rad (grey: collision);\n"
                      + ("the path's colour is its theta: it leaves the slice where theta changes" if turns
                         else "theta stays constant along the path"), fontsize=8)

    p0 = float(scene.potential_at(np.asarray(analysis.pose)))
    if len(track):
        dense = _frames(scene, track, 400)
        eax.plot(path_length(scene, dense), scene.potential_at(dense) - p0, color="tab:red", lw=1.2,
                 label="potential above the start")
    for value, name, style in ((analysis.lower, "certified lower bound", "--"),
                               (analysis.upper, "upper bound (this path)", ":")):
        if value is not None and np.isfinite(value):
            eax.axhline(value, color="k", ls=style, lw=1, label=f"{name} {value:.4g} J")
    eax.set_xlabel(f"motion along the path, |dt| + rho |dtheta| ({unit})")
    eax.set_ylabel("energy above the pose (J)")
    eax.set_ylim(bottom=min(0.0, eax.get_ylim()[0]))
    eax.legend(fontsize=7, loc="lower right")
    eax.set_title("the energy the escape needs", fontsize=8)
    tidy(fig)
    if path is not None:
        save_figure(fig, path, dpi)
    return fig


def _scale_bar(ax: "Axes", span: float, unit: str) -> Any:
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar
    length = 10 ** np.floor(np.log10(span / 4))
    for m in (5, 2):
        if m * length <= span / 4:
            length *= m
            break
    text = f"{length * 1000:g} mm" if unit == "m" and length < 1 else f"{length:g} {unit}"
    return ax.add_artist(AnchoredSizeBar(ax.transData, length, text, "lower left", frameon=False,
                                         size_vertical=0, fontproperties={"size": 7}))


def animate_escape_path(analysis: "Analysis", path: Union[str, Path], frames: int = 60, fps: int = 15,
                        unit: str = "m") -> None:
    """Animated GIF of the part moving along the escape path, with a scale bar, the force on the
    part and the energy above the start.

    The still scene is drawn once; each frame redraws only the part, the label and the scale bar
    over them (blitting).
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon as Patch

    scene = analysis.scene
    track = np.asarray(analysis.path, float)
    if len(track) == 0:
        track = np.asarray([analysis.pose], float)
    poses = _frames(scene, track, frames)
    fig = Figure(figsize=(5.5, 4.5))  # not pyplot's: nothing to show, nothing left open
    ax = fig.subplots()
    draw_scene(scene, ax, None, part=False)
    pts = np.concatenate(list(scene.gripper) + [scene.object_at(q) for q in poses])
    lo, hi = pts.min(0), pts.max(0)
    pad = 0.08 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + 3.0 * pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    label_axes(ax, unit)
    force_arrow(scene, ax)
    bar = _scale_bar(ax, float(np.max(hi - lo)), unit)
    part = Patch(scene.object_at(poses[0]), closed=True, facecolor="tab:orange", alpha=0.6, zorder=4)
    ax.add_patch(part)
    ax.plot(track[:, 0], track[:, 1], "-", color="tab:red", lw=0.8)
    p0 = float(scene.potential_at(np.asarray(analysis.pose)))
    energies = scene.potential_at(poses) - p0
    label = ax.text(0.02, 0.96, "", transform=ax.transAxes, fontsize=8, va="top")

    def update(k: int) -> None:
        part.set_xy(scene.object_at(poses[k]))
        label.set_text(f"energy above start: {float(energies[k]):.4g} J")

    write_bytes_atomic(path, gif_frames(fig, [bar, part, label], update, len(poses), fps))
