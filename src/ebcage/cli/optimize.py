"""``ebcage optimize``: gripper design optimisation on certified energies (Optuna)."""

from __future__ import annotations

import argparse

from ..errors import ParameterError


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("optimize", help="optimise gripper parameters on certified energies (Optuna)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    raise ParameterError("ebcage optimize is not available yet")
