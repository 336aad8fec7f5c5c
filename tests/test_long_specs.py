"""A part, gripper, scene or file spec longer than a file name may be (5,000 characters: the
system answers ENAMETOOLONG to any look-up of it) is refused by every command with one line and
exit 2, never a traceback: every "is this an existing file" on raw input goes through
``ebcage._files.is_file``/``exists``/``is_dir``, which answer False instead of raising."""

import os

import pytest

from ebcage import _files
from ebcage.cli import main

LONG = ["a" * 5000, "a" * 4995 + ".json", "a" * 4996 + ".stl", "d/" * 2499 + "x.urdf:opening=0.04",
        "parallel-jaw:finger_width=" + "x" * 5000]

#: Every place a command takes a spec or a file name; X is replaced by the long spec.
ARGV = {
    "synth scene": ["synth", "X", "--samples", "2000"],
    "synth object": ["synth", "--object", "X", "--gripper", "parallel-jaw", "--samples", "2000"],
    "synth gripper": ["synth", "--object", "tri1", "--gripper", "X", "--samples", "2000"],
    "synth potential": ["synth", "--object", "tri1", "--gripper", "parallel-jaw", "--potential", "X"],
    "synth out": ["synth", "cup", "--out", "X", "--samples", "2000"],
    "synth save-scene": ["synth", "--object", "tri1", "--gripper", "parallel-jaw", "--save-scene", "X",
                         "--scene-only"],
    "synth plot": ["synth", "cup", "--plot", "X", "--samples", "2000"],
    "demo out": ["demo", "--out", "X", "--samples", "2000"],
    "push scene": ["push", "X", "--samples", "2000"],
    "push object": ["push", "--object", "X", "--gripper", "parallel-jaw", "--samples", "2000"],
    "analyze scene": ["analyze", "X", "--pose", "0", "0", "0", "--no-upper"],
    "analyze gripper": ["analyze", "--object", "tri1", "--gripper", "X", "--pose", "0", "0", "0", "--no-upper"],
    "sweep scene": ["sweep", "X", "--param", "opening=0.1:0.2:2"],
    "sweep object": ["sweep", "--object", "X", "--gripper", "parallel-jaw", "--param", "opening=0.1:0.2:2"],
    "sweep gripper": ["sweep", "--object", "tri1", "--gripper", "X", "--param", "opening=0.1:0.2:2"],
    "simulate result": ["simulate", "X"],
    "robustness scene": ["robustness", "X"],
    "robustness gripper": ["robustness", "--object", "tri1", "--gripper", "X"],
    "robustness poses-file": ["robustness", "cup", "--poses-file", "X"],
    "batch file": ["batch", "X"],
    "batch summary": ["batch", "--summary", "X"],
    "optimize part": ["optimize", "--part", "X", "--trials", "1"],
    "optimize gripper": ["optimize", "--gripper", "X", "--trials", "1"],
    "optimize register": ["optimize", "--register", "X", "--trials", "1"],
    "report result": ["report", "X", "--out", "r.html"],
    "report scene": ["report", "res.json", "--scene", "X", "--out", "r.html"],
    "report simulation": ["report", "res.json", "--simulation", "X", "--out", "r.html"],
    "report out": ["report", "res.json", "--out", "X"],
    "studio scene": ["studio", "X", "--no-browser"],
    "studio gripper": ["studio", "--object", "tri1", "--gripper", "X", "--no-browser"],
    "import file": ["import", "X", "--out", "s.json"],
    "import object": ["import", "--object", "X", "--gripper", "parallel-jaw", "--out", "s.json"],
    "import gripper": ["import", "--object", "tri1", "--gripper", "X", "--out", "s.json"],
    "show scene": ["show", "X", "--out", "f.png"],
    "show object": ["show", "--object", "X", "--gripper", "parallel-jaw", "--out", "f.png"],
    "show gripper": ["show", "--object", "tri1", "--gripper", "X", "--out", "f.png"],
    "show package-path": ["show", "--object", "tri1", "--gripper", "X", "--package-path", "X"],
}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A folder with a small result file (res.json) for the commands that read one."""
    import ebcage
    d = tmp_path_factory.mktemp("long")
    ebcage.synthesize(ebcage.library.scenes.load("cup"), samples=2000, seed=0).to_json(d / "res.json")
    return d


@pytest.mark.parametrize("form", range(len(LONG)))
@pytest.mark.parametrize("case", list(ARGV))
def test_a_long_spec_is_one_line_exit_2(case, form, folder, capsys, monkeypatch):
    monkeypatch.chdir(folder)
    before = sorted(os.listdir(folder))
    argv = [LONG[form] if a == "X" else a for a in ARGV[case]] + ["--quiet"] * (case.split()[0] in
                                                                            ("synth", "push", "analyze", "sweep"))
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own refusal
        code = e.code
    err = capsys.readouterr().err
    assert code == 2, (case, err[:300])
    assert err.count("\n") == 1 and err.startswith("ebcage: error:"), (case, err[:600])
    assert sorted(os.listdir(folder)) == before  # nothing written


def test_the_helpers_answer_false_for_a_name_the_system_cannot_look_up():
    for name in LONG + ["a\0b"]:
        assert not _files.is_file(name) and not _files.exists(name) and not _files.is_dir(name)
    assert _files.is_file(__file__) and _files.exists(__file__) and _files.is_dir(os.path.dirname(__file__))


@pytest.mark.parametrize("uri", ["a" * 5000 + ".stl", "package://" + "p" * 5000 + "/m.stl",
                                 "package://pkg/" + "d/" * 2500 + "m.stl"])
def test_a_urdf_naming_a_mesh_longer_than_a_file_name_is_one_line(uri, tmp_path, capsys, monkeypatch):
    pytest.importorskip("yourdfpy")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "g.urdf").write_text(
        '<robot name="g"><link name="base"><collision><geometry>'
        f'<mesh filename="{uri}"/></geometry></collision></link></robot>')
    code = main(["show", "--object", "tri1", "--gripper", "g.urdf", "--out", "f.png"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("ebcage: error: gripper"), err[:600]
    assert not (tmp_path / "f.png").exists()
