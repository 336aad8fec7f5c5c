"""Parts and grippers from triangle meshes (STL, OBJ, PLY, GLB, OFF) with trimesh.

A part rests on the table (the plane z = 0) in one of its *stable poses*
(``trimesh.poses.compute_stable_poses``: the faces of the convex hull the centre of mass
projects into, with the probability of landing on each from a random orientation, quasi-
statically).  Its planar footprint is either the *silhouette* (the union of its faces
projected onto the table: what a gripper sliding on the table sweeps against) or the
*section* at ``section_height`` (fingers meeting the part at that height).  A gripper mesh is
used in its own frame (x, y on the table, z up) and gives one polygon per connected region.

Options (lengths in metres; ``units`` is what the file's numbers are: ``m``, ``mm``, ``cm``,
``in``; a warning flags sizes that look implausible for the units given):

- part: ``stable_pose`` (index, most probable first; default 0), ``section_height``,
  ``units``, ``density`` (kg/m^3, default 1000) or ``mass`` (kg), ``max_vertices``, ``max_faces``;
- gripper: ``plane``, ``cut``, ``offset`` (:mod:`.plane`; ``height``, its older name: a section
  at that height; default: the projection onto xy), ``units``, ``max_vertices``, ``max_faces``.

``max_faces`` (default :data:`DEFAULT_MAX_FACES`; 0: no limit) bounds the work: a mesh with more
faces is refused before it is parsed (see :func:`load_mesh`).

The part is centred at its area centroid (the pose reference point), like the library parts.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from .._checks import need_extra
from .._files import check_input_file, note_input
from ..errors import EbcageError, GeometryError, SceneError
from ..geometry import area_centroid_with_holes, area_with_holes
from ..tolerances import (
    FACE_AREA_FRACTION,
    FLAT_VOLUME_FRACTION,
    PINHOLE_AREA_FRACTION,
    PREVIEW_SIMPLIFY_FRACTION,
    SLIVER_AREA_FRACTION,
)
from ._options import Options, resolve_path
from ._types import PlanarGripper, PlanarPart, Shape, shapes_from_rings, shapes_from_shapely

__all__ = ["load_mesh", "stable_poses", "silhouette", "section", "part_from_mesh", "gripper_from_mesh",
           "DEFAULT_DENSITY"]

#: kg/m^3 when a mesh part gives neither ``density`` nor ``mass`` (water; most plastics are 900-1400)
DEFAULT_DENSITY = 1000.0
#: stable poses kept as alternatives in the scene's source (for the preview)
_ALTERNATIVES = 4


def _trimesh():
    return need_extra("trimesh", "mesh", "reading meshes")


#: Mesh files larger than this are refused before parsing (a 100,000-face binary STL is 5 MB).
MAX_MESH_BYTES = 128 << 20
#: Faces a mesh may have unless the file's ``max_faces`` option allows more (the footprint's
#: union grows with them; 100,000 faces take seconds).
DEFAULT_MAX_FACES = 100_000
#: Coordinates beyond this (metres, after ``units``) are no part or gripper.
MAX_COORDINATE = 1e4


def _stream_count(path: Path, needle: bytes) -> int:
    """Occurrences of ``needle`` in a file, read in chunks (a count, no parse)."""
    n, tail = 0, b""
    with open(path, "rb") as f:
        while True:
            chunk = f.read(1 << 22)
            if not chunk:
                return n
            block = tail + chunk
            n += block.count(needle)
            tail = block[-(len(needle) - 1):] if len(needle) > 1 else b""


def _declared_faces(path: Path) -> Optional[int]:
    """The face count a mesh file declares or holds, read without parsing it (None: unknown)."""
    suffix = path.suffix.lower()
    size = path.stat().st_size
    with open(path, "rb") as f:
        head = f.read(4096)
    if suffix == ".stl":
        if len(head) >= 84:
            n = int.from_bytes(head[80:84], "little")
            if size == 84 + 50 * n:
                return n  # binary
        if not head.lstrip().lower().startswith(b"solid"):
            raise SceneError("a truncated or corrupt binary STL (its size does not match its face count)")
        return _stream_count(path, b"endfacet")
    if suffix == ".ply":
        m = re.search(rb"element\s+face\s+(\d+)", head)
        return int(m.group(1)) if m else None
    if suffix == ".off":
        lines = [ln.strip() for ln in head.splitlines() if ln.strip() and not ln.strip().startswith(b"#")]
        if lines and lines[0].upper().endswith(b"OFF"):
            counts = (lines[0][3:].split() or (lines[1].split() if len(lines) > 1 else []))
            try:
                return int(counts[1])
            except (IndexError, ValueError):
                return None
        return None
    if suffix == ".obj":
        return _stream_count(path, b"\nf ") + _stream_count(path, b"\nf\t")  # (a face on line 1 is not counted)
    return None


def _resolver(path: Path, geometry_only: bool) -> Any:
    """What trimesh may read beside a mesh: for glTF the buffers (regular files of reasonable
    size beside it, recorded as inputs); for the others nothing (materials and textures are not
    geometry).
    """
    from trimesh.resolvers import FilePathResolver

    class Checked(FilePathResolver):
        def get(self, name: str) -> bytes:
            if geometry_only:
                raise FileNotFoundError(name)  # trimesh then goes on without the material
            target = self.absolute(name.strip())
            check_input_file(target, f"file referenced by {path.name!r}:")
            if target.stat().st_size > MAX_MESH_BYTES:
                raise SceneError(f"file {name!r} referenced by {path.name!r} is too large")
            note_input(target)
            return target.read_bytes()

        def namespaced(self, namespace: str) -> "Checked":
            return Checked(os.path.join(self.parent, namespace))
    return Checked(str(path))


def load_mesh(path: Path, scale: float = 1.0, what: str = "mesh", max_faces: Optional[int] = None) -> Any:
    """A trimesh.Trimesh from a file (scenes are concatenated), scaled to metres.

    The budgets are checked before the file is parsed: a regular file (never a FIFO or device) of
    at most :data:`MAX_MESH_BYTES`, with at most ``max_faces`` faces (default
    :data:`DEFAULT_MAX_FACES`; the count the file declares, then the one read); an OBJ's
    materials and textures are not opened, a glTF's buffers only if they are regular files.
    Coordinates beyond :data:`MAX_COORDINATE` metres are refused.
    """
    trimesh = _trimesh()
    check_input_file(path, f"{what} file")
    note_input(path)
    budget = DEFAULT_MAX_FACES if max_faces is None else max_faces
    size = path.stat().st_size
    if size > MAX_MESH_BYTES:
        raise SceneError(f"{what}: {path.name!r} is {size / 1e6:.0f} MB, above the {MAX_MESH_BYTES >> 20} MB "
                         "a mesh may have; simplify it")
    try:
        declared = _declared_faces(path)
    except SceneError as e:
        raise SceneError(f"{what}: {path.name!r}: {e}") from None
    except OSError as e:
        raise SceneError(f"{what}: cannot read mesh {path.name!r}: {e.strerror}") from None
    over = f"faces, more than max_faces={budget}; simplify the mesh or raise max_faces"
    if budget and declared is not None and declared > budget:
        raise SceneError(f"{what}: {path.name!r} has {declared} {over}")
    resolver = _resolver(path, geometry_only=path.suffix.lower() not in (".gltf", ".glb"))
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            mesh = trimesh.load(str(path), force="mesh", resolver=resolver)
    except EbcageError as e:
        raise SceneError(f"{what}: {e}") from None
    except Exception as e:  # trimesh raises many kinds on corrupt files
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise SceneError(f"{what}: cannot read mesh {path.name!r}: {msg}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise SceneError(f"{what}: {path.name!r} holds no triangles (corrupt or empty mesh)")
    if budget and len(mesh.faces) > budget:
        raise SceneError(f"{what}: {path.name!r} has {len(mesh.faces)} {over}")
    if not np.all(np.isfinite(mesh.vertices)):
        raise SceneError(f"{what}: {path.name!r} has non-finite vertex coordinates")
    reach = float(np.abs(mesh.vertices).max()) * scale
    if not reach <= MAX_COORDINATE:
        raise GeometryError(f"{what}: {path.name!r} has coordinates up to {reach:.3g} m (with the units given); "
                            f"a part or gripper lies within {MAX_COORDINATE:g} m")
    if scale != 1.0:
        mesh.apply_scale(scale)
    return mesh


def stable_poses(mesh: Any, what: str = "mesh") -> Tuple[np.ndarray, np.ndarray]:
    """``(transforms (n, 4, 4), probabilities (n,))`` of a closed mesh, most probable first;
    each transform puts the mesh on the table z = 0.
    """
    trimesh = _trimesh()
    if not mesh.is_watertight:
        raise GeometryError(f"{what}: the mesh is not closed (watertight), so it has no volume or stable "
                            "poses; repair it or give the part as an outline")
    T, p = trimesh.poses.compute_stable_poses(mesh, n_samples=1, sigma=0.0)
    if len(T) == 0:
        raise GeometryError(f"{what}: the mesh has no stable pose on a table")
    order = np.argsort(-np.asarray(p), kind="stable")
    return np.asarray(T)[order], np.asarray(p)[order]


def silhouette(mesh: Any, what: str = "mesh") -> List[Shape]:
    """The projection of a mesh onto the plane z = 0: the union of its projected faces."""
    import shapely
    tri = mesh.vertices[mesh.faces][:, :, :2]
    a = 0.5 * np.abs((tri[:, 1, 0] - tri[:, 0, 0]) * (tri[:, 2, 1] - tri[:, 0, 1])
                     - (tri[:, 1, 1] - tri[:, 0, 1]) * (tri[:, 2, 0] - tri[:, 0, 0]))
    tri = tri[a > FACE_AREA_FRACTION * float(np.ptp(mesh.vertices[:, :2], axis=0).max()) ** 2]
    if len(tri) == 0:
        raise GeometryError(f"{what}: the mesh projects to nothing (it is flat and vertical)")
    union = shapely.union_all(shapely.polygons(tri))
    # drop slivers the union can leave along shared edges, far below any real feature
    return shapes_from_shapely(_clean(union), what)


def _clean(geom: Any) -> Any:
    import shapely
    parts = [p for p in shapely.get_parts(geom)
             if p.geom_type == "Polygon" and p.area > SLIVER_AREA_FRACTION * geom.area]
    out = []
    for p in parts:
        holes = [r for r in p.interiors if shapely.Polygon(r).area > PINHOLE_AREA_FRACTION * p.area]
        out.append(shapely.Polygon(p.exterior, holes))
    return shapely.MultiPolygon(out) if len(out) > 1 else out[0]


def section(mesh: Any, height: float, what: str = "mesh") -> List[Shape]:
    """The section of a closed mesh by the plane z = ``height`` (polygons with holes)."""
    zmin, zmax = float(mesh.bounds[0, 2]), float(mesh.bounds[1, 2])
    if not zmin < height < zmax:
        raise GeometryError(f"{what}: section height {height:g} m is outside the mesh, which spans "
                            f"z = {zmin:g} to {zmax:g} m")
    sec = mesh.section(plane_origin=[0.0, 0.0, height], plane_normal=[0.0, 0.0, 1.0])
    if sec is None or len(sec.entities) == 0:
        raise GeometryError(f"{what}: no section at height {height:g} m")
    rings = []
    for entity, curve in zip(sec.entities, sec.discrete):
        if not entity.closed:
            raise GeometryError(f"{what}: the section at height {height:g} m is not closed (the mesh has holes)")
        rings.append(np.asarray(curve)[:-1, :2])
    return shapes_from_rings(rings, what)


def _footprint_record(shapes: List[Shape]) -> List[Dict[str, Any]]:
    """Light outlines (for the preview only): ``[{"polygon": ..., "holes": [...]}, ...]``."""
    import shapely
    out = []
    for shell, holes in shapes:
        p = shapely.Polygon(shell, holes).simplify(PREVIEW_SIMPLIFY_FRACTION * float(np.ptp(shell, axis=0).max()))
        ring = lambda r: np.round(np.asarray(r.coords)[:-1], 6).tolist()  # noqa: E731
        out.append({"polygon": ring(p.exterior), "holes": [ring(r) for r in p.interiors]})
    return out


def part_from_mesh(path: Any, base_dir: Any = None, **options: Any) -> PlanarPart:
    """The footprint of a mesh part in one of its stable poses (see the module docstring).

    Raises
    ------
    EbcageError
        For a missing or corrupt file, an open mesh, a stable-pose index out of range, a section
        height outside the part or a footprint of several separate pieces.
    """
    p = resolve_path(path, base_dir, "object")
    opts = Options(options, f"object {p.name}")
    unit_name = opts.choice("units", ("m", "mm", "cm", "in"), "m")
    units = opts.units()
    index = opts.integer("stable_pose", 0)
    height = opts.number("section_height", positive=True)
    density = opts.number("density", positive=True)
    mass = opts.number("mass", positive=True)
    budget = opts.integer("max_vertices")
    max_faces = opts.integer("max_faces")
    opts.finish()
    if density is not None and mass is not None:
        raise SceneError(f"{opts.label}: give density or mass, not both")
    what = f"object {p.name}"
    mesh = load_mesh(p, units, what, max_faces)
    extent = float(np.ptp(mesh.vertices, axis=0).max())
    if mesh.is_watertight and not abs(float(mesh.volume)) > FLAT_VOLUME_FRACTION * extent ** 3:
        raise GeometryError(f"{what}: the mesh encloses no volume (it is flat), so it has no stable pose; "
                            "give the part as an outline")
    T, prob = stable_poses(mesh, what)
    if index >= len(T):
        raise SceneError(f"{what}: stable_pose {index} does not exist; the mesh has {len(T)} stable pose(s) "
                         f"(0 to {len(T) - 1})")

    def footprint(k: int) -> List[Shape]:
        m = mesh.copy()
        m.apply_transform(T[k])
        if height is None:
            return silhouette(m, what)
        top = float(m.bounds[1, 2])
        if height >= top:
            raise GeometryError(f"{what}: section_height {height:g} m is above the part, which is {top:.4g} m "
                                f"high in stable pose {k}")
        return section(m, height, what)

    shapes = footprint(index)
    if len(shapes) != 1:
        raise GeometryError(f"{what}: the footprint has {len(shapes)} separate pieces in stable pose {index}; "
                            "a part must be one piece (try another stable_pose or section_height)")
    shell, holes = shapes[0]
    c = area_centroid_with_holes(shell, holes)
    shell, holes = shell - c, tuple(h - c for h in holes)
    if mass is None:
        mass = float(mesh.volume) * (DEFAULT_DENSITY if density is None else density)
    source: Dict[str, Any] = {"file": str(path), "kind": "mesh", "units": unit_name, "stable_pose": index,
                              "probability": float(prob[index]),
                              "footprint": "silhouette" if height is None else "section",
                              "area": area_with_holes(shell, holes), "volume": float(mesh.volume)}
    if height is not None:
        source["section_height"] = height
    if budget is not None:
        source["max_vertices"] = budget
    alternatives = []
    for k in range(min(len(T), _ALTERNATIVES + 1)):
        if k == index:
            continue
        try:
            alt = footprint(k)
        except EbcageError:
            continue
        ac = area_centroid_with_holes(*alt[0])
        alternatives.append({"stable_pose": k, "probability": float(prob[k]),
                             "polygons": _footprint_record([(s - ac, tuple(x - ac for x in h)) for s, h in alt])})
    return PlanarPart(shell, holes, mass=mass, source=source, alternatives=alternatives)


def gripper_from_mesh(path: Any, base_dir: Any = None, **options: Any) -> PlanarGripper:
    """The polygons of a gripper mesh in its own frame, in a grasp plane (:mod:`.plane`: options
    ``plane``, ``cut``, ``offset`` along the normal, any sign, so a mesh whose origin is mid-body
    can be cut below it; ``height`` is the older name of a positive offset): a section or the
    silhouette.
    """
    from .plane import PLANE_OPTIONS, grasp_plane
    p = resolve_path(path, base_dir, "gripper")
    opts = Options(options, f"gripper {p.name}")
    unit_name = opts.choice("units", ("m", "mm", "cm", "in"), "m")
    units = opts.units()
    budget = opts.integer("max_vertices")
    max_faces = opts.integer("max_faces")
    plane = grasp_plane(options, opts.label)
    opts.finish(extra=PLANE_OPTIONS)
    what = f"gripper {p.name}"
    mesh = load_mesh(p, units, what, max_faces)
    shapes = plane.shapes(mesh, what)
    source: Dict[str, Any] = {"file": str(path), "kind": "mesh", "units": unit_name, **plane.record()}
    if plane.cut == "section" and "height" in options:
        source["height"] = plane.offset
    if budget is not None:
        source["max_vertices"] = budget
    return PlanarGripper(shapes, source=source, files=[p])
