"""The options of the sampled complex, in one frozen object, and the memory estimate of a run.

Every command and entry point that builds a complex (:func:`~ebcage.synthesize`,
:func:`~ebcage.analyze`, :func:`~ebcage.pushing.push_sweep`, :class:`~ebcage.CageComplex`)
takes a :class:`ComplexOptions` or the same names as keyword arguments.

Examples
--------
>>> from ebcage.options import ComplexOptions
>>> opts = ComplexOptions(samples=50_000, seed=3)
>>> opts.replace(seed=4).seed
4
>>> ComplexOptions(samples=0)
Traceback (most recent call last):
...
ebcage.errors.ParameterError: samples must be positive, got 0
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional

from ._checks import check_bool, check_choice, check_int, check_number, did_you_mean
from .errors import ParameterError

__all__ = ["ComplexOptions", "FILTRATIONS", "REGIONS", "MAX_SAMPLES", "MAX_THREADS", "estimate_memory",
           "default_memory_limit", "check_memory"]

#: Triangle-value rules of the filtration (see the README's "What the numbers mean").
FILTRATIONS = ("sharp", "cone", "vertex")
#: Where poses are drawn (see :mod:`ebcage.sampling`).
REGIONS = ("reach", "workspace")
MAX_REFINE = 20
MAX_SAMPLES = 50_000_000
MAX_THREADS = 1024
MAX_COPIES = 10


@dataclass(frozen=True)
class ComplexOptions:
    """How the configuration space is sampled, lifted, triangulated and filtered.

    Parameters
    ----------
    samples : int
        Poses drawn in total (only those in collision are kept), refinement rounds included.
    seed : int
        Random seed; the same seed gives the same result whatever the thread count.
    copies : int
        R: the lifted stack has 2R + 1 copies of the samples along z (0 to 10).
    lam : float
        lambda, the scale of theta in the lift: z = lambda rho theta.
    eps, nu : float
        Radius safety: r = nu (depth - eps) / sqrt(1 + 1/lambda^2); ``eps=None`` picks
        1e-9 of the workspace size (plus 1e-12 of the largest coordinate).
    filtration : {"sharp", "cone", "vertex"}
        Triangle values (all sound); see :func:`~ebcage.synthesize`.
    periodic : bool
        Identify the theta copies periodically (default).
    threads : int
        0 uses every core.  The result does not depend on it.
    max_memory : float, optional
        Refuse a run whose estimated memory exceeds this many bytes (default 75 % of RAM).
    region : {"reach", "workspace"}
        Draw (x, y) where the part can touch the gripper (within rho of it, default) or in
        the whole workspace (the papers); see :mod:`ebcage.sampling`.
    refine : int
        Adaptive refinement rounds (0 to 20, default 0): the first pass draws part of
        ``samples``, each round draws more around the bottlenecks of the cages found and
        rebuilds.  Those draws nearly all collide (a plain pass keeps about one in eight), so a
        refined run costs several times a plain one of the same ``samples``; it is opt-in.
    refine_share : float
        Share of ``samples`` kept for the refinement rounds (0 < share < 1).
    """

    samples: int = 200_000
    seed: int = 0
    copies: int = 2
    lam: float = 1.0
    eps: Optional[float] = None
    nu: float = 0.99
    filtration: str = "cone"
    periodic: bool = True
    threads: int = 0
    max_memory: Optional[float] = None
    region: str = "reach"
    refine: int = 0
    refine_share: float = 0.4

    def __post_init__(self) -> None:
        put = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 - frozen dataclass
        put("samples", check_int(self.samples, "samples", 1, MAX_SAMPLES))
        put("seed", check_int(self.seed, "seed", 0))
        put("copies", check_int(self.copies, "copies", 0, MAX_COPIES))
        put("lam", check_number(self.lam, "lambda", positive=True, minimum=1e-6, maximum=1e6))
        if self.eps is not None:
            put("eps", check_number(self.eps, "eps", nonnegative=True))
        put("nu", check_number(self.nu, "nu", positive=True, maximum=1.0))
        put("filtration", check_choice(self.filtration, "filtration", FILTRATIONS))
        put("periodic", check_bool(self.periodic, "periodic"))
        put("threads", check_int(self.threads, "threads", 0, MAX_THREADS))
        if self.max_memory is not None:
            put("max_memory", check_number(self.max_memory, "max_memory", positive=True))
        put("region", check_choice(self.region, "region", REGIONS))
        put("refine", check_int(self.refine, "refine", 0, MAX_REFINE))
        put("refine_share", check_number(self.refine_share, "refine_share", positive=True, maximum=0.95))

    def replace(self, **changes: Any) -> "ComplexOptions":
        """A copy with some fields changed (checked like the constructor)."""
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    @classmethod
    def merge(cls, options: Optional["ComplexOptions"], overrides: Mapping[str, Any]) -> "ComplexOptions":
        """``options`` (default: the defaults) with the keyword ``overrides`` applied."""
        if options is not None and not isinstance(options, ComplexOptions):
            raise ParameterError(f"options must be an ebcage.ComplexOptions, got {type(options).__name__}")
        _check_names(overrides)
        return dataclasses.replace(options or cls(), **overrides)

    def to_dict(self) -> Dict[str, Any]:
        return dataclasses.asdict(self)

    @property
    def memory_limit(self) -> float:
        """The memory limit in bytes: ``max_memory`` or 75 % of the machine's memory."""
        return default_memory_limit() if self.max_memory is None else self.max_memory


def _check_names(names: Mapping[str, Any]) -> None:
    fields = [f.name for f in dataclasses.fields(ComplexOptions)]
    for k in names:
        if k not in fields:
            raise ParameterError(f"unknown option {k!r}{did_you_mean(k, fields)}; options: {', '.join(fields)}")


# Measured on the cup (2026-12): about 1.5 kB per lifted point for the triangulation, its
# export and the dual graph, plus the drawn samples and the interpreter.
_BYTES_PER_LIFTED = 1600
_BYTES_PER_SAMPLE = 80
_BASE_BYTES = 150e6


def estimate_memory(samples: int, colliding: int, copies: int) -> float:
    """Estimated peak memory in bytes of a run (``colliding`` may be 0 before sampling)."""
    return _BASE_BYTES + _BYTES_PER_SAMPLE * samples + _BYTES_PER_LIFTED * colliding * (2 * copies + 1)


def default_memory_limit() -> float:
    """75 % of the machine's memory (bytes)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    return 0.75 * float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return 0.75 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return float("inf")


def check_memory(estimate: float, limit: float, stage: str) -> None:
    if estimate > limit:
        raise ParameterError(
            f"estimated memory {estimate / 1e9:.3g} GB for the {stage} exceeds the limit "
            f"{limit / 1e9:.3g} GB; take fewer samples or raise --max-memory (GB)")
