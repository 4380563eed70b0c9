"""The stages of a run after propagation: visibility, network, ranging.

Each stage takes the :class:`~relaysim.scenario.run.RunResult`, calls the pure functions
of the lower layers and stores tables (DataFrames) and figures on it.
"""

from __future__ import annotations

import itertools

from ..output.visibility_plot import plot_visibility_timeline
from ..output.visibility_tables import contacts_frame, sites_frame, visibility_frame
from ..physics.surface import site_from_latlon
from ..physics.visibility import sites_see_each_other
from ..physics.windows import find_windows_many, window_stats


def _figure():
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4))
    return fig, fig.add_subplot(1, 1, 1)


def stage_visibility(result) -> None:
    """Sites, contact windows of every (orbiter, probe), their statistics and the timeline."""
    sc = result.scenario
    sites = [site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad) for p in sc.probes]
    result.sites = sites
    windows, rows = {}, []
    for name, traj in result.trajectories.items():
        if traj.duration_s <= 0.0:
            for s in sites:
                windows[(name, s.name)] = _empty()
            continue
        found = find_windows_many(traj, sites, sc.elevation_mask_rad)
        for s, w in zip(sites, found, strict=True):
            windows[(name, s.name)] = w
            rows.append((name, s, window_stats(traj, s, w, traj.duration_s, sc.body)))
    result.windows = windows
    los = {
        (a.name, b.name): sites_see_each_other(sc.body, a, b)
        for a, b in itertools.permutations(sites, 2)
    }
    result.tables["sites"] = sites_frame(sites, los)
    result.tables["visibility"] = visibility_frame(rows)
    result.tables["contacts"] = contacts_frame(windows)
    if sc.plots:
        fig, ax = _figure()
        plot_visibility_timeline(
            windows, max(t.t_end_s for t in result.trajectories.values()), ax=ax
        )
        ax.set_title(f"{sc.name}: contact windows")
        result.figures["visibility_timeline"] = fig


def _empty():
    import numpy as np

    return np.empty((0, 2))


STAGES = [stage_visibility]

__all__ = ["STAGES", "stage_visibility"]
