"""Seed 000 experiments: shape of the results, CRLB agreement, paper conventions."""

import numpy as np
import pytest

from relaysim.output.ranging_plots import plot_noise_levels, plot_pass_errors, plot_probe_pass
from relaysim.output.ranging_tables import delay_tables
from relaysim.output.tables import markdown
from relaysim.scenario.ranging_experiments import (
    PAPER_TABLE2,
    delay_experiment,
    noise_level_experiment,
    orbiter_pass_experiment,
    pass_geometry,
    pass_summary,
    probe_pass_experiment,
)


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
        h_mean = b[("distance_to_surface_m", 0.0, "mean")]
        true0 = b[("true_round_trip_s", 0.0, "mean")]
        # paper's "round trip" is one-way; the true one is about twice it (nadir probe)
        assert true0 == pytest.approx(2 * h_mean / 299792458.0, rel=1e-3)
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
