"""Buffer occupancy plot like seed 003 Figs 3-8: kbit vs hours, one line per probe.

Above ``max_lines`` series the plot keeps its legend readable: the ``top`` series with
the highest peaks are drawn as lines, and all of them as a band (minimum to maximum
across the nodes, and the median) on a common grid of ``grid_points`` times.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MAX_LINES = 12
"""Default largest number of series drawn one line each."""


def plot_buffers(
    timeseries: Mapping[str, np.ndarray],
    ax=None,
    nodes: list[str] | None = None,
    title: str | None = None,
    max_lines: int = MAX_LINES,
    top: int = 5,
    grid_points: int = 2000,
):
    """Plot breakpoints {node: (M, 2) [t_s, bits]} as kbit vs hours; returns the Axes.

    Lines join breakpoints, which is the exact trajectory in fluid mode and the step
    function in bundle mode. With more than ``max_lines`` nodes: the ``top`` nodes by peak
    as lines, and a band from the minimum to the maximum over all nodes with their median,
    interpolated on ``grid_points`` times (the band may round a peak between grid times
    down; the lines are exact).

    Parameters
    ----------
    timeseries : mapping of str to numpy.ndarray
        Node -> (M, 2) breakpoints [t_s, bits]; empty series are skipped.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new 8 x 4.5 in figure).
    nodes : list of str, optional
        Which series to draw (default: all).
    title : str, optional
        The Axes title.
    max_lines : int, default MAX_LINES
        Most series drawn one line each.
    top : int, default 5
        Lines drawn above ``max_lines``.
    grid_points : int, default 2000
        Times of the band's grid.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``, or the new Axes.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4.5))
    names = [n for n in (nodes or list(timeseries)) if len(np.asarray(timeseries[n]))]
    series = {n: np.asarray(timeseries[n], dtype=float).reshape(-1, 2) for n in names}
    if len(names) > max_lines:
        t_max = max(float(s[-1, 0]) for s in series.values())
        grid = np.linspace(0.0, t_max, grid_points)
        level = np.array([np.interp(grid, s[:, 0], s[:, 1]) for s in series.values()]) / 1e3
        lo, mid, hi = np.min(level, axis=0), np.median(level, axis=0), np.max(level, axis=0)
        ax.fill_between(grid / 3600.0, lo, hi, color="0.85", label=f"all {len(names)}: range")
        ax.plot(grid / 3600.0, mid, color="0.4", lw=1.0, label="median")
        names = sorted(names, key=lambda n: -float(np.max(series[n][:, 1])))[:top]
    for node in names:
        s = series[node]
        ax.plot(s[:, 0] / 3600.0, s[:, 1] / 1e3, label=node, lw=1.0)
    ax.set_xlabel("time [h]")
    ax.set_ylabel("data in buffer [kbit]")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper left", fontsize="small")
    ax.grid(alpha=0.3)
    return ax


__all__ = ["plot_buffers", "MAX_LINES"]
