"""Design optimisation on certified energies, and grasp success under pose uncertainty.

:mod:`~ebcage.optimize.robustness`: the probability that a noisy initial pose lies in a cage
of certified energy at least u_t, from one complex.  :mod:`~ebcage.optimize.space`: parametric
grippers and their ranges; :mod:`~ebcage.optimize.study`: Optuna studies whose evaluations run
on an executor; :mod:`~ebcage.optimize.winner`: the winner's bracket and the study's files.
"""

from __future__ import annotations

from .robustness import GraspSuccess, approach_free_many, lower_bounds, sample_poses, success_probability
from .space import Range, default_ranges, register_gripper
from .study import Problem, StudyResult, evaluate, run_study
from .winner import bracket, write_outputs

__all__ = ["GraspSuccess", "success_probability", "sample_poses", "lower_bounds", "approach_free_many",
           "Range", "default_ranges", "register_gripper", "Problem", "StudyResult", "evaluate", "run_study",
           "bracket", "write_outputs"]
