"""Running a command and interrupting it once it is under way (shared by the Ctrl-C tests)."""

import signal
import subprocess
import time

import pytest


def interrupt_after(cmd, ready, stream="stdout", timeout=120):
    """Start ``cmd``, wait for a line containing ``ready`` on ``stream`` ("stdout" or
    "stderr"), send SIGINT; returns (exit code, seconds from the signal to the exit, stdout,
    stderr), the lines read while waiting included."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = []
    for line in getattr(proc, stream):
        seen.append(line)
        if ready in line:
            break
    else:
        proc.kill()
        pytest.fail(f"never saw {ready!r}: {''.join(seen)} {proc.communicate()}")
    t = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=timeout)
    late = time.perf_counter() - t
    if stream == "stdout":
        out = "".join(seen) + out
    else:
        err = "".join(seen) + err
    return proc.returncode, late, out, err
