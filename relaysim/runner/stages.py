"""The stages of a run after propagation: visibility, network, ranging.

Each stage takes the run's :class:`~relaysim.runner.result.RunState`, calls the pure
functions of the lower layers and stores its products, tables (DataFrames) and figures
there; the runner freezes the state into a :class:`~relaysim.runner.result.RunResult`.
"""

from __future__ import annotations

import math

from ..output.visibility_plot import MAX_ROWS, plot_visibility_timeline
from ..output.visibility_tables import contacts_frame, sites_frame, visibility_frame
from ..physics.constants import C_M_S
from ..physics.surface import site_arrays, site_from_latlon
from ..physics.visibility import visible_site_pairs
from ..physics.window_stats import window_stats_many
from ..physics.windows import find_windows_many
from ..physics.workers import map_tasks
from .result import RunState

SKIPPED = object()
"""What a stage returns when the scenario does not ask for it (no timing is recorded)."""


def _figure(height_in: float = 4.0):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, height_in))
    return fig, fig.add_subplot(1, 1, 1)


PARALLEL_MIN_ORBITS = 100.0
"""Orbiters are propagated, and their windows found, in worker processes
(:mod:`relaysim.physics.workers`) when there are two or more and the run covers at least
this many orbit periods summed over them (below, starting the workers costs more)."""


def per_orbiter_in_workers(scenario) -> bool:
    """Whether the per-orbiter work of ``scenario`` goes to worker processes (if any).

    Parameters
    ----------
    scenario : Scenario
        The validated scenario.

    Returns
    -------
    bool
        Two or more orbiters and at least PARALLEL_MIN_ORBITS periods in all.
    """
    period = scenario.period_s or scenario.duration_s
    n = len(scenario.orbiters)
    return n >= 2 and n * scenario.duration_s / period >= PARALLEL_MIN_ORBITS


def field_notes(scenario, trajectories) -> list[str]:
    """Summary notes on a real gravity field: what it is and, for harmonics, every orbiter
    that dips inside the Brillouin sphere (the mesh's farthest vertex, else the
    ellipsoid's a), where the expansion may diverge.

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    trajectories : dict of str to Trajectory
        The propagated orbiters.

    Returns
    -------
    list of str
        Notes (none for the ellipsoid models).
    """
    import numpy as np

    f = scenario.field
    if f is None:
        return []
    notes = [f"gravity: {f.describe()}"]
    if f.model != "harmonics":
        return notes
    r_b = f.brillouin_m or scenario.body.a_m
    for name, tr in trajectories.items():
        r_min = float(np.min(np.linalg.norm(tr.y_nodes[:, :3], axis=1)))
        if r_min < r_b:
            notes.append(
                f"warning: orbiter {name!r} comes within {r_min / 1e3:.3f} km of the centre, "
                f"inside the Brillouin sphere ({r_b / 1e3:.3f} km): the harmonic expansion may "
                'not converge there (gravity = "polyhedron" is valid down to the surface)'
            )
    return notes


FORCE_SAMPLES = 400
"""Trajectory nodes (at most) at which each force's peak magnitude is sampled."""


def force_notes(scenario, trajectories) -> list[str]:
    """Summary notes on the Sun's forces: per orbiter, each force's peak magnitude along
    the orbit (sampled at up to FORCE_SAMPLES of the integrator's steps) beside the
    body's field, so that a user sees when the Sun dominates; the sphere of influence
    against the orbits' largest radius; and that orbit.csv has no
    Jacobi drift then (the Sun's forces do not conserve the integral).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    trajectories : dict of str to Trajectory
        The propagated orbiters.

    Returns
    -------
    list of str
        Notes (none without [sun]).
    """
    import numpy as np

    from ..physics.forces import GravityForce
    from ..physics.sun import sphere_of_influence_m

    if scenario.sun is None:
        return []
    forces = [GravityForce(scenario.gravity_field()), *scenario.sun.forces(scenario.body)]
    notes = []
    for name, tr in trajectories.items():
        k = np.unique(np.linspace(0, len(tr.t_nodes_s) - 1, FORCE_SAMPLES).astype(int))
        t, r = tr.t_nodes_s[k], tr.y_nodes[k, :3]
        peaks = []
        for f in forces:
            mags = [
                np.linalg.norm(f.acceleration(float(ti), ri[None])[0])
                for ti, ri in zip(t, r, strict=True)
            ]
            peaks.append((f.name, float(np.max(mags))))
        field = peaks[0][1]
        parts = [f"{n} {p:.3g} m/s^2" + ("" if i == 0 else f" ({p / field:.2g} of the field)")
                 for i, (n, p) in enumerate(peaks)]  # fmt: skip
        notes.append(f"forces on {name!r} (peak along the orbit): " + ", ".join(parts))
    d = float(np.linalg.norm(scenario.sun.ephemeris.position_m(0.0)))
    soi = sphere_of_influence_m(d, scenario.gravity_field().mu_m3_s2)
    r_max = max(
        float(np.max(np.linalg.norm(t.y_nodes[:, :3], axis=1))) for t in trajectories.values()
    )
    where = "inside" if r_max <= soi else "beyond"
    notes.append(
        f"sphere of influence (Laplace, d (mu/mu_sun)^(2/5)) at the Sun's distance "
        f"{d / 1e9:.6g}e6 km at t = 0: {soi / 1e3:.4g} km; the orbits reach {r_max / 1e3:.4g} "
        f"km ({where})"
    )
    notes.append(
        "with the Sun's forces the Jacobi integral is not conserved: orbit.csv's "
        "jacobi_rel_drift is empty (NaN)"
    )
    return notes


def _windows_of(traj, sites, mask_rad, body):
    """One orbiter's windows of every site and their statistics (a visibility task)."""
    found = find_windows_many(traj, sites, mask_rad)
    return found, window_stats_many(traj, sites, found, traj.duration_s, body)


def stage_visibility(result: RunState) -> None:
    """Sites, contact windows of every (orbiter, probe), their statistics, each link's
    light time (mean range while visible / c) and the timeline.

    Parameters
    ----------
    result : RunState
        The run so far; gets ``sites``, ``windows``, ``light_time_s`` (links with contact
        only), the tables "sites", "visibility", "contacts" and, with plots, the figure
        "visibility_timeline". An orbiter whose trajectory has no duration gets empty
        (0, 2) windows.
    """
    sc = result.scenario
    sites = [site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad) for p in sc.probes]
    result.sites = sites
    windows, rows = {}, []
    flying = {n: t for n, t in result.trajectories.items() if t.duration_s > 0.0}
    tasks = [(t, sites, sc.elevation_mask_rad, sc.body) for t in flying.values()]
    found_all = map_tasks(_windows_of, tasks, per_orbiter_in_workers(sc))  # maybe in workers
    per_orbiter = dict(zip(flying, found_all, strict=True))
    for name in result.trajectories:
        if name not in flying:
            for s in sites:
                windows[(name, s.name)] = _empty()
            continue
        found, stats = per_orbiter[name]
        for s, w, st in zip(sites, found, stats, strict=True):
            windows[(name, s.name)] = w
            rows.append((name, s, st))
            if st.mean_range_visible_m == st.mean_range_visible_m:  # not NaN: in contact
                result.light_time_s[(name, s.name)] = float(st.mean_range_visible_m) / C_M_S
    result.windows = windows
    pairs = visible_site_pairs(sc.body, site_arrays(sites)[0])  # no N x N table
    result.tables["sites"] = sites_frame(sites, pairs)
    result.tables["visibility"] = visibility_frame(rows)
    result.tables["contacts"] = contacts_frame(windows)
    if result.make_plots:
        n_rows = len(sites) if len(sites) <= MAX_ROWS else 0  # above MAX_ROWS: aggregated
        fig, ax = _figure(min(max(4.0, 0.8 + 0.25 * n_rows), 12.0))
        plot_visibility_timeline(
            windows, max(t.t_end_s for t in result.trajectories.values()), ax=ax
        )
        ax.set_title(f"{sc.name}: contact windows")
        result.figures["visibility_timeline"] = fig


def _empty():
    import numpy as np

    return np.empty((0, 2))


def stage_ranging(result: RunState) -> None:
    """Two-way ranging exchanges over the contact windows, and the fixes they give.

    Parameters
    ----------
    result : RunState
        The run after the visibility stage; gets ``ranging``, its notes and the tables
        "ranges", "fixes" and "fix_summary".

    Returns
    -------
    object or None
        :data:`SKIPPED` without a [ranging] table or an orbiter trajectory of positive
        duration (the latter with a note), else None.
    """
    sc = result.scenario
    rg = sc.ranging
    if rg is None:
        return SKIPPED
    import numpy as np

    from ..network.ranging import simulate_ranging
    from ..network.ranging_notes import ranging_notes
    from ..output.ranging_tables import fixes_frame, ranges_frame

    trajs = {n: t for n, t in result.trajectories.items() if t.duration_s > 0}
    if not trajs:
        result.notes.append("ranging skipped: no orbiter trajectory has a positive duration")
        return SKIPPED
    navigators = {}
    if sc.navigation is not None:
        from .navigation import build_navigators

        navigators = build_navigators(sc, trajs, result.sites)
    res = simulate_ranging(
        rg,
        trajs,
        {s.name: s.r_m for s in result.sites},
        result.windows,
        sc.body.omega_rad_s,
        min(t.t_end_s for t in trajs.values()),
        np.random.default_rng(sc.seed),
        navigators=navigators,
    )
    result.ranging = res
    speed = [st.mean_speed_rotating_m_s for st in result.orbit_stats if st.orbiter in trajs]
    result.notes += ranging_notes(rg, res, len(result.sites), max(speed, default=None))
    result.tables["ranges"] = ranges_frame(res)
    result.tables["fixes"] = fixes_frame(res)
    result.tables["fix_summary"] = fix_summary(result.tables["fixes"])
    if navigators:
        from .navigation import navigation_outputs

        navigation_outputs(result, navigators)


def fix_summary(fixes):
    """Per (target, method): fixes, how many are "ok", and the RMS error and RMS
    Cramér-Rao bound [m] of the ok ones (NaN when none is); the other statuses counted."""
    import numpy as np
    import pandas as pd

    cols = ["target", "method", "n_fixes", "n_ok", "rms_error_m", "rms_crlb_m", "flagged"]
    if fixes.empty:
        return pd.DataFrame(columns=cols)
    rows = []
    for (target, method), g in fixes.groupby(["target", "method"], sort=False):
        ok = g[g["status"] == "ok"]
        other = g.loc[g["status"] != "ok", "status"].value_counts()
        rows.append(
            {
                "target": target,
                "method": method,
                "n_fixes": len(g),
                "n_ok": len(ok),
                "rms_error_m": float(np.sqrt(np.mean(ok["error_m"] ** 2))) if len(ok) else np.nan,
                "rms_crlb_m": float(np.sqrt(np.mean(ok["crlb_m"] ** 2))) if len(ok) else np.nan,
                "flagged": ", ".join(f"{k} {v}" for k, v in other.items()) or "-",
            }
        )
    return pd.DataFrame(rows, columns=cols)


def stage_network(result: RunState) -> None:
    """Probe buffers (eq. 7 send rates), the relay to Earth, the probe-to-probe matrix.

    Parameters
    ----------
    result : RunState
        The run after the visibility stage; gets ``network``, the tables "rates",
        "buffers", "bit_balance", "buffer_timeseries", "network" (with a relay matrix:
        plus each pair's first delivery [s] and route from t = 0) and, with plots, the
        figure "buffers". Runs until the earliest end of an orbiter trajectory.

    Returns
    -------
    object or None
        :data:`SKIPPED` (with a note) without an orbiter trajectory of positive duration or
        without windows, else None.
    """
    sc = result.scenario
    trajs = [t for t in result.trajectories.values() if t.duration_s > 0]
    if not trajs or not result.windows:
        result.notes.append("network skipped: no orbiter trajectory of positive duration")
        return SKIPPED
    from ..network.contacts import clip_windows
    from ..network.simulate import NetworkConfig, simulate_network
    from ..network.topology import earliest_arrivals, network_graph
    from ..output.buffer_plot import plot_buffers
    from ..output.network_tables import (
        bit_balance_table,
        buffer_timeseries_table,
        buffers_table,
        network_table,
        rates_table,
    )

    tr, rl, ea = sc.traffic, sc.relay, sc.earth
    cfg = NetworkConfig(
        fidelity=tr.fidelity,
        data_rate_bps=tr.data_rate_bps,
        alpha=tr.alpha,
        send_rate_bps=tr.send_rate_bps,
        capacity_bits=tr.buffer_capacity_bits,
        drop_policy=tr.drop_policy,
        bundle_bits=tr.bundle_bits,
        earth_rate_bps=ea.link_rate_bps,
        orbiter_capacity_bits=ea.orbiter_buffer_capacity_bits,
        scheduling=rl.scheduling,
        relay_link_rate_bps=rl.link_rate_bps,
        relay_pairs=rl.matrix,
        event_log=False,
    )
    duration = min(t.t_end_s for t in trajs)
    windows = {k: clip_windows(w, duration) for k, w in result.windows.items()}
    owlt = dict(result.light_time_s)
    res = simulate_network(cfg, windows, owlt, duration)
    result.network = res
    if res.message:
        result.notes.append(f"network: {res.message}")
    result.tables["rates"] = rates_table(res)
    result.tables["buffers"] = buffers_table(res)
    result.tables["bit_balance"] = bit_balance_table(res)
    result.tables["buffer_timeseries"] = buffer_timeseries_table(res)
    if res.relay is not None:
        net = network_table(res.relay)
        # the first bit of a transfer starting at t = 0: earliest arrival on the contact graph
        g = network_graph(windows, owlt, rl.link_rate_bps, duration_s=duration)
        per_src = {a: earliest_arrivals(g, a, 0.0) for a in dict.fromkeys(net.src)}  # P runs
        first = [(per_src[a][0].get(b, math.inf), per_src[a][1](b))
                 for a, b in zip(net.src, net.dst, strict=True)]  # fmt: skip
        net["first_delivery_s"] = [t for t, _ in first]
        net["first_route"] = [" > ".join(path) or "-" for _, path in first]
        result.tables["network"] = net
    if result.make_plots:
        fig, ax = _figure()
        plot_buffers(
            res.timeseries,
            ax=ax,
            nodes=[s.name for s in result.sites],
            title=f"{sc.name}: data in probe buffers",
        )
        result.figures["buffers"] = fig


STAGES = [stage_visibility, stage_network, stage_ranging]

__all__ = ["SKIPPED", "STAGES", "field_notes", "force_notes", "per_orbiter_in_workers",
           "stage_visibility", "stage_network", "stage_ranging"]  # fmt: skip
