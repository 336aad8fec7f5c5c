"""The scene's data: :class:`Scene`, a part, a gripper and a potential, and the geometry derived
from them (see :mod:`ebcage.scene` for the JSON shape and the pose convention).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike

from .._checks import check_int, check_pose, check_poses
from ..errors import SceneError
from ..geometry import (
    area_centroid_with_holes,
    convex_pieces_with_holes,
    diameter,
    transform_polygon,
    validate_polygon_with_holes,
)
from . import collision
from ._json import read_scene_file, scene_dict, scene_fields
from ._potential import Potential, _number

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["Scene"]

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
        from ..geometry import to_shapely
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
        from ..plotting import plot_scene_preview
        return plot_scene_preview(self, path=path, ax=ax, pose=pose)

    def _repr_png_(self) -> Optional[bytes]:
        """Jupyter shows a scene as its preview figure."""
        from ..plotting import scene_png
        return scene_png(self)

    # ------------------------------------------------------------------ I/O
    @classmethod
    def from_dict(cls, d: Any) -> "Scene":
        """Build a scene from the JSON dictionary shape (see :mod:`ebcage.scene`)."""
        return cls(**scene_fields(d, cls))

    @classmethod
    def from_json(cls, path: Union[str, Path]) -> "Scene":
        """Read a scene file.

        Raises
        ------
        SceneError
            If the file cannot be read, is not valid JSON or is not a valid scene.
        """
        data = read_scene_file(path)
        p = Path(path)
        try:
            return cls.from_dict(data)
        except SceneError as e:
            raise type(e)(f"{p.name}: {e}") from None

    def to_dict(self) -> Dict[str, Any]:
        """The scene as plain JSON types: a scene file (its original and source too, when it has them)."""
        return scene_dict(self)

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
    def _packed(self) -> collision.Packed:
        """The tilings in the core's layout: exact collision and clearance tests."""
        return collision.packed(self.object_pieces, self.gripper_pieces)

    @cached_property
    def _packed_depth(self) -> collision.Packed:
        """Tilings plus large inscribed convex pieces: sharper penetration-depth bounds."""
        return collision.depth_tilings(self.local_polygon, self._own_object_pieces, self.local_holes,
                                       self.gripper, self.gripper_holes, self._own_gripper_tilings)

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
        return collision.penetration_depth(self._packed_depth, q, threads)

    def collision_free(self, poses: np.ndarray, threads: int = 0) -> np.ndarray:
        """True where the part's interior does not meet the gripper (touching is free):
        exact orientation tests on the boundaries (edges crossing, or one polygon inside the
        other), and separating-axis tests on the convex tilings where the boundaries touch.

        A simplified scene answers for its ``original`` geometry, exactly, in three steps: an
        overlap of the simplified (inner) polygons is an overlap of the originals; no overlap of
        outer approximations (which contain the originals) proves the originals apart; only the
        poses left are tested on the original tilings.
        """
        q, threads = check_poses(poses), check_int(threads, "threads", 0)
        if self.original is None:
            return collision.collision_free(self._packed, q, threads, boundaries=self._rings)
        return collision.collision_free(self._packed, q, threads, inner=self._packed_own,
                                        outer=lambda: self._packed_outer, boundaries=self._rings)

    @cached_property
    def _rings(self) -> Optional[collision.Rings]:
        """The boundaries of the exact test's polygons (the original's when simplified, placed
        as :attr:`object_pieces` are); None for a convex part, whose one piece the tilings test
        faster (:data:`~ebcage.scene.collision.BOUNDARY_TEST_MIN_PIECES`).
        """
        if len(self.object_pieces) < collision.BOUNDARY_TEST_MIN_PIECES:
            return None
        if self.original is not None:
            o, shift = self.original, self.original.centroid - self.centroid
            return collision.rings((o.local_polygon + shift, [h + shift for h in o.local_holes]),
                                   list(zip(o.gripper, o.gripper_holes)))
        return collision.rings((self.local_polygon, self.local_holes), list(zip(self.gripper, self.gripper_holes)))

    @cached_property
    def _packed_own(self) -> collision.Packed:
        """The scene's own tilings (the simplified ones when ``original`` is set)."""
        return collision.packed(self._own_object_pieces, self._own_gripper_pieces)

    @cached_property
    def _packed_outer(self) -> Optional[collision.Packed]:
        """Tilings of outer approximations of the original part and of the simplified gripper
        polygons' originals, with about as many vertices as the simplified ones
        (:func:`~ebcage.scene.collision.outer_tilings`).  None if one cannot be made (then every
        pose the inner test leaves is tested on the originals).
        """
        o = self.original
        assert o is not None, "only a simplified scene has outer approximations (see collision_free)"
        shift = o.centroid - self.centroid
        return collision.outer_tilings((o.local_polygon + shift, [h + shift for h in o.local_holes]),
                                       3 * (len(self.polygon) + sum(len(h) for h in self.holes)),
                                       list(zip(self.gripper, self.gripper_holes)),
                                       list(zip(o.gripper, o.gripper_holes)))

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
            from ..report import notebook_html
            return notebook_html(self)
        except ImportError:  # pragma: no cover - without ebcage[report]
            return None
