"""Scenes: a polygonal part, a rigid set of gripper polygons and an energy field.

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

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property, partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike

from . import _core
from ._checks import check_choice, check_int, check_keys, check_number, check_pose, check_poses, check_vector
from .errors import SceneError
from .geometry import (
    area_centroid_with_holes,
    convex_pieces_with_holes,
    depth_pieces,
    diameter,
    pack_pieces,
    transform_polygon,
    validate_polygon_with_holes,
)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["G", "Potential", "Scene", "SCENE_KEYS"]

#: Standard gravity (m/s^2): the one value of g (gravity, and the friction rule of a push).
G = 9.81
_G = G


_number = partial(check_number, error=SceneError)  # a number in the scene: a SceneError if not


def _hole_list(value: Any, what: str) -> Tuple[Any, ...]:
    if not isinstance(value, (list, tuple)):
        raise SceneError(f"{what} must be a list of polygons")
    return tuple(value)


#: The keys of each level of the scene JSON (unknown keys are refused with a did-you-mean hint).
SCENE_KEYS = ("name", "object", "gripper", "potential", "original", "source")
OBJECT_KEYS = ("polygon", "holes", "mass", "reference")
POTENTIAL_KEYS = {"gravity": ("kind", "g"), "push": ("kind", "direction", "force", "friction", "gripper_mass", "g"),
                  "none": ("kind",)}


@dataclass(frozen=True)
class Potential:
    """A potential P(x, y) = a x + b y on the part's reference point.

    ``kind`` is ``"gravity"`` (P = m g y, y up), ``"push"`` (P = F v.(x, y): the part
    must travel forward along the push direction v against the pushing force F to
    escape) or ``"none"`` (classical caging, P = 0).  The constructor checks every field
    (as the JSON reader does) and normalises ``direction``.  A push may give ``friction``
    (mu) and ``gripper_mass`` (m_G): then F = mu (m_O + m_G) g with the part's mass m_O
    (:meth:`gradient` applies it; a :class:`Scene` sets ``force`` to it).

    Examples
    --------
    >>> Potential("push", direction=(0, 2)).direction
    (0.0, 1.0)
    >>> Potential("push", direction=(0, 1), friction=0.5, gripper_mass=0.5).gradient(3.0)  # 0.5 (3 + 0.5) 9.81
    (0.0, 17.1675)
    """

    kind: str = "none"
    g: float = _G
    direction: Tuple[float, float] = (0.0, 1.0)
    force: float = 1.0
    friction: Optional[float] = None      # mu, when the force comes from friction
    gripper_mass: Optional[float] = None  # m_G, idem

    def __post_init__(self) -> None:
        check_choice(self.kind, "potential.kind", ("gravity", "push", "none"), error=SceneError)
        set_ = object.__setattr__
        set_(self, "g", _number(self.g, "potential.g", positive=True))
        v = check_vector(self.direction, "potential.direction", 2, error=SceneError)
        vx, vy, n = float(v[0]), float(v[1]), math.hypot(*v)
        if not 0 < n < math.inf:
            raise SceneError(f"potential.direction must be a non-zero finite vector [vx, vy], got {self.direction!r}")
        # a direction already unit to rounding is kept bit for bit (normalised once, not twice)
        set_(self, "direction", (vx, vy) if abs(n - 1.0) <= 4e-16 else (vx / n, vy / n))
        set_(self, "force", _number(self.force, "potential.force", positive=True))
        if self.friction is not None:
            set_(self, "friction", _number(self.friction, "potential.friction", positive=True))
        if self.gripper_mass is not None:
            if self.friction is None:
                raise SceneError("potential.gripper_mass needs potential.friction (F = mu (m_O + m_G) g)")
            set_(self, "gripper_mass", check_number(self.gripper_mass, "potential.gripper_mass",
                                                    nonnegative=True, error=SceneError))

    def push_force(self, mass: float) -> float:
        """The pushing force F for a part of the given mass: ``force``, or mu (m_O + m_G) g."""
        if self.friction is None:
            return self.force
        return self.friction_force(self.friction, mass, self.gripper_mass or 0.0, self.g)

    def gradient(self, mass: float) -> Tuple[float, float]:
        """Coefficients (a, b) of P = a x + b y for a part of the given mass."""
        if self.kind == "gravity":
            return (0.0, mass * self.g)
        if self.kind == "push":
            force = self.push_force(mass)
            return (force * self.direction[0], force * self.direction[1])
        return (0.0, 0.0)

    def for_mass(self, mass: float) -> "Potential":
        """The potential with ``force`` set for a part of the given mass (a friction push)."""
        force = self.push_force(mass) if self.kind == "push" else self.force
        return self if force == self.force else replace(self, force=float(force))

    @staticmethod
    def friction_force(friction: float, object_mass: float, gripper_mass: float, g: float = _G) -> float:
        """Bound on the quasi-static pushing force, F = mu (m_O + m_G) g (see the push-grasps tutorial of the docs)."""
        return friction * (object_mass + gripper_mass) * g

    @classmethod
    def from_dict(cls, d: Any, object_mass: float = 1.0) -> "Potential":
        """Parse the JSON shape; a push may give ``friction`` and ``gripper_mass`` instead of
        ``force``, then F = mu (m_O + m_G) g with the part's mass ``object_mass``.
        """
        if not isinstance(d, Mapping) or not isinstance(d.get("kind"), str):
            raise SceneError('potential must be an object with a string potential.kind, e.g. {"kind": "none"}')
        kind = check_choice(d["kind"], "potential.kind", tuple(POTENTIAL_KEYS), error=SceneError)
        check_keys(d, f"potential ({kind})", POTENTIAL_KEYS[kind], error=SceneError)
        if kind == "gravity":
            return cls("gravity", g=d.get("g", _G))
        if kind == "none":
            return cls("none")
        if "direction" not in d:
            raise SceneError("potential.direction is required for a push potential")
        if "friction" in d or "gripper_mass" in d:  # Potential's own check refuses gripper_mass alone
            pot = cls("push", g=d.get("g", _G), direction=d["direction"], friction=d.get("friction"),
                      gripper_mass=d.get("gripper_mass", 0.0))
            force = pot.push_force(_number(object_mass, "object.mass", positive=True))
            if "force" in d and not math.isclose(_number(d["force"], "potential.force"), force, rel_tol=1e-9):
                raise SceneError("potential.force contradicts friction (mu (m_O + m_G) g); give one of them")
            return replace(pot, force=force)
        if "g" in d:
            raise SceneError("potential.g is only used with potential.friction (F = mu (m_O + m_G) g)")
        return cls("push", direction=d["direction"], force=d.get("force", 1.0))

    def to_dict(self) -> Dict[str, Any]:
        """The potential as the ``potential`` object of a scene file."""
        if self.kind == "gravity":
            return {"kind": "gravity", "g": self.g}
        if self.kind == "push":
            d: Dict[str, Any] = {"kind": "push", "direction": list(self.direction), "force": self.force}
            if self.friction is not None:
                d.update(friction=self.friction, gripper_mass=self.gripper_mass or 0.0, g=self.g)
            return d
        return {"kind": "none"}

    def rotated(self, angle: float) -> "Potential":
        """The same push potential with its direction turned by ``angle`` radians."""
        if self.kind != "push":
            raise SceneError("only a push potential has a direction to turn")
        angle = check_number(angle, "angle")
        c, s = math.cos(angle), math.sin(angle)
        vx, vy = self.direction
        return Potential("push", g=self.g, direction=(c * vx - s * vy, s * vx + c * vy), force=self.force,
                         friction=self.friction, gripper_mass=self.gripper_mass)


@dataclass(frozen=True, eq=False)
class Scene:
    """A part, a gripper and a potential.

    Parameters
    ----------
    polygon : array_like, shape (n, 2)
        The part's outline (simple polygon, either orientation).
    gripper : sequence of array_like
        The gripper's polygons (fingers, jaws) at their fixed positions.
    potential : Potential
        The energy field.
    mass : float
        Mass of the part (used by gravity).
    name : str
    holes : sequence of array_like
        Holes of the part (strictly inside ``polygon``, pairwise disjoint).
    gripper_holes : sequence of sequences of array_like, optional
        Holes of each gripper polygon (one sequence per polygon).
    reference : array_like, shape (2,), optional
        The pose reference point, when it is not the area centroid (a simplified part keeps
        its original's centroid).
    original : Scene, optional
        The unsimplified geometry: exact collision tests (and the convex tilings) use it, while
        the penetration-depth bounds use this scene's (simplified, inner) polygons.  Sound
        because the simplified part and gripper lie inside the original ones.
    source : dict, optional
        JSON-serialisable provenance (files, options, tolerances, stable poses).

    Examples
    --------
    >>> s = Scene.from_dict({"name": "box",
    ...     "object": {"polygon": [[0, 0], [1, 0], [1, 1], [0, 1]]},
    ...     "gripper": {"polygons": [[[-1, -1], [2, -1], [2, -0.5], [-1, -0.5]]]},
    ...     "potential": {"kind": "gravity"}})
    >>> s.centroid.tolist(), round(s.rho, 4)
    ([0.5, 0.5], 0.7071)
    """

    polygon: np.ndarray
    gripper: Tuple[np.ndarray, ...]
    potential: Potential = field(default_factory=Potential)
    mass: float = 1.0
    name: str = "scene"
    holes: Tuple[np.ndarray, ...] = ()
    gripper_holes: Tuple[Tuple[np.ndarray, ...], ...] = ()
    reference: Optional[np.ndarray] = None
    original: Optional["Scene"] = None
    source: Optional[Dict[str, Any]] = None

    def __post_init__(self) -> None:
        shell, holes = validate_polygon_with_holes(self.polygon, list(self.holes), "object.polygon")
        object.__setattr__(self, "polygon", shell)
        object.__setattr__(self, "holes", holes)
        if not isinstance(self.gripper, (list, tuple, np.ndarray)) or len(self.gripper) == 0:
            raise SceneError(f"gripper must be a non-empty sequence of polygons, got {self.gripper!r:.40}")
        gh = self.gripper_holes or [()] * len(self.gripper)  # none given (or None): no holes
        if len(gh) != len(self.gripper):
            raise SceneError(f"gripper_holes has {len(gh)} entries for {len(self.gripper)} gripper polygons")
        shapes = [validate_polygon_with_holes(p, list(h), f"gripper.polygons[{i}]")
                  for i, (p, h) in enumerate(zip(self.gripper, gh))]
        object.__setattr__(self, "gripper", tuple(s for s, _ in shapes))
        object.__setattr__(self, "gripper_holes", tuple(h for _, h in shapes))
        object.__setattr__(self, "mass", _number(self.mass, "object.mass", positive=True))
        if not isinstance(self.potential, Potential):
            raise SceneError(f"potential must be a Potential, got {type(self.potential).__name__}")
        if not isinstance(self.name, str):
            raise SceneError(f"name must be a string, got {self.name!r}")
        if self.source is not None and not isinstance(self.source, Mapping):
            raise SceneError(f"source must be a mapping (where the geometry came from) or None, got "
                             f"{type(self.source).__name__}")
        object.__setattr__(self, "potential", self.potential.for_mass(self.mass))
        if not all(math.isfinite(c) for c in self.gradient()):
            raise SceneError(f"the potential's gradient must be finite, got {self.gradient()} (object.mass "
                             f"{self.mass:g}, potential {self.potential.kind}): rescale the mass or the force")
        if self.reference is not None:
            ref = np.asarray(self.reference, float)
            if ref.shape != (2,) or not np.all(np.isfinite(ref)):
                raise SceneError("object.reference must be two finite numbers [x, y]")
            object.__setattr__(self, "reference", ref)
        if self.original is not None and not isinstance(self.original, Scene):
            raise SceneError("original must be a Scene")
        if self.original is not None:
            self._check_inside_original()
        if not (np.all(np.isfinite(self.centroid)) and math.isfinite(self.half_width ** 2)):
            raise SceneError("the scene's coordinates are too large (its extent or area overflows): rescale it")

    def _check_inside_original(self) -> None:
        """Every bound of a simplified scene assumes its own polygons lie inside the ``original``
        ones (inner approximations only add free space); refuse a scene where they do not.
        Exact: GEOS's ``covers`` is a predicate on the stored coordinates (holes included), no
        constructed geometry.
        """
        from .geometry import to_shapely
        o = self.original
        assert o is not None
        if not to_shapely(o.polygon, o.holes).covers(to_shapely(self.polygon, self.holes)):
            raise SceneError("object.polygon (with its holes) is not inside original.object: a simplified "
                             "scene's polygons must lie inside the originals, or its bounds are not sound")
        if len(o.gripper) != len(self.gripper):
            raise SceneError(f"gripper has {len(self.gripper)} polygons but original.gripper {len(o.gripper)}: "
                             "each simplified polygon must lie inside its original")
        for i, (g, gh, og, ogh) in enumerate(zip(self.gripper, self.gripper_holes, o.gripper, o.gripper_holes)):
            if not to_shapely(og, ogh).covers(to_shapely(g, gh)):
                raise SceneError(f"gripper.polygons[{i}] (with its holes) is not inside original.gripper.polygons"
                                 f"[{i}]: a simplified scene's polygons must lie inside the originals, or its "
                                 "bounds are not sound")

    def __repr__(self) -> str:
        holes = sum(len(h) for h in self.gripper_holes)
        return (f"<Scene {self.name!r}: part {len(self.polygon)} vertices"
                f"{f' + {len(self.holes)} hole(s)' if self.holes else ''}, mass {self.mass:g}; "
                f"gripper {len(self.gripper)} polygon(s){f' + {holes} hole(s)' if holes else ''}; "
                f"potential {self.potential.kind}{'; simplified' if self.original is not None else ''}>")

    def plot(self, path: Union[str, Path, None] = None, ax: Any = None, pose: Optional[ArrayLike] = None) -> "Figure":
        """Preview: the gripper, the part at its nominal pose (or ``pose``), the sampling window,
        the potential's arrow and, for a mesh part, its other stable poses.

        Writes ``path`` if given; returns the matplotlib Figure.
        """
        from .plotting import plot_scene_preview
        return plot_scene_preview(self, path=path, ax=ax, pose=pose)

    def _repr_png_(self) -> Optional[bytes]:
        """Jupyter shows a scene as its preview figure."""
        from .plotting import scene_png
        return scene_png(self)

    # ------------------------------------------------------------------ I/O
    @classmethod
    def from_dict(cls, d: Any) -> "Scene":
        """Build a scene from the JSON dictionary shape (see the module docstring)."""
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
            original = cls.from_dict({"name": name, "object": {**orig.get("object", {}), "mass": mass},
                                      "gripper": orig.get("gripper"), "potential": pot.to_dict()})
        source = d.get("source")
        if source is not None and not isinstance(source, Mapping):
            raise SceneError("source must be an object")
        return cls(polygon=obj["polygon"], gripper=tuple(shells), potential=pot, mass=mass, name=name,
                   holes=holes, gripper_holes=tuple(gholes), reference=reference, original=original,
                   source=None if source is None else dict(source))

    @classmethod
    def from_json(cls, path: Union[str, Path]) -> "Scene":
        """Read a scene file.

        Raises
        ------
        SceneError
            If the file cannot be read, is not valid JSON or is not a valid scene.
        """
        from ._files import located_sources, read_json
        data = located_sources(read_json(path, "scene file"), path)
        p = Path(path)
        try:
            return cls.from_dict(data)
        except SceneError as e:
            raise type(e)(f"{p.name}: {e}") from None

    def _geometry_dict(self) -> Dict[str, Any]:
        obj: Dict[str, Any] = {"polygon": self.polygon.tolist()}
        if self.holes:
            obj["holes"] = [h.tolist() for h in self.holes]
        polys = [{"polygon": g.tolist(), "holes": [h.tolist() for h in gh]} if gh else g.tolist()
                 for g, gh in zip(self.gripper, self.gripper_holes)]
        return {"object": obj, "gripper": {"polygons": polys}}

    def to_dict(self) -> Dict[str, Any]:
        """The scene as plain JSON types: a scene file (its original and source too, when it has them)."""
        geom = self._geometry_dict()
        geom["object"]["mass"] = self.mass
        if self.reference is not None:
            geom["object"]["reference"] = self.reference.tolist()
        d: Dict[str, Any] = {"name": self.name, **geom, "potential": self.potential.to_dict()}
        if self.original is not None:
            d["original"] = self.original._geometry_dict()
        if self.source is not None:
            d["source"] = self.source
        return d

    def with_potential(self, potential: Potential) -> "Scene":
        """The same part and gripper under another potential (a new scene; this one is unchanged)."""
        original = None if self.original is None else self.original.with_potential(potential)
        return Scene(self.polygon, self.gripper, potential, self.mass, self.name, holes=self.holes,
                     gripper_holes=self.gripper_holes, reference=self.reference, original=original,
                     source=self.source)

    # ------------------------------------------------------- derived geometry
    @cached_property
    def centroid(self) -> np.ndarray:
        """The part's reference point: its area centroid (holes removed), or ``reference``."""
        if self.reference is not None:
            return self.reference
        return area_centroid_with_holes(self.polygon, self.holes)

    @cached_property
    def local_polygon(self) -> np.ndarray:
        """Part vertices relative to the centroid (the pose's frame)."""
        return np.asarray(self.polygon - self.centroid)

    @cached_property
    def local_holes(self) -> Tuple[np.ndarray, ...]:
        """The part's holes relative to the centroid."""
        return tuple(h - self.centroid for h in self.holes)

    @cached_property
    def rho(self) -> float:
        """Largest distance from the reference point to a point of the part (to a vertex of its
        shell; of the original's shell when the scene is simplified, which bounds both).
        """
        r = float(np.hypot(*self.local_polygon.T).max())
        if self.original is not None:
            r = max(r, float(np.hypot(*(self.original.polygon - self.centroid).T).max()))
        return r

    @cached_property
    def object_diameter(self) -> float:
        """The part's diameter (largest distance between two of its vertices)."""
        return diameter(self.polygon)

    @cached_property
    def gripper_diameter(self) -> float:
        """The gripper's diameter (largest distance between two of its vertices)."""
        return diameter(np.concatenate(self.gripper))

    @cached_property
    def gripper_center(self) -> np.ndarray:
        """The centre of the gripper's bounding box."""
        pts = np.concatenate(self.gripper)
        return np.asarray((pts.min(0) + pts.max(0)) / 2.0)

    @cached_property
    def half_width(self) -> float:
        """l = diam(G) + diam(O): the sampling window is [-l, l]^2 around the gripper."""
        return self.gripper_diameter + self.object_diameter

    @cached_property
    def object_pieces(self) -> List[np.ndarray]:
        """Convex pieces tiling the part (holes excluded), relative to its reference point; of
        the original part when the scene is simplified (exact tests use the real geometry).
        """
        if self.original is not None:
            return [p + (self.original.centroid - self.centroid) for p in self.original.object_pieces]
        return self._own_object_pieces

    @cached_property
    def _own_object_pieces(self) -> List[np.ndarray]:
        return convex_pieces_with_holes(self.local_polygon, self.local_holes)

    @cached_property
    def gripper_pieces(self) -> List[np.ndarray]:
        """Convex pieces tiling the gripper polygons (of the original gripper when simplified)."""
        if self.original is not None:
            return self.original.gripper_pieces
        return self._own_gripper_pieces

    @cached_property
    def _own_gripper_tilings(self) -> List[List[np.ndarray]]:
        return [convex_pieces_with_holes(g, h) for g, h in zip(self.gripper, self.gripper_holes)]

    @cached_property
    def _own_gripper_pieces(self) -> List[np.ndarray]:
        return [p for tiling in self._own_gripper_tilings for p in tiling]

    @cached_property
    def _packed(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The tilings in the core's layout: exact collision and clearance tests."""
        return pack_pieces(self.object_pieces) + pack_pieces(self.gripper_pieces)

    @cached_property
    def _packed_depth(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Tilings plus large inscribed convex pieces: sharper penetration-depth bounds."""
        obj = depth_pieces(self.local_polygon, self._own_object_pieces, self.local_holes)
        grip = [p for g, h, tiling in zip(self.gripper, self.gripper_holes, self._own_gripper_tilings)
                for p in depth_pieces(g, tiling, h)]
        return pack_pieces(obj) + pack_pieces(grip)

    def gradient(self) -> Tuple[float, float]:
        """Coefficients (a, b) of the potential P = a x + b y of the part's centroid."""
        return self.potential.gradient(self.mass)

    def potential_at(self, poses: np.ndarray) -> np.ndarray:
        """Potential of poses (n, 3) (or lifted points): a x + b y."""
        a, b = self.gradient()
        q = np.asarray(poses, float)
        return np.asarray(a * q[..., 0] + b * q[..., 1])

    # ------------------------------------------------------------ collisions
    def penetration_depth(self, poses: np.ndarray, threads: int = 0) -> np.ndarray:
        """Lower bound on the translational penetration depth of the part at each pose.

        The maximum, over pairs of convex pieces of part and gripper, of their exact
        depth (separating axis theorem).  Zero exactly when no piece pair overlaps,
        i.e. when the part's interior does not meet the gripper.

        Examples
        --------
        >>> s = Scene.from_dict({"object": {"polygon": [[0, 0], [1, 0], [1, 1], [0, 1]]},
        ...     "gripper": {"polygons": [[[0, -1], [1, -1], [1, 0], [0, 0]]]}, "potential": {"kind": "none"}})
        >>> s.penetration_depth(np.array([[0.5, 0.25, 0.0], [0.5, 0.5, 0.0]])).tolist()
        [0.25, 0.0]
        """
        q, threads = check_poses(poses), check_int(threads, "threads", 0)
        return _core.penetration_depth(*self._packed_depth, q, threads)

    def collision_free(self, poses: np.ndarray, threads: int = 0) -> np.ndarray:
        """True where the part's interior does not meet the gripper (touching is free):
        exact separating-axis tests on the convex tilings.

        A simplified scene answers for its ``original`` geometry, exactly, in three steps: an
        overlap of the simplified (inner) polygons is an overlap of the originals; no overlap of
        outer approximations (which contain the originals) proves the originals apart; only the
        poses left are tested on the original tilings.
        """
        q, threads = check_poses(poses), check_int(threads, "threads", 0)
        if self.original is None:
            return _core.penetration_depth(*self._packed, q, threads) <= 0.0
        free = _core.penetration_depth(*self._packed_own, q, threads) <= 0.0
        idx = np.flatnonzero(free)
        if len(idx) and self._packed_outer is not None:
            idx = idx[_core.penetration_depth(*self._packed_outer, np.ascontiguousarray(q[idx]), threads) > 0.0]
        if len(idx):
            free[idx] = _core.penetration_depth(*self._packed, np.ascontiguousarray(q[idx]), threads) <= 0.0
        return free

    @cached_property
    def _packed_own(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The scene's own tilings (the simplified ones when ``original`` is set)."""
        return pack_pieces(self._own_object_pieces) + pack_pieces(self._own_gripper_pieces)

    @cached_property
    def _packed_outer(self) -> Optional[Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """Tilings of outer approximations of the original part and of the simplified gripper
        polygons' originals, with about as many vertices as the simplified ones: shapely's
        Douglas-Peucker outline grown by a mitred buffer until it covers the original (checked
        with shapely's exact predicate).  None if one cannot be made (then every pose the inner
        test leaves is tested on the originals).
        """
        import shapely

        from .geometry import to_shapely
        o = self.original
        assert o is not None, "only a simplified scene has outer approximations (see collision_free)"

        def outer(shell: np.ndarray, holes: Sequence[np.ndarray], budget: int) -> Optional[Tuple[Any, Any]]:
            region = to_shapely(shell, holes)
            size = float(np.ptp(shell, axis=0).max())
            tol = 1e-3 * size
            for _ in range(12):
                simple = region.simplify(tol, preserve_topology=True)
                if len(simple.exterior.coords) <= budget + 1 or tol > 0.2 * size:
                    break
                tol *= 1.6
            d = max(float(shapely.hausdorff_distance(simple.boundary, region.boundary, densify=0.25)), 1e-12 * size)
            for _ in range(30):
                grown = simple.buffer(d, join_style="mitre", mitre_limit=4.0)
                if grown.geom_type == "Polygon" and grown.covers(region):
                    break
                d *= 1.5
            else:
                return None
            try:
                got = validate_polygon_with_holes(np.asarray(grown.exterior.coords),
                                                  [np.asarray(r.coords) for r in grown.interiors], "outer")
            except SceneError:
                return None
            return got if to_shapely(*got).covers(region) else None  # still, after normalising

        shift = o.centroid - self.centroid
        part = outer(o.local_polygon + shift, [h + shift for h in o.local_holes],
                     3 * (len(self.polygon) + sum(len(h) for h in self.holes)))
        if part is None:
            return None
        grip: List[np.ndarray] = []
        for g, gh, og, ogh in zip(self.gripper, self.gripper_holes, o.gripper, o.gripper_holes):
            if g.shape == og.shape and np.array_equal(g, og):
                grip += convex_pieces_with_holes(og, ogh)
                continue
            approx = outer(og, ogh, 3 * (len(g) + sum(len(h) for h in gh)))
            if approx is None:
                return None
            grip += convex_pieces_with_holes(*approx)
        return pack_pieces(convex_pieces_with_holes(*part)) + pack_pieces(grip)

    def object_at(self, pose: ArrayLike) -> np.ndarray:
        """Vertices of the part's shell placed at ``pose``."""
        return transform_polygon(self.local_polygon, check_pose(pose))

    def holes_at(self, pose: ArrayLike) -> List[np.ndarray]:
        """The part's holes placed at ``pose``."""
        pose = check_pose(pose)
        return [transform_polygon(h, pose) for h in self.local_holes]

    def _repr_html_(self) -> Optional[str]:
        """Jupyter shows a scene as its interactive page (plotly); None (the plain repr) without
        the report extra.
        """
        try:
            from .report import notebook_html
            return notebook_html(self)
        except ImportError:  # pragma: no cover - without ebcage[report]
            return None
