"""Buffer occupancy plot like seed 003 Figs 3-8: kbit vs hours, one line per probe."""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_buffers(
    timeseries: Mapping[str, np.ndarray],
    ax=None,
    nodes: list[str] | None = None,
    title: str | None = None,
):
    """Plot breakpoints {node: (M, 2) [t_s, bits]} as kbit vs hours; returns the Axes.

    nodes: which series to draw (default: all). Lines join breakpoints, which is the
    exact trajectory in fluid mode and the step function in bundle mode.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4.5))
    for node in nodes or list(timeseries):
        s = np.asarray(timeseries[node])
        if len(s):
            ax.plot(s[:, 0] / 3600.0, s[:, 1] / 1e3, label=node, lw=1.0)
    ax.set_xlabel("time [h]")
    ax.set_ylabel("data in buffer [kbit]")
    if title:
        ax.set_title(title)
    ax.legend(loc="upper left", fontsize="small")
    ax.grid(alpha=0.3)
    return ax
