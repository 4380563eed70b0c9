"""Sweeps: the grid spec, the executors (process pool, dask) and the resumable journal."""
