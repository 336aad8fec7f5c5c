"""A batch through `--scheduler` on a `dask scheduler` and two `dask worker` processes that this
test starts on 127.0.0.1 (free ports) and shuts down; the table equals a local run's."""

import json
import os
import signal
import socket
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from ebcage.batch.run import run
from ebcage.batch.store import VOLATILE_COLUMNS, load, load_cages

distributed = pytest.importorskip("distributed")
DASK = Path(sys.executable).with_name("dask")
SPEC = {"name": "cluster", "seed": 5, "parts": ["hex", "tri1"], "grippers": ["parallel-jaw", "zymark"],
        "potentials": ["gravity"], "grid": {"gripper.opening": [0.12, 0.14]},
        "options": {"samples": 20_000, "filtration": "sharp"}}  # every job finds cages


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


@pytest.fixture
def dask_cluster(tmp_path):
    if not DASK.exists():
        pytest.skip("the dask command line is not installed")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    log = open(tmp_path / "dask.log", "w")
    common = dict(stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path, start_new_session=True)
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], **common)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen([str(DASK), "worker", address, "--host", "127.0.0.1", "--nthreads", "1",
                                           "--nworkers", "1", "--no-dashboard"], **common))
        with distributed.Client(address, timeout="60s") as client:
            client.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for p in reversed(procs):
            stop(p)
        log.close()


@pytest.mark.slow
def test_batch_through_scheduler_gives_the_local_table(tmp_path, dask_cluster, capsys):
    from ebcage.cli import main
    (tmp_path / "b.json").write_text(json.dumps(SPEC))
    # the command in this process: the point is the connection to the scheduler, not the process
    rc = main(["batch", str(tmp_path / "b.json"), "--out", str(tmp_path / "remote"), "--scheduler", dask_cluster,
               "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "8 run (8 done, 0 failed)" in out
    remote = load(tmp_path / "remote")
    assert (remote["cages"] > 0).all()  # every row's comparison below has cages
    assert set(remote["worker"]) <= {w for w in remote["worker"] if w.startswith("tcp://127.0.0.1:")}
    assert remote["worker"].nunique() == 2  # both workers took jobs
    # the local reference on threads of this process (the LocalCluster's own tables are
    # test_batch_run's): the same jobs, the same rows
    with ThreadPoolExecutor(2) as ex:
        run(SPEC, ex, out=tmp_path / "local", threads=1)
    local = load(tmp_path / "local")
    drop = [c for c in VOLATILE_COLUMNS if c in local.columns]
    assert remote.drop(columns=drop).equals(local.drop(columns=drop))
    rc, lc = load_cages(tmp_path / "remote"), load_cages(tmp_path / "local")
    assert rc.drop(columns="attempt_id").equals(lc.drop(columns="attempt_id")) and len(rc) > 0


def test_jobqueue_cluster_of_the_batch_file():
    pytest.importorskip("dask_jobqueue")
    from ebcage.batch.run import jobqueue_cluster
    from ebcage.batch.spec import BatchSpec
    from ebcage.errors import EbcageError
    local = {"host": "127.0.0.1", "dashboard_address": "127.0.0.1:0"}
    spec = BatchSpec.from_dict({"parts": ["hex"], "grippers": ["parallel-jaw"], "cluster": {
        "kind": "slurm", "jobs": 2, "options": {"cores": 4, "processes": 4, "memory": "8GB", "walltime": "01:00:00",
                                                "queue": "normal", "scheduler_options": local}}})
    with jobqueue_cluster(spec.data["cluster"]) as cluster:
        script = cluster.job_script()
    assert "#SBATCH" in script and "-p normal" in script and "-t 01:00:00" in script
    assert "--nworkers 4" in script and "--nthreads 1" in script
    with pytest.raises(EbcageError, match="cluster.options"):
        jobqueue_cluster({"kind": "pbs", "jobs": 1, "options": {"cores": 4, "memory": "1GB", "corez": 2,
                                                                "scheduler_options": local}})
