"""Figure of grasp success under pose uncertainty: the caged region at the nominal theta."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional, Union

import numpy as np

from ..tolerances import PLOT_RANGE_FLOOR, TINY_POSITIVE
from ._common import figure, label_axes, save_figure, styled, tidy
from .scene import plot_scene

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..optimize.robustness import GraspSuccess
    from ..synthesis.pipeline import CageComplex

__all__ = ["plot_success"]


@styled
def plot_success(grasp: "GraspSuccess", path: Union[str, Path, None] = None,
                 cage_complex: Optional["CageComplex"] = None, resolution: int = 120, *,
                 style: Optional[str] = None) -> "Figure":
    """Left: certified lower bound over (x, y) at the nominal theta (white: collision, pale:
    below u_t), the gripper, the part at the nominal pose and the sampled poses (green:
    success).  Right: histogram of the sampled poses' bounds with u_t.

    ``cage_complex`` is the complex the probability came from (default: the one kept on
    ``grasp``, or one rebuilt with its parameters).
    """
    from matplotlib.colors import ListedColormap

    from ..optimize.robustness import region_grid
    from ..synthesis.pipeline import CageComplex
    scene = grasp.scene
    cc = cage_complex or grasp.cage_complex
    if cc is None:
        p = grasp.complex_parameters
        cc = CageComplex(scene, samples=p["samples"], seed=p["seed"], copies=p["copies"],
                         filtration=p["filtration"])
    fig, (ax, hx) = figure(None, (11, 4.8), ncols=2, gridspec_kw={"width_ratios": [1.4, 1]})
    pts = np.concatenate(list(scene.gripper) + [scene.object_at(grasp.nominal)])
    lo, hi = pts.min(0) - 0.3 * scene.rho, pts.max(0) + 0.3 * scene.rho
    xs, ys, low = region_grid(cc, float(grasp.nominal[2]), (lo[0], hi[0], lo[1], hi[1]), resolution, scene)
    finite = low[np.isfinite(low) & (low > 0)]
    top = max(float(finite.max()) if finite.size else 0.0, 2.0 * grasp.threshold, PLOT_RANGE_FLOOR)
    shown = np.where(np.isinf(low), top, low)
    caged = np.where(shown >= max(grasp.threshold, TINY_POSITIVE), shown, np.nan)
    below = np.where((shown > 0) & (shown < grasp.threshold), 1.0, np.nan)
    ext = (xs[0], xs[-1], ys[0], ys[-1])
    ax.imshow(below, origin="lower", extent=ext, cmap=ListedColormap(["#f3e3c3"]), zorder=0)
    im = ax.imshow(caged, origin="lower", extent=ext, cmap="viridis", vmin=0.0, vmax=top, zorder=1)
    fig.colorbar(im, ax=ax, shrink=0.8, label="certified lower bound (top colour: complete)")
    plot_scene(scene, ax, pose=grasp.nominal)
    q, ok = grasp.poses, grasp.success
    keep = np.arange(len(q))[:: max(1, len(q) // 1500)]
    ax.scatter(q[keep][~ok[keep], 0], q[keep][~ok[keep], 1], s=2, c="tab:red", lw=0, zorder=5, label="failure")
    ax.scatter(q[keep][ok[keep], 0], q[keep][ok[keep], 1], s=2, c="lime", lw=0, zorder=6, label="success")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    label_axes(ax)
    ax.legend(fontsize=7, loc="upper left", markerscale=4)
    plo, phi = grasp.interval
    ax.set_title(f"{scene.name}: caged region at theta = {grasp.nominal[2]:.3f} rad (u_t = {grasp.threshold:g})\n"
                 f"P(success) = {grasp.probability:.3f} [{plo:.3f}, {phi:.3f}] over {grasp.trials} poses",
                 fontsize=8)
    lb = grasp.lower[np.isfinite(grasp.lower)]
    n_inf = int(np.count_nonzero(np.isinf(grasp.lower)))
    if lb.size:
        hx.hist(lb, bins=40, color="tab:blue", alpha=0.7)
    hx.axvline(grasp.threshold, color="tab:red", ls="--", label=f"u_t = {grasp.threshold:g}")
    c = grasp.counts
    hx.set_title(f"bounds of the sampled poses ({c['in_collision']} in collision, {n_inf} complete)", fontsize=8)
    hx.set_xlabel("certified lower bound (J)")
    hx.set_ylabel("poses")
    hx.legend(fontsize=7)
    tidy(fig)
    if path is not None:
        save_figure(fig, path)
    return fig
