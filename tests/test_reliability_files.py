"""Issue 25, data loss: an output is never a file the run reads, references included, and the
folders a batch or a report writes are their own (no symbolic link written through, no path
taken from a table leaving the folder)."""

import json
import os

import numpy as np
import pytest

from _cli import call as _run  # in this process: the refusals are the point
from _cli import one_job_results
from _cli import refused as _one_line
from _cli import run as _real_run  # the real process, once per file
from _urdf import palm_and_mesh_finger

trimesh = pytest.importorskip("trimesh")




@pytest.fixture()
def files(tmp_path):
    trimesh.creation.box([0.03, 0.03, 0.02]).export(tmp_path / "box.stl")
    trimesh.creation.box([0.02, 0.10, 0.04]).export(tmp_path / "finger.stl")
    (tmp_path / "refs.json").write_text(json.dumps({
        "name": "refs", "object": {"file": "box.stl"}, "gripper": "parallel-jaw:opening=0.06",
        "potential": {"kind": "none"}}))
    (tmp_path / "h.urdf").write_text(palm_and_mesh_finger())
    return tmp_path


def _unchanged(files, *names):
    return {n: (files / n).read_bytes() for n in names}


@pytest.mark.parametrize("args, victim", [
    (["synth", "refs.json", "--samples", "20000", "--out", "box.stl"], "box.stl"),  # a scene's reference
    (["synth", "refs.json", "--samples", "20000", "--save-scene", "./refs.json"], "refs.json"),
    (["synth", "--object", "hex", "--gripper", "h.urdf", "--samples", "20000", "--out", "finger.stl"],
     "finger.stl"),  # a URDF's mesh
    (["synth", "--object", "box.stl", "--gripper", "parallel-jaw", "--samples", "20000", "--plot",
      "link.png"], "box.stl"),  # a figure whose name is a link to the part
])
def test_a_file_read_through_a_reference_is_never_overwritten(files, args, victim):
    if "h.urdf" in args:
        pytest.importorskip("yourdfpy")
    os.symlink(files / "box.stl", files / "link.png")
    before = _unchanged(files, victim)
    res = _run(*args, cwd=files)
    assert "input of this run" in _one_line(res)
    assert _unchanged(files, *before) == before


def test_a_reference_through_a_symbolic_link_is_recognised(files):
    os.symlink(files / "box.stl", files / "alias.stl")
    before = _unchanged(files, "box.stl")
    res = _run("synth", "refs.json", "--samples", "20000", "--out", "alias.stl", cwd=files)
    assert "input of this run" in _one_line(res)
    assert _unchanged(files, "box.stl") == before


def test_the_poses_file_of_robustness_is_an_input(tmp_path):
    poses = tmp_path / "p.csv"
    poses.write_text("0,0,0\n0.001,0,0\n")
    before = poses.read_bytes()
    res = _real_run("robustness", "cup", "--poses-file", poses, "--samples", "20000", "--out", poses)
    assert "input of this run" in _one_line(res)
    assert poses.read_bytes() == before


def test_the_writers_refuse_recorded_inputs_in_the_api(tmp_path):
    from ebcage._files import inputs_read, note_input, tracking_inputs, write_text_atomic
    from ebcage.errors import ParameterError
    f = tmp_path / "in.stl"
    f.write_text("solid")
    with tracking_inputs():
        note_input(f)
        assert inputs_read() == [str(f.resolve())]
        with pytest.raises(ParameterError, match="input of this run"):
            write_text_atomic(tmp_path / "in.stl", "x")
    assert f.read_text() == "solid"
    write_text_atomic(f, "y")  # outside a tracked run, the library writes where it is told
    assert f.read_text() == "y"


# ------------------------------------------------------------------ batch folders
@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return one_job_results(tmp_path_factory.mktemp("batch"), "b.yaml")


def test_a_symlinked_lock_is_not_written_through(results, tmp_path):
    import shutil
    folder = tmp_path / "results"
    shutil.copytree(results / "results", folder)
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    (folder / ".lock").unlink(missing_ok=True)
    os.symlink(victim, folder / ".lock")
    res = _run("batch", results / "b.yaml", "--out", folder, "--quiet")
    assert "symbolic link" in _one_line(res)
    assert victim.read_text() == "keep"
    from ebcage.batch.store import Store
    from ebcage.errors import ParameterError
    with pytest.raises(ParameterError, match="symbolic link"):
        Store(folder)


def test_a_symlinked_table_is_not_written_through(results, tmp_path):
    import shutil
    folder = tmp_path / "results"
    shutil.copytree(results / "results", folder)
    victim = tmp_path / "victim.parquet"
    victim.write_bytes(b"keep")
    (folder / "jobs.parquet").rename(folder / "real.parquet")
    os.symlink(victim, folder / "jobs.parquet")
    from ebcage._files import write_bytes_atomic
    from ebcage.errors import ParameterError
    with pytest.raises(ParameterError, match="symbolic link"):
        write_bytes_atomic(folder / "jobs.parquet", b"new", follow_links=False)
    assert victim.read_bytes() == b"keep"


def _rewrite_jobs(folder, **changes):
    import pyarrow as pa
    import pyarrow.parquet as pq
    t = pq.read_table(folder / "jobs.parquet")
    for name, value in changes.items():
        i = t.schema.get_field_index(name)
        t = t.set_column(i, name, pa.array([value] * len(t), type=pa.string()))
    pq.write_table(t, folder / "jobs.parquet")


@pytest.mark.parametrize("job_id, result_path", [
    ("../../ESCAPED", None),                 # the job id names the job's page
    ("fine", "../../../../etc/hostname"),    # the result path is read
    ("fine", "/etc/hostname"),
])
def test_paths_from_a_jobs_table_stay_in_their_folder(results, tmp_path, job_id, result_path):
    import shutil
    folder = tmp_path / "deep" / "er" / "results"
    shutil.copytree(results / "results", folder)
    changes = {"job_id": job_id}
    if result_path is not None:
        changes["result_path"] = result_path
    _rewrite_jobs(folder, **changes)
    out = tmp_path / "deep" / "er" / "rep" / "report.html"
    out.parent.mkdir()
    res = _run("report", folder, "--out", out, "--job-reports")
    assert res.returncode == 0, res.stderr
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*.html"))
    assert written == [os.path.join("deep", "er", "rep", "report.html")]  # no job page, above or beside
    assert not list(tmp_path.rglob("ESCAPED*"))
    page = out.read_text()
    assert "etc/hostname" not in page.split("window.ebcage")[0]  # no link to a file outside the folder


def _folder_bytes(folder):
    return {str(f.relative_to(folder)): f.read_bytes() for f in sorted(folder.rglob("*")) if f.is_file()}


@pytest.mark.parametrize("command, name, kind, victim", [
    ("summary", "link.png", "symlink", "jobs.parquet"),      # the figure's name links to the run's own table
    ("summary", "hard.png", "hardlink", "cages.parquet"),    # the same file under another name
    ("summary", "jobs-x.png", "symlink", "parts"),           # a part table not merged yet
    ("report", "link.html", "symlink", "jobs.parquet"),      # the batch report of the same folder
    ("report", "r.html", "symlink", "job result"),           # the job result a job page is made from
])
def test_reading_a_results_folder_never_writes_over_its_files(results, tmp_path, command, name, kind, victim):
    """``batch --summary DIR --plot F`` and ``report DIR --out F`` only read DIR: an F that is one of
    its tables, part tables, manifest or job results under another name is refused, one line, exit 2,
    and the folder is left byte for byte as it was."""
    import shutil
    folder = tmp_path / "results"
    shutil.copytree(results / "results", folder)
    if victim == "parts":
        (folder / "parts").mkdir(exist_ok=True)
        shutil.copy(folder / "jobs.parquet", folder / "parts" / "jobs-000001.parquet")
        target = folder / "parts" / "jobs-000001.parquet"
    elif victim == "job result":
        target = next((folder / "jobs").glob("*.json"))
    else:
        target = folder / victim
    link = folder / name
    if kind == "symlink":
        os.symlink(target, link)
    else:
        os.link(target, link)
    before = _folder_bytes(folder)
    if command == "summary":
        res = _run("batch", "--summary", folder, "--plot", link)
    else:
        res = _run("report", folder, "--out", link, "--job-reports")
    assert "is an input of this run" in _one_line(res), res.stderr
    assert _folder_bytes(folder) == before
    # a new figure or page in the folder is still fine, and so is writing it again
    fig = folder / "summary.png"
    for _ in range(2):
        assert _run("batch", "--summary", folder, "--plot", fig, "--quiet").returncode == 0
    assert fig.read_bytes()[:4] == b"\x89PNG"
    assert {k: v for k, v in _folder_bytes(folder).items() if k != "summary.png"} == before


def test_safe_names_and_confined_paths():
    from ebcage._files import confined, safe_name
    from ebcage.errors import ParameterError
    for bad in ("../x", "a/b", ".hidden", "", "x\x00", "a\\b", "..", 5):
        with pytest.raises(ParameterError):
            safe_name(bad)
    for bad in ("../x", "/abs", "jobs/../../x", "", "jobs/.x"):
        with pytest.raises(ParameterError):
            confined("root", bad)
    assert safe_name("0123abcd") == "0123abcd"
    assert confined("root", "jobs/a.json").parts == ("root", "jobs", "a.json")
    from ebcage.batch.jobs import result_path
    with pytest.raises(ParameterError, match="job id"):
        result_path("../../ESCAPED")
    assert np.array(result_path("abc")) == "jobs/abc.json"


def test_a_xacro_include_is_an_input(tmp_path):
    pytest.importorskip("yourdfpy")
    pytest.importorskip("xacro")
    (tmp_path / "parts.xacro").write_text(palm_and_mesh_finger(name=None, xacro=True))
    (tmp_path / "hand.xacro").write_text('<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro" '
                                         'name="h">\n  <xacro:include filename="parts.xacro"/>\n</robot>\n')
    trimesh.creation.box([0.02, 0.10, 0.04]).export(tmp_path / "finger.stl")
    for victim in ("parts.xacro", "finger.stl"):  # the include, and a mesh the include names
        before = (tmp_path / victim).read_bytes()
        res = _run("synth", "--object", "hex", "--gripper", "hand.xacro", "--samples", "20000", "--out", victim,
                   cwd=tmp_path)
        assert "input of this run" in _one_line(res)
        assert (tmp_path / victim).read_bytes() == before
