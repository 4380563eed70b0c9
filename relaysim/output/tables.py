"""Result records -> pandas DataFrames -> CSV and Markdown files.

Generic helpers shared by every table: dataclass records to a DataFrame, CSV writing
with one header row, Markdown through :meth:`pandas.DataFrame.to_markdown` (tabulate).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from pathlib import Path

import pandas as pd


def records_frame(records: Iterable, columns: list[str] | None = None) -> pd.DataFrame:
    """DataFrame of dataclass records (one row each).

    Parameters
    ----------
    records : iterable
        Dataclass instances or mappings.
    columns : list of str, optional
        Selects and orders the columns (a missing one is all NaN).

    Returns
    -------
    pandas.DataFrame
        One row per record, one column per field.
    """
    rows = [dataclasses.asdict(r) if dataclasses.is_dataclass(r) else dict(r) for r in records]
    df = pd.DataFrame(rows)
    if columns is not None:
        df = df.reindex(columns=columns)
    return df


def write_csv(df: pd.DataFrame, path: Path) -> Path:
    """Write ``df`` as CSV (one header row, no index, full float precision).

    Floats are written by ``repr`` (pandas' default without ``float_format``): the
    shortest text that reads back to the same double, so ``float()`` (and pandas'
    ``read_csv``) gives every value back bit for bit.

    Parameters
    ----------
    df : pandas.DataFrame
        The table.
    path : pathlib.Path
        The CSV file (replaced).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    df.to_csv(path, index=False)
    return path


def write_parquet(df: pd.DataFrame, path: Path) -> Path:
    """Write ``df`` as Parquet (columnar, typed, compressed; needs pyarrow).

    Parameters
    ----------
    df : pandas.DataFrame
        The table.
    path : pathlib.Path
        The Parquet file (replaced).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    df.to_parquet(path, index=False, engine="pyarrow")
    return path


def parquet_available() -> bool:
    """True if pyarrow (the optional dependency of the "parquet" format) imports.

    Returns
    -------
    bool
        Whether ``write_parquet`` can run.
    """
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


TABLE_FORMATS = {"csv": (".csv", write_csv), "parquet": (".parquet", write_parquet)}
"""``output.format`` -> (file suffix, writer) of the run's tables."""


def markdown(df: pd.DataFrame, floatfmt: str = ".6g") -> str:
    """GitHub-flavoured Markdown table of ``df`` (no index).

    Parameters
    ----------
    df : pandas.DataFrame
        The table.
    floatfmt : str, default ".6g"
        Format of the floats.

    Returns
    -------
    str
        The table, or ``_(no rows)_`` for an empty one.
    """
    if df.empty:
        return "_(no rows)_"
    return df.to_markdown(index=False, floatfmt=floatfmt)


ORBIT_COLUMNS = [
    "orbiter",
    "status",
    "end_s",
    "mean_speed_rotating_m_s",
    "mean_speed_inertial_m_s",
    "min_altitude_m",
    "max_altitude_m",
    "min_radius_m",
    "max_radius_m",
    "jacobi_rel_drift",
    "mean_altitude_m",
    "mean_radius_m",
    "n_orbits",
    "period_s",
    "nfev",
    "message",
]
"""orbit.csv: the design's fixed columns first, then extras."""


def orbit_frame(stats: Iterable) -> pd.DataFrame:
    """orbit.csv rows from :class:`~relaysim.physics.orbit_stats.OrbitStats` records.

    Parameters
    ----------
    stats : iterable of OrbitStats
        One per orbiter.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`ORBIT_COLUMNS`, SI units as their names say.
    """
    return records_frame(stats, ORBIT_COLUMNS)


__all__ = ["records_frame", "write_csv", "markdown", "orbit_frame", "ORBIT_COLUMNS"]
