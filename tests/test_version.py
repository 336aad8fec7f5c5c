"""The version is written once (src/ebcage/_version.py) and CHANGELOG.md follows it."""

import json
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest
from packaging.version import Version

import ebcage
from ebcage._version import __version__

ROOT = Path(__file__).resolve().parents[1]

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = pytest.importorskip("tomli")


def _released():
    """The released versions CHANGELOG.md lists, newest first."""
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    heads = re.findall(r"^## \[([^\]]+)\]", text, flags=re.M)
    assert heads and heads[0] == "Unreleased", "CHANGELOG.md starts with an [Unreleased] section"
    return [Version(v) for v in heads[1:]]


def test_pyproject_reads_the_version_from_the_version_module():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in meta["project"] and "version" in meta["project"]["dynamic"]
    source = meta["tool"]["scikit-build"]["metadata"]["version"]
    assert source["provider"] == "scikit_build_core.metadata.regex"
    assert (ROOT / source["input"]).resolve() == Path(sys.modules["ebcage._version"].__file__).resolve()
    # nowhere else in the package's sources is a version written
    literal = re.compile(r"""["']\d+\.\d+\.\d+(?:\.?(?:dev|a|b|rc)\d*)?["']""")
    for path in (ROOT / "src" / "ebcage").rglob("*.py"):
        if path.name != "_version.py":
            assert not literal.search(path.read_text(encoding="utf-8")), path


def test_changelog_releases_descend_and_the_version_is_the_latest_or_after_it():
    released = _released()
    assert released == sorted(released, reverse=True) and len(set(released)) == len(released)
    version = Version(__version__)
    assert version == released[0] or (version > released[0] and version.is_devrelease)
    assert ebcage.__version__ == __version__


def test_cli_reports_the_version():
    out = subprocess.run([sys.executable, "-m", "ebcage", "--version"], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == f"ebcage {__version__}"


def test_installed_metadata_has_the_version_when_installed_from_this_checkout():
    try:
        dist = metadata.distribution("ebcage")
    except metadata.PackageNotFoundError:
        pytest.skip("ebcage is not installed (run from the source tree)")
    url = json.loads(dist.read_text("direct_url.json") or "{}").get("url", "")
    if url != ROOT.as_uri():
        pytest.skip(f"the installed ebcage is built from {url or 'elsewhere'}, not from this checkout")
    assert dist.version == __version__
