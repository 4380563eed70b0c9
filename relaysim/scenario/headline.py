"""Headline figures of a run (one flat dict), the unit of a sweep row.

``sweep_point`` is the picklable worker :func:`relaysim.scenario.sweep.run_sweep` calls:
it loads the scenario text with the point's overrides, runs it and returns the figures.
"""

from __future__ import annotations

import io
import math

from .load import load_scenario
from .run import RunResult, run_scenario


def _stat(df, col, how):
    if df is None or df.empty or col not in df:
        return math.nan
    return float(getattr(df[col], how)())


def headline(result: RunResult) -> dict[str, float | str]:
    """Flat figures: orbit status/end, visible fractions, peak buffers, effective rates,
    fix errors. NaN where a stage did not run."""
    t = result.tables
    orbit = t.get("orbit")
    out: dict[str, float | str] = {
        "orbit_status": ";".join(orbit["status"]) if orbit is not None else "",
        "end_s": _stat(orbit, "end_s", "min"),
        "min_altitude_m": _stat(orbit, "min_altitude_m", "min"),
        "jacobi_rel_drift": _stat(orbit, "jacobi_rel_drift", "max"),
    }
    vis = t.get("visibility")
    out["visible_fraction_min"] = _stat(vis, "visible_fraction", "min")
    out["visible_fraction_mean"] = _stat(vis, "visible_fraction", "mean")
    out["visible_fraction_max"] = _stat(vis, "visible_fraction", "max")
    out["max_gap_s"] = _stat(vis, "max_gap_s", "max")
    rates = t.get("rates")
    out["send_rate_max_bps"] = _stat(rates, "send_rate_bps", "max")
    buf = t.get("buffers")
    if buf is not None and not buf.empty:
        probes = buf[buf["node"].isin([s.name for s in result.sites])]
        out["peak_buffer_max_bits"] = _stat(probes, "peak_bits", "max")
        out["dropped_bits"] = _stat(buf, "dropped_bits", "sum")
        out["delivered_bits"] = _stat(buf, "delivered_bits", "sum")
    net = t.get("network")
    out["effective_rate_min_bps"] = _stat(net, "effective_rate_bps", "min")
    out["effective_rate_mean_bps"] = _stat(net, "effective_rate_bps", "mean")
    fixes = t.get("fix_summary")
    if fixes is not None and not fixes.empty:
        orb = fixes[fixes["target"].isin(list(result.trajectories))]
        out["orbiter_fix_rms_error_m"] = _stat(orb, "rms_error_m", "mean")
        out["orbiter_fix_rms_crlb_m"] = _stat(orb, "rms_crlb_m", "mean")
    return out


def sweep_point(
    scenario_text: bytes,
    scenario_path: str,
    sets: list[str],
    overrides: dict[str, object],
    seed: int | None,
) -> dict[str, float | str]:
    """Run one sweep point: the scenario file's bytes with the command's ``--set`` strings,
    then the point's ``overrides`` (and ``seed``)."""
    values = dict(overrides)
    if seed is not None:
        values["seed"] = seed
    sc = load_scenario(io.BytesIO(scenario_text), scenario_path, sets, values=values)
    return headline(run_scenario(sc, plots=False))


def point_problems(
    scenario_text: bytes, scenario_path: str, sets: list[str], overrides: dict
) -> list[str]:
    """Validation problems of one sweep point (empty: it loads)."""
    from .load import ScenarioError

    try:
        load_scenario(io.BytesIO(scenario_text), scenario_path, sets, values=dict(overrides))
    except ScenarioError as exc:
        return exc.problems
    return []


__all__ = ["headline", "sweep_point", "point_problems"]
