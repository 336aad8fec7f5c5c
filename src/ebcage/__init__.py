"""ebcage: synthesis and certification of energy-bounded caging grasps for planar grippers.

EBCS-2D (Mahler et al.) over a C++/CGAL core: sample part poses in collision, bound
their penetration depth, lift them to weighted points in R^3, build the regular
triangulation and its alpha shape, filter by potential and read cages off the H2
persistence pairs.  Every reported energy is a certified lower bound on the minimum
energy that knocks the part out of the gripper.

Examples
--------
>>> import ebcage
>>> scene = ebcage.scenes.load("cup")
>>> result = ebcage.synthesize(scene, samples=20_000, seed=0)
>>> result.best is not None
True
"""

__version__ = "0.1.0"

from .errors import EbcageError, GeometryError, ParameterError, SceneError  # noqa: E402
from .scene import Potential, Scene  # noqa: E402
from .synthesis import Cage, CageComplex, Result, synthesize  # noqa: E402
from .analysis import Analysis, analyze, escape_path  # noqa: E402
from . import library, scenes  # noqa: E402

__all__ = ["Scene", "Potential", "synthesize", "analyze", "Analysis", "escape_path", "library", "CageComplex", "Result", "Cage", "scenes",
           "EbcageError", "SceneError", "GeometryError", "ParameterError", "__version__"]
