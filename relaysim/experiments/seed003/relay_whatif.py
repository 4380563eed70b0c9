"""What-if: which loss would bring our relay rates down to the paper's?

Seed 003's effective rates (Tables 4-9) sit a few per cent below link x min(p_i, p_j)
in every entry, ours reach it. Two plausible causes, each fitted per scenario to the
paper's mean ratio rate / (link x min p) (its own rates over its own Table 2 p):

- a link acquisition time t_acq: each window carries data only from t_acq after it
  opens (:func:`relaysim.network.contacts.acquire_windows`), on both hops; the exact
  one-orbiter min-plus relay (as in the run, same light times) is recomputed and the
  mean ratio solved for t_acq by Brent's method;
- a packet overhead η: every delivered bit costs 1/(1 - η) link bits, so the ratio
  scales by (1 - η) and η = 1 - paper / ours.

Then one value of each for all scenarios (least squares over the scenario ratios): if
one t_acq or one η fits every scenario to the paper's spread, it is a candidate cause.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.optimize import brentq, minimize_scalar

from relaysim.network.contacts import acquire_windows
from relaysim.network.relay import min_plus_delivered_bits
from relaysim.physics.constants import C_M_S


class _Scenario:
    """One scenario's windows, light times and pairs, from its run tables."""

    def __init__(self, tables: dict[str, pd.DataFrame], net: pd.DataFrame):
        c = tables["contacts"]
        self.windows = {
            p: g[["start_s", "end_s"]].to_numpy(dtype=float) for p, g in c.groupby("probe")
        }
        vis = tables["visibility"].set_index("probe")
        self.owlt = {p: float(vis.mean_range_visible_m.get(p, 0.0)) / C_M_S for p in vis.index}
        self.owlt = {p: v if v == v else 0.0 for p, v in self.owlt.items()}  # NaN: no window
        self.pairs = list(zip(net.src, net.dst, strict=True))
        self.link_bps = float(net.link_rate_bps.iloc[0])
        self.duration_s = float(tables["orbit"].end_s.min())  # as the run's network stage
        self.min_p_bps = net.approx_min_p_rate_bps.to_numpy(dtype=float)
        self.mean_window_s = float(c.duration_s.mean())

    def mean_ratio(self, t_acq_s: float) -> float:
        """Mean over pairs of rate(t_acq) / (link x min p) (p of the unshortened windows)."""
        empty = np.zeros((0, 2))
        w = {p: acquire_windows(x, t_acq_s) for p, x in self.windows.items()}
        bits = [
            min_plus_delivered_bits(
                w.get(i, empty),
                w.get(j, empty),
                self.link_bps,
                self.duration_s,
                self.owlt.get(i, 0.0),
                self.owlt.get(j, 0.0),
            )
            for i, j in self.pairs
        ]
        return float(np.mean(np.array(bits) / self.duration_s / self.min_p_bps))


def _fit_t_acq(sc: _Scenario, target: float, xtol_s: float) -> float:
    f0 = sc.mean_ratio(0.0) - target
    if f0 <= 0.0:
        return 0.0  # already at or below the paper: no acquisition time needed
    hi = sc.mean_window_s / 4.0
    while sc.mean_ratio(hi) - target > 0.0 and hi < sc.mean_window_s:
        hi *= 2.0
    return float(brentq(lambda t: sc.mean_ratio(t) - target, 0.0, hi, xtol=xtol_s))


def relay_loss_whatif(
    runs: dict[str, dict[str, pd.DataFrame]], networking_rates: pd.DataFrame, xtol_s: float = 0.1
) -> pd.DataFrame:
    """The per-scenario and the one-value fits of t_acq and η (see the module docstring).

    Parameters
    ----------
    runs : dict of str to dict of str to pandas.DataFrame
        Scenario name -> its run's tables ("contacts", "visibility", "orbit"); a scenario
        without contacts is left out.
    networking_rates : pandas.DataFrame
        The reproduce table (scenario, src, dst, link_rate_bps, delivered_bits,
        effective_rate_bps, approx_min_p_rate_bps, paper_value, paper_link_x_min_p_bps).
    xtol_s : float, default 0.1
        Tolerance of the t_acq fits [s].

    Returns
    -------
    pandas.DataFrame
        One row per scenario: mean_window_s, ours_ratio, paper_ratio, t_acq_fit_s,
        t_acq_fit_over_mean_window, overhead_fit; the one-value fits common_t_acq_s,
        ratio_at_common_t_acq, common_overhead, ratio_at_common_overhead. Empty if no
        scenario has contacts.
    """
    scen, rows = {}, []
    for name, net in networking_rates.groupby("scenario", sort=False):
        if name not in runs or "contacts" not in runs[name]:
            continue
        sc = scen[name] = _Scenario(runs[name], net)
        paper = float(np.mean(net.paper_value / net.paper_link_x_min_p_bps))
        ours = sc.mean_ratio(0.0)
        t_fit = _fit_t_acq(sc, paper, xtol_s)
        rows.append(
            {
                "scenario": name,
                "mean_window_s": sc.mean_window_s,
                "ours_ratio": ours,
                "paper_ratio": paper,
                "t_acq_fit_s": t_fit,
                "t_acq_fit_over_mean_window": t_fit / sc.mean_window_s,
                "overhead_fit": 1.0 - paper / ours,
            }
        )
    out = pd.DataFrame(rows)
    if out.empty:
        return out
    o, p = out.ours_ratio.to_numpy(), out.paper_ratio.to_numpy()

    def sse(t):
        return sum((scen[n].mean_ratio(t) - pp) ** 2 for n, pp in zip(out.scenario, p, strict=True))

    best = minimize_scalar(
        sse, bounds=(0.0, float(out.t_acq_fit_s.max())), method="bounded", options={"xatol": xtol_s}
    )
    out["common_t_acq_s"] = float(best.x)
    out["ratio_at_common_t_acq"] = [scen[n].mean_ratio(float(best.x)) for n in out.scenario]
    keep = float(o @ p / (o @ o))  # least squares of (1 - eta) o = p
    out["common_overhead"] = 1.0 - keep
    out["ratio_at_common_overhead"] = keep * o
    return out


__all__ = ["relay_loss_whatif"]
