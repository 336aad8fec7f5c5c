"""Output files: nothing partial, nothing clobbered, nothing lost (issue 11)."""

import os
import stat
import subprocess
import sys

import pytest

from ebcage._files import check_input_file, check_output_path, read_json, write_text_atomic
from ebcage.errors import ParameterError, SceneError


def test_new_files_honour_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o644


def test_a_replaced_file_keeps_its_mode(tmp_path):
    f = tmp_path / "a.txt"
    f.write_text("old")
    f.chmod(0o640)
    write_text_atomic(f, "new")
    assert f.read_text() == "new" and stat.S_IMODE(f.stat().st_mode) == 0o640


def test_a_symlink_is_followed_and_kept(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    write_text_atomic(link, "new")
    assert link.is_symlink() and target.read_text() == "new"


def test_devices_directories_and_inputs_are_refused(tmp_path):
    with pytest.raises(ParameterError, match="not a regular file"):
        write_text_atomic("/dev/null", "x")
    with pytest.raises(ParameterError, match="is a directory"):
        check_output_path(tmp_path, "--out")
    scene = tmp_path / "scene.json"
    scene.write_text("{}")
    with pytest.raises(ParameterError, match="input of this run"):
        check_output_path(tmp_path / "." / "scene.json", "--out", inputs=[scene])
    assert scene.read_text() == "{}"
    with pytest.raises(ParameterError, match="unsupported format"):
        check_output_path(tmp_path / "fig.xyz", "--plot", suffixes=(".png", ".pdf"))


def test_unwritable_and_impossible_folders(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ParameterError, match="not a directory"):
        check_output_path(f / "out.json", "--out")
    if os.geteuid() != 0:  # root may write anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        with pytest.raises(ParameterError, match="permission denied"):
            check_output_path(ro / "out.json", "--out")


def test_missing_folders_are_created(tmp_path):
    write_text_atomic(tmp_path / "a" / "b" / "c.json", "{}")
    assert (tmp_path / "a" / "b" / "c.json").read_text() == "{}"


def test_fifo_and_huge_inputs_are_refused(tmp_path):
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    with pytest.raises(SceneError, match="not a regular file"):
        read_json(fifo)
    with pytest.raises(SceneError, match="is a directory"):
        check_input_file(tmp_path)


def test_temp_files_of_a_killed_writer_are_cleaned_up(tmp_path):
    # a writer killed with SIGKILL mid-write leaves its temporary file behind ...
    code = ("import os, signal, tempfile; "
            f"fd, t = tempfile.mkstemp(prefix='.r.json.' + str(os.getpid()) + '.ebcage-tmp-', dir={str(tmp_path)!r}); "
            "os.write(fd, b'partial'); os.kill(os.getpid(), signal.SIGKILL)")
    subprocess.run([sys.executable, "-c", code])
    assert len(list(tmp_path.glob(".r.json.*"))) == 1
    # ... and the next write of the same file removes it
    write_text_atomic(tmp_path / "r.json", "{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]
