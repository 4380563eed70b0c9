"""Monte Carlo runs of a filter case on the sweep engine's executors.

A case is a picklable callable ``case(seed) -> CaseRun`` (a top-level function or a
``functools.partial`` of one) that draws a truth from its seed, runs the filter and
returns :class:`~relaysim.estimation.ensemble.CaseRun`. :func:`run_monte_carlo` runs the
seeds ``base_seed + k``, k = 0 … N − 1, inline, on a local process pool or on a Dask
cluster (:func:`relaysim.batch.executors.run_tasks`, the machinery of the sweeps), and
returns the members in seed order whatever the order they finished in. A member that
raises, returns something else or whose process dies becomes a failure record with its
seed and the message; the ensemble statistics leave it out and list it.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, replace

from relaysim.batch.executors import (
    check_picklable,
    connect_scheduler,
    one_line,
    run_tasks,
    scheduler_address,
)
from relaysim.estimation.consistency import DEFAULT_BAND_PROBABILITY
from relaysim.estimation.ensemble import CaseRun, ensemble_stats, failed_run

MAX_RUNS = 100_000
"""Most members one call may run (a guard against a typo in ``n_runs``)."""


@dataclass(frozen=True)
class MonteCarloResult:
    """The members of a Monte Carlo run, in seed order.

    Parameters
    ----------
    status : str
        "ok" (every member ok), "partial" (some not) or "failed" (none ok).
    message : str
        Counts, and the seed and message of each member that failed.
    runs : tuple of CaseRun
        One per seed, in seed order; a failed member has status other than "ok".
    seeds : tuple of int
        base_seed, base_seed + 1, ...
    n_ok : int
        Members with status "ok".
    failures : tuple of (int, str)
        (seed, "status: message") of each member that is not ok.
    elapsed_s : float
        Wall time of the run [s].
    """

    status: str
    message: str
    runs: tuple
    seeds: tuple
    n_ok: int
    failures: tuple
    elapsed_s: float

    def ensemble(self, probability=DEFAULT_BAND_PROBABILITY, required_fraction=0.9):
        """Per-epoch statistics of the ok members (the failed ones listed, not used).

        Parameters
        ----------
        probability : float, default DEFAULT_BAND_PROBABILITY
            Probability of the NEES and NIS bands.
        required_fraction : float, default 0.9
            Fraction of epochs in band for a "consistent" verdict.

        Returns
        -------
        EnsembleStats
            As :func:`relaysim.estimation.ensemble.ensemble_stats` returns.
        """
        return ensemble_stats(self.runs, probability, required_fraction)


def run_member(case, seed: int) -> CaseRun:
    """Run one member where the work happens; never raises.

    Parameters
    ----------
    case : callable
        ``case(seed) -> CaseRun``.
    seed : int
        The member's seed.

    Returns
    -------
    CaseRun
        The case's, with ``seed`` set; a failure record (status "error") when the case
        raised or returned something other than a CaseRun.
    """
    try:
        run = case(seed)
        if not isinstance(run, CaseRun):
            raise TypeError(f"the case returned {type(run).__name__}, not a CaseRun")
        return replace(run, seed=seed)
    except Exception as exc:  # a failed member is recorded, the ensemble goes on
        return failed_run(seed, one_line(f"{type(exc).__name__}: {exc}"))


def run_monte_carlo(
    case, n_runs: int, base_seed: int = 0, workers=None, scheduler=None, progress=False
) -> MonteCarloResult:
    """Run ``case`` on the seeds base_seed … base_seed + n_runs − 1.

    Parameters
    ----------
    case : callable
        ``case(seed: int) -> CaseRun``; picklable (top-level function or a
        functools.partial of one) unless run inline.
    n_runs : int
        Number of members, 1 to :data:`MAX_RUNS`.
    base_seed : int, default 0
        Seed of the first member.
    workers : int or None, default None
        Local processes (None: os.cpu_count()); 0 runs the members in this process.
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (connected, then closed) or a connected client; used
        instead of ``workers`` when given.
    progress : bool, default False
        A tqdm bar, one step per member.

    Returns
    -------
    MonteCarloResult
        The members in seed order, the failures with their seeds.

    Raises
    ------
    ValueError
        Before any work: ``n_runs`` or ``base_seed`` not an integer, ``n_runs`` out of
        range, ``workers`` negative.
    SweepError
        Before any work: an unpicklable case for a pool or cluster, an unparsable or
        unreachable scheduler.
    """
    _check(n_runs, base_seed, workers)
    t_start = time.perf_counter()
    seeds = tuple(int(base_seed) + k for k in range(n_runs))
    client = scheduler
    if workers != 0 or scheduler is not None:
        check_picklable(case)
    if isinstance(scheduler, str):
        client = connect_scheduler(scheduler_address(scheduler))
    runs: dict[int, CaseRun] = {}
    tasks = [(seed, run_member, (case, seed)) for seed in seeds]
    from tqdm.auto import tqdm

    bar = tqdm(total=n_runs, disable=not progress, desc="monte carlo", unit="run")
    try:
        with contextlib.closing(run_tasks(tasks, workers, client, _lost_member)) as finished:
            for seed, run in finished:
                runs[seed] = run
                bar.update(1)
    finally:
        bar.close()
        if client is not None and client is not scheduler:
            client.close()
    ordered = tuple(runs[s] for s in seeds)
    failures = tuple((r.seed, f"{r.status}: {r.message}") for r in ordered if r.status != "ok")
    n_ok = n_runs - len(failures)
    status = "ok" if not failures else ("partial" if n_ok else "failed")
    message = f"{n_ok}/{n_runs} members ok (seeds {seeds[0]}..{seeds[-1]})"
    if failures:
        shown = "; ".join(f"seed {s}: {m}" for s, m in failures[:10])
        more = f"; and {len(failures) - 10} more" if len(failures) > 10 else ""
        message += f"; failed: {shown}{more}"
    elapsed = time.perf_counter() - t_start
    return MonteCarloResult(status, message, ordered, seeds, n_ok, failures, elapsed)


def _check(n_runs, base_seed, workers) -> None:
    for name, value in (("n_runs", n_runs), ("base_seed", base_seed)):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"run_monte_carlo: {name} must be an integer, got {value!r}")
    if not 1 <= n_runs <= MAX_RUNS:
        raise ValueError(f"run_monte_carlo: n_runs must be in 1..{MAX_RUNS}, got {n_runs}")
    if workers is not None and not (isinstance(workers, int) and workers >= 0):
        raise ValueError(
            f"run_monte_carlo: workers must be an integer >= 0 (0 runs inline), got {workers!r}"
        )


def _lost_member(seed, exc) -> CaseRun:
    return failed_run(seed, one_line(f"worker process failed: {type(exc).__name__}: {exc}"))


__all__ = ["MAX_RUNS", "MonteCarloResult", "run_member", "run_monte_carlo"]
