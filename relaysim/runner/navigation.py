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

from ..estimation.navigation import NavigationFilter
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
        )  # fmt: skip
        for name, tr in trajectories.items()
    }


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
            + f") of {name!r}: {res.status}; {len(res.records)} ranges, "
            f"{sum(x.edited for x in res.records)} edited; RMS position error "
            f"{r.filter_rms_position_error_m.iloc[0]:.3g} m against {versus}; observability: "
            f"{res.observability.message if res.observability is not None else 'n/a'}"
        )
    if state.make_plots:
        state.figures["navigation"] = plot_navigation(nav)


__all__ = ["build_navigators", "navigation_outputs"]
