"""Statistics of the trials: the Wilson score interval and the text table of the rows."""

from __future__ import annotations

import math
from typing import Any, Dict, Sequence, Tuple

__all__ = ["wilson_interval", "format_table", "Z95"]

#: The two-sided 95 % quantile of the standard normal distribution.
Z95 = 1.959963984540054


def wilson_interval(successes: int, trials: int, z: float = Z95) -> Tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default).

    Examples
    --------
    >>> lo, hi = wilson_interval(200, 200)
    >>> round(lo, 4), hi
    (0.9812, 1.0)
    """
    if trials <= 0:
        return (0.0, 1.0)
    p = successes / trials
    z2 = z * z
    den = 1.0 + z2 / trials
    mid = (p + z2 / (2 * trials)) / den
    half = z * math.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / den
    lo = 0.0 if successes <= 0 else max(0.0, mid - half)
    hi = 1.0 if successes >= trials else min(1.0, mid + half)
    return (lo, hi)


def format_table(rows: Sequence[Dict[str, Any]]) -> str:
    """The rows as a text table (rates in per cent with their 95 % Wilson interval).

    Examples
    --------
    >>> print(format_table([{"mode": "push", "cage": 0, "trials": 10, "successes": 9, "rate": 0.9,
    ...                      "ci_low": 0.596, "ci_high": 0.982}]))
    mode          cage   ratio    kinetic  trials  success   rate      95% CI
    push             0       -          -      10        9  90.0%  [59.6, 98.2]
    """
    head = f"{'mode':<13s}{'cage':>5s}{'ratio':>8s}{'kinetic':>11s}{'trials':>8s}{'success':>9s}" \
           f"{'rate':>7s}{'95% CI':>12s}"
    lines = [head]
    for r in rows:
        cage = "-" if r.get("cage") is None else str(r["cage"])
        ratio = "-" if r.get("ratio") is None else f"{r['ratio']:.3g}"
        ke = "-" if r.get("kinetic") is None else f"{r['kinetic']:.4g}"
        lines.append(f"{r['mode']:<13s}{cage:>5s}{ratio:>8s}{ke:>11s}{r['trials']:>8d}{r['successes']:>9d}"
                     f"{100 * r['rate']:>6.1f}%  [{100 * r['ci_low']:.1f}, {100 * r['ci_high']:.1f}]")
    return "\n".join(lines)
