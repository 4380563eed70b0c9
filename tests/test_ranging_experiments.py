"""Seed 000 experiments: shape of the results, CRLB agreement, paper conventions."""

from pathlib import Path

import numpy as np
import pytest

from relaysim.output.ranging_plots import plot_noise_levels, plot_pass_errors, plot_probe_pass
from relaysim.output.ranging_tables import delay_tables
from relaysim.output.tables import markdown
from relaysim.physics.constants import C_M_S as C
from relaysim.physics.surface import site_from_latlon
from relaysim.scenario.delay_analysis import DELAY_SCENARIOS
from relaysim.scenario.load import load_scenario_path
from relaysim.scenario.ranging_experiments import (
    PAPER_TABLE2,
    delay_experiment,
    noise_level_experiment,
    orbiter_pass_experiment,
    pass_geometry,
    pass_summary,
    probe_pass_experiment,
)
from relaysim.scenario.run import propagate_all


@pytest.fixture(scope="module")
def geom():
    return pass_geometry()


def test_orbiter_pass_gn_at_crlb_lls_above(geom):
    df = orbiter_pass_experiment(n_runs=200, iterations=(5,), geometry=geom)
    s = pass_summary(df).set_index(["method", "n_probes"])
    for n in (3, 4):
        gn = s.loc[("gauss-newton", n)]
        assert abs(gn["mid_rms_error_m"] / gn["mid_rms_crlb_m"] - 1.0) < 0.10
    lls = s.loc[("lls", 4)]
    assert lls["rms_error_m"] > 2.0 * lls["rms_crlb_m"]  # LLS's excess on near-planar probes
    ax = plot_pass_errors(df, 5)
    assert len(ax.lines) == 5


def test_noise_levels_scale_linearly(geom):
    df = noise_level_experiment(n_runs=50, variances_m2=(0.01, 1.0), geometry=geom)
    s = pass_summary(df).set_index("sigma_m")
    ratio = s.loc[1.0, "mid_rms_error_m"] / s.loc[0.1, "mid_rms_error_m"]
    assert 8.0 < ratio < 12.0
    assert plot_noise_levels(df).get_yscale() == "log"


def test_probe_pass_error_falls_with_samples(geom):
    df = probe_pass_experiment(n_runs=50, geometry=geom)
    full = df[df["rate"] == "1/1"].set_index("n_samples")
    assert full.loc[51, "rms_error_m"] < 0.1 * full.loc[10, "rms_error_m"]
    assert full.loc[51, "rms_error_m"] == pytest.approx(full.loc[51, "rms_crlb_m"], rel=0.35)
    # at the same number of samples used, spread-out samples do better
    q = df[(df["rate"] == "1/4") & (df["n_samples"] == 51)].iloc[0]  # 13 samples, whole pass
    f = full.loc[13]  # 13 samples, first quarter of the pass
    assert q["n_used"] == 13
    assert q["rms_crlb_m"] < 0.2 * f["rms_crlb_m"]
    assert plot_probe_pass(df, 14).get_xlabel()


def test_delay_experiment_conventions():
    df = delay_experiment(n_orbits=3.0, n_samples=400)
    md = markdown(delay_tables(df))
    assert "paper" in md
    for body in ("vesta", "gaspra"):
        b = df[df["body"] == body].set_index(["quantity", "delay_ms", "statistic"])["value"]
        d_min = b[("distance_to_surface_m", 0.0, "min")]
        d_max = b[("distance_to_surface_m", 0.0, "max")]
        t_min, t_max = (b[("true_round_trip_s", 0.0, s)] for s in ("min", "max"))
        # paper's "round trip" is one-way; the true one is twice it, within the range's bounds
        assert 2 * d_min / C <= t_min and t_max <= 2 * d_max / C
        d_mean = b[("distance_to_surface_m", 0.0, "mean")]
        assert b[("paper_round_trip_s", 0.0, "mean")] == d_mean / C
        for d_ms in (0.0, 100.0):
            moved = b[("distance_moved_true_m", d_ms, "mean")]
            speed = b[("speed_rotating_m_s", 0.0, "mean")]
            tt = b[("true_round_trip_s", d_ms, "mean")]
            assert moved == pytest.approx(speed * tt, rel=0.1)
        # midpoint tag leaves < 1 mm even at 100 ms delay; transmit tag does not at Vesta
        assert b[("range_error_midpoint_tag_m", 100.0, "max")] < 1e-3
    v = df[(df["body"] == "vesta") & (df["quantity"] == "distance_moved_paper_m")]
    assert set(v["delay_ms"]) == set(PAPER_TABLE2)
    assert v["paper_value"].notna().all()
    # the paper's own formula applied to its own Table 1 reproduces its Table 2 (Gaspra 100 ms)
    assert 7.605 * (0.0447e-3 + 0.1) == pytest.approx(0.7609, rel=1e-3)
    assert np.all(np.isfinite(df["value"]))


def test_delay_distance_is_the_range_while_visible_of_a_brute_force_sampler():
    """distance_to_surface_m against range sampled on a fine grid where each probe sees
    the orbiter (elevation written out here): extremes within the motion of one step,
    mean (over probes of each one's time mean) within 0.5 %."""
    n_orbits = 3.0
    df = delay_experiment(delays_s=(0.0,), n_orbits=n_orbits, n_samples=50)
    root = Path(__file__).resolve().parents[1] / "scenarios"
    for body, scen in DELAY_SCENARIOS.items():
        b = df[(df.body == body) & (df.quantity == "distance_to_surface_m")]
        b = b.set_index("statistic")["value"]
        sc = load_scenario_path(str(root / f"{scen}.toml"), [f"duration_orbits={n_orbits}"])
        traj = propagate_all(sc)[0]["relay"]
        dt = traj.t_end_s / 200_000
        t = np.arange(200_000) * dt
        s = traj.state(t)
        step_m = np.max(np.linalg.norm(s[:, 3:], axis=1)) * dt
        means, lo, hi = [], np.inf, 0.0
        for p in sc.probes:
            site = site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad)
            d = s[:, :3] - site.r_m
            rng = np.linalg.norm(d, axis=1)
            vis = d @ site.normal > 0.0  # elevation above the 0 deg mask
            means.append(rng[vis].mean())
            lo, hi = min(lo, rng[vis].min()), max(hi, rng[vis].max())
        assert b["mean"] == pytest.approx(np.mean(means), rel=5e-3), body
        assert b["min"] <= lo + 1e-6 and lo - b["min"] <= step_m, body
        assert b["max"] >= hi - 1e-6 and b["max"] - hi <= step_m, body


def test_delay_table_at_100_ms_is_the_paper_s_within_1_percent():
    """Must show (issue 16): with the range while visible, Vesta's 100 ms mean row of the
    paper's formula is within 1 % of its 33.545 m (the radial altitude gave 33.36 m)."""
    df = delay_experiment(delays_s=(0.1,), n_samples=200)
    row = df[
        (df.body == "vesta")
        & (df.quantity == "distance_moved_paper_m")
        & (df.statistic == "mean")
        & (df.delay_ms == 100.0)
    ].iloc[0]
    assert row.paper_value == 33.5454
    assert row.value == pytest.approx(33.545, rel=0.01)
