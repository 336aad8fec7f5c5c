"""Batches on a real Dask LocalCluster: rows equal `ebcage synth` runs, 1 and 2 workers give the
same tables, a killed batch resumes without redoing finished jobs, failures are rows."""

import faulthandler
import json
import os
import signal
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from ebcage.batch import jobs as batch_jobs
from ebcage.batch.run import BatchInterrupted, run, summary
from ebcage.batch.spec import BatchSpec
from ebcage.batch.store import VOLATILE_COLUMNS, load, load_cages
from ebcage.cli import main as cli_main

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

SAMPLES = 20_000  # about 2.8k draws near the gripper: each of the batch's jobs finds cages
SMALL = {"name": "small", "seed": 11, "parts": ["hex", "tri1", "L"], "grippers": ["parallel-jaw", "zymark"],
         "potentials": ["gravity"], "grid": {"gripper.opening": [0.12, 0.14]},
         "options": {"samples": SAMPLES, "filtration": "sharp"}}  # sharp: the fastest sound rule


def comparable(df):
    return df.drop(columns=[c for c in VOLATILE_COLUMNS if c in df.columns]).reset_index(drop=True)


def comparable_cages(df):
    return df.drop(columns=["attempt_id"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def local_cluster():
    """A LocalCluster of two workers on 127.0.0.1 (the batch's own, as ``run(..., workers=2)``
    starts it) shared by this module's batches on two workers, and shut down after them; the
    start-up itself is run's in test_one_and_two_workers_give_identical_tables and the CLI tests."""
    from ebcage.batch.run import dask_executor
    with dask_executor(workers=2) as (executor, threads):
        yield executor, threads


@pytest.fixture(scope="module")
def two_workers(tmp_path_factory, local_cluster):
    out = tmp_path_factory.mktemp("batch2")
    executor, threads = local_cluster
    res = run(SMALL, executor, out=out, threads=threads)
    assert (res.total, res.done, res.failed, res.skipped) == (12, 12, 0, 0)
    return out


@pytest.mark.slow
def test_every_row_equals_ebcage_synth_alone(two_workers, tmp_path):
    jobs = load(two_workers)
    cages = load_cages(two_workers)
    assert len(jobs) == 12 and set(jobs["status"]) == {"done"}
    assert sorted(jobs["gripper.opening"].unique()) == [0.12, 0.14]
    for row in jobs.itertuples(index=False):
        out = tmp_path / f"{row.job_id}.json"
        rc = cli_main(["synth", "--object", row.part, "--gripper", row.gripper, "--potential", row.potential,
                       "--samples", str(SAMPLES), "--seed", str(row.seed), "--filtration", "sharp", "--out", str(out),
                       "--quiet"])
        assert rc == 0
        alone = json.loads(out.read_text())
        mine = cages[cages["job_id"] == row.job_id].sort_values("rank")
        energies = [np.inf if c["energy"] is None else c["energy"] for c in alone["cages"]]
        assert list(mine["energy"]) == energies
        assert np.array_equal(mine[["x", "y", "theta"]].to_numpy(),
                              np.array([c["pose"] for c in alone["cages"]]).reshape(-1, 3))
        assert row.cages == len(alone["cages"]) and row.colliding == alone["colliding"]
        if energies:
            assert row.best_energy == energies[0]
        else:
            assert np.isnan(row.best_energy)
        full = json.loads((two_workers / row.result_path).read_text())
        assert full["result"]["cages"] == alone["cages"] and full["result"]["seed"] == row.seed
    assert (jobs["cages"] > 0).all()  # no row's comparison is vacuous


@pytest.mark.slow
def test_one_and_two_workers_give_identical_tables(two_workers, tmp_path):
    res = run(SMALL, out=tmp_path, workers=1)
    assert res.done == 12
    a, b = load(two_workers), load(tmp_path)
    assert comparable(a).equals(comparable(b))
    assert comparable_cages(load_cages(two_workers)).equals(comparable_cages(load_cages(tmp_path)))
    assert len(set(a["worker"])) == 2 and len(set(b["worker"])) == 1  # the runs really differed


def test_process_pool_executor_and_resume(tmp_path):
    spec = dict(SMALL, parts=["tri1"], grippers=["parallel-jaw"])
    with ProcessPoolExecutor(2) as ex:
        first = run(spec, ex, out=tmp_path, threads=1)
        assert (first.done, first.skipped) == (2, 0)
        before = load(tmp_path)
        again = run(spec, ex, out=tmp_path, threads=1)
    assert (again.done, again.failed, again.skipped) == (0, 0, 2)
    assert load(tmp_path).equals(before)  # nothing redone: same attempts, same rows
    # a grown batch runs only the new jobs
    with ProcessPoolExecutor(1) as ex:
        grown = run(dict(spec, parts=["tri1", "hex"]), ex, out=tmp_path, threads=1)
    assert (grown.done, grown.skipped) == (2, 2)
    after = load(tmp_path)
    kept = after[after["job_id"].isin(before["job_id"])]
    assert list(kept["attempt_id"]) == list(before["attempt_id"])


@pytest.mark.slow
def test_failing_jobs_are_rows_and_the_others_finish(tmp_path, local_cluster):
    (tmp_path / "bad.json").write_text("{ this is not json")
    # physics trials after synthesis; 10**6 trials take hours: that job must hit the time limit
    spec = {"parts": ["hex", "bad.json"], "grippers": ["parallel-jaw"], "potentials": ["gravity"],
            "options": {"samples": SAMPLES}, "analyses": ["synth", "simulate"],
            "simulate": {"ratios": [0.5, 2.0]}, "grid": {"simulate.trials": [2, 10 ** 6]}}
    (tmp_path / "b.json").write_text(json.dumps(spec))
    out = tmp_path / "r"
    executor, threads = local_cluster
    res = run(BatchSpec.from_file(tmp_path / "b.json"), executor, out=out, threads=threads, job_timeout=20.0)
    df = load(out).set_index(["part", "simulate.trials"])
    assert (res.total, res.done, res.failed) == (4, 1, 3), df[["status", "error"]]
    ok = df.loc[("hex", 2)]
    assert ok["status"] == "done" and ok["cages"] > 0 and ok["sim_trials"] == 4
    assert ok["sim_contradictions"] == 0  # no escape below the certified energy
    assert df.loc[("hex", 10 ** 6), "reason"] == "timeout"
    assert "time limit of 20 s" in df.loc[("hex", 10 ** 6), "error"]
    for n in (2, 10 ** 6):
        assert df.loc[("bad.json", n), "reason"] == "error"
        assert "invalid JSON" in df.loc[("bad.json", n), "error"]
    failed = json.loads((out / df.loc[("bad.json", 2), "result_path"]).read_text())
    assert failed["status"] == "failed" and "Traceback" in failed["detail"]
    text = summary(out)
    assert "timeout: 1" in text and "error: 2" in text
    # failed jobs are retried only when asked
    with ThreadPoolExecutor(1) as ex:
        assert run(BatchSpec.from_file(tmp_path / "b.json"), ex, out=out, job_timeout=20.0).skipped == 4
        again = run(BatchSpec.from_file(tmp_path / "b.json"), ex, out=out, retry_failed=True, job_timeout=0.5)
    assert (again.skipped, again.failed) == (1, 3)


def test_a_crashing_job_is_a_failed_row(tmp_path, monkeypatch):
    real = batch_jobs.run_job

    def crash_on_l(job, threads=1, worker=""):
        if job.part == "L":
            faulthandler.disable()  # no crash dump from the child on the test's stderr
            os.kill(os.getpid(), signal.SIGSEGV)  # what a crash in the core looks like
        return real(job, threads, worker)
    monkeypatch.setattr(batch_jobs, "run_job", crash_on_l)
    spec = dict(SMALL, parts=["L", "tri1"], grippers=["parallel-jaw"], grid={})
    with ThreadPoolExecutor(2) as ex:  # jobs fork from this process, so the patch applies
        res = run(spec, ex, out=tmp_path, threads=1)
    df = load(tmp_path).set_index("part")
    assert (res.done, res.failed) == (1, 1)
    assert df.loc["L", "reason"] == "crashed" and "SIGSEGV" in df.loc["L", "error"]
    assert df.loc["tri1", "status"] == "done"


def test_ctrl_c_in_the_api_keeps_finished_jobs(tmp_path):
    spec = dict(SMALL, parts=["tri1", "hex", "L"], grippers=["parallel-jaw"], grid={})
    calls = []

    def progress(p):
        calls.append(p)
        if p.done == 1:
            raise KeyboardInterrupt
    with ThreadPoolExecutor(1) as ex:
        with pytest.raises(BatchInterrupted) as e:
            run(spec, ex, out=tmp_path, threads=1, progress=progress)
    assert e.value.run.interrupted and e.value.run.done == 1
    assert list(load(tmp_path)["status"]) == ["done"]
    assert not list((tmp_path / "parts").iterdir())  # committed into the tables


def _read_until_done(proc, n):
    """Read the progress lines (one per finished job) until ``n`` jobs are done."""
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if f" {n} done," in line:
            return seen
    raise AssertionError("the batch ended before %d jobs were done:\n%s" % (n, "".join(seen)))


@pytest.mark.slow
def test_sigint_midway_then_resume_redoes_nothing(tmp_path, capsys):
    spec = dict(SMALL, parts=["hex", "tri1", "L"], grippers=["parallel-jaw"],
                grid={"gripper.opening": [0.12, 0.14]})
    (tmp_path / "b.json").write_text(json.dumps(spec))
    cmd = [sys.executable, "-m", "ebcage", "batch", str(tmp_path / "b.json"), "--out", str(tmp_path / "r"),
           "--workers", "1"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        _read_until_done(proc, 2)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err and "resume" in err
    first = load(tmp_path / "r")
    assert 2 <= len(first) < 6 and set(first["status"]) == {"done"}
    # the resume in this process: the signal and its exit status were the real entry point's
    assert cli_main(cmd[3:] + ["--quiet"]) == 0
    stdout = capsys.readouterr().out
    assert f"{6 - len(first)} run" in stdout and f"{len(first)} already in" in stdout
    final = load(tmp_path / "r")
    assert len(final) == 6 and set(final["status"]) == {"done"}
    kept = final.set_index("job_id").loc[first["job_id"], "attempt_id"]
    assert list(kept) == list(first["attempt_id"])  # the finished jobs were not run again


@pytest.mark.slow
def test_summary_and_figure(two_workers, tmp_path, capsys):
    from ebcage.batch.run import summary_tables
    rc = cli_main(["batch", "--summary", str(two_workers), "--plot", str(tmp_path / "summary.png")])
    assert rc == 0 and (tmp_path / "summary.png").stat().st_size > 10_000
    text = capsys.readouterr().out
    assert "12 job(s): 12 done, 0 failed" in text and "gripper.opening = 0.12: 6/6 done" in text
    jobs = load(two_workers)
    best = summary_tables(two_workers)["best"]
    for (part, gripper), g in jobs.groupby(["part_spec", "gripper_spec"]):
        expected = g["best_energy"].max()
        assert best.loc[part, gripper] == expected or (np.isnan(expected) and np.isnan(best.loc[part, gripper]))
    assert cli_main(["batch", "--summary", str(tmp_path)]) == 2  # not a results folder
