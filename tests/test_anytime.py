"""Issue 12, item 4: the anytime mode refines until the best cage's bounds are within a target gap,
a time limit or a sample budget, says which stop ended it, is deterministic per seed and stays sound;
refined and anytime runs record how the bound grew (Result.history), through JSON and the schema."""

import json
import math

import numpy as np
import pytest

import ebcage
from ebcage.anytime import synthesize_to_gap
from ebcage.cli import main
from ebcage.library import scenes
from ebcage.library.scenes import cup_escape_energy
from ebcage.results import Result
from ebcage.synthesis import CageComplex
from test_schemas import RESULT, errors

H = 0.06  # the cup's wall height
# the loop's mechanics on the complex alone (with the slices the first pass is already tight)
CUP = dict(samples=20_000, seed=1, slices=0)


def history_without_seconds(res):
    return [{k: v for k, v in row.items() if k != "seconds"} for row in res.to_dict()["history"]]


@pytest.fixture(scope="module")
def cup_run():
    return synthesize_to_gap(scenes.load("cup"), target_gap=0.15, **CUP)


@pytest.mark.slow
def test_cup_stops_at_the_target_gap_and_every_round_is_sound(cup_run):
    s, res = scenes.load("cup"), cup_run
    rows = res.history
    assert res.anytime["stopped_by"] == "target_gap" and res.anytime["target_gap"] == 0.15
    # the first pass does not reach the target, so the loop refined; the last pass does
    assert len(rows) >= 2 and rows[0]["gap"] > 0.15 and rows[-1]["gap"] <= 0.15
    assert res.anytime["gap"] == rows[-1]["gap"] and res.anytime["rounds"] == len(rows) - 1
    # each round doubles the samples drawn
    assert [r["samples"] for r in rows] == [CUP["samples"] * 2 ** k for k in range(len(rows))]
    assert all(b["colliding"] > a["colliding"] for a, b in zip(rows, rows[1:]))
    for r in rows:
        exact = cup_escape_energy(s, H, r["pose"][1])  # u* of the round's best pose (analytic)
        assert r["lower"] <= exact * (1 + 1e-12)
        assert r["upper"] >= exact * (1 - 1e-9)
        assert r["gap"] == pytest.approx((r["upper"] - r["lower"]) / r["upper"], rel=1e-12)
    # the result is the last pass: its best cage carries the last row's bounds
    assert res.best.energy == rows[-1]["lower"] and res.best.upper == rows[-1]["upper"]
    assert res.parameters["samples"] == rows[-1]["samples"]
    assert res.timings["total"] >= rows[-1]["seconds"] > rows[0]["seconds"]


def test_with_the_slices_the_first_pass_meets_the_target():
    s = scenes.load("cup")
    res = synthesize_to_gap(s, target_gap=0.15, samples=20_000, seed=1)
    assert res.anytime["stopped_by"] == "target_gap" and res.anytime["rounds"] == 0
    exact = cup_escape_energy(s, H, res.best.pose[1])
    assert 0.9 * exact <= res.best.energy <= exact * (1 + 1e-12) and res.best.certified_by == "slices"


@pytest.mark.slow
def test_the_rounds_are_those_of_the_complex_and_deterministic_per_seed(cup_run):
    # independent of the loop: the complex built and refined by hand gives the same bounds
    cc = CageComplex(scenes.load("cup"), **CUP)
    lowers = [cc.cages().best.energy]
    for row in cup_run.history[1:]:
        cc.refine_round(cc.samples)
        lowers.append(cc.cages().best.energy)
        assert cc.samples == row["samples"] and cc.colliding == row["colliding"]
    assert lowers == [r["lower"] for r in cup_run.history]
    # the same seed (with another thread count) gives the same rounds and the same result
    again = synthesize_to_gap(scenes.load("cup"), target_gap=0.15, threads=1, **CUP)
    assert history_without_seconds(again) == history_without_seconds(cup_run)
    assert [c.to_dict() for c in again.cages] == [c.to_dict() for c in cup_run.cages]
    assert again.anytime == cup_run.anytime


@pytest.mark.slow
def test_history_round_trips_through_json_and_the_schema(cup_run, tmp_path):
    path = tmp_path / "anytime.json"
    cup_run.to_json(path)
    doc = json.loads(path.read_text())
    assert errors(RESULT, doc) == []
    back = Result.from_json(path)
    assert back.to_dict()["history"] == doc["history"] and back.anytime == cup_run.anytime
    assert [r["lower"] for r in back.history] == [r["lower"] for r in cup_run.history]
    np.testing.assert_array_equal(back.history[-1]["pose"], cup_run.history[-1]["pose"])
    # the report's rerun (for the whole diagram) redoes the first pass and each round: the same cages
    from ebcage.report.reading import read_result
    rerun = read_result(path)
    assert rerun.problems == [] and rerun.rerun.endswith(f"the same {len(cup_run.cages)} cage(s)")
    # a file of before the history (no 'history' key) still loads, with none
    del doc["history"], doc["anytime"]
    old = Result.from_dict(doc)
    assert old.history == [] and old.anytime is None and "history" not in old.to_dict()
    bad = dict(doc, history=[{"samples": -3}])
    with pytest.raises(ebcage.SceneError, match=r"history\[0\]\.samples"):
        Result.from_dict(bad)


def test_time_limit_stops_before_a_round_that_would_pass_it():
    res = synthesize_to_gap(scenes.load("v-push"), samples=20_000, seed=0, target_gap=1e-6, time_limit=0.5)
    assert res.anytime["stopped_by"] == "time_limit" and res.anytime["time_limit"] == 0.5
    assert len(res.history) == 1  # no round started: a doubling could not end within the limit


def test_complete_cage_stops_at_once_with_gap_zero():
    res = synthesize_to_gap(scenes.load("ring"), samples=20_000, seed=0, target_gap=0.05)
    assert res.best.complete and res.anytime["stopped_by"] == "complete" and res.anytime["gap"] == 0.0
    row = res.to_dict()["history"][0]
    assert row["complete"] and row["lower"] is None and row["upper"] is None and row["gap"] == 0.0


@pytest.mark.slow
def test_no_cage_keeps_refining_until_the_sample_budget():
    # beside a single convex finger u* = 0: no cage at any sample count, the gap stays unknown
    res = synthesize_to_gap(scenes.load("finger"), samples=10_000, seed=0, target_gap=0.1, max_samples=25_000)
    assert res.cages == [] and res.anytime["stopped_by"] == "max_samples" and res.anytime["gap"] is None
    assert [r["samples"] for r in res.history] == [10_000, 20_000, 25_000]  # the last round cut to the budget
    assert all(r["lower"] is None for r in res.history)


def test_refined_run_records_its_history():
    s = scenes.load("cup")
    res = ebcage.synthesize(s, samples=16_000, seed=3, refine=2)
    rows = res.history
    # the first pass draws (1 - refine_share) of the budget, the two rounds the rest in halves
    assert [r["samples"] for r in rows] == [9_600, 12_800, 16_000]
    assert rows[-1]["colliding"] == res.stats["colliding"] and rows[-1]["lower"] == res.best.energy
    assert [b["colliding"] - a["colliding"] for a, b in zip(rows, rows[1:])] == \
        [r["colliding"] for r in res.stats["refinement"]]
    m_g = s.mass * s.potential.g
    for r in rows:  # no pose beats the resting one, whose u* is m g H
        assert 0 < r["lower"] <= m_g * H * (1 + 1e-12) and r["upper"] is None
    assert [r["seconds"] for r in rows] == sorted(r["seconds"] for r in rows)
    # the bound before each round is the best cage of the complex at that round
    cc = CageComplex(s, samples=9_600, seed=3)
    assert cc.cages().best.energy == rows[0]["lower"]
    assert errors(RESULT, res.to_dict()) == []
    # a single pass has no history
    assert ebcage.synthesize(s, samples=8_000, seed=3).history == []


@pytest.mark.parametrize("kwargs, match", [
    (dict(target_gap=0), "target_gap must be positive"),
    (dict(target_gap=1), r"target_gap must be in \(0, 1\)"),
    (dict(target_gap=0.1, time_limit=0), "time_limit must be positive"),
    (dict(target_gap=0.1, max_samples=10), "max_samples must be >= 1000"),
    (dict(target_gap=0.1, escape_time_limit=-1), "escape_time_limit must be positive"),
    (dict(target_gap=0.1, on_round=3), "on_round must be callable"),
    (dict(target_gap=0.1, escape_planner="rrt"), "escape_planner"),
])
def test_bad_arguments_are_refused_naming_them(kwargs, match):
    with pytest.raises(ebcage.ParameterError, match=match):
        synthesize_to_gap(scenes.load("ring"), samples=1_000, **kwargs)


def cli(args, capsys):
    try:
        code = main(args)
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("extra, message", [
    (["--target-gap", "1"], "--target-gap must be in (0, 1), got 1"),
    (["--target-gap", "0"], "--target-gap must be in (0, 1), got 0"),
    (["--target-gap", "-0.2"], "--target-gap must be in (0, 1), got -0.2"),
    (["--target-gap", "0.1", "--time-limit", "0"], "--time-limit must be positive, got 0"),
    (["--target-gap", "0.1", "--time-limit", "-5"], "--time-limit must be positive, got -5"),
    (["--time-limit", "5"], "--time-limit applies to the anytime mode"),
    (["--target-gap", "0.1", "--max-samples", "1000"], "--max-samples (1000) is below --samples (20000)"),
    (["--target-gap", "wide"], "expected a number, got 'wide'"),
])
def test_cli_refuses_bad_target_and_limits_in_one_line(extra, message, capsys):
    code, out, err = cli(["synth", "ring", "--samples", "20000", *extra], capsys)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_cli_anytime_run_writes_its_history(tmp_path, capsys):
    out = tmp_path / "r.json"
    code, stdout, err = cli(["synth", "ring", "--samples", "20000", "--target-gap", "0.1", "--time-limit", "60",
                             "--out", str(out)], capsys)
    assert code == 0 and "round 0: 20000 samples, complete cage" in err
    assert "anytime: stopped by complete" in stdout
    doc = json.loads(out.read_text())
    assert doc["anytime"]["stopped_by"] == "complete" and doc["anytime"]["time_limit"] == 60
    assert [r["samples"] for r in doc["history"]] == [20_000] and math.isclose(doc["history"][0]["gap"], 0.0)
    assert errors(RESULT, doc) == []


@pytest.mark.slow
def test_a_round_too_large_for_the_memory_limit_is_halved_then_the_run_stops():
    from ebcage.options import estimate_memory
    s = scenes.load("v-push")
    first = CageComplex(s, samples=10_000, seed=0).colliding
    # the first pass fits, a doubling does not, half of one does (by the estimate refine_round checks)
    estimate = lambda n, c: estimate_memory(n, c, 2, s, True, 1)  # noqa: E731
    limit = 1.001 * estimate(15_000, first + 5_000)
    assert estimate(20_000, first + 10_000) > limit
    res = synthesize_to_gap(s, samples=10_000, seed=0, target_gap=1e-6, max_memory=limit)  # never reached
    rows = res.history
    assert res.anytime["stopped_by"] == "memory"
    assert rows[0]["colliding"] == first and rows[1]["samples"] == 15_000
    assert all(estimate(r["samples"], r["colliding"]) <= limit for r in rows)
