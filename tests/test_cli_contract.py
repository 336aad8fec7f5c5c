"""The command line keeps its contract on outputs and inputs (issue 11): every output path is
checked before any computation, nothing is clobbered, and result files feed other commands at
full precision."""

import json
import subprocess
import sys

import pytest

import ebcage
from _cli import call as _run
from _cli import run as _real_run
from ebcage.library import scenes

# The commands run in this process (``ebcage.cli.main``: the same statuses, stdout and stderr); the
# first bad output path, the input-overwrite refusal and the Ctrl-C tests run the real process.


@pytest.fixture(scope="module")
def cup_result(tmp_path_factory):
    path = tmp_path_factory.mktemp("res") / "cup.json"
    ebcage.synthesize(scenes.load("cup"), samples=20_000, seed=0).to_json(path)
    return path


@pytest.mark.parametrize("args, message", [
    (["synth", "cup", "--samples", "20000", "--plot", "fig.xyz"], "unsupported format"),
    (["synth", "cup", "--samples", "20000", "--plot", "fig.txt"], "unsupported format"),
    (["analyze", "cup", "--pose", "0", "0.05", "0", "--animate", "a.mp4"], "unsupported format"),
    (["synth", "cup", "--samples", "20000", "--out", "."], "is a directory"),
    (["synth", "cup", "--samples", "20000", "--out", "/dev/null"], "not a regular file"),
    (["synth", "cup", "--samples", "20000", "--out", "file.txt/r.json"], "not a directory"),
    (["synth", "cup", "--samples", "20000", "--save-scene", "s.txt"], "unsupported format"),
])
def test_bad_output_paths_fail_before_computing(tmp_path, args, message):
    (tmp_path / "file.txt").write_text("keep")
    res = (_real_run if args[-1] == "fig.xyz" else _run)(*args, cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert "samples" not in res.stderr  # refused before the run started
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]
    assert (tmp_path / "file.txt").read_text() == "keep"


def test_an_input_file_is_never_overwritten(tmp_path):
    scene = tmp_path / "cup.json"
    scene.write_text(json.dumps(scenes.load("cup").to_dict()))
    before = scene.read_bytes()
    res = _real_run("synth", str(scene), "--samples", "20000", "--out", str(scene))
    assert res.returncode == 2 and "input of this run" in res.stderr
    assert scene.read_bytes() == before


def test_analyze_takes_a_cage_of_a_result_at_full_precision(cup_result):
    d = json.loads(cup_result.read_text())
    x, y, th = d["cages"][0]["pose"]
    by_cage = _run("analyze", str(cup_result), "--cage", "1", "--samples", "20000", "--no-upper", "--quiet")
    by_pose = _run("analyze", "cup", "--pose", repr(x), repr(y), repr(th), "--samples", "20000", "--no-upper",
                   "--quiet")
    assert by_cage.returncode == 0, by_cage.stderr
    assert by_cage.stdout.splitlines()[0] == by_pose.stdout.splitlines()[0]
    res = _run("analyze", str(cup_result), "--cage", "99", "--quiet")
    assert res.returncode == 2 and "cage(s)" in res.stderr


def test_negative_numbers_in_exponent_notation_are_values():
    res = _run("analyze", "cup", "--pose", "-1e-05", "0.0498", "0", "--samples", "20000", "--no-upper", "--quiet")
    assert res.returncode == 0, res.stderr
    assert "pose (-1e-05" in res.stdout


def test_a_scene_where_a_result_is_expected_is_named(tmp_path):
    scene = tmp_path / "s.json"
    scene.write_text(json.dumps(scenes.load("cup").to_dict()))
    res = _run("analyze", str(scene), "--cage", "1")
    assert res.returncode == 2 and "scene file, not a result" in res.stderr


def test_a_scene_files_potential_can_be_overridden(tmp_path):
    out = tmp_path / "s.json"
    res = _run("synth", "v-gravity", "--potential", "push:direction=0,1,force=2", "--save-scene", str(out),
               "--samples", "20000", "--quiet")
    assert res.returncode == 0, res.stderr
    d = json.loads(out.read_text())
    assert d["potential"]["kind"] == "push" and d["potential"]["force"] == 2
    assert d["object"] == scenes.load("v-gravity").to_dict()["object"]


def _when_mapped(pid, library):
    """Waits until process ``pid`` has loaded a shared library whose path holds ``library``."""
    import time
    maps = f"/proc/{pid}/maps"
    for _ in range(600_000):  # a guard only: 10 minutes of 1 ms polls
        try:
            with open(maps) as f:
                if library in f.read():
                    return
        except FileNotFoundError:
            pytest.fail(f"process {pid} ended before it loaded {library}")
        time.sleep(0.001)
    pytest.fail(f"process {pid} never loaded {library}")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/PID/maps")
@pytest.mark.parametrize("delay", [0.0, 0.3, 1.0])
def test_ctrl_c_at_start_up_is_handled_too(delay):
    """A Ctrl-C while the command is still importing its modules exits 130 without a traceback,
    whatever the import it lands in.  The signal is sent ``delay`` after numpy's extension is
    loaded (the command's handlers are in place by then; nothing before them imports numpy), not
    after a time from the start: on a loaded machine the interpreter's own start-up can last longer
    than any fixed time.  0 lands inside numpy's import, which turns a Ctrl-C into an ImportError."""
    import signal
    import time

    from _processes import sigint_as_a_terminal_sends_it
    p = subprocess.Popen([sys.executable, "-m", "ebcage", "synth", "cup", "--samples", "200000", "--quiet"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=sigint_as_a_terminal_sends_it)
    _when_mapped(p.pid, "_multiarray_umath")
    time.sleep(delay)  # not a synchronisation: any moment of the start-up must be handled
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
