"""Physics validation of cages with the pymunk (Chipmunk 2D) rigid-body engine.

Two experiments, both reproducible trial by trial:

- **Perturbation trials** (:func:`perturb_trials`, :mod:`ebcage.sim.perturb`): the part starts
  at rest at a cage pose inside the static gripper and receives a random impulse of kinetic
  energy ``ratio x`` the cage's certified bound; below the bound it must never escape.
- **Pushing trials** (:func:`push_trials`, :mod:`ebcage.sim.push`): the gripper pushes the
  part across a table with friction, from the cage pose with pose noise and a lateral
  disturbance (``baseline=True``: from random poses); does it keep the part?

Randomness: trial ``i`` of seed ``s`` draws from ``numpy.random.default_rng(SeedSequence([s,
i, mode]))``, so it does not depend on the other trials, on the ratio (the same trial index
gets the same impulse direction at every ratio: common random numbers) or on ``jobs``;
:func:`replay_trial` re-runs one trial and records it.

The modules: :mod:`~ebcage.sim.model` (scene -> physics model, settings),
:mod:`~ebcage.sim.perturb`, :mod:`~ebcage.sim.push`, :mod:`~ebcage.sim.replay`,
:mod:`~ebcage.sim.pool` (worker processes, Ctrl-C cancels at once),
:mod:`~ebcage.sim.statistics` (Wilson interval, table), :mod:`~ebcage.sim.inputs` (energy
ratios, result files) and :mod:`~ebcage.sim.chipmunk` (the one adapter to pymunk's internals,
for the fast stepping path).  Figures and videos of trials are in
:mod:`ebcage.plotting.simulation`.  Progress goes through a ``progress(done, total)``
callback; a contradicted bound is logged on the ``ebcage.sim`` logger.

Examples
--------
>>> from ebcage import sim
>>> from ebcage.library import scenes
>>> rows = sim.perturb_trials(scenes.load("cup"), [0, 0.0499, 0], 0.5886, [0.5], trials=2, duration=0.1)
>>> print(sim.format_table(rows).splitlines()[1])
perturb          -     0.5     0.2943       2        2 100.0%  [34.2, 100.0]
"""

from .inputs import load_result, parse_ratios
from .model import PERTURB_DEFAULTS, PUSH_DEFAULTS, Model, physics_settings, push_direction, scene_model
from .perturb import perturb_trials
from .push import push_trials
from .replay import replay_trial
from .statistics import format_table, wilson_interval
from .trajectory import Trajectory

__all__ = ["perturb_trials", "push_trials", "replay_trial", "Trajectory", "wilson_interval",
           "format_table", "parse_ratios", "load_result", "PERTURB_DEFAULTS", "PUSH_DEFAULTS",
           "physics_settings", "push_direction", "scene_model", "Model"]
