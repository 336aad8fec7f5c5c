"""ebcage: synthesis and certification of energy-bounded caging grasps for planar grippers.

EBCS-2D (Mahler et al.) over a C++/CGAL core: sample part poses in collision, bound
their penetration depth, lift them to weighted points in R^3, build the regular
triangulation and its alpha shape, filter by potential and read cages off the H2
persistence pairs.  Every reported energy is a certified lower bound on the minimum
energy that knocks the part out of the gripper.

Examples
--------
>>> import ebcage
>>> scene = ebcage.library.scenes.load("cup")
>>> result = ebcage.synthesize(scene, samples=20_000, seed=0)
>>> result.best is not None
True
"""

import importlib
from typing import Any, List

from ._version import __version__
from .errors import EbcageError, GeometryError, ParameterError, SceneError, SoundnessError

# The public names, loaded on first use (PEP 562), so that `import ebcage` and the command
# line start fast and a Ctrl-C at start-up finds the CLI's handler already in place.
_LAZY = {"Scene": "scene", "Potential": "scene", "ComplexOptions": "options", "Cage": "results",
         "PushCage": "results", "Result": "results", "CageComplex": "synthesis", "synthesize": "synthesis",
         "Analysis": "analysis", "analyze": "analysis", "escape_path": "escape",
         "synthesize_to_gap": "anytime"}

__all__ = ["Scene", "Potential", "ComplexOptions", "synthesize", "synthesize_to_gap", "analyze", "Analysis",
           "escape_path", "library",
           "CageComplex", "Result", "Cage", "PushCage", "EbcageError", "SceneError", "GeometryError",
           "ParameterError", "SoundnessError", "__version__"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    elif name == "library":
        value = importlib.import_module(".library", __name__)
    else:
        raise AttributeError(f"module 'ebcage' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> List[str]:
    return sorted(set(globals()) | set(__all__))
