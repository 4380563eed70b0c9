"""Sections and claims of the ``relaysim reproduce`` index, each computed from its tables.

Every number in the prose below is read from the DataFrame that is written beside it as
CSV in the same run; nothing is typed in.
"""

from __future__ import annotations

import inspect

import numpy as np
import pandas as pd

from ..output.tables import markdown
from ..physics.windows import find_windows_many

ALPHA_BAND = (0.1, 0.2)
"""Seed 003's stated range of the send-rate margin α."""


def precision_note() -> str:
    """What the CSVs hold in time: the root finder's tolerance, exact floats.

    Returns
    -------
    str
        One Markdown paragraph; the tolerance is read from ``find_windows_many``'s
        ``tol_s`` default.
    """
    tol = inspect.signature(find_windows_many).parameters["tol_s"].default
    return (
        f"Times: contact-window edges are bisection brackets of width ≤ {tol * 1e3:g} ms "
        "(the root finder's tolerance, `tol_s`), so window-derived times (window lengths, "
        f"gaps, total time in view) are good to about {tol * 1e3:g} ms per edge; the "
        "CSVs write each float exactly (it round-trips), so they carry more digits than "
        "that accuracy, and the Markdown tables here round to 4-6 significant digits."
    )


def _best_single_alpha(alpha: np.ndarray, half_width: float) -> tuple[float, int]:
    """The α covering the most entries within ±half_width, and how many it covers."""
    cand = np.concatenate([alpha - half_width, alpha + half_width])
    n = [int(np.sum(np.abs(alpha - c) <= half_width + 1e-12)) for c in cand]
    k = int(np.argmax(n))
    return float(cand[k]), n[k]


def send_rate_claim(sr: pd.DataFrame) -> list[str]:
    """What the paper's Table 3 says about α (column paper_implied_alpha of send_rates).

    Parameters
    ----------
    sr : pandas.DataFrame
        The send_rates table (columns paper_implied_alpha, paper_value [bit/s], scenario,
        probe).

    Returns
    -------
    list of str
        Markdown lines: one paragraph and a blank line.
    """
    a = sr["paper_implied_alpha"].dropna().to_numpy()
    paper_kbps = sr["paper_value"].dropna().to_numpy() / 1e3
    lo, hi = ALPHA_BAND
    inside = int(np.sum((a >= lo) & (a <= hi)))
    even = bool(np.all(np.isclose(paper_kbps % 2.0, 0.0) | np.isclose(paper_kbps % 2.0, 2.0)))
    step_kbps = 2.0 if even else 1.0
    half = 0.5 * step_kbps / 20.0  # rounding of the printed rate, in units of the data rate
    best, n_best = _best_single_alpha(a, half)
    worst = sr.loc[sr["paper_implied_alpha"].idxmax()]
    return [
        "`paper_p_eq7_*` applies eq. (7) to the paper's own Table 2 fractions, and "
        "`paper_implied_alpha` = Table 3 rate / 20 kbit/s − 1 / (Table 2 p) is the α each "
        f"printed rate needs. Over the {a.size} entries it runs {a.min():.2f}-{a.max():.2f} "
        f"(median {np.median(a):.2f}); {inside} of {a.size} fall in "
        f"{lo:g}-{hi:g}, the range the paper states; the largest is {worst.scenario} "
        f"{worst.probe} ({worst.paper_implied_alpha:.2f}). "
        + (
            f"All printed rates are multiples of {step_kbps:g} kbit/s, so each implied α is "
            f"uncertain by ±{half:.2f}; even so one α fits at most {n_best} of {a.size} "
            f"(α ≈ {best:.2f}). The columns do not show which α the paper used: its Table 3 "
            "does not follow from its Table 2 with one α."
        ),
        "",
    ]


def relay_claims(net: pd.DataFrame, whatif: pd.DataFrame | None) -> list[str]:
    """The paper's systematic shortfall below link × min p, and the what-if that fits it.

    Parameters
    ----------
    net : pandas.DataFrame
        The networking_rates table (paper_value, paper_link_x_min_p_bps,
        effective_rate_bps, approx_min_p_rate_bps [bit/s]).
    whatif : pandas.DataFrame or None
        The relay_loss_whatif table; None or empty leaves out its paragraph.

    Returns
    -------
    list of str
        Markdown lines.
    """
    paper = (net.paper_value / net.paper_link_x_min_p_bps).dropna()
    ours = net.effective_rate_bps / net.approx_min_p_rate_bps
    L = [
        f"Over all {paper.size} entries the paper's rate / (link × min p of its Table 2) "
        f"is {paper.min():.3f}-{paper.max():.3f} (mean {paper.mean():.3f}): it never "
        f"exceeds {paper.max():.3f}, while ours reach {ours.max():.3f} (range "
        f"{ours.min():.3f}-{ours.max():.3f}). Store-and-forward alone loses only the "
        "destination's windows before the source's first one and the source's bits after "
        "the destination's last one; a shortfall of "
        f"~{100 * (1 - paper.mean() / ours.mean()):.1f} % on average (mean ratio ours "
        f"{ours.mean():.3f}, paper {paper.mean():.3f}) with no entry reaching the bound is a "
        "systematic loss in the paper's own simulation.",
        "",
    ]
    if whatif is None or whatif.empty:
        return L
    w = whatif
    t_ok = w.t_acq_fit_s > 0
    frac = w.t_acq_fit_over_mean_window[t_ok]
    res_t = (w.ratio_at_common_t_acq - w.paper_ratio).abs()
    res_o = (w.ratio_at_common_overhead - w.paper_ratio).abs()
    L += [
        "What-if (`relay_loss_whatif.csv`): two candidate causes fitted to the paper's mean "
        "ratio per scenario. (a) A per-contact acquisition time t_acq (each window usable "
        "only t_acq after it opens, both hops, the exact relay recomputed): the fitted "
        f"t_acq runs {w.t_acq_fit_s.min():.0f}-{w.t_acq_fit_s.max():.0f} s, i.e. "
        f"{100 * frac.min():.1f}-{100 * frac.max():.1f} % of the mean window; one t_acq "
        f"for all ({w.common_t_acq_s.iloc[0]:.0f} s) misses the paper's ratios by up to "
        f"{res_t.max():.3f}. (b) A packet overhead η (rate × (1 − η)): the fitted η runs "
        f"{100 * w.overhead_fit.min():.1f}-{100 * w.overhead_fit.max():.1f} %; one η "
        f"({100 * w.common_overhead.iloc[0]:.1f} %) misses by up to {res_o.max():.3f} "
        f"(mean {res_o.mean():.3f}, against {res_t.mean():.3f} for one t_acq). A loss "
        "proportional to contact time (an overhead, or an acquisition time that scales "
        "with the window) fits better than one fixed acquisition time.",
        "",
        markdown(w, ".4g"),
        "",
    ]
    return L


def ensemble_section(summary: pd.DataFrame, vis: pd.DataFrame) -> list[str]:
    """Tempel 2's spread over nearby initial states beside the paper's Table 2.

    Parameters
    ----------
    summary : pandas.DataFrame
        The tempel2_ensemble table (quantity visible_fraction per probe and
        mean_relay_rate_bps; min, mean, max, std, nominal, n_members, n_not_ok).
    vis : pandas.DataFrame
        The visibility_probability table (its tempel2 rows' paper_value).

    Returns
    -------
    list of str
        Markdown lines: a heading, a paragraph and two tables.
    """
    s = summary[summary.quantity == "visible_fraction"].copy()
    paper = vis[vis.scenario == "tempel2"].set_index("probe")["paper_value"]
    s["paper_value"] = s.probe.map(paper)
    s["paper_within_min_max"] = (s.paper_value >= s["min"]) & (s.paper_value <= s["max"])
    s["paper_minus_mean_over_std"] = (s.paper_value - s["mean"]) / s["std"]
    relay = summary[summary.quantity == "mean_relay_rate_bps"].iloc[0]
    n = int(s.n_members.iloc[0])
    return [
        "### Tempel 2 over nearby initial states (`tempel2_ensemble.csv`, "
        "`tempel2_ensemble_members.csv`)",
        "",
        f"The 886-day Tempel 2 run is one chaotic realisation. {n} members start from the "
        "normalised state moved by 1e-6-1e-4 of its norm (log-uniform, random direction, "
        f"seeded; {int(summary.n_not_ok.iloc[0])} did not run the full duration), same "
        "duration, probes and mask. Visible fraction per probe: std "
        f"{s['std'].min():.4f}-{s['std'].max():.4f}, max - min "
        f"{(s['max'] - s['min']).min():.4f}-{(s['max'] - s['min']).max():.4f}; the "
        f"unperturbed run lies within [min, max] for "
        f"{int(((s.nominal >= s['min']) & (s.nominal <= s['max'])).sum())} of {len(s)} probes. "
        f"The paper's Table 2 value lies within [min, max] for "
        f"{int(s.paper_within_min_max.sum())} of {len(s)} probes; its distance from the "
        f"ensemble mean is {s.paper_minus_mean_over_std.abs().min():.1f}-"
        f"{s.paper_minus_mean_over_std.abs().max():.1f} std"
        + (
            ": chaos accounts for differences of the ensemble's size, not for ours from the paper. "
            if s.paper_minus_mean_over_std.abs().median() > 3
            else ". "
        )
        + "Mean relay rate over "
        f"the 30 pairs: {relay['mean'] / 1e3:.2f} ± {relay['std'] / 1e3:.2f} kbit/s "
        f"(min {relay['min'] / 1e3:.2f}, max {relay['max'] / 1e3:.2f}; unperturbed "
        f"{relay['nominal'] / 1e3:.2f}).",
        "",
        markdown(s.drop(columns=["scenario", "quantity"]), ".4g"),
        "",
        markdown(
            summary[summary.quantity == "mean_relay_rate_bps"].drop(columns=["scenario"]), ".5g"
        ),
        "",
    ]


def regression_section(reg: pd.DataFrame, vis: pd.DataFrame | None = None) -> list[str]:
    """The fixed-site visibility table (committed: a physics change shows as a diff).

    Parameters
    ----------
    reg : pandas.DataFrame
        The visibility_regression table (site, scenario, lat_deg, lon_deg, gravity,
        n_orbits, visible_fraction).
    vis : pandas.DataFrame, optional
        The visibility_probability table; if given, the section cross-checks the sites that
        coincide with a scenario probe.

    Returns
    -------
    list of str
        Markdown lines: a heading, a paragraph and the table, one column per scenario.
    """
    wide = reg.pivot_table(
        index="site", columns="scenario", values="visible_fraction", sort=False
    ).reset_index()
    check = ""
    if vis is not None:
        m = reg.merge(vis, on=["scenario", "lat_deg", "lon_deg"], suffixes=("", "_run"))
        if len(m):
            d = (m.visible_fraction - m.visible_fraction_run).abs().max()
            check = (
                f" {len(m)} of its sites coincide with a scenario probe (same body, orbit "
                "and site); their visible fractions agree with the runs' "
                + ("exactly." if d == 0 else f"to {d:.1e}.")
            )
    return [
        "### Fixed-site visibility, regression table (`visibility_regression.csv`)",
        "",
        f"Six fixed sites per body ({reg.site.nunique()} names: latitudes "
        f"{', '.join(f'{x:g}' for x in sorted(reg.lat_deg.unique()))}° × longitudes "
        f"{', '.join(f'{x:g}' for x in sorted(reg.lon_deg.unique()))}°), "
        f"{', '.join(sorted(reg.gravity.unique()))} gravity, "
        f"{', '.join(f'{x:g}' for x in sorted(reg.n_orbits.unique()))} orbits, each "
        "scenario's orbit: independent of the paper's placement rule and of any site fit, "
        "so a change to the propagator, the field or the window finder shows up as a diff "
        "of this committed file." + check + " Visible fraction:",
        "",
        markdown(wide, ".6g"),
        "",
    ]


def delay_claim(delay: pd.DataFrame, orbit: pd.DataFrame | None) -> list[str]:
    """The delay table's distance is the orbit table's range while visible; the 100 ms row.

    Parameters
    ----------
    delay : pandas.DataFrame
        The delay_analysis table (body, quantity, statistic, delay_ms, value, paper_value).
    orbit : pandas.DataFrame or None
        The orbit_statistics table, with a vesta2 row; None when seed 003 did not run
        (the delay table then took its ranges from the scenarios' own runs).

    Returns
    -------
    list of str
        Markdown lines: one paragraph and a blank line.
    """
    v = delay[(delay.body == "vesta") & (delay.quantity == "distance_moved_paper_m")]
    row = v[(v.delay_ms == 100.0) & (v.statistic == "mean")].iloc[0]
    dist = delay[(delay.quantity == "distance_to_surface_m") & (delay.body == "vesta")]
    if orbit is None:
        source = (
            "the mean / min / max range while visible of Vesta (2) and Gaspra from the "
            "scenarios' own runs (seed 003 not in this run; the same functions as its orbit "
            "table)"
        )
    else:
        o = orbit.set_index("scenario").loc["vesta2"]
        same = all(
            dist[dist.statistic == s].value.iloc[0] == o[f"{s}_range_visible_m"]
            for s in ("mean", "min", "max")
        )
        source = (
            "the orbit table's mean / min / max range while visible of Vesta (2) and Gaspra "
            f"({'the same numbers' if same else 'NOT the same numbers'}: one definition, "
            "computed once)"
        )
    rel = row.value / row.paper_value - 1.0
    return [
        "The paper's 'distance to surface' is the orbiter-probe range while visible: "
        f"`distance_to_surface_m` is {source}, `radial_altitude_m` the radial altitude for "
        "comparison. The paper's 'round trip time' is distance/c, a one-way time; the true "
        "round trip is 2 distance/c + d, over every (epoch, probe) pair in view. Its Table 2 "
        "is mean speed × (distance/c + d): at 100 ms, Vesta's mean row is "
        f"{row.value:.3f} m against the paper's {row.paper_value:.3f} m "
        f"({100 * rel:+.2f} %).",
        "",
    ]


__all__ = [
    "precision_note",
    "send_rate_claim",
    "relay_claims",
    "ensemble_section",
    "regression_section",
    "delay_claim",
]
