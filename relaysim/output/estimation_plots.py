"""Plots of sequential estimation, from the frames of :mod:`.estimation_tables`.

Each function takes ``ax=None`` (then draws on a new pyplot-free Figure, one panel per
state, source or measurement type; saved through the Agg canvas, nothing is shown) or
one Axes per panel, and returns the Figure.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from relaysim.estimation.lincov import PARTITIONS


def _panels(ax, n: int, height_in: float = 2.0):
    """n Axes: a new Figure's column of panels, or the given ones (checked)."""
    if ax is None:
        fig = Figure(figsize=(7.0, 1.0 + height_in * n), layout="constrained")
        return list(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    axes = list(np.ravel(np.asarray(ax, dtype=object)))
    if len(axes) != n:
        raise ValueError(f"this plot draws {n} panels; got {len(axes)} Axes")
    return axes


def plot_state_errors(frame: pd.DataFrame, names, ax=None):
    """Error of each state over time with its ±1σ and ±3σ envelopes.

    Parameters
    ----------
    frame : pandas.DataFrame
        :func:`~relaysim.output.estimation_tables.filter_frame` with a truth (columns
        ``<name>_error`` and ``<name>_sigma``).
    names : sequence of str
        The states to draw, one panel each.
    ax : matplotlib.axes.Axes or sequence of Axes, optional
        One per name (default: a new Figure).

    Returns
    -------
    matplotlib.figure.Figure
        The Figure drawn on.
    """
    names = list(names)
    axes = _panels(ax, len(names))
    t = frame["t_s"].to_numpy()
    for a, name in zip(axes, names, strict=True):
        sigma = frame[f"{name}_sigma"].to_numpy()
        a.fill_between(t, -3 * sigma, 3 * sigma, color="C0", alpha=0.15, lw=0, label="±3σ")
        a.fill_between(t, -sigma, sigma, color="C0", alpha=0.3, lw=0, label="±1σ")
        a.plot(t, frame[f"{name}_error"].to_numpy(), color="k", lw=0.8, label="error")
        a.set_ylabel(f"{name} error")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[0].set_title("Estimation error and filter σ")
    axes[-1].set_xlabel("t [s]")
    return axes[0].figure


def plot_lincov_partitions(frame: pd.DataFrame, states, ax=None, fraction=False):
    """LinCov's true variance of each state stacked by source over time (seed 001's
    Figs. 5, 7, 10), with the filter's formal variance dashed; a linear scale, since
    stacked areas on a log scale misstate the shares.

    Parameters
    ----------
    frame : pandas.DataFrame
        :func:`~relaysim.output.estimation_tables.lincov_frame`.
    states : sequence of str
        The states to draw, one panel each.
    ax : matplotlib.axes.Axes or sequence of Axes, optional
        One per state (default: a new Figure).
    fraction : bool, default False
        Stack each source's share of the true variance (summing to 1) instead.

    Returns
    -------
    matplotlib.figure.Figure
        The Figure drawn on.
    """
    states = list(states)
    axes = _panels(ax, len(states))
    for a, state in zip(axes, states, strict=True):
        rows = frame[frame["state"] == state]
        if rows.empty:
            raise ValueError(f"no state {state!r} in the LinCov frame")
        t, true = rows["t_s"].to_numpy(), rows["variance_true"].to_numpy()
        scale = np.where(true > 0, true, 1.0) if fraction else 1.0
        shares = [np.clip(rows[f"variance_{p}"].to_numpy(), 0.0, None) / scale for p in PARTITIONS]
        a.stackplot(t, shares, labels=PARTITIONS, alpha=0.8)
        if not fraction:
            a.plot(t, true, color="k", lw=0.8, label="true")
            formal = rows["variance_formal"].to_numpy()
            a.plot(t, formal, "--", color="k", lw=0.8, label="formal")
        a.set_ylabel(f"{state} {'share' if fraction else 'variance'}")
    axes[0].legend(fontsize=8, loc="upper right", ncols=3)
    axes[0].set_title("LinCov: true variance by source")
    axes[-1].set_xlabel("t [s]")
    return axes[0].figure


def plot_consistency(frame: pd.DataFrame, ax=None):
    """Ensemble mean NEES and NIS over time inside their chi-square bands.

    Parameters
    ----------
    frame : pandas.DataFrame
        :func:`~relaysim.output.estimation_tables.ensemble_frame`.
    ax : sequence of two Axes, optional
        For NEES and NIS (default: a new Figure).

    Returns
    -------
    matplotlib.figure.Figure
        The Figure drawn on.
    """
    axes = _panels(ax, 2)
    t = frame["t_s"].to_numpy()
    n_runs = int(frame["n_runs"].iloc[0]) if len(frame) else 0
    for a, label in zip(axes, ("nees", "nis"), strict=True):
        lower, upper = frame[f"{label}_lower"].to_numpy(), frame[f"{label}_upper"].to_numpy()
        a.fill_between(t, lower, upper, color="C2", alpha=0.3, lw=0, label="95 % band")
        a.plot(t, frame[f"{label}_mean"].to_numpy(), color="k", lw=0.8, label="ensemble mean")
        frac = frame[f"{label}_in_band"].mean() if len(frame) else float("nan")
        a.set_ylabel(f"mean {label.upper()}")
        a.set_title(f"{label.upper()} of {n_runs} runs: {frac:.1%} of epochs in band", fontsize=9)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    return axes[0].figure


def plot_residuals(frame: pd.DataFrame, ax=None):
    """Innovations over time, one panel per measurement type (edited ones as crosses).

    Parameters
    ----------
    frame : pandas.DataFrame
        :func:`~relaysim.output.estimation_tables.residuals_frame`.
    ax : matplotlib.axes.Axes or sequence of Axes, optional
        One per measurement type, in order of first appearance (default: a new Figure).

    Returns
    -------
    matplotlib.figure.Figure
        The Figure drawn on.
    """
    kinds = list(dict.fromkeys(frame["measurement"]))
    axes = _panels(ax, max(len(kinds), 1))
    for a, kind in zip(axes, kinds, strict=False):
        rows = frame[frame["measurement"] == kind]
        for j, comp in rows.groupby("component"):
            kept, cut = comp[~comp["edited"]], comp[comp["edited"]]
            a.plot(kept["t_s"], kept["innovation"], ".", ms=3, label=f"component {j}")
            if len(cut):
                a.plot(cut["t_s"], cut["innovation"], "x", color="r", ms=5)
        a.axhline(0.0, color="k", lw=0.5)
        a.set_ylabel(f"{kind} residual")
        a.legend(fontsize=8, loc="upper right")
    axes[0].set_title("Innovations z − h(x⁻) (crosses: edited)")
    axes[-1].set_xlabel("t [s]")
    return axes[0].figure


__all__ = ["plot_consistency", "plot_lincov_partitions", "plot_residuals", "plot_state_errors"]
