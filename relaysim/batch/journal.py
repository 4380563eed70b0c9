"""The sweep's CSV journal of finished points (``sweep.csv``).

``sweep.csv`` gets one row per finished point, appended with flush + fsync, so a killed
sweep loses only the points in flight. The settings the rows were computed with are
recorded beside it, in ``sweep.json`` (:mod:`relaysim.batch.sidecar`).

CSV columns: point_id, status ("ok" | "error"), error, seed, one column per varied key,
then the union of the worker's figures (in the worker's order when it returns a fixed
schema; otherwise by first appearance in grid order). Values are written by
:func:`format_value`; a row's point id (:func:`point_id`) hashes its overrides and seed.

The functions here return problems (one message per problem) rather than raise, so that
:mod:`relaysim.batch.sweep` turns them into one ``SweepError``.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

FIXED_COLUMNS = ("point_id", "status", "error", "seed")
"""The first columns of every sweep CSV, before the varied keys and the figures."""


def format_value(value: object) -> str:
    """A value as written in the CSV (and hashed into point ids).

    Parameters
    ----------
    value : object
        None, a bool, int, float (numpy scalars too), a list, tuple or array of those, or
        anything else (taken as ``str``).

    Returns
    -------
    str
        TOML-like: true/false, floats in shortest round-trip form, NaN/inf as nan/inf,
        sequences as ``[a, b]``, None as ''.
    """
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


def point_id(overrides: Mapping[str, object], seed: int | None) -> str:
    """Stable 12-hex id: SHA-1 of the sorted, formatted overrides and the seed.

    Parameters
    ----------
    overrides : mapping of str to object
        Key path -> value; each value's type name is hashed with it (1 and 1.0 differ).
    seed : int or None
        The point's seed.

    Returns
    -------
    str
        12 lowercase hex digits.
    """
    canon = json.dumps(
        {
            "o": sorted((k, type(v).__name__, format_value(v)) for k, v in overrides.items()),
            "s": seed,
        },
        sort_keys=True,
    )
    return hashlib.sha1(canon.encode()).hexdigest()[:12]


def journal_row(point, status: str, figures: Mapping[str, str], error: str) -> dict[str, str]:
    """One CSV row of a finished ``point``: the fixed columns, its overrides formatted,
    then its figures (already formatted).

    Parameters
    ----------
    point : SweepPoint
        The finished point.
    status : str
        "ok" or "error".
    figures : mapping of str to str
        Figure -> formatted value.
    error : str
        The error message ("" if ok).

    Returns
    -------
    dict of str to str
        Column -> cell.
    """
    row = {"point_id": point.point_id, "status": status, "error": error}
    row["seed"] = format_value(point.seed)
    row.update({k: format_value(v) for k, v in point.overrides.items()})
    row.update(figures)
    return row


def _atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temp file in the same directory + os.replace."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class CsvJournal:
    """The sweep CSV: one header row, rows appended with flush + fsync; rewritten
    atomically (temp file + os.replace) when a row brings new columns, and at the end.

    The file is written (header and ``rows``) and opened for appending on construction.

    Parameters
    ----------
    path : pathlib.Path
        The CSV file.
    base_columns : list of str
        The first columns (fixed columns, then the varied keys).
    rows : list of dict of str to str
        Rows already finished (kept on resume); the journal appends to this list.
    """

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
        # a key outside the columns is empty in every row (_columns keeps each key that
        # is not): an empty text figure (navigation_status of a run without navigation)
        w = csv.DictWriter(
            buf, self.columns, restval="", extrasaction="ignore", lineterminator="\n"
        )
        if header:
            w.writeheader()
        w.writerows(rows)
        return buf.getvalue()

    def rewrite(self) -> None:
        """Write the header and every row atomically, then reopen the file for appending."""
        self.close()
        _atomic_write(self.path, self._text(self.rows, header=True))
        self._file = open(self.path, "a", newline="", encoding="utf-8")

    def append(self, row: dict[str, str]) -> None:
        """Add one row: appended with flush + fsync, or a rewrite if it brings new columns.

        Parameters
        ----------
        row : dict of str to str
            Column -> cell (:func:`journal_row`); empty cells add no column.
        """
        self.rows.append(row)
        if any(k not in self.columns and v != "" for k, v in row.items()):
            self.columns = self._columns(self.rows)
            self.rewrite()
            return
        self._file.write(self._text([{k: v for k, v in row.items() if k in self.columns}], False))
        self._file.flush()
        os.fsync(self._file.fileno())

    def finish(self, order: dict[str, int]) -> None:
        """Sort the rows into grid order, rewrite the file and close it.

        Parameters
        ----------
        order : dict of str to int
            Point id -> grid index; every row's id must be in it.
        """
        self.rows.sort(key=lambda r: order[r["point_id"]])
        self.columns = self._columns(self.rows)
        self.rewrite()
        self.close()

    def close(self) -> None:
        """Close the file if it is open (idempotent)."""
        if self._file is not None:
            self._file.close()
            self._file = None


def read_finished(
    path: Path, known_ids: set[str], retry_errors: bool
) -> tuple[list[dict[str, str]], list[str]]:
    """(rows to keep, problems) of an existing sweep CSV on resume.

    A torn last line (a kill mid-row) and rows with the wrong field count are dropped, so
    their points run again. Rows of points not in ``known_ids`` are a problem (another
    grid); so is a file without the fixed columns.

    Parameters
    ----------
    path : pathlib.Path
        The sweep CSV; missing or empty: nothing to keep, no problem.
    known_ids : set of str
        The point ids of the new sweep.
    retry_errors : bool
        Drop "error" rows too, so that those points run again.

    Returns
    -------
    rows : list of dict of str to str
        The rows to keep (non-empty cells and the fixed columns), one per point id.
    problems : list of str
        One message per problem; with problems no row is kept.
    """
    if not path.exists():
        return [], []
    text = path.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]  # killed mid-row: drop the partial line
    reader = csv.DictReader(io.StringIO(text))
    if reader.fieldnames is None:
        return [], []
    missing = [c for c in FIXED_COLUMNS if c not in reader.fieldnames]
    if missing:
        return [], [f"{path}: cannot resume, not a sweep CSV (no column {missing[0]})"]
    rows, foreign = {}, []
    for r in reader:
        if None in r or any(v is None for v in r.values()):
            continue  # wrong field count: a damaged row, run the point again
        if r["point_id"] not in known_ids:
            foreign.append(r["point_id"])
        elif r["status"] == "ok" or (r["status"] == "error" and not retry_errors):
            rows[r["point_id"]] = {k: v for k, v in r.items() if v != ""} | {
                c: r[c] for c in FIXED_COLUMNS
            }
    if foreign:
        return [], [
            f"{path}: cannot resume, {len(foreign)} rows (e.g. point "
            f"{foreign[0]}) are not points of this sweep; different --vary "
            f"or --samples? Use another output file or drop --resume"
        ]
    return list(rows.values()), []


__all__ = [
    "FIXED_COLUMNS",
    "CsvJournal",
    "format_value",
    "journal_row",
    "point_id",
    "read_finished",
]
