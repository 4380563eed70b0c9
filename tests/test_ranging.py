"""SimPy ranging exchanges and estimators on the Eros pass geometry."""

import numpy as np
import pytest

from relaysim.experiments.seed000.passes import pass_geometry
from relaysim.network.ranging import RangingConfig, simulate_ranging
from relaysim.physics.constants import C_M_S
from relaysim.physics.visibility import elevation_many_rad

MM = 1e-3


@pytest.fixture(scope="module")
def setup():
    g = pass_geometry()
    t = np.arange(0.0, g.traj.t_end_s - 5.0, 5.0)
    el = elevation_many_rad(g.probes_m, g.normals, g.traj.position(t))
    windows = {}
    for k in range(4):
        vis = np.concatenate([[False], el[k] > 0, [False]]).astype(int)
        edges = np.flatnonzero(np.diff(vis))
        windows[("relay", f"p{k + 1}")] = t[np.minimum(edges.reshape(-1, 2), t.size - 1)]
    probes = {f"p{k + 1}": g.probes_m[k] for k in range(4)}
    return g, probes, windows


def _run(setup, seed=0, **kw):
    g, probes, windows = setup
    cfg = RangingConfig(**kw)
    return simulate_ranging(
        cfg,
        {"relay": g.traj},
        probes,
        windows,
        g.body.omega_rad_s,
        g.traj.t_end_s - 10.0,
        np.random.default_rng(seed),
    ), windows


def _inside(t, w):
    return np.any((t >= w[:, 0]) & (t < w[:, 1]))


def test_noise_free_ranges_and_epochs(setup):
    res, windows = _run(
        setup,
        range_sigma_m=1e-12,
        processing_delay_s=0.01,
        schedule="simultaneous",
        probe_fixes=False,
    )
    assert len(res.ranges) > 100
    for r in res.ranges:
        assert abs(r.measured_range_m - r.true_range_m) < 1 * MM  # midpoint tag, delay removed
        assert _inside(r.t_tx_s, windows[(r.orbiter, r.probe)])
        assert r.t_rx_s - r.t_tx_s == pytest.approx(
            0.01 + 2 * r.true_range_m / 299792458.0, abs=1e-9
        )
    t_rx = [r.t_rx_s for r in res.ranges]
    assert t_rx == sorted(t_rx)
    assert res.fixes and all(f.status == "ok" for f in res.fixes)
    # The probes' midpoint tags differ by up to |delta range|/c ~ 3e-5 s, so each fix mixes
    # epochs: range inconsistency <= 12 m/s x 3e-5 s ~ 4e-4 m, amplified by the PDOP.
    assert all(f.error_m < 4e-4 * f.pdop for f in res.fixes)
    assert max(f.error_m for f in res.fixes if f.pdop < 10.0) < 1 * MM


def test_simultaneous_fixes_reach_crlb(setup):
    res, _ = _run(setup, seed=1, schedule="simultaneous", probe_fixes=False, interval_s=20.0)
    fx = [f for f in res.fixes if f.n_anchors == 4 and f.status == "ok"]
    assert len(fx) > 100
    err = np.sqrt(np.mean([f.error_m**2 for f in fx]))
    crlb = np.sqrt(np.mean([f.crlb_m**2 for f in fx]))
    assert 0.8 < err / crlb < 1.2  # ~250 fixes: RMS known to ~5%


def test_jitter_adds_c_sigma_d_over_2_in_quadrature(setup):
    """Processing jitter sigma_d (unknown to the orbiter) enters the measured range as
    c * jitter / 2, independent of the range noise: std(measured - true) must equal
    sqrt(sigma^2 + (c sigma_d / 2)^2), within 4 standard errors of a sample std
    (sigma / sqrt(2 (N - 1))). With sigma_d = 3 ns the jitter term is 0.45 m against
    sigma = 0.316 m: 0.550 m in all; the jitter doubled would give 0.953 m, dropped 0.316 m.
    The midpoint tag's own error (< 0.1 mm) is far below the tolerance."""
    sigma, sigma_d, d_nom = 0.316, 3e-9, 0.01
    res, _ = _run(
        setup,
        seed=4,
        schedule="simultaneous",
        interval_s=20.0,
        range_sigma_m=sigma,
        processing_delay_s=d_nom,  # 3e6 sigma_d: never clipped at 0
        processing_jitter_s=sigma_d,
        orbiter_fixes=False,
        probe_fixes=False,
    )
    err = np.array([r.measured_range_m - r.true_range_m for r in res.ranges])
    jitter = np.array([r.delay_s - d_nom for r in res.ranges])
    n = err.size
    assert n > 800

    def within(sample, expected):
        se = expected / np.sqrt(2.0 * (n - 1))
        assert abs(np.std(sample, ddof=1) - expected) < 4.0 * se, (np.std(sample), expected)

    within(err, np.hypot(sigma, 0.5 * C_M_S * sigma_d))
    within(jitter, sigma_d)  # the delay the probe really took
    # what is left after the jitter's share c * jitter / 2 is the range noise alone
    within(err - 0.5 * C_M_S * jitter, sigma)
    assert abs(np.mean(err)) < 4.0 * np.std(err) / np.sqrt(n)  # unbiased
    assert abs(np.corrcoef(err, jitter)[0, 1] - 0.45 / 0.550) < 0.05  # share of the variance


def test_round_robin_one_probe_per_tick_and_event_count(setup):
    res, windows = _run(setup, orbiter_fixes=True, probe_fixes=True, interval_s=60.0)
    t_tx = np.array([r.t_tx_s for r in res.ranges])
    assert np.unique(t_tx).size == t_tx.size  # one exchange per tick
    n_pass = sum(w.shape[0] for w in windows.values())
    # one timeout to the tick, one to the reply, one per pass-end estimator
    assert res.n_events == 2 * len(res.ranges) + n_pass
    orb = [f for f in res.fixes if f.kind == "orbiter"]
    assert orb and all(f.n_anchors >= 3 for f in orb)


def test_probe_fix_after_each_pass_with_downsampling(setup):
    res1, windows = _run(setup, seed=2, schedule="simultaneous", orbiter_fixes=False)
    res2, _ = _run(
        setup, seed=2, schedule="simultaneous", orbiter_fixes=False, probe_fix_downsample=2
    )
    p1 = [f for f in res1.fixes if f.kind == "probe" and f.target == "p4"]
    p2 = [f for f in res2.fixes if f.kind == "probe" and f.target == "p4"]
    assert len(p1) == windows[("relay", "p4")].shape[0] == len(p2)
    for a, b in zip(p1, p2, strict=True):
        assert b.n_anchors == (a.n_anchors + 1) // 2
    good = [f for f in p1 if f.status == "ok" and f.n_anchors >= 30]
    assert good and all(f.error_m < 6 * f.crlb_m for f in good)
    assert all(np.isfinite(f.position_m).all() for f in res1.fixes)


def test_config_validation_lists_valid_names():
    with pytest.raises(ValueError, match="round-robin"):
        RangingConfig(schedule="bogus")
    with pytest.raises(ValueError, match="midpoint"):
        RangingConfig(time_tag="bogus")
    with pytest.raises(ValueError, match="interval_s"):
        RangingConfig(interval_s=0.0)
