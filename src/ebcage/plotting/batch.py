"""The summary figure of a batch: best energy per part x gripper (heat map), the trend over
each grid parameter, and the failures by reason.

Examples
--------
>>> import pandas as pd
>>> df = pd.DataFrame({"job_id": ["a", "b"], "status": ["done", "failed"], "reason": [None, "timeout"],
...                    "error": [None, "exceeded the job time limit of 1 s"], "part": ["hex", "L"],
...                    "gripper": ["parallel-jaw", "parallel-jaw"], "part_spec": ["hex", "L"],
...                    "gripper_spec": ["parallel-jaw", "parallel-jaw"], "scene": [None, None],
...                    "samples": [10000, 10000], "best_energy": [0.8, None]})
>>> fig = plot_batch_summary(df)
>>> len(fig.axes) >= 2
True
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

import numpy as np

from ..batch.run import grid_label, summary_tables
from ._common import figure, figure_size, paper_style, pyplot, save_figure, styled, tidy
from ._layout import shorten

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["plot_batch_summary"]


@styled
def plot_batch_summary(jobs: Any, path: Union[str, Path, None] = None, max_trends: int = 3,
                       size: Any = None, dpi: Optional[float] = None, *, style: Optional[str] = None) -> "Figure":
    """Heat map of the best certified energy per part (rows) and gripper (columns), the median
    best energy against each grid parameter (up to ``max_trends``), and failures by reason.

    ``jobs`` is the jobs table (:func:`ebcage.batch.load`) or a results folder.  Complete cages
    are drawn hatched at the top of the colour scale; cells without a cage are blank.  Parts and
    grippers are named by their files' stems (:func:`ebcage.batch.short_labels`).  With ``path``,
    the figure is written there atomically.  ``size``, ``dpi`` and ``style`` as for every figure.
    """
    t = summary_tables(jobs)
    best, trends, failures = t["best"], t["trends"], t["failures"]
    keys = list(dict.fromkeys(trends["parameter"]))[:max_trends] if len(trends) else []
    panels = 1 + len(keys) + 1
    heat_width = max(1.5, 0.5 * best.shape[1])
    if paper_style() or (isinstance(size, str) and panels > 2):  # a column's width: the heat map above the rest
        w, h = figure_size(size or "double", (7.16, 5.6), ncols=1)
        fig = pyplot().figure(figsize=(w, max(h, 2.1 * 2)))
        grid = fig.add_gridspec(2, panels - 1)
        axes: Sequence[Any] = [fig.add_subplot(grid[0, :])] + [fig.add_subplot(grid[1, k]) for k in range(panels - 1)]
    else:
        default = (4.2 + 1.1 * max(1, best.shape[1]) + 3.2 * (panels - 1), 4.2)
        fig, axes = figure(size, default, ncols=panels, gridspec_kw={"width_ratios": [heat_width] + [1] * (panels - 1)})
    _heat(fig, axes[0], best)
    for ax, key in zip(axes[1:], keys):
        g = trends[trends["parameter"] == key]
        vals = list(g["value"])
        numeric = all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
                      for v in vals)
        xs = [float(v) for v in vals] if numeric else list(range(len(vals)))
        ax.plot(xs, g["median_energy"], "o-", label="median")
        ax.plot(xs, g["max_energy"].replace(math.inf, np.nan), "s--", label="max", alpha=0.7)
        if not numeric:
            ax.set_xticks(xs, [str(v) for v in vals], rotation=30)
        ax.set_xlabel(grid_label(key, t["jobs"]))
        ax.set_ylabel("best certified energy (J)")
        ax.set_title(f"trend over {key}", fontsize=9)
        ax.legend(fontsize=7)
    ax = axes[-1]
    if len(failures):
        ax.barh(list(failures["reason"]), list(failures["jobs"]), color="tab:red")
        ax.set_xlabel("failed jobs")
    else:
        ax.text(0.5, 0.5, "no failures", ha="center", va="center", transform=ax.transAxes)
        ax.set_xticks([])
        ax.set_yticks([])
    done = int((t["jobs"]["status"] == "done").sum())
    ax.set_title(f"failures by reason ({len(t['jobs']) - done} of {len(t['jobs'])})", fontsize=9)
    tidy(fig)
    if path is not None:  # atomically, never over an input of the run (and closed: pyplot keeps no copy)
        save_figure(fig, path, dpi)
    return fig


def _heat(fig: "Figure", ax: Any, best: Any) -> None:
    if not best.size:
        ax.text(0.5, 0.5, "no finished jobs", ha="center", va="center", transform=ax.transAxes)
        return
    values = best.to_numpy(dtype=float) if best.size else np.zeros((0, 0))
    finite = values[np.isfinite(values)]
    top = float(finite.max()) if finite.size else 1.0
    shown = np.where(np.isinf(values), top, values)
    im = ax.imshow(np.ma.masked_invalid(shown), cmap="viridis", aspect="auto", vmin=0.0, vmax=top or 1.0)
    fig.colorbar(im, ax=ax, label="best certified energy (J)")
    for (i, j), v in np.ndenumerate(values):
        label: Optional[str] = None
        if np.isinf(v):
            label = "complete"
            ax.add_patch(_hatch(i, j))
        elif np.isfinite(v):
            label = f"{v:.3g}"
        if label:
            ax.text(j, i, label, ha="center", va="center", fontsize=7,
                    color="white" if (np.isinf(v) or v < 0.6 * (top or 1)) else "black")
    ax.set_xticks(range(best.shape[1]), [shorten(str(c), 24) for c in best.columns], rotation=30, ha="right",
                  fontsize=8)
    ax.set_yticks(range(best.shape[0]), [shorten(str(r), 24) for r in best.index], fontsize=8)
    ax.set_xlabel("gripper")
    ax.set_ylabel("part")
    ax.set_title("best energy per part and gripper", fontsize=9)


def _hatch(i: int, j: int):
    from matplotlib.patches import Rectangle
    return Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//", edgecolor="white", lw=0)
