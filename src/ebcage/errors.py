"""Exceptions raised by ebcage.

Every error caused by bad input derives from :class:`EbcageError` and from
:class:`ValueError`, so callers can catch either.  The command-line tool prints
their message on one line and exits with status 2.
"""

from __future__ import annotations


class EbcageError(ValueError):
    """Base class of all input errors raised by ebcage."""


class SceneError(EbcageError):
    """A scene file or dictionary is malformed (missing key, wrong type, bad value)."""


class GeometryError(SceneError):
    """A polygon is invalid (too few vertices, not finite, not simple, zero area)."""


class ParameterError(EbcageError):
    """A run parameter (sample count, copies, lambda, ...) is out of range."""


class MissingExtra(EbcageError, ImportError):
    """An optional dependency is not installed; the message names the pip extra that brings it
    (see :func:`ebcage._checks.need_extra`).
    """


class SoundnessError(RuntimeError):
    """A certified lower bound was contradicted (for example by an explicit escape path).

    This is never caused by bad input: it means a bug in ebcage, and the CLI reports it with
    exit status 3.  Please report the scene, the command and the seed.
    """
