"""Contact-window timeline: one row per probe, time in hours, one colour per orbiter.

Above ``max_rows`` probes the rows would be unreadable, so the timeline becomes the
number of probes in contact with each orbiter against time (a step line per orbiter).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

MAX_ROWS = 40
"""Default largest number of probe rows drawn as bars; above it the plot aggregates."""


def contacts_in_view(windows: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """How many of the windows' sites are in contact, as a step function of time.

    Ends are applied before starts at the same instant.

    Parameters
    ----------
    windows : list of numpy.ndarray
        One (K_m, 2) [start_s, end_s] array per site.

    Returns
    -------
    t_s : numpy.ndarray
        (E,) the distinct edge times [s], ascending.
    count : numpy.ndarray
        (E,) int: from t_s[k] to t_s[k+1] there are count[k] sites in contact (count 0
        before t_s[0] and after the last edge).
    """
    w = np.concatenate([np.asarray(x, dtype=float).reshape(-1, 2) for x in windows] or [[]])
    w = w.reshape(-1, 2)
    t = np.concatenate([w[:, 0], w[:, 1]])
    step = np.concatenate([np.ones(len(w), dtype=np.int64), -np.ones(len(w), dtype=np.int64)])
    order = np.lexsort((step, t))
    t, count = t[order], np.cumsum(step[order])
    last = np.concatenate([t[1:] != t[:-1], [True]]) if t.size else np.zeros(0, dtype=bool)
    return t[last], count[last]  # one value per distinct edge time


def plot_visibility_timeline(
    windows_by_pair: Mapping[tuple[str, str], np.ndarray],
    duration_s: float,
    ax=None,
    row_height: float = 0.8,
    max_rows: int = MAX_ROWS,
):
    """Draw contact windows as bars: probe rows x time [h], one colour per orbiter.

    With several orbiters a row is split into one lane per orbiter. With more than
    ``max_rows`` probes, draws instead the number of probes in contact with each orbiter
    (:func:`contacts_in_view`).

    Parameters
    ----------
    windows_by_pair : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> windows (K, 2) [start_s, end_s].
    duration_s : float
        Length of the time axis [s].
    ax : matplotlib.axes.Axes, optional
        Where to draw; None: a new pyplot-free Figure, which saves through the Agg
        canvas (nothing is ever shown).
    row_height : float, default 0.8
        Height of a probe's row, shared by its lanes [row units].
    max_rows : int, default MAX_ROWS
        Most probe rows drawn as bars.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``, or the new Axes.
    """
    import matplotlib as mpl  # here, not at import: a run without plots never loads it
    from matplotlib.figure import Figure

    orbiters = list(dict.fromkeys(o for o, _ in windows_by_pair))
    probes = list(dict.fromkeys(p for _, p in windows_by_pair))
    if ax is None:
        rows = len(probes) if len(probes) <= max_rows else 8
        fig = Figure(figsize=(10, 0.8 + 0.45 * max(rows, 1)), layout="constrained")
        ax = fig.subplots()
    colours = mpl.rcParams["axes.prop_cycle"].by_key()["color"]
    ax.set_xlim(0.0, duration_s / 3600.0)
    ax.set_xlabel("time [h]")
    if len(probes) > max_rows:
        for k, orb in enumerate(orbiters):
            t, count = contacts_in_view([w for (o, _), w in windows_by_pair.items() if o == orb])
            t = np.concatenate([[0.0], t, [duration_s]]) / 3600.0
            count = np.concatenate([[0], count, [count[-1] if count.size else 0]])
            ax.step(t, count, where="post", color=colours[k % len(colours)], label=orb, lw=1.0)
        ax.set_ylim(0.0, len(probes))
        ax.set_ylabel(f"probes in contact (of {len(probes)})")
        if len(orbiters) > 1:
            ax.legend(loc="upper right", fontsize="small")
        ax.set_title("contact windows")
        return ax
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
    ax.set_ylabel("probe")
    if len(orbiters) > 1:
        ax.legend(loc="upper right", fontsize="small")
    ax.set_title("contact windows")
    return ax


__all__ = ["plot_visibility_timeline", "contacts_in_view", "MAX_ROWS"]
