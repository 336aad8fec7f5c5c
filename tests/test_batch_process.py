"""The job process of batch.jobs.execute: reused by one thread's jobs of one run, replaced after
a crash or a timeout and for another run, and giving the same outcome as a direct call."""

import copy
import faulthandler
import os
import signal
import time

import pytest

from ebcage.batch import jobs as batch_jobs
from ebcage.batch.spec import BatchSpec

SPEC = {"name": "p", "seed": 3, "parts": ["hex", "tri1"], "grippers": ["parallel-jaw"], "potentials": ["gravity"],
        "options": {"samples": 20_000, "filtration": "sharp"}}


@pytest.fixture
def jobs(monkeypatch):
    """Two small jobs; run_job patched (before any job process forks) to report its process."""
    real = batch_jobs.run_job

    def run_job(job, threads=1, worker=""):
        if job.content["options"].get("threshold") == 99.0:  # the crash marker of a test
            faulthandler.disable()
            os.kill(os.getpid(), signal.SIGSEGV)
        out = real(job, threads, worker)
        out["row"]["pid"] = os.getpid()
        return out
    monkeypatch.setattr(batch_jobs, "run_job", run_job)
    return BatchSpec.from_dict(SPEC).jobs()


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_one_process_per_run_and_the_same_outcome(jobs):
    a = batch_jobs.execute(jobs[0].to_dict(), session="run-1")
    b = batch_jobs.execute(jobs[1].to_dict(), session="run-1")
    assert a["row"]["status"] == b["row"]["status"] == "done"
    assert a["row"]["pid"] == b["row"]["pid"] != os.getpid()  # reused, not this process
    direct = batch_jobs.run_job(jobs[1])
    assert b["cages"] == direct["cages"] and b["result"]["result"]["cages"] == direct["result"]["result"]["cages"]
    c = batch_jobs.execute(jobs[0].to_dict(), session="run-2")
    assert c["row"]["pid"] != a["row"]["pid"] and c["cages"] == a["cages"]
    assert not alive(a["row"]["pid"])  # the first run's process has ended and was reaped


def test_crash_and_timeout_take_only_their_process(jobs):
    ok = batch_jobs.execute(jobs[0].to_dict(), session="run-3")
    crash = copy.deepcopy(jobs[1].to_dict())
    crash["content"]["options"]["threshold"] = 99.0
    bad = batch_jobs.execute(crash, session="run-3")
    assert bad["row"]["reason"] == "crashed" and "SIGSEGV" in bad["row"]["error"]
    assert not alive(ok["row"]["pid"])
    again = batch_jobs.execute(jobs[0].to_dict(), session="run-3")
    assert again["row"]["status"] == "done" and again["row"]["pid"] != ok["row"]["pid"]
    t0 = time.perf_counter()
    late = batch_jobs.execute(jobs[1].to_dict(), timeout=0.05, session="run-3")
    assert late["row"]["reason"] == "timeout" and time.perf_counter() - t0 < 5
    assert not alive(again["row"]["pid"])
    after = batch_jobs.execute(jobs[1].to_dict(), session="run-3")
    assert after["row"]["status"] == "done" and after["cages"]


def test_a_process_that_ended_between_jobs_is_replaced(jobs):
    first = batch_jobs.execute(jobs[0].to_dict(), session="run-4")
    os.kill(first["row"]["pid"], signal.SIGKILL)  # e.g. killed by the machine's OOM killer while idle
    while True:  # until it has died (it stays a zombie: its parent reaps it)
        with open(f"/proc/{first['row']['pid']}/stat") as f:
            if f.read().split()[2] in "ZX":
                break
    second = batch_jobs.execute(jobs[1].to_dict(), session="run-4")
    assert second["row"]["status"] == "done" and second["row"]["pid"] != first["row"]["pid"]


@pytest.mark.timeout(180)
def test_concurrent_threads_see_their_own_crashes(jobs):
    from concurrent.futures import ThreadPoolExecutor
    crash = copy.deepcopy(jobs[1].to_dict())
    crash["content"]["options"]["threshold"] = 99.0
    todo = [crash if k % 2 else jobs[0].to_dict() for k in range(8)]
    with ThreadPoolExecutor(4) as ex:  # job processes forked from four threads at once
        outs = list(ex.map(lambda d: batch_jobs.execute(d, session="run-5"), todo))
    assert [o["row"]["status"] for o in outs] == ["done", "failed"] * 4
    assert all(o["row"]["reason"] == "crashed" for o in outs[1::2])
    assert len({o["cages"][0]["energy"] for o in outs[::2]}) == 1
