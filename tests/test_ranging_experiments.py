"""Seed 000 experiments against references: the CRLB (Gauss-Newton), LLS error
propagation, the pass geometry's own definition, the paper's tables."""

from pathlib import Path

import numpy as np
import pytest
from test_trilateration import lls_covariance_m2

from relaysim.estimation.bounds import range_crlb
from relaysim.experiments.seed000.delay import DELAY_SCENARIOS
from relaysim.experiments.seed000.passes import pass_geometry
from relaysim.experiments.seed000.ranging import (
    PAPER_SIGMA_M,
    PAPER_TABLE1,
    PAPER_TABLE2,
    delay_experiment,
    noise_level_experiment,
    orbiter_pass_experiment,
    pass_summary,
    probe_pass_experiment,
)
from relaysim.output.ranging_plots import plot_noise_levels, plot_pass_errors, plot_probe_pass
from relaysim.output.ranging_tables import delay_tables
from relaysim.output.tables import markdown
from relaysim.physics.constants import C_M_S as C
from relaysim.physics.surface import site_from_latlon
from relaysim.physics.visibility import elevation_many_rad
from relaysim.runner.run import propagate_all
from relaysim.scenario.load import load_scenario_path


@pytest.fixture(scope="module")
def geom():
    return pass_geometry()


def _band(cov_m2, n_runs, k_se=4.0):
    """(expected mean square, half-width) [m^2] of the mean over epochs k and n_runs runs
    of |e|^2, e ~ N(0, C_k): Var(|e|^2) = 2 tr(C_k^2), k_se standard errors."""
    tr = np.trace(cov_m2, axis1=-2, axis2=-1)
    tr2 = np.einsum("...ij,...ji->...", cov_m2, cov_m2)
    se = np.sqrt(np.sum(2.0 * tr2 / n_runs)) / tr.size
    return float(tr.mean()), k_se * se


def test_pass_geometry_is_a_visible_pass_over_surface_probes(geom):
    """The four probes lie on the ellipsoid, see the orbiter above the mask at every fix
    epoch, and the noise-free ranges are the distances at the midpoint tags (the probes'
    tags differ from the centre probe's by |delta range| / c ~ 1e-5 s: < 1 mm here)."""
    g = geom
    np.testing.assert_allclose(g.body.shape_function(g.probes_m), 0.0, atol=1e-9)
    assert g.t_s.size == 101 and np.all(np.diff(g.t_s) > 0)
    assert np.all(g.elevation_min_deg > 0.0)
    el = elevation_many_rad(g.probes_m, g.normals, g.traj.position(g.t_s))
    np.testing.assert_allclose(np.degrees(el.min(axis=0)), g.elevation_min_deg, atol=1e-9)
    dist = np.linalg.norm(g.orbiter_m[:, None, :] - g.probes_m[None], axis=-1)
    np.testing.assert_allclose(g.ranges_m, dist, rtol=0, atol=1e-3)
    # the triangle has radius ~spread_m = 3 km about the centre probe: angular offsets
    # spread / |r_centre|, so on the ellipsoid the chord differs from 3 km by the ratio of
    # the local radius of curvature to |r| (Eros semi-axes 20 x 7 x 7 km: within 10 %)
    np.testing.assert_allclose(
        np.linalg.norm(g.probes_m[:3] - g.probes_m[3], axis=1), 3000.0, rtol=0.10
    )


def test_orbiter_pass_gn_at_crlb_lls_at_its_error_propagation(geom):
    """200 runs x 101 epochs. Gauss-Newton (3 and 4 probes): mean square error over the
    middle half of the pass = mean tr(J^-1) within 4 standard errors, two-sided. LLS
    (4 probes), exactly linear in b: over the whole pass = mean tr of its propagated
    covariance (test_trilateration.lls_covariance_m2), two-sided, ~7x the CRLB here."""
    n_runs = 200
    df = orbiter_pass_experiment(n_runs=n_runs, iterations=(5,), geometry=geom)
    s = pass_summary(df).set_index(["method", "n_probes"])
    n = geom.t_s.size
    mid = slice(n // 4, n - n // 4)
    for n_probes in (3, 4):
        p = np.broadcast_to(geom.probes_m[:n_probes], (n, n_probes, 3))
        cov = range_crlb(geom.orbiter_m, p, PAPER_SIGMA_M).cov_m2[mid]
        expected, half = _band(cov, n_runs)
        gn = s.loc[("gauss-newton", n_probes)]
        assert gn["mid_rms_crlb_m"] ** 2 == pytest.approx(expected, rel=1e-12)
        assert abs(gn["mid_rms_error_m"] ** 2 - expected) < half, (n_probes, gn, half)
        assert gn["ok_fraction"] == 1.0
    cov = np.array([lls_covariance_m2(x, geom.probes_m, PAPER_SIGMA_M) for x in geom.orbiter_m])
    expected, half = _band(cov, n_runs)
    lls = s.loc[("lls", 4)]
    assert abs(lls["rms_error_m"] ** 2 - expected) < half, (lls, expected, half)
    assert lls["rms_error_m"] > 3.0 * lls["rms_crlb_m"]  # the excess the paper shows
    ax = plot_pass_errors(df, 5)
    assert len(ax.lines) == 5


def test_noise_levels_each_at_the_crlb(geom):
    """Fig. 5 over three decades of variance (0.01 and 10 m^2): Gauss-Newton to
    convergence is at the CRLB (which scales as sigma) at each, two-sided, 100 runs;
    at sigma = 3.2 m the errors (~30 m) are still << the 30 km range (linear regime)."""
    n_runs = 100
    df = noise_level_experiment(n_runs=n_runs, variances_m2=(0.01, 10.0), geometry=geom)
    s = pass_summary(df).set_index("sigma_m")
    n = geom.t_s.size
    p = np.broadcast_to(geom.probes_m, (n, 4, 3))
    for var in (0.01, 10.0):
        sig = np.sqrt(var)
        cov = range_crlb(geom.orbiter_m, p, sig).cov_m2[n // 4 : n - n // 4]
        expected, half = _band(cov, n_runs)
        row = s.loc[sig]
        assert abs(row["mid_rms_error_m"] ** 2 - expected) < half, (var, row, half)
        assert row["ok_fraction"] == 1.0
    assert plot_noise_levels(df).get_yscale() == "log"


def test_probe_pass_at_the_crlb_and_spread_samples_win(geom):
    """Figs 6-7, 400 runs: wherever >= 10 samples are used (CRLB <= 35 m << the 30 km
    range: linear regime) the RMS error of each rate and length is at the CRLB of its
    anchors (the orbiter at the sample epochs), within 4 standard errors, two-sided."""
    n_runs = 400
    df = probe_pass_experiment(n_runs=n_runs, geometry=geom)
    assert (df["ok_fraction"] == 1.0).all()
    t = np.linspace(geom.t_s[0], geom.t_s[-1], 51)
    anchors = geom.traj.position(t)  # within ~1 mm of the tag epochs' positions
    probe = geom.probes_m[3]
    checked = 0
    for row in df[df["n_used"] >= 10].itertuples():
        sel = np.arange(0, row.n_samples, int(row.rate.split("/")[1]))
        assert sel.size == row.n_used
        cov = range_crlb(probe, anchors[sel], PAPER_SIGMA_M).cov_m2
        assert row.rms_crlb_m == pytest.approx(np.sqrt(np.trace(cov)), rel=1e-3)
        expected, half = _band(cov[None], n_runs)
        assert abs(row.rms_error_m**2 - expected) < half, row
        checked += 1
    assert checked > 100
    full = df[df["rate"] == "1/1"].set_index("n_samples")
    # at the same number of samples used, spread-out samples do better
    q = df[(df["rate"] == "1/4") & (df["n_samples"] == 51)].iloc[0]  # 13 samples, whole pass
    f = full.loc[13]  # 13 samples, first quarter of the pass
    assert q["n_used"] == 13
    assert q["rms_crlb_m"] < 0.2 * f["rms_crlb_m"]
    assert plot_probe_pass(df, 14).get_xlabel()


@pytest.fixture(scope="module")
def delay_df():
    return delay_experiment(n_samples=200)


def test_delay_experiment_conventions(delay_df):
    df = delay_df
    md = markdown(delay_tables(df))
    assert "paper" in md
    for body in ("vesta", "gaspra"):
        b = df[df["body"] == body].set_index(["quantity", "delay_ms", "statistic"])["value"]
        d_min = b[("distance_to_surface_m", 0.0, "min")]
        d_max = b[("distance_to_surface_m", 0.0, "max")]
        speed = b[("speed_rotating_m_s", 0.0, "mean")]
        for d_ms in (0.0, 100.0):
            t_min, t_max = (b[("true_round_trip_s", d_ms, s)] for s in ("min", "max"))
            # the true round trip is 2 range / c + d, within the range's bounds (the
            # sampled ranges lie inside the window statistics' extremes)
            assert 2 * d_min / C + d_ms * 1e-3 <= t_min and t_max <= 2 * d_max / C + d_ms * 1e-3
            # the distance moved over a round trip is about speed x round trip (the speed
            # varies along the orbit: mean over samples vs time mean within 10 %)
            moved = b[("distance_moved_true_m", d_ms, "mean")]
            tt = b[("true_round_trip_s", d_ms, "mean")]
            assert moved == pytest.approx(speed * tt, rel=0.1)
            # midpoint tag leaves < 1 mm even at 100 ms delay
            assert b[("range_error_midpoint_tag_m", d_ms, "max")] < 1e-3
        # the paper's convention: its "round trip" is distance / c, one way
        for s in ("mean", "min", "max"):
            d = b[("distance_to_surface_m", 0.0, s)]
            assert b[("paper_round_trip_s", 0.0, s)] == pytest.approx(d / C, rel=1e-15)
    v = df[(df["body"] == "vesta") & (df["quantity"] == "distance_moved_paper_m")]
    assert set(v["delay_ms"]) == set(PAPER_TABLE2)
    assert v["paper_value"].notna().all()
    assert np.all(np.isfinite(df["value"]))


def test_paper_table2_is_its_formula_on_its_table1():
    """The transcribed tables agree with each other: Table 2 (distance moved) is the
    paper's formula, mean speed x (its one-way "round trip" + d), on its Table 1, to the
    paper's rounding (3-4 significant digits; Gaspra's small delays carry 2: 2 %)."""
    for ib, body in enumerate(("vesta", "gaspra")):
        speed = PAPER_TABLE1[("speed_rotating_m_s", "mean")][body]
        for d_ms, row in PAPER_TABLE2.items():
            for stat, values in row.items():
                t = PAPER_TABLE1[("paper_round_trip_s", stat)][body]
                rel = 2e-2 if body == "gaspra" and d_ms < 1.0 else 2e-3
                assert speed * (t + 1e-3 * d_ms) == pytest.approx(values[ib], rel=rel), (
                    body,
                    d_ms,
                    stat,
                )


def test_delay_table_reproduces_the_paper_where_the_orbit_does(delay_df):
    """Seed 000 Tables 1-2 against the simulation: the mean rotating-frame speed matches
    Table 1 to 0.3 % (Vesta) and 0.03 % (Gaspra), so the 100 ms row of Table 2 (speed x
    (distance/c + 0.1 s), the delay dominating) matches to 0.5 % at both bodies. The
    distances do not (8 %, 16 % at Gaspra's minimum: the paper's orbit samples differ),
    so rows of small delay are not asserted."""
    df = delay_df
    got = df.set_index(["body", "quantity", "delay_ms", "statistic"])
    for body in ("vesta", "gaspra"):
        sp = got.loc[(body, "speed_rotating_m_s", 0.0, "mean")]
        assert sp.value == pytest.approx(sp.paper_value, rel=5e-3), body
        for stat in ("mean", "min", "max"):
            row = got.loc[(body, "distance_moved_paper_m", 100.0, stat)]
            assert row.value == pytest.approx(row.paper_value, rel=5e-3), (body, stat)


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
