"""Scenes: a polygonal part, a rigid set of gripper polygons and an energy field.

:class:`Scene` and :class:`Potential` are the data; the JSON form is read and written by the
scene's own ``from_dict``, ``from_json`` and ``to_dict``; :mod:`ebcage.scene.collision` holds
the collision kernels (the convex tilings in the core's layout and the exact tests on them).

The JSON shape (stable; other tools read it)::

    {"name": "cup",
     "object":  {"polygon": [[x, y], ...], "holes": [[[x, y], ...], ...], "mass": 1.0},
     "gripper": {"polygons": [[[x, y], ...] | {"polygon": [[x, y], ...], "holes": [...]}, ...]},
     "potential": {"kind": "gravity", "g": 9.81}
                | {"kind": "push", "direction": [vx, vy], "force": 1.0}
                | {"kind": "none"}}

``holes`` are optional (a washer, a slotted part, a ring-shaped finger).  Optional keys written by
:mod:`ebcage.importing`: ``object.reference`` (the pose reference point when it is not the area
centroid of ``polygon``: the centroid of the original part of a simplified scene), ``original``
(the unsimplified ``object`` and ``gripper``: collision tests use it) and ``source`` (where the
geometry came from, tolerances, stable poses).  A scene file whose ``object`` or ``gripper``
is a file reference (``{"file": "part.stl", ...}``) is read by
:func:`ebcage.importing.load_scene`; :meth:`Scene.from_json` refuses it with a pointer there.

Pose convention: a pose ``(x, y, theta)`` rotates the part about its area centroid
by ``theta`` (counter-clockwise, radians) and puts the centroid at ``(x, y)``.
"""

from ._data import Scene
from ._json import OBJECT_KEYS, SCENE_KEYS
from ._potential import POTENTIAL_KEYS, G, Potential

__all__ = ["G", "Potential", "Scene", "SCENE_KEYS", "OBJECT_KEYS", "POTENTIAL_KEYS"]
