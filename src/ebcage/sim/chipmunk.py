"""The one adapter between the trials and pymunk: the lazy import and the fast stepping path.

Everything else in :mod:`ebcage.sim` uses pymunk's public API only.  The fast path calls
Chipmunk's ``cpSpaceStep`` directly through pymunk's cffi layer (the same computation without
pymunk's per-call bookkeeping, which matters only when callbacks add or remove objects; ours
do not).  When pymunk's internal layout is not the expected one, the adapter falls back to the
public ``Space.step``: the results are the same, only slower.
"""

from __future__ import annotations

from typing import Any, Callable

from ..errors import ParameterError

__all__ = ["load_pymunk", "stepper"]


def load_pymunk() -> Any:
    """The ``pymunk`` module, or a :class:`~ebcage.errors.ParameterError` naming the extra.

    Examples
    --------
    >>> load_pymunk().Space  # doctest: +ELLIPSIS
    <class 'pymunk.space.Space'>
    """
    try:
        import pymunk
    except ImportError:  # pragma: no cover - depends on the environment
        raise ParameterError("physics validation needs pymunk: pip install pymunk") from None
    return pymunk


def stepper(space: Any) -> Callable[[float], None]:
    """A function ``step(dt)`` advancing ``space`` by ``dt``.

    The first call goes through ``space.step`` (which validates the bodies); later calls go
    straight to Chipmunk when the fast path is available.

    Examples
    --------
    >>> pymunk = load_pymunk()
    >>> space = pymunk.Space()
    >>> body = pymunk.Body(1.0, 1.0)
    >>> body.velocity = (1.0, 0.0)
    >>> space.add(body, pymunk.Circle(body, 0.1))
    >>> step = stepper(space)
    >>> for _ in range(10):
    ...     step(0.1)
    >>> round(body.position.x, 12)
    1.0
    """
    try:
        from pymunk._chipmunk_cffi import lib
        raw = space._space
        fast = lib.cpSpaceStep
    except (ImportError, AttributeError):  # pragma: no cover - another pymunk layout
        return space.step
    first = [True]

    def step(dt: float) -> None:
        if first[0]:
            first[0] = False
            space.step(dt)
        else:
            fast(raw, dt)
    return step
