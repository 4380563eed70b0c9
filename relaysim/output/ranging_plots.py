"""Plots of seed 000's ranging experiments (Figs 2-7), from the experiment DataFrames.

Each function takes ax=None (then draws on a new pyplot-free Figure, saved through the
Agg canvas; nothing is shown) and returns the Axes.
"""

from __future__ import annotations

import pandas as pd
from matplotlib.figure import Figure


def _axes(ax, size=(7.0, 4.2)):
    if ax is None:
        ax = Figure(figsize=size, layout="constrained").subplots()
    return ax


def plot_pass_errors(df: pd.DataFrame, iterations: int, ax=None):
    """Figs 2-4: RMS orbiter position error along the pass, LLS 4 probes and Gauss-Newton
    with 3 and 4 probes at ``iterations``, with the CRLB of 3 and 4 probes (dashed).

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`~relaysim.experiments.seed000.ranging.orbiter_pass_experiment`.
    iterations : int
        The Gauss-Newton iteration count shown.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new Figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    lls = df[df["method"] == "lls"]
    ax.plot(lls["sample"], lls["rms_error_m"], label="LLS 4 probes")
    for n in (3, 4):
        g = df[
            (df["method"] == "gauss-newton")
            & (df["n_probes"] == n)
            & (df["iterations"] == iterations)
        ]
        ax.plot(g["sample"], g["rms_error_m"], label=f"Gauss-Newton {n} probes")
        ax.plot(g["sample"], g["rms_crlb_m"], "--", lw=0.8, label=f"CRLB {n} probes")
    ax.set_yscale("log")
    ax.set_xlabel("fix along the pass")
    ax.set_ylabel("RMS position error [m]")
    ax.set_title(f"Orbiter position error, {iterations} iterations")
    ax.legend(fontsize=8)
    return ax


def plot_noise_levels(df: pd.DataFrame, ax=None):
    """Fig 5: RMS error along the pass, Gauss-Newton 4 probes to convergence, per noise.

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`~relaysim.experiments.seed000.ranging.noise_level_experiment`.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new Figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    for var, g in df.groupby("variance_m2"):
        line = ax.plot(g["sample"], g["rms_error_m"], label=f"sigma^2 = {var:g} m^2")[0]
        ax.plot(g["sample"], g["rms_crlb_m"], "--", lw=0.8, color=line.get_color())
    ax.set_yscale("log")
    ax.set_xlabel("fix along the pass")
    ax.set_ylabel("RMS position error [m]")
    ax.set_title("Orbiter position error at several noise levels (dashed: CRLB)")
    ax.legend(fontsize=8)
    return ax


def plot_probe_pass(df: pd.DataFrame, min_samples: int = 3, ax=None):
    """Figs 6-7: RMS probe position error vs samples along the pass, per rate.

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`~relaysim.experiments.seed000.ranging.probe_pass_experiment`.
    min_samples : int, default 3
        Smallest full-rate sample count shown (Fig 7: 14).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new Figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    for rate, g in df[df["n_samples"] >= min_samples].groupby("rate", sort=False):
        ax.plot(g["n_samples"], g["rms_error_m"], label=f"rate {rate}")
    ax.set_yscale("log")
    ax.set_xlabel("samples along the pass (full-rate count)")
    ax.set_ylabel("RMS position error [m]")
    ax.set_title("Surface probe position error")
    ax.legend(fontsize=8)
    return ax


def save_ranging_figures(frames: dict[str, pd.DataFrame], out_dir) -> list:
    """Write fig2-fig7 PNGs from run_ranging_experiments' frames; returns the paths.

    Parameters
    ----------
    frames : dict of str to pandas.DataFrame
        From :func:`~relaysim.experiments.seed000.ranging.run_ranging_experiments`
        ("orbiter_pass", "noise_levels", "probe_pass" are read).
    out_dir : str or pathlib.Path
        Output directory (created).

    Returns
    -------
    list of pathlib.Path
        The six PNG files.
    """
    from pathlib import Path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    orb = frames["orbiter_pass"]
    jobs = [
        (f"fig{2 + k}_orbiter_{it}_iterations.png", lambda ax, it=it: plot_pass_errors(orb, it, ax))
        for k, it in enumerate((3, 5, 10))
    ]
    jobs.append(("fig5_noise_levels.png", lambda ax: plot_noise_levels(frames["noise_levels"], ax)))
    jobs.append(("fig6_probe_pass.png", lambda ax: plot_probe_pass(frames["probe_pass"], 3, ax)))
    jobs.append(
        ("fig7_probe_pass_from_14.png", lambda ax: plot_probe_pass(frames["probe_pass"], 14, ax))
    )
    for name, draw in jobs:
        ax = draw(_axes(None))
        ax.figure.savefig(out / name, dpi=120)
        paths.append(out / name)
    return paths


__all__ = ["plot_pass_errors", "plot_noise_levels", "plot_probe_pass", "save_ranging_figures"]
