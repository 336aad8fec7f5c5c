"""Batches: datasets of parts x grippers x parameters, on one machine or a cluster, with Dask.

A batch file (YAML or JSON, schema ``ebcage/data/schemas/batch.schema.json``) lists parts,
grippers, potentials, a parameter grid and the analyses of each job; :func:`run` runs the
product of the lists on a ``distributed.LocalCluster`` (default), an existing Dask scheduler,
a dask-jobqueue cluster or any ``concurrent.futures.Executor``, into a results folder of
Parquet tables that :func:`load` reads back as a pandas DataFrame.  Re-running resumes.

Modules: :mod:`~ebcage.batch.spec` (the batch file, jobs, ids and seeds),
:mod:`~ebcage.batch.jobs` (running one job, isolated), :mod:`~ebcage.batch.store` (the results
folder and its layout), :mod:`~ebcage.batch.run` (driving the executor, summaries).

Examples
--------
>>> from ebcage.batch import BatchSpec
>>> spec = BatchSpec.from_dict({"parts": ["hex", "tri1"], "grippers": ["parallel-jaw"],
...                             "grid": {"gripper.opening": [0.12, 0.14]}})
>>> len(spec.jobs())
4
"""

from .run import BatchInterrupted, BatchRun, Progress, grid_columns, run, short_labels, summary, summary_tables
from .spec import BatchSpec, Job, load_spec
from .store import load, load_cages

__all__ = ["run", "load", "load_cages", "summary", "summary_tables", "short_labels", "grid_columns", "BatchSpec",
           "Job", "load_spec", "Progress", "BatchRun", "BatchInterrupted"]
