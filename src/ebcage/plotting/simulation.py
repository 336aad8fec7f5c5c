"""Figures and videos of the physics trials of :mod:`ebcage.sim`.

:func:`plot_retention` draws the rows of a batch (retention against the energy ratio, pushing
success rates); :func:`save_video` animates one recorded trial as a GIF or an MP4, with a
scale bar and the arrow of the force on the part (gravity or the push force) or of the push.
Both write atomically, in the format the file's extension names (checked first:
:func:`figure_formats`, :data:`VIDEO_FORMATS`).  The figures are built without pyplot, so they
leave no global state behind.
"""

from __future__ import annotations

import io
import math
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .._checks import need_extra
from .._files import write_bytes_atomic
from ..errors import ParameterError
from ..geometry import transform_polygon
from ..tolerances import NICE_STEP_RTOL, PLOT_RANGE_FLOOR
from ._common import gif_frames

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..scene import Scene
    from ..sim import Trajectory

__all__ = ["plot_retention", "save_video", "trial_figure", "figure_formats", "check_figure_path", "check_video_path",
           "ffmpeg_executable", "VIDEO_FORMATS"]

#: Video formats by extension, and what writes them.
VIDEO_FORMATS: Dict[str, str] = {
    ".gif": "animated GIF (Pillow)",
    ".mp4": "MP4, H.264 (ffmpeg: the system's, or the one of the imageio-ffmpeg package)",
}


def figure_formats() -> List[str]:
    """The extensions a figure can be written in (matplotlib's formats: .png, .pdf, .svg, ...).

    Examples
    --------
    >>> {".png", ".pdf", ".svg"} <= set(figure_formats())
    True
    """
    from matplotlib.backend_bases import FigureCanvasBase
    return sorted("." + k for k in FigureCanvasBase.get_supported_filetypes())


def check_figure_path(path: Union[str, Path], name: str = "path") -> str:
    """The matplotlib format of a figure path, from its extension (a ParameterError if none).

    Examples
    --------
    >>> check_figure_path("fig.PDF")
    'pdf'
    >>> check_figure_path("fig.txt")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: path 'fig.txt': unknown figure format '.txt'; use one of ...
    """
    suffix = Path(path).suffix.lower()
    formats = figure_formats()
    if suffix not in formats:
        raise ParameterError(f"{name} {str(path)!r}: unknown figure format {suffix or '(no extension)'!r}; "
                             f"use one of {', '.join(formats)}")
    return suffix[1:]


def check_video_path(path: Union[str, Path], name: str = "path", require_writer: bool = False) -> str:
    """The video format of a path (``"gif"`` or ``"mp4"``), from its extension; with
    ``require_writer``, also check that the writer is there (ffmpeg for MP4).

    Examples
    --------
    >>> check_video_path("trial.mp4")
    'mp4'
    >>> check_video_path("trial.avi")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: path 'trial.avi': unknown video format '.avi'; use .gif or .mp4
    """
    suffix = Path(path).suffix.lower()
    if suffix not in VIDEO_FORMATS:
        raise ParameterError(f"{name} {str(path)!r}: unknown video format {suffix or '(no extension)'!r}; "
                             f"use {' or '.join(VIDEO_FORMATS)}")
    if require_writer and suffix == ".mp4":
        ffmpeg_executable()
    return suffix[1:]


def ffmpeg_executable() -> str:
    """The ffmpeg executable: the system's, else the one shipped in the imageio-ffmpeg wheel."""
    exe = shutil.which("ffmpeg")
    if exe:
        return exe
    # without ffmpeg on the PATH: the extra's bundled binary (or write a .gif)
    return need_extra("imageio_ffmpeg", "video", "writing MP4", package="imageio-ffmpeg").get_ffmpeg_exe()


def _write_figure(fig: "Figure", path: Union[str, Path], dpi: float) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format=check_figure_path(path), dpi=dpi)
    write_bytes_atomic(path, buf.getvalue())


def plot_retention(rows: Sequence[Dict[str, Any]], path: Union[str, Path, None] = None,
                   dpi: float = 120) -> "Figure":
    """Figure: retention (perturbation rows) against the energy ratio, one line per cage, with
    95 % Wilson intervals; pushing rows appear as bars of their success rate.

    Parameters
    ----------
    rows : sequence of dict
        Rows of :func:`~ebcage.sim.perturb_trials` and :func:`~ebcage.sim.push_trials`.
    path : str or Path, optional
        Write the figure there (format from the extension, see :func:`figure_formats`).
    dpi : float
        Resolution of raster formats.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not registered with pyplot).

    Examples
    --------
    >>> fig = plot_retention([{"mode": "push", "cage": 0, "trials": 10, "successes": 9, "rate": 0.9,
    ...                        "ci_low": 0.596, "ci_high": 0.982}])
    >>> fig.axes[0].get_ylabel()
    'part kept (%)'
    """
    from matplotlib.figure import Figure

    if path is not None:
        check_figure_path(path)
    pert = [r for r in rows if r["mode"] == "perturb"]
    push = [r for r in rows if r["mode"] != "perturb"]
    ncols = int(bool(pert)) + int(bool(push))
    if ncols == 0:
        raise ParameterError("no rows to plot")
    fig = Figure(figsize=(5.2 * ncols, 3.8))
    axes = fig.subplots(1, ncols, squeeze=False)
    k = 0
    if pert:
        _retention_panel(axes[0, k], pert)
        k += 1
    if push:
        _push_panel(axes[0, k], push)
    fig.tight_layout()
    if path is not None:
        _write_figure(fig, path, dpi)
    return fig


def _retention_panel(ax: "Axes", pert: List[Dict[str, Any]]) -> None:
    cages = sorted({r.get("cage") for r in pert}, key=lambda c: (c is None, c or 0))
    absolute = any(r.get("absolute") for r in pert)
    for c in cages:
        rs = sorted((r for r in pert if r.get("cage") == c), key=lambda r: r["ratio"])
        x = np.array([r["ratio"] for r in rs])
        y = np.array([r["rate"] for r in rs])
        lo = np.maximum(0.0, y - np.array([r["ci_low"] for r in rs]))
        hi = np.maximum(0.0, np.array([r["ci_high"] for r in rs]) - y)
        ax.errorbar(x, 100 * y, yerr=100 * np.vstack([lo, hi]), marker="o", capsize=3,
                    label=f"cage {c}" if c is not None else None)
    if not absolute:
        ax.axvline(1.0, color="tab:red", ls="--", lw=1, label="certified bound")
    ax.set_xlabel("impulse kinetic energy (J)" if absolute else "impulse kinetic energy / certified bound")
    ax.set_ylabel("retained (%)")
    ax.set_ylim(-3, 103)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax.set_title(f"perturbation: {pert[0].get('scene', '')}, {pert[0]['trials']} trials per point, "
                 "95% Wilson intervals", fontsize=9)


def _push_panel(ax: "Axes", push: List[Dict[str, Any]]) -> None:
    labels = [("random" if r["mode"] == "push-baseline" else f"cage {r.get('cage')}") for r in push]
    y = np.array([r["rate"] for r in push])
    err = np.maximum(0.0, np.vstack([y - np.array([r["ci_low"] for r in push]),
                                     np.array([r["ci_high"] for r in push]) - y]))
    ax.bar(range(len(push)), 100 * y, yerr=100 * err, capsize=4,
           color=["0.6" if r["mode"] == "push-baseline" else "tab:blue" for r in push])
    ax.set_xticks(range(len(push)), labels)
    ax.set_ylabel("part kept (%)")
    ax.set_ylim(0, 105)
    ax.set_title(f"pushing: {push[0].get('scene', '')}, {push[0]['trials']} trials per bar, "
                 "95% Wilson intervals", fontsize=9)


def _nice_length(span: float) -> float:
    """The largest 1, 2 or 5 x 10^k not above a quarter of ``span``.

    Examples
    --------
    >>> _nice_length(0.3), _nice_length(1.0), _nice_length(0.05)
    (0.05, 0.2, 0.01)
    """
    target = 0.25 * span
    k = math.floor(math.log10(target))
    best = 10.0 ** k
    for m in (2.0, 5.0):
        if m * 10.0 ** k <= target * (1 + NICE_STEP_RTOL):
            best = m * 10.0 ** k
    return float(f"{best:.12g}")


def _length_label(length: float) -> str:
    if length < 0.01:
        return f"{length * 1e3:g} mm"
    if length < 1.0:
        return f"{length * 1e2:g} cm"
    return f"{length:g} m"


def _scale_bar(ax: "Axes", width: float) -> None:
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar
    length = _nice_length(width)
    ax.add_artist(AnchoredSizeBar(ax.transData, length, _length_label(length), "lower left",
                                  pad=0.4, borderpad=0.5, sep=3, frameon=False, size_vertical=0.0,
                                  fontproperties={"size": 7}))


def _force_arrow(ax: "Axes", direction: Tuple[float, float], label: str) -> None:
    """An arrow of unit ``direction`` in the upper right corner of the axes (axes coordinates)."""
    d = np.asarray(direction, float)
    n = float(np.hypot(*d))
    if n == 0:
        return
    d = d / n
    centre = np.array([0.86, 0.84])
    half = 0.07 * d
    ax.annotate("", xy=tuple(centre + half), xytext=tuple(centre - half), xycoords="axes fraction",
                textcoords="axes fraction", arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.6))
    ax.text(centre[0], centre[1] - 0.12, label, transform=ax.transAxes, color="tab:red", fontsize=7,
            ha="center", va="center")


def _arrow_of(scene: "Scene", trajectory: "Trajectory") -> Optional[Tuple[Tuple[float, float], str]]:
    """Perturbation: the force on the part, -grad P (gravity or the push force).  Pushing: the
    gripper's motion.
    """
    if trajectory.mode == "perturb":
        a, b = scene.gradient()
        if a == 0 and b == 0:
            return None
        return (-a, -b), ("gravity" if scene.potential.kind == "gravity" else "force on part")
    travel = trajectory.gripper[-1, :2] - trajectory.gripper[0, :2]
    if not np.any(travel):
        return None
    return (float(travel[0]), float(travel[1])), "push"


class _TrialDrawing:
    """The figure of a recorded trial and how to draw its recorded frame ``i``."""

    def __init__(self, scene: "Scene", trajectory: "Trajectory", frames: np.ndarray):
        from matplotlib.figure import Figure
        from matplotlib.patches import Polygon as Patch

        self.scene, self.trajectory = scene, trajectory
        self.grip_local = [np.asarray(g, float) for g in scene.gripper]
        allpts = [transform_polygon(g, gp) for g in self.grip_local for gp in trajectory.gripper[frames[[0, -1]]]]
        allpts.append(trajectory.poses[frames, :2])
        pts = np.concatenate(allpts)
        pad = scene.object_diameter * 0.7
        lo, hi = pts.min(0) - pad, pts.max(0) + pad
        self.fig = Figure(figsize=(4.5, 4.5 * (hi[1] - lo[1]) / max(hi[0] - lo[0], PLOT_RANGE_FLOOR) + 0.4))
        ax = self.fig.subplots()
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        _scale_bar(ax, float(hi[0] - lo[0]))
        arrow = _arrow_of(scene, trajectory)
        if arrow is not None:
            _force_arrow(ax, *arrow)
        self.gpatches = [Patch(g, closed=True, facecolor="0.55", edgecolor="0.2") for g in self.grip_local]
        self.part = Patch(scene.object_at(trajectory.poses[0]), closed=True, facecolor="tab:blue", alpha=0.5,
                          edgecolor="tab:blue")
        for patch in (*self.gpatches, self.part):
            ax.add_patch(patch)
        self.label = ax.set_title("", fontsize=8)
        #: What a frame changes, and what lies over it (drawn again over each frame of a GIF).
        self.moving = [self.part, self.label, *self.gpatches, *ax.artists, *ax.texts]
        if trajectory.mode == "perturb":
            self.outcome = "stayed" if trajectory.success else "escaped"
        else:
            self.outcome = "kept" if trajectory.success else "lost"

    def draw(self, i: int) -> List[Any]:
        tr = self.trajectory
        self.part.set_xy(self.scene.object_at(tr.poses[i]))
        for gp, g in zip(self.gpatches, self.grip_local):
            gp.set_xy(transform_polygon(g, tr.gripper[i]))
        self.label.set_text(f"{tr.mode} trial {tr.trial} (seed {tr.seed}): t = {tr.t[i]:.2f} s, {self.outcome}")
        return [self.part, self.label, *self.gpatches]


def trial_figure(scene: "Scene", trajectory: "Trajectory", frame: int = -1) -> "Figure":
    """A still of a recorded trial at its recorded frame ``frame`` (default: the last), drawn as
    in :func:`save_video`: gripper, part, scale bar, force or push arrow.

    Examples
    --------
    >>> from ebcage import sim
    >>> from ebcage.library import scenes
    >>> cup = scenes.load("cup")
    >>> tr = sim.replay_trial(cup, [0, 0.0499, 0], 0, energy=0.5886, ratio=0.5, duration=0.01, record_every=10)
    >>> trial_figure(cup, tr).axes[0].get_title()
    'perturb trial 0 (seed 0): t = 0.01 s, stayed'
    """
    n = len(trajectory.t)
    if n == 0:
        raise ParameterError("empty trajectory")
    if not -n <= frame < n:
        raise ParameterError(f"frame must be in [{-n}, {n - 1}], got {frame}")
    drawing = _TrialDrawing(scene, trajectory, np.arange(n))
    drawing.draw(frame % n)
    return drawing.fig


def save_video(scene: "Scene", trajectory: "Trajectory", path: Union[str, Path], fps: int = 25,
               max_frames: int = 150, dpi: float = 100) -> None:
    """Write an animation of a recorded trial: ``.gif`` (Pillow) or ``.mp4`` (H.264 by ffmpeg).

    Frames are taken at simulated-time intervals of 1/fps (real time) unless that gives more
    than ``max_frames``, in which case the trial is sped up.  Every frame has a scale bar and
    the arrow of the force on the part (gravity or the push force; pushing: the push).

    Parameters
    ----------
    scene : Scene
        The scene of the trial.
    trajectory : Trajectory
        A trial recorded by :func:`~ebcage.sim.replay_trial`.
    path : str or Path
        Output file; its extension chooses the format (:data:`VIDEO_FORMATS`).
    fps : int
        Frames per second.
    max_frames : int
        At most this many frames.
    dpi : float
        Resolution.
    """
    from matplotlib import animation, rc_context

    fmt = check_video_path(path)
    t = trajectory.t
    if len(t) == 0:
        raise ParameterError("empty trajectory")
    n = int(min(max_frames, max(2, math.ceil((t[-1] - t[0]) * fps) + 1)))
    want = np.linspace(t[0], t[-1], n)
    idx = np.minimum(np.searchsorted(t, want), len(t) - 1)
    drawing = _TrialDrawing(scene, trajectory, idx)
    if fmt == "gif":  # blitted: only the part, the gripper and what lies over them are redrawn
        drawing.fig.set_dpi(dpi)
        write_bytes_atomic(path, gif_frames(drawing.fig, drawing.moving, lambda j: drawing.draw(int(idx[j])), n, fps))
        return
    anim = animation.FuncAnimation(drawing.fig, lambda j: drawing.draw(int(idx[j])), frames=n, blit=False)
    with tempfile.TemporaryDirectory(prefix="ebcage-video-") as tmp:
        out = Path(tmp) / f"video.{fmt}"
        with rc_context({"animation.ffmpeg_path": ffmpeg_executable()}):
            anim.save(str(out), writer=animation.FFMpegWriter(fps=fps, codec="h264"), dpi=dpi)
        write_bytes_atomic(path, out.read_bytes())
