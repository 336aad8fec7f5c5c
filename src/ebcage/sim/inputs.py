"""What the trials start from: the energy ratios of a command line and the cages of a result."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Dict, List, Tuple, Union

import numpy as np

from .._checks import check_pose
from .._files import read_json
from ..errors import ParameterError, SceneError
from ..scene import Scene

__all__ = ["parse_ratios", "load_result"]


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
                raise ParameterError(f"bad --energy-ratio {text!r}: k must be >= 1 (and a = b when k = 1)")
            vals = [float(v) for v in np.round(np.linspace(a, b, k), 12)]
        else:
            vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise ParameterError(f"bad --energy-ratio {text!r}: expected a:b:k (e.g. 0.25:3:6), "
                             "a comma list or a number") from None
    for v in vals:
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"bad --energy-ratio {text!r}: ratios must be positive and finite")
    return vals


def load_result(path: Union[str, Path]) -> Tuple[Scene, List[Dict[str, Any]]]:
    """The scene and the cages (dicts with ``pose``, ``energy``: float or None) of a result JSON
    written by ``ebcage synth --out``.

    Raises
    ------
    SceneError
        If the file cannot be read, is not JSON or is not an ebcage result.
    """
    p = Path(path)
    d = read_json(p, "result file")
    if not isinstance(d, dict) or "scene" not in d or "cages" not in d:
        raise SceneError(f"{p.name}: not an ebcage result (needs 'scene' and 'cages'; "
                         "write one with 'ebcage synth SCENE --out RESULT.json')")
    try:
        scene = Scene.from_dict(d["scene"])
    except SceneError as e:
        raise SceneError(f"{p.name}: scene: {e}") from None
    cages = d["cages"]
    if not isinstance(cages, list):
        raise SceneError(f"{p.name}: 'cages' must be a list")
    out = []
    for i, c in enumerate(cages):
        if not isinstance(c, dict) or "pose" not in c:
            raise SceneError(f"{p.name}: cages[{i}] has no 'pose'")
        try:
            pose = check_pose(c["pose"], f"cages[{i}].pose")
        except ParameterError as e:
            raise SceneError(f"{p.name}: {e}") from None
        e = c.get("energy")
        if e is not None and (isinstance(e, bool) or not isinstance(e, (int, float)) or not e > 0):
            raise SceneError(f"{p.name}: cages[{i}].energy must be a positive number or null, got {e!r}")
        out.append({"pose": [float(v) for v in pose], "energy": None if e is None else float(e)})
    return scene, out
