"""Real public DXF drawings, as CAD programs export them: the example files of the
``cad-to-shapely`` source distribution on PyPI (MIT licence, Jon Robinson), which its wheel
leaves out.  On first use ``pip download`` fetches that sdist (``--no-deps --no-binary``), its
sha256 is checked, and the few drawings below (with the licence) are unpacked into a cache
folder (``$XDG_CACHE_HOME/ebcage`` or ``~/.cache/ebcage``; ``EBCAGE_DATA`` overrides it).

- ``i-beam``: ``200ub22_R12dxf_linesandarcs.dxf``, a 200UB22.3 steel I-beam section in mm
  (4 ARCs, 2 LINEs, 2 open POLYLINEs): depth 202, flanges 133 x 7, web 5, root radius 8.9.
- ``hollow-section``: ``hollow_section_micro_gaps.dxf``, an aluminium extrusion profile of 86
  LINEs and 74 ARCs whose chains miss each other by up to 0.85 micrometres, around one hollow.
- ``solidworks-l``: ``simplelines_from_solidworks.dxf``, six LINEs from SolidWorks: an L with
  100 mm legs, 10 mm thick.

Run: ``python -m ebcage.examples.real_drawings --path NAME`` prints the drawing's file (for the
commands of docs/guide/cad-and-files.md).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Dict

from ._downloads import cache_dir, cached_files

__all__ = ["DRAWINGS", "cache_dir", "path"]

#: The source distribution: (name, version, sha256 of its .tar.gz).
# the pinned sdist as pip names it (a requirement, not a quoted version: ebcage's own version is
# written once, and tests/test_version.py looks for any other) and its sha256
SDIST_PIN, SDIST_SHA256 = "cad-to-shapely==0.3.3", "3db045717636e8e255ac436c7edf03bf376f39ae3d59855398bd97fbf49367c1"
SDIST = (*SDIST_PIN.split("=="), SDIST_SHA256)
#: name -> file in the sdist's ``example_files`` folder
DRAWINGS: Dict[str, str] = {
    "i-beam": "200ub22_R12dxf_linesandarcs.dxf",
    "hollow-section": "hollow_section_micro_gaps.dxf",
    "solidworks-l": "simplelines_from_solidworks.dxf",
}


def path(name: str) -> Path:
    """The file of drawing ``name`` (see :data:`DRAWINGS`), downloaded on first use.

    Raises
    ------
    SystemExit
        With one line when pip cannot download the sdist or it is not the expected file.
    """
    name_, version, digest = SDIST
    top = f"{name_.replace('-', '_')}-{version}"
    wanted = {f"{top}/example_files/{f}": f for f in DRAWINGS.values()} | {f"{top}/LICENSE": "LICENSE"}
    return cached_files(top, SDIST_PIN, digest, wanted, wheel=False) / DRAWINGS[name]


def main(argv: Any = None) -> None:
    """``--path NAME``: print the file of one drawing."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 2 or args[0] != "--path" or args[1] not in DRAWINGS:
        raise SystemExit(f"usage: python -m ebcage.examples.real_drawings --path {'|'.join(DRAWINGS)}")
    print(path(args[1]))


if __name__ == "__main__":
    main()
