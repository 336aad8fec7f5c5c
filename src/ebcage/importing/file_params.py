"""The numeric options of file specs as sweepable parameters, and the spec reader that lets
:func:`~ebcage.library.sweep.parameter_sweep` and the optimiser take files as well as library specs.

A URDF or xacro gripper sweeps ``opening``, ``closure``, ``offset`` and any of its actuated
joints by name; a mesh gripper ``offset``; a mesh part ``section_height``, ``density`` and
``mass``.

Examples
--------
>>> with_file_param("hand.urdf:plane=y,z,opening=0.05", "opening", 0.07)
'hand.urdf:plane=y,z,opening=0.07'
>>> sorted(FILE_PARAMS["gripper:.urdf"])
['closure', 'offset', 'opening']
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np

from .._checks import check_number_text
from ..errors import ParameterError
from ..library._params import Param
from ..library.specs import spec_params, with_param
from ..library.sweep import LibrarySpecs
from ._options import MESH_SUFFIXES, URDF_SUFFIXES, split_file_spec

__all__ = ["FILE_PARAMS", "file_spec_params", "with_file_param", "FileSpecs", "FileGripper"]

_OPENING = Param("opening", "distance between the closing pads", 0.0, low_open=True)
_CLOSURE = Param("closure", "actuated joints from open (0) to closed (1)", 0.0, 1.0, unit="")
_OFFSET = Param("offset", "section's height along the plane's normal")
_MESH_PART = {p.name: p for p in (Param("section_height", "height of the section", 0.0, low_open=True),
                                  Param("density", "density", 0.0, low_open=True, unit="kg/m^3"),
                                  Param("mass", "mass", 0.0, low_open=True, unit="kg"))}
#: the sweepable options by ``kind:suffix`` (a URDF's actuated joints are added per file)
FILE_PARAMS: Dict[str, Dict[str, Param]] = {
    **{f"gripper:{s}": {p.name: p for p in (_OPENING, _CLOSURE, _OFFSET)} for s in URDF_SUFFIXES},
    **{f"gripper:{s}": {"offset": _OFFSET} for s in MESH_SUFFIXES},
    **{f"part:{s}": dict(_MESH_PART) for s in MESH_SUFFIXES},
}


def file_spec_params(spec: str, kind: str) -> Optional[Tuple[str, Dict[str, Param]]]:
    """``(file name, parameters)`` of a file spec, or None when ``spec`` is not a file spec."""
    ref = split_file_spec(spec)
    if ref is None:
        return None
    path, options = ref
    suffix = Path(path).suffix.lower()
    params = dict(FILE_PARAMS.get(f"{kind}:{suffix}", {}))
    if kind == "gripper" and suffix in URDF_SUFFIXES:
        from ._options import Options, resolve_path
        from .urdf import _open  # the joints, without loading meshes
        opts = Options({k: v for k, v in options.items() if k not in ("opening", "closure")}, f"gripper {path}")
        hand = _open(resolve_path(path, None, "gripper"), opts, load=False)
        for j in hand.actuated:
            lo, hi = hand.limits(j)
            unit = "m" if hand.joints[j].type == "prismatic" else "rad"
            params[j] = Param(j, f"joint {j}", None if not np.isfinite(lo) else lo,
                              None if not np.isfinite(hi) else hi, unit=unit)
    return Path(path).name, params


def with_file_param(spec: str, key: str, value: float, kind: str = "gripper") -> str:
    """A file spec with option ``key`` set to ``value`` (replaced, or appended).  A value given
    for ``key`` must be a number even though it is replaced (as loading the file requires).
    """
    ref = split_file_spec(spec)
    if ref is None:
        raise ParameterError(f"{spec!r} is not a file spec")
    path, options = ref
    if key in options:
        check_number_text(options[key], f"{'object' if kind == 'part' else 'gripper'} {Path(path).name}: {key}")
    options[key] = format(float(value), ".12g")
    return path + ":" + ",".join(f"{k}={v}" for k, v in options.items())


class FileSpecs(LibrarySpecs):
    """The sweep's spec reader for library specs and file specs alike.

    Each spec is read once (the side that is not swept, a value met twice), and a scene with an
    imported side is made as every import makes it (:func:`~ebcage.importing.compose.scene_from_parts`):
    polygons above their vertex budget (the file's ``max_vertices`` option, else
    ``max_vertices`` here, else the default) are simplified soundly, to inner approximations,
    with the exact geometry kept for the collision tests, so each point of the sweep runs at
    the resolution a single ``synth`` of it would.
    """

    def __init__(self, max_vertices: Optional[int] = None) -> None:
        self.max_vertices = max_vertices
        self._parts: Dict[str, Any] = {}
        self._grippers: Dict[str, Any] = {}

    def _part(self, spec: str) -> Any:
        if spec not in self._parts:
            from .compose import load_part
            self._parts[spec] = load_part(spec)
        return self._parts[spec]

    def _gripper(self, spec: str) -> Any:
        if spec not in self._grippers:
            from .compose import load_gripper
            self._grippers[spec] = load_gripper(spec)
        return self._grippers[spec]

    def scene(self, part: Optional[str], gripper: Optional[str], base: Optional[Any],
              potential: Callable[[float], Any], name: str) -> Any:
        """The scene of one point of a sweep (see :meth:`LibrarySpecs.scene`), simplified like an import."""
        if all(s is None or split_file_spec(s) is None for s in (part, gripper)):
            return super().scene(part, gripper, base, potential, name)
        from ._types import PlanarGripper, PlanarPart
        from .compose import scene_from_parts
        if part and gripper:
            p, g = self._part(part), self._gripper(gripper)
        else:
            if base is None:
                raise ParameterError("a sweep side without a spec needs the base scene")
            # a side from the base scene: its exact geometry, simplified again only if it was before
            exact = base.original or base
            kept: Dict[str, Any] = {"scene": base.name, **({} if base.original is not None else {"max_vertices": 0})}
            p = self._part(part) if part else PlanarPart(np.asarray(exact.polygon, float), tuple(exact.holes),
                                                         float(exact.mass), source=kept)
            holes = list(exact.gripper_holes) or [()] * len(exact.gripper)
            g = self._gripper(gripper) if gripper else PlanarGripper(
                [(np.asarray(s, float), tuple(h)) for s, h in zip(exact.gripper, holes)], source=kept)
        return scene_from_parts(p, g, potential(p.mass), name=name, max_vertices=self.max_vertices)

    def params(self, spec: str, kind: str) -> Tuple[str, Dict[str, Any]]:
        """The name of a spec and its sweepable parameters."""
        found = file_spec_params(spec, kind)
        return found if found is not None else spec_params(spec, kind)

    def with_param(self, spec: str, key: str, value: float, kind: str) -> str:
        """``spec`` with parameter ``key`` set to ``value``."""
        if split_file_spec(spec) is None:
            return with_param(spec, key, value, kind)
        return with_file_param(spec, key, value, kind)

    def part(self, spec: str) -> Tuple[Any, Tuple[Any, ...], float]:
        """``(polygon, holes, mass)`` of a part spec or file (as read, not simplified)."""
        if split_file_spec(spec) is None:
            return super().part(spec)
        p = self._part(spec)
        return p.polygon, p.holes, p.mass

    def gripper(self, spec: str) -> Tuple[Any, Optional[Tuple[Any, ...]]]:
        """``(polygons, holes)`` of a gripper spec or file (as read, not simplified)."""
        if split_file_spec(spec) is None:
            return super().gripper(spec)
        g = self._gripper(spec)
        return tuple(s for s, _ in g.shapes), tuple(h for _, h in g.shapes)


class FileGripper:
    """A gripper file as a parametric gripper for the optimiser: ``FileGripper(spec)(**params)``
    returns its polygons with the options ``params`` set (picklable, so worker processes can
    build designs).  ``params`` lists what it takes (:func:`file_spec_params`).

    A polygon with holes cannot be passed on as a plain polygon (filling the hole would add
    gripper the file does not have), so such a gripper is refused.
    """

    def __init__(self, spec: str) -> None:
        found = file_spec_params(spec, "gripper")
        if found is None:
            raise ParameterError(f"{spec!r} is not a gripper file spec")
        self.spec = spec
        self.params = list(found[1].values())

    def __call__(self, **params: Any) -> Tuple[Any, ...]:
        """The gripper's polygons at ``params``."""
        from .compose import load_gripper
        spec = self.spec
        for k, v in params.items():
            spec = with_file_param(spec, k, v)
        g = load_gripper(spec)
        if any(h for _, h in g.shapes):
            file = (split_file_spec(spec) or (spec, {}))[0]
            raise ParameterError(f"{Path(file).name}: a polygon of this gripper has a hole; "
                                 "the optimiser takes grippers of plain polygons")
        return tuple(s for s, _ in g.shapes)
