"""Parameter sweeps (ebcage.library.sweep and ``ebcage sweep``): part and gripper parameters,
seeds with statistics, push reachability as in push_sweep, scene files, caps and bad input."""
import json
import math
import time

import numpy as np
import pytest

import ebcage
from ebcage import library as L
from ebcage.errors import ParameterError
from ebcage.library.sweep import MAX_SWEEP_RUNS, MAX_SWEEP_VALUES, parameter_sweep, parse_sweep_param
from ebcage.pushing import push_sweep

SAMPLES = 20_000  # about 2.5k draws in reach: every run of the L finds a reachable cage (asserted)


def main(argv):
    from ebcage.cli import main as cli_main  # imported here: the library tests do not need the CLI
    return cli_main(argv)


def test_parse_sweep_param_forms():
    p = parse_sweep_param("gripper.opening=0.08:0.16:5")
    assert (p.target, p.name, p.label) == ("gripper", "opening", "gripper.opening")
    assert p.values == pytest.approx([0.08, 0.10, 0.12, 0.14, 0.16])
    assert parse_sweep_param("opening=0.1:0.2:2").target == "gripper"  # the old form keeps its meaning
    p = parse_sweep_param("part.outer-radius=0.05:0.05:1")
    assert (p.target, p.name, p.values) == ("part", "outer_radius", [0.05])


@pytest.mark.slow
def test_part_parameter_over_two_seeds_matches_push_sweep():
    # independent reference: push_sweep with one direction applies the same reachability rule
    # through its own loop; each (value, seed) run must report its best reachable cage exactly
    r = parameter_sweep(parse_sweep_param("part.size=0.07:0.09:2"), "L", "parallel-jaw", "push:direction=0,1",
              samples=SAMPLES, seeds=2, seed=5)
    assert [row["value"] for row in r.rows] == pytest.approx([0.07, 0.09]) and r.seeds == [5, 6]
    for row in r.rows:
        assert row["part"] == f"L:size={row['value']:g}"
        scene = L.compose_scene(row["part"], "parallel-jaw", "push:direction=0,1")
        assert row["mass"] == scene.mass
        expected = []
        for run in row["runs"]:
            ref = push_sweep(scene, directions=1, angle_limit=0.0, samples=SAMPLES, seed=run["seed"])
            best = max((c.energy for c in ref.cages), default=0.0)
            assert run["best_energy"] == best and run["cages"] == len(ref.cages)
            assert run["unreachable"] == ref.stats["unreachable"]
            expected.append(best)
        assert row["mean"] == pytest.approx(np.mean(expected)) and row["std"] == pytest.approx(np.std(expected, ddof=1))
        assert (row["min"], row["max"]) == (min(expected), max(expected))
        assert row["min"] > 0  # the parallel jaw holds the L under pushing: a real comparison
    # the bigger L is a different part: different results
    assert r.rows[0]["runs"][0]["pose"] != r.rows[1]["runs"][0]["pose"]
    d = json.loads(json.dumps(r.to_dict()))  # JSON-clean
    assert d["parameter"] == "part.size" and d["unit"] == "m" and len(d["rows"][1]["runs"]) == 2


def test_unreachable_push_cages_are_dropped():
    # the hexagon (104.8 mm across the flats) is wider than zymark's mouth between the pads (90 mm):
    # synthesis finds a complete cage inside the pocket, but the gripper can never push it in there
    assert math.sqrt(3) * 0.0605 > 0.12 - 2 * 0.015
    scene = L.compose_scene("hex", "zymark", "push")
    POCKET_SAMPLES = 120_000  # enough for the pocket's complete cage at the workspace density
    plain = ebcage.synthesize(scene, samples=POCKET_SAMPLES, seed=0)
    inside = [c for c in plain.cages if abs(c.pose[1]) < 0.11 / 2]
    assert inside and all(c.complete for c in inside)
    spec = parse_sweep_param("gripper.pad_depth=0.015:0.015:1")
    run = parameter_sweep(spec, "hex", "zymark", "push", samples=POCKET_SAMPLES).rows[0]["runs"][0]
    assert run["unreachable"] >= len(inside) and run["cages"] + run["unreachable"] == len(plain.cages)
    assert math.isfinite(run["best_energy"]) and not run["complete"]  # the complete cage was dropped
    # without a push potential no reachability is asked for
    run = parameter_sweep(spec, "hex", "zymark", "none", samples=POCKET_SAMPLES).rows[0]["runs"][0]
    assert run["unreachable"] == 0 and run["complete"]


def test_friction_push_force_follows_each_part_mass():
    r = parameter_sweep(parse_sweep_param("part.size=0.06:0.1:2"), "L", "parallel-jaw",
                        "push:friction=0.3,gripper_mass=0.5", samples=2_000)
    for row in r.rows:
        m = L.parse_part_spec(row["part"])[1]
        assert row["mass"] == m and row["potential"]["force"] == pytest.approx(0.3 * (m + 0.5) * 9.81, rel=1e-12)
    assert r.rows[0]["potential"]["force"] != r.rows[1]["potential"]["force"]


def test_counts_are_capped_before_anything_runs():
    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match=f"COUNT must be at most {MAX_SWEEP_VALUES}"):
        parse_sweep_param("opening=0.08:0.16:100000000")
    assert time.perf_counter() - t0 < 0.5  # refused, not allocated
    p = parse_sweep_param(f"opening=0.08:0.16:{MAX_SWEEP_VALUES}")
    with pytest.raises(ParameterError, match=f"at most {MAX_SWEEP_RUNS} syntheses"):
        parameter_sweep(p, "hex", "parallel-jaw", seeds=11)
    with pytest.raises(ParameterError, match="seeds must be at most"):
        parameter_sweep(parse_sweep_param("opening=0.1:0.2:2"), "hex", "parallel-jaw", seeds=101)


def test_values_are_checked_before_any_synthesis(monkeypatch):
    import ebcage.library.sweep as sw
    calls = []
    monkeypatch.setattr(sw, "synthesize", lambda *a, **k: calls.append(1))
    with pytest.raises(ParameterError, match="part 'L': thickness must be < size"):
        parameter_sweep(parse_sweep_param("part.size=0.1:0.02:3"), "L", "parallel-jaw")  # the last value is too small
    assert calls == []


def _one_line_error(args, capsys):
    try:
        code = main(args)
    except SystemExit as e:  # argparse's own errors
        code = e.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("ebcage: error:"), err
    return err[0]


@pytest.mark.parametrize("extra, message", [
    (["--param", "opening=0.08:0.16:100000000"], "COUNT must be at most 1000"),
    (["--param", "opening=0.1:0.2:10", "--seeds", "101"], "--seeds must be at most 100"),
    (["--param", "opening=0.1:0.2"], "START:STOP:COUNT"),
    (["--param", "opening=a:b:3"], "numbers"),
    (["--param", "opening=0.1:inf:3"], "STOP must be finite"),
    (["--param", "opening=0.1:0.2:0"], "COUNT must be positive"),
    (["--param", "size=0.06:0.08:2"], "no parameter 'size'"),
    (["--param", "part.opening=0.1:0.2:2"], "write gripper.opening"),
    (["--param", "gripper.openin=0.1:0.2:2"], "did you mean 'opening'"),
    (["--param", "grip.opening=0.1:0.2:2"], "did you mean 'gripper'"),
    (["--param", "part.points=3:8:4"], "points must be an integer"),
    (["--param", "part.inner_radius=0.01:0.08:2"], "inner_radius must be < outer_radius"),
    (["--param", "opening=0.1:0.2:2", "--plot", "fig.txt"], "unsupported format '.txt'"),
    (["--param", "opening=0.1:0.2:2", "--out", "."], "is a directory"),
    (["--param", "opening=0.1:0.2:2", "--top", "3"], "unrecognized arguments: --top"),
])
def test_cli_bad_sweeps_give_one_line(extra, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    err = _one_line_error(["sweep", "--object", "star", "--gripper", "parallel-jaw", "--quiet",
                           "--samples", "2000"] + extra, capsys)
    assert message in err
    assert list(tmp_path.iterdir()) == []  # nothing written


@pytest.mark.parametrize("part, gripper, param", [
    ("star", "parallel-jaw:opening=0.1,xyz", "opening=0.1:0.2:3"),
    ("star", "parallel-jaw:opening=abc", "opening=0.1:0.2:3"),
    ("L:size=0.08,x", "parallel-jaw", "part.size=0.07:0.09:2"),
])
def test_cli_a_malformed_base_value_is_refused_as_synth_refuses_it(part, gripper, param, capsys, tmp_path,
                                                                   monkeypatch):
    """The swept parameter's value in the base spec is replaced, but a malformed one is still an
    error (it was silently dropped): the sweep's one line is synth's."""
    monkeypatch.chdir(tmp_path)
    err = _one_line_error(["sweep", "--object", part, "--gripper", gripper, "--param", param, "--quiet",
                           "--samples", "2000"], capsys)
    assert err == _one_line_error(["synth", "--object", part, "--gripper", gripper, "--quiet",
                                   "--samples", "2000"], capsys)
    assert "takes one number" in err or "must be a number" in err
    assert list(tmp_path.iterdir()) == []


def test_a_malformed_base_value_of_a_file_spec_is_refused():
    from ebcage.importing import FileSpecs
    from ebcage.importing.file_params import with_file_param
    with pytest.raises(ParameterError, match=r"^gripper hand.urdf: opening must be a number, got '0.1,xyz'$"):
        FileSpecs().with_param("hand.urdf:plane=y,z,opening=0.1,xyz", "opening", 0.2, "gripper")
    with pytest.raises(ParameterError, match=r"^object cup.stl: density must be a number, got 'heavy'$"):
        with_file_param("cup.stl:density=heavy", "density", 900.0, "part")
    assert with_file_param("hand.urdf:plane=y,z,opening=0.05", "opening", 0.07) == "hand.urdf:plane=y,z,opening=0.07"


def test_cli_a_valid_base_value_is_replaced_by_the_sweep(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["sweep", "--object", "star", "--gripper", "parallel-jaw:opening=0.12,finger_length=0.05",
                 "--param", "opening=0.1:0.2:2", "--samples", "2000", "--slices", "0", "--quiet",
                 "--out", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [r["value"] for r in rows] == [0.1, 0.2]
    assert [r["gripper"] for r in rows] == ["parallel-jaw:opening=0.1,finger_length=0.05",
                                            "parallel-jaw:opening=0.2,finger_length=0.05"]


@pytest.mark.parametrize("args, message", [
    (["sweep", "--object", "nope", "--gripper", "yumi", "--param", "travel=0:0.01:2"], "unknown part 'nope'"),
    (["sweep", "--object", "hex", "--param", "opening=0.1:0.2:2"], "gripper spec or a base scene"),
    (["sweep", "cup", "--object", "L", "--param", "opening=0.1:0.2:2"], "the gripper comes from the scene"),
    (["sweep", "cup", "--object", "L", "--gripper", "yumi", "--param", "travel=0:0.01:2"], "not all three"),
    (["sweep", "no-such-scene", "--gripper", "yumi", "--param", "travel=0:0.01:2"], "no-such-scene"),
])
def test_cli_bad_scene_choices(args, message, capsys):
    assert message in _one_line_error(args + ["--quiet", "--samples", "2000"], capsys)


def test_cli_refuses_to_write_over_the_scene_file(tmp_path, capsys):
    scene = tmp_path / "scene.json"
    text = json.dumps(L.compose_scene("hex", "yumi", "none").to_dict())
    scene.write_text(text)
    err = _one_line_error(["sweep", str(scene), "--gripper", "parallel-jaw", "--param", "opening=0.1:0.2:2",
                           "--out", str(scene), "--quiet"], capsys)
    assert "input of this run" in err and scene.read_text() == text


@pytest.mark.slow
def test_cli_scene_file_gives_the_part_and_potential(tmp_path, capsys):
    # the file's part and gravity potential, the library's gripper at each opening
    base = L.compose_scene("rect1", "yumi", "gravity:g=5")
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(base.to_dict()))
    out = tmp_path / "s.json"
    assert main(["sweep", str(path), "--gripper", "parallel-jaw:finger_length=0.06", "--param", "opening=0.1:0.12:2",
                 "--samples", "6000", "--quiet", "--out", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["potential"] == {"kind": "gravity", "g": 5.0}
    for row in d["rows"]:
        assert row["gripper"] == f"parallel-jaw:finger_length=0.06,opening={row['value']:g}"
        scene = ebcage.Scene(base.polygon, L.parse_gripper_spec(row["gripper"]), base.potential, base.mass)
        ref = ebcage.synthesize(scene, samples=6000, seed=0)
        assert row["runs"][0]["best_energy"] == (max(c.energy for c in ref.cages) if ref.cages else 0.0)


@pytest.mark.slow
def test_cli_two_seeds_table_json_and_plot_with_error_bars(tmp_path, capsys):
    out, fig = tmp_path / "s.json", tmp_path / "s.png"
    assert main(["sweep", "--object", "L", "--gripper", "parallel-jaw", "--potential", "push",
                 "--param", "part.size=0.07:0.09:2", "--seeds", "2", "--samples", str(SAMPLES), "--quiet",
                 "--out", str(out), "--plot", str(fig)]) == 0
    stdout = capsys.readouterr().out
    assert "2 seed(s)" in stdout and f"{SAMPLES} samples each" in stdout and "unreachable" in stdout
    d = json.loads(out.read_text())
    assert d["seeds"] == [0, 1] and all(len(r["runs"]) == 2 for r in d["rows"])
    for r in d["rows"]:
        e = [run["best_energy"] for run in r["runs"]]
        assert (r["min"], r["max"]) == (min(e), max(e)) and r["best_energy"] == pytest.approx(np.mean(e))
        assert f"{r['mean']:.6g}" in stdout
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from ebcage.plotting import plot_sweep
    f = plot_sweep(d)
    ax = f.axes[0]
    assert ax.get_ylim()[0] == 0.0 and "part.size (m)" == ax.get_xlabel() and "(J)" in ax.get_ylabel()
    bars = [c for c in ax.containers if c.__class__.__name__ == "ErrorbarContainer"]
    assert len(bars) == 1
    segments = bars[0].lines[2][0].get_segments()  # one vertical bar per value: min to max
    assert [tuple(np.round(s[:, 1], 12)) for s in segments] == [(round(r["min"], 12), round(r["max"], 12))
                                                               for r in d["rows"]]


def test_help_documents_the_design(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    text = capsys.readouterr().out
    from ebcage.options import ComplexOptions
    for phrase in ("part.size", "--seeds", "push", str(ComplexOptions.samples), "1000", "scene", ".pdf"):
        assert phrase in text
    assert "--top" not in text and "--threshold" in text


def test_plot_draws_complete_cages_on_the_edge_not_at_an_energy():
    from ebcage.plotting import plot_sweep

    def row(value, energies):
        finite = [e for e in energies if math.isfinite(e)]
        return {"value": value, "runs": [{"cages": 1, "best_energy": e} for e in energies],
                "mean": np.mean(finite) if finite else None, "min": min(finite, default=None),
                "max": max(finite, default=None), "complete_seeds": sum(map(math.isinf, energies))}
    d = {"parameter": "gripper.opening", "unit": "m", "part": "hex", "gripper": "yumi", "potential": {"kind": "none"},
         "seeds": [0, 1], "samples": 10, "rows": [row(0.1, [math.inf, math.inf]), row(0.2, [0.3, 0.5])]}
    ax = plot_sweep(d).axes[0]
    assert ax.get_ylim()[0] == 0.0 and ax.get_ylim()[1] > 0.5
    (marks,) = [c for c in ax.collections if c.get_label().startswith("complete cage")]
    assert marks.get_transform() != ax.transData  # placed in axes coordinates along the top
    assert marks.get_offsets().tolist() == [[0.1, 0.95]]
    assert ax.get_xlim()[0] < 0.1  # the edge marker stays in view


def test_a_file_sweep_reads_each_file_once_and_runs_each_point_as_synth_would(tmp_path, monkeypatch):
    """A 300-gon mesh part swept against the gripper's opening: the part file is read once (not
    once per value), and each point's scene is the one ``compose_scene`` makes for a ``synth`` of
    it (simplified soundly to the vertex budget, the exact part kept for the collision tests), so
    the sweep's best energy at each value is that synth's."""
    trimesh = pytest.importorskip("trimesh")
    from ebcage.importing import FileSpecs, compose, compose_scene
    trimesh.creation.cylinder(radius=0.02, height=0.02, sections=300).export(tmp_path / "disc.stl")
    part = str(tmp_path / "disc.stl")
    reads = []
    real = compose.load_part
    monkeypatch.setattr(compose, "load_part", lambda item, *a, **k: reads.append(item) or real(item, *a, **k))
    param = parse_sweep_param("gripper.opening=0.045:0.05:3")
    res = parameter_sweep(param, part, "parallel-jaw:finger_length=0.05", "gravity", samples=10_000, seed=3,
                          specs=FileSpecs())
    assert reads == [part]
    monkeypatch.undo()
    specs = FileSpecs()  # as the sweep's: the part read for the first value, kept for the others
    for v, row in zip(param.values, res.rows):
        single = compose_scene(part, f"parallel-jaw:finger_length=0.05,opening={v!r}", "gravity")
        assert single.original is not None and len(single.polygon) <= 120 < len(single.original.polygon)
        got = specs.scene(part, f"parallel-jaw:finger_length=0.05,opening={v!r}", None,
                          lambda mass: single.potential, "s")
        assert np.array_equal(got.polygon, single.polygon) and got.original is not None
        assert np.array_equal(got.original.polygon, single.original.polygon)
        best = ebcage.synthesize(single, samples=10_000, seed=3).cages
        assert row["runs"][0]["best_energy"] == (max(c.energy for c in best) if best else 0.0)
