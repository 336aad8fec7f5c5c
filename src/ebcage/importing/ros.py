"""ROS description packages: ``package://NAME/...`` and ``$(find NAME)``, xacro expansion, and the
checks a URDF's link-joint graph must pass before any kinematics.

A package ``NAME`` is looked for, in this order, in

1. the spec option ``package_path=DIR;DIR`` (each DIR a package, a folder holding the package
   folder, or a tree searched for it);
2. the ``--package-path DIR[:DIR]`` flag of the command line (the environment variable
   ``EBCAGE_PACKAGE_PATH``, which the flag sets for its run);
3. ``ROS_PACKAGE_PATH`` (ROS 1: folders searched for a ``package.xml`` naming the package);
4. ``AMENT_PREFIX_PATH`` (ROS 2: ``PREFIX/share/NAME``);
5. the folders above the URDF: one named NAME, or one whose ``package.xml`` has ``<name>NAME</name>``.

A package found nowhere is an error naming every place searched.  ``.xacro`` files are expanded
with the ``xacro`` package (``xacro_args=k:v;k:v`` sets its arguments), whose ``$(find NAME)`` is
answered by the same search; the files it includes are recorded.

Examples
--------
>>> import tempfile, pathlib
>>> root = pathlib.Path(tempfile.mkdtemp())
>>> (root / "my_hand" / "urdf").mkdir(parents=True)
>>> _ = (root / "my_hand" / "package.xml").write_text("<package><name>my_hand</name></package>")
>>> finder = PackageFinder(root / "my_hand" / "urdf" / "hand.urdf", "gripper hand.urdf")
>>> finder.find("my_hand") == root / "my_hand"
True
"""

from __future__ import annotations

import contextlib
import functools
import io
import logging
import os
import re
import threading
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .._checks import need_extra
from .._files import check_input_file, is_dir, is_file, note_input
from ..errors import EbcageError, SceneError

__all__ = ["PACKAGE_PATH_ENV", "PackageFinder", "parse_xacro_args", "read_robot",
           "RobotGraph", "XACRO_SUFFIXES"]

#: the environment variable behind ``--package-path`` (searched after the ``package_path`` option)
PACKAGE_PATH_ENV = "EBCAGE_PACKAGE_PATH"
XACRO_SUFFIXES = (".xacro",)
#: How a missing package asks for its folder, in the API's terms (the command line says
#: ``--package-path DIR`` instead, see :func:`ebcage.cli.in_flags`).
GIVE_PACKAGE_PATH = f"give package_path=DIR or set {PACKAGE_PATH_ENV}=DIR"
#: how deep a package-path folder is searched for a package (ROS searches without a limit)
_SEARCH_DEPTH = 6
#: and how many folders at most, per package path entry
_SEARCH_FOLDERS = 20_000
#: the largest URDF/xacro/package.xml read (bytes): description files are kilobytes
_MAX_XML_BYTES = 32 * 2**20
_XACRO_LOCK = threading.Lock()


def _split_dirs(text: Optional[str], seps: str) -> List[Path]:
    if not text:
        return []
    return [Path(d).expanduser() for d in re.split(f"[{re.escape(seps)}]", text) if d.strip()]


def _package_name(folder: Path) -> Optional[str]:
    """The ``<name>`` of ``folder/package.xml``, or None."""
    xml = folder / "package.xml"
    try:
        if not xml.is_file() or xml.stat().st_size > _MAX_XML_BYTES:
            return None
        m = re.search(r"<name>\s*([^<\s]+)\s*</name>", xml.read_text(errors="replace"))
    except OSError:
        return None
    return m.group(1) if m else None


def _is_package(folder: Path, name: str) -> bool:
    return is_dir(folder) and (folder.name == name or _package_name(folder) == name)


def _search_tree(top: Path, name: str) -> Optional[Path]:
    """A package ``name`` at or below ``top`` (a folder with that name or package.xml), breadth first."""
    level, visited = [top], 0
    for _ in range(_SEARCH_DEPTH):
        nxt = []
        for d in level:
            visited += 1
            if visited > _SEARCH_FOLDERS:  # a package path such as / must not walk the whole disk
                return None
            if _is_package(d, name):
                return d
            if is_file(d / "package.xml") and d != top:
                continue  # ROS does not look inside another package
            try:
                nxt += sorted(c for c in d.iterdir() if c.is_dir() and not c.name.startswith("."))
            except OSError:
                continue
        level = nxt
        if not level:
            break
    return None


class PackageFinder:
    """Finds ROS packages for one description file (see the module docstring for the order).

    Parameters
    ----------
    source : Path
        The URDF or xacro file (its folders are the last place searched).
    what : str
        The label errors start with.
    package_path : sequence of path, optional
        The ``package_path`` option's folders (searched first).
    """

    def __init__(self, source: Path, what: str, package_path: Sequence[Any] = ()) -> None:
        self.source = Path(source)
        self.what = what
        self.package_path = [Path(p).expanduser() for p in package_path]
        self.found: Dict[str, Tuple[Path, str]] = {}

    def places(self) -> List[Tuple[str, List[Path], str]]:
        """``(label, folders, how)`` in search order; how is "tree" or "share"."""
        env = os.environ
        return [("package_path", self.package_path, "tree"),
                (PACKAGE_PATH_ENV, _split_dirs(env.get(PACKAGE_PATH_ENV), os.pathsep + ";"), "tree"),
                ("ROS_PACKAGE_PATH", _split_dirs(env.get("ROS_PACKAGE_PATH"), os.pathsep), "tree"),
                ("AMENT_PREFIX_PATH", _split_dirs(env.get("AMENT_PREFIX_PATH"), os.pathsep), "share"),
                ("folders above the URDF", [], "above")]

    def find(self, name: str) -> Path:
        """The folder of package ``name``.

        Raises
        ------
        SceneError
            When no place holds it; the message lists what was searched.
        """
        if name in self.found:
            return self.found[name][0]
        if not name or "/" in name or name in (".", ".."):
            raise SceneError(f"{self.what}: {name!r} is not a package name")
        searched = []
        here = self.source.resolve().parent
        for label, dirs, how in self.places():
            if how == "above":
                dirs = [here, *here.parents]
            for d in dirs:
                hit: Optional[Path] = None
                if how == "share":
                    hit = d / "share" / name if is_dir(d / "share" / name) else None
                elif how == "above":
                    hit = d if _is_package(d, name) else (d / name if _is_package(d / name, name) else None)
                elif is_dir(d):
                    hit = _search_tree(d, name)
                if hit is not None:
                    self.found[name] = (hit, label)
                    return hit
            shown = "unset" if not dirs else ", ".join(str(d) for d in dirs[:4]) + (" ..." if len(dirs) > 4 else "")
            if how == "above":
                shown = f"{here} and up"
            searched.append(f"{label} ({shown})")
        raise SceneError(f"{self.what}: ROS package {name!r} not found; searched {'; '.join(searched)}; "
                         f"{GIVE_PACKAGE_PATH}")

    def resolve_uri(self, uri: str, link: str) -> Path:
        """The file a mesh URI names: ``package://NAME/rest``, ``file://path`` or a path relative to
        the URDF.

        Raises
        ------
        SceneError
            For a missing package or file; the message says where it looked.
        """
        text = uri.strip()
        if text.startswith("package://"):
            name, _, rest = text[len("package://"):].partition("/")
            try:
                root = self.find(name)
            except SceneError:
                legacy = self.source.parent / rest  # package://pkg/meshes/x.stl beside the URDF
                if rest and is_file(legacy):
                    return legacy
                raise
            p = root / rest
            if not is_file(p):
                raise SceneError(f"{self.what}: link {link!r} refers to a missing mesh {uri!r}: package {name!r} is "
                                 f"{root} (from {self.found[name][1]}), which has no {rest!r}")
            return p
        if text.startswith("file://"):
            text = text[len("file://"):]
        p = Path(text).expanduser()
        if not p.is_absolute():
            p = self.source.parent / p
        if not is_file(p):
            raise SceneError(f"{self.what}: link {link!r} refers to a missing mesh {uri!r} (looked for {p})")
        return p


def parse_xacro_args(text: Any, label: str) -> Dict[str, str]:
    """``"k:v;k:v"`` (or a mapping) -> ``{"k": "v", ...}``.

    Examples
    --------
    >>> parse_xacro_args("ns:panda;safety_distance:0.03", "hand")
    {'ns': 'panda', 'safety_distance': '0.03'}
    """
    if text is None:
        return {}
    if isinstance(text, dict):
        return {str(k): str(v) for k, v in text.items()}
    if not isinstance(text, str):
        raise SceneError(f"{label}: xacro_args must be k:v;k:v, got {text!r}")
    out: Dict[str, str] = {}
    for item in text.split(";"):
        if not item.strip():
            continue
        key, sep, value = item.partition(":")
        if not sep or not key.strip():
            raise SceneError(f"{label}: xacro_args must be k:v;k:v, got {item.strip()!r} in {text!r}")
        out[key.strip()] = value.strip()
    return out


@contextlib.contextmanager
def _quiet():
    """Nothing the XML libraries say reaches the terminal: their messages become the one error line."""
    sink = io.StringIO()
    loggers = [logging.getLogger(n) for n in ("yourdfpy", "yourdfpy.urdf", "trimesh")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        with contextlib.redirect_stderr(sink), contextlib.redirect_stdout(sink):
            yield sink
    finally:
        for lg, lv in zip(loggers, levels):
            lg.setLevel(lv)


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return text.splitlines()[0] if text else type(e).__name__


def _expand_xacro(path: Path, args: Dict[str, str], finder: PackageFinder) -> Tuple[bytes, List[Path]]:
    """The URDF a xacro file expands to, and the files it included."""
    xacro = need_extra("xacro", "urdf", "reading xacro files")
    from xacro import substitution_args
    failures: List[EbcageError] = []

    def find(pkg: str) -> str:
        try:
            return str(finder.find(pkg))
        except EbcageError as e:
            failures.append(e)
            raise
    # xacro's $(find) asks ament (ROS 2) through this module function; answer it ourselves, and
    # put the original back afterwards (one expansion at a time: the xacro module keeps globals)
    with _XACRO_LOCK:
        saved = substitution_args._eval_find, substitution_args._eval_dict.get("find")
        substitution_args._eval_find = find
        substitution_args._eval_dict["find"] = find
        # every file xacro opens (includes, $(load_yaml)) through the module's name `open`: a
        # regular file of a description's size, as for meshes (a FIFO or a device would block)
        saved_open = xacro.__dict__.get("open")
        xacro.open = functools.partial(_open_description, finder.what)
        try:
            with _quiet() as said:
                doc = xacro.process_file(str(path), mappings=dict(args))
                text = doc.toxml(encoding="utf-8")
                includes = [Path(f) for f in getattr(xacro, "all_includes", [])]
        except EbcageError:
            raise
        except BaseException as e:  # xacro raises its own and Python's (NameError, XacroException, ...)
            if failures:
                raise failures[0] from None
            if isinstance(e, (KeyboardInterrupt, MemoryError)):
                raise
            msg = _first_line(e)
            if msg in ("SystemExit", "1", "2") or isinstance(e, SystemExit):
                msg = said.getvalue().strip().splitlines()[0] if said.getvalue().strip() else msg
            raise SceneError(f"{finder.what}: cannot expand xacro {path.name!r}: {msg}") from None
        finally:
            substitution_args._eval_find, substitution_args._eval_dict["find"] = saved[0], saved[1]
            if saved_open is None:
                del xacro.open
            else:  # pragma: no cover - a xacro with an open of its own
                xacro.open = saved_open
    return text, includes


def _open_description(what: str, file: Any, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
    """``open`` for xacro: a file it reads must be a regular file of at most :data:`_MAX_XML_BYTES`."""
    if "r" in mode:
        p = check_input_file(file, f"{what}: xacro include")
        if p.stat().st_size > _MAX_XML_BYTES:
            raise SceneError(f"{what}: xacro include {p.name!r} is {p.stat().st_size / 2**20:.0f} MB, too large for "
                             f"a description file (at most {_MAX_XML_BYTES // 2**20} MB)")
    return open(file, mode, *args, **kwargs)


def read_robot(path: Path, what: str, finder: PackageFinder, xacro_args: Optional[Dict[str, str]] = None
               ) -> Tuple[Any, List[Path]]:
    """The parsed ``yourdfpy`` robot of a URDF or xacro file, and the files read for it.

    Raises
    ------
    SceneError
        For a file that is not well-formed URDF (one line, whatever the XML parser said).
    """
    yourdfpy = need_extra("yourdfpy", "urdf", "reading URDF files")
    from lxml import etree
    files = [path]
    if not is_file(path):
        raise SceneError(f"{what}: no such file {str(path)!r}")
    if path.stat().st_size > _MAX_XML_BYTES:
        raise SceneError(f"{what}: {path.name!r} is {path.stat().st_size / 2**20:.0f} MB, too large for a "
                         f"description file (at most {_MAX_XML_BYTES // 2**20} MB)")
    if path.suffix.lower() in XACRO_SUFFIXES:
        data, includes = _expand_xacro(path, xacro_args or {}, finder)
        files += [f for f in includes if f not in files]
        for f in includes:
            note_input(f)
    else:
        if xacro_args:
            raise SceneError(f"{what}: xacro_args apply to .xacro files only")
        data = path.read_bytes()
    try:
        with _quiet():
            root = _parse_xml(etree, data)
            etree.strip_tags(root, etree.Comment)
            if root.tag != "robot":
                raise SceneError(f"the root element is <{root.tag}>, not <robot>")
            robot = yourdfpy.URDF._parse_robot(xml_element=root)
    except SceneError as e:
        raise SceneError(f"{what}: cannot read URDF {path.name!r}: {e}") from None
    except Exception as e:  # lxml and yourdfpy raise many kinds on malformed files
        raise SceneError(f"{what}: cannot read URDF {path.name!r}: {_first_line(e)}") from None
    return robot, files


def _parse_xml(etree: Any, data: bytes) -> Any:
    """The root element; elements under an undeclared namespace prefix (``<drake:...>``, which
    simulators add) are dropped rather than refused, as ROS's own parser ignores them.
    """
    options = dict(remove_blank_text=True, resolve_entities=False, no_network=True)
    try:
        return etree.fromstring(data, parser=etree.XMLParser(**options))
    except etree.XMLSyntaxError as e:
        if "Namespace prefix" not in str(e):
            raise
    root = etree.fromstring(data, parser=etree.XMLParser(recover=True, **options))
    for elem in list(root.iter()):
        if isinstance(elem.tag, str) and ":" in elem.tag and not elem.tag.startswith("{"):
            elem.getparent().remove(elem)
    return root


class RobotGraph:
    """The checked tree of a URDF: its root link, each link's parent joint, and the joints each
    mimic joint follows (resolved to an actuated leader).
    """

    def __init__(self, robot: Any, what: str) -> None:
        self.what = what
        links = [link.name for link in robot.links]
        seen: Dict[str, int] = {}
        for n in links:
            seen[n] = seen.get(n, 0) + 1
        twice = sorted(n for n, c in seen.items() if c > 1)
        if twice:
            raise SceneError(f"{what}: link {twice[0]!r} is defined twice")
        if not links:
            raise SceneError(f"{what}: the URDF has no links")
        names = set(links)
        self.joints: Dict[str, Any] = {}
        self.parent_joint: Dict[str, Any] = {}
        for j in robot.joints:
            if j.name in self.joints:
                raise SceneError(f"{what}: joint {j.name!r} is defined twice")
            self.joints[j.name] = j
            for role, link in (("parent", j.parent), ("child", j.child)):
                if link not in names:
                    raise SceneError(f"{what}: joint {j.name!r} names a missing {role} link {link!r}")
            if j.child in self.parent_joint:
                raise SceneError(f"{what}: link {j.child!r} is the child of two joints "
                                 f"({self.parent_joint[j.child].name!r} and {j.name!r}); a URDF is a tree")
            self.parent_joint[j.child] = j
        roots = [n for n in links if n not in self.parent_joint]
        if not roots:
            raise SceneError(f"{what}: the joints form a cycle (every link has a parent joint)")
        if len(roots) > 1:
            shown = ", ".join(repr(r) for r in roots[:4]) + (" ..." if len(roots) > 4 else "")
            raise SceneError(f"{what}: the URDF has {len(roots)} root links ({shown}); it must be one tree "
                             "(join them with fixed joints)")
        self.root = roots[0]
        self.children: Dict[str, List[Any]] = {}
        for j in self.joints.values():
            self.children.setdefault(j.parent, []).append(j)
        reached, stack = {self.root}, [self.root]
        while stack:
            for j in self.children.get(stack.pop(), []):
                if j.child not in reached:
                    reached.add(j.child)
                    stack.append(j.child)
        if len(reached) != len(links):
            cut = sorted(names - reached)
            raise SceneError(f"{what}: the joints form a cycle through link {cut[0]!r} (not reachable from the "
                             f"root {self.root!r})")
        self.order = self._order()
        for j in self.joints.values():
            self._check_kind(j)
        self.leader: Dict[str, Tuple[str, float, float]] = {}
        for j in self.joints.values():
            if j.type != "fixed" and j.mimic is not None:
                self.leader[j.name] = self._lead(j)
        self.actuated = [j.name for j in self.joints.values() if j.type != "fixed" and j.mimic is None]

    def _check_kind(self, j: Any) -> None:
        """Refuse a joint type the kinematics cannot move, or an axis that is no direction."""
        if j.type not in ("fixed", "prismatic", "revolute", "continuous"):
            raise SceneError(f"{self.what}: joint {j.name!r} has type {j.type!r}; supported: fixed, prismatic, "
                             "revolute, continuous")
        axis = None if j.axis is None else np.asarray(j.axis, float)
        if j.type != "fixed" and axis is not None and not (np.all(np.isfinite(axis)) and np.any(axis != 0)):
            raise SceneError(f"{self.what}: joint {j.name!r} has the axis {axis.tolist()}, not a direction")

    def _order(self) -> List[str]:
        out, stack = [], [self.root]
        while stack:
            link = stack.pop()
            out.append(link)
            stack += [j.child for j in reversed(self.children.get(link, []))]
        return out

    def _lead(self, j: Any) -> Tuple[str, float, float]:
        """``(actuated joint, multiplier, offset)`` a mimic joint follows, through chains of mimics."""
        mult, off, path = 1.0, 0.0, [j.name]
        while j.mimic is not None and j.type != "fixed":
            lead = j.mimic.joint
            if lead not in self.joints:
                raise SceneError(f"{self.what}: joint {j.name!r} mimics {lead!r}, which does not exist")
            m = 1.0 if j.mimic.multiplier is None else float(j.mimic.multiplier)
            o = 0.0 if j.mimic.offset is None else float(j.mimic.offset)
            off, mult = mult * o + off, mult * m  # q = mult (m q_lead + o) + off
            if lead in path:
                raise SceneError(f"{self.what}: the mimic joints form a cycle ({' -> '.join(path + [lead])})")
            path.append(lead)
            j = self.joints[lead]
        if j.type == "fixed":
            raise SceneError(f"{self.what}: joint {path[0]!r} mimics the fixed joint {j.name!r}")
        return j.name, mult, off

    def below(self, link: str) -> List[str]:
        """``link`` and every link under it."""
        out, stack = [], [link]
        while stack:
            n = stack.pop()
            out.append(n)
            stack += [j.child for j in self.children.get(n, [])]
        return out
