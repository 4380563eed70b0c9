"""What-if sweeps: a grid (or Monte Carlo seeds) of scenario overrides, run in parallel.

The grid is :mod:`relaysim.batch.spec`'s, the executors :mod:`relaysim.batch.executors`',
the CSV journal :mod:`relaysim.batch.journal`'s; this module runs a sweep end to end.

A sweep is a list of :class:`SweepPoint` (overrides by dotted key path + a seed), a
picklable ``worker(overrides, seed) -> dict`` of headline figures, and one CSV.

- ``parse_vary(["traffic.data_rate_kbps=10,20", "body.density_g_cm3=2:4:3"])`` parses the
  ``--vary`` specs (values parsed as by ``--set``: TOML scalars or arrays, bare words
  as strings; ``start:stop:num`` is a linspace).
- ``grid_points(vary, samples, base_seed)`` is their Cartesian product in a fixed order
  (first key outermost, Monte Carlo seeds innermost), each point with a stable id.
- ``run_sweep(points, worker, csv)`` runs them on a local process pool, in this process
  (``workers=0``) or on a Dask cluster (``scheduler=address``). Every finished point is
  appended to the CSV at once (flush + fsync), so a killed sweep loses only the points
  in flight; ``resume=True`` skips the ids already there (and, given a fingerprint of
  the settings, refuses a journal made with others). At the end the CSV is rewritten in
  grid order, so a resumed sweep and an uninterrupted one give the same file. The files
  are :mod:`relaysim.batch.journal`'s and :mod:`relaysim.batch.sidecar`'s.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from relaysim.batch.executors import (
    Worker,
    check_picklable,
    connect_scheduler,
    execute,
    scheduler_address,
)
from relaysim.batch.journal import (
    FIXED_COLUMNS,
    CsvJournal,
    format_value,
    journal_row,
    point_id,
    read_finished,
)
from relaysim.batch.sidecar import resume_problems, write_sidecar
from relaysim.batch.spec import (
    SweepError,
    SweepPoint,
    SweepSpecError,
    grid_points,
    parse_vary,
    validate_points,
)


@dataclass
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Parameters
    ----------
    status : str
        "ok" (every point ok), "partial" (some points failed; see ``failures``) or
        "interrupted" (stopped by KeyboardInterrupt; the CSV holds the finished points, in
        grid order, and a resume completes it).
    message : str
        One line: points ok, failed and resumed, and the CSV.
    csv_path : pathlib.Path
        The sweep CSV.
    n_points : int
        Points in the grid.
    n_ok, n_error : int
        Rows in the CSV with status "ok", "error".
    n_skipped : int
        Points kept from the journal on resume (not run again).
    n_run : int
        Points run by this call.
    elapsed_s : float
        Wall time of the call [s].
    columns : list of str
        The CSV's columns.
    failures : list of tuple[str, str]
        (point_id, message) of every "error" row.
    """

    status: str
    message: str
    csv_path: Path
    n_points: int
    n_ok: int
    n_error: int
    n_skipped: int
    n_run: int
    elapsed_s: float
    columns: list[str]
    failures: list[tuple[str, str]] = field(default_factory=list)


def run_sweep(
    points: list[SweepPoint],
    worker: Worker,
    out_csv_path: str | os.PathLike,
    workers: int | None = None,
    scheduler: str | object | None = None,
    resume: bool = False,
    progress: bool = True,
    validate_point: Callable[[dict[str, object]], list[str]] | None = None,
    retry_errors: bool = False,
    fingerprint: Mapping[str, object] | None = None,
    connect_timeout_s: float = 5.0,
) -> SweepResult:
    """Run every point with ``worker(overrides, seed) -> {figure: value}`` and write the CSV.

    ``worker`` must be picklable (a top-level function or a functools.partial of one).
    Executor: a ProcessPoolExecutor with ``workers`` (None -> os.cpu_count(), >= 0)
    processes; ``workers=0`` runs in this process; ``scheduler`` (an address such as
    "tcp://127.0.0.1:8786", or a distributed.Client) runs on that Dask cluster instead;
    an address is connected to (``connect_timeout_s`` [s]) before any work.
    ``validate_point`` (overrides -> error strings) is called for every point first.
    ``fingerprint`` (see :func:`~relaysim.batch.sidecar.sweep_fingerprint`), when
    given, is written to the sidecar ``<csv>.json`` before the first row, and on
    ``resume`` must equal the sidecar's. Every such problem raises :class:`SweepError`
    before work starts or any file is touched. A worker exception is recorded as status
    "error" with its message and the sweep goes on. ``resume`` keeps the rows already in
    the CSV (ok, and error unless ``retry_errors``).

    Parameters
    ----------
    points : list of SweepPoint
        The grid (:func:`grid_points`); ids must be distinct.
    worker : Worker
        ``worker(overrides, seed) -> {figure: value}``.
    out_csv_path : str or os.PathLike
        The sweep CSV.
    workers : int, optional
        Local processes (>= 0; None: os.cpu_count()); 0 runs in this process.
    scheduler : str or distributed.Client, optional
        A Dask scheduler address or client, used instead of ``workers``; a client given
        is not closed.
    resume : bool, default False
        Keep the rows already in the CSV and run only the other points.
    progress : bool, default True
        A tqdm bar.
    validate_point : callable, optional
        ``validate_point(overrides) -> list of str``, called for every point first.
    retry_errors : bool, default False
        On resume, run the "error" points again.
    fingerprint : mapping of str to object, optional
        The settings (:func:`~relaysim.batch.sidecar.sweep_fingerprint`).
    connect_timeout_s : float, default 5.0
        Timeout for connecting to a scheduler address [s].

    Returns
    -------
    SweepResult
        The counts, failures and status; the CSV is complete and in grid order.

    Raises
    ------
    SweepError
        Before any work or file is touched: duplicate point ids, bad ``workers``, a point
        that does not validate, a journal that cannot be resumed, an unparsable or
        unreachable scheduler, an unpicklable worker for a process pool.
    """
    t_start = time.perf_counter()
    path = Path(out_csv_path)
    _check_arguments(points, workers)
    if validate_point is not None:
        errors = validate_points(points, validate_point)
        if errors:
            raise SweepError(errors)
    kept = _resume_rows(path, points, retry_errors, fingerprint) if resume else []
    varied = list(dict.fromkeys(k for p in points for k in p.overrides))
    done = {r["point_id"] for r in kept}
    todo = [p for p in points if p.point_id not in done]
    client = scheduler
    if isinstance(scheduler, str):
        address = scheduler_address(scheduler)
        client = connect_scheduler(address, connect_timeout_s) if todo else None
    elif todo and scheduler is None and workers != 0:
        check_picklable(worker)
    status = "ok"
    try:
        if fingerprint is not None:
            write_sidecar(path, fingerprint)
        journal = CsvJournal(path, list(FIXED_COLUMNS) + varied, kept)
        bar = _progress_bar(len(points), len(done), progress)
        try:
            with contextlib.closing(execute(todo, worker, workers, client)) as finished:
                for point, (st, figures, err) in finished:
                    journal.append(journal_row(point, st, figures, err))
                    bar.update(1)
        except KeyboardInterrupt:
            status = "interrupted"
        finally:
            bar.close()
            journal.finish({p.point_id: p.index for p in points})
    finally:
        if client is not None and client is not scheduler:
            client.close()
    failures = [(r["point_id"], r["error"]) for r in journal.rows if r["status"] == "error"]
    n_ok = sum(r["status"] == "ok" for r in journal.rows)
    if status == "ok" and failures:
        status = "partial"
    message = (
        f"{n_ok}/{len(points)} points ok, {len(failures)} failed, {len(done)} resumed from {path}"
    )
    return SweepResult(
        status, message, path, len(points), n_ok, len(failures), len(done),
        len(journal.rows) - len(done), time.perf_counter() - t_start, list(journal.columns),
        failures,
    )  # fmt: skip


def _check_arguments(points: list[SweepPoint], workers: int | None) -> None:
    ids = [p.point_id for p in points]
    if len(set(ids)) != len(ids):
        raise SweepError(["sweep points have duplicate ids (the same overrides twice)"])
    if workers is not None and not (isinstance(workers, int) and workers >= 0):
        raise SweepError(
            [f"--workers: must be an integer >= 0 (0 runs the points inline), got {workers}"]
        )


def _resume_rows(path: Path, points, retry_errors: bool, fingerprint) -> list[dict[str, str]]:
    """The rows of the journal to keep; SweepError if it was made with other settings."""
    problems = resume_problems(path, fingerprint) if fingerprint is not None else []
    if problems:
        raise SweepError(problems)
    rows, problems = read_finished(path, {p.point_id for p in points}, retry_errors)
    if problems:
        raise SweepError(problems)
    return rows


def _progress_bar(total: int, initial: int, enabled: bool):
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, disable=not enabled, desc="sweep", unit="pt")


def read_sweep_csv(path: str | os.PathLike):
    """The sweep CSV as a pandas DataFrame.

    Parameters
    ----------
    path : str or os.PathLike
        The sweep CSV.

    Returns
    -------
    pandas.DataFrame
        One row per point; point_id and error as strings, seed as nullable Int64.
    """
    import pandas as pd

    return pd.read_csv(path, dtype={"point_id": str, "error": str, "seed": "Int64"})


__all__ = [
    "FIXED_COLUMNS",
    "SweepError",
    "SweepPoint",
    "SweepResult",
    "SweepSpecError",
    "connect_scheduler",
    "format_value",
    "grid_points",
    "parse_vary",
    "point_id",
    "read_sweep_csv",
    "run_sweep",
    "scheduler_address",
    "validate_points",
]
