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
  in flight; ``resume=True`` skips the ids already there. At the end the CSV is rewritten
  in grid order, so a resumed sweep and an uninterrupted one give the same file.

CSV columns: point_id, status ("ok" | "error"), error, seed, one column per varied key,
then the union of the worker's figures (in the worker's order when it returns a fixed
schema; otherwise by first appearance in grid order).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import itertools
import json
import math
import os
import pickle
import re
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from relaysim.scenario.overrides import parse_value

FIXED_COLUMNS = ("point_id", "status", "error", "seed")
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


def format_value(value: object) -> str:
    """A value as written in the CSV (and hashed into point ids): TOML-like, floats in
    shortest round-trip form, NaN/inf as nan/inf, None as ''."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        v = float(value)
        return "nan" if math.isnan(v) else repr(v)
    if isinstance(value, list | tuple | np.ndarray):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def parse_vary(specs: list[str]) -> dict[str, list[object]]:
    """Parse ``key.path=v1,v2,...`` specs into {key path: [values]} (spec order kept).

    An item ``start:stop:num`` expands to ``numpy.linspace(start, stop, num)`` floats.
    Raises :class:`SweepSpecError` naming the key for: no '=', a malformed key path, an
    empty value list or item, num < 1, a duplicate value, a key given twice.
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


def point_id(overrides: Mapping[str, object], seed: int | None) -> str:
    """Stable 12-hex id: SHA-1 of the sorted, formatted overrides and the seed."""
    canon = json.dumps(
        {
            "o": sorted((k, type(v).__name__, format_value(v)) for k, v in overrides.items()),
            "s": seed,
        },
        sort_keys=True,
    )
    return hashlib.sha1(canon.encode()).hexdigest()[:12]


def grid_points(
    vary: Mapping[str, list[object]], samples: int | None = None, base_seed: int | None = None
) -> list[SweepPoint]:
    """Cartesian product of ``vary`` (first key outermost), times ``samples`` Monte Carlo
    seeds ``base_seed + k`` (k = 0..samples-1, innermost; base_seed None -> 0). Without
    ``samples`` every point has seed ``base_seed`` (None: the scenario's own seed)."""
    if samples is not None and samples < 1:
        raise SweepSpecError("--samples", f"must be >= 1, got {samples}")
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


def _row(point: SweepPoint, status: str, figures: dict[str, str], error: str) -> dict:
    row = {
        "point_id": point.point_id,
        "status": status,
        "error": error,
        "seed": format_value(point.seed),
    }
    row.update({k: format_value(v) for k, v in point.overrides.items()})
    row.update(figures)
    return row


class _CsvJournal:
    """The sweep CSV: one header row, rows appended with flush + fsync; rewritten
    atomically (temp file + os.replace) when a row brings new columns, and at the end."""

    def __init__(self, path: Path, base_columns: list[str], rows: list[dict[str, str]]):
        self.path = path
        self.base = base_columns
        self.rows = rows
        self.columns = self._columns(rows)
        self._file = None
        self.rewrite()

    def _columns(self, rows: list[dict[str, str]]) -> list[str]:
        extra: dict[str, None] = {}
        for r in rows:
            for k, v in r.items():
                if k not in self.base and v != "":
                    extra.setdefault(k, None)
        return self.base + list(extra)

    def _text(self, rows: list[dict[str, str]], header: bool) -> str:
        buf = io.StringIO()
        w = csv.DictWriter(buf, self.columns, restval="", extrasaction="raise", lineterminator="\n")
        if header:
            w.writeheader()
        w.writerows(rows)
        return buf.getvalue()

    def rewrite(self) -> None:
        self.close()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.")
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
            f.write(self._text(self.rows, header=True))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)
        self._file = open(self.path, "a", newline="", encoding="utf-8")

    def append(self, row: dict[str, str]) -> None:
        self.rows.append(row)
        if any(k not in self.columns and v != "" for k, v in row.items()):
            self.columns = self._columns(self.rows)
            self.rewrite()
            return
        self._file.write(self._text([{k: v for k, v in row.items() if k in self.columns}], False))
        self._file.flush()
        os.fsync(self._file.fileno())

    def finish(self, order: dict[str, int]) -> None:
        self.rows.sort(key=lambda r: order[r["point_id"]])
        self.columns = self._columns(self.rows)
        self.rewrite()
        self.close()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def _read_finished(path: Path, points: list[SweepPoint], retry_errors: bool):
    """Rows of an existing sweep CSV to keep on resume (a torn last line is dropped)."""
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]  # killed mid-row: drop the partial line
    reader = csv.DictReader(io.StringIO(text))
    if reader.fieldnames is None:
        return []
    missing = [c for c in FIXED_COLUMNS if c not in reader.fieldnames]
    if missing:
        raise SweepError([f"{path}: cannot resume, not a sweep CSV (no column {missing[0]})"])
    known = {p.point_id for p in points}
    rows, foreign = {}, []
    for r in reader:
        if None in r or any(v is None for v in r.values()):
            continue  # wrong field count: a damaged row, run the point again
        if r["point_id"] not in known:
            foreign.append(r["point_id"])
        elif r["status"] == "ok" or (r["status"] == "error" and not retry_errors):
            rows[r["point_id"]] = {k: v for k, v in r.items() if v != ""} | {
                c: r[c] for c in FIXED_COLUMNS
            }
    if foreign:
        raise SweepError(
            [
                f"{path}: cannot resume, {len(foreign)} rows (e.g. point "
                f"{foreign[0]}) are not points of this sweep; different --vary "
                f"or --samples? Use another output file or drop --resume"
            ]
        )
    return list(rows.values())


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
) -> SweepResult:
    """Run every point with ``worker(overrides, seed) -> {figure: value}`` and write the CSV.

    ``worker`` must be picklable (a top-level function or a functools.partial of one).
    Executor: a ProcessPoolExecutor with ``workers`` (None -> os.cpu_count()) processes;
    ``workers=0`` runs in this process; ``scheduler`` (an address such as
    "tcp://127.0.0.1:8786", or a distributed.Client) runs on that Dask cluster instead.
    ``validate_point`` (overrides -> error strings) is called for every point first; any
    error raises :class:`SweepError` before work starts or the CSV is touched. A worker
    exception is recorded as status "error" with its message and the sweep goes on.
    ``resume`` keeps the rows already in the CSV (ok, and error unless ``retry_errors``).
    """
    t_start = time.perf_counter()
    path = Path(out_csv_path)
    ids = [p.point_id for p in points]
    if len(set(ids)) != len(ids):
        raise SweepError(["sweep points have duplicate ids (the same overrides twice)"])
    if validate_point is not None:
        errors = validate_points(points, validate_point)
        if errors:
            raise SweepError(errors)
    kept = _read_finished(path, points, retry_errors) if resume else []
    varied = list(dict.fromkeys(k for p in points for k in p.overrides))
    done = {r["point_id"] for r in kept}
    todo = [p for p in points if p.point_id not in done]
    if todo and scheduler is None and workers != 0:
        _check_picklable(worker)
    journal = _CsvJournal(path, list(FIXED_COLUMNS) + varied, kept)
    bar = _progress_bar(len(points), len(done), progress)
    status = "ok"
    try:
        with contextlib.closing(_execute(todo, worker, workers, scheduler)) as finished:
            for point, (st, figures, err) in finished:
                journal.append(_row(point, st, figures, err))
                bar.update(1)
    except KeyboardInterrupt:
        status = "interrupted"
    finally:
        bar.close()
        journal.finish({p.point_id: p.index for p in points})
    failures = [(r["point_id"], r["error"]) for r in journal.rows if r["status"] == "error"]
    n_ok = sum(r["status"] == "ok" for r in journal.rows)
    if status == "ok" and failures:
        status = "partial"
    message = (
        f"{n_ok}/{len(points)} points ok, {len(failures)} failed, {len(done)} resumed from {path}"
    )
    return SweepResult(
        status,
        message,
        path,
        len(points),
        n_ok,
        len(failures),
        len(done),
        len(journal.rows) - len(done),
        time.perf_counter() - t_start,
        list(journal.columns),
        failures,
    )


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


def _execute_dask(todo, worker, scheduler):
    from distributed import Client, as_completed

    client = scheduler if hasattr(scheduler, "submit") else Client(scheduler)
    try:
        futures = {
            client.submit(_run_point, worker, p.overrides, p.seed, pure=False): p for p in todo
        }
        for fut in as_completed(list(futures)):
            yield futures[fut], _future_outcome(fut)
    finally:
        if client is not scheduler:
            client.close()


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
    "format_value",
    "grid_points",
    "parse_vary",
    "point_id",
    "read_sweep_csv",
    "run_sweep",
    "validate_points",
]
