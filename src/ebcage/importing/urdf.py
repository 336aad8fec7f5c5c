"""Grippers from URDF and xacro (ROS description packages): link geometry at a joint
configuration, cut by or projected onto a grasp plane.

The gripper frame is the table frame of the docs (docs/how-to/library.md): the plane's first
axis is x, the closing direction; its second is y, palm on -y and fingers towards +y; the origin
is that of ``frame``.
Each link's geometry (``geometry=collision``, the default, or ``visual``; a link without the
chosen kind uses the other: boxes, cylinders, spheres and meshes, with their origins and scales)
is placed by forward kinematics at the configuration and then cut by the plane or projected onto
it (:mod:`.plane`); every link gives its own polygons.

Options (lengths in metres, angles in radians):

- where the files are: ``package_path=DIR;DIR`` and ``xacro_args=k:v;k:v`` (:mod:`.ros`);
- which geometry: ``plane`` (default ``xy``), ``frame=LINK`` (whose axes and origin; default the
  root link), ``cut=section|silhouette``, ``offset`` (the section's height along the normal, any
  sign; ``height`` is its older name), ``root=LINK`` (only that link and the links below it: a
  hand on an arm), ``exclude=LINK;LINK`` (links left out; ``*`` and ``?`` match; default ``*_sc``,
  the inflated self-collision links of Franka's description; ``exclude=none`` keeps all),
  ``geometry=collision|visual``;
- the configuration: ``joints=NAME:VALUE;NAME:VALUE`` or ``NAME=VALUE`` (within the joint's
  limits; mimic joints follow their leader, through chains); ``opening=W``: the distance between
  the two sides' fingers (or the two ``pads=LINK;LINK``), solved over the actuated joints not set,
  driven together, by bisection within their limits: any two-sided hand, mimic joints and
  linkages (Robotiq 2F-85) included; ``closure=C`` in [0, 1]: every actuated joint not set goes
  linearly from its open limit (0) to its closed one (1), the open one being where its finger is
  farther from the middle of the hand, for hands of three or more fingers;
- ``max_vertices`` as for every file.

A file is parsed (and its meshes loaded) once per process for each choice of the options that
do not move joints (files, plane, links, geometry): a sweep or a study over ``opening``,
``closure`` or joint values re-poses the parsed model (:func:`clear_cache`, :data:`CACHE_SIZE`).
The cached model is used only while the file, its xacro includes and its meshes keep their
size, modification time and content, and the package search's environment (a xacro file's: the
whole environment, which ``$(env NAME)`` reads) is unchanged.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = (d / "jaw.urdf").write_text('''<robot name="jaw">
...   <link name="palm"><collision><origin xyz="0 -0.06 0"/>
...     <geometry><box size="0.16 0.02 0.04"/></geometry></collision></link>
...   <link name="left"><collision><origin xyz="-0.02 0 0"/>
...     <geometry><box size="0.02 0.1 0.04"/></geometry></collision></link>
...   <link name="right"><collision><origin xyz="0.02 0 0"/>
...     <geometry><box size="0.02 0.1 0.04"/></geometry></collision></link>
...   <joint name="l" type="prismatic"><parent link="palm"/><child link="left"/><axis xyz="-1 0 0"/>
...     <limit lower="0" upper="0.05" effort="1" velocity="1"/></joint>
...   <joint name="r" type="prismatic"><parent link="palm"/><child link="right"/><axis xyz="1 0 0"/>
...     <limit lower="0" upper="0.05" effort="1" velocity="1"/><mimic joint="l"/></joint>
... </robot>''')
>>> g = gripper_from_urdf(d / "jaw.urdf", opening=0.06, offset=0.0)
>>> round(g.source["joints"]["l"], 9), len(g.shapes), g.source["cut"]
(0.02, 3, 'section')
"""

from __future__ import annotations

import copy
import fnmatch
import hashlib
import os
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .._checks import check_number_text, did_you_mean
from .._files import note_input
from ..errors import GeometryError, ParameterError
from ..tolerances import (
    AFFINE_OPENING_RTOL,
    JOINT_BISECTION_WIDTH,
    ON_AXIS_LENGTH_FLOOR,
    ON_AXIS_RTOL,
    OPENING_BRACKET_SLACK,
    OPENING_MATCH,
)
from ._options import Options, resolve_path
from ._types import PlanarGripper, Shape
from .plane import PLANE_OPTIONS, GraspPlane, grasp_plane
from .ros import PACKAGE_PATH_ENV, XACRO_SUFFIXES, PackageFinder, RobotGraph, parse_xacro_args, read_robot

__all__ = ["gripper_from_urdf", "UrdfGripper", "urdf_files", "DEFAULT_EXCLUDE", "clear_cache", "CACHE_SIZE"]

#: links left out unless ``exclude`` says otherwise: Franka's inflated self-collision capsules
DEFAULT_EXCLUDE = ("*_sc",)
#: coarse samples of the opening over the joint range before bisection (the opening of a
#: linkage need not be monotonic in the joint)
_OPENING_SAMPLES = 9
_BISECTIONS = 60


#: How many parsed robots (and, separately, posable grippers) a process keeps, least recently used first out.
CACHE_SIZE = 8
#: How many posed links' polygons a posable gripper keeps (see UrdfGripper.link_shapes).
LINK_MEMO_SIZE = 256
_CACHE_LOCK = threading.Lock()
_ROBOTS: "OrderedDict[Tuple[Any, ...], Tuple[Any, Any, List[Path]]]" = OrderedDict()
_HANDS: "OrderedDict[Tuple[Any, ...], Tuple[Any, UrdfGripper]]" = OrderedDict()
#: the environment variables the package search reads (a change is another model)
_SEARCH_ENV = (PACKAGE_PATH_ENV, "ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH")


def clear_cache() -> None:
    """Forget every parsed URDF/xacro model (the next import reads the files again)."""
    with _CACHE_LOCK:
        _ROBOTS.clear()
        _HANDS.clear()


#: files up to this size are told apart by their content too (a rewrite within the clock's tick)
_HASHED_BYTES = 8 * 2**20


def _stamps(files: Sequence[Path]) -> Optional[Tuple[Tuple[str, int, int, str], ...]]:
    """``(path, mtime_ns, size, digest)`` of each file (the digest of its bytes up to
    :data:`_HASHED_BYTES`, reading which costs far less than parsing it), or None when one cannot
    be read.
    """
    out = []
    for f in files:
        try:
            st = os.stat(f)
            digest = hashlib.blake2b(Path(f).read_bytes()).hexdigest() if st.st_size <= _HASHED_BYTES else ""
        except (OSError, ValueError):
            return None
        out.append((str(f), st.st_mtime_ns, st.st_size, digest))
    return tuple(out)


def _cached(table: "OrderedDict[Tuple[Any, ...], Any]", key: Tuple[Any, ...], files: Any) -> Any:
    """The entry at ``key`` if its files are unchanged (it becomes the most recent), else None."""
    with _CACHE_LOCK:
        entry = table.get(key)
        if entry is None:
            return None
        if _stamps(files(entry)) != entry[0]:
            del table[key]
            return None
        table.move_to_end(key)
    return entry


def _keep(table: "OrderedDict[Tuple[Any, ...], Any]", key: Tuple[Any, ...], entry: Any) -> None:
    if entry[0] is None:
        return  # a file vanished while it was read: nothing to keep
    with _CACHE_LOCK:
        table[key] = entry
        table.move_to_end(key)
        while len(table) > CACHE_SIZE:
            table.popitem(last=False)


def _robot_key(path: Path, finder: PackageFinder, xacro_args: Optional[Dict[str, str]]) -> Tuple[Any, ...]:
    # xacro's $(env NAME) and $(optenv NAME) read any variable: a xacro document is one per environment
    env = tuple(sorted(os.environ.items())) if Path(path).suffix.lower() in XACRO_SUFFIXES else \
        tuple(os.environ.get(v) for v in _SEARCH_ENV)
    return (os.path.realpath(path), tuple(sorted((xacro_args or {}).items())),
            tuple(str(d) for d in finder.package_path), env)


def _read_robot(path: Path, what: str, finder: PackageFinder, xacro_args: Optional[Dict[str, str]]
                ) -> Tuple[Any, List[Path]]:
    """:func:`~ebcage.importing.ros.read_robot`, once per file, arguments and package search."""
    key = _robot_key(path, finder, xacro_args)
    hit = _cached(_ROBOTS, key, lambda e: e[2])
    if hit is not None:
        for f in hit[2]:
            note_input(f)
        return hit[1], list(hit[2])
    robot, files = read_robot(path, what, finder, xacro_args)
    _keep(_ROBOTS, key, (_stamps(files), robot, list(files)))
    return robot, files


def _list(value: Any, label: str, key: str) -> List[str]:
    """``"a;b"`` or a JSON list -> ``["a", "b"]``."""
    if value is None:
        return []
    if isinstance(value, str):
        return [v.strip() for v in value.split(";") if v.strip()]
    if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        return list(value)
    raise ParameterError(f"{label}: {key} must be NAME;NAME or a list of names, got {value!r}")


class UrdfGripper:
    """A URDF or xacro gripper whose link footprints can be taken at any configuration.

    Parameters
    ----------
    path : Path
        The URDF or xacro file.
    what : str
        The label errors start with.
    plane : GraspPlane, optional
        Where the links are cut or projected (default: the root frame's xy, silhouette).
    package_path : sequence of path
        Folders searched first for ROS packages.
    xacro_args : dict, optional
        Arguments of a xacro file.
    geometry : {"collision", "visual"}
        Which of a link's geometries is used (a link without it uses the other).
    root, frame : str, optional
        The links kept (``root`` and below) and the frame of the plane's axes.
    exclude : sequence of str
        Link names or patterns left out.
    """

    def __init__(self, path: Path, what: str = "gripper", plane: Optional[GraspPlane] = None, *,
                 package_path: Sequence[Any] = (), xacro_args: Optional[Dict[str, str]] = None,
                 geometry: str = "collision", root: Optional[str] = None, frame: Optional[str] = None,
                 exclude: Sequence[str] = DEFAULT_EXCLUDE, load: bool = True) -> None:
        import trimesh

        from .meshes import load_mesh
        self.what = what
        self.plane = plane if plane is not None else GraspPlane("x,y", np.eye(3), "silhouette", 0.0)
        self.finder = PackageFinder(path, what, package_path)
        robot, self.files = _read_robot(path, what, self.finder, xacro_args)
        self.graph = RobotGraph(robot, what)
        links = {link.name: link for link in robot.links}
        for key, name in (("root", root), ("frame", frame)):
            if name is not None and name not in links:
                raise ParameterError(f"{what}: {key} {name!r} is not a link{did_you_mean(name, links)}; links: "
                                     f"{', '.join(list(links)[:12])}{' ...' if len(links) > 12 else ''}")
        self.base = root or self.graph.root
        self.frame = frame or self.base
        kept = self.graph.below(self.base)
        self.excluded = self._excluded(kept, exclude)
        self.links = [n for n in kept if n not in self.excluded]
        self.geometry: Dict[str, List[Any]] = {}  # link -> meshes in the link frame
        self.kind: Dict[str, str] = {}
        for name in self.links:
            link = links[name]
            items, kind = (link.collisions, "collision") if geometry == "collision" else (link.visuals, "visual")
            if not items:
                items, kind = (link.visuals, "visual") if geometry == "collision" else (link.collisions, "collision")
            meshes = []
            for item in items or []:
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
                    mp = self.finder.resolve_uri(g.mesh.filename, name)
                    if mp not in self.files:
                        self.files.append(mp)
                    if not load:
                        continue
                    m = load_mesh(mp, 1.0, f"{what} link {name!r}")
                    if g.mesh.scale is not None:
                        m.apply_scale(np.broadcast_to(np.asarray(g.mesh.scale, float), (3,)))
                else:
                    continue
                m.apply_transform(origin)
                meshes.append(m)
            if meshes:
                self.geometry[name] = meshes
                self.kind[name] = kind
        if load and not self.geometry:
            raise GeometryError(f"{what}: the URDF's links have no geometry"
                                + (f" (excluded: {', '.join(self.excluded)})" if self.excluded else ""))
        # link_shapes by (link, its transform to the frame): posing the same link again (a closure's
        # limits found once per closure value, a sweep's repeated joints) projects no mesh again;
        # shared by the copies of a cached hand, whose meshes and plane are the same
        self._link_memo: "OrderedDict[Tuple[str, bytes], List[Shape]]" = OrderedDict()
        self.joints = self.graph.joints
        # the joints that move something kept
        inside = set(kept)
        self.actuated = [j for j in self.graph.actuated if self.joints[j].parent in inside]
        self.set({})

    def _excluded(self, kept: List[str], patterns: Sequence[str]) -> List[str]:
        out: List[str] = []
        for pat in patterns:
            hits = [n for n in kept if fnmatch.fnmatchcase(n, pat)]
            if not hits and not any(c in pat for c in "*?["):
                raise ParameterError(f"{self.what}: exclude names an unknown link {pat!r}"
                                     f"{did_you_mean(pat, kept)}")
            out += [h for h in hits if h not in out]
        return out

    def limits(self, joint: str) -> Tuple[float, float]:
        """The joint's (lower, upper) limits; infinite where the URDF gives none or the joint is continuous."""
        j = self.joints[joint]
        lim = j.limit
        lo = -np.inf if lim is None or lim.lower is None else float(lim.lower)
        hi = np.inf if lim is None or lim.upper is None else float(lim.upper)
        if j.type == "continuous":
            lo, hi = -np.inf, np.inf
        return lo, hi

    def set(self, values: Dict[str, float]) -> None:
        """Set the actuated joints (others 0) and place every link by forward kinematics, in
        float64 (mimic joints: multiplier q + offset of their leader).
        """
        self.values = {j: float(values.get(j, 0.0)) for j in self.graph.actuated}
        self.poses: Dict[str, np.ndarray] = {self.graph.root: np.eye(4)}
        for link in self.graph.order[1:]:  # parents before children
            j = self.graph.parent_joint[link]
            origin = np.eye(4) if j.origin is None else np.asarray(j.origin, float)
            self.poses[link] = self.poses[j.parent] @ origin @ _motion(j.type, j.axis, self.joint_value(j.name))
        self.to_frame = np.linalg.inv(self.poses[self.frame])

    def joint_value(self, name: str) -> float:
        """The value of a joint as set: 0 for fixed joints, the leader's through its mimic rule."""
        j = self.joints[name]
        if j.type == "fixed":
            return 0.0
        if name in self.graph.leader:
            lead, mult, off = self.graph.leader[name]
            return mult * self.values.get(lead, 0.0) + off
        return self.values.get(name, 0.0)

    def link_shapes(self, link: str) -> List[Shape]:
        """The link's polygons in the plane at the current configuration (none if the section misses it)."""
        from ._types import shapes_from_shapely
        T = self.to_frame @ self.poses[link]
        key = (link, T.tobytes())
        with _CACHE_LOCK:
            hit = self._link_memo.get(key)
        if hit is not None:
            return [(s.copy(), tuple(h.copy() for h in holes)) for s, holes in hit]
        out: List[Shape] = []
        for m in self.geometry.get(link, []):
            w = m.copy()
            w.apply_transform(T)
            out += self.plane.shapes(w, f"{self.what} link {link!r}", partial=True)
        if len(out) > 1:  # one link's pieces together
            import shapely
            u = shapely.union_all([shapely.Polygon(s, h) for s, h in out])
            out = shapes_from_shapely(u, f"{self.what} link {link!r}")
        with _CACHE_LOCK:
            self._link_memo[key] = [(s.copy(), tuple(h.copy() for h in holes)) for s, holes in out]
            while len(self._link_memo) > LINK_MEMO_SIZE:
                self._link_memo.popitem(last=False)
        return out

    def fingers(self) -> List[List[str]]:
        """Links with geometry grouped under the movable joints nearest the root (one group per finger)."""
        groups: List[List[str]] = []

        def walk(link: str) -> None:
            for j in self.graph.children.get(link, []):
                if j.type == "fixed":
                    walk(j.child)
                else:
                    group = [n for n in self.graph.below(j.child) if n in self.geometry]
                    if group:
                        groups.append(group)
        walk(self.base)
        return groups

    def shapes(self) -> List[Shape]:
        """The polygons of every link kept, in the plane, at the joint values set."""
        out: List[Shape] = []
        for link in self.links:
            out += self.link_shapes(link)
        if not out:
            where = self.plane.describe()
            raise GeometryError(f"{self.what}: no link reaches the {where} (frame {self.frame!r})")
        return out

    def footprint(self, links: Sequence[str]) -> Any:
        """The union (shapely) of the links' polygons, or None when none reaches the plane."""
        import shapely
        shapes = [s for link in links for s in self.link_shapes(link)]
        return shapely.union_all([shapely.Polygon(s, h) for s, h in shapes]) if shapes else None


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


def _joint_values(hand: UrdfGripper, opts: Options, direct: Sequence[str]) -> Dict[str, float]:
    """The joints set by ``joints=NAME:VALUE;...`` and by ``NAME=VALUE`` options, checked."""
    label = opts.label
    given: List[Tuple[str, Any]] = [(k, opts.values[k]) for k in direct]
    raw = opts.values.get("joints")
    if isinstance(raw, dict):
        given += list(raw.items())
    elif raw is not None:
        for item in _list(raw, label, "joints"):
            name, sep, value = item.rpartition(":")
            if not sep or not name.strip():
                raise ParameterError(f"{label}: joints must be NAME:VALUE;NAME:VALUE, got {item!r}")
            given.append((name.strip(), value.strip()))
    values: Dict[str, float] = {}
    for name, text in given:
        if name not in hand.joints:
            raise ParameterError(f"{label}: unknown joint {name!r}{did_you_mean(name, hand.joints)}; actuated "
                                 f"joints: {', '.join(hand.actuated) or 'none'}")
        if name not in hand.graph.actuated:
            kind = "a mimic joint; set the joint it follows" if name in hand.graph.leader else "fixed"
            raise ParameterError(f"{label}: joint {name!r} is {kind}")
        if name in values:
            raise ParameterError(f"{label}: joint {name!r} given twice")
        v = check_number_text(text, f"{label}: joint {name!r}")
        lo, hi = hand.limits(name)
        if not lo <= v <= hi:
            raise ParameterError(f"{label}: joint {name!r} = {v:g} is outside its limits [{lo:g}, {hi:g}]")
        values[name] = v
    return values


def _finite_range(hand: UrdfGripper, joints: Sequence[str], label: str, what: str) -> Tuple[float, float]:
    lo = max(hand.limits(j)[0] for j in joints)
    hi = min(hand.limits(j)[1] for j in joints)
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
        raise ParameterError(f"{label}: {what} needs finite common limits on {', '.join(joints)}; "
                             "set them with joints=NAME:VALUE")
    return lo, hi


def _solve_opening(hand: UrdfGripper, values: Dict[str, float], opening: float, pads: List[str],
                   label: str) -> Tuple[float, List[str], Dict[str, Any]]:
    """The common value of the free actuated joints at which the two sides are ``opening`` apart."""
    driven = [j for j in hand.actuated if j not in values]
    if not driven:
        raise ParameterError(f"{label}: opening needs a free actuated joint; all of "
                             f"{', '.join(hand.actuated) or 'none'} are set")
    lo, hi = _finite_range(hand, driven, label, "opening")
    mid = 0.5 * (lo + hi)
    hand.set({**values, **{j: mid for j in driven}})
    if pads:
        if len(pads) != 2 or any(p not in hand.geometry for p in pads):
            raise ParameterError(f"{label}: pads must be two links with geometry, got {';'.join(pads)!r}; links: "
                                 f"{', '.join(hand.geometry)}")
        sides = [[pads[0]], [pads[1]]]
    else:
        groups = hand.fingers()
        sides = [[], []]
        for group in groups:
            fp = hand.footprint(group)
            if fp is None:
                continue
            x = fp.centroid.x
            if abs(x) <= ON_AXIS_RTOL * max(ON_AXIS_LENGTH_FLOOR, fp.length):
                raise ParameterError(f"{label}: a finger ({group[0]!r}) lies on the closing axis x = 0; opening "
                                     "needs fingers on the two sides of the plane's first axis (check plane and "
                                     "frame), or use closure / joints")
            sides[x > 0] += group
        if not sides[0] and not sides[1]:
            raise GeometryError(f"{label}: no finger reaches the {hand.plane.describe()}")
        if not sides[0] or not sides[1]:
            raise ParameterError(f"{label}: opening needs fingers on both sides of x = 0 in the plane; this URDF has "
                                 f"{len(groups)} finger(s), all on one side (check plane and frame), or use "
                                 "closure / joints")
        # the contact pads: each side's most distal links (most joints above them): a linkage's
        # knuckles come closer to each other than the pads do
        sides = [[n for n in side if _depth(hand, n) == max(_depth(hand, m) for m in side)] for side in sides]

    def gap(q: float) -> float:
        hand.set({**values, **{j: q for j in driven}})
        a, b = hand.footprint(sides[0]), hand.footprint(sides[1])
        if a is None or b is None:
            raise GeometryError(f"{label}: a side's fingers miss the {hand.plane.describe()} at "
                                f"{driven[0]} = {q:g}; choose another offset")
        return float(a.distance(b))
    qs = np.linspace(lo, hi, _OPENING_SAMPLES)
    gs = np.array([gap(q) for q in qs])
    bracket = None
    for k in range(len(qs) - 1):
        if min(gs[k], gs[k + 1]) - OPENING_BRACKET_SLACK <= opening <= max(gs[k], gs[k + 1]) + OPENING_BRACKET_SLACK:
            bracket = k
            break
    if bracket is None:
        raise ParameterError(f"{label}: opening {opening:g} m is out of reach; the fingers open from "
                             f"{gs.min():.6g} to {gs.max():.6g} m over {driven[0]} in [{lo:g}, {hi:g}]")
    a, b, fa = qs[bracket], qs[bracket + 1], gs[bracket] - opening
    span = gs[bracket + 1] - gs[bracket]
    q = a if span == 0 else a + (opening - gs[bracket]) * (b - a) / span
    # the opening is affine in q for parallel prismatic fingers: try that first, else bisect
    affine = abs(gap(q) - opening) <= AFFINE_OPENING_RTOL * opening
    for _ in range(0 if affine else _BISECTIONS):
        q = 0.5 * (a + b)
        fq = gap(q) - opening
        if abs(fq) <= OPENING_MATCH or b - a <= JOINT_BISECTION_WIDTH:
            break
        if (fq < 0) == (fa < 0):
            a, fa = q, fq
        else:
            b = q
    return q, driven, {"sides": sides, "range": [float(gs.min()), float(gs.max())]}


def _closure_values(hand: UrdfGripper, values: Dict[str, float], closure: float, label: str) -> Dict[str, Any]:
    """Each free actuated joint from its open limit (closure 0) to its closed one (1)."""
    free = [j for j in hand.actuated if j not in values]
    if not free:
        raise ParameterError(f"{label}: closure needs a free actuated joint; all of "
                             f"{', '.join(hand.actuated) or 'none'} are set")
    ranges = {j: _finite_range(hand, [j], label, "closure") for j in free}
    hand.set({**values, **{j: 0.5 * (lo + hi) for j, (lo, hi) in ranges.items()}})
    everything = hand.footprint(hand.links)
    if everything is None:
        raise GeometryError(f"{label}: no link reaches the {hand.plane.describe()}")
    middle = everything.centroid
    limits: Dict[str, List[float]] = {}
    for j, (lo, hi) in ranges.items():
        moved = [n for n in hand.links if n in hand.geometry and _moves(hand, j, n)]
        far = []
        for q in (lo, hi):
            hand.set({**values, **{k: 0.5 * (a + b) for k, (a, b) in ranges.items()}, j: q})
            fp = hand.footprint(moved)
            far.append(-np.inf if fp is None or fp.is_empty else fp.centroid.distance(middle))
        open_q, closed_q = (lo, hi) if far[0] >= far[1] else (hi, lo)
        limits[j] = [open_q, closed_q]
    for j, (open_q, closed_q) in limits.items():
        values[j] = open_q + closure * (closed_q - open_q)
    return {"closure": closure, "closure_limits": limits}


def _depth(hand: UrdfGripper, link: str) -> int:
    """How many joints are above ``link``."""
    k = 0
    while link in hand.graph.parent_joint:
        link, k = hand.graph.parent_joint[link].parent, k + 1
    return k


def _moves(hand: UrdfGripper, joint: str, link: str) -> bool:
    """True when ``joint`` (or a joint mimicking it) is on the path from the root to ``link``."""
    while link in hand.graph.parent_joint:
        j = hand.graph.parent_joint[link]
        if j.name == joint or hand.graph.leader.get(j.name, ("",))[0] == joint:
            return True
        link = j.parent
    return False


_OPTIONS = ("package_path", "xacro_args", "frame", "root", "exclude", "geometry", "opening", "closure", "joints",
            "pads", "max_vertices") + PLANE_OPTIONS


def _open(p: Path, opts: Options, load: bool = True) -> UrdfGripper:
    label = opts.label
    v = opts.values
    exclude = DEFAULT_EXCLUDE if v.get("exclude") is None else _list(v.get("exclude"), label, "exclude")
    if exclude == ["none"]:
        exclude = []
    geometry = opts.choice("geometry", ("collision", "visual"), "collision")
    plane = grasp_plane(v, label)
    opts.known += list(_OPTIONS)
    package_path = _list(v.get("package_path"), label, "package_path")
    xacro_args = parse_xacro_args(v.get("xacro_args"), label)
    root, frame = opts.text("root"), opts.text("frame")
    # the model is posed by every use (UrdfGripper.set): one parsed per file and non-joint options
    key = (_robot_key(p, PackageFinder(p, label, package_path), xacro_args), label, geometry, root, frame,
           tuple(exclude), plane.axes, plane.rotation.tobytes(), plane.cut, plane.offset, load)
    hit = _cached(_HANDS, key, lambda e: e[1].files)
    if hit is None and not load:  # the joints and files only: a loaded model has them too
        hit = _cached(_HANDS, key[:-1] + (True,), lambda e: e[1].files)
    if hit is not None:
        hand = copy.copy(hit[1])
        hand.files = list(hand.files)
        hand.set({})
        for f in hand.files:
            note_input(f)
        return hand
    hand = UrdfGripper(p, label, plane, package_path=package_path, xacro_args=xacro_args, geometry=geometry,
                       root=root, frame=frame, exclude=exclude, load=load)
    kept = copy.copy(hand)
    kept.files = list(hand.files)
    _keep(_HANDS, key, (_stamps(hand.files), kept))
    return hand


def urdf_files(path: Any, base_dir: Any = None, **options: Any) -> List[Path]:
    """Every file a URDF or xacro gripper reads: the file, the xacro includes and the meshes.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "m.stl").write_text("solid m")
    >>> _ = (d / "g.urdf").write_text('<robot name="g"><link name="a"><visual><geometry>'
    ...                               '<mesh filename="m.stl"/></geometry></visual></link></robot>')
    >>> [f.name for f in urdf_files(d / "g.urdf")]
    ['g.urdf', 'm.stl']
    """
    p = resolve_path(path, base_dir, "gripper")
    opts = Options(options, f"gripper {p.name}")
    return list(_open(p, opts, load=False).files)


def gripper_from_urdf(path: Any, base_dir: Any = None, **options: Any) -> PlanarGripper:
    """A gripper from a URDF or xacro file at a configuration (see the module docstring).

    Raises
    ------
    EbcageError
        For a missing or malformed file, a missing package or mesh, a bad plane, an unknown
        link or joint, a value outside a joint's limits, an opening the fingers cannot reach, or
        no geometry in the plane.
    """
    p = resolve_path(path, base_dir, "gripper")
    opts = Options(options, f"gripper {p.name}")
    opening = opts.number("opening", positive=True)
    closure = opts.number("closure", nonnegative=True)
    budget = opts.integer("max_vertices")
    pads = _list(options.get("pads"), opts.label, "pads")
    if closure is not None and closure > 1:
        raise ParameterError(f"{opts.label}: closure must be in [0, 1], got {closure:g}")
    if opening is not None and closure is not None:
        raise ParameterError(f"{opts.label}: give opening or closure, not both")
    if pads and opening is None:
        raise ParameterError(f"{opts.label}: pads is for opening=W")
    hand = _open(p, opts)
    direct = [k for k in options if k in hand.joints and k not in _OPTIONS]
    opts.finish(extra=direct)
    values = _joint_values(hand, opts, direct)
    record: Dict[str, Any] = {"file": str(path), "kind": "xacro" if p.suffix.lower() == ".xacro" else "urdf"}
    record.update(hand.plane.record())
    if hand.plane.cut == "section" and "height" in options and hand.plane.axes == "x,y":
        record["height"] = hand.plane.offset
    record.update({"frame": hand.frame, "root": hand.base, "geometry": options.get("geometry", "collision")})
    if hand.excluded:
        record["excluded"] = list(hand.excluded)
    if opening is not None:
        q, driven, info = _solve_opening(hand, values, opening, pads, opts.label)
        values.update({j: q for j in driven})
        record["opening"] = opening
        record["sides"] = info["sides"]
    elif closure is not None:
        record.update(_closure_values(hand, values, closure, opts.label))
    hand.set(values)
    record["joints"] = {j: hand.values[j] for j in hand.actuated}
    if budget is not None:
        record["max_vertices"] = budget
    return PlanarGripper(hand.shapes(), source=record, files=list(hand.files))

