"""What the figures share: pyplot without forcing a backend, saving by extension (atomically, with
the full title in the file's metadata), figure size and resolution, the styles (``"paper"``:
column widths, embedded fonts, a colour-blind-safe palette), the force arrow, axis labels with
units.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import io
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator, Optional, Sequence, Tuple, TypeVar, Union, cast

import numpy as np

from .._files import write_bytes_atomic
from ..errors import ParameterError
from ._layout import full_titles, tidy

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..scene import Scene

__all__ = ["pyplot", "save_figure", "force_arrow", "label_axes", "DEFAULT_DPI", "CAGE_COLORS", "STYLES",
           "PAPER_STYLE", "COLUMN_WIDTHS", "style_context", "styled", "cage_colors", "figure_size", "tidy",
           "gif_frames"]

DEFAULT_DPI = 150
CAGE_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink",
               "tab:olive", "tab:cyan")
#: Okabe & Ito's colour-blind-safe palette (the paper style's; vermillion and black last, red is the force's).
PAPER_COLORS = ("#0072B2", "#E69F00", "#56B4E9", "#009E73", "#CC79A7", "#F0E442", "#D55E00", "#000000")
#: The figure styles: matplotlib's defaults, or the paper style file shipped with ebcage.
STYLES = ("default", "paper")
#: The matplotlib style file of the paper style (usable with ``matplotlib.style.use``).
PAPER_STYLE = Path(__file__).with_name("paper.mplstyle")
#: Widths (inches) of a figure in one column and across two columns of a two-column paper.
COLUMN_WIDTHS = {"single": 3.5, "double": 7.16}
_STYLE: contextvars.ContextVar = contextvars.ContextVar("ebcage_figure_style", default="default")
Size = Union[None, str, Tuple[float, float]]
F = TypeVar("F", bound=Callable[..., Any])


@contextlib.contextmanager
def style_context(style: Optional[str]) -> Iterator[None]:
    """Draw (and save) figures in ``style``: ``"default"`` (matplotlib's settings) or ``"paper"``
    (:data:`PAPER_STYLE`: 7-8 pt fonts, TrueType fonts embedded in PDF, text kept in SVG, the
    Okabe-Ito palette, column-width sizes by default).

    Examples
    --------
    >>> import matplotlib
    >>> with style_context("paper"):
    ...     matplotlib.rcParams["pdf.fonttype"]
    42
    """
    style = style or "default"
    if style not in STYLES:
        raise ParameterError(f"style must be one of {', '.join(STYLES)}, got {style!r}")
    token = _STYLE.set(style)
    try:
        if style == "paper":
            import matplotlib.style
            with matplotlib.style.context(str(PAPER_STYLE)):
                yield
        else:
            yield
    finally:
        _STYLE.reset(token)


def styled(func: F) -> F:
    """Draw (and save) a figure function's figure in the style its keyword ``style`` names
    (see :func:`style_context`); the function declares ``style`` in its signature.
    """
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with style_context(kwargs.get("style")):
            return func(*args, **kwargs)
    return cast(F, wrapper)


def paper_style() -> bool:
    """Whether figures are being drawn in the paper style."""
    return _STYLE.get() == "paper"


def cage_colors() -> Sequence[str]:
    """The colours of cages #1, #2, ... in the current style."""
    return PAPER_COLORS if paper_style() else CAGE_COLORS


def figure_size(size: Size, default: Tuple[float, float], ncols: int = 1) -> Tuple[float, float]:
    """Inches of a figure: ``size`` as (width, height), ``"single"`` or ``"double"`` (a column
    width, the height from ``default``'s proportions), or ``default``; the paper style's
    default is a column width (one panel: single, more: double).

    Examples
    --------
    >>> figure_size("single", (6.0, 4.0))
    (3.5, 2.4)
    """
    if size is None and paper_style():
        size = "single" if ncols == 1 else "double"
    if isinstance(size, str):
        if size not in COLUMN_WIDTHS:
            raise ParameterError(f"size must be W,H in inches, single or double, got {size!r}")
        w = COLUMN_WIDTHS[size]
        # in proportion, but never so flat that the panels lose their texts' room
        return w, round(max(default[1] * w / default[0], min(default[1], 2.4)), 2)
    return tuple(size) if size is not None else default  # type: ignore[return-value]


def pyplot():
    """pyplot, with the backend matplotlib chooses: without a display that is Agg already (so
    headless runs work), with one it is interactive (so ``plt.show()`` works); ``MPLBACKEND``
    overrides both.  Library code never forces a backend.
    """
    import matplotlib.pyplot as plt
    return plt


def _metadata(fig: "Figure", fmt: str) -> dict:
    """The full titles (before wrapping or shortening) as the file's title, where the format has one."""
    title = " | ".join(t.replace("\n", " ") for t in full_titles(fig))
    if not title or fmt not in ("png", "pdf", "svg"):
        return {}
    from .._version import __version__
    meta = {"Title": title}
    if fmt in ("png", "pdf"):
        meta["Software" if fmt == "png" else "Creator"] = f"ebcage {__version__} (matplotlib)"
    return meta


def save_figure(fig: "Figure", path: Union[str, Path], dpi: Optional[float] = None) -> None:
    """Save ``fig`` in the format of ``path``'s extension (PNG, PDF, SVG, ...), atomically, and
    close it; the full titles go into the file's metadata (PNG, PDF and SVG ``Title``).
    """
    import matplotlib
    buf = io.BytesIO()
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    fig.savefig(buf, format=fmt, dpi=dpi or (matplotlib.rcParams["savefig.dpi"] if paper_style() else DEFAULT_DPI),
                bbox_inches="tight", metadata=_metadata(fig, fmt) or None)
    write_bytes_atomic(path, buf.getvalue())
    pyplot().close(fig)


def gif_frames(fig: "Figure", moving: Sequence[Any], update: Callable[[int], object], frames: int,
               fps: float) -> bytes:
    """An animated GIF of ``frames`` frames of ``fig``: ``update(k)`` puts the artists of
    ``moving`` where frame ``k`` has them (in any order of ``k``); the rest is drawn once.

    Each frame copies the still figure and draws the moving artists over it in their z-order
    (blitting: nothing that does not move is redrawn); the moving artists lie over the still
    ones, so an artist that must stay over them (a scale bar, a label) belongs in ``moving``
    too.  Every frame shares one palette (Pillow's median cut of the first, middle and last
    frames: the colours do not change along an animation), each colour mapped to its nearest.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    order = sorted(moving, key=lambda a: a.get_zorder())  # stable: as the figure draws them
    for a in moving:
        a.set_animated(True)  # left out of the still figure
    canvas.draw()
    still = canvas.copy_from_bbox(fig.bbox)

    def shot(k: int) -> np.ndarray:  # frame k's colours as 0xRRGGBB
        canvas.restore_region(still)
        update(k)
        for a in order:
            fig.draw_artist(a)
        rgba = np.asarray(canvas.buffer_rgba())
        return (rgba[..., 0].astype(np.uint32) << 16) | (rgba[..., 1].astype(np.uint32) << 8) | rgba[..., 2]

    def rgb(codes: np.ndarray) -> np.ndarray:
        return np.stack([(codes >> 16) & 255, (codes >> 8) & 255, codes & 255], axis=-1)

    sample = np.concatenate([shot(k) for k in sorted({0, frames // 2, frames - 1})])
    quantized = Image.fromarray(rgb(sample).astype(np.uint8), "RGB").quantize(256)
    flat = quantized.getpalette()[:768]  # type: ignore[index]
    palette = np.asarray(flat, np.int64).reshape(-1, 3)
    known, lut = np.zeros(1 << 24, bool), np.zeros(1 << 24, np.uint8)
    images = []
    for k in range(frames):
        codes = shot(k)
        new = np.unique(codes[~known[codes]])
        for chunk in np.array_split(new, max(1, len(new) // 4096)):
            lut[chunk] = np.argmin(((rgb(chunk).astype(np.int64)[:, None, :] - palette[None]) ** 2).sum(-1), axis=1)
        known[new] = True
        im = Image.fromarray(lut[codes], "P")
        im.putpalette(flat)
        images.append(im)
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    return buf.getvalue()


def figure(size: Size, default: Tuple[float, float], ncols: int = 1,
           **kwargs) -> Tuple["Figure", Sequence["Axes"]]:
    """A figure of ``size`` (see :func:`figure_size`) with ``ncols`` panels side by side."""
    fig, axes = pyplot().subplots(1, ncols, figsize=figure_size(size, default, ncols), squeeze=False, **kwargs)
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
