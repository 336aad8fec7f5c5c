"""The command-line tool: outputs, bad input (one line, exit 2, no traceback), determinism."""
import json
import sys

import pytest

import ebcage
from _cli import call
from _cli import run as _real_run
from ebcage.cli import main
from ebcage.library import scenes

TOP_FIELDS = {"scene", "samples", "colliding", "copies", "seed", "rho", "cages", "timings"}
TIMING_FIELDS = {"sampling", "triangulation", "alpha", "filtration", "persistence", "extraction", "total"}
CAGE_FIELDS = {"pose", "energy", "complete", "birth", "death", "persistence"}


def run(*args):
    """The command in this process (``ebcage.cli.main``): the outputs, statuses and messages are the
    point here; ``test_demo``, one bad scene file, one bad argument and the Ctrl-C test run the real
    ``python -m ebcage`` process."""
    return call(*args)


def test_synth_writes_result_and_plot(tmp_path):
    out, fig = tmp_path / "r.json", tmp_path / "f.png"
    p = run("synth", "cup", "--samples", "20000", "--seed", "3", "--out", str(out), "--plot", str(fig), "--quiet")
    assert p.returncode == 0, p.stderr
    d = json.loads(out.read_text())
    assert TOP_FIELDS <= set(d) and TIMING_FIELDS <= set(d["timings"])
    assert d["samples"] == 20000 and d["seed"] == 3 and d["copies"] == 2
    assert d["cages"], "the cup has a cage"
    for c in d["cages"]:
        assert CAGE_FIELDS <= set(c)
    energies = [c["energy"] for c in d["cages"]]
    assert energies == sorted(energies, reverse=True)
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the result embeds the scene, readable again
    s = ebcage.Scene.from_dict(d["scene"])
    assert s.name == "cup"


def test_complete_cage_energy_is_null(tmp_path):
    out = tmp_path / "r.json"
    assert main(["synth", "ring", "--samples", "60000", "--out", str(out), "--quiet"]) == 0
    d = json.loads(out.read_text())
    assert d["cages"] and all(c["energy"] is None and c["complete"] for c in d["cages"])


def test_demo(tmp_path):
    p = _real_run("demo", "--out", str(tmp_path), "--samples", "30000", "--quiet")
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "cup-result.json").exists() and (tmp_path / "cup.png").exists()
    assert "energy" in p.stdout


def _bad_scene(tmp_path, text):
    f = tmp_path / "bad.json"
    f.write_text(text)
    return str(f)


GOOD = scenes.load("cup").to_dict()


@pytest.mark.parametrize("text, message", [
    ("{not json", "invalid JSON"),
    (json.dumps({"gripper": GOOD["gripper"]}), "object"),
    (json.dumps({**GOOD, "object": {"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}}), "self-intersecting"),
    (json.dumps({**GOOD, "object": {"polygon": [[0, 0], [1, 0]]}}), "at least 3"),
    (json.dumps({**GOOD, "object": {"polygon": GOOD["object"]["polygon"], "mass": "heavy"}}), "object.mass"),
    (json.dumps({**GOOD, "object": {"polygon": GOOD["object"]["polygon"], "mass": -1}}), "positive"),
    (json.dumps({**GOOD, "gripper": {"polygons": []}}), "empty"),
    (json.dumps({**GOOD, "potential": {"kind": "magnetic"}}), "potential.kind"),
    (json.dumps({**GOOD, "potential": {"kind": "push"}}), "direction"),
    (json.dumps({**GOOD, "potential": {"kind": "push", "direction": [0, 0]}}), "non-zero"),
    (json.dumps([1, 2]), "JSON object"),
])
def test_bad_scene_files(tmp_path, text, message):
    runner = _real_run if message == "invalid JSON" else run
    p = runner("synth", _bad_scene(tmp_path, text), "--samples", "1000", "--quiet")
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr
    assert message in lines[0]


@pytest.mark.parametrize("args, message", [
    (["synth", "cup", "--samples", "0"], "positive integer"),
    (["synth", "cup", "--samples", "lots"], "positive integer"),
    (["synth", "cup", "--seed", "-1"], "non-negative"),
    (["synth", "cup", "--nu", "1.5"], "nu"),
    (["synth", "nowhere.json"], "cannot read"),
    (["synth", "no-such-scene"], "built-in"),
    (["synth", "cup", "--samples", "5"], "too few"),  # fewer than 10 can collide
])
def test_bad_arguments(args, message):
    p = (_real_run if args[-1] == "lots" else run)(*args, "--quiet")
    assert p.returncode == 2, p.stdout + p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr
    assert message in lines[0]


def test_api_raises_value_errors():
    s = scenes.load("cup")
    with pytest.raises(ValueError):
        ebcage.synthesize(s, samples=-5)
    with pytest.raises(ebcage.ParameterError):
        ebcage.synthesize(s, samples=1000, filtration="bogus")
    with pytest.raises(ebcage.SceneError):
        ebcage.Scene.from_dict({"object": {}})


def strip_timings(d):
    d = dict(d)
    d.pop("timings")
    return d


@pytest.mark.parametrize("name", ["cup", "v-gravity"])
def test_same_seed_same_result_whatever_the_threads(name):
    s = scenes.load(name)
    a = ebcage.synthesize(s, samples=40_000, seed=5, threads=1).to_dict()
    b = ebcage.synthesize(s, samples=40_000, seed=5, threads=2).to_dict()
    assert json.dumps(strip_timings(a)) == json.dumps(strip_timings(b))


def test_ctrl_c_stops_cleanly_and_writes_nothing(tmp_path):
    from _processes import interrupt_after
    out = tmp_path / "r.json"
    # interrupt once the run is under way: after the sampling stage reported itself
    rc, _, _, err = interrupt_after([sys.executable, "-m", "ebcage", "synth", "cup", "--samples", "1000000",
                                     "--out", str(out)], "sampling", "stderr", timeout=300)
    assert rc == 130
    assert "interrupted" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
