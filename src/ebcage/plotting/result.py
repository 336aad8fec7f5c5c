"""The figure of a run: the gripper with the part at the reported cages (numbered as in the
summary table), and the H2 persistence diagram with those cages' pairs numbered alike.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional, Sequence, Union

import numpy as np

from ..errors import ParameterError
from ..results import PushCage
from ._common import Size, cage_colors, figure, force_arrow, label_axes, save_figure, styled, tidy
from ._layout import point_label
from .scene import draw_scene, region_patch

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..results import Result

__all__ = ["plot_cages", "plot_diagram", "plot_result", "PANELS"]

PANELS = ("cages", "diagram")
# above this many points the diagram is drawn as a density (hexagonal bins), not as dots
_DENSITY_FROM = 2000


def _energy(c) -> str:
    text = "complete cage" if c.complete else f"u >= {c.energy:.4g} J"
    if hasattr(c, "angle"):  # a push cage: which direction of the sweep
        text += f", push {np.degrees(c.angle):+.0f} deg"
    return text


def plot_cages(result: "Result", ax: "Axes", top: int = 6, unit: str = "m") -> None:
    """The gripper with the part drawn at the ``top`` best cages, numbered #1, #2, ... as in
    :meth:`~ebcage.results.Result.summary`, and the force on the part.
    """
    scene = result.scene
    draw_scene(scene, ax, None, part=False)
    shown = result.cages[:top]
    handles = []
    colors = cage_colors()
    for i, c in enumerate(shown):
        col = colors[i % len(colors)]
        patch = region_patch(scene.object_at(c.pose), scene.holes_at(c.pose), facecolor=col,
                             alpha=0.25 if i else 0.4, edgecolor=col, lw=1.2, zorder=3 + (top - i))
        ax.add_patch(patch)
        # placed by tidy() where it touches no other number (moved off the part with a leader line)
        point_label(ax, (c.pose[0], c.pose[1]), str(i + 1), color="k", fontsize=8, zorder=20, fontweight="bold")
        patch.set_label(f"#{i + 1}: {_energy(c)}")
        handles.append(patch)
    if shown and all(isinstance(c, PushCage) for c in shown):
        force_arrow(scene, ax, [c.direction for c in shown if isinstance(c, PushCage)])
    else:
        force_arrow(scene, ax)
    pts = np.concatenate(list(scene.gripper) + [scene.object_at(c.pose) for c in shown])
    lo, hi = pts.min(0), pts.max(0)
    pad = 0.1 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + 3.0 * pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    label_axes(ax, unit)
    if handles:  # outside the axes, so that it never covers the gripper
        ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    else:
        ax.text(0.5, 0.5, "no cage found", transform=ax.transAxes, ha="center", color="tab:red")
    n = len(result.cages)
    which = "" if n <= top else f", the best {len(shown)} shown"
    ax.set_title(f"{scene.name}: {n} cage{'s' if n != 1 else ''} found{which}", fontsize=9)


def plot_diagram(result: "Result", ax: "Axes") -> None:
    """H2 persistence diagram (birth against death in the decreasing filtration); a density
    when there are many voids; the reported cages' pairs in red, numbered as the cages.
    """
    p = result.pairs
    if p is None:
        raise ParameterError("this result has no persistence diagram (read from a file): "
                             "plot the cages panel only")
    keep = p.persistence > 0
    fin = keep & ~p.complete
    birth, death = p.birth, p.death
    if np.count_nonzero(fin) > _DENSITY_FROM:
        hb = ax.hexbin(death[fin], birth[fin], gridsize=60, bins="log", cmap="Greys", mincnt=1, lw=0)
        ax.figure.colorbar(hb, ax=ax, label="voids per bin", pad=0.01)
    else:
        ax.scatter(death[fin], birth[fin], s=5, c="0.45", alpha=0.6, lw=0, label="voids")
    rep = np.asarray(result.reported_pairs, dtype=int)
    number = np.flatnonzero(rep >= 0) + 1   # cage numbers; -1: a cage of the slices, not in this diagram
    rep = rep[rep >= 0]
    numbered = not result.sweep  # a push sweep shows the best direction's diagram only
    vals = np.concatenate([death[keep], birth[fin]]) if np.any(keep) else np.array([0.0, 1.0])
    lo, hi = float(vals.min()), float(vals.max())
    span = hi - lo if hi > lo else 1.0
    top = hi + 0.12 * span  # the row of the complete voids (born at +inf), above every finite birth
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.5)
    complete_voids = bool(np.any(p.complete[keep]))
    if complete_voids:
        ax.axhline(top, color="0.6", lw=0.6, ls="--", label="complete voids (+inf row)")
        if np.count_nonzero(fin) <= _DENSITY_FROM:
            ax.scatter(death[keep & p.complete], np.full(np.count_nonzero(keep & p.complete), top), s=5, c="0.45",
                       alpha=0.6, lw=0, marker="^")
    if len(rep):
        done = p.complete[rep]
        y = np.where(done, top, birth[rep])
        for mask, marker, label in ((~done, "o", "reported cages"), (done, "^", "reported complete cages")):
            if np.any(mask):
                ax.scatter(death[rep][mask], y[mask], s=30, c="tab:red", zorder=5, marker=marker, label=label)
        if numbered:
            for k, xk, yk in zip(number, death[rep], y):
                point_label(ax, (xk, yk), f"#{k}", offset=(8, 6), fontsize=7, color="tab:red", ha="left")
    ax.set_xlabel("death: potential of the filling tetrahedron (J)")
    ax.set_ylabel("birth: potential of the closing triangle (J)")
    ax.set_ylim(min(lo, float(birth[fin].min()) if np.any(fin) else lo) - 0.05 * span, top + 0.08 * span)
    if complete_voids:  # the +inf row gets its own tick: a finite birth is never read there
        _infinity_tick(ax, top)
    title = f"H2 persistence: {int(np.count_nonzero(keep)):,} voids"
    if result.scene.potential.kind == "push":
        first = result.cages[0] if result.cages else None
        sweep = bool(result.sweep) and isinstance(first, PushCage)
        v = first.direction if isinstance(first, PushCage) else result.scene.potential.direction
        title += f"\npush direction ({v[0]:.3g}, {v[1]:.3g}){', that of cage #1' if sweep else ''}"
    ax.set_title(title, fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="lower right")


def _infinity_tick(ax: "Axes", top: float) -> None:
    """Label the row at ``top`` "+inf" and drop the finite ticks too close to it."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, MaxNLocator
    lo, _ = ax.get_ylim()
    finite = [t for t in MaxNLocator(nbins=6).tick_values(lo, top) if lo <= t < top]
    step = (finite[1] - finite[0]) if len(finite) > 1 else (top - lo)
    finite = [t for t in finite if t < top - 0.6 * step]
    ax.yaxis.set_major_locator(FixedLocator(finite + [top]))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: "+inf" if v == top else f"{v:.3g}"))


@styled
def plot_result(result: "Result", path: Union[str, Path, None] = None, top: int = 6,
                panels: Sequence[str] = PANELS, size: Size = None,
                dpi: Optional[float] = None, unit: str = "m", *, style: Optional[str] = None) -> "Figure":
    """The cages and the diagram side by side (or the ``panels`` asked for); saved to ``path``
    (format by extension: PNG, PDF, SVG, ...) if given.

    Parameters
    ----------
    result : Result
    path : str or Path, optional
    top : int
        Cages drawn.
    panels : sequence of {"cages", "diagram"}
        A result read from a file has no diagram: only its cages are drawn.
    size : (width, height), "single" or "double", optional
        Inches, or a paper's column width (the height in proportion).
    dpi : float, optional
        Resolution of raster formats.
    unit : str
        Length unit of the axes (the built-in scenes use metres).
    style : {"default", "paper"}, optional
        ``"paper"``: column widths, 7-8 pt fonts embedded in PDF, a colour-blind-safe palette
        (:func:`ebcage.plotting.style_context`).

    Examples
    --------
    >>> from ebcage import synthesize
    >>> from ebcage.library import scenes
    >>> fig = plot_result(synthesize(scenes.load("ring"), samples=5_000, seed=0), style="paper")
    >>> float(round(fig.get_figwidth(), 2))
    7.16
    """
    panels = [q for q in panels if q != "diagram" or result.pairs is not None] or ["cages"]
    for q in panels:
        if q not in PANELS:
            raise ParameterError(f"panels must be among {', '.join(PANELS)}, got {q!r}")
    fig, axes = figure(size, (6.2 * len(panels), 4.8), ncols=len(panels))
    for ax, q in zip(axes, panels):
        if q == "cages":
            plot_cages(result, ax, top=top, unit=unit)
        else:
            plot_diagram(result, ax)
    tidy(fig)
    if path is not None:
        save_figure(fig, path, dpi)
    return fig
