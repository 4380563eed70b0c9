"""The run's navigation filters: built from the scenario, fed by the ranging processes.

With a ``[navigation]`` table each orbiter gets a
:class:`~relaysim.estimation.navigation.NavigationFilter` in the table's frame, with the
scenario's own dynamics (the field, the Sun's forces), the probes' true sites and the
truth of its trajectory (for the errors only: the filter sees the ranges). The ranging
processes hand it each completed round (:func:`relaysim.network.ranging.simulate_ranging`);
afterwards its records become navigation.csv, navigation_summary.csv, the comparison
with the run's snapshot fixes and a figure.
"""

from __future__ import annotations

import numpy as np

from ..estimation.dsn_geometry import DsnGeometry
from ..estimation.navigation import NavigationFilter, TrackingItem
from ..output.navigation_tables import (
    filter_vs_fixes,
    navigation_frame,
    navigation_summary,
    plot_navigation,
)


def build_navigators(scenario, trajectories: dict, sites) -> dict:
    """One navigation filter per orbiter (none without a [navigation] table).

    Parameters
    ----------
    scenario : Scenario
        The scenario (its ``navigation``, ``ranging``, dynamics and body).
    trajectories : dict of str to Trajectory
        The orbiters' true trajectories (body frame).
    sites : sequence of Site
        The probes (name, body-frame position ``r_m``).

    Returns
    -------
    dict of str to NavigationFilter
        Orbiter -> its filter.
    """
    cfg = scenario.navigation
    if cfg is None:
        return {}
    dyn = scenario.dynamics(cfg.frame)
    probes = {s.name: np.asarray(s.r_m, dtype=float) for s in sites}
    rg = scenario.ranging
    offset = getattr(rg, "processing_delay_offset_s", 0.0)
    tracking = tracking_plan(cfg, scenario.duration_s)
    geometry = None
    if cfg.dsn:  # the loader has checked that the Sun's ephemeris is heliocentric
        geometry = DsnGeometry(cfg.epoch_jd_tdb, ephemeris=scenario.sun.ephemeris)
    return {
        name: NavigationFilter(
            cfg,
            dyn,
            scenario.body.omega_rad_s,
            name,
            tr.state,
            probes,
            rg.range_sigma_m,
            true_delay_offset_s=offset,
            tracking=tracking,
            dsn_geometry=geometry,
        )  # fmt: skip
        for name, tr in trajectories.items()
    }


def _updates(records) -> str:
    """'620 ranges' or '1161 ranges, 290 DSN points, 3 images'."""
    n_range = sum(r.measurement == "range" for r in records)
    n_dsn = sum(r.measurement.startswith("dsn_") for r in records)
    n_img = sum(r.measurement == "camera" for r in records)
    parts = [f"{n_range} ranges"]
    parts += [f"{n_dsn} DSN points"] if n_dsn else []
    parts += [f"{n_img} images"] if n_img else []
    return ", ".join(parts)


def tracking_plan(cfg, duration_s: float) -> list:
    """The scheduled DSN points and images of a navigation run, in time order.

    DSN: a pass of ``dsn_pass_h`` from the start of each day, one point every
    ``dsn_interval_s`` in it (a range and/or a Doppler, as their sigmas say); images
    every ``optical_interval_s`` from that time on.

    Parameters
    ----------
    cfg : NavigationConfig
        The navigation settings.
    duration_s : float
        The run's length [s].

    Returns
    -------
    list of TrackingItem
        Sorted by epoch.
    """
    items = []
    kinds = [k for k, s in (("dsn_range", cfg.dsn_range_sigma_m),
                            ("dsn_doppler", cfg.dsn_doppler_sigma_m_s)) if s > 0.0]  # fmt: skip
    if kinds:
        for t in np.arange(0.0, duration_s + 1e-9, cfg.dsn_interval_s):
            if (t % 86400.0) < cfg.dsn_pass_h * 3600.0:
                items += [TrackingItem(float(t), k) for k in kinds]
    if cfg.optical_sigma_rad > 0.0:
        items += [TrackingItem(float(t), "camera")
                  for t in np.arange(cfg.optical_interval_s, duration_s + 1e-9,
                                     cfg.optical_interval_s)]  # fmt: skip
    return sorted(items, key=lambda i: i.t_s)


def navigation_outputs(state, navigators: dict) -> None:
    """Tables, notes and the figure of the navigation filters into the run's state.

    Parameters
    ----------
    state : RunState
        The run (gets the tables "navigation", "navigation_summary",
        "navigation_vs_fixes", notes and the figure "navigation").
    navigators : dict of str to NavigationFilter
        Orbiter -> its filter, after the ranging processes have fed it.
    """
    if not navigators:
        return
    results = {name: nav.result() for name, nav in navigators.items()}
    nav = navigation_frame(results)
    state.tables["navigation"] = nav
    state.tables["navigation_summary"] = navigation_summary(results)
    if nav.empty:
        state.notes.append("navigation: no range reached a filter (no contact with a probe)")
        return
    vs = filter_vs_fixes(nav, state.tables.get("fixes"))
    state.tables["navigation_vs_fixes"] = vs
    cfg = state.scenario.navigation
    for name, res in results.items():
        r = vs[vs.orbiter == name]
        fixes = r.fixes_rms_error_m.iloc[0] if len(r) else np.nan
        flagged = int(r.fixes_flagged.iloc[0]) if len(r) else 0
        versus = (f"{fixes:.3g} m for the run's snapshot fixes" if np.isfinite(fixes)
                  else f"no ok snapshot fix ({flagged} flagged)")  # fmt: skip
        state.notes.append(
            f"navigation ({cfg.filter}, {cfg.frame} frame, estimating r, v"
            + "".join(f", {e}" for e in cfg.estimate)
            + f") of {name!r}: {res.status}; {_updates(res.records)}, "
            f"{sum(x.edited for x in res.records)} edited; RMS position error "
            f"{r.filter_rms_position_error_m.iloc[0]:.3g} m against {versus}; observability: "
            f"{res.observability.message if res.observability is not None else 'n/a'}"
        )
    if state.make_plots:
        state.figures["navigation"] = plot_navigation(nav)


__all__ = ["build_navigators", "navigation_outputs", "tracking_plan"]
