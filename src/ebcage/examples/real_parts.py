"""Real public part meshes, as robot-learning benchmarks ship them: the object meshes of the
``robosuite`` wheel on PyPI (MIT licence, Stanford Vision and Learning Lab and UT Robot
Perception and Learning Lab), which is too large (157 MB) to be a test dependency.  On first use
``pip download`` fetches that wheel (``--no-deps --only-binary``), its sha256 is checked, and the
few meshes below (with the licence) are unpacked into a cache folder (``$XDG_CACHE_HOME/ebcage``
or ``~/.cache/ebcage``; ``EBCAGE_DATA`` overrides it), as :mod:`ebcage.examples.real_drawings` does.

- ``cereal``: ``cereal.stl``, a cereal box 100 x 30 x 150 mm (a closed mesh of 114 faces).
- ``bread``: ``bread.stl``, a loaf 60 x 50 x 60 mm (104 faces).
- ``lemon``: ``lemon.stl``, a lemon 45 x 40 x 40 mm (528 faces).
- ``milk``: ``milk.stl``, a milk carton 44 x 44 x 160 mm with its gable top (242 faces).

Run: ``python -m ebcage.examples.real_parts --path NAME`` prints the mesh's file (for the
commands of docs/guide/ros-grippers.md).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Dict

from ._downloads import cache_dir, cached_files

__all__ = ["PARTS", "cache_dir", "path"]

# the pinned wheel as pip names it (a requirement, not a quoted version: ebcage's own version is
# written once, and tests/test_version.py looks for any other) and its sha256
WHEEL_PIN, WHEEL_SHA256 = "robosuite==1.5.2", "b9e02df55de8949739de6ba1d196d2ba59cf33c51a76efcfbe5c2f73cdcf99ce"
WHEEL = (*WHEEL_PIN.split("=="), WHEEL_SHA256)
#: name -> file in the wheel's ``robosuite/models/assets/objects/meshes`` folder
PARTS: Dict[str, str] = {
    "cereal": "cereal.stl",
    "bread": "bread.stl",
    "lemon": "lemon.stl",
    "milk": "milk.stl",
}
_MESHES = "robosuite/models/assets/objects/meshes/"


def path(name: str) -> Path:
    """The mesh file of part ``name`` (see :data:`PARTS`), downloaded on first use.

    Raises
    ------
    SystemExit
        With one line when pip cannot download the wheel or it is not the expected file.
    """
    name_, version, digest = WHEEL
    wanted = {_MESHES + f: f for f in PARTS.values()}
    wanted[f"{name_}-{version}.dist-info/licenses/LICENSE"] = "LICENSE"
    return cached_files(f"{name_}-{version}-meshes", WHEEL_PIN, digest, wanted, wheel=True) / PARTS[name]


def main(argv: Any = None) -> None:
    """``--path NAME``: print the file of one part."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 2 or args[0] != "--path" or args[1] not in PARTS:
        raise SystemExit(f"usage: python -m ebcage.examples.real_parts --path {'|'.join(PARTS)}")
    print(path(args[1]))


if __name__ == "__main__":
    main()
