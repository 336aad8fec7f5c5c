r"""Text that never overlaps: what every figure runs before it is shown or saved.

:func:`tidy` lays a finished figure out and then, measuring every text with the renderer,

- wraps (or, past three lines, shortens with an ellipsis) titles wider than their axes, and
  keeps the full texts for the file's metadata (:func:`full_titles`);
- thins the ticks of an axis whose labels touch (numeric axes) or turns and shortens them
  (named categories), so the tick density follows the axis length;
- places the labels made by :func:`point_label` (the cage numbers) where they touch no other
  text and stay inside their axes, with a thin leader line when moved off their point, and
  hides one that finds no free place (its cage is still in the legend).

Examples
--------
>>> from matplotlib.figure import Figure
>>> fig = Figure(figsize=(3, 2))
>>> ax = fig.add_subplot()
>>> _ = ax.set_title("a very long title " * 6)
>>> tidy(fig)
>>> "\n" in ax.get_title() or ax.get_title().endswith("…")
True
>>> full_titles(fig)[0].startswith("a very long title")
True
"""

from __future__ import annotations

import textwrap
import weakref
from typing import TYPE_CHECKING, Any, Callable, List, Optional, Tuple

import numpy as np

from ..tolerances import TICK_RTOL

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.text import Annotation

__all__ = ["tidy", "point_label", "full_titles", "shorten", "MAX_TITLE_LINES"]

MAX_TITLE_LINES = 3
_LABEL_GID = "ebcage-point-label"
_PAD = 1.5  # pixels kept between two texts
# what tidy() keeps about the artists it changes (weakly: figures come and go)
_ORIGINAL: "weakref.WeakKeyDictionary[Any, str]" = weakref.WeakKeyDictionary()     # text as written
_TITLES: "weakref.WeakKeyDictionary[Any, List[str]]" = weakref.WeakKeyDictionary()  # a figure's full titles
_OFFSET: "weakref.WeakKeyDictionary[Any, Tuple[float, float]]" = weakref.WeakKeyDictionary()  # preferred place


def _suptitle(fig: "Figure") -> Any:
    return getattr(fig, "_suptitle", None)  # matplotlib keeps the suptitle there; None before one is set


def _renderer(fig: "Figure") -> Any:
    canvas: Any = fig.canvas
    if not hasattr(canvas, "get_renderer"):  # a Figure made without pyplot: give it an Agg canvas
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        canvas = FigureCanvasAgg(fig)
    return canvas.get_renderer()


def point_label(ax: "Axes", xy: Tuple[float, float], text: str, offset: Tuple[float, float] = (0.0, 0.0),
                **style: Any) -> "Annotation":
    """A label of the data point ``xy`` that :func:`tidy` may move off the point (with a leader
    line) so that it touches no other text; ``offset`` (points) is where it would rather be.
    """
    color = style.get("color", "k")
    ann = ax.annotate(text, xy, xytext=offset, textcoords="offset points", gid=_LABEL_GID,
                      ha=style.pop("ha", "center"), va=style.pop("va", "center"), annotation_clip=False,
                      arrowprops=dict(arrowstyle="-", lw=0.5, color=color, shrinkA=0, shrinkB=0), **style)
    if ann.arrow_patch is not None:
        ann.arrow_patch.set_visible(False)
    _OFFSET[ann] = (float(offset[0]), float(offset[1]))
    return ann


def full_titles(fig: "Figure") -> List[str]:
    """The titles of ``fig`` as they were written, before :func:`tidy` wrapped or shortened them."""
    return list(_TITLES.get(fig, []))


def _overlap(a, b, pad: float = _PAD) -> bool:
    return a.x0 < b.x1 + pad and b.x0 < a.x1 + pad and a.y0 < b.y1 + pad and b.y0 < a.y1 + pad


def _wrap(text: str, chars: int) -> str:
    lines: List[str] = []
    for line in text.split("\n"):
        lines += textwrap.wrap(line, max(8, chars), break_on_hyphens=False) or [""]
    if len(lines) > MAX_TITLE_LINES:
        last = lines[MAX_TITLE_LINES - 1]
        lines = lines[:MAX_TITLE_LINES - 1] + [last[:max(1, len(last) - 1)].rstrip() + "…"]
    return "\n".join(lines)


def _fit_title(t, width: float, renderer, original: str) -> None:
    """Wrap ``original`` into ``t`` at the most characters a line that keep it ``width`` pixels wide."""
    if not original:
        return
    upright = abs(t.get_rotation() % 180 - 90) < 1  # a y label: its length is its height

    def length() -> float:
        box = t.get_window_extent(renderer)
        return box.height if upright else box.width

    t.set_text(original)
    w = length()
    if w <= width:
        return
    chars = int(max(len(line) for line in original.split("\n")) * width / w)
    for n in range(max(8, chars + 2), 7, -1):
        t.set_text(_wrap(original, n))
        if length() <= width:
            return


def _titles(fig: "Figure", renderer) -> None:
    texts = [t for t in _title_texts(fig) if t.get_text()]
    if fig not in _TITLES:  # the texts as written, before any wrapping
        _TITLES[fig] = [t.get_text() for t in texts]
    fw = fig.bbox.width
    for ax in fig.axes:
        box = ax.get_position().transformed(fig.transFigure)
        rooms = [(t, min(fw * 0.98, max(box.width * 1.04, 60.0))) for t in _axes_titles(ax)]
        rooms += [(ax.xaxis.label, max(box.width * 1.1, 60.0)), (ax.yaxis.label, max(box.height * 1.05, 60.0))]
        for t, room in rooms:
            if t.get_text():
                _fit_title(t, room, renderer, _ORIGINAL.setdefault(t, t.get_text()))
    sup = _suptitle(fig)
    if sup is not None and sup.get_text():
        _fit_title(sup, fw * 0.96, renderer, _ORIGINAL.setdefault(sup, sup.get_text()))


def _axes_titles(ax: "Axes") -> List[Any]:
    """The three title slots of ``ax`` (centre, left, right)."""
    return [t for t in (ax.title, getattr(ax, "_left_title", None), getattr(ax, "_right_title", None))
            if t is not None]


def _title_texts(fig: "Figure") -> List[Any]:
    out = [t for ax in fig.axes for t in _axes_titles(ax)]
    sup = _suptitle(fig)
    return out + ([sup] if sup is not None else [])


def _shown_ticklabels(axis, renderer) -> list:
    lo, hi = sorted(axis.get_view_interval())
    span = (hi - lo) or 1.0
    out = []
    for tick in axis.get_major_ticks():
        loc = tick.get_loc()
        if loc is None or not (lo - TICK_RTOL * span <= loc <= hi + TICK_RTOL * span):
            continue
        for lab in (tick.label1, tick.label2):
            if lab.get_visible() and lab.get_text():
                out.append(lab.get_window_extent(renderer))
    return out


def _crowded(axis, renderer) -> bool:
    boxes = _shown_ticklabels(axis, renderer)
    return any(_overlap(a, b, 2.0) for i, a in enumerate(boxes) for b in boxes[i + 1:])


def _thin_ticks(ax: "Axes", renderer) -> bool:
    """Fewer ticks (numbers) or turned, shortened labels (categories) where labels touch."""
    from matplotlib.ticker import FixedLocator, MaxNLocator, NullFormatter
    changed = False
    for axis in (ax.xaxis, ax.yaxis):
        if isinstance(axis.get_major_formatter(), NullFormatter) or axis.get_scale() != "linear":
            continue
        if not _crowded(axis, renderer):
            continue
        changed = True
        locator = axis.get_major_locator()
        if isinstance(locator, FixedLocator):  # named categories: turn them, then shorten them
            labels = [t for t in axis.get_ticklabels()]
            if axis is ax.xaxis and all(t.get_rotation() == 0 for t in labels):
                for t in labels:
                    t.set_rotation(30)
                    t.set_horizontalalignment("right")
            else:
                for t in labels:
                    s = t.get_text()
                    if len(s) > 6:
                        t.set_text(s[:max(5, int(len(s) * 0.75)) - 1] + "…")
            continue
        n = max(1, len([loc for loc in axis.get_majorticklocs()
                        if min(axis.get_view_interval()) <= loc <= max(axis.get_view_interval())]))
        for bins in range(max(1, n - 1), 0, -1):
            axis.set_major_locator(MaxNLocator(nbins=bins, steps=[1, 2, 2.5, 5, 10]))
            if not _crowded(axis, renderer):
                break
    return changed


def _place_labels(fig: "Figure", renderer) -> None:
    """Move the point labels so that no two texts touch; hide those without a free place."""
    from matplotlib.text import Annotation
    labels = [t for t in fig.findobj(Annotation) if isinstance(t, Annotation) and t.get_gid() == _LABEL_GID]
    if not labels:
        return
    fixed = [t.get_window_extent(renderer) for t in _visible_texts(fig, renderer) if t.get_gid() != _LABEL_GID]
    fixed += [leg.get_window_extent(renderer) for ax in fig.axes for leg in [ax.get_legend()] if leg is not None]
    placed: list = []
    rings = [(0.0, 0.0)] + [(r * np.cos(a), r * np.sin(a)) for r in (9.0, 15.0, 22.0, 30.0, 40.0)
                            for a in np.radians(np.arange(45.0, 405.0, 45.0))]
    for lab in labels:
        ax = lab.axes
        if ax is None:
            continue
        inside = ax.get_window_extent(renderer)
        pref = np.asarray(_OFFSET.get(lab, (0.0, 0.0)), float)
        for dx, dy in rings:
            lab.xyann = (pref[0] + dx, pref[1] + dy)
            box = lab.get_window_extent(renderer)
            if box.x0 < inside.x0 or box.x1 > inside.x1 or box.y0 < inside.y0 or box.y1 > inside.y1:
                continue
            if any(_overlap(box, b) for b in fixed + placed):
                continue
            placed.append(box)
            if lab.arrow_patch is not None:
                lab.arrow_patch.set_visible(bool(dx or dy))
            break
        else:
            lab.set_visible(False)


def _visible_texts(fig: "Figure", renderer) -> list:
    from matplotlib.text import Text
    ticks: set = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update((id(tick.label1), id(tick.label2)))
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text() and id(t) not in ticks]


def _shrink_height(fig: "Figure", renderer: Any, relayout: Callable[[], None]) -> None:
    """Equal-aspect panels wider than tall leave bands above and below them: take them out."""
    for _ in range(3):
        found: List[Optional[Any]] = [ax.get_tightbbox(renderer) for ax in fig.axes if ax.get_visible()]
        sup = _suptitle(fig)
        if sup is not None and sup.get_text():
            found.append(sup.get_window_extent(renderer))
        boxes = [b for b in found if b is not None]
        if not boxes:
            return
        used = max(b.y1 for b in boxes) - min(b.y0 for b in boxes)
        height = fig.bbox.height
        if used > 0.9 * height:
            return
        fig.set_figheight((used * 1.04 + 0.04 * fig.dpi) / fig.dpi)
        relayout()


def tidy(fig: "Figure", layout: bool = True) -> None:
    """Lay ``fig`` out so that no two texts overlap and every text lies inside it (see the
    module docstring); with ``layout`` False the figure's own layout is kept.
    """
    renderer = _renderer(fig)
    tight = layout and fig.get_layout_engine() is None

    def relayout() -> None:
        if tight:
            import warnings
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "not compatible with tight_layout": it still improves
                fig.tight_layout()
        fig.draw_without_rendering()

    relayout()
    if tight:
        _shrink_height(fig, renderer, relayout)
    for _ in range(4):  # the layout moves the axes, which changes the room of titles and ticks
        before = [t.get_text() for t in _title_texts(fig)]
        _titles(fig, renderer)
        thinned = any([_thin_ticks(ax, renderer) for ax in fig.axes])
        relayout()
        if not thinned and before == [t.get_text() for t in _title_texts(fig)]:
            break
    _place_labels(fig, renderer)


def shorten(text: str, chars: int) -> str:
    """``text`` cut to ``chars`` characters with an ellipsis in the middle (names keep their ends).

    Examples
    --------
    >>> shorten("a_very_long_file_name_of_a_part", 16)
    'a_very_l…_a_part'
    """
    if len(text) <= chars:
        return text
    head = chars // 2
    return text[:head] + "…" + text[len(text) - (chars - 1 - head):]
