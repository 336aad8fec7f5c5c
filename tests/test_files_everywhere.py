"""Files wherever a library part or gripper is accepted: sweep, optimize, the Python Problem and
compose_scene take a file spec with its options, or a scene file; a real file name is never
read as a spec.
"""

import json

import numpy as np
import pytest
import shapely

from _cli import call, run
from ebcage.importing import compose_scene, split_file_spec
from ebcage.importing._options import spec_file

trimesh = pytest.importorskip("trimesh")


def run_cli(*args, cwd):
    """The command in this process (``ebcage.cli.main``); the wrong-unit warning's test, whose point
    is all a user's run says on stderr, runs the real process."""
    return call(*args, cwd=cwd, timeout=600)


@pytest.fixture()
def part_dir(tmp_path):
    trimesh.creation.box((0.06, 0.03, 0.02)).export(tmp_path / "part.stl")
    proc = run_cli("import", "--object", "part.stl", "--gripper", "parallel-jaw", "--out", "scene.json",
                   cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    return tmp_path


def test_sweep_takes_a_part_file(part_dir):
    proc = run_cli("sweep", "--object", "part.stl:units=m", "--gripper", "parallel-jaw", "--param",
                   "opening=0.07:0.09:2", "--samples", "2000", "--quiet", "--out", "sw.json", cwd=part_dir)
    assert proc.returncode == 0, proc.stderr
    rows = json.loads((part_dir / "sw.json").read_text())["rows"]
    assert [r["value"] for r in rows] == [0.07, 0.09]
    assert rows[0]["mass"] == rows[1]["mass"] > 0
    assert rows[0]["part"] == "part.stl:units=m"


def test_sweep_of_a_file_option_is_checked_by_the_files_reader(part_dir):
    proc = run_cli("sweep", "--object", "part.stl", "--gripper", "parallel-jaw", "--param",
                   "part.nonsense=1:2:2", "--samples", "2000", "--quiet", cwd=part_dir)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "nonsense" in proc.stderr


def test_problem_and_optimize_take_part_and_scene_files(part_dir):
    from ebcage.optimize.study import Problem, evaluate
    problem = Problem("parallel-jaw", {"opening": (0.07, 0.09)}, parts=[str(part_dir / "part.stl"),
                                                                        str(part_dir / "scene.json"), "hex"],
                      samples=2_000, potential="gravity")
    scenes = [problem.scene(p, {"opening": 0.08}) for p in problem.parts]
    box = shapely.box(-0.03, -0.015, 0.03, 0.015)
    for s in scenes[:2]:  # the STL's footprint, from the file and through the scene file
        assert shapely.Polygon(s.polygon).symmetric_difference(box).area < 1e-9
    assert len(scenes[2].polygon) == 6
    out = evaluate(problem, {"opening": 0.08})
    assert len(out["cases"]) == 3
    proc = run_cli("optimize", "--part", "part.stl", "--part", "scene.json", "--trials", "2", "--samples", "2000",
                   "--sampler", "random", "--jobs", "1", "--quiet", "--out", "opt", cwd=part_dir)
    assert proc.returncode == 0, proc.stderr
    assert (part_dir / "opt" / "report.json").is_file()


def test_compose_scene_takes_a_scene_file_as_part_or_gripper(part_dir):
    s = compose_scene(part_dir / "scene.json", "parallel-jaw:opening=0.1")
    assert shapely.Polygon(s.polygon).area == pytest.approx(0.06 * 0.03)
    g = compose_scene("hex", str(part_dir / "scene.json"))
    assert len(g.gripper) == 3


def test_an_existing_file_name_is_a_path_not_a_spec(tmp_path):
    trimesh.creation.box((0.04, 0.04, 0.01)).export(tmp_path / "a:units=mm.stl")
    name = str(tmp_path / "a:units=mm.stl")
    assert split_file_spec(name) == (name, {})
    assert spec_file("./a:b.json") == "./a:b.json"
    s = compose_scene(name, "parallel-jaw")
    assert np.ptp(s.polygon[:, 0]) == pytest.approx(0.04)  # metres: not read as units=mm


def test_a_scene_named_with_a_colon_is_not_overwritten(tmp_path):
    assert run_cli("import", "--object", "hex", "--gripper", "parallel-jaw", "--out", "a:b.json",
                   cwd=tmp_path).returncode == 0
    before = (tmp_path / "a:b.json").read_bytes()
    proc = run_cli("synth", "a:b.json", "--samples", "1000", "--out", "a:b.json", cwd=tmp_path)
    assert proc.returncode == 2 and "input" in proc.stderr
    proc = run_cli("synth", "./a:b.json", "--samples", "1000", "--out", "./a:b.json", cwd=tmp_path)
    assert proc.returncode == 2 and "input" in proc.stderr
    assert (tmp_path / "a:b.json").read_bytes() == before


def test_a_part_in_the_wrong_unit_gets_one_warning_line(tmp_path):
    trimesh.creation.box((3, 2, 1)).export(tmp_path / "small.stl")  # 3 mm drawn in mm, read as m: 3 m
    proc = run("import", "--object", "small.stl", "--gripper", "parallel-jaw", "--out", "big.json", cwd=tmp_path)
    assert proc.returncode == 0
    warned = [line for line in proc.stderr.splitlines() if "warn" in line.lower()]
    assert len(warned) == 1 and warned[0].startswith("ebcage: warning: object"), proc.stderr
    assert "3 m across with units=m" in proc.stderr and "units=mm|cm|m|in" in proc.stderr
    assert "Warning" not in proc.stderr  # not Python's warnings machinery
    proc = run_cli("import", "--object", "small.stl:units=in", "--gripper",
                   "parallel-jaw", "--out", "ok.json", cwd=tmp_path)
    assert proc.returncode == 0 and "warn" not in proc.stderr.lower()  # 76 mm across: plausible
    trimesh.creation.box((0.003, 0.002, 0.001)).export(tmp_path / "tiny.stl")
    proc = run_cli("import", "--object", "hex", "--gripper", "tiny.stl", "--out", "t.json", cwd=tmp_path)
    assert proc.returncode == 0 and "ebcage: warning: gripper" in proc.stderr and "3 mm across" in proc.stderr
