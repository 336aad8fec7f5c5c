"""Every missing optional dependency gives the same one line (ebcage._checks.need_extra), shown
by running the commands with the extra hidden: a sitecustomize module installs an import
blocker for the named packages in a subprocess.
"""

import os
import subprocess
import sys
import textwrap

import pytest

from ebcage._checks import need_extra
from ebcage.errors import EbcageError, MissingExtra

BLOCKER = textwrap.dedent("""
    import os, sys
    HIDDEN = set(os.environ["EBCAGE_TEST_HIDE"].split(","))

    class Hide:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in HIDDEN:
                raise ModuleNotFoundError(f"No module named {name!r} (hidden by the test)", name=name)
            return None

    sys.meta_path.insert(0, Hide())
""")


def run_hidden(hidden, *args, cwd):
    site = cwd / "_site"
    site.mkdir(exist_ok=True)
    (site / "sitecustomize.py").write_text(BLOCKER)
    env = dict(os.environ, EBCAGE_TEST_HIDE=",".join(hidden),
               PYTHONPATH=os.pathsep.join([str(site)] + [p for p in sys.path if p]))
    return subprocess.run([sys.executable, "-m", "ebcage", *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=300)


def assert_missing(proc, package, extra):
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].endswith(f"needs {package}: pip install 'ebcage[{extra}]'"), lines[0]
    assert "Traceback" not in proc.stderr


def test_need_extra_is_one_error_class_and_line():
    with pytest.raises(MissingExtra) as info:
        need_extra("surely_not_installed_pkg", "mesh", "reading meshes", package="surely")
    assert isinstance(info.value, EbcageError) and isinstance(info.value, ImportError)
    assert str(info.value) == "reading meshes needs surely: pip install 'ebcage[mesh]'"


@pytest.fixture(scope="module")
def result_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("extras")
    proc = subprocess.run([sys.executable, "-m", "ebcage", "synth", "--object", "hex", "--gripper", "parallel-jaw",
                           "--samples", "3000", "--quiet", "--out", "r.json"], capture_output=True, text=True, cwd=d,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    (d / "sq.wkt").write_text("POLYGON ((0 0, 0.04 0, 0.04 0.02, 0 0.02, 0 0))")
    (d / "part.stl").write_text("solid x\nendsolid x\n")
    (d / "part.dxf").write_text("0\nEOF\n")
    (d / "part.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg"/>')
    (d / "hand.urdf").write_text("<robot name='h'/>")
    return d


@pytest.mark.parametrize("hidden, args, package, extra", [
    (["plotly"], ["report", "r.json", "--out", "r.html"], "plotly", "report"),
    (["jinja2"], ["report", "r.json", "--out", "r.html"], "jinja2", "report"),
    (["trimesh"], ["import", "--object", "part.stl", "--gripper", "parallel-jaw", "--out", "s.json"],
     "trimesh", "mesh"),
    (["ezdxf"], ["import", "--object", "part.dxf", "--gripper", "parallel-jaw", "--out", "s.json"], "ezdxf", "cad"),
    (["svgelements"], ["import", "--object", "part.svg", "--gripper", "parallel-jaw", "--out", "s.json"],
     "svgelements", "cad"),
    (["yourdfpy"], ["import", "--object", "hex", "--gripper", "hand.urdf", "--out", "s.json"], "yourdfpy", "urdf"),
    (["optuna"], ["optimize", "--part", "hex", "--trials", "1", "--samples", "1000", "--quiet", "--out", "o"],
     "Optuna", "optimize"),
])
def test_each_missing_extra_is_the_one_line(result_dir, hidden, args, package, extra):
    proc = run_hidden(hidden, *args, cwd=result_dir)
    assert_missing(proc, package, extra)
    assert not (result_dir / args[-1]).exists()  # nothing written


def test_the_blocker_hides_only_what_it_is_told(result_dir):
    proc = run_hidden(["plotly"], "import", "--object", "sq.wkt", "--gripper", "parallel-jaw", "--out", "w.json",
                      cwd=result_dir)
    assert proc.returncode == 0, proc.stderr
