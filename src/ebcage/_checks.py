"""Argument checks shared by every public entry point, with one message style.

Each check takes the value and the name of the parameter as the user wrote it (``"samples"``,
``"--threads"``, ``"cages[2].pose"``) and returns the value converted to a plain Python type,
or raises :class:`~ebcage.errors.ParameterError` naming that parameter.  Booleans are never
accepted as numbers; NumPy scalars are.  :func:`split_key_values` reads the ``key=value,...``
option lists of library and file specs, and :func:`check_number_text` checks their numbers.
"""

from __future__ import annotations

import difflib
import math
import numbers
from typing import Any, Iterable, List, Mapping, Optional, Sequence, Tuple, Type

import numpy as np

from .errors import EbcageError, MissingExtra, ParameterError

__all__ = ["need_extra", "check_int", "check_number", "check_number_text", "check_bool", "check_choice", "check_pose",
           "check_vector", "check_instance", "check_poses", "check_keys", "did_you_mean", "split_key_values",
           "numbers_text"]


def numbers_text(values: Iterable[Any], digits: Optional[int] = None) -> str:
    """Numbers as a message prints them: ``[0.1, -0.2, 1.5708]``, never ``np.float64(...)``;
    ``digits`` significant digits, or (None) every digit of the float, to paste back.

    Examples
    --------
    >>> numbers_text(np.array([0.1, -0.2, np.pi / 2]), 5)
    '[0.1, -0.2, 1.5708]'
    >>> numbers_text((np.float64(0.25), np.int64(3)))
    '[0.25, 3]'
    """
    def one(v: Any) -> str:
        if isinstance(v, (numbers.Integral, np.integer)) and not isinstance(v, (bool, np.bool_)):
            return str(int(v))
        return repr(float(v)) if digits is None else f"{float(v):.{digits}g}"
    return "[" + ", ".join(one(v) for v in values) + "]"


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def check_int(value: Any, name: str, minimum: Optional[int] = None, maximum: Optional[int] = None,
              error: Type[EbcageError] = ParameterError) -> int:
    """An integer (Python or NumPy) in ``[minimum, maximum]``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise error(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if minimum is not None and v < minimum:
        what = {0: "non-negative", 1: "positive"}.get(minimum, f">= {minimum}")
        raise error(f"{name} must be {what}, got {v}")
    if maximum is not None and v > maximum:
        raise error(f"{name} must be at most {maximum}, got {v}")
    return v


def check_number(value: Any, name: str, *, positive: bool = False, nonnegative: bool = False,
                 minimum: Optional[float] = None, maximum: Optional[float] = None,
                 error: Type[EbcageError] = ParameterError) -> float:
    """A finite real number; ``positive`` (> 0), ``nonnegative`` (>= 0), or in [minimum, maximum]."""
    if not _is_real(value):
        raise error(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except OverflowError:
        raise error(f"{name} is too large, got {value!r}") from None
    if not math.isfinite(v):
        raise error(f"{name} must be finite, got {v}")
    if positive and not v > 0:
        raise error(f"{name} must be positive, got {v}")
    if nonnegative and not v >= 0:
        raise error(f"{name} must be non-negative, got {v}")
    if minimum is not None and v < minimum:
        raise error(f"{name} must be at least {minimum}, got {v}")
    if maximum is not None and v > maximum:
        raise error(f"{name} must be at most {maximum}, got {v}")
    return v


def check_number_text(value: Any, name: str, *, error: Type[EbcageError] = ParameterError, **limits: Any) -> float:
    """:func:`check_number` of a number written as text (``"0.12"``, from a spec or the command
    line); a value that is not a string is checked as it is.  ``limits`` are check_number's.

    Examples
    --------
    >>> check_number_text("1e-3", "scale", positive=True)
    0.001
    >>> check_number_text("wide", "opening")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: opening must be a number, got 'wide'
    """
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            raise error(f"{name} must be a number, got {value!r}") from None
        return check_number(number, name, error=error, **limits)
    return check_number(value, name, error=error, **limits)


def split_key_values(text: str, label: str, spec: Optional[str] = None,
                     noun: str = "parameter") -> List[Tuple[str, List[str]]]:
    """The items of the option list ``key=value,key=value,...`` (the part of a spec after ':'),
    in order, each as ``(key, [value, ...])``.

    A comma-separated item without ``=`` continues the previous key's value, so vectors need no
    quoting (``direction=1,0``); keys have surrounding spaces removed and ``-`` read as ``_``.
    Errors are ParameterErrors that start with ``label`` (what the spec names), call the keys
    ``noun`` s and quote ``spec`` (the whole spec, default ``text``).

    Examples
    --------
    >>> split_key_values("direction=1,0, force=2", "potential 'push'")
    [('direction', ['1', '0']), ('force', ['2'])]
    >>> split_key_values("finger-length=0.05", "gripper 'parallel-jaw'")
    [('finger_length', ['0.05'])]
    >>> split_key_values("0.12", "gripper 'g'", "g:0.12")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: gripper 'g': expected key=value after ':', got '0.12' in 'g:0.12'
    """
    spec = text if spec is None else spec
    if not text.strip():
        raise ParameterError(f"{label}: nothing after ':' in {spec!r} (expected key=value,...)")
    items: List[Tuple[str, List[str]]] = []
    for token in text.split(","):
        token = token.strip()
        if "=" in token:
            key, _, value = token.partition("=")
            key = key.strip().replace("-", "_")
            if not key:
                raise ParameterError(f"{label}: missing {noun} name before '=' in {spec!r}")
            if any(k == key for k, _ in items):
                raise ParameterError(f"{label}: {noun} {key!r} given twice")
            items.append((key, [value.strip()]))
        elif items and token:
            items[-1][1].append(token)
        else:
            raise ParameterError(f"{label}: expected key=value after ':', got {token!r} in {spec!r}")
    return items


def check_bool(value: Any, name: str, error: Type[EbcageError] = ParameterError) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise error(f"{name} must be true or false, got {value!r}")
    return bool(value)


def check_choice(value: Any, name: str, choices: Sequence[str],
                 error: Type[EbcageError] = ParameterError) -> str:
    if not isinstance(value, str) or value not in choices:
        raise error(f"{name} must be one of {', '.join(choices)}, got {value!r}{did_you_mean(value, choices)}")
    return value


def check_vector(value: Any, name: str, size: int, error: Type[EbcageError] = ParameterError) -> np.ndarray:
    """``size`` finite real numbers, as a float array."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != size \
            or not all(_is_real(v) for v in np.asarray(value, dtype=object).reshape(-1)) \
            or np.asarray(value, dtype=object).shape != (size,):
        raise error(f"{name} must be {size} numbers, got {value!r}")
    try:
        arr = np.array([float(v) for v in value], dtype=float)
    except OverflowError:
        raise error(f"{name} has a number too large, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise error(f"{name} must be finite, got {value!r}")
    return arr


#: Coordinates (and pose components) beyond this are refused: their squares would overflow in the
#: area, distance and lattice computations (scenes are scale-free below it).
MAX_COORDINATE = 1e150


def _check_magnitude(arr: np.ndarray, name: str, error: Type[EbcageError]) -> np.ndarray:
    if arr.size and not np.abs(arr).max() <= MAX_COORDINATE:
        if not np.all(np.isfinite(arr)):
            raise error(f"{name} must be finite numbers (found NaN or infinity)")
        raise error(f"{name}: a value is {np.abs(arr).max():.3g}, too large (a scene lies within {MAX_COORDINATE:g})")
    return arr


def check_pose(value: Any, name: str = "pose", error: Type[EbcageError] = ParameterError) -> np.ndarray:
    """A pose (x, y, theta): three finite numbers of at most :data:`MAX_COORDINATE`."""
    try:
        q = check_vector(value, name, 3, error)
    except EbcageError:
        raise error(f"{name} must be three finite numbers x, y, theta, got {value!r}") from None
    return _check_magnitude(q, name, error)


def did_you_mean(word: Any, choices: Iterable[str]) -> str:
    """`` (did you mean 'force'?)`` when a close match exists, else an empty string."""
    if not isinstance(word, str):
        return ""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_keys(d: Mapping[str, Any], name: str, allowed: Iterable[str], error: Type[EbcageError] = ParameterError,
               required: Tuple[str, ...] = ()) -> None:
    """Refuse keys of ``d`` outside ``allowed`` (with a did-you-mean hint) and missing ``required`` ones."""
    allowed = list(allowed)
    for key in d:
        if key not in allowed:
            raise error(f"{name}: unknown key {key!r}{did_you_mean(key, allowed)}; "
                        f"allowed: {', '.join(allowed)}")
    for key in required:
        if key not in d:
            raise error(f"{name}: missing key {key!r}")


def check_instance(value: Any, name: str, cls: type, what: str, error: Type[EbcageError] = ParameterError) -> Any:
    """``value`` if it is a ``cls`` (described as ``what``, e.g. "a Scene"), else an error naming ``name``."""
    if not isinstance(value, cls):
        raise error(f"{name} must be {what}, got {type(value).__name__}")
    return value


def check_poses(value: Any, name: str = "poses", error: Type[EbcageError] = ParameterError) -> np.ndarray:
    """Poses as a contiguous float array of shape (n, 3): one pose (3,) or rows of x, y, theta."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise error(f"{name} must be an array of poses x, y, theta (shape (n, 3)), got {type(value).__name__}") \
            from None
    if arr.ndim == 0 or arr.shape[-1] != 3 or arr.ndim > 2:
        raise error(f"{name} must have shape (n, 3) (x, y, theta), got shape {arr.shape}")
    return np.ascontiguousarray(_check_magnitude(arr, name, error).reshape(-1, 3))


def need_extra(module: str, extra: str, what: str, package: Optional[str] = None) -> Any:
    """The optional module ``module`` (imported now), or one line naming the extra to install.

    Every missing optional dependency of ebcage is reported by this one function, so the
    message is the same everywhere: ``WHAT needs PACKAGE: pip install 'ebcage[EXTRA]'``.

    Raises
    ------
    MissingExtra
        If ``module`` (or something it imports) cannot be imported.

    Examples
    --------
    >>> need_extra("json", "report", "the report").__name__
    'json'
    >>> need_extra("no_such_module_xyz", "report", "the report", package="xyz")
    Traceback (most recent call last):
    ...
    ebcage.errors.MissingExtra: the report needs xyz: pip install 'ebcage[report]'
    """
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        name = package or module.split(".")[0]
        raise MissingExtra(f"{what} needs {name}: pip install 'ebcage[{extra}]'") from None
