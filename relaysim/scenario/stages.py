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
    if result.make_plots:
        fig, ax = _figure()
        plot_visibility_timeline(
            windows, max(t.t_end_s for t in result.trajectories.values()), ax=ax
        )
        ax.set_title(f"{sc.name}: contact windows")
        result.figures["visibility_timeline"] = fig


def _empty():
    import numpy as np

    return np.empty((0, 2))


def stage_ranging(result) -> None:
    """Two-way ranging exchanges over the contact windows, and the fixes they give."""
    sc = result.scenario
    rg = sc.ranging
    if rg is None:
        return
    import numpy as np

    from ..network.ranging import RangingConfig, simulate_ranging
    from ..output.ranging_tables import fixes_frame, ranges_frame

    cfg = RangingConfig(
        interval_s=rg.interval_s,
        processing_delay_s=rg.processing_delay_s,
        processing_jitter_s=rg.processing_jitter_s,
        range_sigma_m=rg.range_sigma_m,
        schedule=rg.schedule,
        time_tag=rg.time_tag,
        fix_method=rg.fix_method,
        gn_iterations=rg.gn_iterations or None,
        min_anchors=rg.min_anchors,
        fix_window_s=rg.fix_window_s or None,
        probe_fix_downsample=rg.probe_fix_downsample,
    )
    trajs = {n: t for n, t in result.trajectories.items() if t.duration_s > 0}
    if not trajs:
        result.notes.append("ranging skipped: no orbiter trajectory has a positive duration")
        return
    res = simulate_ranging(
        cfg,
        trajs,
        {s.name: s.r_m for s in result.sites},
        result.windows,
        sc.body.omega_rad_s,
        min(t.t_end_s for t in trajs.values()),
        np.random.default_rng(sc.seed),
    )
    result.ranging = res
    result.tables["ranges"] = ranges_frame(res)
    result.tables["fixes"] = fixes_frame(res)
    result.tables["fix_summary"] = fix_summary(result.tables["fixes"])


def fix_summary(fixes):
    """Per (target, method): count, RMS error and RMS Cramér-Rao bound [m], ok fraction."""
    import pandas as pd

    if fixes.empty:
        return pd.DataFrame(columns=["target", "method", "n_fixes", "rms_error_m", "rms_crlb_m"])
    ok = fixes[fixes["status"] == "ok"] if "status" in fixes else fixes
    g = ok.groupby(["target", "method"])
    out = pd.DataFrame(
        {
            "n_fixes": g.size(),
            "rms_error_m": g["error_m"].apply(lambda e: float((e**2).mean() ** 0.5)),
            "rms_crlb_m": g["crlb_m"].apply(lambda e: float((e**2).mean() ** 0.5)),
        }
    ).reset_index()
    n_all = (
        fixes.groupby(["target", "method"])
        .size()
        .reindex(pd.MultiIndex.from_frame(out[["target", "method"]]))
    )
    out["ok_fraction"] = out["n_fixes"].to_numpy() / n_all.to_numpy()
    return out


STAGES = [stage_visibility, stage_ranging]

__all__ = ["STAGES", "stage_visibility", "stage_ranging"]
