"""Sweeps over scenario values on Dask: each run a task, results streamed to a table on disk.

    import dcml.sweep
    outcome = dcml.sweep.run("examples/bart-sweep.toml", workers=2)

A sweep file names a base scenario (or several, the "problem" axis), the job of every run (`simulate`,
`plan`) and the values that vary, as a grid and/or a random sample by dotted key (docs/commands.md,
`dcml sweep`). `run` reads and checks it, starts a local cluster of isolated worker processes (or
connects to `scheduler`), runs each run as one Dask task, appends each row to the table as it
arrives (CSV, or Parquet), skips the runs already there (a killed sweep resumes), and writes OMPL's
benchmark log per problem for a plan sweep. Dask is imported only when runs are run.
"""

from __future__ import annotations

from .runner import Outcome, run
from .sweep_file import SweepError
from .tasks import JOBS, Job

__all__ = ["JOBS", "Job", "Outcome", "SweepError", "run"]
