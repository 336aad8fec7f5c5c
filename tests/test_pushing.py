"""Push-grasp synthesis: sweep of directions over one complex, reachability, force model."""
import json
import math

import numpy as np
import pytest

import ebcage
from ebcage import Potential, Scene
from ebcage.cli import main
from ebcage.library import scenes
from ebcage.pushing import approach_is_free, push_sweep


def test_part_pushed_into_v_along_its_axis_is_caged():
    res = push_sweep(scenes.load("v-push"), directions=1, samples=30_000, seed=0)
    assert res.cages and res.best.energy > 0 and math.isfinite(res.best.energy)
    assert all(c.reachable for c in res.cages)


def test_part_pushed_away_from_v_has_no_reachable_cage():
    s = scenes.load("v-push")
    away = s.with_potential(Potential("push", direction=(0.0, -1.0)))
    res = push_sweep(away, directions=3, angle_limit=0.3, samples=100_000, seed=0)
    assert res.cages == []


def test_reachability_rejects_an_approach_through_a_finger():
    s = scenes.load("cup")
    inside = (0.0, 0.05 * np.cos(np.pi / 32) + 1e-3, 0.0)
    assert approach_is_free(s, inside, (0.0, 1.0))       # straight up out of the cup
    assert not approach_is_free(s, inside, (1.0, 0.0))   # sideways through the wall
    assert not approach_is_free(s, inside, (0.0, -1.0))  # down through the floor


def test_nominal_direction_equals_plain_synthesis():
    s = scenes.load("v-push")
    sweep = push_sweep(s, directions=5, samples=30_000, seed=2)
    plain = ebcage.synthesize(s, samples=30_000, seed=2)
    nominal = [c for c in sweep.cages if c.angle == 0.0]
    reachable = [c for c in plain.cages if approach_is_free(s, c.pose, s.potential.direction)]
    assert nominal  # the lists compared are not empty
    assert [(tuple(c.pose), c.energy) for c in nominal] == [(tuple(c.pose), c.energy) for c in reachable]
    assert len(sweep.timings["per_direction"]) == 5


def test_friction_force_model():
    d = scenes.load("v-push").to_dict()
    d["object"]["mass"] = 0.8
    d["potential"] = {"kind": "push", "direction": [0, 2], "friction": 0.25, "gripper_mass": 0.5}
    s = Scene.from_dict(d)
    assert s.potential.force == pytest.approx(0.25 * (0.8 + 0.5) * 9.81)
    assert s.potential.direction == (0.0, 1.0)
    again = Scene.from_dict(s.to_dict())
    assert again.potential.force == pytest.approx(s.potential.force)
    res = push_sweep(s, directions=1, samples=30_000, seed=0)
    assert res.cages
    for c in res.cages:
        assert c.energy == pytest.approx(c.normalized_energy * s.potential.force)


def test_cli_push_output(tmp_path):
    out, fig = tmp_path / "p.json", tmp_path / "p.png"
    assert main(["push", "v-push", "--samples", "30000", "--directions", "3", "--quiet",
                 "--out", str(out), "--plot", str(fig)]) == 0
    d = json.loads(out.read_text())
    assert d["cages"]
    for c in d["cages"]:
        assert {"direction", "angle", "normalized_energy", "reachable"} <= set(c)
        assert abs(np.hypot(*c["direction"]) - 1) < 1e-12 and c["reachable"]
    energies = [c["energy"] for c in d["cages"]]
    assert energies == sorted(energies, reverse=True)
    assert fig.exists()


def test_push_needs_a_push_potential():
    with pytest.raises(ebcage.ParameterError):
        push_sweep(scenes.load("cup"), samples=1000)


def test_cli_composes_scenes_from_the_library_and_saves_them(tmp_path):
    saved, out = tmp_path / "scene.json", tmp_path / "r.json"
    assert main(["push", "--object", "L", "--gripper", "parallel-jaw:opening=0.12", "--potential",
                 "push:direction=0,1", "--samples", "30000", "--directions", "3", "--quiet",
                 "--save-scene", str(saved), "--out", str(out)]) == 0
    s = Scene.from_json(saved)
    assert s.potential.kind == "push" and len(s.gripper) >= 2
    d = json.loads(out.read_text())
    assert d["cages"] and d["cages"][0]["energy"] > 0
    # the saved scene reproduces the run
    assert main(["push", str(saved), "--samples", "30000", "--directions", "3", "--quiet",
                 "--out", str(tmp_path / "again.json")]) == 0
    again = json.loads((tmp_path / "again.json").read_text())
    assert [c["energy"] for c in again["cages"]] == [c["energy"] for c in d["cages"]]


def test_cli_sweep_of_a_gripper_parameter(tmp_path):
    out, fig = tmp_path / "s.json", tmp_path / "s.png"
    assert main(["sweep", "--object", "hex", "--gripper", "four-disc", "--potential", "none",
                 "--param", "ring_radius=0.08:0.12:3", "--samples", "20000", "--quiet",
                 "--out", str(out), "--plot", str(fig)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [r["value"] for r in rows] == pytest.approx([0.08, 0.10, 0.12])
    assert rows[0]["complete"]  # discs close round the hexagon
    assert fig.exists()


@pytest.mark.parametrize("args, message", [
    (["synth", "--object", "hex"], "--gripper"),
    # a scene with --object/--gripper is an override now (tests/test_cli_contract.py); a bad one errs
    (["synth", "cup", "--object", "nope"], "nope"),
    (["synth", "--object", "nope", "--gripper", "yumi"], "nope"),
    (["sweep", "--object", "hex", "--gripper", "four-disc", "--param", "ring_radius=1:2"], "START:STOP:COUNT"),
])
def test_cli_composition_errors(args, message, capsys):
    assert main(args + ["--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
