"""The checked start of an escape-path search, and the answer of a planned search.

:class:`SearchStart` checks the start pose (collision-free) and says whether it is already
beyond the gripper's reach; :class:`PlannedEscape` is what the OMPL planner
(:mod:`ebcage.escape.planner`) and the route along the free slices
(:mod:`ebcage.escape.slice_route`) return.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np

from ..errors import ParameterError
from ..scene import Scene
from .certificate import SegmentCertifier
from .lattice import LatticeEscapeSearch

__all__ = ["PlannedEscape", "SearchStart"]


@dataclass(frozen=True)
class PlannedEscape:
    """Result of :func:`plan_escape` (fields as in :class:`~ebcage.escape.EscapePath`).

    ``levels`` lists ``(E, found, seconds)`` per planning attempt (``E`` the level above
    ``P(pose)``); ``method`` names the planner, e.g. ``"ompl(PRM+gaps, level bisection)"``.
    """

    found: bool
    upper: Optional[float]
    path: np.ndarray
    method: str
    seconds: float
    exit_direction: Optional[np.ndarray] = None
    evaluated: int = 0
    levels: List[Tuple[float, bool, float]] = field(default_factory=list)


class SearchStart:
    """The checked start of an escape-path search: the pose (collision-free, else a
    ParameterError naming ``caller``), its certifier, the potential's gradient and value there,
    and a lattice search of spacing ``spacing`` that says what is beyond the reach.
    """

    def __init__(self, scene: Scene, q0: np.ndarray, caller: str, spacing: float, cert: SegmentCertifier):
        if cert.depth(q0[None])[0] > 0:
            raise ParameterError(f"{caller}: the start pose {q0.tolist()} is in collision")
        self.q0, self.cert = q0, cert
        self.grad = scene.gradient()
        self.p0 = self.grad[0] * q0[0] + self.grad[1] * q0[1]
        self.search = LatticeEscapeSearch(scene, q0, spacing, spacing / scene.rho, 0.0, cert)
        self.beyond = bool(self.search.beyond(np.array(q0[0]), np.array(q0[1])))

    def beyond_result(self, t0: float) -> "PlannedEscape":
        """The answer for a start already beyond the reach: itself, at no energy."""
        return PlannedEscape(True, 0.0, self.q0[None].copy(), "start is beyond reach", time.perf_counter() - t0,
                             self.search.exit_direction(self.q0[0], self.q0[1]))
