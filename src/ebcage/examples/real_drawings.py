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

import hashlib
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path
from typing import Any, Dict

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


def cache_dir() -> Path:
    """Where the drawings are kept: ``EBCAGE_DATA``, else ``$XDG_CACHE_HOME/ebcage``, else ``~/.cache/ebcage``."""
    if os.environ.get("EBCAGE_DATA"):
        return Path(os.environ["EBCAGE_DATA"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "ebcage"


def _unpack(target: Path) -> None:
    """Download the sdist with pip, check it, and unpack the drawings and the licence into ``target``."""
    name, version, digest = SDIST
    with tempfile.TemporaryDirectory() as tmp:
        r = subprocess.run([sys.executable, "-m", "pip", "download", "--no-deps", "--no-binary", ":all:", "-q",
                            "-d", tmp, f"{name}=={version}"], capture_output=True, text=True, timeout=600)
        archives = sorted(Path(tmp).glob("*.tar.gz"))
        if r.returncode != 0 or len(archives) != 1:
            raise SystemExit(f"ebcage: error: pip could not download {name}=={version}: "
                             f"{(r.stderr.strip().splitlines() or ['no archive'])[-1]}")
        if hashlib.sha256(archives[0].read_bytes()).hexdigest() != digest:
            raise SystemExit(f"ebcage: error: {archives[0].name} is not the expected file (sha256 differs)")
        staging = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}."))
        top = f"{name.replace('-', '_')}-{version}"
        wanted = {f"{top}/example_files/{f}": f for f in DRAWINGS.values()} | {f"{top}/LICENSE": "LICENSE"}
        with tarfile.open(archives[0]) as tar:
            for member in tar.getmembers():
                if member.name in wanted and member.isfile():
                    source = tar.extractfile(member)
                    assert source is not None
                    (staging / wanted[member.name]).write_bytes(source.read())
        if {p.name for p in staging.iterdir()} != set(wanted.values()):
            shutil.rmtree(staging)
            raise SystemExit(f"ebcage: error: {archives[0].name} lacks some of {', '.join(DRAWINGS.values())}")
        try:
            staging.rename(target)  # atomic: a parallel run that won leaves its copy
        except OSError:
            shutil.rmtree(staging)


def path(name: str) -> Path:
    """The file of drawing ``name`` (see :data:`DRAWINGS`), downloaded on first use.

    Raises
    ------
    SystemExit
        With one line when pip cannot download the sdist or it is not the expected file.
    """
    target = cache_dir() / f"{SDIST[0].replace('-', '_')}-{SDIST[1]}"
    if not target.is_dir():
        target.parent.mkdir(parents=True, exist_ok=True)
        _unpack(target)
    return target / DRAWINGS[name]


def main(argv: Any = None) -> None:
    """``--path NAME``: print the file of one drawing."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 2 or args[0] != "--path" or args[1] not in DRAWINGS:
        raise SystemExit(f"usage: python -m ebcage.examples.real_drawings --path {'|'.join(DRAWINGS)}")
    print(path(args[1]))


if __name__ == "__main__":
    main()
