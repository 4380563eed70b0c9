"""Seed 000 Tables 1-2 (delay analysis) on seed 003's Vesta (2) and Gaspra scenarios.

The paper's "distance to surface" is the orbiter-probe range while visible (the orbit
section of ``relaysim reproduce`` shows it: its mean, min and max match that range, not
the radial altitude). One definition serves both sections: :func:`range_visible_summary`
aggregates a run's ``visibility`` table (mean over probes of each probe's time-weighted
mean range while visible, min of the minima, max of the maxima), and the delay table
takes those numbers, and the mean rotating-frame speed, from the scenario runs'
``orbit_statistics`` when it is given, else from the same functions on its own run.

Per-sample quantities (true round trip, distance moved, range errors per time tag) are
evaluated at every (epoch, probe) pair of a uniform time grid in which the probe sees the
orbiter, with the scenario's own probes.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from relaysim.physics.constants import C_M_S
from relaysim.physics.lighttime import two_way_light_time
from relaysim.physics.surface import site_arrays, site_from_latlon
from relaysim.physics.visibility import elevation_many_rad
from relaysim.physics.window_stats import window_stats_many
from relaysim.physics.windows import find_windows_many

from ...scenario.load import load_scenario_path
from .. import paper_data

DELAY_SCENARIOS = {"vesta": "vesta2", "gaspra": "gaspra"}
"""Seed 000's bodies -> the seed 003 scenario whose orbit its Table 1 uses."""

# Seed 000 Tables 1-2: (quantity, statistic) -> {body: value}, SI units.
STATS = ("mean", "min", "max")
_STAT_WORD = {"Average": "mean", "Minimum": "min", "Maximum": "max"}
_TO_SI = {"m/s": 1.0, "km": 1e3, "ms": 1e-3, "m": 1.0}
_TABLE1_QUANTITY = {  # the paper's words -> our column
    "Velocity": "speed_rotating_m_s",
    "distance to surface": "distance_to_surface_m",
    "round trip time delay": "paper_round_trip_s",
}
_MOVED = re.compile(r"^distance moved in orbit with ([0-9.]+) ms delay$")


def _paper_tables() -> tuple[dict, dict]:
    """Seed 000 Tables 1 and 2 from ``relaysim/data/seed000_tables1to2_delay.csv`` (the one
    place they are kept), in SI units.

    Returns
    -------
    table1 : dict
        ``(quantity, statistic) -> {body: value}``: quantity ``speed_rotating_m_s`` [m/s],
        ``distance_to_surface_m`` [m] or ``paper_round_trip_s`` [s].
    table2 : dict
        ``delay_ms -> statistic -> (vesta, gaspra)`` distance moved [m].
    """
    table1: dict = {}
    moved: dict = {}
    for row in paper_data.load("seed000_tables1to2_delay.csv").itertuples(index=False):
        word, rest = row.quantity.split(" ", 1)
        stat, value = _STAT_WORD[word], float(row.value) * _TO_SI[row.unit]
        if rest in _TABLE1_QUANTITY:
            table1.setdefault((_TABLE1_QUANTITY[rest], stat), {})[row.body] = value
        elif m := _MOVED.match(rest):
            moved.setdefault(float(m[1]), {}).setdefault(stat, {})[row.body] = value
        else:
            raise ValueError(f"seed000_tables1to2_delay.csv: unexpected quantity {row.quantity!r}")
    table2 = {
        d: {st: (by[st]["vesta"], by[st]["gaspra"]) for st in STATS} for d, by in moved.items()
    }
    return table1, table2


PAPER_TABLE1, PAPER_TABLE2 = _paper_tables()
"""Seed 000 Tables 1-2, read from the package data (see :func:`_paper_tables`)."""


def range_visible_summary(vis: pd.DataFrame) -> pd.DataFrame:
    """Per scenario of a ``visibility`` table: mean over probes of the mean range while
    visible, min of the minima, max of the maxima [m].

    The one definition of the orbiter-probe distance of the orbit and delay tables.

    Parameters
    ----------
    vis : pandas.DataFrame
        Columns scenario, mean_range_visible_m, min_range_visible_m, max_range_visible_m
        [m], one row per (orbiter, probe).

    Returns
    -------
    pandas.DataFrame
        One row per scenario, in order of appearance: scenario, mean_range_visible_m,
        min_range_visible_m, max_range_visible_m [m].
    """
    return (
        vis.groupby("scenario", sort=False)
        .agg(
            mean_range_visible_m=("mean_range_visible_m", "mean"),
            min_range_visible_m=("min_range_visible_m", "min"),
            max_range_visible_m=("max_range_visible_m", "max"),
        )
        .reset_index()
    )


def _own_statistics(sc, traj, sites, stats) -> dict[str, float]:
    """The orbit_statistics columns used here, from this run (no scenario table given)."""
    found = find_windows_many(traj, sites, sc.elevation_mask_rad)
    ws = window_stats_many(traj, sites, found, traj.duration_s, sc.body)
    vis = pd.DataFrame(
        {
            "scenario": sc.name,
            "mean_range_visible_m": [s.mean_range_visible_m for s in ws],
            "min_range_visible_m": [s.min_range_visible_m for s in ws],
            "max_range_visible_m": [s.max_range_visible_m for s in ws],
        }
    )
    row = range_visible_summary(vis).iloc[0].to_dict()
    row.update(
        mean_speed_rotating_m_s=stats.mean_speed_rotating_m_s,
        mean_altitude_m=stats.mean_altitude_m,
        min_altitude_m=stats.min_altitude_m,
        max_altitude_m=stats.max_altitude_m,
    )
    return row


def _paper_value(q: str, stat: str, d_ms: float, body: str) -> float:
    if (q, stat) in PAPER_TABLE1 and d_ms == 0.0:
        return PAPER_TABLE1[(q, stat)][body]
    if q == "distance_moved_paper_m" and d_ms in PAPER_TABLE2:
        return PAPER_TABLE2[d_ms][stat][0 if body == "vesta" else 1]
    return float("nan")


def _visible_pairs(traj, sites, mask_rad, n_samples):
    """(epochs (M,), probe positions (M, 3) [m]) of every visible (epoch, probe) pair."""
    t = np.linspace(0.0, traj.t_end_s - 10.0, n_samples)
    r_sites, normals = site_arrays(sites)
    el = elevation_many_rad(r_sites, normals, traj.position(t))  # (P, N)
    k, i = np.nonzero(el > mask_rad)
    return t[i], r_sites[k]


class _Rows:
    """Rows of the delay table for one scenario: ``row`` one value per statistic,
    ``samples`` the mean, min and max of samples."""

    def __init__(self, rows: list, scen: str, body: str):
        self.rows, self.scen, self.body = rows, scen, body

    def row(self, q, d_ms, values, note="", stats=STATS):
        for stat, v in zip(stats, values, strict=True):
            self.rows.append(
                {
                    "scenario": f"delay {self.scen}",
                    "body": self.body,
                    "delay_ms": d_ms,
                    "quantity": q,
                    "statistic": stat,
                    "value": float(v),
                    "paper_value": _paper_value(q, stat, d_ms, self.body),
                    "note": note,
                }
            )

    def samples(self, q, d_ms, x, note=""):
        self.row(q, d_ms, (np.mean(x), np.min(x), np.max(x)), note)


def _one_delay(add: _Rows, traj, probes, t, d: float, speed: float, dist: np.ndarray) -> None:
    """The rows of one processing delay ``d`` [s] over the visible (epoch, probe) pairs."""
    d_ms = round(d * 1e3, 6)
    m = two_way_light_time(traj, probes, t, d, "midpoint")
    add.samples("true_round_trip_s", d_ms, m.t_rx_s - m.t_tx_s, "2 distance/c + d")
    add.row(
        "distance_moved_paper_m",
        d_ms,
        speed * (dist / C_M_S + d),
        "mean speed x (distance/c + d), the paper's formula",
    )
    add.samples(
        "distance_moved_true_m",
        d_ms,
        np.linalg.norm(m.r_orbiter_rx_b_m - m.r_orbiter_tx_b_m, axis=1),
        "body frame, over the true round trip",
    )
    tags = {
        "transmit": np.linalg.norm(m.r_orbiter_tx_b_m - probes, axis=1),
        "midpoint": m.true_range_m,
        "receive": np.linalg.norm(m.r_orbiter_rx_b_m - probes, axis=1),
    }
    for tag, true_m in tags.items():
        add.samples(f"range_error_{tag}_tag_m", d_ms, np.abs(m.two_way_range_m - true_m))
    add.row(
        "range_error_delay_unmodelled_m",
        d_ms,
        [0.5 * C_M_S * d] * 3,
        "if the processing delay is not subtracted",
    )
    add.samples(
        "position_offset_transmit_tag_m",
        d_ms,
        np.linalg.norm(m.r_orbiter_tag_b_m - m.r_orbiter_tx_b_m, axis=1),
        "fix tagged at t_tx instead of the midpoint",
    )


def delay_experiment(
    delays_s: tuple[float, ...] = (0.0, 1e-4, 1e-3, 1e-2, 1e-1),
    n_samples: int = 5000,
    orbit_statistics: pd.DataFrame | None = None,
    scenarios_dir: Path | None = None,
    n_orbits: float | None = None,
) -> pd.DataFrame:
    """Seed 000 Tables 1-2 for Vesta (2) and Gaspra, long format.

    From ``orbit_statistics`` (or computed here by the same functions):
    speed_rotating_m_s, distance_to_surface_m (the range while visible, see the module
    docstring), radial_altitude_m, paper_round_trip_s (= distance/c, the paper's
    convention: a one-way time), distance_moved_paper_m (mean speed x (distance/c + d),
    statistic by statistic: the paper's Table 2 formula). Over the visible (epoch, probe)
    pairs: true_round_trip_s (t_rx - t_tx of the light-time solution),
    distance_moved_true_m (|r_o(t_rx) - r_o(t_tx)|, body frame), range_error_<tag>_m
    (|two-way range - geometric range at the tag epoch|), range_error_delay_unmodelled_m
    (c d / 2) and position_offset_transmit_tag_m (|r_o(midpoint) - r_o(t_tx)|).

    Parameters
    ----------
    delays_s : tuple of float, default (0, 1e-4, 1e-3, 1e-2, 1e-1)
        Processing delays d [s].
    n_samples : int, default 5000
        Epochs of the uniform time grid; the samples are its visible (epoch, probe) pairs.
    orbit_statistics : pandas.DataFrame, optional
        The orbit_statistics table of ``relaysim reproduce`` (rows vesta2 and gaspra);
        default: computed here from each scenario's own run.
    scenarios_dir : pathlib.Path, optional
        Directory of ``vesta2.toml`` and ``gaspra.toml`` (default: as
        ``relaysim reproduce``).
    n_orbits : float, optional
        Overrides the scenarios' duration [orbits].

    Returns
    -------
    pandas.DataFrame
        One row per body x delay x quantity x statistic (mean/min/max); columns scenario,
        body, delay_ms, quantity, statistic, value (SI, the unit in the quantity's name),
        paper_value (NaN where the paper gives none), note.
    """
    from ...runner.run import propagate_all
    from ..bundled import default_scenarios_dir

    sdir = Path(scenarios_dir) if scenarios_dir else default_scenarios_dir()
    sets = [f"duration_orbits={n_orbits!r}"] if n_orbits is not None else None
    rows = []
    for body, scen in DELAY_SCENARIOS.items():
        sc = load_scenario_path(str(sdir / f"{scen}.toml"), sets)
        trajs, stats = propagate_all(sc)
        traj = trajs[sc.orbiters[0].name]
        sites = [site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad) for p in sc.probes]
        if orbit_statistics is not None:
            st = orbit_statistics.set_index("scenario").loc[scen].to_dict()
        else:
            st = _own_statistics(sc, traj, sites, stats[0])

        add = _Rows(rows, scen, body)

        speed = float(st["mean_speed_rotating_m_s"])
        dist = np.array([st[f"{s}_range_visible_m"] for s in STATS])
        add.row("speed_rotating_m_s", 0.0, [speed], "time mean, rotating frame", ("mean",))
        add.row("distance_to_surface_m", 0.0, dist, "orbiter-probe range while visible")
        add.row("radial_altitude_m", 0.0, [st[f"{s}_altitude_m"] for s in STATS], "for comparison")
        add.row("paper_round_trip_s", 0.0, dist / C_M_S, "paper's convention: distance/c (one way)")
        t, probes = _visible_pairs(traj, sites, sc.elevation_mask_rad, n_samples)
        for d in delays_s:
            _one_delay(add, traj, probes, t, d, speed, dist)
    return pd.DataFrame(rows)


__all__ = [
    "DELAY_SCENARIOS",
    "PAPER_TABLE1",
    "PAPER_TABLE2",
    "delay_experiment",
    "range_visible_summary",
]
