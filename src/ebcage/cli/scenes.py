"""``ebcage scenes``: the built-in scenes, grippers and parts."""

from __future__ import annotations

import argparse

from ..library import list_library, scenes


def register(sub: "argparse._SubParsersAction") -> None:
    s = sub.add_parser("scenes", help="list the built-in scenes, grippers and parts")
    s.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    print("Built-in scenes (use the name in place of a scene file):")
    for name in scenes.names():
        s = scenes.load(name)
        print(f"  {name:<12s} part {len(s.polygon)} vertices, {len(s.gripper)} gripper polygon(s), "
              f"potential {s.potential.kind}")
    print()
    print(list_library())
    print("Compose with: ebcage synth --object PART --gripper SPEC --potential SPEC [--save-scene F.json]")
    return 0
