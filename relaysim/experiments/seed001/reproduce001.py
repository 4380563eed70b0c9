"""Seed 001 reproduced: the Nereus DRM's LinCov, Monte Carlo and bounds beside the paper.

:func:`run_seed001` designs the reference (:mod:`.reference`), lays the paper's schedule
on it (:mod:`.tracking`), runs the linear covariance analysis from acquisition to the end
of the stable orbit (:mod:`.covariance001`), the 10-member Monte Carlo of the survey and
stable orbit on an executor while the sweeps run here (:mod:`.montecarlo001`), computes
the Cramér-Rao bounds, and writes the CSVs (``paper_value`` and ``verdict`` columns),
the figures and the README section.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from ...estimation.ensemble import ensemble_stats
from ...output.tables import markdown, write_csv
from ...physics.constants import G_M3_KG_S2
from . import figures001 as fig
from .covariance001 import (
    information_bound,
    mean_nis_band,
    mission_expected_nis,
    mission_lincov,
    rms_ratio_band,
    vnb_matrix,
    vnb_sigma,
)
from .montecarlo001 import MemberInput, run_member
from .reference import design_reference
from .setup import CHOICES, STATE_NAMES, Seed001Setup
from .tracking import build_tracking

DAY = 86400.0
Q_SWEEP = (1e-16, 1e-15, 1e-14, 1e-13, 1e-12)
"""Truth PSDs of the process-noise sweep [m^2/s^3] (the filter 10x each)."""


def _members(executor, inp, seeds):
    """Submit the members; return a function that waits for them (in seed order)."""
    if executor == 0:
        done = [run_member(inp, s) for s in seeds]
        return lambda: done, None
    own = None
    if executor is None or isinstance(executor, int):
        own = ProcessPoolExecutor(max_workers=executor or min(2, os.cpu_count() or 1))
        executor = own
    futures = [executor.submit(run_member, inp, s) for s in seeds]
    return (lambda: [f.result() for f in futures]), own


def _pos_rss(cov):
    return np.sqrt(np.trace(cov[..., :3, :3], axis1=-2, axis2=-1))


def _index_before(epochs, t):
    return int(np.searchsorted(epochs, t, side="left")) - 1


def _verdict(ours, paper, kind="close", tol=0.25):
    """'matches' / 'differs (...)' for a number beside the paper's."""
    if kind == "below":  # the paper claims ours < paper
        ok = ours < paper
        return "matches" if ok else f"differs: {ours:.3g} not below {paper:.3g}"
    ratio = ours / paper
    if abs(ratio - 1.0) <= tol:
        return "matches"
    return f"differs: x{ratio:.3g}"


def run_seed001(out_dir: Path, quick: bool = False, executor=None) -> dict:
    """Run every seed 001 experiment; write CSVs, figures and the README section.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output directory (created).
    quick : bool, default False
        A reduced run for tests: Doppler every 600 s, 4 members, three sweep points.
    executor : None, int, or an object with ``submit``, optional
        Where the Monte Carlo members run: None a local pool of (at most) 2 processes,
        an int that many processes (0: in this process), or a
        concurrent.futures.Executor / distributed.Client.

    Returns
    -------
    dict
        "tables" (name -> DataFrame, each written as ``<name>.csv``), "figures" (file
        names), "readme" (the Markdown section), "timings_s" (step -> wall time).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    clock = time.perf_counter()
    timings = {}

    def lap(name):
        nonlocal clock
        now = time.perf_counter()
        timings[name] = now - clock
        clock = now

    setup = Seed001Setup(doppler_interval_s=600.0) if quick else Seed001Setup()
    n_members = 4 if quick else 10
    ref = design_reference(setup)
    tr = build_tracking(setup, ref)
    lap("reference_and_tracking")
    lc = mission_lincov(setup, ref, tr, setup.p0())
    lap("lincov_mission")
    t_f1, t_oim, t_end = setup.event_s("fbm1"), setup.event_s("oim"), tr.epochs[-1]
    k0 = _index_before(tr.epochs, t_f1)
    t0 = tr.epochs[k0]
    arc = tr.after(t0)
    burns = [tb for _, tb, _ in ref.burns]
    optical_t = arc.t_s[arc.kind == "optical"]
    report = arc.epochs[(arc.epochs % 3600.0 == 0.0) | np.isin(arc.epochs, optical_t)
                        | np.isin(arc.epochs, burns)]  # fmt: skip
    inp = MemberInput(setup, ref, arc, lc.true[k0], lc.formal[k0], report, tr.states[k0])
    wait, own = _members(executor, inp, list(range(1, n_members + 1)))
    try:
        # meanwhile: the arc's partitions (true and formal), the schedule counterfactual,
        # the process-noise sweep, the bounds
        arc_true = mission_lincov(setup, ref, arc, lc.true[k0], lc.formal[k0])
        arc_formal = mission_lincov(setup, ref, arc, lc.formal[k0], lc.formal[k0],
                                    setup.q_filter_m2_s3, setup.q_filter_m2_s3)  # fmt: skip
        matched = mission_lincov(setup, ref, arc, lc.true[k0], lc.true[k0],
                                 setup.q_truth_m2_s3, setup.q_truth_m2_s3)  # fmt: skip
        cont = build_tracking(setup, ref, t0, None, tr.states[k0], continuous_to_end=True)
        arc_cont = mission_lincov(setup, ref, cont, lc.true[k0], lc.formal[k0])
        lap("lincov_arc_partitions_counterfactual")
        sweep_q = Q_SWEEP[1:4] if quick else Q_SWEEP
        sweeps = [(q, mission_lincov(setup, ref, arc, lc.true[k0], lc.formal[k0], q, 10 * q))
                  for q in sweep_q]  # fmt: skip
        lap("sweep_process_noise")
        cut_idx = [k0, _index_before(tr.epochs, t_oim), len(tr.epochs) - 1]
        bounds = information_bound(tr, setup.p0(), [tr.epochs[k] for k in cut_idx])
        lap("cramer_rao")
        nis_lincov = mission_expected_nis(setup, ref, arc, lc.true[k0], lc.formal[k0])
        lap("lincov_expected_nis")
        members = wait()
    finally:
        if own is not None:
            own.shutdown()
    lap("monte_carlo_wait")
    diverged = [(m[0].seed, m[0].message) for m in members if m[0].status != "ok"]
    members = [m for m in members if m[0].status == "ok"]
    runs = [m[0] for m in members]
    truths = [m[1].pop("truth") for m in members]
    nis = [m[1] for m in members]
    ens = ensemble_stats(runs)
    ctx = dict(setup=setup, ref=ref, tr=tr, lc=lc, k0=k0, arc=arc, arc_true=arc_true,
               arc_formal=arc_formal, matched=matched, cont=cont, arc_cont=arc_cont,
               sweeps=sweeps, bounds=bounds, cut_idx=cut_idx, ens=ens, runs=runs, nis=nis,
               nis_lincov=nis_lincov,
               truths=truths, t_end=t_end, diverged=diverged, n_members=n_members)  # fmt: skip
    tables = _tables(ctx)
    for name, df in tables.items():
        write_csv(df, out / f"{name}.csv")
    figures = _figures(ctx, out)
    lap("tables_and_figures")
    timings["total"] = sum(timings.values())
    readme = _readme(ctx, tables, figures, timings, quick)
    return {"tables": tables, "figures": figures, "readme": readme, "timings_s": timings}


def _phase(t):
    return np.where(t < 44.583333 * DAY, "approach", np.where(t < 45.0 * DAY, "survey", "orbit"))


def _tables(c) -> dict:
    setup, tr, lc, ens, arc = c["setup"], c["tr"], c["lc"], c["ens"], c["arc"]
    gm, cr = setup.gm_m3_s2, setup.cr
    # LinCov history on the hourly grid and the burns
    keep = (tr.epochs % 3600.0 == 0.0) | np.isin(tr.epochs, [tb for _, tb, _ in c["ref"].burns])
    var = lc.variances()
    t = tr.epochs[keep]
    vnb_t = vnb_sigma(tr.states[keep], lc.true[keep])
    hist = pd.DataFrame({
        "t_days": t / DAY, "phase": _phase(t),
        "range_to_nereus_m": np.linalg.norm(tr.states[keep, :3], axis=1),
        "position_rss_true_m": _pos_rss(lc.true[keep]),
        "position_rss_formal_m": _pos_rss(lc.formal[keep]),
        "sigma_v_true_m": vnb_t[:, 0], "sigma_n_true_m": vnb_t[:, 1],
        "sigma_b_true_m": vnb_t[:, 2],
        "gm_sigma_true_pct": 100 * np.sqrt(lc.true[keep, 6, 6]) / gm,
        "gm_sigma_formal_pct": 100 * np.sqrt(lc.formal[keep, 6, 6]) / gm,
        "cr_sigma_true_pct": 100 * np.sqrt(lc.true[keep, 7, 7]) / cr,
        **{f"position_var_{p}_m2": var[p][keep, :3].sum(axis=1) for p in var},
    })  # fmt: skip
    # Monte Carlo beside LinCov
    at = np.searchsorted(arc.epochs, ens.t_s)
    vnb_err = _member_vnb(c)
    lin = c["arc_true"]
    lin_vnb = vnb_sigma(arc.states[at], lin.true[at])
    expected = np.array([np.trace(np.linalg.solve(lin.formal[k], lin.true[k])) for k in at])
    lo, hi = _band(expected, len(c["runs"]))
    mc = pd.DataFrame({
        "t_days": ens.t_s / DAY, "phase": _phase(ens.t_s),
        "mc_rms_v_m": np.sqrt(np.mean(vnb_err[:, :, 0] ** 2, axis=0)),
        "mc_rms_n_m": np.sqrt(np.mean(vnb_err[:, :, 1] ** 2, axis=0)),
        "mc_rms_b_m": np.sqrt(np.mean(vnb_err[:, :, 2] ** 2, axis=0)),
        "lincov_true_v_m": lin_vnb[:, 0], "lincov_true_n_m": lin_vnb[:, 1],
        "lincov_true_b_m": lin_vnb[:, 2],
        "mc_rms_gm_pct": 100 * ens.sample_sigma[:, 6] / gm,
        "lincov_true_gm_pct": 100 * np.sqrt(lin.true[at, 6, 6]) / gm,
        "mc_mean_nees": ens.nees.mean, "lincov_expected_nees": expected,
        "expected_band_lo": lo, "expected_band_hi": hi,
        "chi2_band_lo_consistent": ens.nees.lower, "chi2_band_hi_consistent": ens.nees.upper,
    })  # fmt: skip
    bounds = _bounds_table(c)
    sweep = _sweep_table(c)
    man = _maneuver_table(c)
    nis = _nis_table(c)
    head = _headlines(c, hist, mc, bounds, sweep, man, nis)
    return {"seed001_headlines": head, "seed001_lincov": hist, "seed001_montecarlo": mc,
            "seed001_nis": nis, "seed001_bounds": bounds,
            "seed001_sweep": sweep, "seed001_maneuvers": man}  # fmt: skip


def _member_vnb(c) -> np.ndarray:
    """Member position errors (N, T, 3) in each member's own true VNB frame."""
    errs = np.stack([r.error for r in c["runs"]])
    out = np.empty(errs.shape[:2] + (3,))
    for i, truth in enumerate(c["truths"]):
        for j in range(errs.shape[1]):
            out[i, j] = vnb_matrix(truth[j]) @ errs[i, j, :3]
    return out


def _nis_table(c, probability=0.95) -> pd.DataFrame:
    """Mean NIS per kind: members, LinCov's tr(S_f^-1 S_t) with its band, tuned filter."""
    rows = []
    for kind in ("dsn_range", "dsn_doppler", "ddor", "optical"):
        tot = [m[kind] for m in c["nis"] if kind in m]
        s, n = sum(x[0] for x in tot), sum(x[1] for x in tot)
        row = {"measurement": kind, "n_data": n, "mean_nis": s / n if n else np.nan,
               "lincov_expected_nis": np.nan, "band_lo": np.nan, "band_hi": np.nan,
               "band_dof": np.nan, "tuned_filter_nis": 2 if kind == "optical" else 1,
               "verdict": "no data"}  # fmt: skip
        e = c["nis_lincov"].get(kind)
        if e is not None and e["n"] and n:
            mean_e, lo, hi, dof = mean_nis_band(e, len(c["runs"]), probability)
            ratio = row["mean_nis"] / mean_e
            inside = lo <= row["mean_nis"] <= hi
            row.update(lincov_expected_nis=mean_e, band_lo=lo, band_hi=hi, band_dof=dof,
                       verdict=(f"consistent with LinCov (x{ratio:.3f}, in its "
                                f"{probability:.0%} band)" if inside else
                                f"differs: x{ratio:.3f} of LinCov, outside its "
                                f"{probability:.0%} band"))  # fmt: skip
        rows.append(row)
    return pd.DataFrame(rows)


def _band(expected, n_runs, probability=0.95):
    """A chi-square-like band of the N-member mean NEES about its LinCov expectation."""
    from scipy.stats import chi2

    dof = 8 * n_runs  # scaled: mean NEES ~ (E / 8) chi2(8 N) / N
    lo = chi2.ppf(0.5 * (1 - probability), dof) / dof * expected
    hi = chi2.ppf(0.5 * (1 + probability), dof) / dof * expected
    return lo, hi


BOUND_ROWS = ("position_v", "position_n", "position_b", "position_rss", "velocity_rss")
"""Rows of ``seed001_bounds.csv`` beyond the state's components: position along V, N, B
and the RSS of position and velocity."""


def _row_variances(cov, t):
    """Variances (13,) of the state's components and of ``BOUND_ROWS`` (VNB rows ``t``)."""
    rr = t @ cov[:3, :3] @ t.T
    return np.concatenate([np.diag(cov), np.diag(rr),
                           [np.trace(cov[:3, :3]), np.trace(cov[3:6, 3:6])]])  # fmt: skip


def _bounds_table(c) -> pd.DataFrame:
    """Sigmas at the three cuts: LinCov formal/true, members, matched KF, Cramér-Rao.

    The members' RMS error is given only where it is like for like with LinCov's sigma:
    GM and Cr; the position along each member's own V, N, B (LinCov's along the
    reference's); the position and velocity RSS, sqrt(mean |e|^2) against sqrt(tr P)
    (frame-free). Not x .. vz in the stable orbit, where each member's truth is at its
    own phase of the orbit and LinCov's covariance at the reference's.
    """
    setup, tr, lc, ens = c["setup"], c["tr"], c["lc"], c["ens"]
    rows = []
    names = ("end of approach", "end of survey", "end of stable orbit")
    matched, arc = c["matched"], c["arc"]
    errs = np.stack([r.error for r in c["runs"]])  # (N, T, 8)
    vnb_err = _member_vnb(c)
    n_runs = len(c["runs"])
    labels = tuple(STATE_NAMES) + BOUND_ROWS
    units = ("m",) * 3 + ("m/s",) * 3 + ("m^3/s^2", "-") + ("m",) * 4 + ("m/s",)
    for name, k, b in zip(names, c["cut_idx"], c["bounds"], strict=True):
        t = tr.epochs[k]
        j = int(np.searchsorted(ens.t_s, t))
        mc_ok = j < len(ens.t_s) and ens.t_s[j] == t
        ka = int(np.searchsorted(arc.epochs, t))
        m_ok = ka < len(arc.epochs) and arc.epochs[ka] == t
        tv = vnb_matrix(tr.states[k])
        var = {
            "lincov_formal_sigma": _row_variances(lc.formal[k], tv),
            "lincov_true_sigma": _row_variances(lc.true[k], tv),
            "kf_matched_q_sigma": _row_variances(matched.true[ka], tv)
            if m_ok
            else np.full(len(labels), np.nan),
            "crlb_with_apriori": _row_variances(b["with_apriori"], tv),
            "crlb_data_only": np.maximum(_row_variances(b["data_only"], tv), 0.0),
        }
        sig = {key: np.sqrt(v) for key, v in var.items()}
        basis = ["inertial axes"] * 6 + ["scalar"] * 2
        basis += ["each member's own VNB (LinCov: the reference's)"] * 3 + ["frame-free"] * 2
        mc = np.full(len(labels), np.nan)
        if mc_ok:
            mc = np.sqrt(np.concatenate([
                ens.sample_sigma[j] ** 2, np.mean(vnb_err[:, j] ** 2, axis=0),
                [np.mean(np.sum(errs[:, j, :3] ** 2, axis=1)),
                 np.mean(np.sum(errs[:, j, 3:6] ** 2, axis=1))],
            ]))  # fmt: skip
            if t >= setup.event_s("oim"):
                mc[:6] = np.nan
                basis[:6] = ["left out: the members at other phases of the orbit"] * 6
        else:
            basis = ["no member reports here"] * len(labels)
        # the band of RMS / sigma for N members: per component chi2(N); an RSS a scaled
        # chi-square (rms_ratio_band)
        c_rows = list(var["lincov_true_sigma"][:11]) + [lc.true[k, :3, :3], lc.true[k, 3:6, 3:6]]
        lo, hi = np.array([rms_ratio_band(cc, n_runs)[:2] for cc in c_rows]).T
        for i, state in enumerate(labels):
            finite = bool(np.isfinite(mc[i]))
            rows.append({
                "epoch": name, "t_days": t / DAY, "state": state, "unit": units[i],
                "lincov_formal_sigma": sig["lincov_formal_sigma"][i],
                "lincov_true_sigma": sig["lincov_true_sigma"][i],
                "mc_rms_error": mc[i],
                "mc_over_lincov_true": mc[i] / sig["lincov_true_sigma"][i],
                "mc_band_lo": lo[i] if finite else np.nan,
                "mc_band_hi": hi[i] if finite else np.nan,
                "mc_comparison": basis[i],
                "kf_matched_q_sigma": sig["kf_matched_q_sigma"][i],
                "crlb_with_apriori": sig["crlb_with_apriori"][i],
                "crlb_data_only": sig["crlb_data_only"][i],
                "data_only_status": b["result"].status,
                "unobservable_without_apriori": " ".join(b["result"].unobservable),
            })  # fmt: skip
    df = pd.DataFrame(rows)
    df["true_over_crlb"] = df["lincov_true_sigma"] / df["crlb_with_apriori"]
    df["mc_over_crlb"] = df["mc_rms_error"] / df["crlb_with_apriori"]
    df["paper_value"] = np.nan
    df.loc[(df.epoch == "end of stable orbit") & (df.state == "gm"), "paper_value"] = 0.002 * (
        setup.gm_m3_s2
    )
    df.loc[(df.epoch == "end of survey") & (df.state == "gm"), "paper_value"] = 0.25 * (
        setup.gm_m3_s2
    )
    df["verdict"] = ""
    for i in df.index[df.paper_value.notna()]:
        df.loc[i, "verdict"] = _verdict(df.lincov_true_sigma[i], df.paper_value[i], "below")
    return df


def _bounds_mc_rows(bounds: pd.DataFrame) -> pd.DataFrame:
    """The bounds table's position and velocity rows with a member RMS, the columns that
    compare it (GM and Cr are in the table above)."""
    cols = ["epoch", "state", "unit", "lincov_true_sigma", "mc_rms_error", "mc_over_lincov_true",
            "mc_band_lo", "mc_band_hi", "mc_comparison", "crlb_with_apriori"]  # fmt: skip
    return bounds.loc[bounds.mc_rms_error.notna() & bounds.state.isin(BOUND_ROWS), cols]


def _sweep_table(c) -> pd.DataFrame:
    setup, arc = c["setup"], c["arc"]

    def final(a, res):  # the true sigmas at the arc's last epoch
        k = len(a.epochs) - 1
        v = vnb_sigma(a.states[k : k + 1], res.true[k : k + 1])[0]
        return {
            "final_position_rss_true_m": _pos_rss(res.true[k]),
            "final_sigma_v_m": v[0],
            "final_sigma_n_m": v[1],
            "final_sigma_b_m": v[2],
            "final_gm_sigma_pct": 100 * np.sqrt(res.true[k, 6, 6]) / setup.gm_m3_s2,
        }

    rows = [
        {
            "sweep": "process noise",
            "q_truth_m2_s3": q,
            "q_filter_m2_s3": 10 * q,
            "schedule": "paper",
            **final(arc, res),
        }
        for q, res in c["sweeps"]
    ]
    oim3 = setup.event_s("oim") + 3 * DAY
    for label, a, res in (
        ("paper (reduced after OIM + 3 d)", arc, c["arc_true"]),
        ("continuous to the end", c["cont"], c["arc_cont"]),
    ):
        after = (a.epochs > oim3 + DAY) & (a.epochs % 3600.0 == 0.0)
        before = (a.epochs > oim3 - DAY) & (a.epochs <= oim3) & (a.epochs % 3600.0 == 0.0)
        rows.append(
            {
                "sweep": "DSN schedule",
                "q_truth_m2_s3": setup.q_truth_m2_s3,
                "q_filter_m2_s3": setup.q_filter_m2_s3,
                "schedule": label,
                **final(a, res),
                "mean_position_rss_day3_m": float(np.mean(_pos_rss(res.true[before]))),
                "mean_position_rss_days4to7_m": float(np.mean(_pos_rss(res.true[after]))),
            }
        )
    return pd.DataFrame(rows)


def _maneuver_table(c) -> pd.DataFrame:
    ref = c["ref"]
    paper = {"tcm1": np.nan, "tcm2": np.nan, "fbm1": 517.0, "fbm2": 6.0, "oim": 4.3}
    rows = []
    for name, tb, dv in ref.burns:
        ours = float(np.linalg.norm(dv))
        p = paper[name]
        if name in ("tcm1", "tcm2"):
            verdict = "matches (statistical: zero on the reference)"
        elif name == "fbm1":
            verdict = "matches (imposed by the design)"
        elif name == "fbm2":
            verdict = ("paper wrong: with a 1 m/s flyby and OIM 4.3 m/s into a 0.06 m/s orbit, "
                       "|FBM 2| <= 1 + 4.3 + 0.06 = 5.36 m/s < 6.0; ours differs by the "
                       "survey geometry") if ours < p else _verdict(ours, p)  # fmt: skip
        else:
            verdict = _verdict(ours, p) + " (our return leg is 2.4 m/s; Fig. 1 not in numbers)"
        rows.append({"maneuver": name.upper(), "t_days": tb / DAY, "dv_m_s": ours,
                     "paper_value": p, "verdict": verdict})  # fmt: skip
    return pd.DataFrame(rows)


def _headlines(c, hist, mc, bounds, sweep, man, nis) -> pd.DataFrame:
    setup, lc, ref = c["setup"], c["lc"], c["ref"]
    k0, k_s, k_e = c["cut_idx"]
    gm = setup.gm_m3_s2
    rows = []

    def add(exp, quantity, value, unit, paper, verdict, note=""):
        rows.append({"experiment": exp, "quantity": quantity, "value": value, "unit": unit,
                     "paper_value": paper, "verdict": verdict, "note": note})  # fmt: skip

    add(
        "setup",
        "GM from Table 1's mass",
        G_M3_KG_S2 * 2.66e10,
        "m^3/s^2",
        gm,
        _verdict(G_M3_KG_S2 * 2.66e10, gm, tol=0.01),
    )
    add(
        "setup",
        "mass from density and mean radius",
        1400 * 4 / 3 * np.pi * 165.0**3,
        "kg",
        2.66e10,
        _verdict(1400 * 4 / 3 * np.pi * 165.0**3, 2.66e10, tol=0.02),
    )
    add(
        "approach",
        "range at acquisition",
        ref.acquisition_range_m / 1e9,
        "1e6 km",
        2.0,
        _verdict(ref.acquisition_range_m / 1e9, 2.0, tol=0.05),
        f"560 m/s and FBM 1 = 517 m/s imposed; approach {ref.theta_deg:.1f} deg off anti-Sun",
    )
    pos_f1, crlb_f1 = (
        _pos_rss(lc.true[k0]),
        np.sqrt(np.trace(c["bounds"][0]["with_apriori"][:3, :3])),
    )
    add(
        "approach",
        "position RSS 1 sigma at FBM 1 (LinCov true)",
        pos_f1,
        "m",
        5.0,
        "paper wrong: below the Cramér-Rao bound of the stated data"
        if crlb_f1 > 5.0
        else _verdict(pos_f1, 5.0),
        f"CRLB with the a priori {crlb_f1:.0f} m: the last image (every 7 h) is ~6 h, "
        "11,000 km out, where 25 urad is 280 m",
    )
    gm_s = np.sqrt(lc.true[k_s, 6, 6]) / gm * 100
    add(
        "survey",
        "GM 1 sigma at OIM (LinCov true)",
        gm_s,
        "%",
        25.0,
        "matches (within 25 %)" if gm_s <= 25 else _verdict(gm_s, 25.0, "below"),
        f"formal {np.sqrt(lc.formal[k_s, 6, 6]) / gm * 100:.2f} %; 60 s Doppler through the flyby"
        if setup.doppler_interval_s == 60
        else "",
    )
    gm_e = np.sqrt(lc.true[k_e, 6, 6]) / gm * 100
    add(
        "stable orbit",
        "GM 1 sigma after 7 days (LinCov true)",
        gm_e,
        "%",
        0.2,
        "matches (below 0.2 %)" if gm_e < 0.2 else f"differs: {gm_e:.3g} % not below 0.2 %",
    )
    orbit = hist[hist.phase == "orbit"]
    pos_o = float(orbit[orbit.t_days >= 45.5].position_rss_true_m.max())
    add(
        "stable orbit",
        "largest position RSS 1 sigma from OIM + 12 h (LinCov true)",
        pos_o,
        "m",
        1.0,
        "matches (metre level)" if 0.1 <= pos_o <= 10 else _verdict(pos_o, 1.0, tol=0.9),
        f"the paper says 'meter-level' (1 m taken as its value); at OIM "
        f"{float(orbit.position_rss_true_m.iloc[0]):.1f} m, FBM 2's execution error over 2 h",
    )
    late = orbit[orbit.t_days > 46.0]
    comp = late[["sigma_v_true_m", "sigma_n_true_m", "sigma_b_true_m"]].mean()
    big = comp.idxmax().split("_")[1].upper()
    add(
        "stable orbit",
        "largest VNB component (mean sigma, days 46-52)",
        float(comp.max()),
        "m",
        np.nan,
        "matches (V)" if big == "V" else f"differs: {big} is largest, not V",
        f"V {comp.iloc[0]:.3g}, N {comp.iloc[1]:.3g}, B {comp.iloc[2]:.3g} m",
    )
    sched = sweep[sweep.sweep == "DSN schedule"].set_index("schedule")
    ratio = float(
        sched.mean_position_rss_days4to7_m.iloc[0] / sched.mean_position_rss_days4to7_m.iloc[1]
    )
    add(
        "stable orbit",
        "reduced DSN after day 3: mean position sigma, reduced / continuous",
        ratio,
        "-",
        np.nan,
        "matches (an increase)" if ratio > 1.0 else "differs: no increase",
    )
    v_orbit = orbit[orbit.t_days > 45.25]
    share = {p: float(v_orbit[f"position_var_{p}_m2"].mean()) for p in
             ("apriori", "measurement", "process", "maneuver")}  # fmt: skip
    appr = hist[(hist.phase == "approach") & (hist.t_days > 40)]
    dom_a = max(("apriori", "measurement", "process", "maneuver"),
                key=lambda p: float(appr[f"position_var_{p}_m2"].iloc[-1]))  # fmt: skip
    add(
        "lincov",
        "dominant partition at the end of the approach",
        np.nan,
        "-",
        np.nan,
        "matches (measurement)" if dom_a == "measurement" else f"differs: {dom_a}",
    )
    surv = hist[(hist.phase == "survey") & (hist.t_days > setup.events_days["fbm1"] + 0.02)]
    dom_s = max(("apriori", "measurement", "process", "maneuver"),
                key=lambda p: float(surv[f"position_var_{p}_m2"].mean()))  # fmt: skip
    add(
        "lincov",
        "dominant partition in the survey (mean)",
        np.nan,
        "-",
        np.nan,
        "matches (measurement)" if dom_s == "measurement" else f"differs: {dom_s}",
    )
    man_oim = hist[(hist.t_days >= 45.0) & (hist.t_days <= 45.5)]
    m1 = float(man_oim.position_var_maneuver_m2.iloc[1]) / float(
        man_oim.position_var_maneuver_m2.max()
    )
    m6 = float(man_oim.position_var_maneuver_m2.iloc[-1]) / float(
        man_oim.position_var_maneuver_m2.max()
    )
    add(
        "lincov",
        "manoeuvre partition 12 h after OIM / its peak in the first 12 h",
        m6,
        "-",
        np.nan,
        "matches (dissipates within hours)" if m6 < 0.5 else "differs: persists",
        f"1 h after OIM: {m1:.2f}; our manoeuvre partition also carries FBM 1-2 (share in "
        f"orbit {share['maneuver'] / sum(share.values()):.1%})",
    )
    a, af = c["arc"], c["arc_formal"]
    kk = len(a.epochs) - 1
    mvnb = vnb_matrix(a.states[kk])[0]
    fp = float(mvnb @ af.partitions["process"][kk, :3, :3] @ mvnb)
    tp = float(mvnb @ c["arc_true"].partitions["process"][kk, :3, :3] @ mvnb)
    add(
        "lincov",
        "process-noise variance along V at the end, formal / true",
        fp / tp,
        "-",
        np.nan,
        "matches (formal larger)" if fp > tp else "differs: formal not larger",
        "filter q 10x the truth's",
    )
    orbit_mc = mc[mc.phase == "orbit"]
    nees = float(orbit_mc.mc_mean_nees.mean())
    exp_n = float(orbit_mc.lincov_expected_nees.mean())
    add(
        "monte carlo",
        "mean NEES in orbit, members / LinCov tr(P_f^-1 P_t)",
        nees / exp_n,
        "-",
        np.nan,
        "matches (LinCov predicts it)" if 0.5 < nees / exp_n < 2.0 else "differs",
        f"{len(c['runs'])} members; NEES {nees:.2f} vs expected {exp_n:.2f} (8 for a "
        "filter tuned to the truth)",
    )
    rms = np.sqrt(np.mean(orbit_mc[["mc_rms_v_m", "mc_rms_n_m", "mc_rms_b_m"]] ** 2).sum())
    lin = np.sqrt(
        np.mean(orbit_mc[["lincov_true_v_m", "lincov_true_n_m", "lincov_true_b_m"]] ** 2).sum()
    )
    add(
        "monte carlo",
        "RMS position error in orbit, members / LinCov true",
        rms / lin,
        "-",
        np.nan,
        "matches" if 0.5 < rms / lin < 2.0 else "differs",
    )
    end = bounds[(bounds.epoch == "end of stable orbit") & (bounds.state == "position_rss")]
    e = end.iloc[0]
    add(
        "monte carlo",
        "position RSS at the end of the stable orbit, members / LinCov true",
        e.mc_over_lincov_true,
        "-",
        np.nan,
        "matches (in the members' 95 % band)"
        if e.mc_band_lo <= e.mc_over_lincov_true <= e.mc_band_hi
        else "differs: outside the members' 95 % band",
        f"sqrt(mean |e|^2) {e.mc_rms_error:.3g} m vs sqrt(tr P) {e.lincov_true_sigma:.3g} m "
        f"(frame-free); band {e.mc_band_lo:.2f}-{e.mc_band_hi:.2f} for {len(c['runs'])} members",
    )
    opt = nis.set_index("measurement").loc["optical"]
    add(
        "monte carlo",
        "optical mean NIS, members / LinCov tr(S_f^-1 S_t)",
        opt.mean_nis / opt.lincov_expected_nis,
        "-",
        np.nan,
        "matches (in LinCov's 95 % band)"
        if opt.band_lo <= opt.mean_nis <= opt.band_hi
        else "differs: outside LinCov's 95 % band",
        f"{opt.n_data} images; mean NIS {opt.mean_nis:.2f} vs LinCov {opt.lincov_expected_nis:.2f} "
        f"(band {opt.band_lo:.2f}-{opt.band_hi:.2f}; 2 for a filter tuned to the truth)",
    )
    fb = man.set_index("maneuver")
    for name in ("FBM2", "OIM"):
        add(
            "maneuvers",
            f"{name} delta-v",
            fb.dv_m_s[name],
            "m/s",
            fb.paper_value[name],
            fb.verdict[name],
        )
    add(
        "survey",
        "survey duration FBM 1 to OIM",
        (setup.event_s("oim") - setup.event_s("fbm1")) / 3600.0,
        "h",
        24.0,
        "paper wrong: Table 3's dates give 10 h, the text 'about one day'",
    )
    return pd.DataFrame(rows)  # fmt: skip


def _figures(c, out: Path) -> list[str]:
    tr, lc, setup, ens, arc = c["tr"], c["lc"], c["setup"], c["ens"], c["arc"]
    files = []
    var = {p: v[:, :3].sum(axis=1) for p, v in lc.variances().items()}
    total = np.trace(lc.true[:, :3, :3], axis1=1, axis2=2)
    windows = [(0.0, setup.event_s("fbm1")), (setup.event_s("fbm1") - 3600, setup.event_s("oim")),
               (setup.event_s("oim"), tr.epochs[-1])]  # fmt: skip
    files.append(fig.partitions_figure(out / "seed001_fig5_7_10_partitions.png", tr.epochs, var,
                                       total, windows, ["approach (Fig. 5)", "survey (Fig. 7)",
                                                        "stable orbit (Fig. 10)"]))  # fmt: skip
    errs = np.stack([r.error for r in c["runs"]])
    at = np.searchsorted(arc.epochs, ens.t_s)
    vnb = _member_vnb(c)
    lin_vnb = vnb_sigma(arc.states[at], c["arc_true"].true[at])
    orbit = ens.t_s >= setup.event_s("oim")
    files.append(fig.monte_carlo_figure(out / "seed001_fig9_orbit_vnb.png", ens.t_s[orbit],
                                        vnb[:, orbit], lin_vnb[orbit], ("V", "N", "B"),
                                        "stable orbit, Monte Carlo (Fig. 9)"))  # fmt: skip
    survey = ~orbit
    sig_xyz = np.sqrt(np.diagonal(c["arc_true"].true[at][:, :3, :3], axis1=1, axis2=2))
    files.append(fig.monte_carlo_figure(out / "seed001_fig6_survey_xyz.png", ens.t_s[survey],
                                        errs[:, survey, :3], sig_xyz[survey], ("x", "y", "z"),
                                        "survey, Monte Carlo (Fig. 6)"))  # fmt: skip
    gm = setup.gm_m3_s2
    keep = tr.epochs >= setup.event_s("fbm1") - 3600
    files.append(fig.gm_figure(out / "seed001_fig8_gm.png", tr.epochs[keep],
                               100 * np.sqrt(lc.formal[keep, 6, 6]) / gm,
                               100 * np.sqrt(lc.true[keep, 6, 6]) / gm, ens.t_s,
                               100 * errs[:, :, 6] / gm, 25.0))  # fmt: skip
    a, af, at_ = arc, c["arc_formal"], c["arc_true"]
    o = a.epochs >= setup.event_s("oim")
    vv = np.array([vnb_matrix(s)[0] for s in a.states[o]])

    def along(cov):
        return np.einsum("ki,kij,kj->k", vv, cov[o][:, :3, :3], vv)

    files.append(fig.formal_true_figure(out / "seed001_fig10_formal_true_v.png", a.epochs[o],
                                        along(af.partitions["process"]),
                                        along(at_.partitions["process"]), along(at_.formal),
                                        along(at_.true)))  # fmt: skip
    return [Path(f).name for f in files]


def _readme(c, tables, figures, timings, quick) -> str:
    tr = c["tr"]
    counts = tr.counts()
    lines = ["## Seed 001: the Nereus navigation strategy (Getzandanner)", ""]
    if quick:
        lines += ["*Quick mode (a reduced run for tests): Doppler every 600 s, "
                  f"{len(c['runs'])} members, three sweep points.*", ""]  # fmt: skip
    lines += [
        "Linear covariance analysis from optical acquisition to the end of the week in orbit "
        "(one run, the partitions of the true covariance), a Monte Carlo of the survey and "
        f"stable orbit ({len(c['runs'])} members, EKF) beside it, and the Cramér-Rao bound of "
        "the same data. State x = [r, v, GM, Cr] relative to Nereus, J2000 ecliptic axes.",
        "",
        f"Data on the reference: {counts['dsn_range']} ranges, {counts['dsn_doppler']} "
        f"Doppler, {counts['ddor']} DDOR, {counts['optical']} images "
        f"({tr.n_dropped} scheduled DSN epochs with no station above the mask).",
        "",
        "### Choices the paper leaves open",
        "",
        "| choice | ours |",
        "|:--|:--|",
        *[f"| {a} | {b} |" for a, b in CHOICES],
        "",
        "### Headline numbers (`seed001_headlines.csv`)",
        "",
        markdown(tables["seed001_headlines"]),
        "",
        "### Manoeuvres, Table 3 (`seed001_maneuvers.csv`)",
        "",
        markdown(tables["seed001_maneuvers"]),
        "",
        "### Bounds beside the estimates (`seed001_bounds.csv`)",
        "",
        "The Cramér-Rao bound uses the filter's partials on the reference with no process "
        "noise and no execution errors, so every filter's sigma must lie above it; "
        "`kf_matched_q_sigma` is the Kalman filter given the truth's q (from FBM 1), the "
        "tighter bound of the stochastic problem. GM and Cr only:",
        "",
        markdown(tables["seed001_bounds"][tables["seed001_bounds"].state.isin(["gm", "cr"])]),
        "",
        "The members beside LinCov at the end of the stable orbit, like for like only: each "
        "member's truth drifts along the 500 m orbit away from the reference (1 mm/s "
        "execution errors change the period by ~5 %), so its error in the inertial x .. vz "
        "is at another phase of the orbit than LinCov's covariance, which is the reference's; "
        "those rows carry no member RMS. Compared instead: the position and velocity RSS, "
        "sqrt(mean |e|^2) over the members against sqrt(tr P) (frame-free), and the position "
        "along each member's own V, N, B against LinCov's along the reference's (like for "
        "like as far as the orbit's geometry is the same at every phase). "
        "`mc_band_lo`-`mc_band_hi` is the 95 % band of the ratio for "
        f"{len(c['runs'])} members (N (RMS / sigma)^2 ~ chi2(N) for one component; for an "
        "RSS a scaled chi-square of N (tr P)^2 / tr P^2 degrees of freedom):",
        "",
        markdown(_bounds_mc_rows(tables["seed001_bounds"])),
        "",
        "### Innovations (`seed001_nis.csv`)",
        "",
        "Mean NIS per measurement kind over the members' data. A filter tuned to the truth "
        "has mean NIS m, the datum's dimension (`tuned_filter_nis`: 1, an image 2). This "
        "filter's process noise is 10x the truth's (Fig. 10): it expects larger errors than it "
        "has, and LinCov predicts E[NIS] = tr(S_f^-1 S_t) per datum, S_f = H P_f H^T + R and "
        "S_t = H P_t H^T + R from its formal and true covariances before the datum "
        "(`lincov_expected_nis`, the data taken one at a time as the members take them). The "
        "band is the 95 % band of the members' mean: their NIS sum matched to a scaled "
        "chi-square with LinCov's variance of it (the mistuned filter's innovations are "
        "correlated in time; `band_dof` degrees of freedom, n_data m for the tuned filter). "
        "The verdict is against LinCov's expectation, not m. LinCov's is the reference's "
        "geometry: the DSN data's (the members' filter uses the reference's partials) is "
        "like for like; an image is taken where each member's truth is, at its own phase "
        "of the orbit.",
        "",
        markdown(tables["seed001_nis"]),
        "",
        "### Sensitivity (`seed001_sweep.csv`)",
        "",
        markdown(tables["seed001_sweep"]),
        "",
        "Also written: `seed001_lincov.csv` (hourly LinCov history with the partitions), "
        "`seed001_montecarlo.csv` (members beside LinCov, NEES against its LinCov "
        "expectation and band).",
        "",
        f"Monte Carlo members left out (diverged): {len(c['diverged'])} of {c['n_members']}"
        + "".join(f"; seed {s}: {m}" for s, m in c["diverged"])
        + ".",
        "",
        "Figures: " + ", ".join(f"![{f}]({f})" for f in figures),
        "",
        "Left out: the approach as a Monte Carlo (LinCov only: a 30 m/s a priori over the 29 "
        "days before TCM 1 spreads the truths over ~1e5 km, where the DSN models need their "
        "full light-time solution at every filter update, ~10 ms, or TCM guidance); Nereus' "
        "ellipsoidal shape (the filter estimates GM only); media, clocks and ephemeris errors "
        "(the paper's future work).",
        "",
        "Wall time: " + ", ".join(f"{k} {v:.1f} s" for k, v in timings.items()),
        "",
    ]
    return "\n".join(lines)


__all__ = ["Q_SWEEP", "run_seed001"]
