"""Scene and result files record their source files relative to themselves, with a digest, so a
folder of them moves between machines (issue 22 item 6)."""

import hashlib
import json
import shutil
import subprocess
import sys

import pytest

from ebcage._files import located_sources, portable_sources

trimesh = pytest.importorskip("trimesh")


def _ebcage(*args, cwd):
    return subprocess.run([sys.executable, "-m", "ebcage", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def test_source_paths_are_relative_to_the_file_and_carry_a_digest():
    data = {"name": "x", "source": {"object": {"file": "/a/b/parts/box.stl", "units": "mm"},
                                     "gripper": {"parts": [{"file": "/a/b/hand.svg"}, {"library": "pad"}]}},
            "other": {"file": "/not/a/source"}}
    out = portable_sources(data, "/a/b/scenes/s.json")
    assert out["source"]["object"] == {"file": "../parts/box.stl", "units": "mm"}   # no such file: no digest
    assert out["source"]["gripper"]["parts"] == [{"file": "../hand.svg"}, {"library": "pad"}]
    assert out["other"] == {"file": "/not/a/source"}                                # only under "source"
    assert data["source"]["object"]["file"] == "/a/b/parts/box.stl"                 # the input is not changed
    back = located_sources(out, "/a/b/scenes/s.json")
    assert back["source"]["object"]["file"] == "/a/b/parts/box.stl"


def test_an_imported_scene_moves_with_its_part(tmp_path):
    work = tmp_path / "project"
    (work / "parts").mkdir(parents=True)
    (work / "scenes").mkdir()
    part = work / "parts" / "box.stl"
    trimesh.creation.box((0.04, 0.03, 0.02)).export(part)
    scene_file = work / "scenes" / "box.json"
    r = _ebcage("import", "--object", part.resolve(), "--gripper", "parallel-jaw", "--out", scene_file, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = _ebcage("synth", scene_file, "--samples", "2000", "--slices", "0", "--out", work / "scenes" / "r.json",
                cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    digest = hashlib.sha256(part.read_bytes()).hexdigest()
    for name in ("box.json", "r.json"):
        text = (work / "scenes" / name).read_text()
        assert str(tmp_path) not in text                                          # no absolute path anywhere
        d = json.loads(text)
        src = (d["scene"] if "scene" in d else d)["source"]["object"]
        assert src["file"] == "../parts/box.stl" and src["sha256"] == digest

    moved = tmp_path / "elsewhere" / "project"
    shutil.move(str(work), str(moved))
    # read back from another working directory, and saved again beside it: still relative to the new file
    r = _ebcage("synth", moved / "scenes" / "box.json", "--samples", "2000", "--slices", "0",
                "--save-scene", moved / "box-copy.json", "--out", moved / "r2.json", cwd=tmp_path / "elsewhere")
    assert r.returncode == 0, r.stderr
    copy = json.loads((moved / "box-copy.json").read_text())
    assert copy["source"]["object"]["file"] == "parts/box.stl" and copy["source"]["object"]["sha256"] == digest
    from ebcage import Result, Scene
    assert Scene.from_json(moved / "scenes" / "box.json").source["object"]["file"] == str(moved / "parts" / "box.stl")
    assert Result.from_json(moved / "r2.json").scene.source["object"]["file"] == str(moved / "parts" / "box.stl")
