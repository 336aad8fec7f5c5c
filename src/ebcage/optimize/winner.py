"""The winning design: its bracket [certified lower, escape-path upper], physics retention,
and the files a study leaves behind (gripper spec, scene files, trials table, report).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Union

from .._checks import check_int, check_number
from .._files import json_text, write_text_atomic
from .study import Problem, StudyResult

__all__ = ["bracket", "write_outputs"]


def _fin(v: Optional[float]) -> Optional[float]:
    return None if v is None or not math.isfinite(v) else float(v)


def bracket(problem: Problem, params: Dict[str, Any], *, ratios: Sequence[float] = (0.5, 1.0, 2.0),
            trials: int = 20, duration: float = 3.0, time_limit: float = 20.0, seed: int = 0, jobs: int = 1,
            simulate: bool = True) -> List[Dict[str, Any]]:
    """Bracket the best cage of each part in design ``params`` (nominal push direction).

    Per part: the certified lower bound of the best (push-reachable) cage from a complex of
    the problem's samples and seed, the upper bound of an explicit escape path
    (:func:`ebcage.analysis.add_upper_bounds`, ``time_limit`` seconds), and, with
    ``simulate``, pymunk perturbation retention at kinetic energies ``ratios`` x the lower
    bound (``trials`` each, ``duration`` simulated seconds; absolute energies for a complete
    cage).  Each entry also keeps the :class:`~ebcage.results.Result` (``"result"``) for figures.
    """
    from ..analysis import add_upper_bounds
    from ..pushing import push_sweep
    from ..sim import perturb_trials
    from ..synthesis.pipeline import synthesize
    trials = check_int(trials, "trials", 1)
    duration = check_number(duration, "duration", positive=True)
    out = []
    for part in problem.parts:
        scene = problem.scene(part, params)
        opts: Dict[str, Any] = dict(problem.options, samples=problem.samples, seed=problem.seed)
        if scene.potential.kind == "push":
            res = push_sweep(scene, 1, 0.0, threshold=problem.threshold, **opts)
        else:
            res = synthesize(scene, threshold=problem.threshold, **opts)
        entry: Dict[str, Any] = {"part": part, "scene": scene, "result": res, "cages": len(res.cages),
                                 "lower": None, "upper": None, "complete": False, "pose": None, "retention": []}
        if res.best is not None:
            res.cages = res.cages[:1]  # the escape-path search costs seconds: the best cage only
            add_upper_bounds(res, time_limit=time_limit)
            best = res.best
            entry.update(lower=_fin(best.energy), upper=best.upper, complete=best.complete,
                         pose=[float(v) for v in best.pose])
            if simulate:
                rows = perturb_trials(scene, best.pose, None if best.complete else best.energy, ratios, trials,
                                         seed=seed, jobs=jobs, duration=duration)
                entry["retention"] = [{k: r[k] for k in ("ratio", "kinetic", "absolute", "trials", "successes",
                                                         "rate", "ci_low", "ci_high", "max_drift")} for r in rows]
        out.append(entry)
    return out


def write_outputs(result: StudyResult, out_dir: Union[str, Path],
                  brackets: Optional[List[Dict[str, Any]]] = None) -> List[Path]:
    """Write the study's files into ``out_dir``; returns the paths.

    ``best_gripper.txt`` (the gripper spec), ``best_scene.json`` (the first part in the best
    design; ``best_scene_<k>.json`` for the others), ``trials.csv`` and ``trials.parquet``
    (one row per trial) and ``report.json`` (problem, best design, cases, bracket).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    table = result.table()
    csv = out / "trials.csv"
    write_text_atomic(csv, table.to_csv(index=False))
    written.append(csv)
    try:
        import io

        from .._files import write_bytes_atomic
        buf = io.BytesIO()
        table.to_parquet(buf, index=False)
        write_bytes_atomic(out / "trials.parquet", buf.getvalue())
        written.append(out / "trials.parquet")
    except ImportError:  # pragma: no cover - pyarrow is an extra
        pass
    report: Dict[str, Any] = {"problem": result.problem.key(), "study": result.study.study_name,
                              "trials": len(result.study.trials), "evaluated": result.evaluated,
                              "seconds": result.seconds, "best_value": result.best_value,
                              "best_params": result.best_params, "best_spec": result.best_spec,
                              "best": result.best}
    if result.best_params is not None:
        assert result.best_spec is not None  # written with the best parameters
        spec = out / "best_gripper.txt"
        write_text_atomic(spec, result.best_spec + "\n")
        written.append(spec)
        for k, part in enumerate(result.problem.parts):
            scene = result.problem.scene(part, result.best_params)
            path = out / ("best_scene.json" if k == 0 else f"best_scene_{k}.json")
            json_text(scene.to_dict(), path)
            written.append(path)
    if brackets is not None:
        report["bracket"] = [{k: v for k, v in b.items() if k not in ("scene", "result")} for b in brackets]
    path = out / "report.json"
    write_text_atomic(path, json.dumps(report, indent=1, default=_json_default) + "\n")
    written.append(path)
    return written


def _json_default(v: Any) -> Any:
    if hasattr(v, "tolist"):
        return v.tolist()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    raise TypeError(f"not JSON-able: {type(v).__name__}")
