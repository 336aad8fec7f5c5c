"""``ebcage synth --save-scene``: the scene is written before the synthesis starts, and
``--scene-only`` writes it without synthesising (issue 11); bad paths are one-line errors."""
import json
import subprocess
import sys

import pytest

import ebcage
from _processes import interrupt_after
from ebcage.cli import main
from ebcage.synthesis import pipeline

COMPOSE = ["--object", "hex", "--gripper", "parallel-jaw:opening=0.12"]


def one_line_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


def test_scene_only_writes_the_scene_and_synthesises_nothing(tmp_path, monkeypatch, capsys):
    def no_synthesis(*args, **kwargs):
        raise AssertionError("--scene-only ran a synthesis")
    monkeypatch.setattr(pipeline, "synthesize", no_synthesis)  # what the command imports when it runs one
    scene = tmp_path / "hex.json"
    # a budget no synthesis could finish (or would be refused for): nothing is estimated or drawn
    assert main(["synth", *COMPOSE, "--save-scene", str(scene), "--scene-only", "--samples", "50000000"]) == 0
    captured = capsys.readouterr()
    assert "samples, seed" not in captured.err and f"wrote {scene}" in captured.out
    assert list(tmp_path.iterdir()) == [scene]
    s = ebcage.Scene.from_json(scene)
    assert len(s.polygon) == 6 and s.potential.kind == "none"


def test_saved_scene_is_byte_equal_to_the_full_runs(tmp_path):
    only, full, out = tmp_path / "only.json", tmp_path / "full.json", tmp_path / "r.json"
    assert main(["synth", *COMPOSE, "--save-scene", str(only), "--scene-only", "--quiet"]) == 0
    assert main(["synth", *COMPOSE, "--save-scene", str(full), "--samples", "20000", "--out", str(out),
                 "--quiet"]) == 0
    assert only.read_bytes() == full.read_bytes()
    # and it is the scene the run synthesised
    assert json.loads(out.read_text())["scene"] == json.loads(only.read_text())


def test_scene_is_written_before_the_synthesis_is_refused(tmp_path, capsys):
    scene = tmp_path / "cup.json"
    assert main(["synth", "cup", "--save-scene", str(scene), "--max-memory", "0.01", "--quiet"]) == 2
    assert "max-memory" in one_line_error(capsys)
    assert ebcage.Scene.from_json(scene).name == "cup"


def test_interrupted_run_keeps_the_saved_scene(tmp_path):
    scene, out = tmp_path / "cup.json", tmp_path / "r.json"
    # interrupt once the synthesis is under way
    rc, _, _, err = interrupt_after([sys.executable, "-m", "ebcage", "synth", "cup", "--samples", "1000000",
                                     "--save-scene", str(scene), "--out", str(out)], "sampling", "stderr",
                                    timeout=300)
    assert rc == 130 and f"kept {scene} (complete)" in err, err
    assert not out.exists()
    assert main(["synth", "cup", "--save-scene", str(tmp_path / "again.json"), "--scene-only"]) == 0
    assert scene.read_bytes() == (tmp_path / "again.json").read_bytes()


@pytest.mark.parametrize("extra, message", [
    ([], "give --save-scene too"),
    (["--save-scene", "{d}/s.json", "--out", "{d}/r.json"], "--out does not apply"),
    (["--save-scene", "{d}/s.json", "--plot", "{d}/f.png"], "--plot does not apply"),
    (["--save-scene", "{d}/s.json", "--upper-bound"], "--upper-bound does not apply"),
    (["--save-scene", "{d}/s.json", "--target-gap", "0.1"], "--target-gap does not apply"),
    (["--save-scene", "{d}/s.txt"], "unsupported format"),
    (["--save-scene", "{d}/folder.json"], "is a directory"),
])
def test_scene_only_bad_combinations(tmp_path, capsys, extra, message):
    (tmp_path / "folder.json").mkdir()
    args = [a.format(d=tmp_path) for a in extra]
    assert main(["synth", "cup", "--scene-only", *args]) == 2
    assert message in one_line_error(capsys)
    assert list(tmp_path.iterdir()) == [tmp_path / "folder.json"]  # nothing written
    assert list((tmp_path / "folder.json").iterdir()) == []


@pytest.mark.parametrize("scene_only", [True, False])
def test_save_scene_never_clobbers_the_input(tmp_path, capsys, scene_only):
    scene = tmp_path / "in.json"
    assert main(["synth", "cup", "--save-scene", str(scene), "--scene-only", "--quiet"]) == 0
    capsys.readouterr()
    before = scene.read_bytes()
    args = ["synth", str(scene), "--potential", "push:direction=0,1", "--save-scene", str(scene), "--quiet"]
    assert main(args + (["--scene-only"] if scene_only else ["--samples", "20000"])) == 2
    assert "input of this run" in one_line_error(capsys)
    assert scene.read_bytes() == before


def test_help_names_the_flag_and_ebcage_import():
    p = subprocess.run([sys.executable, "-m", "ebcage", "synth", "--help"], capture_output=True, text=True,
                       timeout=60)
    text = " ".join(p.stdout.split())
    assert p.returncode == 0 and "--scene-only" in text and "ebcage import" in text
