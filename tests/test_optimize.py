"""Design optimisation (ebcage.optimize.study): evaluations against direct runs, constraints,
determinism, resuming from storage, user grippers, parallel evaluation and the CLI."""
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from ebcage.cli import main
from ebcage.errors import ParameterError
from ebcage.library import compose_scene
from ebcage.optimize.space import Range, default_ranges, gap_and_opening, parse_ranges, register_gripper
from ebcage.optimize.study import Problem, evaluate, run_study
from ebcage.pushing import push_sweep
from ebcage.synthesis import synthesize

SMALL = dict(parts=["hex"], samples=8_000)  # 8,000: each design evaluated here has a certified cage


def u_gripper(width=0.14, depth=0.08, wall=0.015):
    """A U of three rectangles (a user's parametric gripper, at module level so it pickles)."""
    h, t = width / 2, wall
    return ([[-h - t, -depth / 2 - t], [h + t, -depth / 2 - t], [h + t, -depth / 2], [-h - t, -depth / 2]],
            [[-h - t, -depth / 2], [-h, -depth / 2], [-h, depth / 2], [-h - t, depth / 2]],
            [[h, -depth / 2], [h + t, -depth / 2], [h + t, depth / 2], [h, depth / 2]])


def test_ranges_and_gaps():
    r = default_ranges("parallel-jaw")
    assert r["opening"] == Range(0.06, 0.18) and set(r) == {"opening", "finger_width", "finger_length",
                                                             "palm_thickness"}
    assert default_ranges("yumi")["travel"] == Range(0.0, 0.025)        # the library's own bounds
    assert parse_ranges("opening=0.1:0.2:0.05")["opening"].grid(10) == [0.1, 0.15, 0.2]
    for bad in ("opening", "opening=0.2:0.1", "opening=a:b", "opening=0.1:0.2,opening=0.1:0.3"):
        with pytest.raises(ParameterError):
            parse_ranges(bad)
    from ebcage.library import four_disc
    gap, opening = gap_and_opening(four_disc(disc_radius=0.02, ring_radius=0.09))
    assert gap == pytest.approx(np.sqrt(2) * 0.09 - 0.04, abs=2e-3)   # 32-gons: within a vertex
    assert opening == pytest.approx(2 * 0.09 - 0.04, abs=2e-3)


@pytest.mark.slow
def test_evaluation_equals_a_direct_run():
    n = 8_000  # equality at any count; at 8,000 each case still has a certified cage (asserted)
    p = Problem("parallel-jaw", {"opening": (0.11, 0.16)}, fixed={"finger_length": 0.08}, seed=3, parts=["hex"],
                samples=n)
    out = evaluate(p, {"opening": 0.13})
    scene = compose_scene("hex", "parallel-jaw:opening=0.13,finger_length=0.08", "push:direction=0,1")
    ref = push_sweep(scene, 1, 0.0, samples=n, seed=3)
    assert out["feasible"] and out["value"] == ref.best.energy > 0
    assert out["gap"] == pytest.approx(0.13) and out["opening"] == pytest.approx(0.13)
    # several seeds: each case's mean over the complexes
    p2 = Problem("parallel-jaw", {"opening": (0.11, 0.16)}, fixed={"finger_length": 0.08}, seed=3, seeds=2,
                 parts=["hex"], samples=n)
    other = push_sweep(scene, 1, 0.0, samples=n, seed=4).best.energy
    assert other > 0
    assert evaluate(p2, {"opening": 0.13})["value"] == pytest.approx((ref.best.energy + other) / 2, rel=1e-12)
    # worst and mean over two parts, gravity
    p3 = Problem("parallel-jaw", {"opening": (0.11, 0.16)}, parts=["hex", "tri1"], potential="gravity",
                 aggregate="mean", samples=n)
    e = [synthesize(compose_scene(part, "parallel-jaw:opening=0.14", "gravity"), samples=n, seed=0).best.energy
         for part in ("hex", "tri1")]
    assert e[0] > 0 and e[1] > 0
    assert evaluate(p3, {"opening": 0.14})["value"] == pytest.approx(np.mean(e), rel=1e-12)


def test_geometric_constraints_skip_the_evaluation():
    p = Problem("parallel-jaw", {"opening": (0.05, 0.16)}, min_gap=0.1, max_opening=0.15, **SMALL)
    narrow = evaluate(p, {"opening": 0.08})
    assert not narrow["feasible"] and narrow["value"] == 0.0 and narrow["cases"] == []
    assert narrow["constraints"][0] == pytest.approx(0.02)
    assert not evaluate(p, {"opening": 0.155})["feasible"]
    assert evaluate(p, {"opening": 0.14})["feasible"]
    with pytest.raises(ParameterError, match="both searched and fixed"):
        Problem("parallel-jaw", {"opening": (0.1, 0.2)}, fixed={"opening": 0.1})
    with pytest.raises(ParameterError, match="unknown gripper"):
        Problem("parallel-jaws", {"opening": (0.1, 0.2)})


@pytest.mark.slow
def test_deterministic_and_resumable(tmp_path):
    # 8,000 samples: 13 evaluations, each a certified cage (0.048-0.083 J, as at 24,000)
    p = Problem("parallel-jaw", {"opening": (0.11, 0.16), "finger_length": (0.04, 0.1)}, **SMALL)
    a = run_study(p, 4, seed=7, threads=1)
    b = run_study(p, 4, seed=7, threads=1)
    assert [t.params for t in a.study.trials] == [t.params for t in b.study.trials]
    assert [t.value for t in a.study.trials] == [t.value for t in b.study.trials]
    assert all(t.value > 0 for t in a.study.trials)  # the values compared are not all the same 0
    url = f"sqlite:///{tmp_path / 'study.db'}"
    first = run_study(p, 3, seed=7, storage=url, study_name="pj", threads=1)
    assert len(first.study.trials) == 3 and first.evaluated == 3
    before = [t.params for t in first.study.trials]
    again = run_study(p, 5, seed=7, storage=url, study_name="pj", threads=1)
    assert again.evaluated == 2 and len(again.study.trials) == 5
    assert [t.params for t in again.study.trials[:3]] == before
    assert again.best_value == max(t.value for t in again.study.trials)
    done = run_study(p, 5, seed=7, storage=url, study_name="pj", threads=1)
    assert done.evaluated == 0
    other = Problem("parallel-jaw", {"opening": (0.11, 0.15)}, **SMALL)
    with pytest.raises(ParameterError, match="another problem"):
        run_study(other, 5, storage=url, study_name="pj")


@pytest.mark.slow
def test_user_gripper_and_parallel_evaluations():
    register_gripper("u-test", u_gripper, {"width": (0.11, 0.16), "depth": (0.04, 0.12)})
    p = Problem("u-test", parts=["hex"], samples=8_000)
    with ProcessPoolExecutor(2) as ex:
        res = run_study(p, 4, seed=1, executor=ex, jobs=2, threads=1)
    done = [t for t in res.study.trials if t.state.name == "COMPLETE"]
    assert len(done) == 4
    for t in done[:2]:   # the same number as the design evaluated here
        assert t.value == evaluate(p, t.params, threads=1)["value"]
    assert any(t.value > 0 for t in done[:2])  # not two designs without a cage
    assert res.best_spec.startswith("u-test:depth=")


@pytest.mark.slow
def test_tpe_at_least_as_good_as_a_fine_grid_with_fewer_evaluations(monkeypatch):
    # the problem: parallel-jaw opening and finger length for one part, here the grasp
    # success probability under the robot test's pose noise, on a 6 x 5 lattice of designs
    lattice = {"opening": Range(0.11, 0.16, step=0.01), "finger_length": Range(0.04, 0.12, step=0.02)}
    p = Problem("parallel-jaw", lattice, parts=["hex"], samples=24_000, objective="success", threshold=0.03,
                poses=2000)
    # an evaluation is a function of its design (test_user_gripper_and_parallel_evaluations): the
    # designs TPE picks from the lattice were evaluated by the grid already, and are not run again
    import ebcage.optimize.study as study_module
    outcomes = {}

    def evaluate_once(problem, params, threads=0):
        key = tuple(sorted(params.items()))
        if key not in outcomes:
            outcomes[key] = evaluate(problem, params, threads)
        return outcomes[key]
    monkeypatch.setattr(study_module, "evaluate", evaluate_once)
    grid = run_study(p, 1000, sampler="grid", grid_points=1000, threads=1)
    assert len(grid.study.trials) == 30
    values = sorted(t.value for t in grid.study.trials)
    assert values[0] == 0.0 and 0.0 < grid.best_value < 1.0    # not a flat landscape
    assert len(outcomes) == 30
    tpe = run_study(p, 15, seed=0, threads=1)
    assert len(tpe.study.trials) == 15 < len(grid.study.trials)
    assert tpe.best_value >= grid.best_value


@pytest.mark.slow
def test_cli_outputs(tmp_path, capsys):
    out = tmp_path / "study"
    rc = main(["optimize", "--gripper", "parallel-jaw", "--param", "opening=0.11:0.16,finger_length=0.05:0.1",
               "--part", "hex", "--trials", "4", "--samples", "8000", "--threads", "1", "--sim-trials", "2",
               "--ratios", "0.5", "--time-limit", "5", "--out", str(out), "--quiet"])
    assert rc == 0
    for name in ("trials.csv", "trials.parquet", "report.json", "best_gripper.txt", "best_scene.json",
                 "history.png", "importance.png", "best.png"):
        assert (out / name).stat().st_size > 0, name
    rep = json.loads((out / "report.json").read_text())
    b = rep["bracket"][0]
    assert b["lower"] is not None and (b["upper"] is None or b["lower"] <= b["upper"])
    assert b["retention"][0]["ratio"] == 0.5 and b["retention"][0]["rate"] == 1.0   # below the certified bound
    spec = (out / "best_gripper.txt").read_text().strip()
    assert spec == rep["best_spec"] and spec.startswith("parallel-jaw:finger_length=")
    import pandas as pd
    assert len(pd.read_parquet(out / "trials.parquet")) == 4
    assert main(["optimize", "--param", "opening=0.2:0.1", "--quiet"]) == 2
    assert "range" in capsys.readouterr().err


@pytest.mark.slow
def test_cli_on_the_batch_dask_executor(tmp_path):
    pytest.importorskip("distributed")
    db = tmp_path / "s.db"
    args = ["optimize", "--param", "opening=0.11:0.16", "--fixed", "finger_length=0.08", "--trials", "3",
            "--samples", "8000", "--scheduler", "local", "--jobs", "2", "--storage", f"sqlite:///{db}",
            "--study-name", "d", "--no-bracket", "--quiet"]
    assert main(args) == 0
    import optuna
    study = optuna.load_study(study_name="d", storage=f"sqlite:///{db}")
    done = [t for t in study.trials if t.state.name == "COMPLETE"]
    assert len(done) == 3
    p = Problem("parallel-jaw", {"opening": (0.11, 0.16)}, fixed={"finger_length": 0.08}, parts=["hex"],
                samples=8_000)
    assert done[0].value == evaluate(p, done[0].params, threads=1)["value"] > 0
