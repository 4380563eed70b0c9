"""Cramér-Rao bound, PDOP, Fisher information, unit vectors and the closed-form 3x3
eigenvalues against numpy.linalg (issue 17): per fix and in batches, at any scale of the
geometry and of sigma, and on degenerate geometry (flagged, infinite, never NaN)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from relaysim.estimation.bounds import (
    DEFAULT_MAX_CONDITION,
    BoundResult,
    fisher_information,
    pdop,
    range_crlb,
    sym3_eigenvalues,
    unit_vectors,
)


def _geometry(rng, b, m):
    """b targets ~12 km above m anchors spread +-4 km (not coplanar)."""
    p = rng.uniform(-4e3, 4e3, (b, m, 3)) * [1.0, 1.0, 0.4]
    x = rng.uniform(-2e3, 2e3, (b, 3)) + [0.0, 0.0, 1.2e4]
    return p, x


def _h(x, p):
    d = x - p
    return d / np.linalg.norm(d, axis=-1)[:, None]


def _fisher_ref(x, p, sigma):
    h = _h(x, p)
    return (h / np.asarray(sigma, dtype=float)[..., None] ** 2).T @ h


def _pdop_ref(x, p):
    h = _h(x, p)
    return np.sqrt(np.trace(np.linalg.inv(h.T @ h)))


@pytest.mark.parametrize("sigma_kind", ["small", "large", "per-anchor"])
def test_crlb_matches_numpy_per_fix_and_in_a_batch(sigma_kind):
    """B = 5 fixes on M = 4 anchors (B != M): J = sum u u^T / sigma_i^2 and its inverse,
    sqrt(tr J^-1), PDOP and cond(J) by numpy, fix by fix; a batch call equals the calls
    one at a time. sigma = 30 m (J ~ 1e-3 / m^2, all eigenvalues < 1) is not degenerate."""
    rng = np.random.default_rng(1)
    p, x = _geometry(rng, 5, 4)
    sigma = {
        "small": 0.3,
        "large": 30.0,
        "per-anchor": rng.uniform(0.1, 2.0, (5, 4)),
    }[sigma_kind]
    sig = np.broadcast_to(sigma, (5, 4))
    res = range_crlb(x, p, sigma)
    assert isinstance(res, BoundResult)
    assert res.status.shape == res.crlb_m.shape == res.pdop.shape == (5,)
    assert res.cov_m2.shape == res.fisher.shape == (5, 3, 3)
    assert list(res.status) == ["ok"] * 5
    np.testing.assert_allclose(fisher_information(x, p, sigma), res.fisher, rtol=1e-14)
    np.testing.assert_allclose(pdop(x, p), res.pdop, rtol=1e-14)
    for i in range(5):
        j = _fisher_ref(x[i], p[i], sig[i])
        cov = np.linalg.inv(j)
        ev = np.linalg.eigvalsh(j)
        np.testing.assert_allclose(res.fisher[i], j, rtol=1e-12, atol=1e-12 * ev[-1])
        np.testing.assert_allclose(res.cov_m2[i], cov, rtol=1e-7, atol=1e-9 * np.abs(cov).max())
        assert res.crlb_m[i] == pytest.approx(np.sqrt(np.trace(cov)), rel=1e-9)
        assert res.pdop[i] == pytest.approx(_pdop_ref(x[i], p[i]), rel=1e-9)
        assert res.condition[i] == pytest.approx(ev[-1] / ev[0], rel=1e-6)
        one = range_crlb(x[i], p[i], sig[i])
        assert one.status == "ok" and one.crlb_m.shape == ()
        assert float(one.crlb_m) == pytest.approx(res.crlb_m[i], rel=1e-12)
        assert float(one.condition) == pytest.approx(res.condition[i], rel=1e-12)
        assert float(pdop(x[i], p[i])) == pytest.approx(res.pdop[i], rel=1e-12)
    if np.ndim(sigma) == 0:
        np.testing.assert_allclose(res.crlb_m, sigma * res.pdop, rtol=1e-9)


def test_max_condition_is_a_threshold_on_cond_j():
    """cond(J) c by numpy: max_condition 1.01 c accepts the fix, 0.99 c flags it."""
    rng = np.random.default_rng(2)
    p, x = _geometry(rng, 1, 5)
    ev = np.linalg.eigvalsh(_fisher_ref(x[0], p[0], np.full(5, 0.5)))
    c = ev[-1] / ev[0]
    assert c > 10.0
    ok = range_crlb(x[0], p[0], 0.5, max_condition=1.01 * c)
    bad = range_crlb(x[0], p[0], 0.5, max_condition=0.99 * c)
    assert ok.status == "ok" and bad.status == "degenerate"
    assert np.isinf(bad.crlb_m) and np.isinf(bad.pdop) and np.isinf(bad.condition)
    assert np.all(np.isinf(bad.cov_m2))
    assert np.isfinite(pdop(x[0], p[0], max_condition=1.01 * c))
    assert np.isinf(pdop(x[0], p[0], max_condition=0.99 * c))
    assert DEFAULT_MAX_CONDITION == 1e12


def test_a_condition_equal_to_max_condition_is_degenerate():
    """Six anchors on the axes at equal distance: J = 2 I / sigma^2, cond(J) = 1 exactly;
    max_condition = 1 is the first value that rejects it (accepted only below)."""
    axes = np.vstack([np.eye(3), -np.eye(3)]) * 1e3
    at = range_crlb(np.zeros(3), axes, 0.5, max_condition=1.0)
    above = range_crlb(np.zeros(3), axes, 0.5, max_condition=1.0 + 1e-9)
    assert at.status == "degenerate" and np.isinf(at.crlb_m)
    assert above.status == "ok" and above.crlb_m == pytest.approx(0.5 * np.sqrt(1.5))


@pytest.mark.parametrize("bad", [0.0, -0.3, np.array([0.3, 0.0, 0.3, 0.3])])
def test_sigma_must_be_positive(bad):
    rng = np.random.default_rng(3)
    p, x = _geometry(rng, 1, 4)
    with pytest.raises(ValueError) as err:
        range_crlb(x[0], p[0], bad)
    assert str(err.value) == f"range_sigma_m must be > 0, got {bad!r}"


def test_six_anchors_on_the_axes_analytic_pdop():
    """Anchors at +-L on each axis seen from the centre: H^T H = 2 I, PDOP = sqrt(3/2)."""
    a = 1e4 * np.vstack([np.eye(3), -np.eye(3)])
    assert pdop(np.zeros(3), a) == pytest.approx(np.sqrt(1.5), rel=1e-12)
    x = np.zeros((2, 3))
    np.testing.assert_allclose(pdop(x, np.broadcast_to(a, (2, 6, 3))), np.sqrt(1.5), rtol=1e-12)


def test_degenerate_geometry_is_infinite_never_nan():
    """Target in the plane of 3 anchors, anchors on a line, 2 anchors, the target on the
    line of its anchors: status degenerate, infinite bound, PDOP and condition; and
    no floating-point error on the way (np.errstate(all="raise"))."""
    tri = np.array([[0.0, 0, 0], [1000, 0, 0], [0, 1000, 0]])
    line = np.array([[0.0, 0, 0], [1000, 0, 0], [2500, 0, 0], [4000, 0, 0]])
    cases = [
        (np.array([3000.0, 2500.0, 0.0]), tri),
        (np.array([800.0, 4000.0, 9000.0]), line),
        (np.array([800.0, 4000.0, 9000.0]), tri[:2]),
        (np.array([-5000.0, 0.0, 0.0]), line),
        (np.array([800.0, 4000.0, 9000.0]), np.zeros((4, 3))),
    ]
    with np.errstate(all="raise"):
        for x, p in cases:
            res = range_crlb(x, p, 0.3)
            assert res.status == "degenerate", (x, p)
            assert np.isinf(res.crlb_m) and np.isinf(res.pdop) and np.isinf(res.condition)
            assert np.all(np.isinf(res.cov_m2))
            assert np.isinf(pdop(x, p))
        np.testing.assert_array_equal(sym3_eigenvalues(np.zeros((2, 3, 3))), np.zeros((2, 3)))


def test_ranges_all_from_one_anchor_position_are_degenerate():
    """Every range taken from one point (an orbiter hovering in the body frame): J =
    n u u^T / sigma^2 has rank 1, so the bound is infinite, at 300 random positions; the
    closed-form eigenvalues of such matrices stay ascending, the two lower ones ~eps x
    l_max. (Bug: the smaller root product / middle of two round-off terms came out
    ~0.1 l_max, so a singular J passed as ok and np.linalg.inv raised.)"""
    rng = np.random.default_rng(4)
    for _ in range(300):
        x = rng.normal(size=3) * 1e4
        p = np.repeat(rng.normal(size=(1, 3)) * 1e4, 4, axis=0)
        res = range_crlb(x, p, 0.3)
        assert res.status == "degenerate" and np.isinf(res.crlb_m)
        assert np.isinf(pdop(x, p))
    u = rng.normal(size=(5000, 3)) * np.exp(rng.uniform(-8.0, 8.0, (5000, 1)))
    lam = sym3_eigenvalues(np.einsum("bi,bj->bij", u, u))
    lmax = np.sum(u * u, axis=1)
    np.testing.assert_allclose(lam[:, 2], lmax, rtol=1e-14)
    assert np.all(lam[:, 1] <= 1e-12 * lmax) and np.all(lam[:, 0] <= lam[:, 1])
    assert np.all(lam[:, 0] >= 0.0)


def test_unit_vectors_zero_at_an_anchor_unit_elsewhere_any_scale():
    """64 anchors (the output array is large enough to come from malloc, not numpy's
    small-block cache), the target at the first one: that row exactly 0, every other
    row d / |d|. Anchors within 0.5 m of the target: still unit vectors, so PDOP is that
    of the same geometry at 1 km. Batched targets (B, 3) with anchors (B, M, 3)."""
    rng = np.random.default_rng(5)
    p = rng.normal(size=(64, 3)) * 1e3
    for _ in range(3):
        u = unit_vectors(p[0], p)
        np.testing.assert_array_equal(u[0], [0.0, 0.0, 0.0])
        np.testing.assert_allclose(u[1:], _h(p[0], p[1:]), rtol=1e-14)
    q, x = _geometry(rng, 3, 5)
    s = 0.5 / 1.5e4  # every distance below 0.5 m
    us = unit_vectors(s * x, s * q)
    np.testing.assert_allclose(np.linalg.norm(us, axis=-1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(us, unit_vectors(x, q), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(pdop(s * x, s * q), pdop(x, q), rtol=1e-8)
    np.testing.assert_allclose(range_crlb(s * x, s * q, 0.3).pdop, pdop(x, q), rtol=1e-8)
    for i in range(3):
        np.testing.assert_allclose(us[i], _h(s * x[i], s * q[i]), rtol=1e-12)


def test_integer_sigma_acts_as_float():
    """sigma as int16 (200 m: its square overflows int16) is taken as the number 200."""
    rng = np.random.default_rng(6)
    p, x = _geometry(rng, 2, 4)
    sig = np.full((2, 4), 200, dtype=np.int16)
    np.testing.assert_array_equal(fisher_information(x, p, sig), fisher_information(x, p, 200.0))
    res = range_crlb(x, p, sig)
    np.testing.assert_allclose(res.crlb_m, 200.0 * pdop(x, p), rtol=1e-9)


# --- sym3_eigenvalues ----------------------------------------------------------------


def test_eigenvalues_at_any_scale():
    """A A^T + small ridge scaled by 10^k, k = -12 .. 12 (Fisher matrices of sigma from
    1 um to 1 Mm): numpy.linalg.eigvalsh to 1e-9 of l_max."""
    rng = np.random.default_rng(7)
    a = rng.normal(size=(200, 3, 3))
    m = a @ np.swapaxes(a, 1, 2) + 0.01 * np.eye(3)
    for k in range(-12, 13, 3):
        mk = 10.0**k * m
        ref = np.linalg.eigvalsh(mk)
        got = sym3_eigenvalues(mk)
        err = np.abs(got - ref).max(axis=1) / ref[:, -1]
        assert err.max() < 1e-9


@pytest.mark.parametrize(
    "lam", [(1.0, 2.0, 2.0), (1.0, 1.0, 2.0), (3.0, 3.0, 3.0), (0.0, 5.0, 5.0)]
)
def test_eigenvalues_of_repeated_roots_under_rotation(lam):
    """R diag(lam) R^T for 2000 random rotations: repeated roots put the cubic's angle
    at its ends (cos 3 phi = +-1), where round-off must not make arccos NaN; within the
    method's sqrt(eps) at repeated roots (1e-7 of l_max)."""
    rot = Rotation.random(2000, random_state=11).as_matrix()
    m = np.einsum("bij,j,bkj->bik", rot, np.array(lam), rot)
    m = 0.5 * (m + np.swapaxes(m, 1, 2))
    got = sym3_eigenvalues(m)
    assert np.isfinite(got).all()
    np.testing.assert_allclose(got, np.broadcast_to(np.sort(lam), got.shape), atol=1e-7 * max(lam))
