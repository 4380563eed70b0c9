"""Headline figures of a run (one flat dict), the unit of a sweep row.

Every figure is declared in :data:`HEADLINE_FIGURES` with what it aggregates, and its
name says so: ``<set>_<quantity>_<min|mean|max>_<unit>``, where the set is
``orbiters``, ``probes``, ``orbiter_probe`` (every orbiter x probe pair of
visibility.csv), ``probe_pairs`` (every ordered probe pair of network.csv) or
``orbiter_fixes``; a figure without a set prefix is a total of the whole run. The bit
totals come from the network's own balance (generated = delivered end to end + held +
in flight + dropped, as in bit_balance.csv), not from sums over the rows of buffers.csv,
whose probe, orbiter and Earth rows count the same bits once per hop.

``sweep_point`` is the picklable worker :func:`relaysim.batch.sweep.run_sweep` calls:
it loads the scenario text with the point's overrides, runs it and returns the figures.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
from pathlib import Path

import numpy as np

from ..scenario.load import load_scenario
from .run import RunResult, run_scenario

HEADLINE_FIGURES: dict[str, str] = {
    "orbiters_status": "every orbiter's status, ';'-joined in scenario order",
    "orbiters_end_min_s": "earliest end of an orbiter's trajectory [s]",
    "orbiters_altitude_min_m": "lowest altitude of any orbiter over the run [m]",
    "orbiters_jacobi_rel_drift_max": "largest relative Jacobi-integral drift of an orbiter",
    "orbiter_probe_visible_fraction_min": "smallest visible fraction of an orbiter-probe pair",
    "orbiter_probe_visible_fraction_mean": "mean visible fraction over orbiter-probe pairs",
    "orbiter_probe_visible_fraction_max": "largest visible fraction of an orbiter-probe pair",
    "orbiter_probe_max_gap_max_s": "longest gap between contacts of an orbiter-probe pair [s]",
    "probes_send_rate_max_bps": "highest probe send rate [bit/s]",
    "probes_peak_buffer_max_bits": "highest peak of a probe buffer [bit]",
    "orbiters_peak_buffer_max_bits": "highest peak of an orbiter store [bit]",
    "generated_bits": "bits generated at all probes [bit]",
    "delivered_to_earth_bits": "bits that reached Earth, end to end [bit]",
    "delivered_end_to_end_bits": "bits that reached their destination (Earth or a probe) [bit]",
    "held_bits": "bits left in every buffer (probes and orbiters) at the end [bit]",
    "in_flight_bits": "bits on links (within light time) at the end [bit]",
    "dropped_bits": "bits lost by full buffers, all buffers (a bit drops at most once) [bit]",
    "probe_pairs_effective_rate_min_bps": "lowest effective rate of a probe pair [bit/s]",
    "probe_pairs_effective_rate_mean_bps": "mean effective rate over probe pairs [bit/s]",
    "probe_pairs_effective_rate_max_bps": "highest effective rate of a probe pair [bit/s]",
    "orbiter_fixes_n": "orbiter position fixes, all orbiters and methods",
    "orbiter_fixes_n_ok": "orbiter fixes with status ok",
    "orbiter_fixes_rms_error_m": "RMS error of the ok orbiter fixes [m]",
    "orbiter_fixes_rms_crlb_m": "RMS Cramer-Rao bound of the ok orbiter fixes [m]",
    "navigation_rms_position_error_m": "RMS orbiter position error of the navigation "
    "filters over every update, all orbiters [m]",
    "navigation_final_position_error_max_m": "largest final position error of an orbiter's "
    "navigation filter [m]",
    "navigation_final_position_sigma_max_m": "largest final position sigma of an orbiter's "
    "navigation filter [m]",
    "navigation_within_3_sigma_min": "smallest fraction of updates with the position error "
    "within 3 sigma, over the orbiters",
    "navigation_nees_mean": "mean NEES of the navigation filters over every update",
    "navigation_final_probe_error_max_m": "largest final 3D position error of a probe "
    "estimated by a navigation filter [m]",
    "navigation_status": "every navigation filter's status (ok, doubtful, ...), ';'-joined",
}
"""Every headline figure (a sweep CSV column) and what it aggregates. NaN where the
stage that makes it did not run (no network, no relay matrix, no ranging)."""

HEADLINE_COLUMNS = tuple(HEADLINE_FIGURES)
HEADLINE_TEXT_COLUMNS = ("orbiters_status", "navigation_status")
"""The headline figures that are not numbers (not plottable)."""


def _stat(df, col, how):
    if df is None or df.empty or col not in df:
        return math.nan
    return float(getattr(df[col], how)())


def _network_figures(result: RunResult) -> dict[str, float]:
    """Peaks and the bit balance from the in-memory NetworkResult (NaN without one)."""
    net = result.network
    nan = math.nan
    if net is None:
        keys = [k for k in HEADLINE_COLUMNS if k.endswith("_bits")]
        return dict.fromkeys(keys, nan)
    peaks = {"probe": [], "orbiter": []}
    for s in net.nodes.values():
        peaks.setdefault(s.kind, []).append(s.peak_bits)
    return {
        "probes_peak_buffer_max_bits": max(peaks["probe"], default=nan),
        "orbiters_peak_buffer_max_bits": max(peaks["orbiter"], default=nan),
        "generated_bits": net.generated_bits,
        "delivered_to_earth_bits": net.delivered_by_dest.get("earth", 0.0),
        "delivered_end_to_end_bits": net.delivered_bits,
        "held_bits": net.held_bits,
        "in_flight_bits": net.in_flight_bits,
        "dropped_bits": net.dropped_bits,
    }


def _fix_figures(result: RunResult) -> dict[str, float]:
    fixes = result.tables.get("fixes")
    if fixes is None:
        return dict.fromkeys(
            [k for k in HEADLINE_COLUMNS if k.startswith("orbiter_fixes_")], math.nan
        )
    orb = fixes[fixes["target"].isin(list(result.trajectories))]
    ok = orb[orb["status"] == "ok"] if "status" in orb else orb.iloc[:0]
    rms = (lambda c: math.sqrt(float((ok[c] ** 2).mean()))) if len(ok) else (lambda c: math.nan)
    return {
        "orbiter_fixes_n": len(orb),
        "orbiter_fixes_n_ok": len(ok),
        "orbiter_fixes_rms_error_m": rms("error_m"),
        "orbiter_fixes_rms_crlb_m": rms("crlb_m"),
    }


def _navigation_figures(result: RunResult) -> dict[str, float]:
    nav = result.tables.get("navigation")
    keys = [k for k in HEADLINE_COLUMNS if k.startswith("navigation_")]
    if nav is None or nav.empty:
        return {**dict.fromkeys(keys, math.nan), "navigation_status": ""}
    last = nav.groupby("orbiter").tail(1)
    summary = result.tables.get("navigation_summary")
    status = summary.groupby("orbiter", sort=False).status.first() if summary is not None else []
    probes = sorted({c[: -len("_x_error")] for c in nav.columns if c.endswith("_x_error")})
    probe_err = [
        float(np.linalg.norm(last[[f"{p}_{a}_error" for a in "xyz"]].to_numpy(), axis=1).max())
        for p in probes
    ]
    within = (nav.position_error_m <= 3 * nav.position_sigma_m).groupby(nav.orbiter).mean()
    return {
        "navigation_rms_position_error_m": math.sqrt(float((nav.position_error_m**2).mean())),
        "navigation_final_position_error_max_m": float(last.position_error_m.max()),
        "navigation_final_position_sigma_max_m": float(last.position_sigma_m.max()),
        "navigation_within_3_sigma_min": float(within.min()),
        "navigation_nees_mean": float(nav.nees.mean()),
        "navigation_final_probe_error_max_m": max(probe_err) if probe_err else math.nan,
        "navigation_status": ";".join(status),
    }


def headline(result: RunResult) -> dict[str, float | str]:
    """The figures of :data:`HEADLINE_FIGURES`, in that order, for one run.

    Parameters
    ----------
    result : RunResult
        A finished run; its tables "orbit", "visibility", "rates", "network" and "fixes"
        and its in-memory network result are read.

    Returns
    -------
    dict of str to float or str
        Figure name -> value in the figure's unit; NaN where the stage that makes it did not
        run, "" for ``orbiters_status`` without an orbit table.
    """
    t = result.tables
    orbit, vis, rates, net = t.get("orbit"), t.get("visibility"), t.get("rates"), t.get("network")
    out: dict[str, float | str] = {
        "orbiters_status": ";".join(orbit["status"]) if orbit is not None else "",
        "orbiters_end_min_s": _stat(orbit, "end_s", "min"),
        "orbiters_altitude_min_m": _stat(orbit, "min_altitude_m", "min"),
        "orbiters_jacobi_rel_drift_max": _stat(orbit, "jacobi_rel_drift", "max"),
        "probes_send_rate_max_bps": _stat(rates, "send_rate_bps", "max"),
    }
    for how in ("min", "mean", "max"):
        out[f"orbiter_probe_visible_fraction_{how}"] = _stat(vis, "visible_fraction", how)
        out[f"probe_pairs_effective_rate_{how}_bps"] = _stat(net, "effective_rate_bps", how)
    out["orbiter_probe_max_gap_max_s"] = _stat(vis, "max_gap_s", "max")
    out.update(_network_figures(result))
    out.update(_fix_figures(result))
    out.update(_navigation_figures(result))
    return {k: out[k] for k in HEADLINE_COLUMNS}


NAVIGATION_SERIES_COLUMNS = ("t_s", "orbiter", "probe", "nees", "nees_dim", "nis", "edited",
                             "position_error_m", "position_sigma_m")  # fmt: skip
"""The columns of navigation.csv a sweep keeps per point (the ensemble's per-epoch NEES)."""


def series_file_name(overrides: dict[str, object], seed: int | None) -> str:
    """The file of one sweep point's navigation series: unique per (overrides, seed).

    Parameters
    ----------
    overrides : dict of str to object
        The point's key path -> value.
    seed : int or None
        The point's seed.

    Returns
    -------
    str
        ``seed-<seed>-<8 hex of the overrides>.csv``.
    """
    text = "\n".join(f"{k}={overrides[k]!r}" for k in sorted(overrides))
    return f"seed-{seed}-{hashlib.sha256(text.encode()).hexdigest()[:8]}.csv"


def write_series(nav, path: Path) -> None:
    """Write a run's navigation series atomically (a temporary file, then a rename).

    Parameters
    ----------
    nav : pandas.DataFrame
        The run's navigation.csv.
    path : pathlib.Path
        The series file (its directory is created).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    nav[list(NAVIGATION_SERIES_COLUMNS)].to_csv(tmp, index=False)
    os.replace(tmp, path)


def sweep_point(
    scenario_text: bytes,
    scenario_path: str,
    sets: list[str],
    overrides: dict[str, object],
    seed: int | None,
    series_dir: str | None = None,
) -> dict[str, float | str]:
    """Run one sweep point: the scenario file's bytes with the command's ``--set`` strings,
    then the point's ``overrides`` (and ``seed``).

    With ``series_dir``, a run with navigation also writes its per-update series
    (:data:`NAVIGATION_SERIES_COLUMNS`) to ``series_dir/`` (:func:`series_file_name`)
    and names the file in the row's ``navigation_series``: the sweep's Monte Carlo of
    the filter (:mod:`relaysim.batch.nav_ensemble`).

    Parameters
    ----------
    scenario_text : bytes
        The scenario TOML file's contents.
    scenario_path : str
        Its path, for messages and the scenario's source.
    sets : list of str
        The command's ``KEY.PATH=VALUE`` overrides, applied first.
    overrides : dict of str to object
        The point's key path -> value, applied after ``sets``.
    seed : int or None
        The point's seed (replaces the scenario's), or None to keep it.
    series_dir : str, optional
        Where to keep the navigation series (None: nowhere).

    Returns
    -------
    dict of str to float or str
        The run's :func:`headline` figures (the run makes no plots), and
        ``navigation_series`` with ``series_dir``.

    Raises
    ------
    ScenarioError
        If the scenario with these overrides does not validate.
    """
    values = dict(overrides)
    if seed is not None:
        values["seed"] = seed
    sc = load_scenario(io.BytesIO(scenario_text), scenario_path, sets, values=values)
    result = run_scenario(sc, plots=False)
    row = headline(result)
    nav = result.tables.get("navigation")
    if series_dir is not None:
        name = ""
        if nav is not None and not nav.empty:
            name = series_file_name(overrides, seed)
            write_series(nav, Path(series_dir) / name)
        row["navigation_series"] = name
    return row


def point_problems(
    scenario_text: bytes, scenario_path: str, sets: list[str], overrides: dict
) -> list[str]:
    """Validation problems of one sweep point (empty: it loads).

    Parameters
    ----------
    scenario_text : bytes
        The scenario TOML file's contents.
    scenario_path : str
        Its path, for messages.
    sets : list of str
        The command's ``KEY.PATH=VALUE`` overrides, applied first.
    overrides : dict
        The point's key path -> value.

    Returns
    -------
    list of str
        One message per problem, as :class:`ScenarioError` lists them.
    """
    from ..scenario.load import ScenarioError

    try:
        load_scenario(io.BytesIO(scenario_text), scenario_path, sets, values=dict(overrides))
    except ScenarioError as exc:
        return exc.problems
    return []


__all__ = [
    "HEADLINE_COLUMNS",
    "HEADLINE_FIGURES",
    "HEADLINE_TEXT_COLUMNS",
    "headline",
    "point_problems",
    "sweep_point",
]
