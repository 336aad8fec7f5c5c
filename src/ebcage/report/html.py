"""The report as one self-contained HTML file: a jinja2 template, the data as JSON and plotly.js
inlined, so that the file opens from disk with no server and makes no network request.

Examples
--------
>>> page = render_page({"kind": "scene", "title": "t <1>", "scene": {}, "problems": []})
>>> page.startswith("<!DOCTYPE html>"), "t &lt;1&gt;" in page, "<script src" in page
(True, True, False)
"""

from __future__ import annotations

import base64
import gzip
import html as _html
import json
import math
import re
from functools import lru_cache
from pathlib import Path
from typing import Any, Dict, Union

from .._checks import need_extra
from .._files import write_text_atomic
from ..errors import MissingExtra

__all__ = ["render_page", "write_page", "read_data", "iframe", "MissingExtra"]

_TEMPLATES = Path(__file__).with_name("templates")


@lru_cache(maxsize=1)
def _environment():
    jinja2 = need_extra("jinja2", "report", "the report")
    return jinja2.Environment(loader=jinja2.FileSystemLoader(str(_TEMPLATES)), autoescape=True,
                              undefined=jinja2.StrictUndefined, keep_trailing_newline=True)


@lru_cache(maxsize=1)
def plotly_js() -> str:
    """plotly.js, minified, as shipped by the plotly package (inlined into every page)."""
    return need_extra("plotly.offline", "report", "the report", package="plotly").get_plotlyjs()


def _finite(obj: Any) -> Any:
    """JSON has no inf/nan: turn them into None."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


#: Above this many bytes of JSON the page carries its data gzipped (base64), inflated in the browser.
COMPRESS_ABOVE = 120_000


#: Characters that could change the HTML parser's state inside a ``<script>`` (``</script>``,
#: ``<!--``, ``<script``) or end a JavaScript string (U+2028/2029), as JSON escapes.
_SCRIPT_SAFE = str.maketrans({"<": "\\u003c", ">": "\\u003e", "&": "\\u0026", "\u2028": "\\u2028",
                              "\u2029": "\\u2029"})


def data_json(data: Dict[str, Any]) -> str:
    r"""The page's data as compact JSON that is safe inside a ``<script>`` element: every ``<``,
    ``>``, ``&``, U+2028 and U+2029 is a ``\uXXXX`` escape, so no text from a result or a table
    can close the element or open a comment in it.

    Examples
    --------
    >>> data_json({"name": "<!--</script>"})
    '{"name":"\\u003c!--\\u003c/script\\u003e"}'
    """
    text = json.dumps(_finite(data), separators=(",", ":"), allow_nan=False, default=_default)
    return text.translate(_SCRIPT_SAFE)


def data_element(data: Dict[str, Any], compress_above: int = COMPRESS_ABOVE) -> str:
    """The ``<script>`` element holding the data: JSON, or gzip + base64 when larger than
    ``compress_above`` bytes (the slices of curved parts compress about tenfold).
    """
    text = data_json(data)
    if len(text) <= compress_above:
        return f'<script type="application/json" id="ebcage-data">{text}</script>'
    packed = base64.b64encode(gzip.compress(text.encode("utf-8"), 9, mtime=0)).decode("ascii")
    return f'<script type="application/gzip+base64" id="ebcage-data">{packed}</script>'


def read_data(page: str) -> Dict[str, Any]:
    """The data of a rendered page (either encoding), e.g. for tests and tools.

    Examples
    --------
    >>> read_data(render_page({"kind": "scene", "title": "t", "n": 1}))["n"]
    1
    """
    m = re.search(r'<script type="([^"]+)" id="ebcage-data">(.*?)</script>', page, re.S)
    if m is None:
        raise ValueError("not an ebcage report page")
    body = m.group(2)
    if m.group(1) != "application/json":
        body = gzip.decompress(base64.b64decode(body)).decode("utf-8")
    return json.loads(body.replace("<\\!--", "<!--"))  # (pages of 0.x wrote an invalid escape)


def _default(obj: Any) -> Any:
    import numpy as np
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def render_page(data: Dict[str, Any]) -> str:
    """The HTML page of a report's data (``kind`` "run", "scene" or "batch")."""
    from markupsafe import Markup
    env = _environment()
    kind = data.get("kind", "run")
    scripts = ["common.js", "batch.js" if kind == "batch" else "report.js"]
    app = "\n".join((_TEMPLATES / s).read_text(encoding="utf-8") for s in scripts)
    sub = data.get("subtitle") or _subtitle(data)
    return env.get_template("report.html.j2").render(
        kind=kind, title=data.get("title", "ebcage report"), subtitle=sub, version=data.get("version", ""),
        css=Markup((_TEMPLATES / "report.css").read_text(encoding="utf-8")),
        plotly_js=Markup(plotly_js()), data_element=Markup(data_element(data)), app_js=Markup(app))


def _subtitle(data: Dict[str, Any]) -> str:
    if data.get("kind") != "run":
        return ""
    cages, prm = data.get("cages", []), data.get("parameters", {})
    best = cages[0] if cages else None
    if best is None:
        b = "no cage found"
    elif best["complete"]:
        b = "best: a complete cage"
    else:
        b = f"best certified energy {best['energy']:.6g}"
    pot = data.get("scene", {}).get("potential", {}).get("kind", "?")
    return f"{len(cages)} cage(s); {b}; potential {pot}; {prm.get('samples', '?')} samples, seed {prm.get('seed', '?')}"


def write_page(data: Dict[str, Any], path: Union[str, Path]) -> Path:
    """Render ``data`` and write the page to ``path`` atomically; returns the path."""
    write_text_atomic(path, render_page(data))
    return Path(path)


def iframe(page: str, height: int = 900) -> str:
    """A page wrapped for Jupyter's ``_repr_html_``: an isolated ``<iframe srcdoc=...>``, so the
    inlined plotly.js and the page's script run in their own document.
    """
    return (f'<iframe srcdoc="{_html.escape(page, quote=True)}" style="width:100%;height:{height}px;border:0" '
            'sandbox="allow-scripts allow-downloads"></iframe>')
