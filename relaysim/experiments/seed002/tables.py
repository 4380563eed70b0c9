"""Seed 002's tables from the runs: mu over time (Figs 3-5), coefficients (Figs 6-7),
the state errors (Fig. 8), each error beside the filter's sigma and the arc's bounds.

Column conventions: ``*_rel`` columns are relative to the true value; ``crlb_data`` is
the Cramér-Rao bound of the data alone, ``crlb_apriori`` with the filter's a priori;
``bias_model`` is the linear error the model error (an unmodelled Sun, SRP, or the
truncated field) causes, ``bias_prior`` the a priori's pull, both at the arc's end
(:mod:`.arc_information`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...physics.parameters import coefficient_term
from .eros_case import MU_M3_S2, TRUTH_MESH, mesh_numbers, sun_numbers


def _index_at(s, at_s):
    """The last record at or before at_s (the last record when at_s is None)."""
    if at_s is None:
        return len(s.t_s) - 1
    return int(np.searchsorted(s.t_s, at_s + 1e-6) - 1)


def convergence_time_s(t_s: np.ndarray, rel_error: np.ndarray, threshold: float) -> float:
    """First epoch from which on |error| stays below ``threshold`` (nan if never).

    Parameters
    ----------
    t_s : ndarray (T,)
        Epochs [s].
    rel_error : ndarray (T,)
        Relative errors [-].
    threshold : float
        The level [-].

    Returns
    -------
    float
        The epoch [s].
    """
    above = np.nonzero(np.abs(rel_error) >= threshold)[0]
    if not len(above):
        return float(t_s[0])
    k = above[-1] + 1
    return float(t_s[k]) if k < len(t_s) else float("nan")


def mu_history(summaries, every: int = 1) -> pd.DataFrame:
    """mu's relative error and sigma over time, one row per (run, record).

    Parameters
    ----------
    summaries : iterable of RunSummary
        Runs estimating mu.
    every : int, default 1
        Keep every ``every``-th record.

    Returns
    -------
    pandas.DataFrame
        run, radius_km, truth_extras, filter_extras, t_s, mu_rel_error, mu_rel_sigma.
    """
    rows = []
    for s in summaries:
        k = s.names.index("mu")
        for i in range(0, len(s.t_s), every):
            rows.append({"run": s.spec.name, "radius_km": s.spec.radius_m / 1e3,
                         "truth_extras": "+".join(s.spec.truth_extras),
                         "filter_extras": "+".join(s.spec.filter_extras), "t_s": s.t_s[i],
                         "mu_rel_error": s.error[i, k] / MU_M3_S2,
                         "mu_rel_sigma": s.sigma[i, k] / MU_M3_S2})  # fmt: skip
    return pd.DataFrame(rows)


def mu_final(summaries) -> pd.DataFrame:
    """Final mu error of each run beside its sigma, bounds, biases and the SOI.

    Parameters
    ----------
    summaries : iterable of RunSummary
        Runs estimating mu.

    Returns
    -------
    pandas.DataFrame
        run, radius_km, outside_soi, truth_extras, filter_extras, q_m2_s3, dt_s, status,
        mu_rel_error, mu_rel_sigma, crlb_data_rel, crlb_apriori_rel, bias_model_rel,
        bias_prior_rel, error_over_crlb.
    """
    soi_km = sun_numbers()["soi_m"] / 1e3
    rows = []
    for s in summaries:
        e, sig = s.final("mu")
        k = s.names.index("mu")
        row = {"run": s.spec.name, "radius_km": s.spec.radius_m / 1e3,
               "outside_soi": s.spec.radius_m / 1e3 > soi_km,
               "truth_extras": "+".join(s.spec.truth_extras),
               "filter_extras": "+".join(s.spec.filter_extras), "q_m2_s3": s.spec.q_m2_s3,
               "dt_s": s.spec.dt_s, "duration_s": s.spec.duration_s, "status": s.status,
               "mu_rel_error": e / MU_M3_S2, "mu_rel_sigma": sig / MU_M3_S2}  # fmt: skip
        for key in ("crlb_data", "crlb_apriori", "bias_model", "bias_prior"):
            row[f"{key}_rel"] = s.prediction[key][k] / MU_M3_S2 if s.prediction else np.nan
        row["error_over_crlb"] = abs(row["mu_rel_error"]) / row["crlb_apriori_rel"]
        rows.append(row)
    return pd.DataFrame(rows)


def coefficient_rows(s, at_s=None) -> pd.DataFrame:
    """Each estimated coefficient of a run: truth, error, sigma, bounds, biases.

    Parameters
    ----------
    s : RunSummary
        A run estimating coefficients.
    at_s : float, optional
        Read the filter at this epoch (default: the last); the bounds and biases are
        always the arc's end.

    Returns
    -------
    pandas.DataFrame
        run, at_s, name, n, m (negative for S̄, as seed 002 plots them), true_value,
        estimate, error, rel_error, sigma, crlb_data, crlb_apriori, bias_truncation,
        bias_prior, error_over_crlb.
    """
    i = _index_at(s, at_s)
    rows = []
    for j, name in enumerate(s.names[6:]):
        term = coefficient_term(name)
        if term is None:
            continue
        kind, n, m = term
        k = 6 + j
        true = s.truth[j]
        row = {"run": s.spec.name, "radius_km": s.spec.radius_m / 1e3,
               "sigma_1hz_m": s.spec.sigma_1hz_m, "at_s": s.t_s[i], "name": name, "n": n,
               "m": -m if kind == "S" else m, "true_value": true,
               "estimate": true + s.error[i, k], "error": s.error[i, k],
               "rel_error": s.error[i, k] / true, "sigma": s.sigma[i, k]}  # fmt: skip
        for key, col in (
            ("crlb_data", "crlb_data"),
            ("crlb_apriori", "crlb_apriori"),
            ("bias_model", "bias_truncation"),
            ("bias_prior", "bias_prior"),
        ):
            row[col] = s.prediction[key][k] if s.prediction and i == len(s.t_s) - 1 else np.nan
        row["error_over_crlb"] = abs(row["error"]) / row["crlb_apriori"]
        rows.append(row)
    return pd.DataFrame(rows)


def degree_rows(coef: pd.DataFrame) -> pd.DataFrame:
    """Per run and degree: errors, sigmas and bounds as RMS over the degree's truth RMS.

    Parameters
    ----------
    coef : pandas.DataFrame
        :func:`coefficient_rows` of one or more runs.

    Returns
    -------
    pandas.DataFrame
        run, at_s, n, count, rms_rel_error, median_abs_rel_error, max_abs_rel_error,
        within_30pct, rms_rel_sigma, rms_rel_crlb_data, rms_rel_crlb_apriori,
        rms_rel_bias_truncation.
    """
    rows = []
    for (run, at, n), g in coef.groupby(["run", "at_s", "n"], sort=False):
        t = np.sqrt(np.mean(g.true_value**2))
        rel = np.abs(g.rel_error)
        row = {"run": run, "at_s": at, "n": n, "count": len(g),
               "rms_rel_error": np.sqrt(np.mean(g.error**2)) / t,
               "median_abs_rel_error": float(np.median(rel)),
               "max_abs_rel_error": float(rel.max()),
               "within_30pct": float(np.mean(rel < 0.3))}  # fmt: skip
        for col in (
            "sigma",
            "crlb_data",
            "crlb_apriori",
            "bias_truncation",
            "bias_truncation_filter",
        ):
            if col in g:
                row[f"rms_rel_{col}"] = np.sqrt(np.mean(g[col] ** 2)) / t
        rows.append(row)
    return pd.DataFrame(rows)


def _rms(v) -> float:
    return float(np.sqrt(np.mean(np.square(v))))


def apriori_rows(summaries) -> pd.DataFrame:
    """The a-priori sweep: per a-priori sigma and degree, errors, sigmas and both bounds.

    Parameters
    ----------
    summaries : iterable of RunSummary
        The same run with different ``sigma_c0`` (a priori value 0).

    Returns
    -------
    pandas.DataFrame
        :func:`degree_rows` per run (sorted by sigma_c0) with sigma_c0, status,
        rms_true_value, rms_rel_prior (sigma_c0 over the degree's truth RMS),
        rms_rel_bias_prior (the a priori's linear pull), prior_share (the a priori's
        share of the information, (rms_rel_crlb_apriori / rms_rel_prior)^2: 0 where the
        data carry the degree, 1 where the a priori does) and carried_by: "data" (the a
        priori's share below 10 % and its pull below 0.3 of the bound: it does not
        matter, whether or not the data determine the degree), "a priori" (its share
        above half) or "both".
    """
    parts = []
    for s in sorted(summaries, key=lambda s: s.spec.sigma_c0):
        coef = coefficient_rows(s)
        d = degree_rows(coef)
        g = coef.groupby("n", sort=False)
        t = g.true_value.apply(_rms)
        extra = pd.DataFrame({"n": t.index, "rms_true_value": t.to_numpy(),
                              "rms_rel_prior": s.spec.sigma_c0 / t.to_numpy(),
                              "rms_rel_bias_prior": g.bias_prior.apply(_rms).to_numpy()
                              / t.to_numpy()})  # fmt: skip
        d = d.merge(extra, on="n", how="left", validate="one_to_one")
        d.insert(1, "sigma_c0", s.spec.sigma_c0)
        d.insert(2, "status", s.status)
        d["prior_share"] = share = (d.rms_rel_crlb_apriori / d.rms_rel_prior) ** 2
        data = (share < 0.1) & (d.rms_rel_bias_prior < 0.3 * d.rms_rel_crlb_apriori)
        d["carried_by"] = np.where(data, "data", np.where(share > 0.5, "a priori", "both"))
        parts.append(d)
    return pd.concat(parts, ignore_index=True)


def truth_rows(base, alt) -> pd.DataFrame:
    """The truth sweep: the same run on two truths, per truth and degree.

    Parameters
    ----------
    base, alt : RunSummary
        The run on the 7,790-facet truth and the same run (same noise) on another.

    Returns
    -------
    pandas.DataFrame
        :func:`degree_rows` of each run with its truth mesh (mesh, facets, volume_km3,
        brillouin_km: the mesh's own Brillouin radius; both truths are at the first's) and,
        the same on both rows of a degree, relative to the base truth's RMS:
        rms_rel_truth_difference (the two truths' coefficients), rms_rel_estimate_difference
        (the two estimates) and rms_rel_error_difference (the two errors).
    """
    ra, rb = coefficient_rows(base), coefficient_rows(alt)
    if list(ra.name) != list(rb.name):
        raise ValueError("the two runs estimate different coefficients")
    n = ra.n.to_numpy()
    diffs = {"truth": rb.true_value - ra.true_value, "estimate": rb.estimate - ra.estimate,
             "error": rb.error - ra.error}  # fmt: skip
    per = {"n": np.unique(n)}
    t = np.array([_rms(ra.true_value[n == k]) for k in per["n"]])
    for key, v in diffs.items():
        per[f"rms_rel_{key}_difference"] = np.array([_rms(v[n == k]) for k in per["n"]]) / t
    per = pd.DataFrame(per)
    parts = []
    for s, rows in ((base, ra), (alt, rb)):
        mesh = mesh_numbers(s.spec.truth_mesh or TRUTH_MESH)
        d = degree_rows(rows)
        d.insert(1, "mesh", mesh["mesh"])
        d.insert(2, "facets", mesh["facets"])
        d.insert(3, "volume_km3", mesh["volume_km3"])
        d.insert(4, "brillouin_km", mesh["brillouin_km"])
        d.insert(5, "status", s.status)
        parts.append(d.merge(per, on="n", how="left", validate="one_to_one"))
    return pd.concat(parts, ignore_index=True)


def truncation_rows(full, cut) -> pd.DataFrame:
    """The truncation bias per coefficient: estimate on the degree-16 truth minus the
    estimate on the truth cut at the filter's degree (same noise), beside the linear one.

    Parameters
    ----------
    full, cut : sequence of RunSummary
        The runs on the full truth and, in the same order, on the cut truth.

    Returns
    -------
    pandas.DataFrame
        :func:`coefficient_rows` of the full runs with bias_truncation_filter (the
        difference), its ratio to the truth, and the cut run's error.
    """
    parts = []
    for a, b in zip(full, cut, strict=True):
        ra, rb = coefficient_rows(a), coefficient_rows(b)
        ra["error_cut_truth"] = rb["error"].to_numpy()
        ra["bias_truncation_filter"] = ra["error"] - ra["error_cut_truth"]
        ra["rel_bias_truncation_filter"] = ra["bias_truncation_filter"] / ra["true_value"]
        parts.append(ra)
    return pd.concat(parts, ignore_index=True)


def state_history(s, every: int = 1) -> pd.DataFrame:
    """Fig. 8: position and velocity errors per axis with the filter's 3 sigma.

    Parameters
    ----------
    s : RunSummary
        The run.
    every : int, default 1
        Keep every ``every``-th record.

    Returns
    -------
    pandas.DataFrame
        t_s, then for x, y, z, vx, vy, vz the error and its 3 sigma (filter frame).
    """
    sel = slice(None, None, every)
    out = {"t_s": s.t_s[sel]}
    for k, name in enumerate(s.names[:6]):
        out[f"{name}_error"] = s.error[sel, k]
        out[f"{name}_3sigma"] = 3.0 * s.sigma[sel, k]
    return pd.DataFrame(out)


def state_final(s) -> dict:
    """The last epoch's position and velocity error norms, 3 sigma and bound.

    Parameters
    ----------
    s : RunSummary
        The run.

    Returns
    -------
    dict
        position_error_m, position_3sigma_m, position_crlb_m, velocity_error_m_s,
        velocity_3sigma_m_s, velocity_crlb_m_s, fraction_within_3sigma.
    """
    e, sg = s.error[:, :6], s.sigma[:, :6]
    crlb = s.prediction.get("crlb_apriori", np.full(len(s.names), np.nan))
    return {
        "run": s.spec.name,
        "position_error_m": float(np.linalg.norm(e[-1, :3])),
        "position_3sigma_m": float(3 * np.linalg.norm(sg[-1, :3])),
        "position_crlb_m": float(np.linalg.norm(crlb[:3])),
        "velocity_error_m_s": float(np.linalg.norm(e[-1, 3:])),
        "velocity_3sigma_m_s": float(3 * np.linalg.norm(sg[-1, 3:])),
        "velocity_crlb_m_s": float(np.linalg.norm(crlb[3:6])),
        "fraction_within_3sigma": float(np.mean(np.abs(e) <= 3 * sg)),
    }


__all__ = ["apriori_rows", "coefficient_rows", "convergence_time_s", "degree_rows", "mu_final",
           "mu_history", "state_final", "state_history", "truncation_rows",
           "truth_rows"]  # fmt: skip
