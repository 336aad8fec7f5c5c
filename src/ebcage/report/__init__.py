"""Interactive, self-contained HTML reports of a run, a scene and a batch (plotly + jinja2).

One file per report, with every datum and plotly.js inlined: it opens from disk in a browser
with no server and makes no network request, and can be attached to an e-mail.  What the page
shows is computed here, in Python (:mod:`ebcage.report.data`, exact configuration-space slices
in :mod:`ebcage.report.cspace`); the page only draws and links it.

This is a presentation leaf: nothing below imports it, except the lazy convenience methods
``Result.report``, ``Result._repr_html_`` and ``Scene._repr_html_``.

Examples
--------
>>> import os, tempfile
>>> from ebcage import synthesize
>>> from ebcage.library import scenes
>>> res = synthesize(scenes.load("cup"), samples=20_000, seed=1)
>>> with tempfile.TemporaryDirectory() as d:
...     path = run_report(res, os.path.join(d, "cup.html"), slices=8)
...     size = os.path.getsize(path)
>>> 4_000_000 < size < 5_000_000
True
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path
from typing import Any, Callable, Dict, Optional, Sequence, Union

from .._files import check_output_path, write_text_atomic
from ..results import Result
from ..scene import Scene
from .data import provenance, run_data, scene_only_data
from .html import iframe, render_page, write_page

__all__ = ["run_report", "scene_report", "report_file", "run_html", "scene_html", "notebook_html",
           "escape_paths_of"]


def escape_paths_of(result: Result, count: int, time_limit: float = 10.0) -> Dict[int, Any]:
    """Certified escape paths (:func:`ebcage.escape.escape_path`) from the ``count`` best
    non-complete cages, keyed by cage index; cages without a path found are left out.
    """
    from ..escape.search import escape_path
    out: Dict[int, Any] = {}
    for i, c in enumerate(result.cages):
        if len(out) >= count:
            break
        if c.complete:
            continue
        esc = escape_path(result.scene, c.pose, time_limit=time_limit)
        if esc.found:
            out[i] = esc
    return out


def run_html(result: Result, *, slices: int = 72, escape_paths: Union[int, Dict[int, Any]] = 0,
             simulation: Optional[Sequence[Dict[str, Any]]] = None, problems: Sequence[str] = (),
             prov: Optional[Dict[str, Any]] = None, doc: Optional[Dict[str, Any]] = None,
             time_limit: float = 10.0, convergence: Optional[Sequence[Dict[str, Any]]] = None) -> str:
    """The report page of a run, as a string (see :func:`run_report`)."""
    paths = escape_paths if isinstance(escape_paths, dict) else \
        (escape_paths_of(result, escape_paths, time_limit) if escape_paths else {})
    data = run_data(result, slices=slices, doc=doc, prov=prov, problems=problems, escape_paths=paths,
                    simulation=simulation, convergence=convergence)
    return render_page(data)


def run_report(result: Result, path: Union[str, Path], **kwargs: Any) -> Path:
    """Write the interactive report of a run to ``path`` (one self-contained HTML file).

    Parameters
    ----------
    result : Result
    path : path
    **kwargs
        Passed to :func:`run_html`; those below.

    Other Parameters
    ----------------
    slices : int
        Configuration-space slices of the theta slider (72).
    escape_paths : int or dict
        Search certified escape paths from this many best cages (0), or give them
        (cage index -> path or :class:`~ebcage.escape.EscapePath`).
    simulation : list of dict, optional
        Rows of ``ebcage simulate`` (retention curves).
    problems : sequence of str
        Warnings to show at the top.
    convergence : list of dict, optional
        For a run without a history: rows of reruns at fewer samples
        (:func:`ebcage.report.convergence.convergence_rows`) for the bound-vs-samples figure.

    Returns
    -------
    Path
    """
    check_output_path(path, "report", suffixes=(".html", ".htm"))  # before the page is computed
    write_text_atomic(path, run_html(result, **kwargs))
    return Path(path)


def scene_html(scene: Scene, slices: int = 72) -> str:
    """The page of a scene: the gripper and part, and its configuration-space slices."""
    return render_page(scene_only_data(scene, slices))


def scene_report(scene: Scene, path: Union[str, Path], slices: int = 72) -> Path:
    """Write the page of a scene (see :func:`scene_html`)."""
    return write_page(scene_only_data(scene, slices), path)


def notebook_html(obj: Union[Result, Scene], slices: int = 36) -> str:
    """``_repr_html_`` of a result or a scene: its page in an isolated iframe."""
    page = scene_html(obj, slices) if isinstance(obj, Scene) else run_html(obj, slices=slices)
    return iframe(page, height=560 if isinstance(obj, Scene) else 1500)


def report_file(result_path: Union[str, Path], out: Union[str, Path], *, scene: Union[None, str, Path] = None,
                rerun: bool = True, escape_paths: int = 0, simulation: Union[None, str, Path] = None,
                slices: int = 72, command: Optional[Sequence[str]] = None, threads: int = 0,
                time_limit: float = 10.0, convergence: int = 0,
                progress: Optional[Callable[[int, int, Dict[str, Any]], None]] = None) -> Path:
    """The report of a result file (what ``ebcage report`` does).

    Problems that still allow a report (another version, a rerun that disagrees) are shown
    at the top of the page; the others raise a one-line :class:`~ebcage.errors.EbcageError`.
    With ``convergence`` K > 0, a result without a history is rerun at K smaller sample
    counts (same seed and options) for the bound-vs-samples figure; ``progress(done, total,
    row)`` follows those reruns.
    """
    from .reading import RUN_KEYS, file_hash, options_of, read_result, read_simulation
    rows = None
    if simulation is not None:  # checked before the rerun, which may take as long as the run
        rows = read_simulation(simulation)
    back = read_result(result_path, scene=scene, rerun=rerun, threads=threads)
    inputs = dict(back.inputs)
    if simulation is not None:
        inputs[f"simulation file {Path(simulation).name} sha256"] = file_hash(Path(simulation))
    doc = back.doc
    recorded: Dict[str, Any] = doc["provenance"] if isinstance(doc.get("provenance"), dict) else {}
    run = dict(recorded, ebcage=doc.get("ebcage"))
    if back.rerun:
        run["rerun"] = back.rerun
    if "date" not in run:
        mtime = Path(result_path).stat().st_mtime
        run["date"] = _dt.datetime.fromtimestamp(mtime, _dt.timezone.utc).strftime(
            "%Y-%m-%d %H:%M:%S UTC (file modified)")
    prov = provenance(command, inputs, run)
    reruns = None
    if convergence and not doc.get("history"):
        if any(doc.get(k) is None for k in RUN_KEYS) or any("direction" in c for c in doc["cages"]):
            back.problems.append("no bound-vs-samples reruns: the file lacks the run's options or is a push sweep")
        else:
            from .convergence import convergence_rows
            reruns = convergence_rows(doc, back.result.scene, options_of(doc, threads), convergence, progress)
    page = run_html(back.result, slices=slices, escape_paths=escape_paths, simulation=rows,
                    problems=back.problems, prov=prov, doc=doc, time_limit=time_limit, convergence=reruns)
    write_text_atomic(out, page)
    return Path(out)

