"""DXF drawings as rings: closed entities as they are, open ones joined into closed outlines.

Every entity of the model space is read, with the contents of ``INSERT`` blocks expanded into
model-space coordinates (``ezdxf.disassemble``).  Closed entities (CIRCLE, a full ELLIPSE, a
closed LWPOLYLINE, POLYLINE or SPLINE) are rings.  Open ones (LINE, ARC, an elliptic arc, an
open SPLINE or polyline) are edges that ``ezdxf.edgeminer`` joins into chains wherever their
end points lie within the gap tolerance ``gap``; a chain that closes is a ring, and a chain
that does not is reported (with how many there are), never silently dropped.

Curves are flattened with a guaranteed bound: arcs, circles and ellipses through points on the
true curve at a step whose sagitta is at most the tolerance, splines through their Bezier
pieces with Wang's bound on uniform subdivision.  The number of segments is counted from the
tolerance and each curve's size *before* anything is flattened, and a drawing above
:data:`MAX_SEGMENTS` (or with more than :data:`MAX_ENTITIES` entities, blocks expanded) is
refused with a message naming the tolerance to raise.

Examples
--------
>>> import ezdxf, tempfile, pathlib
>>> doc = ezdxf.new()
>>> msp = doc.modelspace()
>>> for a, b in [((0, 0), (40, 0)), ((40, 0), (40, 20)), ((40, 20), (0, 20)), ((0, 20), (0, 0))]:
...     _ = msp.add_line(a, b)
>>> _ = msp.add_circle((20, 10), 5)
>>> path = pathlib.Path(tempfile.mkdtemp()) / "plate.dxf"
>>> doc.saveas(path)
>>> rings, curved, units = dxf_rings(path, None, 1e-4, 1e-6, "mm", "object plate.dxf")
>>> len(rings), curved, units, rings[1].max(axis=0).round(3).tolist()
(2, [True, False], 'mm', [0.04, 0.02])
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Callable, List, Optional, Tuple

import numpy as np

from .._checks import need_extra
from ..errors import GeometryError, SceneError
from ..tolerances import ELLIPSE_CLOSED_RAD
from ._options import UNITS

__all__ = ["dxf_rings", "MAX_ENTITIES", "MAX_SEGMENTS", "arc_steps", "wang_steps"]

#: Most entities a drawing may hold, block contents included.
MAX_ENTITIES = 200_000
#: Most straight segments the flattened drawing may have (counted before flattening).
MAX_SEGMENTS = 400_000
_INSUNITS = {1: "in", 4: "mm", 5: "cm", 6: "m"}
_KINDS = ("LINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE", "LWPOLYLINE", "POLYLINE")

Plan = Tuple[int, Callable[[], np.ndarray], bool]  # (segments, flatten, curved)


def arc_steps(radius: float, sweep: float, tol: float) -> int:
    """Chords of equal angle whose sagitta ``r (1 - cos(step / 2))`` is at most ``tol``.

    Examples
    --------
    >>> arc_steps(1.0, 2 * math.pi, 1e-3)
    71
    """
    if radius <= tol:
        return max(1, math.ceil(abs(sweep) / math.pi))
    step = 2.0 * math.acos(1.0 - tol / radius)
    return max(1, math.ceil(abs(sweep) / step))


def wang_steps(control: np.ndarray, tol: float) -> int:
    """Uniform pieces of a Bezier curve (control points ``control``, degree ``len - 1``) whose
    chords stay within ``tol`` of it (Wang's bound: n = sqrt(d (d - 1) M / (8 tol)), M the
    largest second difference of the control points).

    Examples
    --------
    >>> wang_steps(np.array([[0, 0], [1, 1], [2, 1], [3, 0]], float), 1e-3)
    28
    """
    d = len(control) - 1
    if d < 2:
        return 1
    second = control[2:] - 2.0 * control[1:-1] + control[:-2]
    m = float(np.hypot(second[:, 0], second[:, 1]).max())
    return max(1, math.ceil(math.sqrt(d * (d - 1) * m / (8.0 * tol))))


def _xy(points: Any) -> np.ndarray:
    return np.array([(p[0], p[1]) for p in points], float).reshape(-1, 2)


def _arc_points(center: Any, radius: float, start: float, sweep: float, tol: float) -> np.ndarray:
    n = arc_steps(radius, sweep, tol)
    t = start + sweep * np.linspace(0.0, 1.0, n + 1)
    return np.column_stack([center[0] + radius * np.cos(t), center[1] + radius * np.sin(t)])


def _ocs(e: Any, pts: np.ndarray, z: float = 0.0) -> np.ndarray:
    """OCS points (an entity with a mirrored extrusion) in world x, y."""
    ocs = e.ocs()
    if not ocs.transform:
        return pts
    return _xy(ocs.points_to_wcs([(x, y, z) for x, y in pts]))


def _plan_arc(e: Any, tol: float, full: bool) -> Plan:
    c, r = e.dxf.center, float(e.dxf.radius)
    if full:
        start, sweep = 0.0, 2 * math.pi
    else:
        start = math.radians(e.dxf.start_angle)
        sweep = (math.radians(e.dxf.end_angle) - start) % (2 * math.pi) or 2 * math.pi
    n = arc_steps(r, sweep, tol)

    def run() -> np.ndarray:
        return _ocs(e, _arc_points(c, r, start, sweep, tol), c[2])
    return n, run, True


def _plan_ellipse(e: Any, tol: float) -> Plan:
    major = math.hypot(e.dxf.major_axis[0], e.dxf.major_axis[1], e.dxf.major_axis[2])
    t0, t1 = float(e.dxf.start_param), float(e.dxf.end_param)
    sweep = (t1 - t0) % (2 * math.pi) or 2 * math.pi
    n = arc_steps(major, sweep, tol)  # an affine image of a circle of radius `major` at most

    def run() -> np.ndarray:
        tool = e.construction_tool()
        return _xy(tool.vertices(t0 + sweep * np.linspace(0.0, 1.0, n + 1)))
    return n, run, True


def _bulge_plan(points: np.ndarray, bulges: np.ndarray, closed: bool, tol: float) -> Tuple[int, Callable]:
    """A polyline with bulges (arcs between vertices)."""
    from ezdxf.math import bulge_to_arc
    k = len(points) if closed else len(points) - 1
    nxt = np.roll(points, -1, axis=0)[:k]
    chord = np.hypot(*(nxt - points[:k]).T)
    b = bulges[:k]
    arc = (b != 0) & (chord > 0)
    sweep = 4.0 * np.arctan(np.abs(b))
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = np.where(arc, chord / (2.0 * np.sin(sweep / 2.0)), 0.0)
        step = np.where(arc & (radius > tol), 2.0 * np.arccos(1.0 - tol / np.maximum(radius, tol)), math.pi)
    pieces = np.where(arc, np.maximum(1, np.ceil(sweep / step)), 1)
    n = int(pieces.sum())

    def run() -> np.ndarray:
        out = []
        for i in range(k):
            p, q = points[i], nxt[i]
            if not arc[i]:
                out.append(p[None])
                continue
            c, a0, a1, r = bulge_to_arc(p, q, float(b[i]))
            sw = (a1 - a0) % (2 * math.pi)
            pts = _arc_points(c, r, a0, sw, tol)
            out.append((pts if b[i] > 0 else pts[::-1])[:-1])
        if not closed:
            out.append(points[-1][None])
        return np.concatenate(out)
    return n, run


def _plan_lwpolyline(e: Any, tol: float) -> Plan:
    xyb = np.array([(x, y, b) for x, y, b in e.get_points("xyb")], float).reshape(-1, 3)
    if len(xyb) < 2:
        return 0, lambda: np.zeros((0, 2)), False
    n, run = _bulge_plan(xyb[:, :2], xyb[:, 2], bool(e.closed), tol)
    elevation = float(e.dxf.get("elevation", 0.0) or 0.0)
    return n, lambda: _ocs(e, run(), elevation), bool(np.any(xyb[:, 2] != 0))


def _plan_polyline(e: Any, tol: float) -> Plan:
    verts = list(e.vertices)
    pts = np.array([(v.dxf.location[0], v.dxf.location[1]) for v in verts], float).reshape(-1, 2)
    bulges = np.array([float(v.dxf.get("bulge", 0.0) or 0.0) for v in verts], float)
    if len(pts) < 2:
        return 0, lambda: np.zeros((0, 2)), False
    if not e.is_2d_polyline:
        bulges[:] = 0.0
    n, run = _bulge_plan(pts, bulges, bool(e.is_closed), tol)
    return n, (lambda: _ocs(e, run())) if e.is_2d_polyline else run, bool(np.any(bulges != 0))


def _plan_spline(e: Any, tol: float) -> Plan:
    from ezdxf import path as dxfpath
    p = dxfpath.make_path(e)
    pieces: List[np.ndarray] = []
    start = p.start
    for cmd in p.commands():
        kind = type(cmd).__name__
        ctrl = [start] + [getattr(cmd, k) for k in ("ctrl", "ctrl1", "ctrl2") if hasattr(cmd, k)] + [cmd.end]
        if "Move" not in kind:
            pieces.append(_xy(ctrl))
        start = cmd.end
    counts = [wang_steps(c, tol) for c in pieces]

    def run() -> np.ndarray:
        out = [pieces[0][:1]] if pieces else []
        for c, k in zip(pieces, counts):
            out.append(_bezier(c, k)[1:])
        return np.concatenate(out) if out else np.zeros((0, 2))
    return sum(counts), run, True


def _bezier(control: np.ndarray, pieces: int) -> np.ndarray:
    """``pieces + 1`` points of a Bezier curve at uniform parameters (de Casteljau)."""
    t = np.linspace(0.0, 1.0, pieces + 1)[:, None]
    pts = np.repeat(control[None], len(t), axis=0)
    for _ in range(len(control) - 1):
        pts = (1 - t[:, :, None]) * pts[:, :-1] + t[:, :, None] * pts[:, 1:]
    return pts[:, 0]


def _is_closed(e: Any, kind: str) -> bool:
    if kind == "CIRCLE":
        return True
    if kind == "ELLIPSE":
        return abs((e.dxf.end_param - e.dxf.start_param) % (2 * math.pi)) < ELLIPSE_CLOSED_RAD
    if kind == "LWPOLYLINE":
        return bool(e.closed)
    if kind == "POLYLINE":
        return bool(e.is_closed)
    if kind == "SPLINE":
        return bool(e.closed)
    return False


def _plan(e: Any, kind: str, tol: float) -> Plan:
    if kind in ("ARC", "CIRCLE"):
        return _plan_arc(e, tol, kind == "CIRCLE")
    if kind == "ELLIPSE":
        return _plan_ellipse(e, tol)
    if kind == "LWPOLYLINE":
        return _plan_lwpolyline(e, tol)
    if kind == "POLYLINE":
        return _plan_polyline(e, tol)
    if kind == "SPLINE":
        return _plan_spline(e, tol)
    pts = _xy([e.dxf.start, e.dxf.end])  # LINE
    return 1, lambda: pts, False


def _insunits(doc: Any, label: str) -> Optional[str]:
    raw = doc.header.get("$INSUNITS", 0)
    try:
        code = int(raw or 0)
    except (TypeError, ValueError):
        raise SceneError(f"{label}: the drawing's $INSUNITS is {raw!r}, not a unit code (4 = mm, 1 = in, 6 = m); "
                         "give units=mm|cm|m|in") from None
    return _INSUNITS.get(code)


_INSUNITS_TEXT = re.compile(rb"\$INSUNITS[ \t]*\r?\n[ \t]*70[ \t]*\r?\n([^\r\n]*)")
_MISSING_SUBCLASS = re.compile(r"missing '(\w+)' subclass in (\w+)\(#(\w+)\)")


def _read(path: Path, label: str) -> Any:
    ezdxf = need_extra("ezdxf", "cad", "reading DXF files")
    with open(path, "rb") as f:  # the header comes first: a malformed unit code is named as such
        m = _INSUNITS_TEXT.search(f.read(1 << 20))
    if m and not m.group(1).strip().lstrip(b"-").isdigit():
        raise SceneError(f"{label}: the drawing's $INSUNITS is {m.group(1).strip().decode('latin-1')!r}, not a "
                         "unit code (4 = mm, 1 = in, 6 = m); re-export the drawing "
                         "with its units set") from None
    try:
        return ezdxf.readfile(str(path))
    except (OSError, ezdxf.DXFError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        sub = _MISSING_SUBCLASS.search(msg)
        if sub:
            msg = (f"its {sub.group(2)} #{sub.group(3)} lacks the {sub.group(1)} subclass marker (group code 100) "
                   "that DXF R2000 and later require; re-export the drawing from a CAD program")
        raise SceneError(f"{label}: cannot read DXF {path.name!r}: {msg}") from None
    except Exception as e:  # a corrupt file can fail anywhere in the parser
        raise SceneError(f"{label}: cannot read DXF {path.name!r}: {type(e).__name__}") from None


def _entities(doc: Any, layer: Optional[str], label: str) -> List[Any]:
    """The model space's drawable entities, blocks expanded, of ``layer`` if given."""
    from ezdxf import disassemble
    out = []
    seen = 0
    try:
        for e in disassemble.recursive_decompose(doc.modelspace()):
            seen += 1
            if seen > MAX_ENTITIES:
                raise SceneError(f"{label}: more than {MAX_ENTITIES} entities (blocks expanded); "
                                 "export only the outline")
            if e.dxftype() not in _KINDS:
                continue
            if layer is not None and e.dxf.get("layer", "0") != layer:
                continue
            out.append(e)
    except SceneError:
        raise
    except Exception as e:  # a malformed entity or block (missing subclass, bad reference)
        raise SceneError(f"{label}: malformed DXF entity after {seen} good ones ({type(e).__name__}); "
                         "re-export the drawing") from None
    return out


def dxf_rings(path: Path, layer: Optional[str], tol: float, gap: float, units: Optional[str], label: str
              ) -> Tuple[List[np.ndarray], List[bool], str]:
    """The closed outlines of a DXF file in metres, whether each has curved pieces, and the
    unit of the file's numbers: ``units`` if given, else the drawing's ``$INSUNITS`` (mm, cm,
    m, in), else metres.

    ``tol`` (the flattening tolerance) and ``gap`` (the largest distance between end points
    joined into a chain) are in metres.

    Raises
    ------
    GeometryError
        No closed outline, open chains beside closed ones (a part would lose a piece), or
        a flattening over :data:`MAX_SEGMENTS` segments.
    SceneError
        An unreadable or malformed file.
    """
    doc = _read(path, label)
    units = units or _insunits(doc, label) or "m"
    scale = UNITS[units]
    tol, gap = tol / scale, gap / scale  # in file units from here on
    entities = _entities(doc, layer, label)
    import ezdxf.edgeminer as em
    import ezdxf.edgesmith as es
    plans: List[Tuple[Any, Plan]] = []
    edges = []
    try:
        for e in entities:
            kind = e.dxftype()
            plan = _plan(e, kind, tol)
            if plan[0] == 0:
                continue
            plans.append((e, plan))
            if not _is_closed(e, kind):
                edge = es.make_edge_2d(e, gap_tol=gap)
                if edge is not None:
                    edges.append(edge._replace(payload=len(plans) - 1))
    except SceneError:
        raise
    except Exception as err:
        raise SceneError(f"{label}: malformed DXF entity ({type(err).__name__}); re-export the drawing") from None
    total = sum(p[0] for _, p in plans)
    if total > MAX_SEGMENTS:
        raise GeometryError(f"{label}: flattening the curves at tolerance {tol * scale:g} m takes {total} "
                            f"segments, over the limit of {MAX_SEGMENTS}; give a larger tolerance=")
    rings: List[np.ndarray] = []
    curved: List[bool] = []
    joined = {edge.payload for edge in edges}
    opened = 0
    for i, (e, (_, run, bent)) in enumerate(plans):
        if i in joined:
            continue
        pts = run()
        ends_meet = len(pts) >= 3 and bool(np.allclose(pts[0], pts[-1], rtol=0, atol=gap))
        if ends_meet:
            pts = pts[:-1]
        elif not _is_closed(e, e.dxftype()):
            opened += 1  # an open entity ezdxf could not make an edge of
            continue
        rings.append(pts)
        curved.append(bent)
    if edges:
        for chain in em.find_all_simple_chains(em.Deposit(edges, gap_tol=gap)):
            if not em.is_loop(chain, gap_tol=gap):
                opened += 1
                continue
            pieces = []
            for edge in chain:
                pts = plans[edge.payload][1][1]()
                pieces.append((pts[::-1] if edge.is_reverse else pts)[:-1])
            rings.append(np.concatenate(pieces))
            curved.append(any(plans[edge.payload][1][2] for edge in chain))
    where = "" if layer is None else f" on layer {layer!r}"
    if opened and not rings:
        raise GeometryError(f"{label}: {path.name!r} has no closed outline{where}: its edges form {opened} open "
                            f"chain(s) (joined within gap={gap * scale:g} m); close them or give a larger gap=")
    if opened:
        raise GeometryError(f"{label}: {path.name!r} has {opened} open chain(s) of edges besides its closed "
                            f"outlines{where}; close them, give a larger gap=, or put them on another layer "
                            "(option layer=NAME)")
    if not rings:
        raise GeometryError(f"{label}: {path.name!r} has no closed outline{where}")
    return [r * scale for r in rings], curved, units
