"""A library of parametric grippers, built-in parts and potentials, and a spec language.

Grippers, parts and potentials are named by short *specs*, the form the command line
takes: ``NAME`` or ``NAME:key=value,key=value`` (a push direction takes two numbers,
``push:direction=1,0,force=2``).  :func:`compose_scene` turns three specs into a
:class:`~ebcage.scene.Scene`; :func:`list_library` describes everything available.

The package's modules: :mod:`._params` (the parameter registry, which validates every
call and writes each generator's "Parameters" docstring section), :mod:`.shapes`,
:mod:`.grippers`, :mod:`.parts`, :mod:`.specs` (the spec grammar), :mod:`.sweep`
(parameter sweeps) and :mod:`.scenes` (the built-in scenes).

Units are metres and kilograms (so energies are in joules); gripper joint angles are in
degrees.

Gripper frame
-------------
Every gripper is drawn in the same frame: its palm (or back) is on the ``-y`` side and its
fingers point towards ``+y``; ``x = 0`` is its axis of symmetry and the origin is the
nominal grasp point, roughly the middle of the region the fingers enclose.  The nominal push
direction is therefore ``+y``: under ``Potential("push", direction=(0, 1), force=F)``,
P = F y, the gripper pushes the part along +y, the part is pressed back against the palm
and fingers, and it escapes by moving forward along +y, out of the fingers' mouth.  Under
``gravity`` (P = m g y) the same frame holds the gripper palm down.

:func:`compose_scene` puts the part's area centroid at the origin (the parts are generated
centred at their centroid).  That placement only fixes the scene's reference point:
synthesis samples every pose of the part around the gripper whatever the initial
placement, which may even overlap the gripper.

Grippers
--------
Each gripper is a function returning a tuple of counter-clockwise polygons ((n, 2) arrays,
metres), with keyword parameters validated on every call (:class:`~ebcage.errors.ParameterError`):

``parallel-jaw`` (:func:`parallel_jaw`), ``zymark`` (:func:`zymark`), ``barrett``
(:func:`barrett`), ``four-disc`` (:func:`four_disc`), ``yumi`` (:func:`yumi`).

Parts
-----
Each part is a function returning ``(polygon, mass)``, the polygon centred at its area
centroid.  The MIT planar-pushing objects (Yu, Bauza, Fazeli, Rodriguez, "More than a
million ways to be pushed", IROS 2016) are generated from their published dimensions and
masses: ``rect1``-``rect3``, ``tri1``-``tri3``, ``ellip1``-``ellip3``, ``hex``.  Their masses
give an areal density of about 103 kg/m^2 (rect1: 0.8374 kg / (90 mm)^2 = 103.38 kg/m^2;
the others agree within 2 %).  The ellipses' masses are not published: they are *assumed*
to have rect1's areal density, :data:`AREAL_DENSITY`, times the exact ellipse area.  The
non-convex parts ``L``, ``T``, ``star``, ``hook`` and ``random`` take their mass from a
``density`` parameter (default :data:`AREAL_DENSITY`).

Examples
--------
>>> from ebcage import library
>>> scene = library.compose_scene("hex", "four-disc:ring_radius=0.085", "none")
>>> scene.name, len(scene.gripper), round(scene.mass, 4)
('hex in four-disc:ring_radius=0.085', 4, 0.9827)
>>> pot = library.parse_potential_spec("push:direction=0,1,friction=0.3,gripper_mass=0.5",
...                                    object_mass=1.0)
>>> round(pot.force, 6)  # 0.3 * (1.0 + 0.5) * 9.81
4.4145
"""

from __future__ import annotations

from ..geometry import regular_polygon
from ..scene import G
from . import scenes  # noqa: F401 - ebcage.library.scenes
from ._params import GRIPPERS, PARTS, Param
from .grippers import (
    YUMI_FINGER_LENGTH,
    YUMI_FINGER_WIDTH,
    YUMI_MAX_TRAVEL,
    barrett,
    four_disc,
    parallel_jaw,
    yumi,
    zymark,
)
from .parts import AREAL_DENSITY, ELLIPSE_SIDES, MIT_PARTS, hook, l_shape, mit_part, random_polygon, star, t_shape
from .shapes import ellipse, rectangle, right_triangle
from .specs import (
    compose_scene,
    gripper_names,
    list_library,
    markdown_table,
    parse_gripper_spec,
    parse_part_spec,
    parse_potential_spec,
    part_names,
    push_force,
    with_param,
)
from .sweep import SweepParam, SweepResult, parameter_sweep, parse_sweep_param

__all__ = [
    "Param", "GRIPPERS", "PARTS", "AREAL_DENSITY", "G",
    "parallel_jaw", "zymark", "barrett", "four_disc", "yumi",
    "YUMI_FINGER_WIDTH", "YUMI_FINGER_LENGTH", "YUMI_MAX_TRAVEL",
    "MIT_PARTS", "ELLIPSE_SIDES", "mit_part", "rectangle", "right_triangle", "ellipse", "regular_polygon",
    "l_shape", "t_shape", "star", "hook", "random_polygon",
    "gripper_names", "part_names", "parse_gripper_spec", "parse_part_spec",
    "parse_potential_spec", "push_force", "compose_scene", "list_library", "markdown_table", "with_param",
    "SweepParam", "SweepResult", "parse_sweep_param", "parameter_sweep",
]
