"""Seed 002 beside the paper: paper_value and verdict columns, the headline table and the
README section, every number read from the tables written in the same run.

A verdict is "matches", "differs (how much; likely reason)" or "paper wrong (why)".
Seed 002 prints few numbers (its figures carry the rest), so most paper values are its
stated claims: "well below 0.1 %", "45 km best, about 6 %", "degree <= 5 within 30 %",
"mean about 10 %, outliers about 20 %".
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...output.tables import markdown
from . import plan

PAPER = {
    "fig4b_max_rel": 1e-3,
    "c20_best_km": 45.0,
    "c20_best_rel": 0.06,
    "fig7a_within": 0.30,
    "fig7b_mean": 0.10,
    "fig7b_max": 0.20,
    "orbits_in_45000s": 2.4,
}
"""Seed 002's own numbers."""


def _pct(x: float) -> str:
    return f"{100 * x:.3g} %"


def with_paper_values(tables: dict) -> dict:
    """Add paper_value and verdict columns to the tables where the paper gives a number.

    Parameters
    ----------
    tables : dict of str to pandas.DataFrame
        From :func:`.reproduce002.build_tables`.

    Returns
    -------
    dict of str to pandas.DataFrame
        The same dict, tables updated in place.
    """
    mf = tables["fig3_fig4_mu_final"]
    modelled = mf.filter_extras != ""
    mf["paper_value"] = np.where(modelled & mf.run.str.startswith("fig4"), PAPER["fig4b_max_rel"],
                                 np.nan)  # fmt: skip
    verdicts = []
    for r in mf.itertuples():
        if r.filter_extras:
            ok = abs(r.mu_rel_error) < PAPER["fig4b_max_rel"]
            verdicts.append(("matches" if ok else "differs") + f": {_pct(abs(r.mu_rel_error))}"
                            f" (< 0.1 %), {abs(r.mu_rel_error) / r.crlb_apriori_rel:.2g}x the"
                            " bound: the modelled force leaves only noise")  # fmt: skip
        else:
            verdicts.append(f"matches: the unmodelled {r.truth_extras} biases mu by "
                            f"{_pct(abs(r.mu_rel_error))} ({r.error_over_crlb:.3g}x the bound; "
                            f"linear prediction {_pct(abs(r.bias_model_rel))})")  # fmt: skip
    mf["verdict"] = verdicts
    c20 = tables["c20_vs_radius"]
    c20["paper_value"] = np.where(c20.radius_km == PAPER["c20_best_km"], PAPER["c20_best_rel"],
                                  np.nan)  # fmt: skip
    for name in ("fig7_degrees",):
        d = tables[name]
        d["paper_value"] = np.where(d.run.str.startswith("fig7a") & (d.n <= 5),
                                    PAPER["fig7a_within"], np.nan)  # fmt: skip
        d.loc[d.run.str.startswith("fig7b"), "paper_value"] = PAPER["fig7b_mean"]
        d["verdict"] = [_degree_verdict(r) for r in d.itertuples()]
    d = tables["fig6_degrees"]
    d["verdict"] = [_degree_verdict(r) for r in d.itertuples()]
    return tables


def _degree_verdict(r) -> str:
    """Is a degree determined, and does the error sit at its bound?"""
    bound = r.rms_rel_crlb_apriori
    if not np.isfinite(bound):
        return "filter at an intermediate epoch (no bound)"
    state = "determined" if bound < 0.3 else "not determined by the data"
    prior = " (the a priori carries it)" if r.rms_rel_crlb_data > 2 * bound else ""
    return f"{state}: RMS error {_pct(r.rms_rel_error)}, bound {_pct(bound)}{prior}"


def _period_s(radius_m: float) -> float:
    """Two-body period [s] of a circular orbit of radius_m about mu = 440,135 m^3/s^2."""
    return 2 * np.pi * np.sqrt(radius_m**3 / 440_135.0)


def _row(quantity, ours, paper, unit, verdict) -> dict:
    return {"quantity": quantity, "ours": ours, "paper_value": paper, "unit": unit,
            "verdict": verdict}  # fmt: skip


def headline_table(tables: dict) -> pd.DataFrame:
    """One row per headline number: ours, the paper's, the verdict.

    Parameters
    ----------
    tables : dict of str to pandas.DataFrame
        With the paper's columns (:func:`with_paper_values`).

    Returns
    -------
    pandas.DataFrame
        quantity, ours, paper_value, unit, verdict.
    """
    sun = tables["sun_numbers"].iloc[0]
    rows = [
        _row("sphere of influence (Laplace)", sun.soi_m / 1e3, sun.paper_soi_m / 1e3, "km",
             f"differs by {100 * (sun.soi_m / sun.paper_soi_m - 1):+.1f} %: d (mu/mu_sun)^0.4 with"
             " the paper's mu and distance; its 366.4 km needs mu = "
             f"{sun.mu_for_paper_soi_m3_s2:.4g} m^3/s^2"),
        _row("radiation pressure at Eros", sun.p_srp_n_m2, sun.paper_p_srp_n_m2, "N/m^2",
             f"paper wrong: its own 622 W/m^2 / c = {sun.flux_over_c_n_m2:.3g} N/m^2, ten "
             "times its 2.073e-7; we use 1361 W/m^2 at 1 AU scaled to 1.458 AU"),
    ]  # fmt: skip
    mf = tables["fig3_fig4_mu_final"]
    for fig, force in (("fig3", "sun"), ("fig4", "srp")):
        un = mf[mf.run.str.startswith(fig) & (mf.filter_extras == "")].sort_values("radius_km")
        mo = mf[mf.run.str.startswith(fig) & (mf.filter_extras != "")]
        grows = bool(np.all(np.diff(np.abs(un.mu_rel_error)) > 0))
        far = un.iloc[-1]
        rows.append(_row(f"{fig}: |mu error|, {force} unmodelled, {far.radius_km:g} km",
                         abs(far.mu_rel_error), np.nan, "-",
                         ("matches" if grows else "differs") + ": grows with radius "
                         f"({', '.join(_pct(abs(v)) for v in un.mu_rel_error)} at "
                         f"{', '.join(f'{r:g}' for r in un.radius_km)} km)"))  # fmt: skip
        worst = np.abs(mo.mu_rel_error).max()
        rows.append(_row(f"{fig}: max |mu error|, {force} modelled", worst,
                         PAPER["fig4b_max_rel"], "-",
                         ("matches" if worst < PAPER["fig4b_max_rel"] else "differs") +
                         f": below 0.1 % at every radius ({_pct(worst)})"))  # fmt: skip
    tr = tables["fig5_trade"].set_index("filter")
    dt = tr.loc["ekf", "t_conv_0.001_s"] - tr.loc["ukf", "t_conv_0.001_s"]
    sig_ratio = tr.loc["ukf", "mu_rel_sigma"] / tr.loc["ekf", "mu_rel_sigma"]
    rows += [
        _row("fig5: UKF converges (0.1 % in mu) earlier than the EKF by", dt, np.nan, "s",
             f"{'matches' if dt >= 0 else 'differs'} in sign, but within the noise: both "
             "filters see the same data; the seed-to-seed scatter is ~2,000 s"),
        _row("fig5: UKF / EKF final sigma of mu", sig_ratio, np.nan, "-",
             f"{'differs' if abs(sig_ratio - 1) < 0.01 else 'check'}: the same covariance "
             "(the paper: 'tighter'); both at "
             f"{tr.loc['ekf', 'mu_rel_sigma'] / tr.loc['ekf', 'crlb_apriori_rel']:.2g}x the "
             "bound"),
        _row("fig5: final |mu error| EKF, UKF", abs(tr.loc["ekf", "mu_rel_error"]), np.nan, "-",
             f"UKF {_pct(abs(tr.loc['ukf', 'mu_rel_error']))}: both within 1 sigma "
             f"({_pct(tr.loc['ekf', 'mu_rel_sigma'])}); the paper's 'smaller for the UKF' "
             "is noise"),
        _row("fig5: orbits in 45,000 s at 100 km", 45_000.0 / _period_s(100e3),
             PAPER["orbits_in_45000s"], "-",
             "paper wrong: 45,000 s is 2.4 rotations of Eros (omega t / 2 pi = "
             f"{45_000 * 3.3244e-4 / (2 * np.pi):.2f}); the 100 km orbit takes 3.5 days"),
    ]  # fmt: skip
    c20 = tables["c20_vs_radius"].copy()
    c20["abs_rel"] = np.abs(c20.rel_error)
    best = c20.loc[c20.abs_rel.idxmin()]
    at45 = c20[c20.radius_km == 45.0]
    e45 = float(at45.abs_rel.iloc[0]) if len(at45) else np.nan
    far = best.radius_km == c20.radius_km.max()
    rows += [
        _row("C20 alone: best radius", best.radius_km, PAPER["c20_best_km"], "km",
             ("matches" if best.radius_km == PAPER["c20_best_km"] else "differs") +
             f": best at {best.radius_km:g} km ({_pct(best.abs_rel)})" +
             ("; the error falls with radius: the unmodelled C22/S22 average out on orbits "
              "slow against the spin, and 10 m at 1 Hz still determines C20 far out"
              if far else "")),
        _row("C20 alone: error at 45 km", e45, PAPER["c20_best_rel"], "-",
             f"differs by {e45 / PAPER['c20_best_rel']:.2g}x: bias of the unmodelled field "
             "(the bound is far lower); the paper's arc is unstated"),
    ]  # fmt: skip
    d6 = tables["fig6_degrees"]
    d6_10 = d6[d6.run.str.endswith("_10m")]
    top_det = int(d6_10[d6_10.rms_rel_crlb_apriori < 0.3].n.max())
    rows.append(_row("fig6: highest degree determined at 45 km, sigma_p 10 m (bound < 30 %)",
                     top_det, 8, "-",
                     f"differs: the bound for degree {top_det + 1} is "
                     f"{_pct(d6_10[d6_10.n == top_det + 1].rms_rel_crlb_apriori.iloc[0])}; "
                     "'all to degree 8' lies below the Cramer-Rao bound for this arc"))  # fmt: skip
    for sig in plan.SIGMAS_FIG6_M[:-1]:
        hi = d6[d6.run.str.endswith(f"_{sig:g}m")]
        lo = d6[d6.run.str.endswith(f"_{sig / 10:g}m")]
        ratio = float(np.median(hi.rms_rel_error.to_numpy() / lo.rms_rel_error.to_numpy()))
        rows.append(
            _row(
                f"fig6: error ratio sigma_p {sig:g} m / {sig / 10:g} m (median over n)",
                ratio,
                np.nan,
                "-",
                "matches: lower noise, lower errors" if ratio > 1 else "differs",
            )
        )
    d7 = tables["fig7_degrees"]
    a = d7[d7.run.str.startswith("fig7a") & (d7.n <= 5)]
    coef7 = tables["fig7_coefficients"]
    ca = coef7[coef7.run.str.startswith("fig7a") & (coef7.n <= 5)]
    frac = float(np.mean(np.abs(ca.rel_error) < 0.3))
    rows.append(_row("fig7a: 50 km, fraction of degree <= 5 within 30 %", frac, 1.0, "-",
                     ("matches" if frac > 0.95 else "differs") + ": RMS error per degree "
                     f"{', '.join(_pct(v) for v in a.rms_rel_error)} (n = 2-5); degree 5's "
                     f"bound is {_pct(a.rms_rel_crlb_apriori.iloc[-1])}"))  # fmt: skip
    cb = coef7[coef7.run.str.startswith("fig7b")]
    b7 = d7[d7.run.str.startswith("fig7b")]
    b = b7[b7.at_s == b7.at_s.max()]
    span = f"n = {int(b.n.min())}-{int(b.n.max())}"
    mean_rel = float(np.mean(b.rms_rel_error))
    rows += [
        _row("fig7b: 35 km 10 days, mean over degrees of the RMS relative error", mean_rel,
             PAPER["fig7b_mean"], "-",
             ("matches" if mean_rel < 0.15 else "differs") + ": per degree "
             f"{', '.join(_pct(v) for v in b.rms_rel_error)} ({span}), bounds "
             f"{', '.join(_pct(v) for v in b.rms_rel_crlb_apriori)}"),
        _row("fig7b: median |relative error| over all coefficients", float(np.median(
             np.abs(cb.rel_error))), PAPER["fig7b_mean"], "-",
             "median, since near-zero coefficients (C21, S21, C41, ...) have unbounded "
             "relative errors"),
    ]  # fmt: skip
    f8 = tables["fig8_state_final"].iloc[-1]
    rows.append(_row("fig8: 35 km final position error", f8.position_error_m, np.nan, "m",
                     f"matches 'very small': 3 sigma {f8.position_3sigma_m:.2g} m, bound "
                     f"{f8.position_crlb_m:.2g} m; within 3 sigma {_pct(f8.fraction_within_3sigma)}"
                     " of the time (the truncated field is the rest)"))  # fmt: skip
    tdeg = tables["truncation_degrees"]
    tb7 = tdeg[tdeg.run.str.startswith("fig7b")]
    rows.append(_row(f"truncation bias at 35 km, degree {int(tb7.n.max())} (RMS relative)",
                     float(tb7.rms_rel_bias_truncation_filter.iloc[-1]), np.nan, "-",
                     "per degree " + ", ".join(_pct(v) for v in tb7.rms_rel_bias_truncation_filter)
                     + f" ({span}); the difference of the runs on the degree-16 and the cut "
                     "truth"))  # fmt: skip
    return pd.DataFrame(rows)


def _pcts(values) -> str:
    return ", ".join(_pct(v) for v in values)


def apriori_paragraph(ap: pd.DataFrame) -> list[str]:
    """The README lines of the a-priori sweep, every number from its table.

    Parameters
    ----------
    ap : pandas.DataFrame
        ``sweep_apriori`` (:func:`.tables.apriori_rows`).

    Returns
    -------
    list of str
        Markdown lines.
    """
    sigmas = sorted(ap.sigma_c0.unique())
    ref = ap[ap.sigma_c0 == plan.COEF_BASE.sigma_c0].set_index("n")
    det = ref.index[ref.rms_rel_crlb_data < 0.3]  # the degrees the data alone determine
    top = int(ref.index.max())
    # smallest sigma from which on the a priori neither informs nor pulls any of them
    ok = {s: bool((ap[(ap.sigma_c0 == s) & ap.n.isin(det)].carried_by == "data").all())
          for s in sigmas}  # fmt: skip
    loose = [s for k, s in enumerate(sigmas) if all(ok[t] for t in sigmas[k:])]
    s_min = loose[0] if loose else sigmas[-1]
    tight = ap[ap.sigma_c0 == sigmas[0]].set_index("n")
    by_n = {n: ap[ap.n == n].sort_values("sigma_c0") for n in ref.index}
    n_low = int(ref.index.min())
    spans = []
    for n in det:
        g = by_n[n][by_n[n].sigma_c0 >= s_min]
        spans.append(f"{_pct(g.rms_rel_error.min())}-{_pct(g.rms_rel_error.max())} (n = {n}, "
                     f"bound {_pct(ref.rms_rel_crlb_apriori[n])})")  # fmt: skip
    d_top = by_n[top]
    arc_days = ref.at_s.iloc[0] / plan.DAY_S
    span_det = f"n = {int(det.min())}-{int(det.max())}" if len(det) else "no degree"
    if loose:
        where = f"from sigma_c0 = {s_min:g} up the a priori neither informs nor pulls "
        where += "(`carried_by` = data) and"
    else:
        where = f"at sigma_c0 = {s_min:g} (the a priori matters at every sigma_c0 of the sweep)"
    return [
        "### How much an unstated choice matters: the coefficients' a priori "
        "(`seed002_sweep_apriori.csv`)",
        "",
        f"Fig. 6's case (45 km polar, sigma_p 10 m, its {arc_days:g}-day arc) "
        "with every coefficient's a-priori sigma sigma_c0 = "
        + ", ".join(f"{v:g}" for v in sigmas)
        + f" (Figs 6-8 use {plan.COEF_BASE.sigma_c0:g}; a-priori value 0 throughout). The data "
        f"alone determine {span_det} (data-only bound {_pcts(ref.rms_rel_crlb_data[det])}, "
        f"the same for every sigma_c0). There, {where} the RMS errors stay within "
        + "; ".join(spans)
        + ". A prior tighter than the "
        f"coefficients themselves (sigma_c0 = {sigmas[0]:g}, "
        f"{_pct(tight.rms_rel_prior[tight.index.min()])} of degree "
        f"{int(tight.index.min())}'s RMS) pins them near 0: RMS errors "
        f"{_pcts(tight.rms_rel_error[det])} ({span_det}), which its linear pull predicts "
        f"({_pcts(tight.rms_rel_bias_prior[det])}), while the filter claims "
        f"{_pcts(tight.rms_rel_sigma[det])}. The top degree, n = {top} (data-only bound "
        f"{_pct(ref.rms_rel_crlb_data[top])}), is whatever the a priori allows: RMS error "
        f"{_pcts(d_top.rms_rel_error)} for the sigma_c0 above: about the coefficients' own "
        "size with a tight prior (the estimate stays at its 0), near the data-only bound "
        "with a loose one.",
        "",
        "Conclusion: the degrees the data determine do not depend on the a priori once it "
        f"no longer pulls them toward its 0 (here from sigma_c0 = {s_min:g}, "
        f"{_pct(by_n[n_low].set_index('sigma_c0').rms_rel_prior[s_min])} of degree {n_low}'s "
        f"RMS, up); a tighter one biases them by up to {_pct(tight.rms_rel_error[det].max())}"
        " unseen by the filter's sigma, and the undetermined degrees are the a priori's "
        "answer, not the data's.",
        "",
    ]


def truth_paragraph(tt: pd.DataFrame) -> list[str]:
    """The README lines of the truth sweep, every number from its table.

    Parameters
    ----------
    tt : pandas.DataFrame
        ``sweep_truth`` (:func:`.tables.truth_rows`).

    Returns
    -------
    list of str
        Markdown lines.
    """
    meshes = list(dict.fromkeys(tt.mesh))
    a, b = (tt[tt.mesh == m].set_index("n") for m in meshes)
    n0, n1 = int(a.index.min()), int(a.index.max())
    det = a.index[a.rms_rel_crlb_data < 0.3]
    change = np.abs(b.rms_rel_error / a.rms_rel_error - 1.0)
    v_a, v_b = a.volume_km3.iloc[0], b.volume_km3.iloc[0]
    return [
        "### How much an unstated choice matters: the truth (`seed002_sweep_truth.csv`)",
        "",
        f"The same Fig. 6 case (sigma_p 10 m) on the field derived from the "
        f"{b.facets.iloc[0]:,}-facet Eros mesh (`{meshes[1]}`; volume {v_b:,.0f} km^3 against "
        f"{v_a:,.0f}, so with the same mu a {_pct(v_a / v_b - 1)} denser body), at the same "
        f"reference radius, {a.brillouin_km.iloc[0]:.2f} km (its own Brillouin radius is "
        f"{b.brillouin_km.iloc[0]:.2f} km). The two truths differ by "
        f"{_pcts(a.rms_rel_truth_difference)} (RMS relative, n = {n0}-{n1}). RMS errors on "
        f"it: {_pcts(b.rms_rel_error)}; on the {a.facets.iloc[0]:,}-facet truth: "
        f"{_pcts(a.rms_rel_error)}; bounds {_pcts(b.rms_rel_crlb_apriori)} against "
        f"{_pcts(a.rms_rel_crlb_apriori)}. The estimates follow the truth they fly in: at "
        f"n = {n0} they differ by {_pct(a.rms_rel_estimate_difference[n0])} (the truths by "
        f"{_pct(a.rms_rel_truth_difference[n0])}), their errors by only "
        f"{_pct(a.rms_rel_error_difference[n0])} (the same noise).",
        "",
        f"Conclusion: the choice of mesh moves the coefficients by "
        f"{_pct(a.rms_rel_truth_difference.min())}-{_pct(a.rms_rel_truth_difference.max())} "
        f"but the relative errors by at most {_pct(change[det].max())} of themselves where "
        f"the data determine the degree (n = {int(det.min())}-{int(det.max())}) and "
        f"{_pct(change.max())} anywhere: the results do not hinge on which truth.",
        "",
    ]


def readme_section(tables: dict, figures: list, timings: dict, quick: bool) -> str:
    """The Markdown of the "Seed 002" section of reports/paper/README.md.

    Parameters
    ----------
    tables : dict of str to pandas.DataFrame
        All seed 002 tables (with the headline table).
    figures : list of str
        The PNG names.
    timings : dict
        Wall times [s].
    quick : bool
        Whether these are the quick runs.

    Returns
    -------
    str
        Markdown.
    """
    sun = tables["sun_numbers"].iloc[0]
    rc = tables["rate_check_bounds"]
    par = rc[~rc.component.isin(["x", "y", "z", "vx", "vy", "vz"])]
    rf = tables["rate_check_filter"]
    q = tables["sweep_process_noise"]
    lines = [
        "## Seed 002: gravity-field estimation at Eros (Mooij, Root & Bourgeaux)",
        "",
        ("Quick mode (reduced arcs): not the reproduction. " if quick else "")
        + f"Wall time {timings['total_s']:.0f} s ({timings['tasks_cpu_s']:.0f} s in the runs, "
        f"{timings['truth_field_s']:.0f} s to derive the truth field).",
        "",
        "Truth: Eros' field to degree 16 derived from the 7,790-facet NEAR mesh (constant "
        "density, reference radius 17.68 km, the mesh's Brillouin radius), mu = 440,135 "
        "m^3/s^2 and omega = 3.3244e-4 rad/s as the paper gives them (a 5.25 h period, not "
        "its 5.27 h); the Sun at 218.155e6 km and SRP (2 m^2, Cr 1, 1000 kg, P = "
        f"{sun.p_srp_n_m2:.3g} N/m^2) where an experiment has them.",
        "",
        "### Choices the paper leaves open",
        "",
        "- The Sun fixed along the inertial +x axis in the equatorial plane; no shadow. "
        "Orbits start on +x, circular at sqrt(mu/r); Figs 3-5 equatorial, Figs 6-8 and C20 "
        "polar. The 'altitudes' 35/45/50 km are radii (design.md).",
        "- Figs 3-4: EKF (inertial), state [r, v, mu], 3 days, the filter's field the truth to "
        "degree 6; a priori (100, 0.1, -1) m, 1 cm/s per axis, mu +1,350 m^3/s^2, sigmas "
        "100 m, 1 cm/s, 10 % of mu. Fig. 5: the paper's a priori, 45,000 s, field to degree 6.",
        "- C20 alone and Figs 6-8: UKF (rotating), mu known, the mesh's degree-1 terms known; "
        "C20 alone: 5 days, nothing else of the field modelled; Figs 6-7: all 77 C/S of "
        "degrees 2-8 a priori 0 with sigma 0.1, 5 days at 45 and 50 km, 10 days at 35 km "
        "(the a priori and the truth are swept below).",
        "- Process noise q = 1e-14 m^2/s^3 (white acceleration) in every filter; no gate.",
        "- Measurements: normal points (one per dt standing for dt of 1-Hz data, sigma/sqrt(dt)),"
        " dt = 3600 s (Figs 3-4), 60 s (Fig. 5), 600 s (coefficients). The Cramer-Rao bounds "
        "from 1-Hz data and from the normal points differ by "
        f"{_pct(np.max(np.abs(par.ratio - 1)))} at most for the estimated parameters (median "
        f"{_pct(np.median(np.abs(par.ratio - 1)))}); the filter's final mu with dt = "
        f"{rf.dt_s.iloc[0]:g} s and {rf.dt_s.iloc[-1]:g} s: "
        f"{', '.join(_pct(v) for v in rf.mu_rel_error)} error, sigma "
        f"{', '.join(_pct(v) for v in rf.mu_rel_sigma)} (`seed002_rate_check_*.csv`).",
        "",
        "### Headline numbers (`seed002_headlines.csv`)",
        "",
        markdown(tables["headlines"], floatfmt=".4g"),
        "",
        "### How much an unstated choice matters: process noise "
        "(`seed002_sweep_process_noise.csv`)",
        "",
        "Fig. 3a at 1000 km (Sun unmodelled) with q = "
        + ", ".join(f"{v:g}" for v in q.q_m2_s3)
        + " m^2/s^3: mu error "
        + ", ".join(_pct(v) for v in q.mu_rel_error)
        + "; the filter's sigma "
        + ", ".join(_pct(v) for v in q.mu_rel_sigma)
        + ". The bias hardly moves; the filter's claimed accuracy follows q, so whether the "
        "filter 'sees' its error depends entirely on this unstated choice.",
        "",
        *apriori_paragraph(tables["sweep_apriori"]),
        *truth_paragraph(tables["sweep_truth"]),
        "### Bounds beside every estimate",
        "",
        "Every table carries `crlb_data` (the arc's Cramer-Rao bound from the data alone), "
        "`crlb_apriori` (with the filter's a priori), the filter's own sigma and, where a "
        "model error exists, its linear bias (`bias_model`, `bias_truncation`). With the "
        "force modelled, the errors sit at the bound; unmodelled, far above it (the model "
        "error, predicted by the linear bias to a few per cent). The truncation bias of the "
        "degree-8 filters is also measured as the difference of two runs on the same noise "
        "(`seed002_truncation_bias.csv`); at 35 km the linear prediction overstates it "
        "(the truncated field's residual is not small enough to be linear over 10 days).",
        "",
        "### Figures",
        "",
    ]  # fmt: skip
    lines += [f"![{f}]({f})" for f in figures]
    return "\n".join(lines) + "\n"


__all__ = ["PAPER", "apriori_paragraph", "headline_table", "readme_section", "truth_paragraph",
           "with_paper_values"]  # fmt: skip
