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

from . import library
from ._version import __version__
from .analysis import Analysis, analyze
from .errors import EbcageError, GeometryError, ParameterError, SceneError, SoundnessError
from .escape import escape_path
from .options import ComplexOptions
from .results import Cage, PushCage, Result
from .scene import Potential, Scene
from .synthesis import CageComplex, synthesize

__all__ = ["Scene", "Potential", "ComplexOptions", "synthesize", "analyze", "Analysis", "escape_path", "library",
           "CageComplex", "Result", "Cage", "PushCage", "EbcageError", "SceneError", "GeometryError",
           "ParameterError", "SoundnessError", "__version__"]
