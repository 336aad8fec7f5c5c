"""The scene's JSON form (the shape is in :mod:`ebcage.scene`): reading it, every key checked, and writing it."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Dict, Mapping, Tuple, Union

from .._checks import check_keys
from .._files import located_sources, read_json
from ..errors import SceneError
from ._potential import Potential, _number

__all__ = ["SCENE_KEYS", "OBJECT_KEYS", "scene_fields", "scene_dict", "read_scene_file"]

#: The keys of each level of the scene JSON (unknown keys are refused with a did-you-mean hint).
SCENE_KEYS = ("name", "object", "gripper", "potential", "original", "source")
OBJECT_KEYS = ("polygon", "holes", "mass", "reference")


def _hole_list(value: Any, what: str) -> Tuple[Any, ...]:
    if not isinstance(value, (list, tuple)):
        raise SceneError(f"{what} must be a list of polygons")
    return tuple(value)


def scene_fields(d: Any, build: Callable[..., Any]) -> Dict[str, Any]:
    """The keyword arguments of :class:`~ebcage.scene.Scene` for the JSON dictionary ``d``
    (see :mod:`ebcage.scene`); ``build`` makes the scene of an ``original`` from its own.
    """
    if not isinstance(d, Mapping):
        raise SceneError(f"scene must be a JSON object, got {type(d).__name__}")
    check_keys(d, "scene", SCENE_KEYS, error=SceneError)
    name = d.get("name", "scene")  # checked by Scene
    obj = d.get("object")
    grip = d.get("gripper")
    for key, part in (("object", obj), ("gripper", grip)):
        if isinstance(part, Mapping) and ("file" in part or "files" in part):
            raise SceneError(f"{key} refers to a file ({part.get('file', part.get('files'))!r}): read "
                             "such scenes with ebcage.importing.load_scene(path)")
    if not isinstance(obj, Mapping):
        raise SceneError("object is missing or not an object with a 'polygon'")
    check_keys(obj, "object", OBJECT_KEYS, error=SceneError, required=("polygon",))
    mass = _number(obj.get("mass", 1.0), "object.mass", positive=True)
    holes = _hole_list(obj.get("holes", []), "object.holes")
    reference = obj.get("reference")
    if not isinstance(grip, Mapping) or "polygons" not in grip:
        raise SceneError("gripper is missing or has no 'polygons'")
    check_keys(grip, "gripper", ("polygons",), error=SceneError)
    polys = grip["polygons"]
    if not isinstance(polys, list):
        raise SceneError("gripper.polygons must be a list of polygons")
    shells, gholes = [], []
    for i, g in enumerate(polys):
        if isinstance(g, Mapping):
            check_keys(g, f"gripper.polygons[{i}]", ("polygon", "holes"), error=SceneError, required=("polygon",))
            shells.append(g["polygon"])
            gholes.append(_hole_list(g.get("holes", []), f"gripper.polygons[{i}].holes"))
        else:
            shells.append(g)
            gholes.append(())
    if "potential" not in d:
        raise SceneError('potential is missing: give one, e.g. "potential": {"kind": "none"} for classical '
                         'caging, {"kind": "gravity"} or {"kind": "push", "direction": [0, 1]}')
    pot = Potential.from_dict(d["potential"], object_mass=mass)
    original = None
    if d.get("original") is not None:
        orig = d["original"]
        if not isinstance(orig, Mapping):
            raise SceneError("original must be an object with 'object' and 'gripper'")
        check_keys(orig, "original", ("object", "gripper"), error=SceneError)
        if isinstance(orig.get("object"), Mapping):
            check_keys(orig["object"], "original.object", ("polygon", "holes"), error=SceneError)
        original = build(**scene_fields({"name": name, "object": {**orig.get("object", {}), "mass": mass},
                                         "gripper": orig.get("gripper"), "potential": pot.to_dict()}, build))
    source = d.get("source")
    if source is not None and not isinstance(source, Mapping):
        raise SceneError("source must be an object")
    return dict(polygon=obj["polygon"], gripper=tuple(shells), potential=pot, mass=mass, name=name,
                holes=holes, gripper_holes=tuple(gholes), reference=reference, original=original,
                source=None if source is None else dict(source))


def _geometry_dict(scene: Any) -> Dict[str, Any]:
    obj: Dict[str, Any] = {"polygon": scene.polygon.tolist()}
    if scene.holes:
        obj["holes"] = [h.tolist() for h in scene.holes]
    polys = [{"polygon": g.tolist(), "holes": [h.tolist() for h in gh]} if gh else g.tolist()
             for g, gh in zip(scene.gripper, scene.gripper_holes)]
    return {"object": obj, "gripper": {"polygons": polys}}


def scene_dict(scene: Any) -> Dict[str, Any]:
    """A :class:`~ebcage.scene.Scene` as plain JSON types: a scene file (its original and source
    too, when it has them).
    """
    geom = _geometry_dict(scene)
    geom["object"]["mass"] = scene.mass
    if scene.reference is not None:
        geom["object"]["reference"] = scene.reference.tolist()
    d: Dict[str, Any] = {"name": scene.name, **geom, "potential": scene.potential.to_dict()}
    if scene.original is not None:
        d["original"] = _geometry_dict(scene.original)
    if scene.source is not None:
        d["source"] = scene.source
    return d


def read_scene_file(path: Union[str, Path]) -> Any:
    """The JSON of a scene file, its recorded source files located relative to it."""
    return located_sources(read_json(path, "scene file"), path)
