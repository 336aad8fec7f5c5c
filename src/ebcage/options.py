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
from typing import Any, Dict, Mapping, Optional, Tuple, Union

from ._checks import check_bool, check_choice, check_int, check_number, did_you_mean
from .errors import ParameterError

__all__ = ["ComplexOptions", "FILTRATIONS", "REGIONS", "MAX_SAMPLES", "MAX_THREADS", "MemoryEstimate",
           "memory_estimate", "estimate_memory", "polygon_vertices", "default_memory_limit", "check_memory",
           "RAISE_LIMIT", "thread_count"]

#: Triangle-value rules of the filtration (see "What the numbers mean" in the docs).
FILTRATIONS = ("sharp", "cone", "vertex")
#: Where poses are drawn (see :mod:`ebcage.synthesis.sampling`).
REGIONS = ("reach", "workspace")
MAX_REFINE = 20
MAX_SAMPLES = 50_000_000
MAX_THREADS = 1024


def thread_count(threads: "int | None") -> int:
    """The threads an option ``threads`` stands for: itself, or for 0 (or None) the cores this
    process may run on.

    Examples
    --------
    >>> thread_count(3), thread_count(0) >= 1
    (3, True)
    """
    n = 0 if threads is None else int(threads)
    if n > 0:
        return n
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
MAX_COPIES = 10
MAX_SLABS = 10_000
MAX_SLICE_ROUNDS = 16


@dataclass(frozen=True)
class ComplexOptions:
    """How the configuration space is sampled, lifted, triangulated and filtered.

    Parameters
    ----------
    samples : int
        Poses drawn in total (only those in collision are kept), refinement rounds included;
        the default, 50,000, was chosen by quality per second with the exact slices carrying
        the bound (docs/guide/defaults.md).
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
        Triangle values (all sound, default ``"cone"``); see :func:`~ebcage.synthesize`.
    periodic : bool
        Identify the theta copies periodically (default).
    threads : int
        0 uses every core (the slices' thread pool at most 4 of them); 1 keeps the whole run in
        the calling thread (the slices then after the complex, not beside it).  The result does
        not depend on it.
    max_memory : float, optional
        Refuse a run whose estimated memory exceeds this many bytes (default 75 % of RAM).
    region : {"reach", "workspace"}
        Draw (x, y) where the part can touch the gripper (``"reach"``: within rho of it,
        the default) or in the whole workspace (the papers); see :mod:`ebcage.synthesis.sampling`.
    refine : int
        Adaptive refinement rounds (0 to 20, default 0): the first pass draws part of
        ``samples``, each round draws more around the bottlenecks of the cages found and
        rebuilds.  Those draws nearly all collide (a plain pass keeps about one in eight), so a
        refined run costs several times a plain one of the same ``samples``; it is opt-in.
    refine_share : float
        Share of ``samples`` kept for the refinement rounds (0 < share < 1).
    slices : int
        Slabs of the exact slice certificate (:mod:`ebcage.slices`, 0 turns it off, default
        90): every cage's energy is the higher of the complex's bound and the slices' at its
        pose, and the slices' own voids add the cages the samples missed.
    slice_rounds : int
        Rounds splitting the slabs where the best cages' escapes are decided (default 2).
    """

    samples: int = 50_000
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
    slices: int = 90
    slice_rounds: int = 2

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:  # the dataclass is frozen
            object.__setattr__(self, name, value)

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
        put("slices", check_int(self.slices, "slices", 0, MAX_SLABS))
        put("slice_rounds", check_int(self.slice_rounds, "slice_rounds", 0, MAX_SLICE_ROUNDS))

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
        """The options as a dictionary of their fields (as recorded in result files)."""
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


# Peak resident memory of a run, measured (2026-12, ru_maxrss of a child process) on the built-in
# scenes at 5k-400k samples, copies 1-4, periodic or not, 1-2 threads, and on 5,000-50,000-gon
# parts, then rounded up.  Per lifted point (2R + 1 per colliding sample): the CGAL regular
# triangulation (about 6.4 cells of ~110 B and a ~70 B vertex), its canonical numbering (~80 B
# per cell while it runs), the exported tetrahedra, neighbours and alpha flags (37 B per cell),
# the dual graph (a class-key hash map per node, 12 B per edge) and the persistence sort (two
# 16 B buffers per edge plus the union-find arrays); the plain stack keeps every translate as a
# node, hence more.  Per drawn sample: the candidate poses, their depths and the kept rows.
# Per polygon vertex: the convex tiling and depth pieces (CGAL partition, shapely cuts), the
# packed arrays, the hull, the reach region and the vertex index of the symmetry test; all
# linear in vertices.  The per-pose collision tests hold one placed piece per thread: their
# time grows with the pieces, their memory does not.
_BASE_BYTES = 150e6           # interpreter, numpy, shapely, matplotlib, the compiled core
_RUN_BYTES = 15e6             # a run's fixed buffers (thread stacks, first-call allocations)
_BYTES_PER_LIFTED = 1500
_BYTES_PER_LIFTED_PLAIN = 1750
_BYTES_PER_SAMPLE = 60
_BYTES_PER_VERTEX = 1500
# The exact slices (on by default) run in a thread beside the complex, so their slabs' free sets
# and triangulations are held at the complex's peak: measured up to ~1 MB a slab for a non-convex
# part at the slices' vertex budget (a notched 6,000-gon, 90 slabs: 85 MB); allowed per slab.
_BYTES_PER_SLAB = 1.2e6


@dataclass(frozen=True)
class MemoryEstimate:
    """Estimated peak memory of a run in bytes, by cause (see :func:`memory_estimate`).

    ``base``: the interpreter, its modules and a run's fixed buffers; ``polygons``: what the
    part's and the gripper's polygons take (convex pieces, depth pieces, indexes, the exact slices), for
    ``part_vertices`` and ``gripper_vertices`` (holes and an unsimplified original included);
    ``samples``: the ``sample_count`` drawn poses and the complex built on the ``colliding``
    ones (0 before sampling: then only the draws are counted).
    """

    base: float
    polygons: float
    samples: float
    part_vertices: int = 0
    gripper_vertices: int = 0
    sample_count: int = 0
    colliding: int = 0

    @property
    def total(self) -> float:
        """Bytes in all: the base, the polygons' share and the samples'."""
        return self.base + self.polygons + self.samples

    @property
    def cause(self) -> str:
        """``"polygons"`` or ``"samples"``: the larger of the two parts that grow."""
        return "polygons" if self.polygons > self.samples else "samples"


def polygon_vertices(scene: Any) -> Tuple[int, int]:
    """Vertices of a scene's part (shell and holes) and of its gripper (polygons and their
    holes), each with those of the unsimplified ``original`` (exact tests use its tilings).

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> polygon_vertices(scenes.load("cup"))
    (32, 12)
    """
    part = gripper = 0
    while scene is not None:
        part += sum(len(r) for r in (scene.polygon, *scene.holes))
        gripper += sum(len(r) for r in scene.gripper)
        gripper += sum(len(h) for hs in (scene.gripper_holes or ()) for h in hs)
        scene = getattr(scene, "original", None)
    return int(part), int(gripper)


def memory_estimate(samples: int, colliding: int, copies: int, scene: Any = None,
                    periodic: bool = True, refine: int = 0, slabs: int = 90) -> MemoryEstimate:
    """Estimated peak memory of a run of ``samples`` draws of which ``colliding`` collide (0
    before sampling), with ``2 copies + 1`` lifted copies, for ``scene``'s polygons (None: not
    counted) and their exact slices over ``slabs`` slabs (the default's count; 0: no slices).
    With ``refine`` rounds the complex counts twice: a round rebuilds it while the previous one is
    still held.

    Examples
    --------
    >>> from ebcage.library import scenes
    >>> est = memory_estimate(200_000, 25_000, 2, scenes.load("cup"))
    >>> round(est.total / 1e9, 2), est.cause
    (0.47, 'samples')
    """
    part, gripper = (0, 0) if scene is None else polygon_vertices(scene)
    per_lifted = _BYTES_PER_LIFTED if periodic else _BYTES_PER_LIFTED_PLAIN
    rebuilds = 2 if refine else 1
    grows = _RUN_BYTES + _BYTES_PER_SAMPLE * samples + rebuilds * per_lifted * colliding * (2 * copies + 1)
    slices = 0.0 if scene is None else _BYTES_PER_SLAB * check_int(slabs, "slabs", 0, MAX_SLABS)
    return MemoryEstimate(base=_BASE_BYTES, polygons=float(_BYTES_PER_VERTEX * (part + gripper)) + slices,
                          samples=float(grows), part_vertices=part, gripper_vertices=gripper,
                          sample_count=int(samples), colliding=int(colliding))


def estimate_memory(samples: int, colliding: int, copies: int, scene: Any = None, periodic: bool = True,
                    refine: int = 0) -> float:
    """Estimated peak memory in bytes of a run (``colliding`` may be 0 before sampling); the
    total of :func:`memory_estimate`.
    """
    return memory_estimate(samples, colliding, copies, scene, periodic, refine).total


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


#: How a memory refusal says to raise the limit, in the API's name and unit (ComplexOptions'
#: ``max_memory`` is in bytes); the command line's messages say ``--max-memory (GB)`` instead.
RAISE_LIMIT = "raise max_memory (the limit in bytes)"
#: How a memory refusal says to simplify imported files: the files' ``max_vertices`` option or
#: compose_scene's (the command line says ``ebcage import --max-vertices N`` instead).
SIMPLIFY_FILES = "the max_vertices=N option (of the file, or of compose_scene)"


def check_memory(estimate: Union[float, MemoryEstimate], limit: float, stage: str) -> None:
    """Refuse a run whose ``estimate`` (bytes, or a :class:`MemoryEstimate`, whose message then
    names the cause: the sample count or the polygons' size) exceeds ``limit`` bytes.

    Examples
    --------
    >>> check_memory(memory_estimate(1_000, 0, 2), 1e9, "sampling")  # fits: nothing happens
    >>> check_memory(MemoryEstimate(base=1.5e8, polygons=1.5e8, samples=1e7, part_vertices=99_988,
    ...                             gripper_vertices=12), 2e8, "sampling")
    Traceback (most recent call last):
    ...
    ebcage.errors.ParameterError: estimated memory 0.31 GB ... (99,988 part and 12 gripper vertices) take 0.15 GB; ...
    """
    total = estimate.total if isinstance(estimate, MemoryEstimate) else float(estimate)
    if total <= limit:
        return
    head = f"estimated memory {total / 1e9:.3g} GB for the {stage} exceeds the limit {limit / 1e9:.3g} GB"
    if not isinstance(estimate, MemoryEstimate):
        raise ParameterError(f"{head}; take fewer samples or {RAISE_LIMIT}")
    if estimate.base > limit:
        raise ParameterError(f"{head}: even an empty run takes {estimate.base / 1e9:.3g} GB; "
                             f"{RAISE_LIMIT}")
    if estimate.cause == "polygons":
        raise ParameterError(f"{head}: the polygons ({estimate.part_vertices:,} part and "
                             f"{estimate.gripper_vertices:,} gripper vertices) take {estimate.polygons / 1e9:.3g} GB; "
                             f"simplify them (ebcage.importing.simplify_inner; {SIMPLIFY_FILES} "
                             f"for mesh, CAD and SVG files) or {RAISE_LIMIT}")
    counted = f" ({estimate.colliding:,} in collision)" if estimate.colliding else ""
    raise ParameterError(f"{head}: {estimate.sample_count:,} samples{counted} take {estimate.samples / 1e9:.3g} GB; "
                         f"take fewer samples or {RAISE_LIMIT}")
