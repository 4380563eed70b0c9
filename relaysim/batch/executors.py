"""Where sweep points run: in this process, on a local process pool or on a Dask cluster.

Every executor yields ``(point, (status, figures, error))`` as points finish; a worker
exception or a dead worker process is an "error" outcome, never an exception.
:func:`run_tasks` is the machinery underneath, for any picklable call (Monte Carlo
members, :mod:`relaysim.batch.montecarlo`).
"""

from __future__ import annotations

import asyncio
import os
import pickle
import socket
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from urllib.parse import urlsplit

from relaysim.batch.journal import FIXED_COLUMNS, format_value
from relaysim.batch.spec import SweepError, SweepPoint

Worker = Callable[[dict[str, object], int | None], Mapping[str, object]]


def run_point(worker: Worker, overrides: dict[str, object], seed: int | None):
    """Run one point where the work happens (child process or Dask worker); never raises.

    Parameters
    ----------
    worker : Worker
        ``worker(overrides, seed) -> {figure: value}``; it gets a copy of ``overrides``.
    overrides : dict of str to object
        The point's key path -> value.
    seed : int or None
        The point's seed.

    Returns
    -------
    status : str
        "ok", or "error" when the worker raised or returned something other than a
        mapping of new string columns (not a fixed column, not an override key).
    figures : dict of str to str
        Figure -> value formatted by :func:`~relaysim.batch.journal.format_value`; empty
        on error.
    error : str
        "" if ok, else the exception type and message on one line.
    """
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
        return "error", {}, one_line(f"{type(exc).__name__}: {exc}")


def one_line(text: str) -> str:
    """The non-blank lines of ``text``, stripped and joined by " | " (a CSV cell).

    Parameters
    ----------
    text : str
        Any text (or an object, taken as ``str``).

    Returns
    -------
    str
        One line.
    """
    return " | ".join(line.strip() for line in str(text).splitlines() if line.strip())


def scheduler_address(address: str) -> str:
    """Normalise a Dask scheduler address to ``scheme://host:port``.

    Parameters
    ----------
    address : str
        ``host:port``, ``tcp://host:port`` or ``tls://host:port``; no port: 8786.

    Returns
    -------
    str
        ``scheme://host:port``, an IPv6 host in brackets.

    Raises
    ------
    SweepError
        If it cannot be parsed (another scheme, no host, a bad port, a path, query,
        fragment or user name).
    """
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
    """A ``distributed.Client`` of the scheduler at ``address``.

    A TCP connect comes first, so a closed port fails at once, then a bounded handshake.

    Parameters
    ----------
    address : str
        As normalised by :func:`scheduler_address`.
    timeout_s : float, default 5.0
        How long the connect and the handshake may each take [s].

    Returns
    -------
    distributed.Client
        Connected; the caller closes it.

    Raises
    ------
    SweepError
        Naming ``--scheduler``, if nothing answers within ``timeout_s``, the peer is not a
        Dask scheduler, or ``distributed`` is not installed.
    """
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
             f"({type(exc).__name__}: {one_line(exc)})"]
        ) from None  # fmt: skip


def check_picklable(worker: Worker) -> None:
    """Check that ``worker`` can be sent to worker processes.

    Parameters
    ----------
    worker : Worker
        The sweep worker.

    Raises
    ------
    SweepError
        If it cannot be pickled (a lambda or a local function).
    """
    try:
        pickle.dumps(worker)
    except Exception as exc:
        raise SweepError(
            [
                f"the sweep worker {worker!r} cannot be sent to worker processes ({exc}); "
                "use a top-level function or a functools.partial of one, or workers=0"
            ]
        ) from None


def execute(todo: list[SweepPoint], worker: Worker, workers: int | None, scheduler):
    """Yield (point, (status, figures, error)) as points finish, on the chosen executor.

    Parameters
    ----------
    todo : list of SweepPoint
        The points to run.
    worker : Worker
        ``worker(overrides, seed) -> {figure: value}``, picklable unless run inline.
    workers : int or None
        Local processes (None: os.cpu_count()); 0 runs the points in this process.
    scheduler : distributed.Client or None
        A connected Dask client; used instead of ``workers`` when given.

    Yields
    ------
    point : SweepPoint
        A finished point, in order of completion.
    outcome : tuple of (str, dict of str to str, str)
        As :func:`run_point` returns; a dead worker process is an "error" outcome.
    """
    tasks = [(p, run_point, (worker, p.overrides, p.seed)) for p in todo]
    yield from run_tasks(tasks, workers, scheduler, _lost_point)


def run_tasks(tasks: list, workers: int | None, scheduler, lost: Callable):
    """Yield (key, value) as calls ``function(*args)`` finish, on the chosen executor.

    The machinery under :func:`execute`, for any picklable call whose value is picklable
    (a sweep point's figures, a Monte Carlo member's arrays). The calls should not raise:
    catch their exceptions inside ``function`` and return a failure value.

    Parameters
    ----------
    tasks : list of (object, callable, tuple)
        ``(key, function, args)``; the key identifies the call to the caller.
    workers : int or None
        Local processes (None: os.cpu_count()); 0 runs the calls in this process.
    scheduler : distributed.Client or None
        A connected Dask client; used instead of ``workers`` when given.
    lost : callable
        ``lost(key, exc) -> value`` for a call whose process died (e.g. BrokenProcessPool).

    Yields
    ------
    key : object
        A finished call's key, in order of completion (task order when inline).
    value : object
        What the call returned, or ``lost(key, exc)``.
    """
    if not tasks:
        return
    if scheduler is not None:
        yield from _run_dask(tasks, scheduler, lost)
    elif workers == 0:
        for key, function, args in tasks:
            yield key, function(*args)
    else:
        yield from _run_pool(tasks, workers or os.cpu_count() or 1, lost)


def _run_pool(tasks, n_workers: int, lost):
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=min(n_workers, len(tasks)))
    try:
        futures = {pool.submit(function, *args): key for key, function, args in tasks}
        for fut in as_completed(futures):
            yield futures[fut], _future_value(fut, futures[fut], lost)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_dask(tasks, client, lost):
    """On a connected ``distributed.Client`` (closed by the caller)."""
    from distributed import as_completed

    futures = {client.submit(function, *args, pure=False): key for key, function, args in tasks}
    for fut in as_completed(list(futures)):
        yield futures[fut], _future_value(fut, futures[fut], lost)


def _future_value(fut, key, lost):
    try:
        return fut.result()
    except Exception as exc:  # the worker process died, e.g. BrokenProcessPool
        return lost(key, exc)


def _lost_point(point, exc):
    return "error", {}, one_line(f"worker process failed: {type(exc).__name__}: {exc}")


__all__ = ["Worker", "check_picklable", "connect_scheduler", "execute", "one_line", "run_point",
           "run_tasks", "scheduler_address"]  # fmt: skip
