"""Running ``ebcage`` as a user does (a fresh ``python -m ebcage`` process: its whole stderr is
what the user sees, warnings included) and checking a refusal (shared by the reliability tests)."""

import subprocess
import sys


def run(*args, cwd=None, timeout=300):
    """``python -m ebcage ARGS`` in ``cwd``; the timeout is a guard only (a hung run fails)."""
    return subprocess.run([sys.executable, "-m", "ebcage", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


#: The warning filters of a fresh ``python -m ebcage`` (no -W option, no PYTHONWARNINGS): what a
#: user's run shows on stderr, which pytest's own filters would otherwise hide or turn into errors.
_FRESH_FILTERS = (("default", DeprecationWarning, "__main__"), ("ignore", DeprecationWarning, None),
                  ("ignore", PendingDeprecationWarning, None), ("ignore", ImportWarning, None),
                  ("ignore", ResourceWarning, None))


class _Hung(BaseException):
    """Raised by :func:`call`'s guard in a command that ran past its timeout (a blocking read, a loop)."""


def _hung(signum, frame):
    raise _Hung("the command ran past its timeout (a guard only)")


def call(*args, cwd=None, env=None, timeout=300):
    """``ebcage ARGS`` as :func:`run` runs it, but in this process (``ebcage.cli.main``, the entry
    point ``python -m ebcage`` calls): the same exit status (argparse's ``SystemExit`` included,
    an uncaught exception a traceback on stderr and status 1, as the interpreter does), stdout and
    stderr as text, Python warnings written to that stderr under a fresh process's filters, in
    ``cwd`` with ``env`` added to the environment.  The timeout is a guard only, as :func:`run`'s
    (a real-time alarm: a command blocked, say on a FIFO it should never open, fails the test).
    For tests whose point is a command's outputs, refusals and messages; a test whose point is the
    real process (signals, start-up, the interpreter's exit) uses :func:`run`.  Returns a
    ``subprocess.CompletedProcess``."""
    import contextlib
    import io
    import os
    import signal
    import traceback
    import warnings

    import ebcage.__main__ as entry
    from ebcage.cli import main

    words = [str(a) for a in args]
    # encoded as the interpreter's own streams are (UTF-8; stdout strict, stderr backslashreplace),
    # so text a real run could not write fails here as it would there
    out_bytes, err_bytes = io.BytesIO(), io.BytesIO()
    out = io.TextIOWrapper(out_bytes, encoding="utf-8", errors="strict", write_through=True)
    err = io.TextIOWrapper(err_bytes, encoding="utf-8", errors="backslashreplace", write_through=True)
    before_dir, before_argv = os.getcwd(), sys.argv
    before_env = {k: os.environ.get(k) for k in (env or {})}

    def show(message, category, filename, lineno, file=None, line=None):
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

    try:
        os.environ.update(env or {})
        if cwd is not None:
            os.chdir(cwd)
        sys.argv = [entry.__file__, *words]
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
            warnings.resetwarnings()
            for action, category, module in reversed(_FRESH_FILTERS):
                warnings.filterwarnings(action, category=category, module=module or "")
            warnings.showwarning = show
            before_alarm = signal.signal(signal.SIGALRM, _hung)
            signal.setitimer(signal.ITIMER_REAL, timeout)
            try:
                code = main(words)
            except SystemExit as e:
                code = e.code if isinstance(e.code, int) or e.code is None else (print(e.code, file=sys.stderr) or 1)
            except BaseException:
                traceback.print_exc()
                code = 1
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, before_alarm)
    finally:
        sys.argv = before_argv
        os.chdir(before_dir)
        for k, v in before_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    out.flush()
    err.flush()
    return subprocess.CompletedProcess(["ebcage", *words], code or 0, out_bytes.getvalue().decode("utf-8"),
                                       err_bytes.getvalue().decode("utf-8"))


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
