"""``ebcage demo``: the built-in cup scene, with a result file and a figure."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..library import scenes
from ._common import WRITTEN, add_run_options
from .synth import run_synthesis

#: --out names a folder
OUTPUT_FOLDERS = ("out",)


def register(sub: "argparse._SubParsersAction") -> None:
    d = sub.add_parser("demo", help="run the built-in cup scene and write a result and a figure")
    add_run_options(d)
    d.add_argument("--out", default="demo-output", metavar="DIR", help="output folder (default demo-output)")
    d.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    scene = scenes.load("cup")
    res = run_synthesis(args, scene)
    out = Path(args.out)
    res.to_json(out / "cup-result.json")
    WRITTEN.append(str(out / "cup-result.json"))
    res.plot(out / "cup.png")
    WRITTEN.append(str(out / "cup.png"))
    print(res.summary())
    u_star = scene.mass * scene.potential.g * 0.06
    if res.best is not None and not res.best.complete:
        print(f"analytic escape energy of the resting disk: m g H = {u_star:.4f} J; "
              f"best certified lower bound {res.best.energy:.4f} J ({res.best.energy / u_star:.0%})")
    print(f"wrote {out / 'cup-result.json'} and {out / 'cup.png'}")
    return 0
