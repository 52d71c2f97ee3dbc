"""Sweeps over scenario values on Dask: each run a task, results streamed to a table on disk."""
