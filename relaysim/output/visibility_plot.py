"""Contact-window timeline: one row per probe, time in hours, one colour per orbiter."""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure


def plot_visibility_timeline(
    windows_by_pair: Mapping[tuple[str, str], np.ndarray],
    duration_s: float,
    ax=None,
    row_height: float = 0.8,
):
    """Draw contact windows as bars: probe rows x time [h], one colour per orbiter.

    windows_by_pair: (orbiter, probe) -> windows (K, 2) [start_s, end_s]. With several
    orbiters a row is split into one lane per orbiter. Returns the matplotlib Axes
    (when ax is None, on a new pyplot-free Figure, which saves through the Agg canvas;
    nothing is ever shown).
    """
    if ax is None:
        fig = Figure(figsize=(10, 0.8 + 0.45 * max(len(windows_by_pair), 1)), layout="constrained")
        ax = fig.subplots()
    orbiters = list(dict.fromkeys(o for o, _ in windows_by_pair))
    probes = list(dict.fromkeys(p for _, p in windows_by_pair))
    colours = mpl.rcParams["axes.prop_cycle"].by_key()["color"]
    labelled: set[str] = set()
    lane = row_height / max(len(orbiters), 1)
    for (orb, probe), win in windows_by_pair.items():
        w = np.asarray(win, dtype=float).reshape(-1, 2) / 3600.0
        row = probes.index(probe)
        k = orbiters.index(orb)
        y0 = row - row_height / 2.0 + k * lane
        ax.broken_barh(
            list(zip(w[:, 0], w[:, 1] - w[:, 0], strict=True)),
            (y0, lane),
            facecolors=colours[k % len(colours)],
            label=orb if orb not in labelled else None,
        )
        labelled.add(orb)
    ax.set_yticks(range(len(probes)), probes)
    ax.set_ylim(-0.5, len(probes) - 0.5)
    ax.set_xlim(0.0, duration_s / 3600.0)
    ax.set_xlabel("time [h]")
    ax.set_ylabel("probe")
    if len(orbiters) > 1:
        ax.legend(loc="upper right", fontsize="small")
    ax.set_title("contact windows")
    return ax


__all__ = ["plot_visibility_timeline"]
