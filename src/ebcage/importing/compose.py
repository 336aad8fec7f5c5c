"""One way in: scenes from library specs, files with options, shapely objects and scene files
with file references.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from .. import library
from .._checks import check_int, check_keys, check_number
from .._files import located_sources, note_input, read_json
from ..errors import EbcageError, ParameterError, SceneError
from ..geometry import area_centroid_with_holes, validate_polygon_with_holes
from ..scene import SCENE_KEYS, Potential, Scene
from ._options import MESH_SUFFIXES, OUTLINE_SUFFIXES, URDF_SUFFIXES, split_file_spec
from ._types import PlanarGripper, PlanarPart, shapes_from_shapely

__all__ = ["compose_scene", "load_scene", "load_part", "load_gripper", "scene_from_parts", "referenced_files"]

PathLike = Union[str, "os.PathLike[str]"]


def _is_shapely(x: Any) -> bool:
    return type(x).__module__.startswith("shapely")


def _file_ref(item: Any) -> Optional[Tuple[str, Dict[str, Any]]]:
    """(path, options) of a file spec string, a Path or a ``{"file": ..., ...}`` mapping."""
    if isinstance(item, os.PathLike):
        return os.fspath(item), {}
    if isinstance(item, str):
        return split_file_spec(item)
    if isinstance(item, Mapping) and "file" in item:
        opts = {k: v for k, v in item.items() if k != "file"}
        if not isinstance(item["file"], str):
            raise SceneError(f"file must be a string, got {item['file']!r}")
        return item["file"], opts
    return None


def _scene_file(item: Any, base_dir: Optional[PathLike]) -> Optional[Scene]:
    """The scene of a scene file named as a part or gripper (``scene.json``), else None."""
    name = os.fspath(item) if isinstance(item, os.PathLike) else item
    if not isinstance(name, str) or not name.strip().lower().endswith(".json"):
        return None
    p = Path(name.strip()).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    return load_scene(p)


#: sizes (metres across) outside which an imported part or gripper gets a units warning
PLAUSIBLE_SIZE = (0.005, 2.0)


def check_size(shapes: Any, source: Mapping[str, Any], what: str) -> None:
    """One warning line on stderr when an imported part or gripper is smaller than 5 mm or
    larger than 2 m across (:data:`PLAUSIBLE_SIZE`): most often a file read in the wrong unit.
    """
    pts = np.concatenate([np.asarray(s, float).reshape(-1, 2) for s in shapes])
    size = float(np.ptp(pts, axis=0).max())
    low, high = PLAUSIBLE_SIZE
    if low <= size <= high:
        return
    units = source.get("units", "m")
    shown = f"{size * 1e3:.3g} mm" if size < low else f"{size:.4g} m"
    print(f"ebcage: warning: {what} {source.get('file', '')} is {shown} across with units={units}; "
          "if that is not its size, give the file's unit with units=mm|cm|m|in", file=sys.stderr, flush=True)


def load_part(item: Any, base_dir: Optional[PathLike] = None) -> PlanarPart:
    """The planar part of a file spec (``part.stl:stable_pose=0,units=mm``), a file mapping, a
    shapely Polygon, a library part spec, ``{"polygon": ..., "holes": ..., "mass": ...}`` or a
    scene file (``scene.json``: its part, the original of a simplified one).
    """
    scene = _scene_file(item, base_dir)
    if scene is not None:
        exact = scene.original or scene
        return PlanarPart(np.asarray(exact.polygon, float), tuple(exact.holes), mass=float(exact.mass),
                          source={"scene": Path(os.fspath(item)).name, **({"object": scene.source["object"]}
                                  if scene.source and "object" in scene.source else {})})
    ref = _file_ref(item)
    if ref is not None:
        path, opts = ref
        suffix = Path(path).suffix.lower()
        if suffix in MESH_SUFFIXES:
            from .meshes import part_from_mesh
            part = part_from_mesh(path, base_dir=base_dir, **opts)
        elif suffix in OUTLINE_SUFFIXES:
            from .outlines import part_from_outline
            part = part_from_outline(path, base_dir=base_dir, **opts)
        else:
            part = None
        if part is not None:
            check_size([part.polygon], part.source, "object")
            return part
        raise SceneError(f"{path}: a part must be a mesh ({', '.join(MESH_SUFFIXES)}) or an outline "
                         f"({', '.join(OUTLINE_SUFFIXES)}); {suffix or 'no suffix'} is neither")
    if _is_shapely(item):
        shapes = shapes_from_shapely(item, "object")
        if len(shapes) != 1:
            raise SceneError(f"object: a part is one polygon, got {len(shapes)} separate ones")
        return PlanarPart(shapes[0][0], shapes[0][1], mass=1.0, source={"from": "shapely"})
    if isinstance(item, Mapping):
        if "polygon" not in item:
            raise SceneError("object needs a 'polygon' or a 'file'")
        shell, holes = validate_polygon_with_holes(item["polygon"], list(item.get("holes", [])), "object.polygon")
        return PlanarPart(shell, holes, mass=check_number(item.get("mass", 1.0), "object.mass", positive=True,
                                                          error=SceneError))
    if isinstance(item, PlanarPart):
        return item
    if isinstance(item, str):
        poly, mass = library.parse_part_spec(item)
        return PlanarPart(np.asarray(poly, float), (), mass=float(mass), source={"library": item.strip()})
    raise SceneError(f"object must be a library spec, a file or a polygon, got {type(item).__name__}")


def load_gripper(item: Any, base_dir: Optional[PathLike] = None) -> PlanarGripper:
    """The gripper of a file spec (``hand.urdf:opening=0.06,height=0.01``, a mesh or an outline),
    a file mapping, a list of those (their polygons together), a shapely (Multi)Polygon, a
    library gripper spec or a scene file (``scene.json``: its gripper).
    """
    if isinstance(item, str) and "+" in item and split_file_spec(item.split("+")[0]) is not None:
        item = item.split("+")
    scene = _scene_file(item, base_dir)
    if scene is not None:
        exact = scene.original or scene
        return PlanarGripper([(np.asarray(g, float), tuple(h)) for g, h in zip(exact.gripper, exact.gripper_holes)],
                             source={"scene": Path(os.fspath(item)).name})
    if isinstance(item, (list, tuple)) and not (item and isinstance(item[0], (int, float))):
        parts = [load_gripper(x, base_dir) for x in item]
        if not parts:
            raise SceneError("gripper: an empty list")
        return PlanarGripper([s for p in parts for s in p.shapes], source={"parts": [p.source for p in parts]},
                             files=[f for p in parts for f in p.files])
    ref = _file_ref(item)
    if ref is not None:
        path, opts = ref
        suffix = Path(path).suffix.lower()
        if suffix in URDF_SUFFIXES:
            from .urdf import gripper_from_urdf
            hand = gripper_from_urdf(path, base_dir=base_dir, **opts)
            for f in hand.files:  # xacro includes and meshes: inputs of the run, never written over
                note_input(f)
        elif suffix in MESH_SUFFIXES:
            from .meshes import gripper_from_mesh
            hand = gripper_from_mesh(path, base_dir=base_dir, **opts)
        elif suffix in OUTLINE_SUFFIXES:
            from .outlines import gripper_from_outline
            hand = gripper_from_outline(path, base_dir=base_dir, **opts)
        else:
            raise SceneError(f"{path}: a gripper must be a URDF, a mesh or an outline file")
        check_size([s for s, _ in hand.shapes], hand.source, "gripper")
        return hand
    if _is_shapely(item):
        return PlanarGripper(shapes_from_shapely(item, "gripper"), source={"from": "shapely"})
    if isinstance(item, Mapping) and "polygons" in item:
        shapes = []
        for i, g in enumerate(item["polygons"]):
            shell, holes = (g.get("polygon"), g.get("holes", [])) if isinstance(g, Mapping) else (g, [])
            shapes.append(validate_polygon_with_holes(shell, list(holes), f"gripper.polygons[{i}]"))
        return PlanarGripper(shapes)
    if isinstance(item, PlanarGripper):
        return item
    if isinstance(item, str):
        return PlanarGripper([(np.asarray(p, float), ()) for p in library.parse_gripper_spec(item)],
                             source={"library": item.strip()})
    raise SceneError(f"gripper must be a library spec, a file or polygons, got {type(item).__name__}")


def referenced_files(item: Any, base_dir: Optional[PathLike] = None) -> List[Path]:
    """Every file a part or gripper spec reads, without building it: the file itself and, for a
    URDF or xacro gripper, its xacro includes and meshes (found as the import finds them).  Library
    specs and polygons read none.  A list (or ``a.urdf+b.stl``) gives the files of each.

    Raises
    ------
    EbcageError
        When the file, a package or a mesh it names cannot be found (as the import would).

    Examples
    --------
    >>> referenced_files("hex"), referenced_files({"polygon": [[0, 0], [1, 0], [0, 1]]})
    ([], [])
    """
    if isinstance(item, str) and "+" in item and split_file_spec(item.split("+")[0]) is not None:
        item = item.split("+")
    if isinstance(item, (list, tuple)) and not (item and isinstance(item[0], (int, float))):
        out: List[Path] = []
        for x in item:
            out += [f for f in referenced_files(x, base_dir) if f not in out]
        return out
    ref = _file_ref(item) if isinstance(item, (str, os.PathLike, Mapping)) else None
    if ref is None:
        return []
    path, opts = ref
    if Path(path).suffix.lower() in URDF_SUFFIXES:
        from .urdf import urdf_files
        return urdf_files(path, base_dir=base_dir, **opts)
    p = Path(path).expanduser()
    return [Path(base_dir) / p if base_dir is not None and not p.is_absolute() else p]


def _potential(potential: Any, mass: float) -> Potential:
    if isinstance(potential, Potential):
        return potential
    if isinstance(potential, Mapping):
        return Potential.from_dict(potential, object_mass=mass)
    if isinstance(potential, str):
        return library.parse_potential_spec(potential, object_mass=mass)
    raise ParameterError(f"potential must be a spec string, a mapping or a Potential, got {type(potential).__name__}")


def scene_from_parts(part: PlanarPart, gripper: PlanarGripper, potential: Any = "none",
                     name: str = "scene", max_vertices: Optional[int] = None) -> Scene:
    """The scene of a planar part and gripper, simplified (inner approximation, see
    :mod:`ebcage.importing.simplify`) when a polygon has more than its vertex budget.

    The budget is the file option ``max_vertices`` (recorded in ``source``), else
    ``max_vertices`` here, else :data:`~ebcage.importing.simplify.DEFAULT_MAX_VERTICES`; 0 keeps
    every vertex.  Library parts and grippers are never simplified (a gripper that mixes library
    and imported pieces is treated as library).
    """
    from .simplify import DEFAULT_MAX_VERTICES, shrink_warnings, simplify_scene_geometry
    if max_vertices is not None:
        check_int(max_vertices, "max_vertices", 0)
    pot = _potential(potential, part.mass)
    source: Dict[str, Any] = {}
    if part.source:
        source["object"] = dict(part.source)
    if part.alternatives:
        source.setdefault("object", {})["stable_poses"] = part.alternatives
    if gripper.source:
        source["gripper"] = dict(gripper.source)
    exact = Scene(polygon=part.polygon, holes=part.holes, gripper=tuple(s for s, _ in gripper.shapes),
                  gripper_holes=tuple(h for _, h in gripper.shapes), potential=pot, mass=part.mass, name=name)
    default = DEFAULT_MAX_VERTICES if max_vertices is None else max_vertices

    def imported(src: Dict[str, Any]) -> bool:  # library geometry is used as it is
        return "library" not in src and all(imported(p) for p in src.get("parts", []))
    budget_part = part.source.get("max_vertices", default if imported(part.source) else 0)
    budget_grip = gripper.source.get("max_vertices", default if imported(gripper.source) else 0)
    simple = simplify_scene_geometry(exact, int(budget_part), int(budget_grip))
    if simple is None:
        return Scene(polygon=exact.polygon, holes=exact.holes, gripper=exact.gripper,
                     gripper_holes=exact.gripper_holes, potential=pot, mass=part.mass, name=name,
                     source=source or None)
    (shell, holes), shapes, record = simple
    source["simplification"] = record
    for line in shrink_warnings(record):
        print(f"ebcage: warning: {line}", file=sys.stderr, flush=True)
    return Scene(polygon=shell, holes=holes, gripper=tuple(s for s, _ in shapes),
                 gripper_holes=tuple(h for _, h in shapes), potential=pot, mass=part.mass, name=name,
                 reference=area_centroid_with_holes(exact.polygon, exact.holes), original=exact, source=source)


def _label(item: Any) -> str:
    ref = _file_ref(item) if isinstance(item, (str, os.PathLike, Mapping)) else None
    if ref is not None:  # the file's name (not its directory) and its options
        opts = ",".join(f"{k}={v}" for k, v in ref[1].items())
        return Path(ref[0]).name + (f":{opts}" if opts else "")
    if isinstance(item, str):
        return item.strip()
    if isinstance(item, (list, tuple)):
        return "+".join(_label(x) for x in item)
    return type(item).__name__


def compose_scene(object: Any, gripper: Any, potential: Any = "none", base_dir: Optional[PathLike] = None,
                  name: Optional[str] = None, max_vertices: Optional[int] = None) -> Scene:
    """A scene from a part and a gripper, each a library spec or a file with options.

    Parameters
    ----------
    object : str, Path, mapping or shapely Polygon
        A library part spec (``"hex"``, ``"L:size=0.08"``), a mesh or outline file with options
        (``"part.stl:stable_pose=0,section_height=0.01,units=mm"``), ``{"file": ..., options}``,
        ``{"polygon": ..., "holes": ..., "mass": ...}`` or a shapely Polygon.
    gripper : str, Path, mapping, list or shapely (Multi)Polygon
        A library gripper spec (``"parallel-jaw:opening=0.12"``), a URDF, mesh or outline file
        with options (``"hand.urdf:opening=0.06,height=0.01"``), several of those (a list, or
        joined by ``+``), ``{"polygons": ...}`` or shapely polygons.
    potential : str, mapping or Potential
        ``"none"``, ``"gravity"``, ``"push:direction=0,1"``, ... (see :mod:`ebcage.library`).
    base_dir : path, optional
        Directory relative file names are taken from (default: the working directory).
    name : str, optional
        The scene's name (default ``"OBJECT in GRIPPER"``).
    max_vertices : int, optional
        Vertex budget per polygon for files that give none (see :func:`scene_from_parts`).

    Raises
    ------
    EbcageError
        A one-line message for a bad spec, a missing or unreadable file, a bad option or a
        missing optional dependency (naming the pip extra).

    Examples
    --------
    >>> s = compose_scene("L:size=0.08", "parallel-jaw", "push:direction=0,1")
    >>> s.name, s.potential.kind, len(s.gripper)
    ('L:size=0.08 in parallel-jaw', 'push', 3)
    >>> washer = {"polygon": [[-2, -2], [2, -2], [2, 2], [-2, 2]], "holes": [[[-1, -1], [1, -1], [1, 1], [-1, 1]]]}
    >>> len(compose_scene(washer, "parallel-jaw").holes)
    1
    """
    if max_vertices is not None:
        check_int(max_vertices, "max_vertices", 0)
    if name is None:
        name = f"{_label(object)} in {_label(gripper)}"
    both_library = all(isinstance(x, str) and _file_ref(x) is None and "+" not in x
                       and not x.strip().lower().endswith(".json") for x in (object, gripper))
    if both_library and not isinstance(potential, Mapping):
        return library.compose_scene(object, gripper, potential, name=name)
    part = load_part(object, base_dir)
    grip = load_gripper(gripper, base_dir)
    return scene_from_parts(part, grip, potential, name=name, max_vertices=max_vertices)


def load_scene(path: PathLike) -> Scene:
    """Read a scene file whose ``object`` and ``gripper`` may be file references, relative to
    the scene file: ``{"object": {"file": "part.stl", "stable_pose": 0, "units": "mm"}, ...}``.

    A file without references reads as :meth:`Scene.from_json` does.
    """
    p = Path(path)
    data = located_sources(read_json(p, "scene file"), p)
    if not isinstance(data, Mapping):
        raise SceneError(f"{p.name}: scene must be a JSON object")
    obj, grip = data.get("object"), data.get("gripper")
    refs = [isinstance(x, Mapping) and ("file" in x or "files" in x) for x in (obj, grip)]
    try:
        if not any(refs):
            return Scene.from_dict(data)
        check_keys(data, "scene", SCENE_KEYS, error=SceneError)  # as Scene.from_dict does
        name = data.get("name", p.stem)
        if not isinstance(name, str):
            raise SceneError("name must be a string")
        if isinstance(grip, Mapping) and "files" in grip:
            grip = [dict(f) if isinstance(f, Mapping) else f for f in grip["files"]]
        part = load_part(obj, p.parent) if isinstance(obj, Mapping) else None
        if part is None:
            raise SceneError("object is missing or not an object")
        mass = obj.get("mass") if isinstance(obj, Mapping) and "file" not in obj else None
        if mass is not None:
            part.mass = float(mass)
        gripper = load_gripper(grip, p.parent)
        return scene_from_parts(part, gripper, data.get("potential", {"kind": "none"}), name=name)
    except EbcageError as e:
        raise type(e)(f"{p.name}: {e}") from None


