"""Outlines from 2-D files: DXF (ezdxf), SVG (svgelements), WKT and GeoJSON (shapely).

Closed curves become rings; rings nested inside others become holes (even-odd nesting), so a
washer drawn as two circles is a disc with a hole.  Curves are flattened to polylines whose
distance to the true curve is at most ``tolerance`` (metres, default 1e-4: 0.1 mm; a bound
that holds by construction, and the number of chords is counted from the tolerance and each
curve's size before any is drawn), which is recorded in the scene's ``source``; a flattened
curve is then moved by the tolerance into the part's outside (a curved shell shrinks, a
curved hole grows), so the imported polygon lies inside the drawn one and every bound stays sound for the real part.

- DXF (:mod:`.dxf`): closed entities (LWPOLYLINE and POLYLINE with bulges, SPLINE, CIRCLE,
  ELLIPSE) and chains of open ones (LINE, ARC, elliptic arcs, open splines and polylines)
  joined by ``ezdxf.edgeminer`` where their ends lie within ``gap`` (metres, default
  :data:`DEFAULT_GAP`), in model space with ``INSERT`` blocks expanded, optionally of one
  ``layer``.  ``units`` defaults to the drawing's ``$INSUNITS`` (mm, cm, m, in) and else to
  metres.  Edges that close no loop are an error that says how many open chains there are.
- SVG: closed paths, rects, circles, ellipses and polygons, with the viewBox and the physical
  ``width``/``height`` applied; ``units`` is the length of a user unit where the file gives no
  physical size (``px``, 1/96 in, by default; or mm, cm, m, in); the y axis is flipped so the
  drawing appears upright.  ``scale`` multiplies the result.
- WKT (``.wkt``) and GeoJSON (``.geojson``: a geometry, Feature or FeatureCollection) in
  ``units`` (default m).

Part options: ``index`` (which polygon, when the file has several), ``mass`` (kg) or
``density`` (kg/m^2, default :data:`ebcage.library.AREAL_DENSITY`), ``max_vertices``; the part
is centred at its area centroid.  Gripper: every polygon of the file, in its own frame.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Dict, List, Tuple

import numpy as np

from .. import library
from .._checks import need_extra
from ..errors import GeometryError, SceneError
from ..geometry import area_centroid_with_holes, area_with_holes
from ..tolerances import CURVE_FLATNESS, ENDPOINT_GAP, OUTLINE_CLOSE_RTOL
from ._options import UNITS, Options, resolve_path
from ._types import PlanarGripper, PlanarPart, Shape, shapes_from_rings, shapes_from_shapely

__all__ = ["read_outline", "part_from_outline", "gripper_from_outline", "DEFAULT_TOLERANCE", "DEFAULT_GAP"]

#: curve flattening tolerance in metres
DEFAULT_TOLERANCE = CURVE_FLATNESS
#: largest distance (metres) between DXF end points joined into one outline
DEFAULT_GAP = ENDPOINT_GAP
#: metres per SVG user unit where the file gives no physical size (CSS px by default)
SVG_UNITS = {"px": 0.0254 / 96.0, **UNITS}


def _svg_segment_plan(seg: Any, svgelements: Any, tol: float) -> Tuple[int, bool]:
    """(pieces, curved) of one path segment at tolerance ``tol`` (a guaranteed chord bound)."""
    from .dxf import arc_steps, wang_steps
    if isinstance(seg, svgelements.Arc):
        return arc_steps(max(float(seg.rx), float(seg.ry)), float(seg.sweep), tol), True
    if isinstance(seg, (svgelements.CubicBezier, svgelements.QuadraticBezier)):
        ctrl = [seg.start] + ([seg.control1, seg.control2] if isinstance(seg, svgelements.CubicBezier)
                              else [seg.control]) + [seg.end]
        return wang_steps(np.array([(q.x, q.y) for q in ctrl], float), tol), True
    return 1, False


def _svg_rings(path: Path, tol_px: float, ppi: float, what: str) -> Tuple[List[np.ndarray], List[bool]]:
    svgelements = need_extra("svgelements", "cad", "reading SVG files")
    from .dxf import MAX_SEGMENTS
    try:
        svg = svgelements.SVG.parse(str(path), ppi=ppi)
    except Exception as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise SceneError(f"{what}: cannot read SVG {path.name!r}: {msg}") from None
    if not isinstance(svg, svgelements.SVG):  # the root element is not <svg>
        raise SceneError(f"{what}: {path.name!r} is not an SVG drawing (no <svg> root element)")
    subpaths, opened = [], 0
    for el in svg.elements():
        if not isinstance(el, svgelements.Shape) or isinstance(el, svgelements.Group):
            continue
        if isinstance(el, svgelements.Polyline) and not isinstance(el, svgelements.Polygon):
            opened += 1
            continue
        if isinstance(el, svgelements.Line):
            continue
        shape = svgelements.Path(el) if not isinstance(el, svgelements.Path) else el  # reified on parsing
        for sub in shape.as_subpaths():
            segs = [s for s in sub if not isinstance(s, svgelements.Move)]
            if segs:
                subpaths.append((segs, [_svg_segment_plan(s, svgelements, tol_px) for s in segs]))
    # every curve's pieces counted before any is flattened
    total = sum(n for _, plan in subpaths for n, _ in plan)
    if total > MAX_SEGMENTS:
        raise GeometryError(f"{what}: flattening the curves at this tolerance takes {total} segments, over the "
                            f"limit of {MAX_SEGMENTS}; give a larger tolerance=")
    rings, curved = [], []
    for segs, plan in subpaths:
        closed = isinstance(segs[-1], svgelements.Close)
        pieces: List[np.ndarray] = []
        for seg, (n, bent) in zip(segs, plan):
            if seg.start is None:
                continue
            if bent:
                pieces.append(np.asarray(seg.npoint(np.linspace(0.0, 1.0, n + 1)[:-1]), float).reshape(-1, 2))
            else:
                pieces.append(np.array([[seg.start.x, seg.start.y]], float))
        if not pieces:
            continue
        pts = np.concatenate(pieces)
        end = segs[-1].end
        near = OUTLINE_CLOSE_RTOL * max(1.0, abs(pts[0]).max())
        if end is not None and math.hypot(end.x - pts[0, 0], end.y - pts[0, 1]) <= near:
            closed = True
        if not closed:
            opened += 1
            continue
        rings.append(pts * np.array([1.0, -1.0]))  # y up
        curved.append(any(bent for _, bent in plan))
    if opened:
        raise GeometryError(f"{what}: {path.name!r} has {opened} open path(s); close them (z) to make outlines")
    if not rings:
        raise GeometryError(f"{what}: {path.name!r} has no closed shape")
    return rings, curved


def read_outline(path: Any, base_dir: Any = None, what: str = "outline", **options: Any
                 ) -> Tuple[List[Shape], Dict[str, Any], Options]:
    """The polygons (with holes, in metres) of a DXF, SVG, WKT or GeoJSON file, a record of how
    they were read, and the options not yet consumed.
    """
    import shapely
    p = resolve_path(path, base_dir, what)
    label = f"{what} {p.name}"
    opts = Options(options, label)
    suffix = p.suffix.lower()
    tol = opts.number("tolerance", DEFAULT_TOLERANCE, positive=True)
    record: Dict[str, Any] = {"file": str(path), "kind": suffix[1:], "tolerance": tol}
    if suffix == ".dxf":
        from .dxf import dxf_rings
        layer = opts.text("layer")
        gap = opts.number("gap", DEFAULT_GAP, positive=True)
        rings, curved, unit_name = dxf_rings(p, layer, tol, gap, opts.choice("units", UNITS, "") or None, label)
        record.update(units=unit_name, gap=gap, **({"layer": layer} if layer else {}))
        shapes = shapes_from_rings(rings, label, [tol if c else 0.0 for c in curved])
    elif suffix == ".svg":
        extra = opts.number("scale", 1.0, positive=True)
        user_unit = opts.choice("units", list(SVG_UNITS), "px")
        px = SVG_UNITS[user_unit]  # metres per px: the unit of numbers with no physical size
        rings, curved = _svg_rings(p, tol / (px * extra), 0.0254 / px, label)
        record.update(units=user_unit, scale=extra)
        shapes = shapes_from_rings([r * px * extra for r in rings], label, [tol if c else 0.0 for c in curved])
    else:
        unit_name = opts.choice("units", UNITS, "m")
        record["units"] = unit_name
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise SceneError(f"{label}: cannot read {p.name!r}: {e}") from None
        try:
            if suffix == ".wkt":
                geom = shapely.from_wkt(text.strip())
            else:
                data = json.loads(text)
                feats = data.get("features") if isinstance(data, dict) else None
                if isinstance(data, dict) and data.get("type") == "Feature":
                    feats = [data]
                if feats is not None and not isinstance(feats, list):
                    raise ValueError("'features' must be a list")
                geoms = [shapely.geometry.shape(f["geometry"]) for f in feats] if feats is not None \
                    else [shapely.geometry.shape(data)]
                if not geoms:
                    raise GeometryError(f"{label}: the collection holds no geometry")
                geom = shapely.union_all(geoms) if len(geoms) > 1 else geoms[0]
        except RecursionError:
            raise SceneError(f"{label}: not valid {suffix[1:].upper()}: nested too deeply") from None
        except (ValueError, KeyError, TypeError, AttributeError, IndexError, shapely.errors.ShapelyError) as e:
            if isinstance(e, GeometryError):
                raise
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise SceneError(f"{label}: not valid {suffix[1:].upper()}: {msg}") from None
        if not geom.is_valid:
            raise GeometryError(f"{label}: invalid geometry ({shapely.is_valid_reason(geom)})")
        shapes = shapes_from_shapely(shapely.affinity.scale(geom, UNITS[unit_name], UNITS[unit_name],
                                                            origin=(0, 0)), label)
    return shapes, record, opts


def part_from_outline(path: Any, base_dir: Any = None, **options: Any) -> PlanarPart:
    """A part from a 2-D file (see the module docstring)."""
    shapes, record, opts = read_outline(path, base_dir, "object", **options)
    index = opts.integer("index")
    mass = opts.number("mass", positive=True)
    density = opts.number("density", positive=True)
    budget = opts.integer("max_vertices")
    opts.finish()
    if mass is not None and density is not None:
        raise SceneError(f"{opts.label}: give density or mass, not both")
    if index is None:
        if len(shapes) > 1:
            raise GeometryError(f"{opts.label}: the file has {len(shapes)} separate outlines; choose one "
                                f"with index=0..{len(shapes) - 1} (largest first)")
        index = 0
    if index >= len(shapes):
        raise SceneError(f"{opts.label}: index {index} out of range (the file has {len(shapes)} outline(s))")
    shapes = sorted(shapes, key=lambda s: -area_with_holes(*s))
    shell, holes = shapes[index]
    c = area_centroid_with_holes(shell, holes)
    shell, holes = shell - c, tuple(h - c for h in holes)
    area = area_with_holes(shell, holes)
    if mass is None:
        mass = area * (library.AREAL_DENSITY if density is None else density)
    record.update(area=area, **({"index": index} if len(shapes) > 1 else {}))
    if budget is not None:
        record["max_vertices"] = budget
    return PlanarPart(shell, holes, mass=mass, source=record)


def gripper_from_outline(path: Any, base_dir: Any = None, **options: Any) -> PlanarGripper:
    """Gripper polygons from a 2-D file, in the file's frame."""
    shapes, record, opts = read_outline(path, base_dir, "gripper", **options)
    budget = opts.integer("max_vertices")
    opts.finish()
    if budget is not None:
        record["max_vertices"] = budget
    return PlanarGripper(shapes, source=record)
