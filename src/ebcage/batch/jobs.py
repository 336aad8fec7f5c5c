"""Running one job of a batch, and running it isolated in a child process.

:func:`run_job` runs the analyses of one :class:`~ebcage.batch.spec.Job` in this process and
returns its outcome: a plain dict ``{"row": ..., "cages": [...], "result": ...}`` (the row of
the jobs table, the rows of the cages table, the job's full result document).
:func:`execute` is what the executor runs on a worker: the same in a forked child, so that a
job that raises, runs past its time limit, grows past its memory limit or crashes the
interpreter becomes a failed outcome with the reason, and the worker goes on.

Examples
--------
>>> from ebcage.batch.spec import BatchSpec
>>> job = BatchSpec.from_dict({"parts": ["tri1"], "grippers": ["parallel-jaw:opening=0.14"],
...                            "potentials": ["gravity"], "options": {"samples": 10000}}).jobs()[0]
>>> out = run_job(job, threads=1)
>>> out["row"]["status"], out["row"]["cages"] == len(out["cages"])
('done', True)
"""

from __future__ import annotations

import math
import os
import pickle
import select
import signal
import socket
import struct
import threading
import time
import traceback
import uuid
from dataclasses import replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Set, Tuple, Type, Union

from .._files import confined, read_json, safe_name, write_text_atomic
from ..errors import EbcageError, SceneError, SoundnessError
from ..options import ComplexOptions
from ..scene import Scene
from .spec import COMPLEX_KEYS, Job, is_file_ref

__all__ = ["run_job", "execute", "resolve_scene", "failed_outcome", "stamp", "write_job_result", "result_path"]

#: Reasons of a failed job (the ``reason`` column).
REASONS = ("error", "soundness", "timeout", "memory", "crashed", "worker-died")


def _importing():
    """The ``ebcage.importing`` room (geometry files) if this version has it, else None."""
    try:
        from .. import importing
        importing.compose_scene, importing.load_scene  # noqa: B018 - a stale install lacks them
    except (ImportError, AttributeError):
        return None
    return importing


def _scene_file(path: Path) -> Scene:
    importing = _importing()
    return importing.load_scene(path) if importing is not None else Scene.from_json(path)


def _is_scene_file(spec: str) -> bool:
    return is_file_ref(spec) and spec.lower().endswith(".json")


def _part_of(scene: Scene) -> Dict[str, Any]:
    d = scene.to_dict()["object"]
    return {k: d[k] for k in ("polygon", "holes", "mass") if k in d}


def resolve_scene(job: Job) -> Scene:
    """The scene of a job: a scene file or built-in scene, or part x gripper x potential.

    Parts and grippers are library specs, scene JSON files (their object, their gripper) or,
    with :mod:`ebcage.importing`, geometry files with options.
    """
    base = Path(job.base_dir)
    c = job.content
    if c["scene"] is not None:
        if is_file_ref(c["scene"]):
            return _scene_file(base / c["scene"])
        from ..library import scenes
        if c["scene"] not in scenes.names():
            raise SceneError(f"no built-in scene {c['scene']!r} (built-ins: {', '.join(scenes.names())})")
        return scenes.load(c["scene"])
    part, gripper, potential = c["part"], c["gripper"], c["potential"]
    name = f"{part} in {gripper}"
    importing = _importing()
    if importing is not None:
        obj: Any = _part_of(_scene_file(base / part)) if _is_scene_file(part) else part
        grip: Any = ({"polygons": _scene_file(base / gripper).to_dict()["gripper"]["polygons"]}
                     if _is_scene_file(gripper) else gripper)
        return importing.compose_scene(obj, grip, potential, base, name=name)
    from ..library import parse_gripper_spec, parse_part_spec, parse_potential_spec
    if is_file_ref(part) and not _is_scene_file(part):
        raise SceneError(f"part {part!r}: reading geometry files needs ebcage.importing (not in this version)")
    if is_file_ref(gripper) and not _is_scene_file(gripper):
        raise SceneError(f"gripper {gripper!r}: reading geometry files needs ebcage.importing")
    if _is_scene_file(part):
        s = Scene.from_json(base / part)
        polygon, mass = s.local_polygon, s.mass
    else:
        polygon, mass = parse_part_spec(part)
    grips = Scene.from_json(base / gripper).gripper if _is_scene_file(gripper) else parse_gripper_spec(gripper)
    pot = parse_potential_spec(potential, object_mass=mass)
    return Scene(polygon=polygon, gripper=grips, potential=pot, mass=mass, name=name)


def _options(job: Job, threads: int) -> ComplexOptions:
    o = job.content["options"]
    fields = {f: o[k] for k, f in COMPLEX_KEYS.items() if k in o}
    return ComplexOptions(**fields, seed=job.seed, threads=threads,
                          max_memory=None if o["max_memory"] is None else o["max_memory"] * 1e9)


def _sim_functions():
    """``(perturb_trials, push_trials)`` of ebcage.sim, imported when a job asks for physics."""
    from ..sim import perturb_trials, push_trials
    return perturb_trials, push_trials


def _finite(v: Optional[float]) -> Optional[float]:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)


def result_path(job_id: str) -> str:
    """Where the full result of a job goes, relative to the results folder (a job id is a safe name)."""
    return f"jobs/{safe_name(job_id, 'job id')}.json"


def _base_row(job: Job) -> Dict[str, Any]:
    c = job.content
    o = c["options"]
    row: Dict[str, Any] = {"job_id": job.id, "part": c["part"], "gripper": c["gripper"], "potential": c["potential"],
                           "part_spec": job.entry.get("part"), "gripper_spec": job.entry.get("gripper"),
                           "scene": c["scene"], "replicate": c["replicate"], "seed": job.seed,
                           "samples": o["samples"], "analyses": ",".join(c["order"]),
                           "result_path": result_path(job.id)}
    for k, v in job.params.items():
        row[k] = v
    return row


def run_job(job: Job, threads: int = 1, worker: str = "") -> Dict[str, Any]:
    """Run one job here; the outcome (``row``, ``cages``, ``result``).  Errors propagate."""
    t0, c0 = time.perf_counter(), time.process_time()
    scene = resolve_scene(job)
    opts = _options(job, threads)
    o, settings = job.content["options"], job.content["analyses"]
    timings: Dict[str, float] = {}
    if "push" in settings:
        from ..pushing import push_sweep
        p = settings["push"]
        res = push_sweep(scene, p["directions"], p["angle_limit"], opts, threshold=o["threshold"], top=o["top"])
    else:
        from ..synthesis.pipeline import synthesize
        res = synthesize(scene, opts, threshold=o["threshold"], top=o["top"])
    timings["synth"] = time.perf_counter() - t0
    if "upper" in settings and res.cages:
        from ..analysis import add_upper_bounds
        t1 = time.perf_counter()
        u = settings["upper"]
        add_upper_bounds(replace(res, cages=res.cages[:u["cages"]]), time_limit=u["time_limit"])
        timings["upper"] = time.perf_counter() - t1
    sim_rows: List[Dict[str, Any]] = []
    if "simulate" in settings and res.cages:
        t1 = time.perf_counter()
        sim_rows = _simulate(scene, res, settings["simulate"], job.seed)
        timings["simulate"] = time.perf_counter() - t1
    timings["total"] = time.perf_counter() - t0
    best = res.best
    row = _base_row(job)
    row.update(status="done", reason=None, error=None, cages=len(res.cages),
               complete_cages=sum(c.complete for c in res.cages),
               best_energy=None if best is None else float(best.energy),
               best_complete=None if best is None else bool(best.complete),
               upper_bound=None if best is None else _finite(best.upper),
               colliding=int(res.stats["colliding"]), time_synth=timings["synth"],
               time_upper=timings.get("upper"), time_simulate=timings.get("simulate"), time_job=timings["total"],
               cpu_job=time.process_time() - c0,
               worker=worker or socket.gethostname())
    if sim_rows:
        trials = sum(r["trials"] for r in sim_rows)
        row.update(sim_trials=trials, sim_rate=sum(r["successes"] for r in sim_rows) / trials,
                   sim_contradictions=sum(len(r.get("contradictions", [])) for r in sim_rows))
    cages = []
    for rank, c in enumerate(res.cages):
        d = c.to_dict()
        cages.append({"job_id": job.id, "rank": rank, "x": d["pose"][0], "y": d["pose"][1], "theta": d["pose"][2],
                      "energy": float(c.energy), "complete": d["complete"], "birth": float(c.birth),
                      "death": d["death"], "upper": d.get("upper"), "angle": d.get("angle"),
                      "normalized_energy": d.get("normalized_energy")})
    result = {"job": job.to_dict(), "status": "done", "result": res.to_dict(), "simulation": sim_rows,
              "timings": timings}
    return {"row": row, "cages": cages, "result": result}


def _simulate(scene: Scene, res: Any, s: Dict[str, Any], seed: int) -> List[Dict[str, Any]]:
    perturb_trials, push_trials = _sim_functions()
    best = res.best
    energy = None if best.complete else float(best.energy)
    if s["mode"] == "push":
        if scene.potential.kind != "push":
            raise SceneError("simulate.mode push needs a push potential")
        direction = getattr(best, "direction", None)
        if direction is None:
            direction = scene.potential.direction
        return [push_trials(scene, best.pose, direction, s["trials"], distance=s["distance"], seed=seed, cage=0)]
    return perturb_trials(scene, best.pose, energy, s["ratios"], s["trials"], seed=seed, cage=0, warn=False)


def failed_outcome(job: Job, reason: str, error: str, detail: str = "", worker: str = "",
                   seconds: Optional[float] = None) -> Dict[str, Any]:
    """The outcome of a job that did not finish: a failed row, no cages."""
    row = _base_row(job)
    row.update(status="failed", reason=reason, error=error, worker=worker, time_job=seconds)
    return {"row": row, "cages": [], "result": {"job": job.to_dict(), "status": "failed", "reason": reason,
                                                 "error": error, "detail": detail}}


def _reason(e: BaseException) -> str:
    if isinstance(e, SoundnessError):
        return "soundness"
    if isinstance(e, MemoryError):
        return "memory"
    return "error"


def _describe(e: BaseException) -> str:
    text = str(e).strip().splitlines()[0] if str(e).strip() else ""
    return text if isinstance(e, EbcageError) else f"{type(e).__name__}: {text}" if text else type(e).__name__


def _rss_bytes(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def execute(job_dict: Dict[str, Any], threads: int = 1, timeout: Optional[float] = None,
            memory: Optional[float] = None, isolate: bool = True, session: str = "") -> Dict[str, Any]:
    """Run a job (given as :meth:`Job.to_dict`) and return its outcome; never raises for the job.

    With ``isolate`` (POSIX), the job runs in a forked child process: one per calling thread
    and ``session`` (a batch run), reused by the thread's next jobs of that session while it
    stays healthy.  Past ``timeout`` seconds or ``memory`` bytes of resident memory the child
    is killed, and a child killed by a signal (a crash) is reported with that signal; the next
    job then forks a new one.  The outcome carries ``attempt_id``.
    """
    job = Job.from_dict(job_dict)
    worker = _worker_name()
    t0 = time.perf_counter()
    if not isolate or not hasattr(os, "fork"):
        return stamp(_run_reported(job, threads, worker, Exception))
    _preload(job)
    deadline = None if timeout is None else t0 + timeout
    try:
        proc = JobProcess.of_this_thread(session)
        data, reason = proc.run((job_dict, threads, worker), deadline, memory)
    except BrokenPipeError:  # it had ended between jobs: the job did not start, give it a new one
        proc = JobProcess.of_this_thread(session)
        data, reason = proc.run((job_dict, threads, worker), deadline, memory)
    seconds = time.perf_counter() - t0
    if reason == "timeout":
        return stamp(failed_outcome(job, "timeout", f"exceeded the job time limit of {timeout:g} s",
                                       worker=worker, seconds=seconds))
    if reason == "memory" and memory is not None:  # a memory kill needs a limit
        return stamp(failed_outcome(job, "memory", f"exceeded the job memory limit of {memory / 1e9:.3g} GB",
                                       worker=worker, seconds=seconds))
    if data is not None:
        return stamp(pickle.loads(data))
    status = proc.status
    if status is not None and os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        name = signal.Signals(sig).name if sig in signal.Signals._value2member_map_ else str(sig)
        what = f"the job process was killed by {name}" + (" (out of memory?)" if sig == signal.SIGKILL else "")
    else:
        code = os.WEXITSTATUS(status) if status is not None else "unknown"
        what = f"the job process exited with status {code} without a result"
    return stamp(failed_outcome(job, "crashed", what, worker=worker, seconds=seconds))


def _run_reported(job: Job, threads: int, worker: str,
                  catch: Union[Type[BaseException], Tuple[Type[BaseException], ...]]) -> Dict[str, Any]:
    """:func:`run_job`'s outcome, or a failed outcome naming what it raised (``catch``)."""
    t0 = time.perf_counter()
    try:
        return run_job(job, threads, worker)
    except catch as e:
        return failed_outcome(job, _reason(e), _describe(e), traceback.format_exc(), worker,
                              time.perf_counter() - t0)


_HEADER = struct.Struct("<Q")  # length of the pickled message that follows


def _message_end(buf: bytearray) -> Optional[int]:
    """Where the message at the start of ``buf`` ends, once its length has arrived."""
    return _HEADER.size + _HEADER.unpack_from(buf)[0] if len(buf) >= _HEADER.size else None


def _send(fd: int, data: bytes) -> None:
    """Write one message (pickled bytes) with its length in front."""
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view):]


def _receive_blocking(fd: int) -> Optional[Any]:
    """The next message on ``fd``, or None at end of file."""
    buf = bytearray()
    while (end := _message_end(buf)) is None or len(buf) < end:
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return None
        buf += chunk
    return pickle.loads(buf[_HEADER.size:end])


def _serve(requests: int, results: int) -> None:
    """The job process's loop: run each job it is sent, send back its pickled outcome."""
    while True:
        msg = _receive_blocking(requests)
        if msg is None:  # the worker has gone
            return
        job_dict, threads, worker = msg
        out = _run_reported(Job.from_dict(job_dict), threads, worker, BaseException)  # everything is reported
        _send(results, pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL))


class JobProcess:
    """A forked child that runs one thread's jobs one after another.

    Reusing it keeps each job's process warm: a fresh fork per job made the jobs 10-20 %
    slower (first-touch page faults of every array; measured with benchmarks/batch.py).  A job
    that times out, exceeds its memory or crashes takes only this process with it.
    """

    _local = threading.local()
    # Forks of several threads must not interleave with the pipes' set-up: a child that
    # inherited another's result pipe writer would keep that pipe open, and a crash there
    # would never be seen.  Each child also closes the parent's ends of the others' pipes.
    _fork_lock = threading.Lock()
    _parent_ends: set = set()

    def __init__(self, session: str = "") -> None:
        ppid = os.getpid()
        with JobProcess._fork_lock:
            req_r, req_w = os.pipe()
            res_r, res_w = os.pipe()
            pid = os.fork()
            if pid == 0:  # the child: serve until the worker goes, leave without cleanup
                code = 0
                try:
                    JobProcess._fork_lock = threading.Lock()  # held in the copy; a job may fork its own
                    for fd in (req_w, res_r, *JobProcess._parent_ends):
                        os.close(fd)
                    JobProcess._parent_ends = set()
                    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the batch driver decides when to stop
                    _die_with_parent(ppid)
                    _serve(req_r, res_w)
                except BaseException:
                    code = 1
                finally:
                    os._exit(code)
            os.close(req_r)
            os.close(res_w)
            JobProcess._parent_ends.update((req_w, res_r))
        self.pid, self.requests, self.results, self.parent, self.session = pid, req_w, res_r, ppid, session
        self.status: Optional[int] = None  # wait status once it has ended

    @classmethod
    def of_this_thread(cls, session: str = "") -> "JobProcess":
        """The calling thread's job process for ``session``, forked when it has none, its last
        one ended or served another session (which saw this process's state of then).
        """
        proc = getattr(cls._local, "proc", None)
        if proc is not None and proc.status is None and proc.parent == os.getpid() and proc.session == session:
            return proc
        if proc is not None and proc.status is None and proc.parent == os.getpid():
            proc.close()
        proc = cls._local.proc = cls(session)
        return proc

    def close(self) -> None:
        """End the process (idle between jobs, so nothing is lost)."""
        if self.status is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self._reap()

    def run(self, request: Any, deadline: Optional[float], memory: Optional[float]
            ) -> Tuple[Optional[bytes], Optional[str]]:
        """Send a job and wait for its pickled outcome: ``(outcome, None)``, or ``(None, reason)``
        with reason "timeout" or "memory" (the process is killed), or ``(None, None)`` when the
        process ended without an outcome (a crash; :attr:`status` says how).  Raises
        ``BrokenPipeError`` when the process had ended before the job was sent.
        """
        try:
            _send(self.requests, pickle.dumps(request, protocol=pickle.HIGHEST_PROTOCOL))
        except OSError:
            self._reap()
            raise BrokenPipeError("the job process has ended") from None
        buf, need, reason = bytearray(), None, None
        while need is None or len(buf) < need:
            wait = 0.2 if memory else None
            if deadline is not None:
                left = deadline - time.perf_counter()
                if left <= 0:
                    reason = "timeout"
                    break
                wait = left if wait is None else min(wait, left)
            ready, _, _ = select.select([self.results], [], [], wait)
            if ready:
                chunk = os.read(self.results, 1 << 20)
                if not chunk:
                    break
                buf += chunk
                need = _message_end(buf)
            elif memory and _rss_bytes(self.pid) > memory:
                reason = "memory"
                break
        if reason is not None:
            os.kill(self.pid, signal.SIGKILL)
            self._reap()
            return None, reason
        if need is None or len(buf) < need:
            self._reap()
            return None, None
        return bytes(buf[_HEADER.size:need]), None

    def _reap(self) -> None:
        with JobProcess._fork_lock:
            JobProcess._parent_ends.difference_update((self.requests, self.results))
            for fd in (self.requests, self.results):
                try:
                    os.close(fd)
                except OSError:
                    pass
        _, self.status = os.waitpid(self.pid, 0)


def _die_with_parent(ppid: int) -> None:
    """Linux: the child is killed when the thread that forked it dies (a worker shut down)."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != ppid:  # the parent died before prctl took effect
        os._exit(1)


def stamp(out: Dict[str, Any]) -> Dict[str, Any]:
    """Give a job's outcome its attempt id and finishing time (in place; returned for chaining)."""
    out["row"]["attempt_id"] = uuid.uuid4().hex[:12]
    out["row"]["finished_at"] = time.time()
    return out


def _worker_name() -> str:
    try:
        from distributed import get_worker
        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


_PRELOADED: Set[str] = set()


def _preload(job: Job) -> None:
    """Import what a job uses before forking: the child never waits on an import lock, and
    each worker imports a module once, not every job.
    """
    if "base" not in _PRELOADED:
        from .. import analysis, library, pushing, synthesis  # noqa: F401
        _importing()
        _PRELOADED.add("base")
    if "simulate" in job.content["analyses"] and "sim" not in _PRELOADED:
        _sim_functions()
        _PRELOADED.add("sim")


def write_job_result(results_dir: Union[str, Path], outcome: Dict[str, Any]) -> Path:
    """Write a job's full result document atomically to ``results_dir/jobs/<id>.json``."""
    import json
    path = confined(results_dir, outcome["row"]["result_path"], "result_path")
    doc = dict(outcome["result"], attempt_id=outcome["row"].get("attempt_id"))
    write_text_atomic(path, json.dumps(doc, indent=1, default=_json_default) + "\n", follow_links=False)
    return path


def _json_default(v: Any) -> Any:
    try:
        import numpy as np
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, np.ndarray):
            return v.tolist()
    except ImportError:  # pragma: no cover
        pass
    raise TypeError(f"{type(v).__name__} is not JSON serialisable")


def read_job_result(results_dir: Union[str, Path], job_id: str) -> Dict[str, Any]:
    """The full result document of a job."""
    return read_json(confined(results_dir, result_path(job_id), "result_path"), "job result")
