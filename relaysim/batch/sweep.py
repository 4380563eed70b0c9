"""What-if sweeps: a grid (or Monte Carlo seeds) of scenario overrides, run in parallel.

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
  are :mod:`relaysim.batch.journal`'s.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import os
import pickle
import re
import socket
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np

from relaysim.batch.journal import (
    FIXED_COLUMNS,
    CsvJournal,
    format_value,
    journal_row,
    point_id,
    read_finished,
    resume_problems,
    write_sidecar,
)
from relaysim.scenario.overrides import parse_value

_KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*(\.([A-Za-z_][A-Za-z0-9_-]*|\d+))*$")
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_LINSPACE_RE = re.compile(rf"^\s*({_NUM})\s*:\s*({_NUM})\s*:\s*(\d+)\s*$")

Worker = Callable[[dict[str, object], int | None], Mapping[str, object]]


class SweepError(ValueError):
    """Bad sweep input; ``errors`` holds one message per problem (for exit status 2)."""

    def __init__(self, errors: list[str]):
        self.errors = list(errors)
        super().__init__("; ".join(self.errors))


class SweepSpecError(SweepError):
    """A bad ``--vary`` spec; ``key`` names the key path (or the raw spec if no key)."""

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__([f"--vary {key}: {message}"])


@dataclass(frozen=True)
class SweepPoint:
    """One sweep point: ``index`` in grid order, ``overrides`` {key path: value}, ``seed``."""

    index: int
    point_id: str
    overrides: dict[str, object]
    seed: int | None


@dataclass
class SweepResult:
    """Outcome of :func:`run_sweep`.

    ``status`` is "ok" (every point ok), "partial" (some points failed; see ``failures``
    as (point_id, message) pairs) or "interrupted" (stopped by KeyboardInterrupt; the CSV
    holds the finished points, in grid order, and a resume completes it).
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


# --------------------------------------------------------------------------- specs


def _split_top_level(text: str) -> list[str]:
    """Split on commas outside brackets and quotes: ``[1,2],[3,4]`` -> 2 items."""
    items, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    return items


def parse_vary(specs: list[str]) -> dict[str, list[object]]:
    """Parse ``key.path=v1,v2,...`` specs into {key path: [values]} (spec order kept).

    An item ``start:stop:num`` expands to ``numpy.linspace(start, stop, num)`` floats.
    Raises :class:`SweepSpecError` naming the key for: no '=', a malformed key path, an
    empty value list or item, num < 1, a duplicate value, a key given twice, ``seed``.
    """
    vary: dict[str, list[object]] = {}
    for spec in specs:
        if "=" not in spec:
            raise SweepSpecError(spec, "expected key.path=v1,v2,... (no '=' sign)")
        key, _, text = spec.partition("=")
        key = key.strip()
        if not _KEY_RE.match(key):
            raise SweepSpecError(key or spec, "malformed key path (want e.g. traffic.alpha)")
        if key in vary:
            raise SweepSpecError(key, "key given twice; put all its values in one --vary")
        if key in FIXED_COLUMNS:
            raise SweepSpecError(key, "is a column of every sweep; for seeds give --samples N")
        if not text.strip():
            raise SweepSpecError(key, "empty value list")
        values: list[object] = []
        for item in _split_top_level(text):
            if not item.strip():
                raise SweepSpecError(key, f"empty value in {text!r}")
            m = _LINSPACE_RE.match(item)
            if m:
                num = int(m.group(3))
                if num < 1:
                    raise SweepSpecError(key, f"linspace {item.strip()!r} needs num >= 1")
                grid = np.linspace(float(m.group(1)), float(m.group(2)), num)
                values.extend(float(v) for v in grid)
            else:
                values.append(parse_value(item.strip()))
        seen: set[str] = set()
        for v in values:
            numeric = isinstance(v, int | float) and not isinstance(v, bool)
            token = f"num:{float(v)!r}" if numeric else f"{type(v).__name__}:{format_value(v)}"
            if token in seen:
                raise SweepSpecError(key, f"duplicate value {format_value(v)}")
            seen.add(token)
        vary[key] = values
    return vary


def grid_points(
    vary: Mapping[str, list[object]], samples: int | None = None, base_seed: int | None = None
) -> list[SweepPoint]:
    """Cartesian product of ``vary`` (first key outermost), times ``samples`` Monte Carlo
    seeds ``base_seed + k`` (k = 0..samples-1, innermost; base_seed None -> 0). Without
    ``samples`` every point has seed ``base_seed`` (None: the scenario's own seed)."""
    if samples is not None and samples < 1:
        raise SweepError([f"--samples: must be >= 1, got {samples}"])
    keys = list(vary)
    if samples is None:
        seeds: list[int | None] = [base_seed]
    else:
        seeds = [(base_seed or 0) + k for k in range(samples)]
    points = []
    for combo in itertools.product(*(vary[k] for k in keys)):
        overrides = dict(zip(keys, combo, strict=True))
        for seed in seeds:
            points.append(SweepPoint(len(points), point_id(overrides, seed), overrides, seed))
    return points


def validate_points(
    points: list[SweepPoint], validate_point: Callable[[dict[str, object]], list[str]]
) -> list[str]:
    """All distinct errors ``validate_point(overrides)`` reports over ``points`` (each
    distinct override set is checked once), in grid order."""
    errors: list[str] = []
    checked: set[str] = set()
    for p in points:
        pid = point_id(p.overrides, None)
        if pid in checked:
            continue
        checked.add(pid)
        for e in validate_point(dict(p.overrides)):
            if e not in errors:
                errors.append(e)
    return errors


# ------------------------------------------------------------------------- running


def _run_point(worker: Worker, overrides: dict[str, object], seed: int | None):
    """Run one point where the work happens (child process or Dask worker); never raises.
    Returns ("ok", {figure: formatted}, "") or ("error", {}, message)."""
    try:
        figures = worker(dict(overrides), seed)
        if not isinstance(figures, Mapping):
            raise TypeError(f"worker returned {type(figures).__name__}, not a dict")
        out = {}
        for k, v in figures.items():
            if not isinstance(k, str) or k in FIXED_COLUMNS or k in overrides:
                raise ValueError(f"worker returned a reserved or non-string column {k!r}")
            out[k] = format_value(v)
        return "ok", out, ""
    except Exception as exc:  # a failed point is recorded, the sweep goes on
        return "error", {}, _one_line(f"{type(exc).__name__}: {exc}")


def _one_line(text: str) -> str:
    return " | ".join(line.strip() for line in str(text).splitlines() if line.strip())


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
    ``fingerprint`` (see :func:`~relaysim.batch.journal.sweep_fingerprint`), when
    given, is written to the sidecar ``<csv>.json`` before the first row, and on
    ``resume`` must equal the sidecar's. Every such problem raises :class:`SweepError`
    before work starts or any file is touched. A worker exception is recorded as status
    "error" with its message and the sweep goes on. ``resume`` keeps the rows already in
    the CSV (ok, and error unless ``retry_errors``).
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
        _check_picklable(worker)
    status = "ok"
    try:
        if fingerprint is not None:
            write_sidecar(path, fingerprint)
        journal = CsvJournal(path, list(FIXED_COLUMNS) + varied, kept)
        bar = _progress_bar(len(points), len(done), progress)
        try:
            with contextlib.closing(_execute(todo, worker, workers, client)) as finished:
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


def scheduler_address(address: str) -> str:
    """Normalise a Dask scheduler address (``host:port``, ``tcp://host:port``, ``tls://``;
    no port: 8786) to ``scheme://host:port``; SweepError if it cannot be parsed."""
    text = str(address).strip()
    url = urlsplit(text if "://" in text else f"tcp://{text}")
    try:
        port = url.port or 8786
    except ValueError:  # not a number, or out of range
        port = None
    bad = url.scheme not in ("tcp", "tls") or not url.hostname or port is None
    if bad or url.path not in ("", "/") or url.query or url.fragment or url.username:
        raise SweepError(
            [f"--scheduler: cannot parse {address!r} as a Dask scheduler address "
             f"(want tcp://host:port)"]
        )  # fmt: skip
    host = f"[{url.hostname}]" if ":" in url.hostname else url.hostname
    return f"{url.scheme}://{host}:{port}"


def connect_scheduler(address: str, timeout_s: float = 5.0):
    """A ``distributed.Client`` of the scheduler at ``address`` (as normalised by
    :func:`scheduler_address`), or SweepError naming ``--scheduler`` if nothing answers
    within ``timeout_s`` [s] (a TCP connect first, so a closed port fails at once)."""
    url = urlsplit(address)
    try:
        with socket.create_connection((url.hostname, url.port), timeout=timeout_s):
            pass
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise SweepError(
            [f"--scheduler {address}: cannot connect within {timeout_s:g} s ({reason})"]
        ) from None
    try:
        from distributed import Client
        from distributed.comm import connect
    except ImportError:
        raise SweepError(
            ["--scheduler: needs the 'distributed' package (pip install distributed)"]
        ) from None

    async def handshake():  # bounded: a Client on a silent peer can hang for minutes
        comm = await asyncio.wait_for(connect(address, timeout=timeout_s), timeout_s)
        await comm.close()

    try:
        with ThreadPoolExecutor(1) as one:  # its own event loop, even inside a running one
            one.submit(asyncio.run, handshake()).result()
        return Client(address, timeout=timeout_s)
    except Exception as exc:  # whatever the peer did, it is not a usable scheduler
        raise SweepError(
            [f"--scheduler {address}: no Dask scheduler answered within {timeout_s:g} s "
             f"({type(exc).__name__}: {_one_line(exc)})"]
        ) from None  # fmt: skip


def _check_picklable(worker: Worker) -> None:
    try:
        pickle.dumps(worker)
    except Exception as exc:
        raise SweepError(
            [
                f"the sweep worker {worker!r} cannot be sent to worker processes ({exc}); "
                "use a top-level function or a functools.partial of one, or workers=0"
            ]
        ) from None


def _progress_bar(total: int, initial: int, enabled: bool):
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, disable=not enabled, desc="sweep", unit="pt")


def _execute(todo: list[SweepPoint], worker: Worker, workers: int | None, scheduler):
    """Yield (point, (status, figures, error)) as points finish, on the chosen executor."""
    if not todo:
        return
    if scheduler is not None:
        yield from _execute_dask(todo, worker, scheduler)
    elif workers == 0:
        for p in todo:
            yield p, _run_point(worker, p.overrides, p.seed)
    else:
        yield from _execute_pool(todo, worker, workers or os.cpu_count() or 1)


def _execute_pool(todo, worker, n_workers: int):
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=min(n_workers, len(todo)))
    try:
        futures = {pool.submit(_run_point, worker, p.overrides, p.seed): p for p in todo}
        for fut in as_completed(futures):
            yield futures[fut], _future_outcome(fut)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _execute_dask(todo, worker, client):
    """On a connected ``distributed.Client`` (closed by the caller)."""
    from distributed import as_completed

    futures = {client.submit(_run_point, worker, p.overrides, p.seed, pure=False): p for p in todo}
    for fut in as_completed(list(futures)):
        yield futures[fut], _future_outcome(fut)


def _future_outcome(fut):
    try:
        return fut.result()
    except Exception as exc:  # the worker process died, e.g. BrokenProcessPool
        return "error", {}, _one_line(f"worker process failed: {type(exc).__name__}: {exc}")


def read_sweep_csv(path: str | os.PathLike):
    """The sweep CSV as a pandas DataFrame (point_id, seed and error kept as strings)."""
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
