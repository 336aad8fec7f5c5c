"""What the figures share: pyplot without forcing a backend, saving by extension (atomically),
figure size and resolution, the force arrow, axis labels with units.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING, Optional, Sequence, Tuple, Union

import numpy as np

from .._files import write_bytes_atomic

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..scene import Scene

__all__ = ["pyplot", "save_figure", "force_arrow", "label_axes", "DEFAULT_DPI", "CAGE_COLORS"]

DEFAULT_DPI = 150
CAGE_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink",
               "tab:olive", "tab:cyan")


def pyplot():
    """pyplot, with the backend matplotlib chooses: without a display that is Agg already (so
    headless runs work), with one it is interactive (so ``plt.show()`` works); ``MPLBACKEND``
    overrides both.  Library code never forces a backend.
    """
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig: "Figure", path: Union[str, Path], dpi: Optional[float] = None) -> None:
    """Save ``fig`` in the format of ``path``'s extension (PNG, PDF, SVG, ...), atomically, and
    close it.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".").lower() or "png", dpi=dpi or DEFAULT_DPI,
                bbox_inches="tight")
    write_bytes_atomic(path, buf.getvalue())
    pyplot().close(fig)


def figure(size: Optional[Tuple[float, float]], default: Tuple[float, float], ncols: int = 1,
           **kwargs) -> Tuple["Figure", Sequence["Axes"]]:
    """A figure of ``size`` inches (default ``default``) with ``ncols`` panels side by side."""
    fig, axes = pyplot().subplots(1, ncols, figsize=size or default, squeeze=False, **kwargs)
    return fig, list(axes[0])


def label_axes(ax: "Axes", unit: str = "m") -> None:
    """Equal-aspect x/y axes of the gripper frame, labelled with their unit."""
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")
    ax.set_aspect("equal")


def force_arrow(scene: "Scene", ax: "Axes", directions: Optional[Sequence[np.ndarray]] = None) -> None:
    """The force on the part beside the gripper: gravity, or the push force (one arrow per
    push direction of a sweep, each pressing the part back along ``-v``).
    """
    a, b = scene.gradient()
    if directions is None:
        if np.hypot(a, b) == 0:
            return
        directions = [np.array([a, b]) / np.hypot(a, b)]
    pts = np.concatenate(scene.gripper)
    lo, hi = pts.min(0), pts.max(0)
    size = 0.18 * float(np.max(hi - lo))
    base = np.array([hi[0] + 0.9 * size, (lo[1] + hi[1]) / 2])
    seen: list = []
    for v in directions:
        d = -np.asarray(v, float) / np.linalg.norm(v)  # the force presses the part back
        if any(np.allclose(d, e) for e in seen):
            continue
        seen.append(d)
    tail = base - np.mean(seen, axis=0) * size / 2  # a fan of arrows from one tail
    for d in seen:
        ax.annotate("", xy=tail + d * size, xytext=tail, arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.5))
    label = "gravity" if scene.potential.kind == "gravity" else \
        ("push force" if len(seen) == 1 else f"push forces ({len(seen)} directions)")
    ax.text(base[0], base[1] - 0.75 * size, label, color="tab:red", fontsize=7, ha="center", va="top")
