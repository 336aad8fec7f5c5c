"""What the trials start from: the energy ratios of a command line and the cages of a result."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Dict, List, Tuple, Union

import numpy as np

from ..errors import ParameterError, SceneError
from ..results import Result
from ..scene import Scene

__all__ = ["parse_ratios", "load_result"]

#: How a bad ratio text is named in messages (the command line says ``--energy-ratio`` instead,
#: see :func:`ebcage.cli.in_flags`).
BAD_RATIOS = "bad energy ratios"


def parse_ratios(text: str) -> List[float]:
    """Energy ratios from ``a:b:k`` (k values evenly spaced from a to b), a comma list or a
    single number.

    Examples
    --------
    >>> parse_ratios("0.25:3:6")
    [0.25, 0.8, 1.35, 1.9, 2.45, 3.0]
    >>> parse_ratios("0.5,1")
    [0.5, 1.0]
    """
    text = str(text).strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            a, b, k = float(parts[0]), float(parts[1]), int(parts[2])
            if k < 1 or (k == 1 and a != b):
                raise ParameterError(f"{BAD_RATIOS} {text!r}: k must be >= 1 (and a = b when k = 1)")
            vals = [float(v) for v in np.round(np.linspace(a, b, k), 12)]
        else:
            vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise ParameterError(f"{BAD_RATIOS} {text!r}: expected a:b:k (e.g. 0.25:3:6), "
                             "a comma list or a number") from None
    for v in vals:
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"{BAD_RATIOS} {text!r}: ratios must be positive and finite")
    return vals


def load_result(path: Union[str, Path]) -> Tuple[Scene, List[Dict[str, Any]]]:
    """The scene and the cages (dicts with ``pose``, ``energy``: float or None) of a result JSON
    written by ``ebcage synth --out``.

    Raises
    ------
    SceneError
        If the file cannot be read, is not JSON or is not an ebcage result.
    """
    result = Result.from_json(path)
    out = []
    for i, c in enumerate(result.cages):
        if not (c.energy > 0):
            raise SceneError(f"{Path(path).name}: cages[{i}].energy must be a positive number or null, "
                             f"got {c.energy!r}")
        out.append({"pose": [float(v) for v in c.pose], "energy": None if c.complete else float(c.energy)})
    return result.scene, out
