"""What the layout tests measure: the bounding box of every text a figure draws (matplotlib's
renderer, get_window_extent after a draw), the pairs that overlap and the texts that leave the
figure."""

from typing import List, Tuple

import matplotlib.text


def drawn_texts(fig) -> List[Tuple[str, object]]:
    """(text, window extent) of every non-empty Text the figure draws (tick labels included,
    ticks outside the view left out because they are not drawn)."""
    seen = []
    original = matplotlib.text.Text.draw

    def record(self, renderer):
        original(self, renderer)
        if self.get_visible() and self.get_text().strip():
            seen.append((self.get_text(), self.get_window_extent(renderer)))

    matplotlib.text.Text.draw = record
    try:
        fig.canvas.draw()
    finally:
        matplotlib.text.Text.draw = original
    return seen


def overlaps(fig, pad: float = 0.0) -> List[str]:
    """Descriptions of the text pairs whose boxes overlap and of the texts outside the figure."""
    texts = drawn_texts(fig)
    W, H = fig.bbox.width, fig.bbox.height
    out = []
    for i, (a, ba) in enumerate(texts):
        if ba.x0 < -0.5 or ba.y0 < -0.5 or ba.x1 > W + 0.5 or ba.y1 > H + 0.5:
            out.append(f"{a!r} leaves the figure: {ba.bounds} in {W:.0f} x {H:.0f}")
        for b, bb in texts[i + 1:]:
            if ba.x0 < bb.x1 - pad and bb.x0 < ba.x1 - pad and ba.y0 < bb.y1 - pad and bb.y0 < ba.y1 - pad:
                out.append(f"{a!r} overlaps {b!r}")
    return out
