"""Tempel 2's statistics over an ensemble of nearby initial states.

Seed 003's Tempel 2 orbit runs 886 days (100 orbits) in a strongly perturbed field: the
trajectory is chaotic, so one run's visible fractions are one realisation. Member k
(k = 1 ... n) starts from the scenario's normalised state s (units a and a omega) moved
by rel_k |s| u_k, with u_k a random unit vector in R^6 and rel_k log-uniform in
[``rel_min``, ``rel_max``] (both from ``numpy.random.default_rng(seed)``, drawn up front
so that member k does not depend on n); member 0 is the unperturbed state. Every member
runs the scenario's duration (not its own osculating 100 orbits), its windows are found
as in ``relaysim run``, and the mean relay rate is the one-orbiter min-plus matrix at
the scenario's link rate, with zero light time (the run uses mean range / c, 0.2 ms at
Tempel 2: a difference of that order in seconds of contact, ~1e-8 of the rate).
"""

from __future__ import annotations

import math
from concurrent.futures import Executor, Future

import numpy as np
import pandas as pd

from relaysim.network.relay import relay_matrix
from relaysim.physics.propagate import propagate
from relaysim.physics.surface import site_from_latlon
from relaysim.physics.windows import find_windows_many

from ...scenario.load import load_scenario_path

N_MEMBERS = 20
REL_MIN, REL_MAX = 1e-6, 1e-4


def perturbations(
    n_members: int, seed: int = 0, rel_min: float = REL_MIN, rel_max: float = REL_MAX
) -> tuple[np.ndarray, np.ndarray]:
    """Relative sizes and unit directions of the members' perturbations.

    Parameters
    ----------
    n_members : int
        Perturbed members (>= 0).
    seed : int, default 0
        Seed of ``numpy.random.default_rng``; directions are drawn before sizes.
    rel_min, rel_max : float, default 1e-6, 1e-4
        Bounds of the log-uniform relative size (0 < rel_min <= rel_max).

    Returns
    -------
    rel : numpy.ndarray
        (n+1,) relative sizes; row 0 is the unperturbed member (rel 0).
    directions : numpy.ndarray
        (n+1, 6) unit vectors in the normalised state space; row 0 is zero.

    Raises
    ------
    ValueError
        If n_members < 0 or not 0 < rel_min <= rel_max.
    """
    if n_members < 0 or not 0.0 < rel_min <= rel_max:
        raise ValueError(f"need n_members >= 0 and 0 < rel_min <= rel_max, got {n_members}")
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n_members, 6))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    rel = np.exp(rng.uniform(math.log(rel_min), math.log(rel_max), n_members))
    return np.concatenate([[0.0], rel]), np.vstack([np.zeros(6), u])


def ensemble_member(
    path: str, member: int, rel: float, direction: tuple, sets: tuple[str, ...] = ()
) -> list[dict]:
    """Worker: one member's rows, one per probe.

    Parameters
    ----------
    path : str
        The scenario file (its first orbiter is perturbed).
    member : int
        Member number (0: unperturbed).
    rel : float
        Relative size of the perturbation (of the normalised state's norm).
    direction : tuple of float
        6 components of the unit direction, normalised state space.
    sets : tuple of str, default ()
        Scenario overrides (``key.path=value``), e.g. a shorter duration in tests.

    Returns
    -------
    list of dict
        Keys scenario, member, relative_perturbation, status, end_s [s], probe,
        visible_fraction, n_windows, mean_relay_rate_bps [bit/s] (the same on every row
        of the member).
    """
    sc = load_scenario_path(path, list(sets) or None)
    orb = sc.orbiters[0]
    body = sc.body
    scale = np.array([body.a_m] * 3 + [body.a_m * body.omega_rad_s] * 3)
    s_n = np.asarray(orb.state0_array, dtype=float) / scale
    y0 = (s_n + rel * np.linalg.norm(s_n) * np.asarray(direction)) * scale
    settings = sc.propagation.settings()
    traj = propagate(orb.name, body, sc.gravity_field(), y0, sc.duration_s, settings)
    sites = [site_from_latlon(body, p.name, p.lat_rad, p.lon_rad) for p in sc.probes]
    found = find_windows_many(traj, sites, sc.elevation_mask_rad)
    windows = {(orb.name, s.name): w for s, w in zip(sites, found, strict=True)}
    rm = relay_matrix(windows, sc.relay.link_rate_bps, sc.duration_s, "auto")
    mean_rate = float(np.mean([p.effective_rate_bps for p in rm.pairs]))
    return [
        {
            "scenario": sc.name,
            "member": member,
            "relative_perturbation": rel,
            "status": traj.status,
            "end_s": traj.t_end_s,
            "probe": s.name,
            "visible_fraction": float(np.sum(w[:, 1] - w[:, 0])) / sc.duration_s,
            "n_windows": len(w),
            "mean_relay_rate_bps": mean_rate,
        }
        for s, w in zip(sites, found, strict=True)
    ]


def submit_ensemble(
    pool: Executor,
    path: str,
    n_members: int = N_MEMBERS,
    seed: int = 0,
    sets: tuple[str, ...] = (),
) -> list[Future]:
    """Submit member 0 (unperturbed) and ``n_members`` perturbed members to ``pool``.

    Parameters
    ----------
    pool : concurrent.futures.Executor
        Where the members run.
    path : str
        The scenario file.
    n_members : int, default N_MEMBERS
        Perturbed members.
    seed : int, default 0
        Seed of :func:`perturbations`.
    sets : tuple of str, default ()
        Scenario overrides for every member.

    Returns
    -------
    list of concurrent.futures.Future
        n_members + 1 futures of :func:`ensemble_member` rows, member 0 first.
    """
    rel, u = perturbations(n_members, seed)
    return [
        pool.submit(ensemble_member, path, k, float(rel[k]), tuple(u[k]), sets)
        for k in range(n_members + 1)
    ]


def ensemble_tables(rows: list[dict]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The member table and its summary.

    Parameters
    ----------
    rows : list of dict
        Every member's :func:`ensemble_member` rows.

    Returns
    -------
    members : pandas.DataFrame
        Every row, sorted by member and probe.
    summary : pandas.DataFrame
        Per probe (quantity visible_fraction) and for the mean relay rate (probe "all
        pairs", quantity mean_relay_rate_bps), over the perturbed members that ran the full
        duration: n_members, mean, std (ddof 1), min, max, the unperturbed member's value
        (nominal), and n_not_ok, the perturbed members that did not.
    """
    members = pd.DataFrame(rows).sort_values(["member", "probe"], ignore_index=True)
    ok = members[(members.member > 0) & (members.status == "ok")]
    nominal = members[members.member == 0].set_index("probe")
    parts = []
    for probe, g in ok.groupby("probe", sort=True):
        parts.append(_summary_row(probe, "visible_fraction", g.visible_fraction, nominal))
    relay = ok.drop_duplicates("member").mean_relay_rate_bps
    parts.append(_summary_row("all pairs", "mean_relay_rate_bps", relay, nominal))
    summary = pd.DataFrame(parts)
    summary.insert(0, "scenario", members.scenario.iloc[0])
    perturbed = members[members.member > 0].drop_duplicates("member")
    summary["n_not_ok"] = int(perturbed.status.ne("ok").sum())
    return members, summary


def _summary_row(probe, quantity, x, nominal) -> dict:
    col = nominal[quantity]
    return {
        "probe": probe,
        "quantity": quantity,
        "n_members": int(x.size),
        "mean": float(x.mean()),
        "std": float(x.std(ddof=1)),
        "min": float(x.min()),
        "max": float(x.max()),
        "nominal": float(col.loc[probe] if probe in col.index else col.iloc[0]),
    }


__all__ = [
    "N_MEMBERS",
    "perturbations",
    "ensemble_member",
    "submit_ensemble",
    "ensemble_tables",
]
