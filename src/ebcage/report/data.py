"""Everything a run report shows, computed in Python: a plain, JSON-ready dictionary.

The page only draws what is here: the scene and its cages, the provenance of the run, the
density of the H2 persistence diagram with the reported pairs linked to their cages, the exact
configuration-space slices of the theta slider (:mod:`ebcage.report.cspace`), the energy
levels, the stage timings, and, where present, escape paths and simulation rows.

Examples
--------
>>> from ebcage import synthesize
>>> from ebcage.library import scenes
>>> res = synthesize(scenes.load("cup"), samples=20_000, seed=1)
>>> d = run_data(res, slices=8)
>>> len(d["cspace"]["rings"]), d["cages"][0]["rank"], d["diagram"]["pairs"] > 0
(8, 1, True)
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import os
import platform
import sys
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from .._checks import need_extra
from .._version import __version__
from ..persistence import VoidPairs
from ..results import Result
from ..scene import Scene
from ..tolerances import LEVEL_LINE_SLACK
from . import cspace

__all__ = ["run_data", "scene_only_data", "scene_data", "provenance", "sha256_text", "SHOWN_OUTLINES", "NO_HISTORY"]

#: Cages drawn as outlines in the scene and the slices (all cages get a marker).
SHOWN_OUTLINES = 24
_COMPLETE_COLOUR = "rgb(214,39,40)"


def _r(v: Optional[float], digits: int = 6) -> Optional[float]:
    """A finite float rounded to ``digits`` significant digits (None for None/inf/nan)."""
    if v is None:
        return None
    v = float(v)
    if not math.isfinite(v):
        return None
    return float(f"{v:.{digits}g}")


def _rows(a: np.ndarray, digits: int = 6) -> List[List[float]]:
    return [[float(f"{x:.{digits}g}") for x in row] for row in np.asarray(a, float)]


def sha256_text(text: str) -> str:
    """SHA-256 of a text (hex), e.g. of a file's contents or a canonical JSON."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def provenance(command: Optional[Sequence[str]] = None, inputs: Optional[Dict[str, str]] = None,
               run: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    """Where the report came from: this machine, command and date, the input files' hashes,
    and what the run itself recorded (``run``, e.g. a result file's own provenance).
    """
    return {"ebcage": __version__, "command": " ".join(command if command is not None else sys.argv),
            "machine": f"{platform.node() or '?'} ({platform.system()} {platform.machine()}, "
                       f"{os.cpu_count()} cores, Python {platform.python_version()})",
            "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
            "inputs": dict(inputs or {}), "run": dict(run or {})}


def _oriented(ring: np.ndarray, ccw: bool) -> np.ndarray:
    """The ring counter-clockwise (outlines) or clockwise (holes): a non-zero fill leaves holes empty."""
    r = np.asarray(ring, float)
    area = np.sum(r[:, 0] * np.roll(r[:, 1], -1) - np.roll(r[:, 0], -1) * r[:, 1])
    return r if (area > 0) == ccw else r[::-1]


def scene_data(scene: Scene) -> Dict[str, Any]:
    """The scene as the page draws it: gripper polygons, the part about its centroid, the
    potential (its gradient and an arrow), and the window shown.
    """
    a, b = scene.gradient()
    box = cspace.view_box(scene)
    size = max(box[2] - box[0], box[3] - box[1])
    arrow = None
    n = math.hypot(a, b)
    if n > 0:
        # the part is pressed back along -grad P (gravity: down; push: against the push)
        d = (-a / n, -b / n)
        start = (box[2] - 0.08 * size - 0.06 * size * d[0], 0.5 * (box[1] + box[3]) - 0.06 * size * d[1])
        arrow = {"start": [_r(start[0]), _r(start[1])], "end": [_r(start[0] + 0.12 * size * d[0]),
                                                                 _r(start[1] + 0.12 * size * d[1])],
                 "label": "gravity" if scene.potential.kind == "gravity" else "force on part"}
    holes = [_rows(_oriented(h, False)) for h in getattr(scene, "local_holes", ())]
    gholes = [[_rows(_oriented(h, False)) for h in hs] for hs in (getattr(scene, "gripper_holes", None) or
                                                                   [()] * len(scene.gripper))]
    return {"name": scene.name, "mass": scene.mass, "potential": scene.potential.to_dict(),
            "gradient": [a, b], "rho": scene.rho, "box": [_r(v) for v in box],
            "gripper": [_rows(_oriented(g, True)) for g in scene.gripper], "gripper_holes": gholes,
            "part": _rows(_oriented(scene.local_polygon, True)), "part_holes": holes,
            "nominal": [_r(v) for v in scene.centroid] + [0.0],
            "arrow": arrow, "json_sha256": sha256_text(json.dumps(scene.to_dict(), sort_keys=True))}


def _colours(values: Sequence[Optional[float]]) -> List[str]:
    """Viridis colours of finite energies (low dark, high yellow); complete cages red."""
    sample_colorscale = need_extra("plotly.colors", "report", "the report", package="plotly").sample_colorscale
    fin = [v for v in values if v is not None]
    lo, hi = (min(fin), max(fin)) if fin else (0.0, 1.0)
    span = hi - lo if hi > lo else 1.0
    out = []
    for v in values:
        out.append(_COMPLETE_COLOUR if v is None else sample_colorscale("Viridis", [(v - lo) / span])[0])
    return out


def _cage_rows(cages: Sequence[Dict[str, Any]], scene: Scene) -> List[Dict[str, Any]]:
    """One row per cage (JSON form of :class:`~ebcage.results.Cage`), with what the page needs."""
    a, b = scene.gradient()
    grad = math.hypot(a, b)
    colours = _colours([c.get("energy") for c in cages])
    rows = []
    for i, c in enumerate(cages):
        x, y, th = (float(v) for v in c["pose"])
        e = c.get("energy")
        row = {"rank": i + 1, "pose": [_r(x, 8), _r(y, 8), _r(th, 8)], "energy": _r(e, 8),
               "complete": bool(c.get("complete", e is None)), "upper": _r(c.get("upper"), 8),
               "birth": _r(c.get("birth"), 8), "death": _r(c.get("death"), 8),
               "persistence": _r(c.get("persistence"), 8), "p0": _r(a * x + b * y, 8),
               # energy over |grad P|: the distance the centroid must climb (push: normalized_energy)
               "normalized": _r(e / grad, 8) if (e is not None and grad > 0) else None,
               "colour": colours[i], "found_by": c.get("found_by", "complex")}
        for k in ("direction", "angle", "reachable"):
            if k in c:
                row[k] = c[k]
        rows.append(row)
    return rows


def _diagram(pairs: Optional[VoidPairs], cages: List[Dict[str, Any]], bins: int = 64) -> Dict[str, Any]:
    """Density of the H2 diagram (2-D histogram of (death, birth) of the voids, and a strip of
    the deaths of complete voids), plus the reported pairs, numbered by cage rank.
    """
    have = pairs is not None and len(pairs) > 0
    fin_b, fin_d, comp_d = np.zeros(0), np.zeros(0), np.zeros(0)
    if pairs is not None and have:
        keep = pairs.persistence > 0
        fin = keep & ~pairs.complete
        fin_b, fin_d = pairs.birth[fin], pairs.death[fin]
        comp_d = pairs.death[pairs.complete]
    cb = np.array([c["birth"] for c in cages if c["birth"] is not None], float)
    cd = np.array([c["death"] for c in cages if c["death"] is not None], float)
    vals = np.concatenate([fin_b, fin_d, comp_d, cb, cd])
    lo, hi = (float(vals.min()), float(vals.max())) if len(vals) else (0.0, 1.0)
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    span = hi - lo
    edges = np.linspace(lo, hi, bins + 1)
    top = hi + 0.08 * span  # where complete voids (born at +inf) are drawn
    out: Dict[str, Any] = {"source": "pairs" if have else "cages", "range": [_r(lo), _r(hi)], "top": _r(top),
                           "note": None if have else "Only the reported pairs: the result file does not store the "
                           "whole diagram (ebcage report reruns the complex for it unless --no-rerun is given, "
                           "or the run was a push sweep).",
                           "pairs": int(len(fin_b) + len(comp_d)) if have else len(cages),
                           "complete_pairs": int(len(comp_d)), "edges": [_r(v) for v in edges]}
    if have:
        h, _, _ = np.histogram2d(fin_d, fin_b, bins=[edges, edges])
        out["counts"] = h.T.astype(int).tolist()            # rows: birth bins, columns: death bins
        out["complete_counts"] = np.histogram(comp_d, bins=edges)[0].astype(int).tolist()
    out["points"] = [{"rank": c["rank"], "death": c["death"],
                      "birth": c["birth"] if c["birth"] is not None else _r(top), "complete": c["complete"]}
                     for c in cages if c["death"] is not None and c.get("found_by") != "slices"]
    return out


def _levels(scene: Scene, cages: List[Dict[str, Any]], box: Sequence[float]) -> List[Dict[str, Any]]:
    """The escape level P = P(pose) + energy of the shown cages, as segments across the window
    (the potential is linear, so each level set is a straight line).
    """
    a, b = scene.gradient()
    if a == 0 and b == 0:
        return []
    x0, y0, x1, y1 = box
    out = []
    for c in cages[:SHOWN_OUTLINES]:
        if c["energy"] is None:
            continue
        level = c["p0"] + c["energy"]
        pts = []
        if b != 0:
            pts += [(x, (level - a * x) / b) for x in (x0, x1)]
        if a != 0:
            pts += [((level - b * y) / a, y) for y in (y0, y1)]
        slack = LEVEL_LINE_SLACK
        pts = [p for p in pts if x0 - slack <= p[0] <= x1 + slack and y0 - slack <= p[1] <= y1 + slack]
        if len(pts) >= 2:
            pts.sort()
            out.append({"rank": c["rank"], "level": _r(level), "x": [_r(pts[0][0]), _r(pts[-1][0])],
                        "y": [_r(pts[0][1]), _r(pts[-1][1])]})
    return out


def _timings(timings: Dict[str, Any]) -> List[Dict[str, Any]]:
    rows = []
    for k, v in timings.items():
        if isinstance(v, (list, tuple)):  # a push sweep: seconds per direction
            rows.append({"stage": k, "seconds": _r(sum(float(x) for x in v)), "per_item": [_r(x) for x in v]})
        elif isinstance(v, (int, float)):
            rows.append({"stage": k, "seconds": _r(v)})
    return rows


def _escape_paths(paths: Optional[Dict[int, Any]], scene: Scene) -> List[Dict[str, Any]]:
    """Escape paths keyed by cage index: (n, 3) arrays of poses, or objects with ``path``/``upper``."""
    out = []
    for i, p in sorted((paths or {}).items()):
        poses = np.asarray(getattr(p, "path", p), float).reshape(-1, 3)
        if len(poses) == 0:
            continue
        potential = scene.potential_at(poses)
        out.append({"rank": int(i) + 1, "poses": _rows(poses, 6), "peak": int(np.argmax(potential)),
                    "upper": _r(getattr(p, "upper", None)), "rise": _r(float(potential.max() - potential[0]))})
    return out


def _simulation(rows: Optional[Sequence[Dict[str, Any]]]) -> List[Dict[str, Any]]:
    """Simulation rows (``ebcage simulate --out``): the fields the retention figure uses."""
    keep = ("mode", "cage", "ratio", "kinetic", "absolute", "trials", "successes", "rate", "ci_low", "ci_high")
    return [{k: r.get(k) for k in keep} for r in (rows or []) if isinstance(r, dict) and "rate" in r]


#: What the report says in place of the bound-vs-samples figure for a single-pass run.
NO_HISTORY = ("This run had a single pass, so there is no bound-vs-samples history: run 'ebcage synth' with "
              "--target-gap G (anytime) or --refine R, or rerun at fewer samples with "
              "'ebcage report RESULT.json --convergence K --out REPORT.html'.")


def _convergence(doc: Dict[str, Any], reruns: Optional[Sequence[Dict[str, Any]]]) -> Dict[str, Any]:
    """The rows of the bound-vs-samples figure: the run's own history (refinement or anytime
    rounds), else reruns at fewer samples (``reruns``, JSON-form history rows), else a note.
    """
    rows = doc.get("history") if isinstance(doc.get("history"), list) else []
    source = "anytime rounds" if doc.get("anytime") else "refinement rounds"
    if not rows and reruns:
        rows, source = list(reruns), "independent runs at fewer samples (same seed and options)"
    if not rows:
        return {"rows": [], "source": None, "note": NO_HISTORY}
    keep = ("round", "samples", "colliding", "lower", "complete", "upper", "gap", "seconds")
    out = [{k: (_r(r.get(k), 8) if isinstance(r.get(k), float) else r.get(k)) for k in keep}
           for r in rows if isinstance(r, dict)]
    any_ = doc.get("anytime") if isinstance(doc.get("anytime"), dict) else None
    note = None
    if any_:
        gap = any_.get("gap")
        note = (f"stopped by {str(any_.get('stopped_by')).replace('_', ' ')} after {any_.get('rounds')} round(s); "
                f"final gap {'unknown' if gap is None else f'{100 * gap:.3g} %'} "
                f"(target {100 * float(any_.get('target_gap', 0)):.3g} %)")
    return {"rows": out, "source": source, "note": note, "target_gap": any_.get("target_gap") if any_ else None}


def run_data(result: Result, *, slices: int = 72, doc: Optional[Dict[str, Any]] = None,
             prov: Optional[Dict[str, Any]] = None, problems: Sequence[str] = (),
             escape_paths: Optional[Dict[int, Any]] = None,
             simulation: Optional[Sequence[Dict[str, Any]]] = None,
             convergence: Optional[Sequence[Dict[str, Any]]] = None) -> Dict[str, Any]:
    """The data of a run report.

    Parameters
    ----------
    result : Result
        The run; its ``pairs`` give the diagram's density (when empty, as for a result read
        back from a file without a rerun, only the reported pairs are drawn).
    slices : int
        Configuration-space slices for the theta slider, at theta = 2 pi k / slices.
    doc : dict, optional
        The result's JSON form (default ``result.to_dict()``), e.g. as read from a file.
    prov : dict, optional
        Provenance (default :func:`provenance` of this process).
    problems : sequence of str
        Warnings shown at the top of the page (a result of another version, ...).
    escape_paths : dict, optional
        Cage index -> escape path (an (n, 3) array or an object with ``path`` and ``upper``).
    simulation : list of dict, optional
        Rows of ``ebcage simulate``.
    convergence : list of dict, optional
        For a run without a history: history rows of reruns at fewer samples
        (:func:`ebcage.report.convergence.convergence_rows`), drawn as its bound-vs-samples figure.
    """
    scene = result.scene
    doc = result.to_dict() if doc is None else doc
    cages = _cage_rows(doc.get("cages", []), scene)
    sd = scene_data(scene)
    pairs = result.pairs if isinstance(result.pairs, VoidPairs) else None
    parameters = {k: doc.get(k) for k in ("samples", "colliding", "copies", "seed", "rho", "lambda", "eps", "nu",
                                          "filtration", "periodic", "threshold") if k in doc}
    dirs = [c["direction"] for c in cages if "direction" in c]
    # a push sweep run in this process also knows the directions that gave no cage
    dirs += [r.scene.potential.direction for _, r in getattr(result, "sweep", None) or []
             if getattr(r.scene.potential, "kind", None) == "push"]
    sweep = sorted({(round(float(d[0]), 9), round(float(d[1]), 9)) for d in dirs})
    escapes = _escape_paths(escape_paths, scene)
    for e in escapes:  # a path found for the report is an upper bound of its cage
        c = cages[e["rank"] - 1]
        if e["upper"] is not None and (c["upper"] is None or e["upper"] < c["upper"]):
            c["upper"] = e["upper"]
    return {"kind": "run", "title": f"ebcage report: {scene.name}", "version": __version__,
            "provenance": prov if prov is not None else provenance(), "problems": list(problems),
            "parameters": parameters, "stats": doc.get("stats", {}), "scene": sd, "cages": cages,
            "shown_outlines": SHOWN_OUTLINES, "push_directions": [list(d) for d in sweep],
            "diagram": _diagram(pairs, cages), "cspace": cspace.slices(scene, slices),
            "levels": _levels(scene, cages, sd["box"]), "timings": _timings(doc.get("timings", {})),
            "escape": escapes, "simulation": _simulation(simulation), "convergence": _convergence(doc, convergence)}


def scene_only_data(scene: Scene, slices: int = 72) -> Dict[str, Any]:
    """The data of a scene's page: the scene and its configuration-space slices, no cages."""
    sd = scene_data(scene)
    return {"kind": "scene", "title": f"ebcage scene: {scene.name}", "version": __version__,
            "provenance": None, "problems": [], "parameters": {}, "stats": {}, "scene": sd, "cages": [],
            "shown_outlines": SHOWN_OUTLINES, "push_directions": [], "diagram": None,
            "cspace": cspace.slices(scene, slices), "levels": [], "timings": [], "escape": [], "simulation": [],
            "convergence": None}

