"""How the bound grows with samples, for a run that recorded no history: rerun it at fewer samples.

A single-pass result has one point of the bound-vs-samples curve.  :func:`convergence_rows`
reruns the synthesis of its scene with the same seed and options at ``count`` smaller sample
counts (halving each time) and returns history rows in the result file's form
(:data:`ebcage.results.HISTORY_KEYS`), the file's own run last.  Each rerun is an independent
run, so each point is a certified lower bound of its own best pose.

Examples
--------
>>> sample_counts(200_000, 3)
[25000, 50000, 100000]
>>> sample_counts(3_000, 4)  # no rerun below MIN_SAMPLES
[1500]
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Dict, List, Optional

from .._checks import check_int
from ..options import ComplexOptions
from ..scene import Scene
from ..synthesis.pipeline import synthesize

__all__ = ["convergence_rows", "sample_counts", "MIN_SAMPLES"]

#: The smallest sample count rerun (below it a run rarely finds a cage).
MIN_SAMPLES = 1_000


def sample_counts(samples: int, count: int) -> List[int]:
    """``count`` sample counts below ``samples``, halving: ``samples / 2**count, ..., samples / 2``
    (those below :data:`MIN_SAMPLES` left out).
    """
    check_int(count, "count", 0)
    return [n for n in (samples // 2 ** k for k in range(count, 0, -1)) if n >= MIN_SAMPLES]


def _row(k: int, samples: int, colliding: Optional[int], lower: Optional[float], upper: Optional[float],
         seconds: Optional[float]) -> Dict[str, Any]:
    complete = lower is not None and math.isinf(lower)
    gap = 0.0 if complete else (None if lower is None or upper is None or upper <= 0 else (upper - lower) / upper)
    return {"round": k, "samples": samples, "colliding": colliding, "lower": None if complete else lower,
            "complete": complete, "upper": upper, "gap": gap, "seconds": seconds}


def convergence_rows(doc: Dict[str, Any], scene: Scene, options: ComplexOptions, count: int,
                     progress: Optional[Callable[[int, int, Dict[str, Any]], None]] = None) -> List[Dict[str, Any]]:
    """History rows of reruns of a result at ``count`` smaller sample counts, then the result's own.

    Parameters
    ----------
    doc : dict
        The result's JSON form (its ``samples``, ``colliding``, ``threshold`` and best cage).
    scene : Scene
    options : ComplexOptions
        The run's options (its ``samples`` is replaced per rerun).
    count : int
        How many smaller sample counts (halving from the run's).
    progress : callable, optional
        ``progress(done, total, row)`` after each rerun.
    """
    counts = sample_counts(int(doc["samples"]), count)
    rows = []
    threshold = float(doc.get("threshold") or 0.0)
    for k, n in enumerate(counts):
        t0 = time.perf_counter()
        res = synthesize(scene, options.replace(samples=n), threshold=threshold, top=1)
        best = res.best
        rows.append(_row(k, n, int(res.stats["colliding"]), None if best is None else best.energy, None,
                         time.perf_counter() - t0))
        if progress is not None:
            progress(k + 1, len(counts), rows[-1])
    cages = doc.get("cages") or []
    best = cages[0] if cages else None
    lower = None if best is None else (math.inf if best.get("energy") is None else best["energy"])
    rows.append(_row(len(counts), int(doc["samples"]), doc.get("colliding"), lower,
                     None if best is None else best.get("upper"), (doc.get("timings") or {}).get("total")))
    return rows
