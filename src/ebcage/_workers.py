"""Worker processes that end with their parent.

A worker ignores SIGINT (a Ctrl-C reaches the whole process group of a terminal: the parent
alone decides), takes SIGTERM's default action (it is how the parent ends it) and gets SIGTERM
when its parent dies (Linux ``PR_SET_PDEATHSIG``, a backstop for a parent killed outright).  A
pool made by :func:`process_pool` is ended at once when the block it serves raises (an
exception, a Ctrl-C, the SIGTERM the command line turns into :class:`Terminated`): its
workers are terminated and waited for before the exception goes on, so none outlives the command.

Examples
--------
>>> with process_pool(2) as ex:
...     list(ex.map(abs, [-1, -2, 3]))
[1, 2, 3]
"""

from __future__ import annotations

import contextlib
import signal
from concurrent.futures import ProcessPoolExecutor
from typing import Iterator, Tuple

__all__ = ["Terminated", "worker_init", "process_pool", "signals_blocked", "interrupt_status"]

_SIGNALS = {signal.SIGINT, signal.SIGTERM}


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like a Ctrl-C so that every clean-up path for an interrupt runs."""


def interrupt_status(error: BaseException) -> Tuple[str, int]:
    """How a run ended by ``error`` says so and exits, the shell's convention of 128 + the signal:
    ``("terminated", 143)`` after SIGTERM (a :class:`Terminated`, or an error that wraps one and
    says so by a true ``terminated`` attribute), ``("interrupted", 130)`` after a Ctrl-C.

    Examples
    --------
    >>> interrupt_status(Terminated()), interrupt_status(KeyboardInterrupt())
    (('terminated', 143), ('interrupted', 130))
    """
    if isinstance(error, Terminated) or getattr(error, "terminated", False) is True:
        return "terminated", 128 + int(signal.SIGTERM)
    return "interrupted", 128 + int(signal.SIGINT)


def worker_init() -> None:
    """Initializer of a worker process (see the module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)


@contextlib.contextmanager
def signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM blocked in this thread while processes are started (they inherit the
    mask, and unblock once :func:`worker_init` has set their handlers); a signal meanwhile is
    taken by the parent when the block ends.
    """
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def end_workers(executor: ProcessPoolExecutor) -> None:
    """Terminate the processes of ``executor`` now and wait for them (queued work is dropped)."""
    call_queue = getattr(executor, "_call_queue", None)
    if call_queue is not None:  # its feeder thread may be blocked on a pipe no worker reads now:
        call_queue.cancel_join_thread()   # exiting must not wait for it
    # work that the caller's `map` cancelled as the interrupt went through it: once the workers
    # end, CPython 3.11's pool would try to mark it broken and fail (InvalidStateError, a
    # traceback on stderr); drop it first
    pending = getattr(executor, "_pending_work_items", None) or {}
    for key in [k for k, item in list(pending.items()) if item.future.cancelled()]:
        pending.pop(key, None)
    processes = list((getattr(executor, "_processes", None) or {}).values())
    for p in processes:
        try:
            p.terminate()
        except (OSError, AttributeError, ValueError):
            pass
    for p in processes:
        try:
            p.join(10)
            if p.is_alive():
                p.kill()
                p.join()
        except (OSError, AttributeError, ValueError):
            pass
    # not cancel_futures: the pool's manager thread marks the pending futures broken itself, and
    # CPython 3.11 raises InvalidStateError there (a traceback on stderr) on a cancelled one
    executor.shutdown(wait=False)


@contextlib.contextmanager
def process_pool(jobs: int) -> Iterator[ProcessPoolExecutor]:
    """A ``ProcessPoolExecutor`` of ``jobs`` workers whose processes end with the block: waited
    for when it completes, terminated at once when it raises.
    """
    executor = ProcessPoolExecutor(jobs, initializer=worker_init)
    try:
        with signals_blocked():  # the workers start now (fork), their handlers set before a signal lands
            executor.submit(int)
        yield executor
    except BaseException:
        end_workers(executor)
        raise
    executor.shutdown(wait=True)
