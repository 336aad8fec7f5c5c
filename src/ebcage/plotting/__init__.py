"""Figures (matplotlib): the presentation leaf of ebcage; nothing below it imports it except
the lazy convenience methods (``Result.plot``, ``Scene.plot``, ``Analysis.plot``).

Every figure labels its axes with units (lengths in the scene's unit, ``m`` for the built-ins;
energies in J), says in its title what it shows, keeps legends off the gripper, numbers cages
as the summary table does, draws the force on the part, and is written in the format of the
file's extension (PNG, PDF, SVG, ...) with a chosen size and resolution.
"""

from __future__ import annotations

from ._common import COLUMN_WIDTHS, DEFAULT_DPI, PAPER_STYLE, STYLES, force_arrow, pyplot, save_figure, style_context
from .escape import animate_escape_path, path_length, plot_cspace_slice, plot_escape_path
from .result import PANELS, plot_cages, plot_diagram, plot_result
from .scene import plot_scene, plot_scene_preview, scene_png  # noqa: F401 - Scene.plot and its notebook figure
from .sweep import plot_sweep

__all__ = ["plot_scene", "plot_cages", "plot_diagram", "plot_result", "plot_escape_path",
           "animate_escape_path", "plot_sweep", "plot_cspace_slice", "path_length", "pyplot", "save_figure",
           "force_arrow", "PANELS", "DEFAULT_DPI", "STYLES", "PAPER_STYLE", "COLUMN_WIDTHS", "style_context"]
