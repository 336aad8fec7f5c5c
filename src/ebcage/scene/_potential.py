"""The potential of a scene: a linear energy field P(x, y) = a x + b y on the part's reference point."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import partial
from typing import Any, Dict, Mapping, Optional, Tuple

from .._checks import check_choice, check_keys, check_number, check_vector
from ..errors import SceneError
from ..tolerances import FORCE_RTOL, UNIT_NORM_ROUNDING

__all__ = ["G", "Potential", "POTENTIAL_KEYS"]

#: Standard gravity (m/s^2): the one value of g (gravity, and the friction rule of a push).
G = 9.81
_G = G

_number = partial(check_number, error=SceneError)  # a number in the scene: a SceneError if not

#: The keys of a potential of each kind in the scene JSON (unknown keys are refused with a did-you-mean hint).
POTENTIAL_KEYS = {"gravity": ("kind", "g"), "push": ("kind", "direction", "force", "friction", "gripper_mass", "g"),
                  "none": ("kind",)}


@dataclass(frozen=True)
class Potential:
    """A potential P(x, y) = a x + b y on the part's reference point.

    ``kind`` is ``"gravity"`` (P = m g y, y up), ``"push"`` (P = F v.(x, y): the part
    must travel forward along the push direction v against the pushing force F to
    escape) or ``"none"`` (classical caging, P = 0).  The constructor checks every field
    (as the JSON reader does) and normalises ``direction``.  A push may give ``friction``
    (mu) and ``gripper_mass`` (m_G): then F = mu (m_O + m_G) g with the part's mass m_O
    (:meth:`gradient` applies it; a :class:`Scene` sets ``force`` to it).

    Examples
    --------
    >>> Potential("push", direction=(0, 2)).direction
    (0.0, 1.0)
    >>> Potential("push", direction=(0, 1), friction=0.5, gripper_mass=0.5).gradient(3.0)  # 0.5 (3 + 0.5) 9.81
    (0.0, 17.1675)
    """

    kind: str = "none"
    g: float = _G
    direction: Tuple[float, float] = (0.0, 1.0)
    force: float = 1.0
    friction: Optional[float] = None      # mu, when the force comes from friction
    gripper_mass: Optional[float] = None  # m_G, idem

    def __post_init__(self) -> None:
        check_choice(self.kind, "potential.kind", ("gravity", "push", "none"), error=SceneError)
        set_ = object.__setattr__
        set_(self, "g", _number(self.g, "potential.g", positive=True))
        v = check_vector(self.direction, "potential.direction", 2, error=SceneError)
        vx, vy, n = float(v[0]), float(v[1]), math.hypot(*v)
        if not 0 < n < math.inf:
            raise SceneError(f"potential.direction must be a non-zero finite vector [vx, vy], got {self.direction!r}")
        # a direction already unit to rounding is kept bit for bit (normalised once, not twice)
        set_(self, "direction", (vx, vy) if abs(n - 1.0) <= UNIT_NORM_ROUNDING else (vx / n, vy / n))
        set_(self, "force", _number(self.force, "potential.force", positive=True))
        if self.friction is not None:
            set_(self, "friction", _number(self.friction, "potential.friction", positive=True))
        if self.gripper_mass is not None:
            if self.friction is None:
                raise SceneError("potential.gripper_mass needs potential.friction (F = mu (m_O + m_G) g)")
            set_(self, "gripper_mass", check_number(self.gripper_mass, "potential.gripper_mass",
                                                    nonnegative=True, error=SceneError))

    def push_force(self, mass: float) -> float:
        """The pushing force F for a part of the given mass: ``force``, or mu (m_O + m_G) g."""
        if self.friction is None:
            return self.force
        return self.friction_force(self.friction, mass, self.gripper_mass or 0.0, self.g)

    def gradient(self, mass: float) -> Tuple[float, float]:
        """Coefficients (a, b) of P = a x + b y for a part of the given mass."""
        if self.kind == "gravity":
            return (0.0, mass * self.g)
        if self.kind == "push":
            force = self.push_force(mass)
            return (force * self.direction[0], force * self.direction[1])
        return (0.0, 0.0)

    def for_mass(self, mass: float) -> "Potential":
        """The potential with ``force`` set for a part of the given mass (a friction push)."""
        force = self.push_force(mass) if self.kind == "push" else self.force
        return self if force == self.force else replace(self, force=float(force))

    @staticmethod
    def friction_force(friction: float, object_mass: float, gripper_mass: float, g: float = _G) -> float:
        """Bound on the quasi-static pushing force, F = mu (m_O + m_G) g (see the push-grasps tutorial of the docs)."""
        return friction * (object_mass + gripper_mass) * g

    @classmethod
    def from_dict(cls, d: Any, object_mass: float = 1.0) -> "Potential":
        """Parse the JSON shape; a push may give ``friction`` and ``gripper_mass`` instead of
        ``force``, then F = mu (m_O + m_G) g with the part's mass ``object_mass``.
        """
        if not isinstance(d, Mapping) or not isinstance(d.get("kind"), str):
            raise SceneError('potential must be an object with a string potential.kind, e.g. {"kind": "none"}')
        kind = check_choice(d["kind"], "potential.kind", tuple(POTENTIAL_KEYS), error=SceneError)
        check_keys(d, f"potential ({kind})", POTENTIAL_KEYS[kind], error=SceneError)
        if kind == "gravity":
            return cls("gravity", g=d.get("g", _G))
        if kind == "none":
            return cls("none")
        if "direction" not in d:
            raise SceneError("potential.direction is required for a push potential")
        if "friction" in d or "gripper_mass" in d:  # Potential's own check refuses gripper_mass alone
            pot = cls("push", g=d.get("g", _G), direction=d["direction"], friction=d.get("friction"),
                      gripper_mass=d.get("gripper_mass", 0.0))
            force = pot.push_force(_number(object_mass, "object.mass", positive=True))
            if "force" in d and not math.isclose(_number(d["force"], "potential.force"), force, rel_tol=FORCE_RTOL):
                raise SceneError("potential.force contradicts friction (mu (m_O + m_G) g); give one of them")
            return replace(pot, force=force)
        if "g" in d:
            raise SceneError("potential.g is only used with potential.friction (F = mu (m_O + m_G) g)")
        return cls("push", direction=d["direction"], force=d.get("force", 1.0))

    def to_dict(self) -> Dict[str, Any]:
        """The potential as the ``potential`` object of a scene file."""
        if self.kind == "gravity":
            return {"kind": "gravity", "g": self.g}
        if self.kind == "push":
            d: Dict[str, Any] = {"kind": "push", "direction": list(self.direction), "force": self.force}
            if self.friction is not None:
                d.update(friction=self.friction, gripper_mass=self.gripper_mass or 0.0, g=self.g)
            return d
        return {"kind": "none"}

    def rotated(self, angle: float) -> "Potential":
        """The same push potential with its direction turned by ``angle`` radians."""
        if self.kind != "push":
            raise SceneError("only a push potential has a direction to turn")
        angle = check_number(angle, "angle")
        c, s = math.cos(angle), math.sin(angle)
        vx, vy = self.direction
        return Potential("push", g=self.g, direction=(c * vx - s * vy, s * vx + c * vy), force=self.force,
                         friction=self.friction, gripper_mass=self.gripper_mass)
