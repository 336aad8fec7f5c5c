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


def descendants(pid):
    """Pids of the living processes below ``pid`` (read from /proc; zombies excluded)."""
    import os
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry)] = int(fields[1])
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in parents.items() if pp == p]
        out += kids
        todo += kids
    return out


def alive(pid):
    """True while ``pid`` runs (a zombie is not running)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def signal_when_workers(cmd, workers, sig=signal.SIGTERM, polls=1200, timeout=120):
    """Start ``cmd``, wait (polling at most ``polls`` times) until it has ``workers`` processes
    below it, send ``sig``; returns (exit code, stderr, the worker pids seen)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    seen = []
    for _ in range(polls):
        seen = descendants(proc.pid)
        if len(seen) >= workers or proc.poll() is not None:
            break
        time.sleep(0.1)
    if len(seen) < workers:
        proc.kill()
        pytest.fail(f"never saw {workers} workers: {proc.communicate()}")
    time.sleep(0.5)   # let the workers start their tasks
    seen = descendants(proc.pid)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=timeout)
    return proc.returncode, err, seen
