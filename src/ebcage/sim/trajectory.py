"""A recorded trial (:class:`Trajectory`) and the recorder the trial engines fill."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Tuple

import numpy as np

__all__ = ["Trajectory", "Recorder"]


@dataclass
class Trajectory:
    """A recorded trial.

    Attributes
    ----------
    mode : str
        ``"perturb"``, ``"push"`` or ``"push-baseline"``.
    trial, seed : int
        The trial index and the seed of the batch it belongs to.
    t : ndarray, shape (n,)
        Simulated time of each frame (s).
    poses : ndarray, shape (n, 3)
        The part's pose (x, y, theta) in the world frame.
    gripper : ndarray, shape (n, 3)
        The gripper's pose (x, y, theta): identity for the static gripper of the perturbation
        trials; the kinematic gripper's body pose when pushing.
    energy : ndarray, shape (n,)
        Mechanical energy (kinetic + potential) for perturbation trials; kinetic energy of the
        part when pushing.
    success : bool
        Perturbation: the part stayed (did not escape).  Pushing: the part is in the gripper
        at the end.
    time : float
        Escape time (perturbation; nan when it stayed) or push duration.
    info : dict
        The trial's random draws (impulse, noise, baseline pose) and measured drift.
    """

    mode: str
    trial: int
    seed: int
    t: np.ndarray
    poses: np.ndarray
    gripper: np.ndarray
    energy: np.ndarray
    success: bool
    time: float
    info: Dict[str, Any] = field(default_factory=dict)


class Recorder:
    """Frames of a trial, taken every ``every`` steps by the trial engine."""

    def __init__(self, every: int):
        self.every = max(1, int(every))
        self.t: List[float] = []
        self.q: List[Tuple[float, float, float]] = []
        self.g: List[Tuple[float, float, float]] = []
        self.e: List[float] = []

    def add(self, t: float, body: Any, grip: Any, energy: float) -> None:
        """Record the part ``body`` and the gripper body ``grip`` (None: static) at time ``t``."""
        p = body.position
        self.t.append(t)
        self.q.append((p.x, p.y, body.angle))
        if grip is None:
            self.g.append((0.0, 0.0, 0.0))
        else:
            gp = grip.position
            self.g.append((gp.x, gp.y, grip.angle))
        self.e.append(energy)

    def result(self, mode: str, trial: int, seed: int, success: bool, time: float,
               info: Dict[str, Any]) -> Trajectory:
        """The recorded frames as a :class:`Trajectory`."""
        return Trajectory(mode=mode, trial=trial, seed=seed, t=np.array(self.t), poses=np.array(self.q),
                          gripper=np.array(self.g), energy=np.array(self.e), success=bool(success),
                          time=float(time), info=info)
