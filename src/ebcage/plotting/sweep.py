"""Figure of a parameter sweep: the best certified energy against the swept parameter, with
the spread over seeds as error bars (the energy axis starts at zero).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, Optional, Union

import numpy as np

from ._common import Size, figure, save_figure, styled, tidy

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..library.sweep import SweepResult

__all__ = ["plot_sweep"]

_UNITS = {"m": "m", "deg": "degrees", "kg/m^2": "kg/m$^2$"}


@styled
def plot_sweep(sweep: Union["SweepResult", Dict[str, Any]], path: Union[str, Path, None] = None,
               title: Optional[str] = None, *, dpi: Optional[float] = None,
               size: Size = None, style: Optional[str] = None) -> "Figure":
    """Mean best certified energy over the seeds at each value (bars: min to max over the
    seeds), complete cages as triangles along the top edge (with how many seeds gave one),
    values without any cage as crosses on zero.

    ``sweep`` is a :class:`~ebcage.library.sweep.SweepResult` or its ``to_dict()`` (a sweep
    JSON file read back).  ``dpi`` and ``size`` (inches) as for every figure; the format
    follows ``path``'s extension.
    """
    d = sweep if isinstance(sweep, dict) else sweep.to_dict()
    rows = d["rows"]
    seeds = len(d.get("seeds") or [0])
    x = np.array([r["value"] for r in rows], float)
    mean = np.array([np.nan if r["mean"] is None else r["mean"] for r in rows], float)
    lo = np.array([np.nan if r["min"] is None else r["min"] for r in rows], float)
    hi = np.array([np.nan if r["max"] is None else r["max"] for r in rows], float)
    complete = np.array([r["complete_seeds"] for r in rows], int)
    cages = np.array([sum(run["cages"] for run in r["runs"]) for r in rows], int)

    fig, (ax,) = figure(size, (6.0, 4.0))
    fin = np.isfinite(mean)
    what = "best certified energy" if seeds == 1 else f"mean over {seeds} seeds (bars: min to max)"
    if fin.any():
        ax.errorbar(x[fin], mean[fin], yerr=[mean[fin] - lo[fin], hi[fin] - mean[fin]], fmt="o-",
                    color="tab:blue", ecolor="tab:blue", capsize=3, lw=1.2, label=what)
    top = float(np.nanmax(hi)) * 1.15 if fin.any() and np.nanmax(hi) > 0 else 1.0
    if (complete > 0).any():
        # infinite energy: drawn along the top edge (axes coordinates), not at a made-up value
        k = complete > 0
        edge = ax.get_xaxis_transform()
        ax.scatter(x[k], np.full(k.sum(), 0.95), marker="^", color="tab:red", zorder=3, transform=edge,
                   clip_on=False, label="complete cage (infinite energy)" + ("; n/K seeds" if seeds > 1 else ""))
        if seeds > 1:
            for xi, ci in zip(x[k], complete[k]):
                ax.annotate(f"{ci}/{seeds}", (xi, 0.95), xycoords=edge, textcoords="offset points", xytext=(0, -12),
                            ha="center", fontsize=7, color="tab:red")
    none = cages == 0
    if none.any():
        ax.scatter(x[none], np.zeros(none.sum()), marker="x", color="0.4", zorder=3, label="no cage")
    unit = _UNITS.get(d.get("unit", ""), d.get("unit", ""))
    ax.set_xlabel(f"{d['parameter']}" + (f" ({unit})" if unit else ""))
    ax.set_ylabel("best certified escape energy (J)")
    ax.set_ylim(bottom=0.0, top=top * 1.2)
    span = float(x.max() - x.min()) or max(abs(float(x[0])), 1.0)
    ax.set_xlim(float(x.min()) - 0.05 * span, float(x.max()) + 0.05 * span)  # the edge markers too
    if title is None:
        title = (f"Best certified energy against {d['parameter']}: {d['part']} in {d['gripper']}, "
                 f"potential {d['potential'].get('kind', '?')}\n{seeds} seed(s) x {d['samples']} samples")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    tidy(fig)
    if path is not None:
        save_figure(fig, path, dpi)
    return fig
