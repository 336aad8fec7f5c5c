"""Grippers from URDF (yourdfpy): link geometry at a joint configuration, sliced or projected.

The URDF's root link frame is the table frame: x, y on the table, z up; author the gripper in
the docs' gripper frame (docs/how-to/library.md) (palm on the -y side, fingers towards +y, the origin at the nominal
grasp point) or accept its own.  Each link's collision geometry (its visual geometry when it
has none: boxes, cylinders, spheres and meshes, with their origins and scales) is placed by
forward kinematics at the configuration, then cut by the plane z = ``height`` (option
``height``, metres) or, without it, projected onto the table; every link gives its own
polygons.

Options: a joint's name sets it (metres or radians, within its limits; mimic joints follow
their leader); ``opening`` (metres) sets the gap between the fingers instead: the movable
joints nearest the root each carry a *finger* (the links below them); with two fingers, the
actuated joints not set explicitly are driven together, by bisection over their common range,
until the distance between the two fingers' footprints is the opening.  ``max_vertices`` as
for every file.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np

from ..errors import EbcageError, GeometryError, ParameterError, SceneError
from ._options import Options, resolve_path
from ._types import PlanarGripper, Shape

__all__ = ["gripper_from_urdf", "UrdfGripper"]


def _yourdfpy():
    try:
        import yourdfpy
    except ImportError:
        raise EbcageError("reading URDF needs yourdfpy: pip install ebcage[urdf]") from None
    return yourdfpy


class UrdfGripper:
    """A URDF gripper whose link footprints can be taken at any configuration.

    Parameters
    ----------
    path : Path
        The URDF file (meshes are found relative to it; ``package://`` prefixes are dropped).
    height : float, optional
        Section height above the table (m); None projects the links.
    """

    def __init__(self, path: Path, height: Optional[float] = None, what: str = "gripper") -> None:
        yourdfpy = _yourdfpy()
        from .meshes import load_mesh
        self.what = what
        self.height = height
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.urdf = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False,
                                               build_collision_scene_graph=False, load_collision_meshes=False)
        except Exception as e:
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise SceneError(f"{what}: cannot read URDF {path.name!r}: {msg}") from None
        import trimesh
        self.base = self.urdf.base_link
        self.geometry: Dict[str, List[Any]] = {}  # link -> meshes in the link frame
        for name, link in self.urdf.link_map.items():
            items = link.collisions or link.visuals
            meshes = []
            for item in items:
                g = item.geometry
                origin = np.eye(4) if item.origin is None else np.asarray(item.origin, float)
                if g.box is not None:
                    m = trimesh.creation.box(extents=np.asarray(g.box.size, float))
                elif g.cylinder is not None:
                    m = trimesh.creation.cylinder(radius=float(g.cylinder.radius), height=float(g.cylinder.length),
                                                  sections=32)
                elif g.sphere is not None:
                    m = trimesh.creation.icosphere(subdivisions=2, radius=float(g.sphere.radius))
                elif g.mesh is not None:
                    fname = g.mesh.filename
                    for prefix in ("package://", "file://"):
                        if fname.startswith(prefix):
                            fname = fname[len(prefix):]
                    mp = Path(fname)
                    if not mp.is_absolute():
                        mp = path.parent / mp
                        if not mp.is_file():  # package://pkg/meshes/x.stl next to the URDF
                            alt = path.parent / Path(*Path(fname).parts[1:]) if len(Path(fname).parts) > 1 else mp
                            mp = alt if alt.is_file() else mp
                    if not mp.is_file():
                        raise SceneError(f"{what}: link {name!r} refers to a missing mesh {g.mesh.filename!r}")
                    m = load_mesh(mp, 1.0, f"{what} link {name!r}")
                    if g.mesh.scale is not None:
                        m.apply_scale(np.broadcast_to(np.asarray(g.mesh.scale, float), (3,)))
                else:
                    continue
                m.apply_transform(origin)
                meshes.append(m)
            if meshes:
                self.geometry[name] = meshes
        if not self.geometry:
            raise GeometryError(f"{what}: the URDF's links have no geometry")
        self.joints = self.urdf.joint_map
        self.actuated = list(self.urdf.actuated_joint_names)
        self.set({})

    def limits(self, joint: str) -> tuple:
        """The joint's (lower, upper) limits; infinite where the URDF gives none or the joint is continuous."""
        lim = self.joints[joint].limit
        lo = -np.inf if lim is None or lim.lower is None else float(lim.lower)
        hi = np.inf if lim is None or lim.upper is None else float(lim.upper)
        if self.joints[joint].type == "continuous":
            lo, hi = -np.inf, np.inf
        return lo, hi

    def set(self, values: Dict[str, float]) -> None:
        """Set the actuated joints (others 0) and place every link by forward kinematics, in
        float64 (mimic joints: multiplier q + offset of their leader).
        """
        self.values = {j: float(values.get(j, 0.0)) for j in self.actuated}
        by_child = {j.child: j for j in self.joints.values()}
        self.poses: Dict[str, np.ndarray] = {self.base: np.eye(4)}

        def pose(link: str) -> np.ndarray:
            if link not in self.poses:
                j = by_child[link]
                q = self.joint_value(j)
                origin = np.eye(4) if j.origin is None else np.asarray(j.origin, float)
                self.poses[link] = pose(j.parent) @ origin @ _motion(j.type, j.axis, q)
            return self.poses[link]
        for link in self.urdf.link_map:
            pose(link)

    def joint_value(self, j: Any) -> float:
        """The value of a joint as set: 0 for fixed joints, the leader's through its mimic rule."""
        if j.type == "fixed":
            return 0.0
        if j.mimic is not None:
            lead = self.joints[j.mimic.joint]
            mult = 1.0 if j.mimic.multiplier is None else float(j.mimic.multiplier)
            off = 0.0 if j.mimic.offset is None else float(j.mimic.offset)
            return mult * self.joint_value(lead) + off
        return self.values.get(j.name, 0.0)

    def link_shapes(self, link: str) -> List[Shape]:
        """The link's footprint: its geometry placed by forward kinematics, projected or cut at ``height``."""
        from ._types import shapes_from_shapely
        from .meshes import section, silhouette
        T = self.poses[link]
        out: List[Shape] = []
        for m in self.geometry[link]:
            w = m.copy()
            w.apply_transform(T)
            if self.height is None:
                out += silhouette(w, f"{self.what} link {link!r}")
            else:
                lo, hi = float(w.bounds[0, 2]), float(w.bounds[1, 2])
                if lo < self.height < hi:
                    out += section(w, self.height, f"{self.what} link {link!r}")
        if len(out) > 1:  # one link's pieces together
            import shapely
            u = shapely.union_all([shapely.Polygon(s, h) for s, h in out])
            out = shapes_from_shapely(u, f"{self.what} link {link!r}")
        return out

    def fingers(self) -> List[List[str]]:
        """Links grouped under the movable joints nearest the root (one group per finger)."""
        children: Dict[str, List[Any]] = {}
        for j in self.joints.values():
            children.setdefault(j.parent, []).append(j)
        groups: List[List[str]] = []

        def below(link: str) -> List[str]:
            out = [link]
            for j in children.get(link, []):
                out += below(j.child)
            return out

        def walk(link: str) -> None:
            for j in children.get(link, []):
                if j.type == "fixed":
                    walk(j.child)
                else:
                    groups.append(below(j.child))
        walk(self.base)
        return groups

    def shapes(self) -> List[Shape]:
        """The footprints of every link with geometry: the gripper's polygons at the joint values set."""
        out: List[Shape] = []
        for link in self.geometry:
            out += self.link_shapes(link)
        if not out:
            raise GeometryError(f"{self.what}: no link reaches height {self.height:g} m"
                                if self.height is not None else f"{self.what}: no link geometry")
        return out

    def gap(self, fingers: List[List[str]]) -> float:
        """The narrowest distance between the fingers' footprints (each finger a group of links, :meth:`fingers`)."""
        import shapely
        polys = []
        for group in fingers:
            shapes = [s for link in group if link in self.geometry for s in self.link_shapes(link)]
            if not shapes:
                raise GeometryError(f"{self.what}: a finger has no geometry at height {self.height}")
            polys.append(shapely.union_all([shapely.Polygon(s, h) for s, h in shapes]))
        return float(polys[0].distance(polys[1]))


def _motion(kind: str, axis: Any, q: float) -> np.ndarray:
    """The transform of a joint of type ``kind`` about/along ``axis`` at value ``q``."""
    M = np.eye(4)
    if kind == "fixed" or q == 0.0:
        return M
    a = np.array([1.0, 0.0, 0.0]) if axis is None else np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    if kind == "prismatic":
        M[:3, 3] = a * q
    elif kind in ("revolute", "continuous"):
        K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        M[:3, :3] = np.eye(3) + np.sin(q) * K + (1 - np.cos(q)) * K @ K
    else:
        raise GeometryError(f"joint type {kind!r} is not supported (fixed, prismatic, revolute, continuous)")
    return M


def gripper_from_urdf(path: Any, base_dir: Any = None, **options: Any) -> PlanarGripper:
    """A gripper from a URDF file at a configuration (see the module docstring).

    Raises
    ------
    EbcageError
        For a missing or malformed file, an unknown joint, a value outside a joint's limits,
        an opening the fingers cannot reach, or no geometry at the height.
    """
    p = resolve_path(path, base_dir, "gripper")
    opts = Options(options, f"gripper {p.name}")
    height = opts.number("height", positive=True)
    opening = opts.number("opening", positive=True)
    budget = opts.integer("max_vertices")
    hand = UrdfGripper(p, height, f"gripper {p.name}")
    values: Dict[str, float] = {}
    for key in list(options):
        if key in hand.joints:
            if key not in hand.actuated:
                kind = "a mimic joint; set the joint it follows" if hand.joints[key].mimic else "fixed"
                raise ParameterError(f"{opts.label}: joint {key!r} is {kind}")
            v = opts.number(key)
            lo, hi = hand.limits(key)
            if not lo <= v <= hi:
                raise ParameterError(f"{opts.label}: joint {key!r} = {v:g} is outside its limits [{lo:g}, {hi:g}]")
            values[key] = v
    opts.finish(extra=hand.actuated)
    record: Dict[str, Any] = {"file": str(path), "kind": "urdf", "footprint": "projection" if height is None
                              else "section"}
    if height is not None:
        record["height"] = height
    if opening is not None:
        fingers = hand.fingers()
        driven = [j for j in hand.actuated if j not in values]
        if len(fingers) != 2 or not driven:
            raise ParameterError(f"{opts.label}: opening needs two fingers on movable joints; this URDF has "
                                 f"{len(fingers)} finger(s) and {len(driven)} free actuated joint(s) "
                                 f"({', '.join(hand.actuated) or 'none'}); set the joints by name instead")
        lo = max(hand.limits(j)[0] for j in driven)
        hi = min(hand.limits(j)[1] for j in driven)
        if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
            raise ParameterError(f"{opts.label}: opening needs finite common limits on {', '.join(driven)}")

        def gap_at(q: float) -> float:
            hand.set({**values, **{j: q for j in driven}})
            return hand.gap(fingers)
        g_lo, g_hi = gap_at(lo), gap_at(hi)
        if not min(g_lo, g_hi) - 1e-12 <= opening <= max(g_lo, g_hi) + 1e-12:
            raise ParameterError(f"{opts.label}: opening {opening:g} m is out of reach; the fingers open "
                                 f"from {min(g_lo, g_hi):.6g} to {max(g_lo, g_hi):.6g} m")
        a, b, fa = lo, hi, g_lo - opening
        q = lo + (opening - g_lo) * (hi - lo) / (g_hi - g_lo) if g_hi != g_lo else lo
        # the gap is affine in q for parallel prismatic fingers: try that first, else bisect
        affine = abs(gap_at(q) - opening) <= 1e-12 * opening
        for _ in range(0 if affine else 60):
            q = 0.5 * (a + b)
            fq = gap_at(q) - opening
            if abs(fq) <= 1e-13 or b - a <= 1e-15:
                break
            if (fq < 0) == (fa < 0):
                a, fa = q, fq
            else:
                b = q
        values.update({j: q for j in driven})
        record["opening"] = opening
    hand.set(values)
    record["joints"] = dict(hand.values)
    if budget is not None:
        record["max_vertices"] = budget
    return PlanarGripper(hand.shapes(), source=record)
