"""H2 persistence of a decreasing filtration: the voids' pairs, and the cages read off them.

The union-find on a dual graph (nodes at their filtration values, joined by edges at theirs)
runs in the compiled core (``_core.void_persistence``), over the sampled complex's dual graph
(:func:`ebcage.synthesis.filtration.void_pairs`) and over the exact slices' graph
(:class:`ebcage.slices.SliceGraph`).  Both read their pairs into :class:`VoidPairs` and their
cages off them with :func:`extract`: one reading of the voids for the two certificates.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from . import _core

__all__ = ["VoidPairs", "extract"]


@dataclass
class VoidPairs:
    """H2 persistence pairs of the decreasing filtration.

    ``birth`` is the value of the triangle that closes the void (+inf: born in A, a
    complete cage), ``death`` the value of the tetrahedron that fills it; ``node`` is
    that tetrahedron's node, ``edge`` the closing edge (-1 for complete cages) and
    ``best`` the node of the void with the lowest-potential collision-free centroid
    (-1: none).  ``escape_level[v]`` is the level at which node v first joins the outside.
    """

    birth: np.ndarray
    death: np.ndarray
    node: np.ndarray
    edge: np.ndarray
    best: np.ndarray
    escape_level: np.ndarray
    parent: Optional[np.ndarray] = None       # merge forest per node (see _core.Persistence)
    merge_level: Optional[np.ndarray] = None

    @classmethod
    def from_core(cls, out: "_core.Persistence") -> "VoidPairs":
        """The arrays of the core's union-find (:func:`_core.void_persistence`)."""
        return cls(birth=out.birth, death=out.death, node=out.node, edge=out.edge, best=out.best,
                   escape_level=out.escape_level, parent=out.parent, merge_level=out.merge_level)

    @property
    def persistence(self) -> np.ndarray:
        """Birth minus death of each pair."""
        return self.birth - self.death

    @property
    def complete(self) -> np.ndarray:
        """Which pairs never close: voids born inside the alpha shape (complete cages)."""
        return np.isinf(self.birth)

    def __len__(self) -> int:
        return len(self.birth)


def extract(pairs: VoidPairs, points: np.ndarray, gradient: Tuple[float, float],
            threshold: float) -> Tuple[np.ndarray, np.ndarray]:
    """Pairs to report and their energies, highest first, one per cage pose.

    Every void is examined: the core already found, for each, the lowest-potential
    collision-free node point (tetrahedron centroid or witness) among its members.  Its
    energy is that pose's own bound, the level at which its tetrahedron joins the outside
    minus P(pose) (what :meth:`CageComplex.escape_lower_bound` computes), not the void's
    birth: a nested void's pose escapes only when its host does.  All members of a void
    share its escape level (they hang below the void's node in the merge forest), which is
    at least the void's birth, so the lowest-potential member is the void's best pose.

    A void is reported when its best pose is caged by the void itself (birth above the
    pose's potential, or a complete void): the same voids as with birth-based energies, so
    the collision bubbles inside a cage whose best pose lies above their birth are not
    reported again as cages of their own.
    """
    a, b = gradient
    has = pairs.best >= 0
    best = np.maximum(pairs.best, 0)
    at = points[best]
    p_best = np.where(has, a * at[:, 0] + b * at[:, 1], 0.0)
    level = pairs.escape_level[best] if len(pairs.escape_level) else np.zeros(len(best))
    with np.errstate(invalid="ignore"):
        own = np.where(pairs.complete, np.inf, pairs.birth - p_best)
        energy = np.where(np.isinf(level), np.inf, level - p_best)
    ok = has & (pairs.persistence > 0) & (own > 0) & (energy > threshold)
    idx = np.flatnonzero(ok)
    # highest energy first; ties broken by node for determinism
    order = np.lexsort((pairs.best[idx], -energy[idx]))
    idx = idx[order]
    # one report per pose: a nested void can reach the same best node as its host
    _, first = np.unique(pairs.best[idx], return_index=True)
    idx = idx[np.sort(first)]
    return idx, energy[idx]
