"""Issue 25, outputs that cannot be written, made real although the tests run as root (for whom
a chmod stops nothing): the commands run in a mount namespace of their own (``unshare -m``) where
the output folder is a read-only bind mount (EROFS, found before any work) or a full tmpfs (ENOSPC,
met only while writing, after the work).  Each: one line of ebcage's, exit 2, no traceback, the
file already there byte for byte as it was and no temporary file left.  Where the runner cannot
make a mount namespace (no root, no CAP_SYS_ADMIN) the tests skip."""

import json
import shlex
import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux mount namespaces")


def _namespaces_work():
    try:
        return subprocess.run(["unshare", "-m", "--propagation", "private", "true"], capture_output=True,
                              timeout=30).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


needs_unshare = pytest.mark.skipif(not _namespaces_work(), reason="cannot make a mount namespace (unshare -m)")

OLD = '{"kept": true}\n'
BATCH = {"parts": ["tri1"], "grippers": ["parallel-jaw"], "options": {"samples": 3000}}


def _in_namespace(mount, folder, args, cwd):
    """Run ``ebcage ARGS`` in a private mount namespace after ``mount`` ("ro" or "full") of ``folder``."""
    q = shlex.quote(str(folder))
    if mount == "ro":  # a bind of the folder onto itself, remounted read-only
        setup = f"mount --bind {q} {q} && mount -o remount,ro,bind {q}"
    else:  # a small tmpfs with one file in it, then filled to the last page
        setup = (f"mount -t tmpfs -o size=64k tmpfs {q} && printf %s {shlex.quote(OLD)} > {q}/old.json && "
                 f"(head -c 1048576 /dev/zero > {q}/filler 2>/dev/null; true)")
    command = " ".join(shlex.quote(str(a)) for a in [sys.executable, "-m", "ebcage", *args])
    # after the run, still inside the namespace: what the folder holds, for the caller to check
    after = f"status=$?; echo {MARK}; ls -A {q}; cat {q}/old.json 2>/dev/null; exit $status"
    res = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c",
                          f"{setup} && {{ {command}; {after}; }}"], capture_output=True, text=True, cwd=cwd,
                         timeout=600)
    out, _, left = res.stdout.partition(MARK + "\n")
    return res, out, left


MARK = "@@ebcage-test: the folder after the run@@"


def _one_line(res, *words):
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("ebcage: error:"), res.stderr
    assert "Traceback" not in res.stderr
    for w in words:
        assert w.lower() in res.stderr.lower(), res.stderr
    return res.stderr


def _files(folder):
    return sorted(p.name for p in folder.iterdir())


@needs_unshare
@pytest.mark.parametrize("args", [
    ["synth", "cup", "--samples", "20000", "--quiet", "--out", "ro/old.json"],
    ["synth", "cup", "--samples", "20000", "--quiet", "--out", "ro/new.json"],
    ["synth", "cup", "--samples", "20000", "--quiet", "--plot", "ro/new.png"],
    ["synth", "cup", "--samples", "20000", "--quiet", "--save-scene", "ro/old.json"],
    ["synth", "cup", "--samples", "20000", "--quiet", "--out", "ro/sub/new.json"],
    ["robustness", "cup", "--samples", "20000", "--poses", "100", "--quiet", "--out", "ro/new.json"],
    ["batch", "b.json", "--out", "ro/results", "--quiet"],
])
def test_a_read_only_folder_is_refused_before_any_work(tmp_path, args):
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "old.json").write_text(OLD)
    (tmp_path / "b.json").write_text(json.dumps(BATCH))
    res, out, left = _in_namespace("ro", ro, args, tmp_path)
    _one_line(res, "read-only")
    assert out == ""  # refused before the run: nothing computed, nothing said written
    assert left == "old.json\n" + OLD
    assert (ro / "old.json").read_text() == OLD and _files(ro) == ["old.json"]


@needs_unshare
@pytest.mark.parametrize("args, output", [
    (["synth", "cup", "--samples", "20000", "--quiet", "--out", "full/old.json"], "full/old.json"),
    (["synth", "cup", "--samples", "20000", "--quiet", "--plot", "full/new.png"], "full/new.png"),
    (["simulate", "RESULT", "--trials", "2", "--energy-ratio", "2", "--quiet", "--out", "full/old.json"],
     "full/old.json"),
    (["batch", "b.json", "--out", "full/results", "--quiet"], None),
])
def test_a_full_disk_met_while_writing_is_one_line_and_keeps_the_old_file(tmp_path, args, output):
    if args[0] == "simulate":
        pytest.importorskip("pymunk")
        import ebcage
        from ebcage.library import scenes
        ebcage.synthesize(scenes.load("cup"), samples=20_000, seed=0).to_json(tmp_path / "cup.json")
        args = [tmp_path / "cup.json" if a == "RESULT" else a for a in args]
    if args[0] == "batch":
        pytest.importorskip("distributed")
        pytest.importorskip("pyarrow")
    full = tmp_path / "full"
    full.mkdir()
    (tmp_path / "b.json").write_text(json.dumps(BATCH))
    res, out, left = _in_namespace("full", full, args, tmp_path)
    err = _one_line(res, "No space left on device")
    if output is not None:
        assert "cannot write" in err and output.split("/")[-1] in err
        assert ("unchanged" if output.endswith("old.json") else "nothing written") in err
        assert left == "filler\nold.json\n" + OLD  # the old file as it was, no temporary file beside it
    else:  # the batch's folder may have been begun (it resumes), the old file is as it was
        assert left in ("filler\nold.json\n" + OLD, "filler\nold.json\nresults\n" + OLD)
    assert "wrote" not in out
    assert _files(full) == []  # the tmpfs went with the namespace; the folder under it is untouched
