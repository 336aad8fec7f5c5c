"""Running ``ebcage`` as a user does (a fresh ``python -m ebcage`` process: its whole stderr is
what the user sees, warnings included) and checking a refusal (shared by the reliability tests)."""

import subprocess
import sys


def run(*args, cwd=None, timeout=300):
    """``python -m ebcage ARGS`` in ``cwd``; the timeout is a guard only (a hung run fails)."""
    return subprocess.run([sys.executable, "-m", "ebcage", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def refused(res, *words, code=2):
    """The run exited ``code`` with one line of ebcage's own on stderr (no traceback, no warning
    before it) holding every one of ``words``; returns that line."""
    assert res.returncode == code, res.stderr
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("ebcage: error:"), res.stderr
    for w in words:
        assert w in res.stderr, res.stderr
    return res.stderr


def one_job_results(folder, spec_name="b.json"):
    """A finished one-job batch (tri1 in a parallel jaw, 10,000 samples) in ``folder/results``, its
    spec written to ``folder/spec_name``: the results folder the batch and report commands read."""
    import json
    from concurrent.futures import ThreadPoolExecutor

    import pytest
    batch = pytest.importorskip("ebcage.batch")
    pytest.importorskip("pyarrow")
    spec = {"name": "r", "parts": ["tri1"], "grippers": ["parallel-jaw:opening=0.14"], "potentials": ["gravity"],
            "options": {"samples": 10000}}
    with ThreadPoolExecutor(1) as ex:
        batch.run(spec, ex, out=folder / "results", threads=1)
    (folder / spec_name).write_text(json.dumps(spec))
    return folder
