"""Ranging results and seed 000 experiment frames as CSV / Markdown tables."""

from __future__ import annotations

from dataclasses import asdict

import pandas as pd

RANGES_COLUMNS = ["t_tx_s", "t_rx_s", "orbiter", "probe", "true_range_m", "measured_range_m"]
FIXES_COLUMNS = ["t_s", "target", "method", "n_anchors", "error_m", "crlb_m"]


def ranges_frame(result) -> pd.DataFrame:
    """ranges.csv rows (one per exchange) from a RangingResult; contract columns first.

    Parameters
    ----------
    result : RangingResult
        The ranging stage's result.

    Returns
    -------
    pandas.DataFrame
        :data:`RANGES_COLUMNS` then the other fields, each position vector split into
        ``<name>_x_m``, ``_y_m``, ``_z_m`` columns [m].
    """
    rows = [asdict(r) for r in result.ranges]
    df = pd.DataFrame(rows, columns=list(rows[0]) if rows else RANGES_COLUMNS)
    for k in ("r_orbiter_tx_m", "r_orbiter_rx_m", "r_probe_m"):
        if k in df:
            xyz = pd.DataFrame(df.pop(k).tolist(), columns=[f"{k[:-2]}_{a}_m" for a in "xyz"])
            df = pd.concat([df, xyz], axis=1)
    return df[RANGES_COLUMNS + [c for c in df.columns if c not in RANGES_COLUMNS]]


def fixes_frame(result) -> pd.DataFrame:
    """fixes.csv rows (one per fix) from a RangingResult; contract columns first.

    Parameters
    ----------
    result : RangingResult
        The ranging stage's result.

    Returns
    -------
    pandas.DataFrame
        :data:`FIXES_COLUMNS` then the other fields, the fix position split into x_m,
        y_m, z_m [m].
    """
    rows = [asdict(f) for f in result.fixes]
    df = pd.DataFrame(rows, columns=list(rows[0]) if rows else FIXES_COLUMNS)
    if "position_m" in df:
        xyz = pd.DataFrame(df.pop("position_m").tolist(), columns=["x_m", "y_m", "z_m"])
        df = pd.concat([df, xyz], axis=1)
    return df[FIXES_COLUMNS + [c for c in df.columns if c not in FIXES_COLUMNS]]


def delay_tables(delay_df: pd.DataFrame) -> pd.DataFrame:
    """Seed 000 Tables 1-2 layout: rows quantity x delay x statistic, columns per body
    (ours) and per body (paper).

    Parameters
    ----------
    delay_df : pandas.DataFrame
        From :func:`~relaysim.experiments.seed000.delay.delay_experiment`.

    Returns
    -------
    pandas.DataFrame
        Columns quantity, delay_ms, statistic, one per body (``vesta``, ``gaspra``) and
        one per body with suffix ``_paper``; rows without any value of ours dropped.
    """
    df = delay_df.copy()
    ours = df.pivot_table(
        index=["quantity", "delay_ms", "statistic"], columns="body", values="value", sort=False
    )
    paper = df.pivot_table(
        index=["quantity", "delay_ms", "statistic"],
        columns="body",
        values="paper_value",
        sort=False,
        dropna=False,
    )
    bodies = list(ours.columns)
    paper.columns = [f"{c}_paper" for c in paper.columns]
    out = pd.concat([ours, paper], axis=1).dropna(subset=bodies, how="all")
    return out.reset_index()


__all__ = [
    "RANGES_COLUMNS",
    "FIXES_COLUMNS",
    "ranges_frame",
    "fixes_frame",
    "delay_tables",
]
