"""Figures (matplotlib): the presentation leaf of ebcage; nothing below it imports it except
the lazy convenience methods (``Result.plot``, ``Scene.plot``, ``Analysis.plot``).

Every figure labels its axes with units (lengths in the scene's unit, ``m`` for the built-ins;
energies in J), says in its title what it shows, keeps legends off the gripper, numbers cages
as the summary table does, draws the force on the part, and is written in the format of the
file's extension (PNG, PDF, SVG, ...) with a chosen size and resolution.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional, Sequence

from ._common import DEFAULT_DPI, force_arrow, pyplot, save_figure
from .escape import animate_escape_path, path_length, plot_cspace_slice, plot_escape_path
from .result import PANELS, plot_cages, plot_diagram, plot_result

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from ..scene import Scene

__all__ = ["plot_scene", "plot_cages", "plot_diagram", "plot_result", "plot_escape_path",
           "animate_escape_path", "plot_sweep", "plot_cspace_slice", "path_length", "pyplot", "save_figure",
           "force_arrow", "PANELS", "DEFAULT_DPI"]

# the names the figure modules of the other rooms use
_mpl = pyplot
_save = save_figure


def _arrow(scene: "Scene", ax: "Axes") -> None:
    force_arrow(scene, ax)


def plot_scene(scene: "Scene", ax: "Axes", pose: Optional[Sequence[float]] = None) -> None:
    """Draw the gripper (grey, with its holes) and, if ``pose`` is given, the part there."""
    from .scene import draw_scene
    draw_scene(scene, ax, pose, part=pose is not None)


# at the end: these modules take _mpl and _save from this package
from .scene import plot_scene_preview, scene_png  # noqa: E402,F401 - Scene.plot and its notebook figure
from .sweep import plot_sweep  # noqa: E402
