"""Issue 25, workers end with their parent: SIGTERM (and SIGINT) to a command running worker
processes ends every one of them, waited for, before the command exits."""

import sys
import time

import pytest

import ebcage
from _processes import alive, descendants, signal_when_workers
from ebcage.library import scenes

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


@pytest.fixture(scope="module")
def cup_result(tmp_path_factory):
    path = tmp_path_factory.mktemp("res") / "cup.json"
    ebcage.synthesize(scenes.load("cup"), samples=20_000, seed=0).to_json(path)
    return path


def _check(rc, err, workers, word="terminated"):
    """Exit 143 after SIGTERM and 130 after SIGINT, a last line saying which, no worker left."""
    assert rc == (143 if word == "terminated" else 130), err
    assert f"ebcage: {word}; no result written" in err.strip().splitlines()[-1], err  # after a progress line
    assert "Traceback" not in err
    assert [p for p in workers if alive(p)] == []


def test_sigterm_to_simulate_ends_its_workers(cup_result, tmp_path):
    pytest.importorskip("pymunk")
    rc, err, workers = signal_when_workers(
        [sys.executable, "-m", "ebcage", "simulate", str(cup_result), "--jobs", "2", "--trials", "100000",
         "--out", str(tmp_path / "s.json")], workers=2)
    _check(rc, err, workers)
    assert not (tmp_path / "s.json").exists()


def test_sigint_to_simulate_ends_its_workers(cup_result):
    pytest.importorskip("pymunk")
    import signal
    rc, err, workers = signal_when_workers(
        [sys.executable, "-m", "ebcage", "simulate", str(cup_result), "--jobs", "2", "--trials", "100000"],
        workers=2, sig=signal.SIGINT)
    _check(rc, err, workers, "interrupted")


def test_sigterm_to_optimize_ends_its_workers(tmp_path):
    pytest.importorskip("optuna")
    rc, err, workers = signal_when_workers(
        [sys.executable, "-m", "ebcage", "optimize", "--gripper", "parallel-jaw", "--param",
         "opening=0.11:0.16,finger_length=0.05:0.1", "--part", "hex", "--trials", "50", "--samples", "2000000",
         "--threads", "1", "--jobs", "2", "--no-bracket", "--out", str(tmp_path / "o")], workers=2)
    _check(rc, err, workers)


def test_sigterm_to_robustness_simulate_ends_its_workers(tmp_path):
    """The pymunk pushes of ``robustness --simulate --jobs 2`` (``_workers.process_pool``): SIGTERM
    while they run ends both workers before the exit, and neither output is written."""
    pytest.importorskip("pymunk")
    out, fig = tmp_path / "rob.json", tmp_path / "rob.png"
    rc, err, workers = signal_when_workers(
        [sys.executable, "-m", "ebcage", "robustness", "v-push", "--samples", "20000", "--poses", "200000",
         "--simulate", "200000", "--jobs", "2", "--quiet", "--out", str(out), "--plot", str(fig)], workers=2)
    _check(rc, err, workers)
    assert not out.exists() and not fig.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no temporary file left either


def test_the_pool_helper_ends_its_workers_when_the_block_raises():
    import os

    from ebcage._workers import process_pool
    earlier = set(descendants(os.getpid()))  # processes left by earlier tests in this (xdist) worker
    with pytest.raises(KeyboardInterrupt):
        with process_pool(2) as ex:
            ex.submit(int).result()
            workers = [p for p in descendants(os.getpid()) if p not in earlier]
            assert len(workers) >= 2
            raise KeyboardInterrupt
    assert [p for p in workers if alive(p)] == []


def test_sigterm_to_a_batch_ends_its_cluster(tmp_path):
    pytest.importorskip("distributed")
    pytest.importorskip("pyarrow")
    (tmp_path / "b.yaml").write_text("parts: [tri1, hex]\ngrippers: [parallel-jaw]\noptions: {samples: 3000000}\n")
    rc, err, workers = signal_when_workers(
        [sys.executable, "-m", "ebcage", "batch", str(tmp_path / "b.yaml"), "--out", str(tmp_path / "r"),
         "--workers", "2", "--quiet"], workers=4)  # the nannies and their worker processes
    assert rc == 143, err  # SIGTERM exits 143 here as in every other command (a Ctrl-C 130)
    last = err.strip().splitlines()[-1]
    assert "Traceback" not in err and last.startswith("ebcage: terminated;") and "resume" in last, err
    # a job's own process (forked by a Dask worker, killed with it by PR_SET_PDEATHSIG) may take
    # a moment to be reaped after the command exits: a bounded number of looks
    for _ in range(100):
        if not any(alive(p) for p in workers):
            break
        time.sleep(0.05)
    assert [p for p in workers if alive(p)] == []
