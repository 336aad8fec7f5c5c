"""The report of a batch results folder (:mod:`ebcage.batch`): one self-contained HTML page with
the sortable table of jobs, a heat map of the best energy per part and gripper, the parameter
trends, the failures, and links to a report per job.

It reads the folder through ``ebcage.batch.load`` and ``ebcage.batch.summary_tables`` (the
folder's layout is documented in :mod:`ebcage.batch.store`).  Failed jobs do not stop the
report: they are counted at the top, listed under Failures and marked in the table.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Union

from .._files import confined, read_json, safe_name, write_text_atomic
from .._version import __version__
from ..errors import EbcageError, ParameterError
from .data import provenance
from .html import iframe, render_page

__all__ = ["batch_data", "batch_report", "BatchReport"]

#: Columns of the jobs table shown first, in this order (the grid columns follow).
_FIRST = ("job_id", "status", "reason", "part", "gripper", "potential")
_LAST = ("replicate", "seed", "samples", "best_energy", "upper_bound", "cages", "complete_cages",
         "sim_rate", "time_job", "error")


def _value(v: Any) -> Any:
    """A table cell as JSON: numbers stay numbers (inf -> "complete" marker handled by caller)."""
    if v is None:
        return None
    try:
        import pandas as pd
        if v is pd.NaT or (not isinstance(v, (str, bytes)) and pd.isna(v)):
            return None
    except (TypeError, ValueError, ImportError):
        pass
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        try:
            v = v.item()
        except (ValueError, AttributeError):
            pass
    if isinstance(v, float):
        return v if math.isfinite(v) else ("inf" if v > 0 else None)
    if isinstance(v, (int, bool, str)):
        return v
    return str(v)


def _energy(v: Any) -> Any:
    v = _value(v)
    return "complete" if v == "inf" else v


def batch_data(results_dir: Union[str, Path], job_links: Optional[Dict[str, str]] = None,
               command: Optional[Sequence[str]] = None, out_dir: Union[str, Path, None] = None) -> Dict[str, Any]:
    """The data of a batch report.

    Parameters
    ----------
    results_dir : path
        A results folder of ``ebcage batch``.
    job_links : dict, optional
        job id -> relative URL of that job's report.
    command : sequence of str, optional
        The command line, for the provenance.
    out_dir : path, optional
        Where the report goes (links to the jobs' result files are made relative to it).
    """
    try:
        from ..batch import grid_columns, load, short_labels, summary_tables
        from ..batch.run import grid_label
    except ImportError as e:  # pragma: no cover - the batch room's optional dependencies
        raise ParameterError(f"batch reports need the batch extra: install ebcage[batch] ({e})") from None
    root = Path(results_dir)
    df = load(root)
    tables = summary_tables(df)
    manifest = {}
    try:
        manifest = read_json(root / "batch.json", "batch manifest")
    except EbcageError:
        pass
    rel_base = Path(out_dir) if out_dir is not None else root
    grid = grid_columns(df)
    names = short_labels([str(v) for k in ("part_spec", "scene", "part", "gripper_spec", "gripper") if k in df
                          for v in df[k].dropna()])
    columns = [c for c in _FIRST if c in df.columns] + grid + [c for c in _LAST if c in df.columns]
    rows = []
    for i, r in enumerate(df.to_dict("records")):
        row: Dict[str, Any] = {k: (_energy(r.get(k)) if k in ("best_energy", "upper_bound") else _value(r.get(k)))
                               for k in columns}
        for key, full in (("part", _value(r.get("part_spec")) or _value(r.get("scene")) or row.get("part")),
                          ("gripper", _value(r.get("gripper_spec")) or row.get("gripper"))):
            row[key] = names.get(str(full), full) if full is not None else None
            if full is not None and row[key] != full:
                row[f"_{key}_spec"] = full  # the spec as the batch file gives it: the cell's tooltip
        row["_id"] = i
        if r.get("result_path"):
            try:  # a path from the table: a link only when it stays inside the folder
                row["_result"] = os.path.relpath(confined(root, str(r["result_path"]), "result_path"), rel_base)
            except ParameterError:
                pass
        if job_links and r.get("job_id") in job_links:
            row["_report"] = job_links[r["job_id"]]
        rows.append(row)
    best = tables["best"]
    heat = {"parts": [str(p) for p in best.index], "grippers": [str(g) for g in best.columns],
            "values": [[_energy(v) for v in rowv] for rowv in best.to_numpy().tolist()]}
    trends = [{k: _value(v) for k, v in t.items()} for t in tables["trends"].to_dict("records")]
    failures = [{k: _value(v) for k, v in f.items()} for f in tables["failures"].to_dict("records")]
    n_failed = sum(1 for r in rows if r.get("status") != "done")
    problems = []
    if n_failed:
        problems.append(f"{n_failed} of {len(rows)} job(s) failed: see Failures; the report covers the others")
    if isinstance(manifest, dict) and manifest.get("ebcage") not in (None, __version__):
        problems.append(f"the batch was run by ebcage {manifest.get('ebcage')}, this report is by {__version__}")
    if not rows:
        problems.append("the folder holds no finished job yet")
    name = (manifest.get("name") if isinstance(manifest, dict) else None) or root.name
    return {"kind": "batch", "title": f"ebcage batch report: {name}", "version": __version__,
            "subtitle": f"{len(rows)} job(s): {len(rows) - n_failed} done, {n_failed} failed",
            "provenance": provenance(command, {}, {"results folder": str(root)}), "problems": problems,
            "columns": columns, "grid": grid, "jobs": rows,
            "axis_titles": {k: grid_label(k, df) for k in dict.fromkeys(t["parameter"] for t in trends)},
            "heatmap": heat, "trends": trends, "failures": failures}


def _job_reports(root: Path, df: Any, folder: Path) -> Dict[str, str]:
    """Write a run report per finished job (from the result JSON each job keeps) into ``folder``;
    returns job id -> path relative to the batch report.
    """
    from . import run_html
    from .reading import result_from_doc
    links: Dict[str, str] = {}
    if folder.is_symlink():
        raise ParameterError(f"{str(folder)!r} is a symbolic link; refusing to write the job reports through it")
    for r in df.to_dict("records"):
        if r.get("status") != "done" or not r.get("result_path"):
            continue
        try:
            name = safe_name(str(r.get("job_id")), "job id")
            doc = read_json(confined(root, str(r["result_path"]), "result_path"), "job result")
            res_doc = doc.get("result", doc) if isinstance(doc, dict) else None
            back = result_from_doc(res_doc, f"job {r['job_id']}", rerun=False)
        except EbcageError:
            continue  # the batch table still lists the job; its link is left out
        sim = doc.get("simulation") if isinstance(doc.get("simulation"), list) else None
        target = folder / f"{name}.html"
        prov = provenance(None, {}, {"job": r["job_id"], "ebcage": back.doc.get("ebcage"),
                                     "rerun": "not rerun: the diagram shows the reported pairs only"})
        write_text_atomic(target, run_html(back.result, doc=back.doc, problems=back.problems, prov=prov,
                                           simulation=sim), follow_links=False)
        links[r["job_id"]] = f"{folder.name}/{target.name}"
    return links


def batch_report(results_dir: Union[str, Path], out: Union[str, Path], job_reports: bool = False,
                 command: Optional[Sequence[str]] = None) -> List[Path]:
    """Write the report of a batch results folder to ``out`` and, with ``job_reports``, one run
    report per finished job into ``<out stem>-jobs/`` beside it.  Returns the paths written.
    """
    root, out = Path(results_dir), Path(out)
    written: List[Path] = []
    links: Dict[str, str] = {}
    if job_reports:
        from ..batch import load
        folder = out.parent / f"{out.stem}-jobs"
        links = _job_reports(root, load(root), folder)
        written += [out.parent / v for v in links.values()]
    write_text_atomic(out, render_page(batch_data(root, links, command, out.parent)))
    return [out] + written


class BatchReport:
    """A batch results folder that Jupyter displays as its interactive report.

    Examples
    --------
    >>> BatchReport("results")   # doctest: +SKIP
    """

    def __init__(self, results_dir: Union[str, Path]) -> None:
        self.results_dir = Path(results_dir)

    def __repr__(self) -> str:
        return f"<BatchReport of {str(self.results_dir)!r}>"

    def html(self) -> str:
        """The page, as a string."""
        return render_page(batch_data(self.results_dir))

    def write(self, path: Union[str, Path], job_reports: bool = False) -> List[Path]:
        """Write the report (see :func:`batch_report`)."""
        return batch_report(self.results_dir, path, job_reports=job_reports)

    def _repr_html_(self) -> str:
        return iframe(self.html(), height=1300)
