"""Running a command and interrupting it once it is under way (shared by the Ctrl-C tests)."""

import os
import signal
import subprocess
import time

import pytest


def sigint_as_a_terminal_sends_it():
    """For ``Popen(preexec_fn=...)``: the command starts with SIGINT's default action, as from a
    terminal, even when the test run itself ignores SIGINT (a background job of a shell without
    job control inherits SIG_IGN, and Python then leaves a Ctrl-C ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _children_cpu() -> float:
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _cpu_of(pid) -> float:
    """CPU seconds a running process has used so far (all its threads), from /proc."""
    import os
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def interrupt_after(cmd, ready, stream="stdout", timeout=120):
    """Start ``cmd``, wait for a line containing ``ready`` on ``stream`` ("stdout" or
    "stderr"), send SIGINT; returns (exit code, CPU seconds the command used from the signal to
    its exit, stdout, stderr), the lines read while waiting included.

    CPU seconds, not the clock's: on a loaded machine a prompt exit can take seconds of wall
    time, while a command that ignored the signal would go on working (and the wall time is
    bounded by ``timeout`` anyway)."""
    before = _children_cpu()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=sigint_as_a_terminal_sends_it)
    seen = []
    for line in getattr(proc, stream):
        seen.append(line)
        if ready in line:
            break
    else:
        proc.kill()
        pytest.fail(f"never saw {ready!r}: {''.join(seen)} {proc.communicate()}")
    at_signal = _cpu_of(proc.pid)
    proc.send_signal(signal.SIGINT)
    out, err = _communicate(proc, timeout)
    late = _children_cpu() - before - at_signal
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
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=sigint_as_a_terminal_sends_it)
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
    _, err = _communicate(proc, timeout)
    return proc.returncode, err, seen


def _communicate(proc, timeout):
    """``proc.communicate(timeout=...)``; a command still running then (it ignored the signal) is
    killed with the processes below it before the test fails, so none is left running."""
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        for pid in [*descendants(proc.pid), proc.pid]:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        proc.communicate()
        pytest.fail(f"the command was still running {timeout} s after the signal (killed)")
