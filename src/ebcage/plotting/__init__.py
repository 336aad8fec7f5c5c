"""Figures: the gripper with the part at the reported cages, and the H2 persistence diagram."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional, Sequence, Union

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..scene import Scene
    from ..synthesis import Result

__all__ = ["plot_scene", "plot_cages", "plot_diagram", "plot_result", "plot_escape_path",
           "animate_escape_path", "plot_sweep",
           "plot_cspace_slice"]


def _mpl():
    """pyplot, with the backend matplotlib chooses: without a display that is Agg already (so
    headless runs work), with one it is interactive (so ``plt.show()`` works); ``MPLBACKEND``
    overrides both.  Library code never forces a backend.
    """
    import matplotlib.pyplot as plt
    return plt


def plot_scene(scene: "Scene", ax: "Axes", pose: Optional[Sequence[float]] = None) -> None:
    """Draw the gripper (grey, with its holes) and, if ``pose`` is given, the part there."""
    from .scene import draw_scene
    draw_scene(scene, ax, pose, part=pose is not None)


def _arrow(scene: "Scene", ax: "Axes") -> None:
    a, b = scene.gradient()
    n = np.hypot(a, b)
    if n == 0:
        return
    # the part is pushed back along -grad P (gravity: down; push: against the push direction)
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0), pts.max(0)
    size = 0.15 * float(np.max(hi - lo))
    d = -np.array([a, b]) / n
    start = np.array([hi[0] + 0.6 * size, (lo[1] + hi[1]) / 2]) - d * size / 2
    label = "gravity" if scene.potential.kind == "gravity" else "force on part"
    ax.annotate("", xy=start + d * size, xytext=start,
                arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.5))
    ax.text(*(start + d * size * 1.1), label, color="tab:red", fontsize=7, ha="center")


def _push_arrows(scene: "Scene", ax: "Axes", directions) -> None:
    """One arrow per distinct push direction, drawn beside the gripper."""
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0), pts.max(0)
    size = 0.18 * float(np.max(hi - lo))
    base = np.array([hi[0] + 0.9 * size, lo[1] + 0.2 * size])
    seen = []
    for d in directions:
        d = np.asarray(d, float)
        if any(np.allclose(d, e) for e in seen):
            continue
        seen.append(d)
        ax.annotate("", xy=base + d * size, xytext=base,
                    arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.2))
    if seen:
        ax.text(base[0], base[1] - 0.25 * size, "push", color="tab:red", fontsize=7, ha="center")


def plot_cages(result: "Result", ax: "Axes", top: int = 6) -> None:
    """The gripper with the part drawn at the ``top`` best cages and their energies."""
    from .scene import region_patch
    scene = result.scene
    plot_scene(scene, ax)
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink",
              "tab:olive", "tab:cyan"]
    handles = []
    for i, c in enumerate(result.cages[:top]):
        col = colors[i % len(colors)]
        patch = region_patch(scene.object_at(c.pose), scene.holes_at(c.pose), facecolor=col,
                             alpha=0.25 if i else 0.4, edgecolor=col, lw=1.2, zorder=3 + (top - i))
        ax.add_patch(patch)
        ax.plot(c.pose[0], c.pose[1], "+", color=col, ms=6, zorder=10)
        label = "complete cage" if c.complete else f"u >= {c.energy:.4g}"
        patch.set_label(f"#{i + 1}: {label}")
        handles.append(patch)
    if result.cages and hasattr(result.cages[0], "direction"):
        _push_arrows(scene, ax, [c.direction for c in result.cages[:top]])
    else:
        _arrow(scene, ax)
    pts = np.concatenate(list(scene.gripper) + [scene.object_at(c.pose) for c in result.cages[:top]])
    lo, hi = pts.min(0), pts.max(0)
    pad = 0.1 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + 2.5 * pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    if handles:
        ax.legend(handles=handles, fontsize=7, loc="upper left", framealpha=0.8)
    else:
        ax.text(0.5, 0.5, "no cage found", transform=ax.transAxes, ha="center", color="tab:red")
    ax.set_title(f"{scene.name}: {len(result.cages)} cage(s), best {top} shown", fontsize=9)


def plot_diagram(result: "Result", ax: "Axes") -> None:
    """H2 persistence diagram (birth vs death, decreasing filtration) with reported voids in red."""
    p = result.pairs
    keep = p.persistence > 0
    fin = keep & ~p.complete
    birth, death = p.birth, p.death
    ax.scatter(death[fin], birth[fin], s=4, c="0.5", alpha=0.5, label="voids", lw=0)
    rep = np.asarray(result.reported_pairs, dtype=int)
    rep_f = rep[~p.complete[rep]] if len(rep) else rep
    rep_c = rep[p.complete[rep]] if len(rep) else rep
    if np.any(fin) or len(rep):
        vals = np.concatenate([death[keep], birth[fin]]) if np.any(keep) else np.array([0.0, 1.0])
        lo, hi = float(vals.min()), float(vals.max())
        span = hi - lo if hi > lo else 1.0
        top = hi + 0.08 * span
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.5)
        ax.scatter(death[rep_f], birth[rep_f], s=22, c="tab:red", label="reported cages", zorder=5)
        ax.scatter(death[rep_c], np.full(len(rep_c), top), s=22, marker="^", c="tab:red", zorder=5,
                   label="complete cages (born at +inf)" if len(rep_c) else None)
        ax.axhline(top, color="0.7", lw=0.5, ls="--")
    ax.set_xlabel("death (potential of the filling tetrahedron)")
    ax.set_ylabel("birth (potential of the closing triangle)")
    ax.set_title("H2 persistence (decreasing potential)", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")


def plot_result(result: "Result", path: Union[str, Path, None] = None, top: int = 6) -> "Figure":
    """Both panels side by side; saved to ``path`` if given."""
    plt = _mpl()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.8))
    plot_cages(result, a, top=top)
    plot_diagram(result, b)
    fig.tight_layout()
    if path is not None:
        _save(fig, path)
    return fig


def _path_frames(path: np.ndarray, frames: int) -> np.ndarray:
    """Poses at equal arc length (|dt| + rho |dtheta| with rho = 1 is enough to space them)."""
    if len(path) < 2:
        return path
    seg = np.abs(np.diff(path[:, :2], axis=0)).sum(1) + np.abs(np.diff(path[:, 2]))
    s = np.concatenate([[0], np.cumsum(seg)])
    t = np.linspace(0, s[-1], frames)
    return np.column_stack([np.interp(t, s, path[:, k]) for k in range(3)])


def plot_cspace_slice(scene: "Scene", theta: float, ax: "Axes", levels: Sequence[float] = (),
                      resolution: int = 300) -> None:
    """The slice of configuration space at fixed ``theta``: forbidden reference-point positions
    (grey) and the potential's level lines at ``levels`` (dashed).
    """
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0) - scene.rho * 1.3, pts.max(0) + scene.rho * 1.3
    xs, ys = np.linspace(lo[0], hi[0], resolution), np.linspace(lo[1], hi[1], resolution)
    X, Y = np.meshgrid(xs, ys)
    q = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, theta)])
    blocked = (scene.penetration_depth(q) > 0).reshape(X.shape)
    ax.contourf(X, Y, blocked.astype(float), levels=[0.5, 1.5], colors=["0.75"])
    a, b = scene.gradient()
    if levels and (a or b):
        P = a * X + b * Y
        cs = ax.contour(X, Y, P, levels=sorted(levels), colors=["tab:green", "tab:red"][:len(levels)],
                        linestyles="--", linewidths=1)
        ax.clabel(cs, fmt="%.3g", fontsize=7)
    ax.set_aspect("equal")
    ax.set_title(f"C-space slice at theta = {theta:.3f} rad (grey: collision)", fontsize=8)


def plot_escape_path(analysis, path=None, frames: int = 12):
    """The gripper, the part at intervals along the escape path and the centroid's track;
    beside it the configuration-space slice at the pose's angle with the two bound levels.
    """
    from matplotlib.patches import Polygon as Patch
    plt = _mpl()
    scene = analysis.scene
    fig, (ax, cax) = plt.subplots(1, 2, figsize=(12, 5.5))
    plot_scene(scene, ax)
    track = np.asarray(analysis.path, float)
    ax.add_patch(Patch(scene.object_at(analysis.pose), closed=True, facecolor="tab:blue", alpha=0.45,
                       edgecolor="tab:blue", zorder=4, label="pose"))
    if len(track):
        for k, q in enumerate(_path_frames(track, frames)[1:]):
            ax.add_patch(Patch(scene.object_at(q), closed=True, fill=False, edgecolor="tab:orange",
                               alpha=0.25 + 0.6 * k / max(1, frames - 1), lw=0.8, zorder=3))
        ax.plot(track[:, 0], track[:, 1], "-", color="tab:red", lw=1.2, zorder=5, label="escape path")
        peak = int(np.argmax(scene.potential_at(track)))
        ax.plot(*track[peak, :2], "o", color="tab:red", ms=5, zorder=6, label="highest potential")
    _arrow(scene, ax)
    pts = np.concatenate(list(scene.gripper) + [scene.object_at(q) for q in
                                                (track if len(track) else [analysis.pose])])
    lo, hi = pts.min(0), pts.max(0)
    pad = 0.08 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + 2.5 * pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(analysis.summary().replace("; ", "\n"), fontsize=8)
    p0 = float(scene.potential_at(np.asarray(analysis.pose)))
    levels = [p0 + v for v in (analysis.lower, analysis.upper) if v is not None and np.isfinite(v)]
    plot_cspace_slice(scene, float(analysis.pose[2]), cax, levels)
    cax.plot(analysis.pose[0], analysis.pose[1], "o", color="tab:blue", ms=5)
    if len(track):
        cax.plot(track[:, 0], track[:, 1], "-", color="tab:red", lw=1)
    fig.tight_layout()
    if path is not None:
        _save(fig, path)
    return fig


def animate_escape_path(analysis, path, frames: int = 60, fps: int = 15) -> None:
    """Animated GIF of the part moving along the escape path."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Polygon as Patch
    plt = _mpl()
    scene = analysis.scene
    track = np.asarray(analysis.path, float)
    if len(track) == 0:
        track = np.asarray([analysis.pose], float)
    poses = _path_frames(track, frames)
    fig, ax = plt.subplots(figsize=(5, 4.5))
    plot_scene(scene, ax)
    pts = np.concatenate(list(scene.gripper) + [scene.object_at(q) for q in poses])
    lo, hi = pts.min(0), pts.max(0)
    pad = 0.08 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    part = Patch(scene.object_at(poses[0]), closed=True, facecolor="tab:orange", alpha=0.6, zorder=4)
    ax.add_patch(part)
    ax.plot(track[:, 0], track[:, 1], "-", color="tab:red", lw=0.8)
    p0 = float(scene.potential_at(np.asarray(analysis.pose)))
    label = ax.text(0.02, 0.96, "", transform=ax.transAxes, fontsize=8, va="top")

    def update(k):
        part.set_xy(scene.object_at(poses[k]))
        label.set_text(f"energy above start: {float(scene.potential_at(poses[k])) - p0:.4g}")
        return part, label

    anim = FuncAnimation(fig, update, frames=len(poses), blit=True)
    import tempfile
    from pathlib import Path as _P

    from .._files import write_bytes_atomic
    with tempfile.TemporaryDirectory() as d:
        tmp = _P(d) / "anim.gif"
        anim.save(tmp, writer=PillowWriter(fps=fps))
        write_bytes_atomic(path, tmp.read_bytes())
    plt.close(fig)


def _save(fig, path) -> None:
    import io as _io

    from .._files import write_bytes_atomic
    buf = _io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".") or "png", dpi=130)
    write_bytes_atomic(path, buf.getvalue())
    _mpl().close(fig)


# at the end: plotting/sweep.py takes _mpl and _save from this module
from .scene import plot_scene_preview, scene_png  # noqa: E402,F401 - Scene.plot and its notebook figure
from .sweep import plot_sweep  # noqa: E402
