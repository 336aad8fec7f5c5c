"""The design space: parametric grippers (library and user-registered) and parameter ranges.

Library grippers (:data:`ebcage.library.GRIPPERS`) carry :class:`~ebcage.library.Param`
objects with their validity bounds; a search range defaults to those bounds where both are
finite and otherwise to half to one and a half times the default, clipped to them.  Any other
parametric gripper is registered with :func:`register_gripper`: a function of keyword
parameters returning the gripper's polygons, and a range per searched parameter.  To run its
evaluations in other processes (``jobs > 1``, a Dask cluster) the function must be importable
(defined at module level in an installed or importable module).

Examples
--------
>>> r = default_ranges("parallel-jaw")
>>> r["opening"].low, r["opening"].high
(0.06, 0.18)
>>> parse_ranges("opening=0.08:0.14,finger_length=0.04:0.12")["finger_length"]
Range(low=0.04, high=0.12, step=None, log=False, integer=False)
>>> gripper_spec("parallel-jaw", {"opening": 0.1, "finger_length": 0.05})
'parallel-jaw:finger_length=0.05,opening=0.1'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .._checks import did_you_mean
from ..errors import ParameterError
from ..tolerances import TOUCHING_DISTANCE

__all__ = ["Range", "register_gripper", "registered_grippers", "gripper_function", "default_ranges",
           "parse_ranges", "build_gripper", "gripper_spec", "gap_and_opening"]

Polygons = Tuple[np.ndarray, ...]


@dataclass(frozen=True)
class Range:
    """Search interval of one parameter: ``[low, high]``, optionally on a lattice of ``step``,
    log-uniform, or integer.
    """

    low: float
    high: float
    step: Optional[float] = None
    log: bool = False
    integer: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ParameterError(f"a range needs finite low < high, got [{self.low}, {self.high}]")
        if self.log and self.low <= 0:
            raise ParameterError(f"a log range needs low > 0, got {self.low}")
        if self.step is not None and not (self.step > 0 and math.isfinite(self.step)):
            raise ParameterError(f"a range's step must be positive, got {self.step}")

    def grid(self, points: int) -> list:
        """``points`` equally spaced values (the lattice of ``step`` when it is coarser)."""
        if self.step is not None:
            vals = np.arange(self.low, self.high + 0.5 * self.step, self.step)
            if len(vals) > points:
                vals = vals[np.round(np.linspace(0, len(vals) - 1, points)).astype(int)]
        else:
            vals = np.linspace(self.low, self.high, points)
        if self.integer:
            return sorted({int(round(v)) for v in vals})
        return [float(round(v, 12)) for v in vals]


_USER: Dict[str, Tuple[Callable[..., Sequence[Any]], Dict[str, Range]]] = {}


def register_gripper(name: str, function: Callable[..., Sequence[Any]],
                     ranges: Mapping[str, Union[Range, Tuple[float, float]]]) -> None:
    """Register a parametric gripper for :func:`~ebcage.optimize.study.run_study`.

    ``function(**params)`` returns the gripper's polygons (each an (n, 2) array, metres);
    ``ranges`` gives the default search range of each parameter, as a :class:`Range` or
    ``(low, high)``.  A name of a library gripper cannot be reused.

    Examples
    --------
    >>> def slot(width=0.1, depth=0.05):
    ...     return ([[-width, -0.01], [width, -0.01], [width, 0], [-width, 0]],)
    >>> register_gripper("slot-example", slot, {"width": (0.05, 0.2)})
    >>> "slot-example" in registered_grippers()
    True
    """
    from ..library import GRIPPERS
    if not isinstance(name, str) or not name or ":" in name or "," in name:
        raise ParameterError(f"gripper name must be a non-empty string without ':' or ',', got {name!r}")
    if name in GRIPPERS:
        raise ParameterError(f"{name!r} is a library gripper; register yours under another name")
    if not callable(function):
        raise ParameterError("function must be callable: function(**params) -> polygons")
    rs = {k: v if isinstance(v, Range) else Range(float(v[0]), float(v[1])) for k, v in ranges.items()}
    _USER[name] = (function, rs)


def registered_grippers() -> list:
    """Names of the user-registered grippers."""
    return list(_USER)


def gripper_function(name: str) -> Callable[..., Sequence[Any]]:
    """The generator of a library or registered gripper."""
    from ..library import GRIPPERS
    if name in GRIPPERS:
        return GRIPPERS[name]
    if name in _USER:
        return _USER[name][0]
    from ..importing import is_file_spec
    if is_file_spec(name):  # a URDF, xacro or mesh gripper: its numeric options are the parameters
        from ..importing.file_params import FileGripper
        return FileGripper(name)
    known = list(GRIPPERS) + list(_USER)
    raise ParameterError(f"unknown gripper {name!r}; choose one of: {', '.join(known)}{did_you_mean(name, known)}")


def default_ranges(name: str) -> Dict[str, Range]:
    """Default search range of every parameter of a gripper."""
    if name in _USER:
        return dict(_USER[name][1])
    fn = gripper_function(name)
    out = {}
    # a library generator and a file gripper both list their Params (a registered one returned above)
    for p in getattr(fn, "params"):
        if p.default is None and (p.low is None or p.high is None):
            continue  # a file's option without finite bounds: give its range with --param
        if p.low is not None and p.high is not None:
            lo, hi = float(p.low), float(p.high)
        else:
            d = float(p.default)
            lo, hi = sorted((0.5 * d, 1.5 * d)) if d != 0 else (-1.0, 1.0)
            lo = lo if p.low is None else max(lo, float(p.low))
            hi = hi if p.high is None else min(hi, float(p.high))
        if p.integer:
            lo, hi = float(math.ceil(lo)), float(math.floor(hi))
        if lo < hi:
            out[p.name] = Range(round(lo, 12), round(hi, 12), integer=p.integer)
    return out


def parse_ranges(text: str) -> Dict[str, Range]:
    """``"name=low:high[:step],..."`` -> ranges (``log`` suffix ``name=low:high:log``)."""
    out: Dict[str, Range] = {}
    for item in (t.strip() for t in str(text).split(",")):
        if not item:
            continue
        key, sep, rest = item.partition("=")
        parts = rest.split(":")
        if not sep or not key.strip() or len(parts) not in (2, 3):
            raise ParameterError(f"parameter range {item!r}: expected name=low:high[:step|:log]")
        try:
            lo, hi = float(parts[0]), float(parts[1])
            log = len(parts) == 3 and parts[2].strip() == "log"
            step = float(parts[2]) if len(parts) == 3 and not log else None
        except ValueError:
            raise ParameterError(f"parameter range {item!r}: low, high and step must be numbers") from None
        name = key.strip().replace("-", "_")
        if name in out:
            raise ParameterError(f"parameter {name!r} given twice")
        out[name] = Range(lo, hi, step=step, log=log)
    if not out:
        raise ParameterError("no parameter ranges given (expected name=low:high,...)")
    return out


def build_gripper(name: str, params: Mapping[str, Any],
                  function: Optional[Callable[..., Sequence[Any]]] = None) -> Polygons:
    """The polygons of gripper ``name`` at ``params`` (validated by the generator)."""
    fn = function or gripper_function(name)
    try:
        polys = fn(**dict(params))
    except TypeError as e:
        raise ParameterError(f"gripper {name!r}: {e}") from None
    return tuple(np.asarray(p, float) for p in polys)


def gripper_spec(name: str, params: Mapping[str, Any]) -> str:
    """The library spec ``name:key=value,...`` of a design (keys sorted)."""
    from ..importing import is_file_spec
    if is_file_spec(name):
        from ..importing.file_params import with_file_param
        for k, v in sorted(params.items()):
            name = with_file_param(name, k, float(f"{float(v):.6g}"))
        return name
    items = ",".join(f"{k}={float(v):.6g}" for k, v in sorted(params.items()))
    return f"{name}:{items}" if items else name


def gap_and_opening(polygons: Sequence[np.ndarray]) -> Tuple[float, float]:
    """Smallest and largest positive distance between two of the gripper's polygons.

    The smallest is the narrowest finger gap; the largest the widest opening (for a
    parallel-jaw gripper both are the jaw opening: palm and fingers touch).  ``inf`` and 0
    when no two polygons are apart.

    Examples
    --------
    >>> from ebcage.library import parallel_jaw
    >>> [round(v, 9) for v in gap_and_opening(parallel_jaw(opening=0.1))]
    [0.1, 0.1]
    """
    import shapely
    shapes = [shapely.Polygon(p) for p in polygons]
    dist = [shapes[i].distance(shapes[j]) for i in range(len(shapes)) for j in range(i + 1, len(shapes))]
    # touching links (palm and finger, knuckle and link) are one body: no gap between them
    apart = [d for d in dist if d > TOUCHING_DISTANCE]
    return (min(apart), max(apart)) if apart else (math.inf, 0.0)
