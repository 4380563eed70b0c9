"""The what-if of a real-field run: the same run in an ellipsoid model, side by side.

A run in a real field (``body.gravity`` "harmonics" or "polyhedron") is rerun with
``output.compare_gravity`` (default "c20c22", seed 003's model) in place of the field,
everything else equal (orbits, probes, traffic, the Sun's forces, duration); the
summary's ``field_whatif`` table puts the visibility and relay rates of both side by
side, and a note gives the two orbits' status and radius range. The ellipsoid's mass:

- a seed body of the catalogue with the scenario's semi-axes keeps the catalogue's
  density (seed 003's Vesta (2) at 3.5 g/cm^3, against Dawn's GM in the real field);
- any other body keeps the real field's GM.
"""

from __future__ import annotations

import pandas as pd

from .result import RunResult


def _rates(result: RunResult) -> pd.Series | None:
    net = result.tables.get("network")
    if net is None or net.empty:
        return None
    return net.groupby("src")["effective_rate_bps"].mean()


def whatif_table(real: RunResult, twin: RunResult) -> tuple[pd.DataFrame, str]:
    """The ``field_whatif`` table and its note, from the real-field run and its twin.

    Parameters
    ----------
    real, twin : RunResult
        The run in the real field and the same run in the ellipsoid model.

    Returns
    -------
    table : pandas.DataFrame
        Per orbiter and probe: visible_fraction, n_windows, max_gap_s and (with a relay
        table) the probe's mean relay rate to the other probes [bit/s], each beside its
        ``_compare`` value in the twin, and the relative change of the visible fraction.
    note : str
        The compared model and mass, the mean visible fraction of both, the orbits'
        status and radius range.
    """
    cols = ["orbiter", "probe", "visible_fraction", "n_windows", "max_gap_s"]
    a = real.tables["visibility"][cols]
    b = twin.tables["visibility"][cols]
    df = a.merge(b, on=["orbiter", "probe"], suffixes=("", "_compare"))
    df["visible_fraction_change"] = df["visible_fraction_compare"] / df["visible_fraction"] - 1
    ra, rb = _rates(real), _rates(twin)
    if ra is not None and rb is not None:
        df["mean_relay_rate_bps"] = df["probe"].map(ra)
        df["mean_relay_rate_compare_bps"] = df["probe"].map(rb)
    sc, tw = real.scenario, twin.scenario
    orbits = []
    for o in sc.orbiters:
        x = real.tables["orbit"].set_index("orbiter").loc[o.name]
        y = twin.tables["orbit"].set_index("orbiter").loc[o.name]
        orbits.append(
            f"{o.name}: {x['status']} in the real field (radius {x['min_radius_m'] / 1e3:.4g}"
            f"-{x['max_radius_m'] / 1e3:.4g} km), {y['status']} in `{tw.gravity}` (radius "
            f"{y['min_radius_m'] / 1e3:.4g}-{y['max_radius_m'] / 1e3:.4g} km)"
        )
    note = (
        f"what-if (field_whatif): the same run in the `{tw.gravity}` ellipsoid model "
        f"(density {tw.body.density_kg_m3 / 1e3:.4g} g/cm^3, mu = {tw.body.mu_m3_s2:.6g} "
        f"m^3/s^2; the real field's mu = {real_mu(real):.6g}): mean visible fraction "
        f"{df['visible_fraction'].mean():.4g} in the real field, "
        f"{df['visible_fraction_compare'].mean():.4g} in `{tw.gravity}`; " + "; ".join(orbits)
    )
    return df, note


def real_mu(result: RunResult) -> float:
    """The GM of the run's gravity field [m^3/s^2].

    Parameters
    ----------
    result : RunResult
        A run.

    Returns
    -------
    float
        The field's mu (a real field's own, e.g. a coefficient file's).
    """
    return float(result.scenario.gravity_field().mu_m3_s2)


__all__ = ["real_mu", "whatif_table"]
