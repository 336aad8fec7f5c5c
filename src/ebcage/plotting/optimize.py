"""Figures of a design study: optimisation history, parameter importance, the best design."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ._common import figure, save_figure, styled, tidy
from .result import plot_cages

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["plot_history", "plot_importance", "plot_design", "plot_curves"]


def _finite_top(values: np.ndarray) -> Tuple[np.ndarray, float]:
    """Values with inf (complete cages) drawn just above the largest finite value."""
    fin = values[np.isfinite(values)]
    top = (float(fin.max()) * 1.15 if fin.size and fin.max() > 0 else 1.0)
    return np.where(np.isinf(values), top, values), top


@styled
def plot_history(result: Any, path: Union[str, Path, None] = None, size: Any = None, *,
                 style: Optional[str] = None) -> "Figure":
    """Objective of each trial (grey: infeasible or failed, drawn at 0) and the best so far."""
    vals, best = result.history()
    rows = [r for r in result.rows() if r["state"] in ("COMPLETE", "FAIL")]
    ok = np.array([r["state"] == "COMPLETE" and bool(r["feasible"]) for r in rows], bool)
    shown, top = _finite_top(vals)
    bshown = np.where(np.isinf(best), top, best)
    fig, (ax,) = figure(size, (6.4, 4))
    n = np.arange(1, len(vals) + 1)
    ax.scatter(n[ok], shown[ok], s=14, c="tab:blue", label="trial")
    ax.scatter(n[~ok], shown[~ok], s=14, c="0.6", marker="x", label="infeasible / failed")
    ax.step(n, bshown, where="post", color="tab:red", label="best so far")
    if np.any(np.isinf(vals)):
        ax.axhline(top, color="0.7", ls="--", lw=0.6)
        ax.text(1, top, " complete cage", fontsize=7, va="bottom", color="0.4")
    ax.set_xlabel("trial")
    ax.set_ylabel("certified energy (J)" if result.problem.objective == "energy" else "success probability")
    ax.set_title(f"optimisation history: {result.problem.gripper}, {result.problem.objective} "
                 f"({result.problem.aggregate})", fontsize=9)
    ax.legend(fontsize=7)
    tidy(fig)
    if path is not None:
        save_figure(fig, path)
    return fig


@styled
def plot_importance(importances: Dict[str, float], path: Union[str, Path, None] = None, size: Any = None, *,
                    style: Optional[str] = None) -> "Figure":
    """Horizontal bars of Optuna's parameter importances."""
    items = sorted(importances.items(), key=lambda kv: kv[1])
    fig, (ax,) = figure(size, (6, 0.5 * len(items) + 1.5))
    ax.barh([k for k, _ in items], [v for _, v in items], color="tab:blue")
    ax.set_xlabel("importance (share of the objective's variance, optuna.importance)")
    ax.set_title("parameter importance", fontsize=9)
    tidy(fig)
    if path is not None:
        save_figure(fig, path)
    return fig


@styled
def plot_design(brackets: List[Dict[str, Any]], path: Union[str, Path, None] = None, title: str = "",
                size: Any = None, *, style: Optional[str] = None) -> "Figure":
    """One panel per part: the best design with the part at its best cage and the bracket."""
    fig, axes = figure(size, (5.2 * len(brackets), 4.8), ncols=len(brackets))
    for ax, b in zip(axes, brackets):
        plot_cages(b["result"], ax, top=1)
        lo = "complete" if b["complete"] else ("no cage" if b["lower"] is None else f"{b['lower']:.4g}")
        up = "-" if b["upper"] is None else f"{b['upper']:.4g}"
        ret = ", ".join(f"{r['ratio']:g}x {r['rate']:.0%}" for r in b["retention"])
        ax.set_title(f"{b['part']}: u in [{lo}, {up}]" + (f"\nretention {ret}" if ret else ""), fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    tidy(fig)
    if path is not None:
        save_figure(fig, path)
    return fig


@styled
def plot_curves(curves: Sequence[Tuple[str, str, Sequence[float]]], path: Union[str, Path, None] = None,
                titles: Optional[Dict[str, str]] = None, *, style: Optional[str] = None) -> "Figure":
    """Best objective against evaluations: ``curves`` are (problem, label, best-so-far values);
    one panel per problem (the benchmark's figure).
    """
    problems = list(dict.fromkeys(c[0] for c in curves))
    fig, axes = figure(None, (5.5 * len(problems), 4), ncols=len(problems))
    for ax, prob in zip(axes, problems):
        for _, label, best in (c for c in curves if c[0] == prob):
            b = np.asarray(best, float)
            shown, top = _finite_top(b)
            ax.step(np.arange(1, len(b) + 1), shown, where="post", label=label)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("best objective so far (energy in J, or a probability)")
        ax.set_title((titles or {}).get(prob, prob), fontsize=9)
        ax.legend(fontsize=7)
    tidy(fig)
    if path is not None:
        save_figure(fig, path)
    return fig
