"""Running trials in chunks, in this process or in a pool of worker processes.

The results come back in task order whatever the number of jobs, so a batch does not depend
on it.  Workers ignore SIGINT (Ctrl-C reaches the whole process group of a terminal): the
parent alone receives the :class:`KeyboardInterrupt` (or the SIGTERM the command line turns
into one), terminates the workers at once, waits for them and re-raises it, so nothing is left
running and no worker prints a traceback (see :mod:`ebcage._workers`).
"""

from __future__ import annotations

import math
import multiprocessing
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from .._workers import signals_blocked, worker_init
from ..errors import ParameterError

__all__ = ["run_chunks", "Worker", "Progress", "MAX_TRIALS"]

#: Trials one call may run (over all its ratios), like the samples' cap: a count checked before
#: the tasks are built.
MAX_TRIALS = 10_000_000

#: ``worker(scene_json, tasks, settings) -> results``: a module-level function (picklable).
Worker = Callable[[str, List[Tuple[Any, ...]], Dict[str, Any]], List[Any]]
#: ``progress(done, total)``: called with the number of finished trials.
Progress = Callable[[int, int], None]

def _call(job: Tuple[int, Worker, str, List[Tuple[Any, ...]], Dict[str, Any]]) -> Tuple[int, List[Any]]:
    index, worker, scene_json, tasks, settings = job
    return index, worker(scene_json, tasks, settings)


def run_chunks(worker: Worker, scene_json: str, tasks: Sequence[Tuple[Any, ...]], settings: Dict[str, Any],
               jobs: int = 1, progress: Optional[Progress] = None) -> List[Any]:
    """``worker`` over ``tasks`` in chunks; the results in task order.

    Parameters
    ----------
    worker : callable
        ``worker(scene_json, chunk, settings)`` returns one result per task of ``chunk``.
    scene_json : str
        The scene, as :func:`~ebcage.sim.model.scene_json`.
    tasks : sequence of tuple
    settings : dict
        Passed to every call of ``worker``.
    jobs : int
        Worker processes; 1 runs in this process.
    progress : callable, optional
        ``progress(done, total)``, called with 0 once the work starts and after every chunk.

    Returns
    -------
    list
        The results, in the order of ``tasks``.

    Examples
    --------
    >>> run_chunks(lambda s, chunk, kw: [t[0] * kw["k"] for t in chunk], "{}", [(1,), (2,), (3,)], {"k": 10})
    [10, 20, 30]
    """
    if progress is not None and not callable(progress):
        raise ParameterError(f"progress must be a function progress(done, total) or None, got {progress!r}")
    tasks = list(tasks)
    total = len(tasks)
    report = progress if progress is not None else (lambda done, total: None)
    if jobs <= 1 or total <= 1:
        report(0, total)
        out: List[Any] = []
        chunk = max(1, min(25, total // 20 or 1))
        for i in range(0, total, chunk):
            out.extend(worker(scene_json, tasks[i:i + chunk], settings))
            report(len(out), total)
        return out
    chunk = max(1, math.ceil(total / (jobs * 8)))
    pieces = [tasks[i:i + chunk] for i in range(0, total, chunk)]
    results: List[List[Any]] = [[] for _ in pieces]
    pool = None
    try:
        with signals_blocked():   # a Ctrl-C or SIGTERM meanwhile is raised once the pool exists
            pool = multiprocessing.get_context().Pool(min(jobs, len(pieces)), initializer=worker_init)
        report(0, total)
        done = 0
        jobs_in = [(i, worker, scene_json, p, settings) for i, p in enumerate(pieces)]
        for i, res in pool.imap_unordered(_call, jobs_in):
            results[i] = res
            done += len(pieces[i])
            report(done, total)
        pool.close()
    except BaseException:
        if pool is not None:
            pool.terminate()   # cancel the queued chunks and stop the running ones now
        raise
    finally:
        if pool is not None:
            pool.join()
    return [r for part in results for r in part]
