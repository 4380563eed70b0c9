"""Seed 003's probe sites fitted to its Table 2, and Tables 3-9 recomputed on them.

:func:`fit_scenario` (a process-pool worker) propagates one scenario, fits the six
layout parameters of :mod:`relaysim.experiments.seed003.site_fit` to the paper's Table 2, loads
the scenario again with the fitted sites as its ``[[probes]]`` (through the normal
loader, so every key is validated) and runs the visibility and network stages on the
same trajectory (the orbit does not depend on the probes). :func:`site_fit_tables`
sets the answers beside the paper and beside the rule-based sites of the scenario
files; :func:`site_fit_markdown` writes the README section from those tables only.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd

from ...output.tables import markdown
from ...runner.result import RunState
from ...runner.run import propagate_all, run_stages
from ...scenario.load import load_scenario
from .. import paper_data
from . import site_fit as sf
from . import site_fit_map as sm
from . import site_fit_uniqueness as su

DEFAULTS = {"step_deg": 2.0, "n_samples": 16384, "n_seeds": 12, "maxiter": 300, "popsize": 6,
            "tol": 1e-3}  # fmt: skip
"""Map grid [deg], time samples, optimiser seeds and generations, RMS margin of "as good".

Twelve seeds of :func:`~.site_fit.fit_layout`'s population 6 x 6 (not 8 of 20 x 6): more
restarts of a smaller population find the near-exact fits of this multimodal problem
more often, in ~70 % of the time. Over three seed sets and the six scenarios, 8 x 20
missed Ida's (RMS 6e-4 to 9e-4 against 2e-10 to 2e-8) and once Eros' (2e-3 against
3e-10), and 12 x 6 was within 1e-5 of it on the others (measured on the map)."""


def _target(scenario: str) -> np.ndarray:
    t2 = paper_data.load("seed003_table2_visibility.csv")
    t2 = t2[t2.scenario == scenario].set_index("probe")["visible_fraction"]
    return t2.reindex([f"p{k + 1}" for k in range(6)]).to_numpy(dtype=float)


def fitted_values(params_deg: np.ndarray, probe_names: list[str]) -> dict[str, float]:
    """Scenario key paths ``probes.<i>.lat_deg`` / ``lon_deg`` [deg] for a layout.

    Parameters
    ----------
    params_deg : numpy.ndarray
        (6,) layout parameters [deg].
    probe_names : list of str
        The scenario's probe names, in order; probe ``p<k>`` of the rule is the scenario's
        probe of that name (all of p1 .. p6 must be there).

    Returns
    -------
    dict of str to float
        Key path -> value [deg], longitudes wrapped to (-180, 180].
    """
    lat, lon = sf.layout_latlon_deg(params_deg)
    values = {}
    for k in range(6):
        i = probe_names.index(f"p{k + 1}")
        values[f"probes.{i}.lat_deg"] = float(lat[k])
        values[f"probes.{i}.lon_deg"] = float(lon[k] - 360.0 if lon[k] > 180.0 else lon[k])
    return values


def fit_scenario(path: str, **options) -> dict:
    """Fit one scenario's sites and recompute its tables.

    Parameters
    ----------
    path : str
        A seed 003 scenario file (one orbiter, probes p1 .. p6, a Table 2 row).
    **options
        Override :data:`DEFAULTS` (step_deg, n_samples, n_seeds, maxiter, popsize, tol).

    Returns
    -------
    dict
        ``scenario``, ``params_deg`` (6,) [deg], ``fits`` (every optimiser answer),
        ``uniqueness``, ``map_error`` (6,) (map - exact at the fitted sites), the rerun's
        ``visibility``, ``rates``, ``network``, ``buffers`` tables (with a scenario
        column) and ``wall_s`` [s].
    """
    opt = {**DEFAULTS, **options}
    t0 = time.perf_counter()
    with open(path, "rb") as fh:
        raw_bytes = fh.read()
    sc = _load(raw_bytes, path, {})
    trajs, stats = propagate_all(sc)
    (traj,) = trajs.values()
    target = _target(sc.name)
    vmap = sm.visibility_map(
        traj, sc.body, sc.elevation_mask_rad, opt["step_deg"], opt["n_samples"]
    )
    fits = sf.fit_layout(vmap, target, range(opt["n_seeds"]), opt["maxiter"], opt["popsize"])
    uniq = su.uniqueness(vmap, target, fits, opt["tol"])
    x, _, map_err = sf.refine_exact(traj, sc.body, vmap, fits[0].params_deg, target,
                                    sc.elevation_mask_rad)  # fmt: skip
    fitted = _load(raw_bytes, path, fitted_values(x, [p.name for p in sc.probes]))
    result = run_stages(RunState(fitted, trajs, stats, make_plots=False))
    out = {"scenario": sc.name, "params_deg": x, "fits": fits, "uniqueness": uniq}
    out["map_error"] = -map_err
    for name in ("visibility", "rates", "network", "buffers"):
        out[name] = result.tables.get(name, pd.DataFrame()).assign(scenario=sc.name)
    out["wall_s"] = time.perf_counter() - t0
    return out


def _load(raw_bytes: bytes, path: str, values: dict):
    import io

    return load_scenario(io.BytesIO(raw_bytes), path, values=values)


def _mean_abs(d: pd.Series, by: pd.Series) -> pd.Series:
    return d.abs().groupby(by).mean()


def site_fit_tables(fits: list[dict], rule: dict[str, pd.DataFrame]) -> dict[str, pd.DataFrame]:
    """site_fit, site_fit_send_rates, site_fit_networking_rates, site_fit_summary.

    Parameters
    ----------
    fits : list of dict
        :func:`fit_scenario` answers.
    rule : dict of str to pandas.DataFrame
        The reproduction's tables on the rule-based sites (visibility_probability,
        send_rates, networking_rates, buffer_peaks), each with ``paper_value`` and
        ``difference`` columns where the paper has numbers.

    Returns
    -------
    dict of str to pandas.DataFrame
        The four tables: fitted sites beside Table 2, send and networking rates of the
        fitted sites beside the paper's and the rule's, one summary row per scenario.
    """
    order = [f["scenario"] for f in fits]
    vis = pd.concat([f["visibility"] for f in fits], ignore_index=True)
    t2 = paper_data.load("seed003_table2_visibility.csv")
    sites = vis[["scenario", "probe", "lat_deg", "lon_deg", "visible_fraction"]].merge(
        t2.rename(columns={"visible_fraction": "paper_value"}), on=["scenario", "probe"]
    )
    sites["difference"] = sites.visible_fraction - sites.paper_value
    err = {(f["scenario"], f"p{k + 1}"): f["map_error"][k] for f in fits for k in range(6)}
    sites["map_minus_exact"] = [
        err[(s, p)] for s, p in zip(sites.scenario, sites.probe, strict=True)
    ]
    sites = sites[["scenario", "probe", "lat_deg", "lon_deg", "paper_value", "visible_fraction",
                   "difference", "map_minus_exact"]]  # fmt: skip
    send = _beside(fits, "rates", rule["send_rates"], ["scenario", "probe"], "send_rate_bps")
    net = _beside(fits, "network", rule["networking_rates"], ["scenario", "src", "dst"],
                  "effective_rate_bps")  # fmt: skip
    rule_vis = rule["visibility_probability"]
    g = sites.groupby("scenario", sort=False)
    summary = pd.DataFrame(
        {
            "scenario": order,
            "rms_residual": g.difference.apply(lambda d: math.sqrt(np.mean(d**2))).reindex(order),
            "max_abs_residual": g.difference.apply(lambda d: d.abs().max()).reindex(order),
            "rule_rms_residual": rule_vis.groupby("scenario")
            .difference.apply(lambda d: math.sqrt(np.mean(d**2)))
            .reindex(order),
            "max_abs_map_error": g.map_minus_exact.apply(lambda d: d.abs().max()).reindex(order),
        }
    ).reset_index(drop=True)
    for col, fn in (
        ("latitudes_deg", lambda f: " ".join(f"{v:.2f}" for v in f["params_deg"][:3])),
        ("thetas_deg", lambda f: " ".join(f"{v:.2f}" for v in f["params_deg"][3:])),
        ("unique", lambda f: f["uniqueness"].statement.startswith("unique")),
        ("near_best_answers", lambda f: f"{f['uniqueness'].n_near} of {len(f['fits'])}"),
        ("mirror_images", lambda f: f["uniqueness"].n_images),
        ("lat_spread_deg", lambda f: f["uniqueness"].lat_spread_deg),
        ("lon_spread_deg", lambda f: f["uniqueness"].lon_spread_deg),
        ("global_shift_range_deg", lambda f: f["uniqueness"].shift_range_deg),
        ("uniqueness", lambda f: f["uniqueness"].statement),
    ):
        summary[col] = [fn(f) for f in fits]
    for tab, df in (("table3", send), ("tables4to9", net)):
        summary[f"{tab}_mean_abs_diff_rule_kbps"] = (
            _mean_abs(df.rule_difference, df.scenario).reindex(order).to_numpy() / 1e3
        )
        summary[f"{tab}_mean_abs_diff_fitted_kbps"] = (
            _mean_abs(df.difference, df.scenario).reindex(order).to_numpy() / 1e3
        )
    buf = pd.concat([f["buffers"] for f in fits], ignore_index=True)
    probes = buf[buf.node.str.match(r"^p\d$")]
    rb = rule["buffer_peaks"]
    rb = rb[rb.node.str.match(r"^p\d$")]
    summary["max_peak_buffer_rule_bits"] = (
        rb.groupby("scenario").peak_bits.max().reindex(order).to_numpy()
    )
    summary["max_peak_buffer_fitted_bits"] = (
        probes.groupby("scenario").peak_bits.max().reindex(order).to_numpy()
    )
    return {
        "site_fit": sites,
        "site_fit_send_rates": send,
        "site_fit_networking_rates": net,
        "site_fit_summary": summary,
    }


def _beside(fits, name, rule_df, keys, col) -> pd.DataFrame:
    """The fitted run's ``col`` beside the paper's and the rule-based sites' values."""
    ours = pd.concat([f[name] for f in fits], ignore_index=True)[keys + [col]]
    r = rule_df[keys + [col, "paper_value", "difference"]].rename(
        columns={col: f"rule_{col}", "difference": "rule_difference"}
    )
    df = ours.merge(r, on=keys, how="left")
    df["difference"] = df[col] - df["paper_value"]
    return df[keys + [col, "paper_value", "difference", f"rule_{col}", "rule_difference"]]


def site_fit_markdown(t: dict[str, pd.DataFrame], wall_s: float | None = None) -> list[str]:
    """The README section, every number taken from the tables ``t``.

    Parameters
    ----------
    t : dict of str to pandas.DataFrame
        From :func:`site_fit_tables` (site_fit_summary and site_fit are read).
    wall_s : float, optional
        Summed worker time of the fits [s], printed when given.

    Returns
    -------
    list of str
        Markdown lines.
    """
    s = t["site_fit_summary"]
    n = len(s)
    better3 = int((s.table3_mean_abs_diff_fitted_kbps < s.table3_mean_abs_diff_rule_kbps).sum())
    better49 = int(
        (s.tables4to9_mean_abs_diff_fitted_kbps < s.tables4to9_mean_abs_diff_rule_kbps).sum()
    )
    n_unique = int(s.unique.sum())
    exact = s[s.rms_residual < 2.0 * s.max_abs_map_error]
    L = [
        "### Probe sites fitted to Table 2 (`site_fit.csv`, `site_fit_summary.csv`)",
        "",
        "The rule's six free parameters (three latitudes, three pair angles θ_k; probe k at "
        "(lat_k, θ_k), probe k+3 at (lat_(k+1) mod 3, θ_k + 180°)) fitted per scenario to "
        "the paper's Table 2 by least RMS residual: a visible-fraction map (a "
        "time-sampled grid, bicubic in latitude and longitude) under differential evolution "
        "from several seeds, then the best answer checked and polished with root-found "
        "windows. `max_abs_map_error` is the map's error at the fitted sites against the "
        "exact windows. The fitted sites then rerun the scenario (visibility and network "
        "on the same orbit), giving Tables 3-9 again.",
        "",
        f"Table 2 residual: RMS {s.rms_residual.min():.2g}-{s.rms_residual.max():.2g} on "
        f"the fitted sites against {s.rule_rms_residual.min():.2g}-"
        f"{s.rule_rms_residual.max():.2g} on the rule-based ones; "
        f"{len(exact)} of {n} scenarios ({', '.join(exact.scenario) or 'none'}) are "
        "matched within twice the map's error there. "
        f"Uniqueness: {n_unique} of {n} fits are unique modulo mirror images "
        f"({', '.join(s.scenario[s.unique]) or 'none'}); the others have near-equal "
        "answers far apart (columns `lat_spread_deg`, `lon_spread_deg`), so their "
        "sites are one solution among several, not the paper's sites recovered. "
        f"Mean |difference| from the paper falls on the fitted sites for Table 3 in "
        f"{better3} of {n} scenarios and for Tables 4-9 in {better49} of {n}.",
        "",
    ]
    if wall_s is not None:
        L += [f"Worker time of the six fits (summed; they share the pool): {wall_s:.1f} s.", ""]
    cols = ["scenario", "rms_residual", "max_abs_residual", "rule_rms_residual",
            "max_abs_map_error", "latitudes_deg", "thetas_deg", "near_best_answers",
            "mirror_images", "lat_spread_deg", "lon_spread_deg",
            "global_shift_range_deg"]  # fmt: skip
    L += [markdown(s[cols], ".3g"), ""]
    cols = ["scenario", "table3_mean_abs_diff_rule_kbps", "table3_mean_abs_diff_fitted_kbps",
            "tables4to9_mean_abs_diff_rule_kbps", "tables4to9_mean_abs_diff_fitted_kbps",
            "max_peak_buffer_rule_bits", "max_peak_buffer_fitted_bits"]  # fmt: skip
    L += [markdown(s[cols], ".4g"), ""]
    L += [
        "Per scenario: " + "; ".join(f"{r.scenario} {r.uniqueness}" for r in s.itertuples()) + ".",
        "",
    ]
    L += [markdown(t["site_fit"], ".4g"), ""]
    return L


__all__ = ["DEFAULTS", "fit_scenario", "fitted_values", "site_fit_markdown", "site_fit_tables"]
