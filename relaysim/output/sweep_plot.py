"""Plot a what-if sweep: one headline figure against one varied key.

Takes the sweep CSV as a DataFrame (relaysim.batch.sweep.read_sweep_csv). Rows with
status other than "ok" are left out. Rows sharing an x value (Monte Carlo seeds, or
other varied keys not named in ``group_by``) are reduced to mean +- standard deviation.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd


def sweep_curves(
    df: pd.DataFrame, x_key: str, y_col: str, group_by: str | Sequence[str] | None = None
) -> dict[str, pd.DataFrame]:
    """The curves of a sweep: ``y_col`` reduced to mean +- std per x value.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep CSV (rows with a status other than "ok", and non-numeric y, are left out).
    x_key : str
        The varied key on the x axis (a column).
    y_col : str
        The headline figure (a column).
    group_by : str or sequence of str, optional
        Columns whose values make separate curves.

    Returns
    -------
    dict of str to pandas.DataFrame
        Curve label ("key=value, ..."; "" without ``group_by``) -> columns x, mean, std
        (0 for a single row), n, sorted by x.

    Raises
    ------
    KeyError
        Naming the missing column (listing the available ones).
    """
    groups = [group_by] if isinstance(group_by, str) else list(group_by or [])
    for col in [x_key, y_col, *groups]:
        if col not in df.columns:
            raise KeyError(f"no column {col!r} in the sweep; columns: {', '.join(df.columns)}")
    ok = df[df["status"] == "ok"] if "status" in df.columns else df
    ok = ok.assign(_y=pd.to_numeric(ok[y_col], errors="coerce")).dropna(subset=["_y"])
    parts = ok.groupby(groups, sort=True) if groups else [((), ok)]
    curves = {}
    for key, part in parts:
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join(f"{g}={v}" for g, v in zip(groups, key, strict=True))
        agg = part.groupby(x_key, sort=True)["_y"].agg(["mean", "std", "count"])
        curves[label] = pd.DataFrame(
            {
                "x": agg.index.to_numpy(),
                "mean": agg["mean"].to_numpy(),
                "std": np.nan_to_num(agg["std"].to_numpy()),
                "n": agg["count"].to_numpy(),
            }
        )
    return curves


def plot_sweep(
    df: pd.DataFrame,
    x_key: str,
    y_col: str,
    ax=None,
    group_by: str | Sequence[str] | None = None,
):
    """Draw ``y_col`` against ``x_key``: one line per ``group_by`` value, error bars (one
    std) where several rows share an x.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep CSV.
    x_key : str
        The varied key on the x axis.
    y_col : str
        The headline figure.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new 6 x 4 in pyplot figure).
    group_by : str or sequence of str, optional
        Columns whose values make separate lines.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``, or the new Axes.

    Raises
    ------
    KeyError
        If a named column is missing (see :func:`sweep_curves`).
    """
    curves = sweep_curves(df, x_key, y_col, group_by)
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.0, 4.0))
    for label, c in curves.items():
        yerr = c["std"] if (c["n"] > 1).any() else None
        ax.errorbar(c["x"], c["mean"], yerr=yerr, marker="o", capsize=3, label=label or None)
    ax.set_xlabel(x_key)
    ax.set_ylabel(y_col)
    if any(curves):
        ax.legend()
    ax.grid(True, alpha=0.3)
    return ax


__all__ = ["plot_sweep", "sweep_curves"]
