"""Design optimisation on certified energies, and grasp success under pose uncertainty.

:mod:`~ebcage.optimize.robustness`: the probability that a noisy initial pose lies in a cage
of certified energy at least u_t, from one complex.  :mod:`~ebcage.optimize.study`: Optuna
studies over gripper parameters whose evaluations run on an executor.
"""

from __future__ import annotations

from .robustness import GraspSuccess, approach_free_many, lower_bounds, sample_poses, success_probability

__all__ = ["GraspSuccess", "success_probability", "sample_poses", "lower_bounds", "approach_free_many"]
