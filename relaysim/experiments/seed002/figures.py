"""Seed 002's figures from its tables (matplotlib's Agg canvas; nothing is shown).

Each plot function takes its table(s) and ``ax=None`` (or a Figure for multi-panel
plots) and draws like the paper's figure: mu's relative error against time per radius
(Figs 3-4, with a panel of the final error against radius marking the spheres of
influence), the two filters' mu error with their 3 sigma (Fig. 5), C̄20's error against
radius (the sweep), coefficient errors by degree n and signed order ±m (Figs 6-7: S̄nm
at -m), and the state errors with 3 sigma (Fig. 8).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure


def _figure(size):
    return Figure(figsize=size, layout="constrained")


def plot_mu_figure(history, final, soi_km, paper_soi_km, force: str) -> Figure:
    """Figs 3-4: |mu error| vs time, unmodelled (a) and modelled (b), and vs radius (c).

    Parameters
    ----------
    history, final : pandas.DataFrame
        :func:`.tables.mu_history` and :func:`.tables.mu_final` of one figure's runs.
    soi_km, paper_soi_km : float
        Our and the paper's sphere of influence [km].
    force : str
        "sun" or "srp".

    Returns
    -------
    Figure
        Three panels.
    """
    fig = _figure((13.0, 4.2))
    axes = fig.subplots(1, 3)
    for ax, modelled in zip(axes[:2], (False, True), strict=True):
        sel = history[(history.filter_extras != "") == modelled]
        for r, g in sel.groupby("radius_km"):
            ax.semilogy(g.t_s / 86400.0, np.abs(g.mu_rel_error) * 100, label=f"{r:g} km")
        ax.set_xlabel("time [days]")
        ax.set_ylabel("|mu relative error| [%]")
        ax.set_title(
            f"({'b' if modelled else 'a'}) {force} {'modelled' if modelled else 'unmodelled'}"
        )
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    ax = axes[2]
    for modelled, style in ((False, "o-"), (True, "s--")):
        g = final[(final.filter_extras != "") == modelled].sort_values("radius_km")
        ax.loglog(g.radius_km, np.abs(g.mu_rel_error) * 100, style,
                  label=f"{force} {'modelled' if modelled else 'unmodelled'}")  # fmt: skip
    g = final.sort_values("radius_km").drop_duplicates("radius_km")
    ax.loglog(g.radius_km, g.crlb_apriori_rel * 100, ":", color="k", label="CRLB")
    ax.axvline(soi_km, color="tab:red", lw=1, label=f"SOI {soi_km:.1f} km (ours)")
    ax.axvline(paper_soi_km, color="tab:gray", lw=1, ls="--",
               label=f"SOI {paper_soi_km:.1f} km (paper)")  # fmt: skip
    ax.set_xlabel("orbit radius [km]")
    ax.set_ylabel("final |mu relative error| [%]")
    ax.set_title("(c) at the end of the arc")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    return fig


def plot_trade(history) -> Figure:
    """Fig. 5: mu's relative error of the EKF and the UKF with their 3 sigma.

    Parameters
    ----------
    history : pandas.DataFrame
        The trade's history (filter, t_s, mu_rel_error, mu_rel_sigma).

    Returns
    -------
    Figure
        One panel.
    """
    fig = _figure((7.0, 4.2))
    ax = fig.subplots()
    for name, g in history.groupby("filter"):
        (line,) = ax.plot(g.t_s, g.mu_rel_error * 100, label=name.upper())
        ax.plot(g.t_s, 3 * g.mu_rel_sigma * 100, ls=":", color=line.get_color())
        ax.plot(g.t_s, -3 * g.mu_rel_sigma * 100, ls=":", color=line.get_color())
    ax.set_ylim(-1.0, 1.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("mu relative error [%] (dotted: 3 sigma)")
    ax.set_title("EKF (inertial) vs UKF (rotating), 100 km equatorial")
    ax.legend()
    ax.grid(True, alpha=0.3)
    return fig


def plot_c20(c20) -> Figure:
    """C̄20 alone: final relative error against radius, with the bound and the bias.

    Parameters
    ----------
    c20 : pandas.DataFrame
        The C̄20 sweep's coefficient rows.

    Returns
    -------
    Figure
        One panel.
    """
    fig = _figure((7.0, 4.2))
    ax = fig.subplots()
    g = c20.sort_values("radius_km")
    t = np.abs(g.true_value)
    ax.semilogy(g.radius_km, np.abs(g.rel_error) * 100, "o-", label="UKF error")
    ax.semilogy(g.radius_km, g.crlb_apriori / t * 100, ":", label="CRLB")
    ax.semilogy(g.radius_km, np.abs(g.bias_truncation) / t * 100, "--",
                label="linear bias of the unmodelled field")  # fmt: skip
    ax.axvline(45.0, color="tab:gray", lw=1, ls="--", label="paper's best, 45 km (6 %)")
    ax.set_xlabel("orbit radius [km]")
    ax.set_ylabel("|C20 relative error| [%]")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    return fig


def plot_coefficients(coef, runs, titles) -> Figure:
    """Figs 6-7: |relative error| of every coefficient by degree n and signed order ±m.

    Parameters
    ----------
    coef : pandas.DataFrame
        Coefficient rows (run, n, m, rel_error).
    runs : sequence of str
        The runs, one panel each.
    titles : sequence of str
        Panel titles.

    Returns
    -------
    Figure
        One heat map per run (colour: log10 |relative error|, S̄nm at -m).
    """
    fig = _figure((4.6 * len(runs), 4.0))
    axes = np.atleast_1d(fig.subplots(1, len(runs)))
    top = int(coef.n.max())
    for ax, run, title in zip(axes, runs, titles, strict=True):
        grid = np.full((top + 1, 2 * top + 1), np.nan)
        g = coef[coef.run == run]
        grid[g.n.to_numpy(), g.m.to_numpy() + top] = np.log10(np.abs(g.rel_error.to_numpy()))
        im = ax.imshow(grid, origin="lower", cmap="viridis", vmin=-3, vmax=1, aspect="auto",
                       extent=(-top - 0.5, top + 0.5, -0.5, top + 0.5))  # fmt: skip
        ax.set_ylim(1.5, top + 0.5)
        ax.set_xticks(range(-top, top + 1))  # one tick per order (integers)
        ax.set_yticks(range(2, top + 1))
        ax.tick_params(labelsize=7)
        ax.set_xlabel("order m (negative: S)")
        ax.set_ylabel("degree n")
        ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=list(axes), label="log10 |relative error|")
    return fig


def plot_state_errors(states) -> Figure:
    """Fig. 8: position and velocity errors per axis with the filter's 3 sigma.

    Parameters
    ----------
    states : pandas.DataFrame
        :func:`.tables.state_history`.

    Returns
    -------
    Figure
        Two rows of three panels.
    """
    fig = _figure((12.0, 5.5))
    axes = fig.subplots(2, 3, sharex=True)
    days = states.t_s / 86400.0
    for k, name in enumerate(("x", "y", "z", "vx", "vy", "vz")):
        ax = axes[k // 3, k % 3]
        ax.plot(days, states[f"{name}_error"], lw=0.8)
        ax.plot(days, states[f"{name}_3sigma"], "k:", lw=0.8)
        ax.plot(days, -states[f"{name}_3sigma"], "k:", lw=0.8)
        ax.set_title(f"{name} error [{'m' if k < 3 else 'm/s'}]", fontsize=9)
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time [days]")
    return fig


def save_figures(tables: dict, out_dir: Path) -> list[str]:
    """Draw every figure from the tables and save it as PNG in ``out_dir``.

    Parameters
    ----------
    tables : dict of str to pandas.DataFrame
        The seed 002 tables.
    out_dir : pathlib.Path
        Directory.

    Returns
    -------
    list of str
        The file names written.
    """
    sun = tables["sun_numbers"].iloc[0]
    soi, paper = sun.soi_m / 1e3, sun.paper_soi_m / 1e3
    final = tables["fig3_fig4_mu_final"]
    figs = {
        "seed002_fig3_mu_sun.png": plot_mu_figure(
            tables["fig3_mu_history"], final[final.run.str.startswith("fig3")], soi, paper, "sun"
        ),
        "seed002_fig4_mu_srp.png": plot_mu_figure(
            tables["fig4_mu_history"], final[final.run.str.startswith("fig4")], soi, paper, "srp"
        ),
        "seed002_fig5_filter_trade.png": plot_trade(tables["fig5_trade_history"]),
        "seed002_c20_vs_radius.png": plot_c20(tables["c20_vs_radius"]),
        "seed002_fig8_state_errors.png": plot_state_errors(tables["fig8_state_errors"]),
    }
    c6 = tables["fig6_coefficients"]
    runs6 = list(dict.fromkeys(c6.run))
    figs["seed002_fig6_coefficients_sigma.png"] = plot_coefficients(
        c6, runs6, [f"sigma_p = {c6[c6.run == r].sigma_1hz_m.iloc[0]:g} m, 45 km" for r in runs6]
    )
    c7 = tables["fig7_coefficients"]
    runs7 = list(dict.fromkeys(c7.run))
    figs["seed002_fig7_coefficients_radius.png"] = plot_coefficients(
        c7, runs7, [f"{c7[c7.run == r].radius_km.iloc[0]:g} km, "
                    f"{c7[c7.run == r].at_s.iloc[0] / 86400:g} days" for r in runs7]
    )  # fmt: skip
    for name, fig in figs.items():
        fig.savefig(Path(out_dir) / name, dpi=110)
    return list(figs)


__all__ = ["plot_c20", "plot_coefficients", "plot_mu_figure", "plot_state_errors",
           "plot_trade", "save_figures"]  # fmt: skip
