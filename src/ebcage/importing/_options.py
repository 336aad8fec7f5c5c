"""File specs ``path[:key=value,...]`` and their typed options, shared by the loaders."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Dict, Iterable, Mapping, Optional, Tuple, Union, overload

from .._checks import check_choice, check_int, check_keys, check_number_text, split_key_values
from .._files import check_input_file, exists, is_file, note_input
from ..errors import ParameterError, SceneError

__all__ = ["MESH_SUFFIXES", "OUTLINE_SUFFIXES", "URDF_SUFFIXES", "FILE_SUFFIXES", "split_file_spec",
           "Options", "UNITS", "resolve_path", "spec_file"]

MESH_SUFFIXES = (".stl", ".obj", ".ply", ".glb", ".gltf", ".off")
OUTLINE_SUFFIXES = (".dxf", ".svg", ".wkt", ".geojson")
URDF_SUFFIXES = (".urdf", ".xacro")
FILE_SUFFIXES = MESH_SUFFIXES + OUTLINE_SUFFIXES + URDF_SUFFIXES

#: metres per file unit
UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254}

_SPEC = re.compile(r"^(?P<path>.*?(?:" + "|".join(re.escape(s) for s in FILE_SUFFIXES) + r"))(?::(?P<opts>.*))?$",
                   re.IGNORECASE)


def split_file_spec(spec: str) -> Optional[Tuple[str, Dict[str, str]]]:
    """``"part.stl:units=mm,stable_pose=1"`` -> ``("part.stl", {"units": "mm", "stable_pose": "1"})``;
    None when ``spec`` does not name a file of a known type (then it is a library spec).

    A value may hold commas when the following items have no ``=`` (``offset=0.01,0``).  The
    name of an existing file is a path even when it holds a colon (``a:units=mm.stl``).

    Examples
    --------
    >>> split_file_spec("my-gripper.urdf:opening=0.06,height=0.01")
    ('my-gripper.urdf', {'opening': '0.06', 'height': '0.01'})
    >>> split_file_spec("hand.urdf:offset=0.01,0, height=0.02")
    ('hand.urdf', {'offset': '0.01,0', 'height': '0.02'})
    >>> split_file_spec("parallel-jaw:opening=0.1") is None
    True
    """
    if Path(spec).suffix.lower() in FILE_SUFFIXES and is_file(spec):
        return spec, {}  # an existing file's name wins over a NAME:options reading
    m = _SPEC.match(spec.strip())
    if not m:
        return None
    path, rest = m.group("path"), m.group("opts")
    if rest is None:
        return path, {}
    items = split_key_values(rest, path, spec, noun="option")
    return path, {key: ",".join(values) for key, values in items}


def spec_file(spec: Any) -> Optional[str]:
    """The file a part, gripper or scene spec reads, or None for a library spec: an existing
    path as it is (colons included), else the path of a ``FILE[:options]`` spec, else a name
    ending in ``.json`` (a scene file).

    Examples
    --------
    >>> spec_file("part.stl:units=mm"), spec_file("./a:b.json"), spec_file("hex")
    ('part.stl', './a:b.json', None)
    """
    if not isinstance(spec, str) or not spec.strip():
        return None
    if is_file(spec) or spec.strip().lower().endswith(".json"):
        return spec.strip()
    ref = split_file_spec(spec)
    return None if ref is None else ref[0]


def resolve_path(path: Union[str, Path], base_dir: Optional[Union[str, Path]], what: str) -> Path:
    """The file ``path`` (relative to ``base_dir`` if given), which must be an existing regular
    file of reasonable size (a FIFO or device is refused, not opened); it is recorded as an input
    of the run (:func:`ebcage._files.note_input`).
    """
    p = Path(path).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    if not exists(p):
        raise SceneError(f"{what}: no such file {str(p)!r}")
    check_input_file(p, f"{what} file")
    note_input(p)
    return p


class Options:
    """Typed access to a loader's options (strings from a spec, or JSON values), with a check
    that no unknown option was given.
    """

    def __init__(self, values: Mapping[str, Any], label: str) -> None:
        self.values = dict(values)
        self.label = label
        self.known: list = []

    def _raw(self, key: str) -> Any:
        self.known.append(key)
        return self.values.get(key)

    @overload
    def number(self, key: str, default: float, *, positive: bool = ..., nonnegative: bool = ...) -> float: ...
    @overload
    def number(self, key: str, default: None = None, *, positive: bool = ...,
               nonnegative: bool = ...) -> Optional[float]: ...

    def number(self, key: str, default: Optional[float] = None, *, positive: bool = False,
               nonnegative: bool = False) -> Optional[float]:
        raw = self._raw(key)
        if raw is None:
            return default
        return check_number_text(raw, f"{self.label}: {key}", positive=positive, nonnegative=nonnegative)

    @overload
    def integer(self, key: str, default: int, minimum: int = ...) -> int: ...
    @overload
    def integer(self, key: str, default: None = None, minimum: int = ...) -> Optional[int]: ...

    def integer(self, key: str, default: Optional[int] = None, minimum: int = 0) -> Optional[int]:
        raw = self._raw(key)
        if raw is None:
            return default
        name = f"{self.label}: {key}"
        if isinstance(raw, str):
            try:
                raw = int(raw)
            except ValueError:
                raise ParameterError(f"{name} must be an integer, got {raw!r}") from None
        return check_int(raw, name, minimum=minimum)

    def choice(self, key: str, choices: Iterable[str], default: str) -> str:
        raw = self._raw(key)
        if raw is None:
            return default
        return check_choice(raw, f"{self.label}: {key}", list(choices))

    def text(self, key: str, default: Optional[str] = None) -> Optional[str]:
        raw = self._raw(key)
        if raw is None:
            return default
        if not isinstance(raw, str):
            raise ParameterError(f"{self.label}: {key} must be a string, got {raw!r}")
        return raw

    def units(self) -> float:
        """Metres per file unit (option ``units``, default ``m``)."""
        return UNITS[self.choice("units", UNITS, "m")]

    def finish(self, extra: Iterable[str] = ()) -> None:
        """Refuse options no one asked for (with a did-you-mean hint)."""
        check_keys(self.values, self.label, list(dict.fromkeys(self.known + list(extra))), ParameterError)
