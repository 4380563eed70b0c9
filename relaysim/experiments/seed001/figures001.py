"""Seed 001's figures (matplotlib, Agg), drawn like the paper's Figs. 4-10.

Each function takes the arrays it plots and a path, writes one PNG and returns its path;
times are days since optical acquisition, as in the paper.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

DAY = 86400.0
COLOURS = {"apriori": "tab:blue", "measurement": "tab:orange", "process": "tab:green",
           "maneuver": "tab:red"}  # fmt: skip


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _axes_in_days(ax, ylabel, xlabel=True, which="both"):
    """The axes' labels (time in days since acquisition) and grid."""
    if xlabel:
        ax.set_xlabel("days since optical acquisition")
    ax.set_ylabel(ylabel)
    ax.grid(True, which=which, alpha=0.3)


def _save(plt, fig, path, legend_ax):
    """The legend on ``legend_ax``; lay out, write the PNG, close; the path."""
    legend_ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def partitions_figure(path: Path, t_s, variances: dict, total, windows, titles) -> Path:
    """Figs. 5, 7, 10: the true position variance by source, one panel per phase.

    Parameters
    ----------
    path : pathlib.Path
        Output PNG.
    t_s : ndarray (K,)
        Epochs [s].
    variances : dict of str to ndarray (K,)
        Partition -> position variance (trace of the r block, or one component) [m^2].
    total : ndarray (K,)
        The true total [m^2].
    windows : sequence of (float, float)
        Each panel's time span [s].
    titles : sequence of str
        Each panel's title.

    Returns
    -------
    pathlib.Path
        The file.
    """
    plt = _plt()
    fig, axes = plt.subplots(1, len(windows), figsize=(5 * len(windows), 4))
    for ax, (a, b), title in zip(np.atleast_1d(axes), windows, titles, strict=True):
        keep = (t_s >= a) & (t_s <= b)
        for name, v in variances.items():
            ax.semilogy(t_s[keep] / DAY, np.maximum(v[keep], 1e-12), label=name,
                        color=COLOURS.get(name))  # fmt: skip
        ax.semilogy(t_s[keep] / DAY, total[keep], "k--", lw=1, label="total (true)")
        _axes_in_days(ax, "position variance [m$^2$]")
        ax.set_title(title)
    return _save(plt, fig, path, np.atleast_1d(axes)[0])


def monte_carlo_figure(path: Path, t_s, errors, sigma_lincov, labels, title) -> Path:
    """Figs. 4, 6, 9: member errors per component with the LinCov 3-sigma.

    Parameters
    ----------
    path : pathlib.Path
        Output PNG.
    t_s : ndarray (T,)
        Epochs [s].
    errors : ndarray (N, T, 3)
        Member errors [m].
    sigma_lincov : ndarray (T, 3)
        LinCov true sigma [m].
    labels : sequence of str
        The three components' names.
    title : str
        Figure title.

    Returns
    -------
    pathlib.Path
        The file.
    """
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for c, ax in enumerate(axes):
        for e in errors:
            ax.plot(t_s / DAY, e[:, c], lw=0.7, alpha=0.7)
        ax.plot(t_s / DAY, 3 * sigma_lincov[:, c], "k--", lw=1, label="LinCov 3$\\sigma$ (true)")
        ax.plot(t_s / DAY, -3 * sigma_lincov[:, c], "k--", lw=1)
        _axes_in_days(ax, f"{labels[c]} error [m]", xlabel=ax is axes[-1], which="major")
    axes[0].set_title(title)
    return _save(plt, fig, path, axes[0])


def gm_figure(path: Path, t_s, sigma_formal, sigma_true, mc_t_s, mc_errors, paper_pct) -> Path:
    """Fig. 8: GM uncertainty from the start of the survey [% of GM].

    Parameters
    ----------
    path : pathlib.Path
        Output PNG.
    t_s : ndarray (K,)
        LinCov epochs [s].
    sigma_formal, sigma_true : ndarray (K,)
        GM 1-sigma [%].
    mc_t_s : ndarray (T,)
        Monte Carlo epochs [s].
    mc_errors : ndarray (N, T)
        Member GM errors [%].
    paper_pct : float
        The paper's 25 %.

    Returns
    -------
    pathlib.Path
        The file.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(t_s / DAY, sigma_formal, label="LinCov formal 1$\\sigma$")
    ax.semilogy(t_s / DAY, sigma_true, "--", label="LinCov true 1$\\sigma$")
    if len(mc_errors):
        rms = np.sqrt(np.mean(np.square(mc_errors), axis=0))
        ax.semilogy(mc_t_s / DAY, rms, ".", ms=3, label="Monte Carlo RMS error")
    ax.axhline(paper_pct, color="r", lw=1, label=f"paper: within {paper_pct:g} %")
    _axes_in_days(ax, "GM uncertainty [% of GM]")
    return _save(plt, fig, path, ax)


def formal_true_figure(path: Path, t_s, formal_process, true_process, formal, true) -> Path:
    """Fig. 10: the along-velocity variance, formal against true, and their process parts.

    Parameters
    ----------
    path : pathlib.Path
        Output PNG.
    t_s : ndarray (K,)
        Epochs [s].
    formal_process, true_process : ndarray (K,)
        Process-noise partitions of the formal and true V variance [m^2].
    formal, true : ndarray (K,)
        Total V variances [m^2].

    Returns
    -------
    pathlib.Path
        The file.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(t_s / DAY, formal, "b-", label="formal total")
    ax.semilogy(t_s / DAY, true, "k-", label="true total")
    ax.semilogy(t_s / DAY, formal_process, "b--", label="formal: process noise")
    ax.semilogy(t_s / DAY, true_process, "g--", label="true: process noise")
    _axes_in_days(ax, "variance along V [m$^2$]")
    return _save(plt, fig, path, ax)


__all__ = ["formal_true_figure", "gm_figure", "monte_carlo_figure", "partitions_figure"]
