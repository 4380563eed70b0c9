"""Trilateration and CRLB: exact recovery, degenerate geometry, scipy cross-check, Monte Carlo."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relaysim.estimation.bounds import range_crlb, sym3_eigenvalues
from relaysim.estimation.least_squares import least_squares_fix
from relaysim.estimation.trilateration import (
    gauss_newton_batch,
    lls_batch,
    three_sphere_batch,
    trilaterate,
)

UM = 1e-6
ANCHORS = np.array([[0.0, 0, 0], [4000, 0, 300], [0, 4000, -200], [3000, 3000, 800]])
TARGET = np.array([1500.0, 1200.0, 15000.0])


def _ranges(x, p):
    return np.linalg.norm(x - p, axis=-1)


@pytest.mark.parametrize("method", ["lls", "gauss-newton"])
def test_noise_free_recovers_target(method):
    res = trilaterate(ANCHORS, _ranges(TARGET, ANCHORS), method, x0_m=None)
    assert res.status == "ok"
    assert np.linalg.norm(res.position_m - TARGET) < 1 * UM


@pytest.mark.parametrize("side", [+1.0, -1.0])
def test_three_anchors_prior_picks_the_mirror(side):
    p = ANCHORS[:3]
    plane_n = np.cross(p[1] - p[0], p[2] - p[0])
    target = p.mean(0) + side * 9000.0 * plane_n / np.linalg.norm(plane_n) + [300, -200, 0]
    r = _ranges(target, p)
    res = three_sphere_batch(p[None], r[None], prior_normal=side * plane_n)
    assert res.status[0] == "ok"
    np.testing.assert_allclose(res.position_m[0], target, atol=1e-6)
    gn = trilaterate(p, r, "gauss-newton", prior_normal=side * plane_n)
    np.testing.assert_allclose(gn.position_m, target, atol=1e-6)
    amb = three_sphere_batch(p[None], r[None])  # no prior: flagged, not silently guessed
    assert amb.status[0] == "degenerate"


def _assert_flagged(res):
    assert res.status != "ok"
    assert np.all(np.isfinite(res.position_m))
    assert not np.isnan(res.pdop)


def test_degenerate_geometry_is_flagged_never_nan():
    line = np.array([[0.0, 0, 0], [1000, 0, 0], [2000, 0, 0], [3000, 0, 0]])
    x = np.array([500.0, 7000, 2000])
    for method in ("lls", "gauss-newton"):
        _assert_flagged(trilaterate(line, _ranges(x, line), method, x0_m=x + 50))
    plane = np.array([[0.0, 0, 0], [1000, 0, 0], [0, 1000, 0], [1000, 1000, 0]])
    _assert_flagged(trilaterate(plane, _ranges(x, plane), "lls"))
    # target in the plane of 3 anchors (orbiter in the probes' plane)
    tri = plane[:3]
    xin = np.array([3000.0, 2500.0, 0.0])
    _assert_flagged(trilaterate(tri, _ranges(xin, tri), "gauss-newton", x0_m=xin + [5, 5, 0]))
    # fewer than 3 ranges
    res = trilaterate(tri[:2], _ranges(x, tri[:2]), "gauss-newton")
    assert res.status == "too-few-anchors"
    _assert_flagged(res)
    with pytest.raises(ValueError, match="gauss-newton"):
        trilaterate(tri, _ranges(x, tri), "bogus")


def test_gn_batch_equals_scipy_least_squares():
    rng = np.random.default_rng(7)
    b = 60
    p = rng.uniform(-5e3, 5e3, (b, 5, 3))
    x = rng.uniform(-5e3, 5e3, (b, 3)) + [0, 0, 1.5e4]
    r = _ranges(x[:, None], p) + rng.normal(0, 0.5, (b, 5))
    x0 = x + rng.normal(0, 100, (b, 3))
    res = gauss_newton_batch(p, r, x0_m=x0, tol_m=1e-10)
    well = res.condition < 1e4  # well-conditioned cases
    assert well.sum() > 40
    for i in np.flatnonzero(well):
        ref = least_squares_fix(p[i], r[i], x0[i])
        assert res.status[i] == "ok" and ref.status == "ok"
        assert np.linalg.norm(res.position_m[i] - ref.position_m) < 1 * UM


def lls_covariance_m2(x_m, anchors_m, sigma_m):
    """Covariance (3, 3) [m^2] of the LLS fix by first-order error propagation.

    x - p_1 = K b with K = (A^T A)^-1 A^T, A = [p_i - p_1], b_i = 1/2 (|p_i - p_1|^2 +
    r_1^2 - r_i^2); r = rho + n gives db_i = rho_1 n_1 - rho_i n_i (+ (n_1^2 - n_i^2)/2,
    ~sigma/rho smaller), so cov = sigma^2 K G G^T K^T with G = [rho_1 | -diag(rho_i)].
    """
    p = np.asarray(anchors_m, dtype=float)
    rho = np.linalg.norm(x_m - p, axis=-1)
    a = p[1:] - p[0]
    k = np.linalg.solve(a.T @ a, a.T)
    g = np.hstack([np.full((len(p) - 1, 1), rho[0]), -np.diag(rho[1:])])
    kg = k @ g
    return sigma_m**2 * kg @ kg.T


def rms_band(cov_m2, n_runs, k_se=4.0):
    """(expected RMS, half-width) of the RMS of n_runs 3-d Gaussian errors of covariance
    cov_m2: Var(|e|^2) = 2 tr(C^2), so the mean square has relative standard error
    sqrt(2 tr C^2) / (tr C sqrt(n)) and the RMS half of it; the band is k_se of those."""
    tr = np.trace(cov_m2)
    rel = 0.5 * np.sqrt(2.0 * np.trace(cov_m2 @ cov_m2)) / tr / np.sqrt(n_runs)
    return np.sqrt(tr), k_se * rel * np.sqrt(tr)


def test_monte_carlo_gn_at_crlb_lls_at_its_error_propagation():
    """4000 runs, sigma = 0.316 m, probes nearly coplanar (on a curved surface).

    Gauss-Newton is efficient here (range 12 km >> its ~1 m errors: no nonlinear bias):
    its RMS is sqrt(tr J^-1) within sampling error, two-sided. LLS is exactly linear in b,
    which is quadratic in the noise: its RMS is that of the propagated covariance
    (:func:`lls_covariance_m2`), two-sided, well above the CRLB in this geometry.
    """
    rng = np.random.default_rng(3)
    n, sigma = 4000, np.sqrt(0.1)
    p = np.array([[0.0, 0, 0], [3000, 0, -400], [-1500, 2600, -400], [-1500, -2600, -400]])
    x = np.array([800.0, 300.0, 12000.0])
    r = _ranges(x, p)[None] + rng.normal(0, sigma, (n, 4))
    pb = np.broadcast_to(p, (n, 4, 3))
    bound = range_crlb(x, p, sigma)
    gn = gauss_newton_batch(pb, r, x0_m=x + [20, -20, 30], iterations=10)
    lls = lls_batch(pb, r)
    assert gn.ok.all() and lls.ok.all()
    for res, cov in ((gn, bound.cov_m2), (lls, lls_covariance_m2(x, p, sigma))):
        err = res.position_m - x
        expected, half = rms_band(cov, n)
        rms = np.sqrt(np.mean(np.sum(err**2, axis=1)))
        assert abs(rms - expected) < half, (res.method, rms, expected, half)
        # unbiased: each axis' mean within 4 standard errors
        assert np.all(np.abs(err.mean(axis=0)) < 4.0 * np.sqrt(np.diag(cov) / n)), res.method
    assert np.sqrt(np.trace(lls_covariance_m2(x, p, sigma))) > 1.5 * bound.crlb_m


def test_crlb_analytic_six_anchors():
    """Anchors at +-L on each axis: J = 2 I / sigma^2, so crlb = sigma sqrt(3/2)."""
    a = 1e4 * np.vstack([np.eye(3), -np.eye(3)])
    b = range_crlb(np.zeros(3), a, 0.5)
    assert b.status == "ok"
    assert abs(b.crlb_m - 0.5 * np.sqrt(1.5)) < 1e-12
    assert abs(b.pdop - np.sqrt(1.5)) < 1e-12
    np.testing.assert_allclose(b.cov_m2, 0.125 * np.eye(3), atol=1e-15)
    deg = range_crlb(np.array([0.0, 0, 5]), a[:2] * [1, 1, 0], 0.5)
    assert deg.status == "degenerate" and np.isinf(deg.crlb_m)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3), min_size=9, max_size=9))
def test_sym3_eigenvalues_match_numpy(vals):
    m = np.array(vals).reshape(3, 3)
    m = m @ m.T
    ref = np.linalg.eigvalsh(m)
    np.testing.assert_allclose(sym3_eigenvalues(m), ref, atol=1e-9 * max(ref[-1], 1.0))
