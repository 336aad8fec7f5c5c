"""The studio's computations, stage by stage, as JSON-ready messages: no web code here.

A request (:class:`~ebcage.studio.state.StudioState`) is answered progressively:

1. ``fields`` and ``scene``: the field descriptions and their errors, the scene as the report
   draws it, the pose, and the exact configuration-space slice at the pose's angle;
2. ``slices``: the exact slices' cages and certified energies (:class:`ebcage.slices.SliceGraph`,
   the same slabs and rounds as the synthesis), then ``pose``: the slices' bound at the pose;
3. ``complex``: the synthesis's result (sampled complex and slices, exactly what ``ebcage
   synth`` reports for the same scene and options), its H2 diagram, and the pose's bound
   (what ``ebcage analyze`` reports there);
4. ``escape``: a certified escape path of the selected cage (an upper bound);
5. ``robustness``: the probability that a pose drawn around the selected cage with the chosen
   noise lies in a certified cage (:func:`ebcage.optimize.robustness.success_probability`);
6. ``done``.

Between stages ``stale()`` is asked: a newer request makes the rest of an older one moot, so
it stops there.  Results are cached per scene and options: moving the pose or selecting
another cage recomputes only what depends on them.

Examples
--------
>>> msgs = []
>>> Engine().run({"scene": "v-push", "options": {"samples": 4000, "escape_time": 1, "trials": 200}}, msgs.append)
>>> [m["type"] for m in msgs]
['fields', 'scene', 'slices', 'pose', 'complex', 'escape', 'robustness', 'done']
"""

from __future__ import annotations

import json
import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional

import numpy as np

from ..analysis import _good_enough, _planner
from ..errors import EbcageError
from ..escape.search import EscapePath, escape_path
from ..optimize.robustness import success_probability
from ..report import cspace
from ..report.data import _cage_rows, _escape_paths, run_data, scene_data
from ..results import Cage, Result, symmetric_duplicates_dropped
from ..scene import Scene
from ..slices import SliceGraph
from ..synthesis.pipeline import CageComplex
from ..tolerances import PAGE_QUANTUM_DIVISOR
from .state import RunOptions, StudioState

__all__ = ["Engine", "slice_at"]

Emit = Callable[[Dict[str, Any]], None]


def slice_at(scene: Scene, theta: float) -> Dict[str, Any]:
    """The exact collision region of the part's centroid at angle ``theta``, encoded as the
    report's slices are (:func:`ebcage.report.cspace.encode_region`).
    """
    box = cspace.view_box(scene)
    quantum = max(box[2] - box[0], box[3] - box[1]) / PAGE_QUANTUM_DIVISOR
    region = cspace.collision_region(scene, theta)
    return {"theta": float(theta), "quantum": quantum, "box": list(box),
            "rings": cspace.encode_region(region, box, quantum)}


def _finite(v: Optional[float]) -> Optional[float]:
    """JSON has no infinity: a complete cage's energy travels as None (with ``complete``)."""
    return None if v is None or not math.isfinite(v) else float(v)


@dataclass
class _Run:
    """What one scene and one set of options gave (kept for later requests)."""

    scene: Scene
    options: RunOptions
    slice_graph: Optional[SliceGraph] = None
    slice_cages: Optional[List[Cage]] = None
    slice_note: Optional[str] = None
    complex: Optional[CageComplex] = None
    result: Optional[Result] = None
    escapes: Dict[Any, EscapePath] = field(default_factory=dict)


class Engine:
    """Answers studio requests; keeps the last few runs (scene and options) for reuse."""

    def __init__(self, keep: int = 3) -> None:
        # the cage table's colours come from plotly: imported now, not inside the first answer
        import plotly.colors  # noqa: F401
        self._runs: "OrderedDict[str, _Run]" = OrderedDict()
        self._keep = keep
        #: the last request answered up to its complex: what "save" writes
        self.last: Optional[Dict[str, Any]] = None

    def _run_of(self, scene: Scene, options: RunOptions) -> _Run:
        key = json.dumps(scene.to_dict(), sort_keys=True) + options.key()
        run = self._runs.pop(key, None) or _Run(scene, options)
        self._runs[key] = run
        while len(self._runs) > self._keep:
            self._runs.popitem(last=False)
        return run

    def run(self, request: Dict[str, Any], emit: Emit, stale: Callable[[], bool] = lambda: False) -> None:
        """Answer ``request`` (the page's state) with messages to ``emit``, stopping early
        when ``stale()`` turns true.  Bad input and refused runs are messages, never exceptions.
        """
        t0 = time.perf_counter()
        since = lambda: round(time.perf_counter() - t0, 4)  # noqa: E731
        st = StudioState.from_request(request)
        scene, errors = st.build()
        fields = st.describe()
        emit({"type": "fields", "fields": fields, "errors": errors, "state": _echo(st)})
        if scene is None:
            emit({"type": "done", "seconds": since(), "complete": False})
            return
        pose = st.pose_value
        free = bool(scene.collision_free(pose[None, :])[0])
        emit({"type": "scene", "scene": scene_data(scene), "pose": pose.tolist(), "free": free,
              "slice": slice_at(scene, float(pose[2])), "seconds": since()})
        refusal = st.memory_refusal(scene)
        if refusal:
            emit({"type": "refused", "reason": refusal})
            emit({"type": "done", "seconds": since(), "complete": False})
            return
        if stale() or st.run_options is None:  # bad options: their fields' errors say why
            if st.run_options is None:
                emit({"type": "done", "seconds": since(), "complete": False})
            return
        run = self._run_of(scene, st.run_options)
        try:
            self._slices(run)
            emit({"type": "slices", "cages": _cage_rows([c.to_dict() for c in run.slice_cages or []], scene),
                  "note": run.slice_note, "seconds": since()})
            if stale():
                return
            pose_slices = self._pose_slices(run, pose) if free else None
            emit({"type": "pose", "stage": "slices", "pose": _pose_row(pose, free, pose_slices), "seconds": since()})
            if stale():
                return
            self._complex(run)
            res, cc = run.result, run.complex
            assert res is not None and cc is not None  # built by _complex
            data = run_data(res, slices=1)
            pose_lower = cc.escape_lower_bound(pose, scene, run.options.complex.filtration) if free else None
            self.last = {"state": st, "run": run, "pose": pose}
            emit({"type": "complex", "cages": data["cages"], "diagram": data["diagram"], "levels": data["levels"],
                  "parameters": data["parameters"], "stats": data["stats"], "timings": data["timings"],
                  "pose": _pose_row(pose, free, pose_lower), "seconds": since()})
            if stale():
                return
            index = self._selected(res, st.selected)
            if index is None:
                emit({"type": "escape", "rank": None, "note": "no cage with a finite energy to escape from"})
            else:
                esc = self._escape(run, index)
                rows = _escape_paths({index: esc} if esc.found else {}, scene)
                emit({"type": "escape", "rank": index + 1, "path": rows[0] if rows else None,
                      "upper": _finite(esc.upper) if esc.found else None,
                      "lower": _finite(res.cages[index].energy),
                      "note": None if esc.found else f"no escape path found within {run.options.escape_time:g} s",
                      "seconds": since()})
            if stale():
                return
            if index is None and res.cages:
                index = 0
            if index is not None:
                emit(dict(self._robustness(run, index), type="robustness", seconds=since()))
        except (EbcageError, MemoryError) as e:  # a refused stage (memory estimate, a too-large scene, ...)
            emit({"type": "refused", "reason": str(e) if isinstance(e, EbcageError) else "out of memory; "
                  "take fewer samples"})
            emit({"type": "done", "seconds": since(), "complete": False})
            return
        emit({"type": "done", "seconds": since(), "complete": True})

    # ------------------------------------------------------------------ stages
    def _slices(self, run: _Run) -> None:
        """The slices' own cages, as the synthesis finds them: the slabs split where the best
        three escapes are decided.
        """
        if run.slice_cages is not None:
            return
        opts = run.options.complex
        why = SliceGraph.too_large(run.scene) if opts.slices else "slices are off (slices = 0)"
        if why:
            run.slice_cages, run.slice_note = [], why
            return
        graph = SliceGraph(run.scene, opts.slices)
        poses, energy, _ = graph.cages(run.options.threshold)
        if len(poses) and opts.slice_rounds:
            graph = graph.refined_for(poses[:3], opts.slice_rounds)
            poses, energy, idx = graph.cages(run.options.threshold)
        else:
            idx = graph.cages(run.options.threshold)[2]
        pairs = graph.pairs
        cages = [Cage(pose=np.asarray(q, float), energy=float(u), birth=float(pairs.birth[i]),
                      death=float(pairs.death[i]), certified_by="slices", found_by="slices")
                 for q, u, i in zip(poses, energy, idx)]
        run.slice_graph = graph
        run.slice_cages = [cages[k] for k in symmetric_duplicates_dropped(cages, run.scene)]

    def _pose_slices(self, run: _Run, pose: np.ndarray) -> Optional[float]:
        """The slices' bound at the pose, the slabs split where its escape is decided: the
        slices' part of ``analyze``'s bound (which is the higher of it and the complex's), so
        the pose's readout only rises from this stage to the next.
        """
        if run.slice_graph is None:
            return None
        q = pose[None, :]
        graph = SliceGraph(run.scene, run.options.complex.slices)  # its slabs' geometry is cached
        return float(graph.refined_for(q, run.options.complex.slice_rounds).lower_bound(q)[0])

    def _complex(self, run: _Run) -> None:
        if run.result is None:
            run.complex = CageComplex(run.scene, run.options.complex)
            run.result = run.complex.cages(threshold=run.options.threshold)

    @staticmethod
    def _selected(res: Result, rank: Optional[int]) -> Optional[int]:
        """The index of the selected cage (default: the best with a finite energy)."""
        if rank is not None and 1 <= rank <= len(res.cages) and not res.cages[rank - 1].complete:
            return rank - 1
        return next((i for i, c in enumerate(res.cages) if not c.complete), None)

    def _escape(self, run: _Run, index: int) -> EscapePath:
        key = (index, run.options.escape_time)
        if key not in run.escapes:
            assert run.result is not None  # escapes are searched from the run's cages
            c = run.result.cages[index]
            run.escapes[key] = escape_path(run.scene, c.pose, time_limit=run.options.escape_time,
                                           good_enough=_good_enough(c.energy), refinements=1,
                                           planner=_planner(c.energy), lower=c.energy)
        return run.escapes[key]

    def _robustness(self, run: _Run, index: int) -> Dict[str, Any]:
        assert run.result is not None  # the robustness of one of the run's cages
        c = run.result.cages[index]
        o = run.options
        gs = success_probability(run.scene, nominal=c.pose, sigma=o.noise, threshold=o.threshold, count=o.trials,
                                 seed=o.complex.seed, cage_complex=run.complex)
        low, high = gs.interval
        return {"rank": index + 1, "probability": gs.probability, "interval": [low, high], "trials": gs.trials,
                "successes": gs.successes, "sigma": list(o.noise), "threshold": o.threshold}


def _pose_row(pose: np.ndarray, free: bool, lower: Optional[float]) -> Dict[str, Any]:
    return {"pose": pose.tolist(), "free": free, "lower": _finite(lower),
            "complete": bool(lower is not None and math.isinf(lower))}


def _echo(st: StudioState) -> Dict[str, Any]:
    """The request's state as the server read it (the page keeps it for saving and reloading)."""
    return {"scene": st.scene, "object": st.object, "gripper": st.gripper, "potential": st.potential,
            "pose": st.pose, "options": st.options, "selected": st.selected}
