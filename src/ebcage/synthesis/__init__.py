"""EBCS-2D's stages, from a scene to energy-bounded cages ranked by energy.

Sampling poses in collision (:mod:`ebcage.synthesis.sampling`), lifting them to weighted
points (:mod:`ebcage.synthesis.lifting`), the regular triangulation and its alpha shape
(:mod:`ebcage.synthesis.complex`), and the driver that runs them with the filtration and the
persistence of the voids: :func:`synthesize` and :class:`CageComplex`
(:mod:`ebcage.synthesis.pipeline`).
"""

from .pipeline import CageComplex, synthesize

__all__ = ["CageComplex", "synthesize"]
