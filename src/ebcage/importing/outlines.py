"""Outlines from 2-D files: DXF (ezdxf), SVG (svgelements), WKT and GeoJSON (shapely).

Closed curves become rings; rings nested inside others become holes (even-odd nesting), so a
washer drawn as two circles is a disc with a hole.  Curves are flattened to polylines whose
distance to the true curve is at most ``tolerance`` (metres, default 1e-4: 0.1 mm), which is
recorded in the scene's ``source``; a flattened curve is then moved by the tolerance into the
part's outside (a curved shell shrinks, a curved hole grows), so the imported polygon lies
inside the drawn one and every bound stays sound for the real part.

- DXF: closed LWPOLYLINE and POLYLINE (bulges included), closed SPLINE, CIRCLE and ELLIPSE in
  model space, optionally of one ``layer``.  ``units`` defaults to the drawing's ``$INSUNITS``
  (mm, cm, m, in) and else to metres.  LINE/ARC chains are not joined: export closed polylines.
- SVG: closed paths, rects, circles, ellipses and polygons, with the viewBox and the physical
  ``width``/``height`` applied (a user unit with no physical size is a CSS px, 1/96 in); the
  y axis is flipped so the drawing appears upright.  ``scale`` multiplies the result.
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
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from .. import library
from ..errors import EbcageError, GeometryError, SceneError
from ..geometry import area_centroid_with_holes, area_with_holes
from ._options import UNITS, Options, resolve_path
from ._types import PlanarGripper, PlanarPart, Shape, shapes_from_rings, shapes_from_shapely

__all__ = ["read_outline", "part_from_outline", "gripper_from_outline", "DEFAULT_TOLERANCE"]

#: curve flattening tolerance in metres
DEFAULT_TOLERANCE = 1e-4
_INSUNITS = {1: "in", 4: "mm", 5: "cm", 6: "m"}


def _need(module: str, extra: str) -> Any:
    try:
        return __import__(module)
    except ImportError:
        raise EbcageError(f"reading this file needs {module}: pip install ebcage[{extra}]") from None


def _dxf_rings(path: Path, layer: Optional[str], tol_file: float, what: str
               ) -> Tuple[List[np.ndarray], List[bool], Optional[str]]:
    ezdxf = _need("ezdxf", "cad")
    from ezdxf import path as dxfpath
    try:
        doc = ezdxf.readfile(str(path))
    except (OSError, ezdxf.DXFError) as err:
        raise SceneError(f"{what}: cannot read DXF {path.name!r}: "
                         f"{str(err).splitlines()[0] if str(err) else err}") from None
    except Exception as err:  # a corrupt file can fail anywhere in the parser
        raise SceneError(f"{what}: cannot read DXF {path.name!r}: {type(err).__name__}") from None
    insunits = _INSUNITS.get(int(doc.header.get("$INSUNITS", 0) or 0))
    rings, curved, opened, skipped = [], [], 0, 0
    for e in doc.modelspace():
        kind = e.dxftype()
        if layer is not None and e.dxf.get("layer", "0") != layer:
            continue
        if kind not in ("LWPOLYLINE", "POLYLINE", "SPLINE", "CIRCLE", "ELLIPSE"):
            skipped += kind in ("LINE", "ARC")
            continue
        try:
            p = dxfpath.make_path(e)
        except Exception:
            continue
        pts = np.array([(v.x, v.y) for v in p.flattening(distance=tol_file)], float)
        closed = {"LWPOLYLINE": lambda: e.closed, "POLYLINE": lambda: e.is_closed,
                  "SPLINE": lambda: e.closed}.get(kind, lambda: True)()
        if len(pts) >= 2 and np.allclose(pts[0], pts[-1], rtol=0, atol=1e-12 * max(1.0, float(np.abs(pts).max()))):
            closed, pts = True, pts[:-1]
        if kind == "ELLIPSE" and abs((e.dxf.end_param - e.dxf.start_param) % (2 * math.pi)) > 1e-9:
            closed = False
        if not closed:
            opened += 1
            continue
        rings.append(pts)
        curved.append(kind in ("SPLINE", "CIRCLE", "ELLIPSE") or p.has_curves)
    if opened and not rings:
        raise GeometryError(f"{what}: {path.name!r} has {opened} open outline(s) and no closed one; close them")
    if opened:
        raise GeometryError(f"{what}: {path.name!r} has {opened} open outline(s); close them or put them on "
                            "another layer (option layer=NAME)")
    if not rings:
        hint = " (LINE/ARC chains are not joined: export closed polylines)" if skipped else ""
        where = "" if layer is None else f" on layer {layer!r}"
        raise GeometryError(f"{what}: {path.name!r} has no closed outline{where}{hint}")
    return rings, curved, insunits


def _svg_rings(path: Path, tol_px: float, what: str) -> Tuple[List[np.ndarray], List[bool]]:
    svgelements = _need("svgelements", "cad")
    try:
        svg = svgelements.SVG.parse(str(path), ppi=96.0)
    except Exception as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise SceneError(f"{what}: cannot read SVG {path.name!r}: {msg}") from None
    if not isinstance(svg, svgelements.SVG):  # the root element is not <svg>
        raise SceneError(f"{what}: {path.name!r} is not an SVG drawing (no <svg> root element)")
    rings, curved, opened = [], [], 0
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
            if not segs:
                continue
            closed = isinstance(segs[-1], svgelements.Close)
            pts: List[complex] = []
            bent = False
            for seg in segs:
                if isinstance(seg, (svgelements.Line, svgelements.Close)):
                    if seg.start is not None:
                        pts.append(complex(seg.start.x, seg.start.y))
                else:
                    bent = True
                    pts += [complex(q.x, q.y) for q in
                            (seg.point(t) for t in _flatten_params(seg, tol_px))]
            end = segs[-1].end
            if end is not None and pts and abs(complex(end.x, end.y) - pts[0]) <= 1e-9 * max(1.0, abs(pts[0])):
                closed = True
            if not closed:
                opened += 1
                continue
            ring = np.array([(z.real, -z.imag) for z in pts], float)  # y up
            rings.append(ring)
            curved.append(bent)
    if opened:
        raise GeometryError(f"{what}: {path.name!r} has {opened} open path(s); close them (z) to make outlines")
    if not rings:
        raise GeometryError(f"{what}: {path.name!r} has no closed shape")
    return rings, curved


def _flatten_params(seg: Any, tol: float, depth: int = 0, t0: float = 0.0, t1: float = 1.0) -> List[float]:
    """Parameters in [t0, t1) of a curve segment whose chords stay within ``tol`` of it
    (checked at the quarter points of each chord; at most 2^14 pieces).
    """
    a, b = seg.point(t0), seg.point(t1)
    worst = 0.0
    for f in (0.25, 0.5, 0.75):
        m = seg.point(t0 + f * (t1 - t0))
        worst = max(worst, math.hypot(m.x - (a.x + f * (b.x - a.x)), m.y - (a.y + f * (b.y - a.y))))
    if worst <= tol or depth >= 14:
        return [t0]
    tm = 0.5 * (t0 + t1)
    return _flatten_params(seg, tol, depth + 1, t0, tm) + _flatten_params(seg, tol, depth + 1, tm, t1)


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
        layer = opts.text("layer")
        unit_name = opts.choice("units", UNITS, "") or None
        # flatten in file units: a first pass in the given units, or metres if unknown
        scale = UNITS[unit_name] if unit_name else None
        rings, curved, ins = _dxf_rings(p, layer, tol / (scale or 1.0), label)
        if scale is None:
            unit_name = ins or "m"
            scale = UNITS[unit_name]
            if ins and ins != "m":  # re-flatten with the tolerance in the drawing's units
                rings, curved, _ = _dxf_rings(p, layer, tol / scale, label)
        record.update(units=unit_name, **({"layer": layer} if layer else {}))
        shapes = shapes_from_rings([r * scale for r in rings], label, [tol if c else 0.0 for c in curved])
    elif suffix == ".svg":
        extra = opts.number("scale", 1.0, positive=True)
        px = 0.0254 / 96.0
        rings, curved = _svg_rings(p, tol / (px * extra), label)
        record.update(units="svg physical units (px = 1/96 in)", scale=extra)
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
