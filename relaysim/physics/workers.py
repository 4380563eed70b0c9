"""Worker processes for independent pieces of one run (per orbiter; the relay matrix).

A run's independent pieces may go to forked worker processes on a machine with cores to
spare: a fork starts in milliseconds with everything already imported, and the worker's
garbage collector is off, so that it copies no page of the parent it does not write.
Only on Linux, where fork is safe for this code; elsewhere (and on one core) everything
runs in the calling process. A worker computes exactly what the caller would, so results
do not depend on where they were computed.
"""

from __future__ import annotations

import gc
import multiprocessing as mp
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor


def usable_workers(n_tasks: int) -> int:
    """Worker processes worth starting for n_tasks independent tasks: 0 (run them here)
    unless Linux with fork, 2+ cores and 2+ tasks; else min(cores, n_tasks).

    Parameters
    ----------
    n_tasks : int
        The number of independent tasks.

    Returns
    -------
    int
        0, or the number of workers (>= 2, or 1 for a single task run beside the caller).
    """
    if not sys.platform.startswith("linux") or "fork" not in mp.get_all_start_methods():
        return 0
    cores = len(os.sched_getaffinity(0))
    if cores < 2 or n_tasks < 1:
        return 0
    return min(cores, n_tasks)


def fork_pool(n_workers: int) -> ProcessPoolExecutor:
    """A pool of n_workers forked processes with their garbage collector off.

    Parameters
    ----------
    n_workers : int
        Processes, >= 1.

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
        The pool (use it as a context manager, or shut it down).
    """
    return ProcessPoolExecutor(n_workers, mp_context=mp.get_context("fork"), initializer=gc.disable)


def map_tasks(fn: Callable, tasks: Sequence[tuple], parallel: bool = True) -> list:
    """[fn(*t) for t in tasks], in forked workers when :func:`usable_workers` allows two.

    Parameters
    ----------
    fn : callable
        A module-level function (workers receive it by reference).
    tasks : sequence of tuple
        The argument tuples.
    parallel : bool, default True
        False: always here, in order.

    Returns
    -------
    list
        The results in the order of ``tasks``; a task's exception is raised here.
    """
    n = usable_workers(len(tasks)) if parallel else 0
    if n < 2:
        return [fn(*t) for t in tasks]
    with fork_pool(n) as pool:
        return [f.result() for f in [pool.submit(fn, *t) for t in tasks]]


__all__ = ["fork_pool", "map_tasks", "usable_workers"]
