"""The parameter registry of the library: every gripper and part generator is registered here
with its :class:`Param` list, which both validates each call and *writes* the generator's
NumPy "Parameters" docstring section, so the documentation cannot drift from the checks.

Examples
--------
>>> p = Param("opening", "gap between the finger faces", 0.0, low_open=True, default=0.12)
>>> p.limits(), p.check(0.1, "gripper 'x'")
('> 0', 0.1)
>>> print(p.doc_entry())
opening : float
    Gap between the finger faces (m), > 0; default 0.12.
"""

from __future__ import annotations

import functools
import inspect
from dataclasses import dataclass, replace
from typing import Any, Callable, Dict, List, Optional, Protocol, Tuple, TypeVar, Union, cast

import numpy as np

from .._checks import check_number
from ..errors import ParameterError

__all__ = ["Param", "Generator", "GRIPPERS", "PARTS", "SUMMARIES", "parametric", "require", "fmt"]

Polygons = Tuple[np.ndarray, ...]
Part = Tuple[np.ndarray, float]

_Out = TypeVar("_Out", covariant=True)


class Generator(Protocol[_Out]):
    """A registered generator: the function, with the :class:`Param` list it checks and its label."""

    params: Tuple["Param", ...]
    label: str
    kind: str

    def __call__(self, *args: Any, **kwargs: Any) -> _Out: ...


#: CLI name -> gripper function (each returns a tuple of polygons).
GRIPPERS: Dict[str, Generator[Polygons]] = {}
#: CLI name -> part function (each returns (polygon centred at its centroid, mass)).
PARTS: Dict[str, Generator[Part]] = {}
#: "gripper:NAME" / "part:NAME" -> one-line description.
SUMMARIES: Dict[str, str] = {}

_UNIT_WORDS = {"deg": "degrees"}
# the docstring sections a generated "Parameters" section goes in front of (numpydoc order)
_LATER_SECTIONS = ("Returns", "Yields", "Raises", "Warns", "See Also", "Notes", "References", "Examples")


def fmt(value: Any) -> str:
    """A default value as the listings show it (``0.12``, ``32``)."""
    return f"{value:g}" if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class Param:
    """A validated numeric parameter of a gripper or part generator.

    ``low``/``high`` bound the value (``low_open``/``high_open`` make the bound strict);
    ``integer`` requires an integral value; ``also`` states a bound that involves other
    parameters (checked in the generator's body, e.g. ``"< opening/2"``).  ``default`` is
    filled in from the generator's signature.
    """

    name: str
    doc: str
    low: Optional[float] = None
    high: Optional[float] = None
    low_open: bool = False
    high_open: bool = False
    integer: bool = False
    unit: str = "m"
    also: str = ""
    default: Any = None

    def range_text(self) -> str:
        """The bounds as text: ``> 0``, ``in [3, 1000]`` or ``any``."""
        lo = "" if self.low is None else f"{'>' if self.low_open else '>='} {self.low:g}"
        hi = "" if self.high is None else f"{'<' if self.high_open else '<='} {self.high:g}"
        if lo and hi:
            return (f"in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}"
                    f"{')' if self.high_open else ']'}")
        return lo or hi or "any"

    def limits(self) -> str:
        """The bounds and the cross-parameter bound, e.g. ``> 0 and < opening/2``."""
        text = self.range_text()
        if not self.also:
            return text
        return self.also if text == "any" else f"{text} and {self.also}"

    def doc_entry(self) -> str:
        """The entry of this parameter in a NumPy "Parameters" section."""
        unit = _UNIT_WORDS.get(self.unit, self.unit)
        what = self.doc[0].upper() + self.doc[1:] + (f" ({unit})" if unit else "")
        limits = self.limits()
        tail = "" if limits == "any" else f", {limits}"
        default = "" if self.default is None else f"; default {fmt(self.default)}"
        return f"{self.name} : {'int' if self.integer else 'float'}\n    {what}{tail}{default}."

    def check(self, value: Any, label: str) -> Union[int, float]:
        """The value as a float (int when ``integer``), or a ParameterError naming it."""
        name = f"{label}: {self.name}"
        v = check_number(value, name)
        if self.integer and not v.is_integer():
            raise ParameterError(f"{name} must be an integer, got {value!r}")
        bad = ((self.low is not None and (v <= self.low if self.low_open else v < self.low))
               or (self.high is not None and (v >= self.high if self.high_open else v > self.high)))
        if bad:
            shown = int(v) if self.integer else value
            raise ParameterError(f"{name} must be {self.range_text()}, got {shown}")
        return int(v) if self.integer else v


def parameters_section(params: Tuple[Param, ...]) -> str:
    """The NumPy "Parameters" section of a parameter list (empty for none)."""
    if not params:
        return ""
    return "Parameters\n----------\n" + "\n".join(p.doc_entry() for p in params) + "\n"


def with_parameters_section(doc: Optional[str], params: Tuple[Param, ...], where: str) -> str:
    """``doc`` (dedented) with the generated Parameters section in front of its Returns,
    Raises, Examples... section, or at its end.
    """
    lines = inspect.cleandoc(doc or "").splitlines()
    if any(line.strip() == "Parameters" for line in lines):  # pragma: no cover - programming error
        raise TypeError(f"{where}: its Parameters section is generated from the Param list; remove it")
    section = parameters_section(params)
    if not section:
        return "\n".join(lines)
    at = len(lines)
    for i in range(len(lines) - 1):
        if lines[i].strip() in _LATER_SECTIONS and set(lines[i + 1].strip()) == {"-"}:
            at = i
            break
    head = lines[:at]
    if head and head[-1].strip():
        head.append("")
    return "\n".join(head + section.splitlines() + [""] + lines[at:]).rstrip() + "\n"


def parametric(kind: str, name: str, summary: str, *params: Param) -> Callable[[Callable], Callable]:
    """Register a generator under ``name``, validate its keyword parameters on each call and
    write its docstring's Parameters section from ``params``.
    """
    registry = GRIPPERS if kind == "gripper" else PARTS
    label = f"{kind} {name!r}"

    def deco(fn: Callable) -> Callable:
        sig = inspect.signature(fn)
        if [p.name for p in params] != list(sig.parameters):  # pragma: no cover - programming error
            raise TypeError(f"{fn.__name__}: Param list does not match the signature")
        full = tuple(replace(p, default=sig.parameters[p.name].default) for p in params)

        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            try:
                bound = sig.bind(*args, **kwargs)
            except TypeError as e:
                raise ParameterError(f"{label}: {e}") from None
            bound.apply_defaults()
            values = {p.name: p.check(bound.arguments[p.name], label) for p in full}
            return fn(**values)

        wrapper.__doc__ = with_parameters_section(fn.__doc__, full, fn.__name__)
        for attr, value in (("params", full), ("label", label), ("kind", kind)):
            setattr(wrapper, attr, value)
        registry[name] = cast(Generator[Any], wrapper)  # now it has the Generator's attributes
        SUMMARIES[f"{kind}:{name}"] = summary
        return wrapper
    return deco


def require(ok: bool, label: str, message: str) -> None:
    """Raise ``ParameterError("label: message")`` unless ``ok`` (cross-parameter bounds)."""
    if not ok:
        raise ParameterError(f"{label}: {message}")


def param_names(fn: Callable) -> List[str]:
    """The parameter names of a registered generator."""
    return [p.name for p in fn.params]  # type: ignore[attr-defined]
