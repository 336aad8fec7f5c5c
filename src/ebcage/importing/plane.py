"""The grasp plane of a 3-D gripper (URDF, xacro or mesh): which two axes are the table's, and
whether the gripper is cut there or projected.

``plane=AB`` names two axes of the gripper's frame (``xy``, ``yz``, ``zx``, ``y,-z``, ...; a sign
flips an axis): the first becomes the table's x (the closing direction), the second its y (palm on
-y, fingers towards +y), and their cross product the normal.  ``cut=section`` cuts the gripper by
the plane at ``offset`` (metres along the normal, any sign); ``cut=silhouette`` projects it onto
the plane.  Without ``cut``, an ``offset`` (or the older ``height``) means a section and no
offset a silhouette.

Examples
--------
>>> p = grasp_plane({"plane": "y,z", "offset": "-0.01"}, "gripper hand.urdf")
>>> p.axes, p.cut, p.offset
('y,z', 'section', -0.01)
>>> p.rotation.tolist()
[[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping

import numpy as np

from .._checks import check_number_text
from ..errors import GeometryError, ParameterError
from ._types import Shape

__all__ = ["GraspPlane", "grasp_plane", "PLANE_OPTIONS", "parse_plane"]

#: the options :func:`grasp_plane` reads
PLANE_OPTIONS = ("plane", "cut", "offset", "height")
_AXIS = re.compile(r"^\s*([+-]?)\s*([xyz])\s*,?\s*([+-]?)\s*([xyz])\s*$", re.IGNORECASE)
_UNIT = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def parse_plane(text: Any, label: str) -> np.ndarray:
    """The rotation (rows: table x, table y, normal) of a plane spec such as ``yz`` or ``y,-z``.

    Examples
    --------
    >>> parse_plane("x,-z", "g").tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
    """
    m = _AXIS.match(text) if isinstance(text, str) else None
    if not m or m.group(2).lower() == m.group(4).lower():
        raise ParameterError(f"{label}: plane must be two different axes of the frame, e.g. xy, yz, zx or y,-z "
                             f"(a sign flips an axis), got {text!r}")
    u = np.array(_UNIT[m.group(2).lower()]) * (-1.0 if m.group(1) == "-" else 1.0)
    v = np.array(_UNIT[m.group(4).lower()]) * (-1.0 if m.group(3) == "-" else 1.0)
    return np.array([u, v, np.cross(u, v)]) + 0.0  # + 0.0: no negative zeros


@dataclass(frozen=True)
class GraspPlane:
    """Where a 3-D gripper meets the table: ``rotation`` (3 x 3, rows: table x, table y, normal)
    of the frame's axes, ``cut`` ("section" or "silhouette") and ``offset`` along the normal.
    """

    axes: str
    rotation: np.ndarray
    cut: str
    offset: float

    def to_plane(self, points: np.ndarray) -> np.ndarray:
        """Frame coordinates (n, 3) -> plane coordinates (n, 3): table x, table y, height."""
        return np.asarray(points, float) @ self.rotation.T

    def shapes(self, mesh: Any, what: str, partial: bool = False) -> List[Shape]:
        """The section or silhouette of a trimesh mesh given in frame coordinates.

        With ``partial``, a mesh the section plane misses gives no shapes (a link of a hand);
        else it is an error naming the mesh's extent along the normal.
        """
        from .meshes import section, silhouette
        m = mesh.copy()
        T = np.eye(4)
        T[:3, :3] = self.rotation
        m.apply_transform(T)
        if self.cut == "silhouette":
            return silhouette(m, what)
        lo, hi = float(m.bounds[0, 2]), float(m.bounds[1, 2])
        if not lo < self.offset < hi:
            if partial:
                return []
            raise GeometryError(f"{what}: the section at offset {self.offset:g} m misses the mesh, which spans "
                                f"{lo:.4g} to {hi:.4g} m along the plane's normal")
        try:
            return section(m, self.offset, what)
        except GeometryError:
            if not partial:
                raise
        # a visual mesh of several overlapping bodies: cut each and join them (a gripper's
        # region is their union)
        import shapely

        from ._types import shapes_from_shapely
        pieces = []
        try:
            for body in m.split(only_watertight=False):
                b0, b1 = float(body.bounds[0, 2]), float(body.bounds[1, 2])
                if b0 < self.offset < b1:
                    pieces += [shapely.Polygon(s, h) for s, h in section(body, self.offset, what)]
        except GeometryError as e:
            raise GeometryError(f"{e}; visual meshes are often open: try cut=silhouette or geometry=collision") \
                from None
        return shapes_from_shapely(shapely.union_all(pieces), what) if pieces else []

    def record(self) -> Dict[str, Any]:
        """What the scene's ``source`` keeps of the choice."""
        out: Dict[str, Any] = {"plane": self.axes, "cut": self.cut,
                               "footprint": "section" if self.cut == "section" else "projection"}
        if self.cut == "section":
            out["offset"] = self.offset
        return out

    def describe(self) -> str:
        """``plane y,z, section at offset 0 m`` (for figures)."""
        return f"plane {self.axes}, " + (f"section at offset {self.offset:g} m" if self.cut == "section"
                                         else "silhouette")


def grasp_plane(options: Mapping[str, Any], label: str) -> GraspPlane:
    """The grasp plane of a gripper's options ``plane``, ``cut``, ``offset`` (``height``: the old
    name of a section offset, > 0).
    """
    raw = options.get("plane", "xy")
    rotation = parse_plane(raw, label)
    m = _AXIS.match(raw)
    assert m is not None  # parse_plane refused any other text
    axes = f"{m.group(1).replace('+', '')}{m.group(2).lower()},{m.group(3).replace('+', '')}{m.group(4).lower()}"

    def number(key: str, **limits: Any) -> Any:
        value = options.get(key)
        return None if value is None else check_number_text(value, f"{label}: {key}", **limits)
    offset, height = number("offset"), number("height", positive=True)
    if offset is not None and height is not None:
        raise ParameterError(f"{label}: give offset or height (its older name), not both")
    if height is not None:
        offset = height
    cut = options.get("cut")
    if cut is None:
        cut = "silhouette" if offset is None else "section"
    if cut not in ("section", "silhouette"):
        raise ParameterError(f"{label}: cut must be section or silhouette, got {cut!r}")
    if cut == "silhouette" and offset is not None:
        raise ParameterError(f"{label}: offset is the height of a section; a silhouette takes none")
    return GraspPlane(axes, rotation, cut, 0.0 if offset is None else float(offset))

