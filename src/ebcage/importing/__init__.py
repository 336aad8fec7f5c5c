"""Bring your own part and gripper: meshes, CAD outlines, URDF grippers, shapely polygons.

Everything enters through :func:`compose_scene` (or :func:`load_scene` for scene files whose
``object``/``gripper`` reference files).  A part or gripper is a library spec (``"hex"``,
``"parallel-jaw:opening=0.12"``) or a file with ``:key=value`` options:

- meshes (STL, OBJ, PLY, GLB, OFF; trimesh, ``pip install ebcage[mesh]``), :mod:`.meshes`:
  ``part.stl:stable_pose=0,section_height=0.01,units=mm,density=1200``;
- outlines (DXF, SVG; ``ebcage[cad]``; WKT, GeoJSON), :mod:`.outlines`:
  ``plate.dxf:units=mm,layer=PART,tolerance=0.0001``;
- URDF and xacro grippers (yourdfpy, xacro, ``ebcage[urdf]``), :mod:`.urdf`:
  ``hand.urdf:opening=0.06,height=0.01``, ``panda.urdf:root=panda_hand,plane=y,z,offset=0,opening=0.05``
  (ROS packages: :mod:`.ros`; grasp planes, for meshes too: :mod:`.plane`).

Lengths given as options are in metres (``units`` says what the file's numbers are).  Imported
polygons over a vertex budget (``max_vertices``, default
:data:`~ebcage.importing.simplify.DEFAULT_MAX_VERTICES`; 0 keeps all) are replaced by inner
approximations (:mod:`.simplify`), which keeps every bound sound; the scene then keeps the
original geometry for its exact collision tests and records both, with the tolerance, in
``source``.

Examples
--------
>>> from ebcage import importing
>>> import shapely
>>> washer = shapely.Point(0, 0).buffer(0.03, 8).difference(shapely.Point(0, 0).buffer(0.012, 8))
>>> scene = importing.compose_scene(washer, "parallel-jaw", "gravity")
>>> len(scene.holes), round(scene.mass, 3)
(1, 1.0)
"""

from __future__ import annotations

from ._options import FILE_SUFFIXES, split_file_spec
from ._types import PlanarGripper, PlanarPart
from .compose import compose_scene, load_gripper, load_part, load_scene, referenced_files, scene_from_parts
from .file_params import FileSpecs
from .simplify import DEFAULT_MAX_VERTICES, simplify_inner

__all__ = ["compose_scene", "load_scene", "load_part", "load_gripper", "scene_from_parts", "PlanarPart",
           "PlanarGripper", "simplify_inner", "DEFAULT_MAX_VERTICES", "split_file_spec", "FILE_SUFFIXES",
           "is_file_spec", "referenced_files", "FileSpecs"]


def is_file_spec(spec: str) -> bool:
    """True when ``spec`` names a file of a type :func:`compose_scene` reads (not a library spec).

    Examples
    --------
    >>> is_file_spec("part.stl:units=mm"), is_file_spec("hex")
    (True, False)
    """
    return split_file_spec(spec) is not None
