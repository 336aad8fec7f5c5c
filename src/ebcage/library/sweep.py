"""Parameter sweeps: the best certified energy against one parameter of the part or the
gripper, over several seeds (the original tool's "gripper width" study, with error bars).

A sweep runs one synthesis per value and seed (seeds ``seed, seed + 1, ...``).  Under a push
potential a cage counts only if the gripper can arrive there, as in
:func:`~ebcage.pushing.push_sweep`: the part's straight approach along the push direction
must be collision-free (:func:`~ebcage.pushing.approach_is_free`); the unreachable cages are
counted and dropped.  The best certified energy of a run is that of its best (reachable)
cage, ``inf`` for a complete cage, and 0 when no cage is found (nothing is certified).
Across seeds, each value reports the mean, standard deviation, minimum and maximum of the
finite ones (``best_energy`` is the mean) and how many seeds gave a complete cage
(``complete``: all of them).  Every scene is built (and so every
value checked) before the first synthesis starts.

Examples
--------
>>> p = parse_sweep_param("part.size=0.07:0.09:3")
>>> p.target, p.name, p.values
('part', 'size', [0.07, 0.08, 0.09])
>>> parse_sweep_param("opening=0.1:0.2:2").target  # a plain NAME is the gripper's
'gripper'
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .._checks import check_int, check_number, did_you_mean
from ..errors import ParameterError
from ..options import ComplexOptions
from ..pushing import approach_is_free
from ..scene import Potential, Scene
from ..synthesis.pipeline import synthesize
from .specs import parse_gripper_spec, parse_part_spec, parse_potential_spec, spec_params, with_param

__all__ = ["LibrarySpecs", "MAX_SWEEP_VALUES", "MAX_SWEEP_SEEDS", "MAX_SWEEP_RUNS", "SweepParam", "SweepResult",
           "parse_sweep_param", "parameter_sweep"]

#: Most values one sweep may take (each is a full synthesis per seed).
MAX_SWEEP_VALUES = 1000
#: Most seeds per value.
MAX_SWEEP_SEEDS = 100
#: Most syntheses (values x seeds) in one sweep.
MAX_SWEEP_RUNS = 10_000

TARGETS = ("gripper", "part")


@dataclass(frozen=True)
class SweepParam:
    """The swept parameter: ``target`` ("gripper" or "part"), its ``name`` and the values."""

    target: str
    name: str
    values: List[float]

    @property
    def label(self) -> str:
        """``gripper.opening`` or ``part.size``."""
        return f"{self.target}.{self.name}"


def parse_sweep_param(text: Any, what: str = "param") -> SweepParam:
    """``[gripper.|part.]NAME=START:STOP:COUNT`` -> :class:`SweepParam` (COUNT evenly spaced
    values from START to STOP; a plain NAME is the gripper's).  COUNT is capped at
    :data:`MAX_SWEEP_VALUES` before anything is allocated.
    """
    form = "[gripper.|part.]NAME=START:STOP:COUNT"
    if not isinstance(text, str):
        raise ParameterError(f"{what} must be {form}, got {text!r}")
    key, sep, rng = text.partition("=")
    key = key.strip()
    target, dot, name = key.partition(".")
    if not dot:
        target, name = "gripper", key
    target, name = target.strip(), name.strip().replace("-", "_")
    bits = rng.split(":")
    if not sep or not name or len(bits) != 3:
        raise ParameterError(f"{what} must be {form}, e.g. gripper.opening=0.08:0.16:9, got {text!r}")
    if target not in TARGETS:
        raise ParameterError(f"{what}: {target!r} is not gripper or part{did_you_mean(target, TARGETS)} "
                             f"(in {text!r})")
    try:
        start, stop, count = float(bits[0]), float(bits[1]), int(bits[2])
    except ValueError:
        raise ParameterError(f"{what} must be {form} with numbers START, STOP and an integer COUNT, "
                             f"got {text!r}") from None
    start = check_number(start, f"{what} START")
    stop = check_number(stop, f"{what} STOP")
    count = _check_count(count, f"{what} COUNT", MAX_SWEEP_VALUES, "values x seeds")
    values = np.linspace(start, stop, count) if count > 1 else np.array([start])
    return SweepParam(target, name, [float(v) for v in values])


def _check_count(value: Any, name: str, cap: int, what: str) -> int:
    v = check_int(value, name, 1)
    if v > cap:
        raise ParameterError(f"{name} must be at most {cap} (each of the {what} costs a full synthesis), got {v}")
    return v


def _for_mass(potential: Potential, mass: float) -> Potential:
    """A friction push potential keeps F = mu (m_O + m_G) g when the part (its mass) changes."""
    if potential.kind != "push" or potential.friction is None:
        return potential
    force = Potential.friction_force(potential.friction, mass, potential.gripper_mass or 0.0, potential.g)
    return replace(potential, force=float(force))


@dataclass
class SweepResult:
    """The rows of a sweep: one per value, each with its runs (one per seed) and statistics."""

    parameter: SweepParam
    part: str
    gripper: str
    potential: Dict[str, Any]
    seeds: List[int]
    samples: int
    unit: str = ""
    rows: List[Dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0

    def to_dict(self) -> Dict[str, Any]:
        """The JSON shape: infinite energies become ``null`` with ``complete`` true."""
        def clean(x: Any) -> Any:
            if isinstance(x, float) and math.isinf(x):
                return None
            if isinstance(x, dict):
                return {k: clean(v) for k, v in x.items()}
            if isinstance(x, list):
                return [clean(v) for v in x]
            return x
        return {"parameter": self.parameter.label, "target": self.parameter.target, "name": self.parameter.name,
                "part": self.part, "gripper": self.gripper, "potential": self.potential, "seeds": self.seeds,
                "samples": self.samples, "unit": self.unit, "seconds": self.seconds, "rows": clean(self.rows)}


def _base(base: Optional[Scene]) -> Scene:
    """The base scene, where a side without a spec is taken from it (checked to exist first)."""
    assert base is not None, "a sweep side without a spec needs the base scene"
    return base


def _summary(energies: Sequence[float]) -> Dict[str, Any]:
    finite = np.array([e for e in energies if math.isfinite(e)], float)
    complete = sum(1 for e in energies if math.isinf(e))
    if len(finite) == 0:
        stats: Dict[str, Any] = {"mean": None, "std": None, "min": None, "max": None}
    else:
        stats = {"mean": float(finite.mean()), "std": float(finite.std(ddof=1)) if len(finite) > 1 else 0.0,
                 "min": float(finite.min()), "max": float(finite.max())}
    # best_energy and complete keep the one-seed reading of earlier sweep files
    return dict(stats, best_energy=stats["mean"], complete=complete == len(energies), complete_seeds=complete,
                finite_seeds=int(len(finite)))


class LibrarySpecs:
    """How a sweep reads its specs: library specs (:mod:`ebcage.library.specs`).  A room above may
    pass another reader with the same methods (``ebcage.importing.FileSpecs`` reads file specs
    too, each file once, and simplifies them as every import does) as ``parameter_sweep(..., specs=...)``.
    """

    def scene(self, part: Optional[str], gripper: Optional[str], base: Optional[Scene],
              potential: Callable[[float], Potential], name: str) -> Scene:
        """The scene of one point of a sweep: the ``part`` and ``gripper`` specs, a side that is
        None taken from ``base`` (with its holes), and ``potential(mass)`` of the part's mass.
        """
        polygon, holes, mass = self.part(part) if part else (_base(base).polygon, _base(base).holes,
                                                             _base(base).mass)
        grip, grip_holes = self.gripper(gripper) if gripper else (_base(base).gripper, _base(base).gripper_holes)
        return Scene(polygon=polygon, gripper=grip, potential=potential(mass), mass=mass, holes=holes,
                     gripper_holes=grip_holes or (), name=name)

    def params(self, spec: str, kind: str) -> Tuple[str, Dict[str, Any]]:
        """The name of a spec and its parameters (:class:`~ebcage.library._params.Param` by name)."""
        return spec_params(spec, kind)

    def with_param(self, spec: str, key: str, value: float, kind: str) -> str:
        """``spec`` with parameter ``key`` set to ``value``."""
        return with_param(spec, key, value, kind)

    def part(self, spec: str) -> Tuple[Any, Tuple[Any, ...], float]:
        """``(polygon, holes, mass)`` of a part spec."""
        polygon, mass = parse_part_spec(spec)
        return polygon, (), mass

    def gripper(self, spec: str) -> Tuple[Any, Optional[Tuple[Any, ...]]]:
        """``(polygons, holes or None)`` of a gripper spec."""
        return parse_gripper_spec(spec), None


def parameter_sweep(param: SweepParam, part: Optional[str] = None, gripper: Optional[str] = None,
                    potential: Union[str, Potential, None] = None, *, base: Optional[Scene] = None,
                    options: Optional[ComplexOptions] = None, seeds: int = 1, threshold: float = 0.0,
                    progress: Optional[Callable[[int, int], None]] = None, specs: Optional[Any] = None,
                    **overrides: Any) -> SweepResult:
    """The best certified energy at each value of ``param``, over ``seeds`` seeds.

    The part and the gripper are library specs (or what ``specs`` reads: :class:`LibrarySpecs` by
    default); either may instead come from ``base``, a scene
    (file or built-in), but the swept one must be a spec.  The potential is a spec, a
    :class:`~ebcage.scene.Potential`, or (``None``) ``base``'s potential or ``none``; a push
    given by friction keeps F = mu (m_O + m_G) g with each part's own mass.

    Raises
    ------
    ParameterError
        For a parameter the swept spec does not have, a value out of its range (before any
        synthesis runs), a missing spec, or too many runs (:data:`MAX_SWEEP_RUNS`).

    Examples
    --------
    >>> r = parameter_sweep(parse_sweep_param("part.size=0.08:0.08:1"), "L", "parallel-jaw", "push",
    ...                     samples=2_000, seeds=2)
    >>> [row["value"] for row in r.rows], [run["seed"] for run in r.rows[0]["runs"]]
    ([0.08], [0, 1])
    """
    if not isinstance(param, SweepParam) or param.target not in TARGETS:
        raise ParameterError(f"param must be a SweepParam of the gripper or the part (see parse_sweep_param), "
                             f"got {param!r}")
    seeds = _check_count(seeds, "seeds", MAX_SWEEP_SEEDS, "seeds")
    runs = len(param.values) * seeds
    if runs > MAX_SWEEP_RUNS:
        raise ParameterError(f"a sweep may run at most {MAX_SWEEP_RUNS} syntheses, got {len(param.values)} "
                             f"values x {seeds} seeds = {runs}")
    if base is not None and not isinstance(base, Scene):
        raise ParameterError(f"base must be a Scene, got {type(base).__name__}")
    spec = {"gripper": gripper, "part": part}
    for key, value in spec.items():
        if value is None and base is None:
            raise ParameterError(f"sweep needs a {key} spec or a base scene")
    swept = spec[param.target]
    if swept is None:
        raise ParameterError(f"{param.label}: the {param.target} comes from the scene ({_base(base).name!r}); "
                             f"give the {param.target} as a library spec to sweep its parameters")
    reader = LibrarySpecs() if specs is None else specs
    name, params = reader.params(swept, param.target)
    if param.name not in params:
        other = "part" if param.target == "gripper" else "gripper"
        hint = ""
        other_spec = spec[other]
        if other_spec is not None and param.name in reader.params(other_spec, other)[1]:
            hint = f" (the {other}'s parameter: write {other}.{param.name})"
        known = ", ".join(params) or "none"
        raise ParameterError(f"{param.target} {name!r} has no parameter {param.name!r}"
                             f"{did_you_mean(param.name, params) or hint}; parameters: {known}")
    opts = ComplexOptions.merge(options, overrides)
    threshold = check_number(threshold, "threshold")

    # every scene first: a bad value fails now, not after hours of synthesis
    scenes: List[Scene] = []
    labels: List[Dict[str, str]] = []
    def potential_of(mass: float) -> Potential:
        if isinstance(potential, Potential):
            return _for_mass(potential, mass)
        if potential is not None:
            return parse_potential_spec(potential, object_mass=mass)
        return _for_mass(base.potential, mass) if base is not None else Potential("none")

    for v in param.values:
        chosen = dict(spec)
        chosen[param.target] = reader.with_param(swept, param.name, v, param.target)
        shown = {k: chosen[k] or f"{k} of {_base(base).name}" for k in TARGETS}
        scenes.append(reader.scene(chosen["part"], chosen["gripper"], base, potential_of,
                                   f"{shown['part']} in {shown['gripper']}"))
        labels.append(shown)

    t0 = time.perf_counter()
    seed_list = [opts.seed + k for k in range(seeds)]
    out = SweepResult(param, labels[0]["part"] if part is None else part,
                      labels[0]["gripper"] if gripper is None else gripper,
                      scenes[0].potential.to_dict(), seed_list, opts.samples, params[param.name].unit)
    done = 0
    for v, scene, shown in zip(param.values, scenes, labels):
        push = scene.potential.kind == "push"
        direction = np.asarray(scene.potential.direction, float)
        runs_v: List[Dict[str, Any]] = []
        for s in seed_list:
            res = synthesize(scene, opts.replace(seed=s), threshold=threshold)
            cages = res.cages
            if push:
                cages = [c for c in cages if approach_is_free(scene, c.pose, direction, opts.threads)]
            best = max(cages, key=lambda c: c.energy) if cages else None
            energy = 0.0 if best is None else float(best.energy)
            runs_v.append({"seed": s, "best_energy": energy, "complete": math.isinf(energy),
                           "cages": len(cages), "unreachable": len(res.cages) - len(cages),
                           "pose": None if best is None else [float(x) for x in best.pose],
                           "seconds": float(res.timings["total"])})
            done += 1
            if progress is not None:
                progress(done, runs)
        row = {"value": float(v), "part": shown["part"], "gripper": shown["gripper"], "mass": scene.mass,
               "potential": scene.potential.to_dict(), "runs": runs_v}
        row.update(_summary([r["best_energy"] for r in runs_v]))
        out.rows.append(row)
    out.seconds = time.perf_counter() - t0
    return out
