"""Sweeps: the grid spec, the executors (process pool, dask), the resumable journal and
its settings sidecar."""
