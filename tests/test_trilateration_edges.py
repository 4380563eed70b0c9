"""Trilateration edge cases, each against an independent reference (issue 17).

References: the noise-free truth, closed-form geometry (the mirror about the anchors'
plane, the foot of the target on a line of anchors, the in-plane radical point), a plain
numpy Gauss-Newton loop and numpy LLS (lstsq), numpy.linalg for PDOP / condition number,
and invariants: a batch equals its fixes one at a time, chunking and threads change
nothing, a geometry scaled by s gives fixes scaled by s, inputs of any numeric dtype act
as their float64 values.
"""

import threading
import time
import warnings

import numpy as np
import pytest

import relaysim.estimation.direct as direct
import relaysim.estimation.fixes as fixes
import relaysim.estimation.trilateration as tri
from relaysim.estimation.direct import _solve_sym3
from relaysim.estimation.fixes import FIX_STATUSES, BatchFixResult, FixResult
from relaysim.estimation.least_squares import least_squares_batch, least_squares_fix
from relaysim.estimation.trilateration import (
    gauss_newton_batch,
    lls_batch,
    three_sphere_batch,
    trilaterate,
    trilaterate_batch,
)

SIGMA = 0.316
# four non-coplanar anchors (probes ~1-4 km apart) and a target 15 km out
ANCHORS = np.array([[0.0, 0, 0], [4000, 0, 300], [0, 4000, -200], [3000, 3000, 800]])
TARGET = np.array([1500.0, 1200.0, 15000.0])
DEGENERATE_MSG = "geometry degenerate (condition number of H^T H above 1e+12)"
MIRROR_MSG = "two mirror solutions: give prior_r_m or prior_normal"
COLLINEAR_MSG = "anchors collinear: the three spheres meet in a circle"
COPLANAR_MSG = "anchors coplanar or collinear: A^T A singular (use >= 4 non-coplanar anchors)"


def _ranges(x, p):
    return np.linalg.norm(np.asarray(x)[..., None, :] - p, axis=-1)


def _unit(x, p):
    d = x - p
    return d / np.linalg.norm(d, axis=-1)[:, None]


def _pdop_ref(x, p):
    """sqrt(tr (H^T H)^-1), H rows the unit vectors anchor -> x (numpy.linalg)."""
    h = _unit(x, p)
    return np.sqrt(np.trace(np.linalg.inv(h.T @ h)))


def _cond_ref(x, p):
    h = _unit(x, p)
    ev = np.linalg.eigvalsh(h.T @ h)
    return ev[-1] / ev[0]


def _lls_ref(p, r):
    """A (x - p1) = b by numpy lstsq (seed 000 eqs. 2-4)."""
    a = p[1:] - p[0]
    b = 0.5 * (np.sum(a * a, axis=1) + r[0] ** 2 - r[1:] ** 2)
    return p[0] + np.linalg.lstsq(a, b, rcond=None)[0]


def _gn_ref(p, r, x0, tol_m, max_iterations=50):
    """Plain Gauss-Newton with numpy.linalg.solve: (x, steps taken, step norms)."""
    x = np.array(x0, dtype=float)
    norms = []
    for _ in range(max_iterations):
        h = _unit(x, p)
        f = np.linalg.norm(x - p, axis=1) - r
        step = np.linalg.solve(h.T @ h, h.T @ f)
        x = x - step
        norms.append(np.linalg.norm(step))
        if norms[-1] <= tol_m:
            break
    return x, len(norms), norms


def _geometry(rng, b, m, noise_m=0.5):
    """b fixes with m anchors spread +-5 km and a target ~15 km out, noisy ranges."""
    p = rng.uniform(-5e3, 5e3, (b, m, 3)) * [1.0, 1.0, 0.3]
    x = rng.uniform(-3e3, 3e3, (b, 3)) + [0.0, 0.0, 1.5e4]
    return p, x, _ranges(x, p) + rng.normal(0.0, noise_m, (b, m))


def _mirror_case(rng, side, height_m=8000.0, offset_m=(0.0, 0.0, 0.0)):
    """Three anchors in a random plane, the target `side` x height_m off it; returns
    (anchors, target, unit normal n = (p2 - p1) x (p3 - p1) / |...|)."""
    p = rng.uniform(-4e3, 4e3, (3, 3)) + np.asarray(offset_m)
    n = np.cross(p[1] - p[0], p[2] - p[0])
    n /= np.linalg.norm(n)
    foot = p.mean(axis=0) + rng.uniform(-1e3, 1e3, 3)
    foot -= np.dot(foot - p[0], n) * n  # in the plane
    return p, foot + side * height_m * n, n


# --- result fields --------------------------------------------------------------------


def _assert_fields(res, x_ref, p, r, sigma, method):
    """Every field of a batch of ok fixes against its definition, and fix(i) likewise."""
    b, m = r.shape
    assert isinstance(res, BatchFixResult)
    assert res.method == method and res.n_anchors == m and res.message == "ok"
    assert res.status.shape == (b,) and set(res.status) == {"ok"} and res.ok.all()
    assert res.iterations.shape == (b,) and np.issubdtype(res.iterations.dtype, np.integer)
    np.testing.assert_allclose(res.position_m, x_ref, rtol=0, atol=1e-6)
    x = res.position_m
    pd = np.array([_pdop_ref(x[i], p[i]) for i in range(b)])
    np.testing.assert_allclose(res.pdop, pd, rtol=1e-9)
    cond = np.array([_cond_ref(x[i], p[i]) for i in range(b)])
    np.testing.assert_allclose(res.condition, cond, rtol=1e-6)
    rms = np.sqrt(np.mean((np.linalg.norm(x[:, None] - p, axis=-1) - r) ** 2, axis=1))
    np.testing.assert_allclose(res.residual_rms_m, rms, rtol=1e-6, atol=1e-9)
    if sigma is None:
        assert res.crlb_m is None
    else:
        np.testing.assert_allclose(res.crlb_m, sigma * pd, rtol=1e-9)
    for i in range(b):
        f = res.fix(i)
        assert isinstance(f, FixResult) and f.ok
        assert (f.status, f.message, f.method, f.n_anchors) == ("ok", "ok", method, m)
        assert f.iterations == res.iterations[i] and isinstance(f.iterations, int)
        assert f.pdop == res.pdop[i] and f.condition == res.condition[i]
        assert f.residual_rms_m == res.residual_rms_m[i]
        assert f.crlb_m == (None if sigma is None else res.crlb_m[i])
        np.testing.assert_array_equal(f.position_m, res.position_m[i])
        f.position_m[:] = 0.0  # a copy: the batch is untouched
        assert np.all(res.position_m[i] == x[i])


@pytest.mark.parametrize("sigma", [None, SIGMA])
def test_fields_of_ok_fixes_match_their_definitions(sigma):
    """B = 7 noisy fixes on 5 anchors: GN against a plain numpy GN loop, LLS against
    numpy lstsq; PDOP, condition number and residual RMS recomputed with numpy at the
    returned position; crlb = sigma x PDOP; fix(i) carries the i-th entry of each."""
    rng = np.random.default_rng(21)
    p, x, r = _geometry(rng, 7, 5)
    gn = gauss_newton_batch(p, r, x0_m=x + 200.0, tol_m=1e-9, range_sigma_m=sigma)
    ref = np.array([_gn_ref(p[i], r[i], x[i] + 200.0, 1e-9)[0] for i in range(7)])
    _assert_fields(gn, ref, p, r, sigma, "gauss-newton")
    assert np.all(gn.iterations >= 2)
    lls = lls_batch(p, r, range_sigma_m=sigma)
    ref = np.array([_lls_ref(p[i], r[i]) for i in range(7)])
    _assert_fields(lls, ref, p, r, sigma, "lls")
    assert np.all(lls.iterations == 0)


@pytest.mark.parametrize("sigma", [None, SIGMA])
def test_fields_of_three_anchor_fixes(sigma):
    """Three anchors (closed form): the truth, 0 iterations, method "three-sphere", and
    "lls" when reached through lls_batch (with its prior, sigma and max_condition)."""
    rng = np.random.default_rng(4)
    cases = [_mirror_case(rng, s) for s in (1.0, -1.0, 1.0, -1.0)]
    p = np.array([c[0] for c in cases])
    x = np.array([c[1] for c in cases])
    r = np.linalg.norm(x[:, None] - p, axis=-1)
    pr = x + rng.uniform(-500.0, 500.0, x.shape)
    ts = three_sphere_batch(p, r, prior_r_m=pr, range_sigma_m=sigma)
    _assert_fields(ts, x, p, r, sigma, "three-sphere")
    assert np.all(ts.iterations == 0)
    normals = np.array([s * c[2] for s, c in zip((1, -1, 1, -1), cases, strict=True)])
    for kw in ({"prior_r_m": pr}, {"prior_normal": normals}):
        lls = lls_batch(p, r, range_sigma_m=sigma, **kw)
        _assert_fields(lls, x, p, r, sigma, "lls")
        assert np.all(lls.iterations == 0)
    tight = lls_batch(p, r, prior_r_m=pr, max_condition=1.0)  # nothing passes cond < 1
    assert set(tight.status) == {"degenerate"} and tight.message == DEGENERATE_MSG.replace(
        "1e+12", "1"
    )


def test_fix_message_is_the_batch_message_only_for_fixes_not_ok():
    """Fix 0 starts at the truth (converges), fix 1 three km off with 2 iterations (not
    converged): the batch message is the not-converged one, fix(0) says "ok"."""
    p = np.broadcast_to(ANCHORS, (2, 4, 3))
    r = np.broadcast_to(_ranges(TARGET, ANCHORS), (2, 4))
    x0 = np.array([TARGET, TARGET + [3000.0, -2000.0, 1000.0]])
    res = gauss_newton_batch(p, r, x0_m=x0, max_iterations=2)
    assert list(res.status) == ["ok", "not-converged"]
    assert res.message == "step still above 1e-06 m after 2 iterations"
    assert res.fix(0).message == "ok" and res.fix(1).message == res.message
    assert res.fix(0).iterations == 1 and res.fix(1).iterations == 2


def test_statuses_are_the_documented_ones():
    assert FIX_STATUSES == ("ok", "degenerate", "not-converged", "too-few-anchors")


# --- too few ranges -------------------------------------------------------------------


def _too_few_cases():
    """(method, callable(p, r, x0, sigma) -> BatchFixResult or [FixResult], uses x0)"""

    def ls(p, r, x0, sigma):
        fixes = [least_squares_fix(p[i], r[i], x0[i], range_sigma_m=sigma) for i in range(len(p))]
        return fixes

    return [
        ("three-sphere", lambda p, r, x0, s: three_sphere_batch(p, r, range_sigma_m=s), False),
        ("lls", lambda p, r, x0, s: lls_batch(p, r, range_sigma_m=s), False),
        ("gauss-newton", lambda p, r, x0, s: gauss_newton_batch(p, r, range_sigma_m=s), False),
        (
            "gauss-newton",
            lambda p, r, x0, s: gauss_newton_batch(p, r, x0_m=x0, range_sigma_m=s),
            True,
        ),
        ("least-squares", ls, True),
    ]


@pytest.mark.parametrize("sigma", [None, SIGMA])
@pytest.mark.parametrize("case", range(5))
def test_too_few_ranges(case, sigma):
    """B = 4 fixes with 2 ranges each: status too-few-anchors, message naming the method
    and the counts, position at the initial guess (else the anchors' centroid), infinite
    PDOP, bound and condition, zero iterations and residual."""
    method, fn, uses_x0 = _too_few_cases()[case]
    rng = np.random.default_rng(case)
    p = rng.uniform(-5e3, 5e3, (4, 2, 3))
    r = rng.uniform(1e4, 2e4, (4, 2))
    x0 = [[1, 2, 3], [4, 5, 6], [7, 8, 9], [10, 11, 12]]  # integers: given as a list
    out = fn(p, r, np.array(x0), sigma)
    fixes = out if isinstance(out, list) else [out.fix(i) for i in range(4)]
    if not isinstance(out, list):
        assert out.status.shape == (4,) and out.position_m.shape == (4, 3)
        assert np.issubdtype(out.iterations.dtype, np.integer)
        assert (out.crlb_m is None) == (sigma is None)
    expected = np.array(x0, dtype=float) if uses_x0 else p.mean(axis=1)
    for i, f in enumerate(fixes):
        assert f.status == "too-few-anchors" and f.method == method and f.n_anchors == 2
        assert f.message == f"{method} needs at least 3 ranges, got 2"
        assert f.position_m.dtype == np.float64
        np.testing.assert_array_equal(f.position_m, expected[i])
        assert f.iterations == 0 and f.residual_rms_m == 0.0
        assert np.isinf(f.pdop) and np.isinf(f.condition)
        assert f.crlb_m is None if sigma is None else np.isinf(f.crlb_m)


def test_least_squares_fix_too_few_takes_a_list_x0():
    f = least_squares_fix(ANCHORS[:2], _ranges(TARGET, ANCHORS[:2]), [1, 2, 3])
    assert f.status == "too-few-anchors" and f.position_m.dtype == np.float64
    np.testing.assert_array_equal(f.position_m, [1.0, 2.0, 3.0])


# --- three spheres: mirror choice, in-plane, collinear --------------------------------


def test_prior_picks_the_mirror_per_fix_in_a_batch():
    """Six random planes (anchors offset far from the origin), targets alternately on
    either side: prior_r_m near the target, prior_normal tilted by up to ~60 degrees
    from the target's side, per fix (B, 3), pick the target; each exactly as alone."""
    rng = np.random.default_rng(8)
    sides = np.array([1.0, -1.0, -1.0, 1.0, 1.0, -1.0])
    cases = [_mirror_case(rng, s, offset_m=(2e5, -1e5, 3e4)) for s in sides]
    p = np.array([c[0] for c in cases])
    x = np.array([c[1] for c in cases])
    n = np.array([c[2] for c in cases])
    r = np.linalg.norm(x[:, None] - p, axis=-1)
    pr = x + rng.uniform(-3e3, 3e3, x.shape)
    tilt = np.cross(n, rng.normal(size=(6, 3)))
    tilt *= 1.5 / np.linalg.norm(tilt, axis=1)[:, None]
    nr = sides[:, None] * (n + tilt)
    for kw in ({"prior_r_m": pr}, {"prior_normal": nr}):
        res = three_sphere_batch(p, r, **kw)
        np.testing.assert_allclose(res.position_m, x, atol=1e-6)
        for i in range(6):
            one = three_sphere_batch(p[i : i + 1], r[i : i + 1], **{k: v[i] for k, v in kw.items()})
            np.testing.assert_allclose(one.position_m[0], x[i], atol=1e-6)
    # one (3,) prior_normal, +z, for the whole batch: each fix on the plane's +z side
    up = three_sphere_batch(p, r, prior_normal=[0.0, 0.0, 1.0])
    mirror = x - 2.0 * 8000.0 * sides[:, None] * n
    want = np.where((sides * n[:, 2] > 0.0)[:, None], x, mirror)
    np.testing.assert_allclose(up.position_m, want, atol=1e-6)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_prior_half_a_metre_off_the_plane_still_picks_its_side(side):
    """prior_r_m 0.5 m off the anchors' plane on the target's side: that mirror is nearer
    (by 1 m), so it wins; Gauss-Newton with a prior_r_m on that side lands there too."""
    rng = np.random.default_rng(3)
    p, x, n = _mirror_case(rng, side)
    r = _ranges(x, p)
    foot = x - side * 8000.0 * n
    res = three_sphere_batch(p[None], r[None], prior_r_m=foot + side * 0.5 * n)
    np.testing.assert_allclose(res.position_m[0], x, atol=1e-6)
    gn = trilaterate(p, r, "gauss-newton", prior_r_m=x + 300.0 * side * n)
    assert gn.status == "ok"
    np.testing.assert_allclose(gn.position_m, x, atol=1e-6)


def test_target_near_the_plane_and_spheres_that_miss():
    """Target 0.5 m off the plane of three km-spaced anchors: without a prior both
    mirrors (1 m apart) are candidates, flagged; with one, the truth (0.5 m off, not
    1 m). Ranges too short for the spheres to meet: the in-plane point where the two
    radical planes cross the anchors' plane (a 3x3 linear solve), never NaN."""
    rng = np.random.default_rng(6)
    p, x, n = _mirror_case(rng, 1.0, height_m=0.5)
    r = _ranges(x, p)
    amb = three_sphere_batch(p[None], r[None])
    assert amb.status[0] == "degenerate" and amb.message == MIRROR_MSG
    h = np.dot(amb.position_m[0] - p[0], n)
    assert abs(abs(h) - 0.5) < 1e-6
    res = three_sphere_batch(p[None], r[None], prior_normal=n, range_sigma_m=SIGMA)
    assert res.status[0] == "ok" and res.message == "ok"
    np.testing.assert_allclose(res.position_m[0], x, atol=1e-6)
    short = r - 300.0
    a = np.vstack([2.0 * (p[1] - p[0]), 2.0 * (p[2] - p[0]), n])
    b = [
        short[0] ** 2 - short[1] ** 2 + p[1] @ p[1] - p[0] @ p[0],
        short[0] ** 2 - short[2] ** 2 + p[2] @ p[2] - p[0] @ p[0],
        n @ p[0],
    ]
    radical = np.linalg.solve(a, b)
    assert np.linalg.norm(radical - p[0]) > short[0]  # the spheres miss each other
    for kw in ({}, {"prior_normal": n}, {"prior_r_m": x}):
        miss = three_sphere_batch(p[None], short[None], **kw)
        np.testing.assert_allclose(miss.position_m[0], radical, atol=1e-6)


def test_collinear_anchors_are_flagged_at_the_foot_of_the_target():
    """Anchors on one line: the spheres meet in a circle about it, whose centre, the
    foot of the target on the line, is the (flagged) fix. Also three coincident anchors
    and anchors off a line by 2e-8 m over 2.5 km (1e-11 relative): collinear, with or
    without a prior."""
    base = np.array([[0.0, 0, 0], [1000, 0, 0], [2500, 0, 0]]) + [7.0, -3.0, 2.0]
    x = np.array([800.0, 4000.0, 9000.0])
    foot = np.array([x[0], -3.0, 2.0])
    for kw in ({}, {"prior_r_m": x}, {"prior_normal": [0.0, 0.0, 1.0]}):
        res = three_sphere_batch(base[None], _ranges(x, base)[None], **kw)
        assert res.status[0] == "degenerate" and res.message == COLLINEAR_MSG
        np.testing.assert_allclose(res.position_m[0], foot, atol=1e-6)
    same = np.repeat(base[:1], 3, axis=0)
    res = three_sphere_batch(same[None], _ranges(x, same)[None], prior_r_m=x)
    assert res.status[0] == "degenerate" and res.message == COLLINEAR_MSG
    assert np.isfinite(res.position_m).all()
    bent = base + [[0.0, 0.0, 0.0], [0.0, 2e-8, 0.0], [0.0, 0.0, 0.0]]
    res = three_sphere_batch(bent[None], _ranges(x, bent)[None], prior_r_m=x)
    assert res.status[0] == "degenerate" and res.message == COLLINEAR_MSG


def test_degenerate_and_ok_messages():
    """The messages a user reads: ok batches say "ok"; GN on a target in the plane of
    its three anchors says why (condition number); LLS on coplanar anchors too."""
    r = _ranges(TARGET, ANCHORS)[None]
    for res in (
        gauss_newton_batch(ANCHORS[None], r),
        gauss_newton_batch(ANCHORS[None], r, iterations=3),
        lls_batch(ANCHORS[None], r),
        three_sphere_batch(ANCHORS[None, :3], r[:, :3], prior_normal=[0, 0, 1]),
    ):
        assert res.message == "ok" and res.status[0] == "ok"
    tri3 = np.array([[0.0, 0, 0], [1000, 0, 0], [0, 1000, 0]])
    xin = np.array([3000.0, 2500.0, 0.0])
    gn = gauss_newton_batch(tri3[None], _ranges(xin, tri3)[None], x0_m=xin + [5, 5, 0])
    assert gn.status[0] == "degenerate" and gn.message == DEGENERATE_MSG
    flat = ANCHORS * [1.0, 1.0, 0.0]
    lls = lls_batch(flat[None], _ranges(TARGET, flat)[None])
    assert lls.status[0] == "degenerate" and lls.message == COPLANAR_MSG


def test_lls_with_three_anchors_is_the_three_sphere_fix():
    rng = np.random.default_rng(12)
    p, x, n = _mirror_case(rng, -1.0)
    r = _ranges(x, p)
    res = lls_batch(p[None], r[None], prior_r_m=x + 100.0)
    assert res.status[0] == "ok" and res.method == "lls"
    np.testing.assert_allclose(res.position_m[0], x, atol=1e-6)
    res = trilaterate(p, r, "lls", prior_normal=-n)
    assert res.status == "ok" and res.method == "lls"
    np.testing.assert_allclose(res.position_m, x, atol=1e-6)


# --- unusable inputs: never NaN --------------------------------------------------------


def test_a_nan_range_gives_a_flagged_fix_at_the_centroid():
    """One lost range (NaN) in the second of three fixes: that fix is not ok and sits at
    its anchors' centroid, like a fix with too few ranges; the others are untouched."""
    p = np.broadcast_to(ANCHORS, (3, 4, 3)).copy()
    p[1] += [100.0, -50.0, 20.0]
    r = np.linalg.norm(TARGET - p, axis=-1)
    r[1, 2] = np.nan
    for res in (lls_batch(p, r), gauss_newton_batch(p, r), gauss_newton_batch(p, r, iterations=4)):
        assert res.status[1] != "ok" and list(res.status[[0, 2]]) == ["ok", "ok"]
        np.testing.assert_array_equal(res.position_m[1], p[1].mean(axis=0))
        np.testing.assert_allclose(res.position_m[[0, 2]], [TARGET, TARGET], atol=1e-6)


def test_bad_shapes_are_refused_with_the_shapes_named():
    r = np.ones((2, 4))
    for p in (np.ones((2, 4, 2)), np.ones((2, 4, 1, 3)), np.ones((4, 3))):
        msg = f"anchors must be (B, M, 3) and ranges (B, M); got {p.shape} and (2, 4)"
        for fn in (gauss_newton_batch, lls_batch, three_sphere_batch):
            with pytest.raises(ValueError) as err:
                fn(p, r)
            assert str(err.value) == msg
    with pytest.raises(ValueError, match=r"got \(2, 4, 3\) and \(2, 5\)"):
        lls_batch(np.ones((2, 4, 3)), np.ones((2, 5)))


# --- Gauss-Newton: initial guess, iteration count, convergence ------------------------


def test_gauss_newton_initial_guess_rule():
    """iterations=0 returns the initial guess, which the docstring defines: x0_m if
    given, else the three-sphere fix on the first 3 anchors when a prior is given or
    M == 3, else the LLS fix (numpy lstsq here). Noisy ranges, so they all differ."""
    rng = np.random.default_rng(5)
    p, x, r = _geometry(rng, 3, 5, noise_m=20.0)
    p += [3e4, -2e4, 1e4]  # anchors far from the origin
    x = x + [3e4, -2e4, 1e4]
    x0 = x + [[50.0, -20.0, 10.0]]
    zero = gauss_newton_batch(p, r, x0_m=x0, iterations=0)
    np.testing.assert_array_equal(zero.position_m, x0)
    assert np.all(zero.iterations == 0) and set(zero.status) == {"ok"}
    zero = gauss_newton_batch(p, r, iterations=0)
    ref = np.array([_lls_ref(p[i], r[i]) for i in range(3)])
    np.testing.assert_allclose(zero.position_m, ref, atol=1e-6)
    for kw in ({"prior_r_m": x}, {"prior_normal": x - p[:, 0]}):
        zero = gauss_newton_batch(p, r, iterations=0, **kw)
        ts = three_sphere_batch(p[:, :3], r[:, :3], **kw).position_m
        np.testing.assert_allclose(zero.position_m, ts, atol=1e-9)
        assert np.all(np.linalg.norm(ts - ref, axis=1) > 1.0)
    zero = gauss_newton_batch(p[:, :3], r[:, :3], iterations=0)
    ts = three_sphere_batch(p[:, :3], r[:, :3]).position_m
    np.testing.assert_allclose(zero.position_m, ts, atol=1e-9)
    zero = gauss_newton_batch(p[:, :4], r[:, :4], iterations=0)  # M = 4: LLS as well
    ref4 = np.array([_lls_ref(p[i, :4], r[i, :4]) for i in range(3)])
    np.testing.assert_allclose(zero.position_m, ref4, atol=1e-6)
    assert np.all(np.linalg.norm(ts - ref4, axis=1) > 1.0)
    two = gauss_newton_batch(p, r, x0_m=x0, iterations=2)
    assert np.all(two.iterations == 2) and set(two.status) == {"ok"}
    ref = np.array([_gn_ref(p[i], r[i], x0[i], 0.0, 2)[0] for i in range(3)])
    np.testing.assert_allclose(two.position_m, ref, atol=1e-6)


def test_iteration_count_and_default_tolerance_match_a_plain_loop():
    """The reported iterations are the steps a plain GN loop takes until its step is
    below the default tol_m = 1e-6 m (no step of these fixes is within 1e-6 of it
    relative, so round-off, ~1e-12, cannot shift the count). A single fix 300 m off
    converges ("ok", no fallback involved)."""
    rng = np.random.default_rng(9)
    p, x, r = _geometry(rng, 6, 5)
    x0 = x + rng.uniform(-800.0, 800.0, x.shape)
    res = gauss_newton_batch(p, r, x0_m=x0)
    for i in range(6):
        xr, n, norms = _gn_ref(p[i], r[i], x0[i], 1e-6)
        assert np.all(np.abs(np.array(norms) / 1e-6 - 1.0) > 1e-6)  # no tie with tol_m
        assert res.iterations[i] == n
        np.testing.assert_allclose(res.position_m[i], xr, atol=1e-6)
    assert set(res.status) == {"ok"} and res.message == "ok"
    one = gauss_newton_batch(p[:1], r[:1], x0_m=x0[0])
    assert one.status[0] == "ok" and one.iterations[0] == res.iterations[0] > 1


def test_default_max_iterations_is_50():
    """tol_m = 0 is never met by a noisy fix: not converged after the default 50."""
    rng = np.random.default_rng(2)
    p, x, r = _geometry(rng, 4, 5)
    res = gauss_newton_batch(p, r, x0_m=x, tol_m=0.0)
    assert set(res.status) == {"not-converged"} and np.all(res.iterations == 50)
    assert res.message == "step still above 0 m after 50 iterations"
    np.testing.assert_allclose(
        res.position_m, [_gn_ref(p[i], r[i], x[i], 1e-12)[0] for i in range(4)], atol=1e-6
    )


# --- chunks and threads ----------------------------------------------------------------


def _assert_same(a, b):
    for k in ("position_m", "status", "iterations", "pdop", "condition", "residual_rms_m"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    assert (a.crlb_m is None) == (b.crlb_m is None)
    if a.crlb_m is not None:
        np.testing.assert_array_equal(a.crlb_m, b.crlb_m)
    assert (a.message, a.method, a.n_anchors) == (b.message, b.method, b.n_anchors)


def _mixed_batch(rng, b=10):
    """b fixes on 4 anchors; fix 7 has its anchors in one plane (LLS degenerate)."""
    p, x, r = _geometry(rng, b, 4)
    p[7, :, 2] = 100.0
    r[7] = np.linalg.norm(x[7] - p[7], axis=-1)
    return p, x, r


@pytest.mark.parametrize("workers", [1, 2, None])
def test_chunks_and_threads_change_nothing(monkeypatch, workers):
    """With CHUNK_FIXES = 3, ten fixes run as chunks 3+3+3+1 (in threads for workers=2,
    by default for None): every field equals the one-pass result, messages included
    (the first chunk's that is not ok), per-fix priors and x0 split with the fixes."""
    rng = np.random.default_rng(17)
    p, x, r = _mixed_batch(rng)
    pr = x + rng.uniform(-100.0, 100.0, x.shape)
    kw = {} if workers is None else {"workers": workers}
    runs = [
        lambda: lls_batch(p, r, range_sigma_m=SIGMA, **kw),
        lambda: lls_batch(p[:, :3], r[:, :3], prior_r_m=pr, **kw),
        lambda: gauss_newton_batch(p, r, prior_r_m=pr, iterations=0, **kw),
        lambda: gauss_newton_batch(p, r, x0_m=x + 30.0, max_iterations=2, **kw),
        lambda: gauss_newton_batch(p, r, prior_normal=x - p[:, 0], range_sigma_m=SIGMA, **kw),
    ]
    whole = [run() for run in runs]
    assert whole[0].message == COPLANAR_MSG and whole[0].status[7] == "degenerate"
    monkeypatch.setattr(fixes, "CHUNK_FIXES", 3)
    for run, ref in zip(runs, whole, strict=True):
        _assert_same(run(), ref)


def _spy(monkeypatch, module, name, delay_s=0.0):
    """Wrap the impl `name` of `module` to record (fixes per call, thread name) of each
    chunk."""
    calls = []
    impl = getattr(module, name)

    def spy(p, r, **kw):
        calls.append((p.shape[0], threading.current_thread().name))
        time.sleep(delay_s)
        return impl(p, r, **kw)

    monkeypatch.setattr(module, name, spy)
    return calls


@pytest.mark.parametrize("workers", [None, 1, 2])
def test_chunks_hold_chunk_fixes_and_threads_are_as_asked(monkeypatch, workers):
    """Ten fixes with CHUNK_FIXES = 3: chunks of 3, 3, 3, 1 fixes; by default and with
    workers=1 all in the calling thread; with workers=2 in two pool threads (each chunk
    held 20 ms, so a larger pool would show more threads)."""
    monkeypatch.setattr(fixes, "CHUNK_FIXES", 3)
    rng = np.random.default_rng(18)
    p, x, r = _geometry(rng, 10, 4)
    kw = {} if workers is None else {"workers": workers}
    for module, name, run in (
        (direct, "_lls_impl", lambda: lls_batch(p, r, **kw)),
        (tri, "_gauss_newton_impl", lambda: gauss_newton_batch(p, r, **kw)),
    ):
        calls = _spy(monkeypatch, module, name, delay_s=0.02)
        res = run()
        assert res.position_m.shape == (10, 3) and res.ok.all()
        assert sorted(n for n, _ in calls) == [1, 3, 3, 3]
        threads = {t for _, t in calls}
        if workers == 2:
            assert len(threads) == 2 and threading.current_thread().name not in threads
        else:
            assert threads == {threading.current_thread().name}


def test_a_batch_larger_than_one_chunk():
    """CHUNK_FIXES + 5 noise-free fixes in threads: each the truth, none lost."""
    b = fixes.CHUNK_FIXES + 5
    rng = np.random.default_rng(1)
    x = rng.uniform(-2e3, 2e3, (b, 3)) + TARGET
    r = np.linalg.norm(x[:, None] - ANCHORS, axis=-1)
    pb = np.broadcast_to(ANCHORS, (b, 4, 3))
    for res in (gauss_newton_batch(pb, r, workers=2), lls_batch(pb, r)):
        assert res.position_m.shape == (b, 3) and res.ok.all() and res.message == "ok"
        np.testing.assert_allclose(res.position_m, x, atol=1e-6)


# --- invariants: batch = one at a time, scale, dtype ----------------------------------


def test_a_batch_equals_its_fixes_one_at_a_time():
    """A thin 1 m triangle (not collinear: 5 mm off its line), a 10 000 km one and two
    km ones in one batch: each fix as when computed alone."""
    rng = np.random.default_rng(30)
    small = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.5, 0.005, 0]])
    xs = np.array([0.3, 0.2, 2.0])
    big = np.array([[0.0, 0, 0], [1e7, 0, 0], [0, 1e7, 0]]) + 1e6
    xb = np.array([3e6, 4e6, 8e6])
    p1, x1, _ = _mirror_case(rng, 1.0)
    p2, x2, _ = _mirror_case(rng, -1.0)
    p = np.array([small, big, p1, p2])
    x = np.array([xs, xb, x1, x2])
    r = np.linalg.norm(x[:, None] - p, axis=-1)
    res = three_sphere_batch(p, r, prior_r_m=x)
    for i in range(4):
        one = three_sphere_batch(p[i : i + 1], r[i : i + 1], prior_r_m=x[i])
        assert one.status[0] == res.status[i] == "ok"
        np.testing.assert_allclose(res.position_m[i], x[i], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(one.position_m[0], x[i], rtol=1e-9, atol=1e-9)


def test_fixes_scale_with_the_geometry():
    """The same geometry and noise scaled by s = 2^-17 (anchors and target within 0.2 m;
    a power of two, so the inputs scale exactly): every method's fix scales by s, PDOP
    and condition number are unchanged, the residual scales by s."""
    rng = np.random.default_rng(40)
    p, x, r = _geometry(rng, 3, 5, noise_m=2.0)
    s = 2.0**-17
    q, d, xs = s * p, s * r, s * x
    pairs = [
        (
            gauss_newton_batch(p, r, x0_m=x, tol_m=1e-9),
            gauss_newton_batch(q, d, x0_m=xs, tol_m=1e-14),
        ),
        (lls_batch(p, r), lls_batch(q, d)),
        (
            three_sphere_batch(p[:, :3], r[:, :3], prior_r_m=x),
            three_sphere_batch(q[:, :3], d[:, :3], prior_r_m=xs),
        ),
    ]
    for full, small in pairs:
        assert small.ok.all() and full.ok.all()
        np.testing.assert_allclose(small.position_m, s * full.position_m, rtol=1e-9, atol=0)
        np.testing.assert_allclose(small.pdop, full.pdop, rtol=1e-6)
        np.testing.assert_allclose(small.condition, full.condition, rtol=1e-6)
        np.testing.assert_allclose(small.residual_rms_m, s * full.residual_rms_m, rtol=1e-5)
    for i in range(3):
        full = least_squares_fix(p[i], r[i], x[i] + 50.0)
        small = least_squares_fix(q[i], d[i], s * (x[i] + 50.0))
        np.testing.assert_allclose(small.position_m, s * full.position_m, rtol=1e-8)
        assert small.pdop == pytest.approx(full.pdop, rel=1e-6)
    # three anchors, the target 8000 s (6 cm) off their plane: without a prior, two mirrors
    p3, x3, n = _mirror_case(rng, 1.0)
    amb = three_sphere_batch(s * p3[None], s * _ranges(x3, p3)[None])
    assert amb.status[0] == "degenerate" and amb.message == MIRROR_MSG
    res = three_sphere_batch(s * p3[None], s * _ranges(x3, p3)[None], prior_normal=n)
    np.testing.assert_allclose(res.position_m[0], s * x3, rtol=0, atol=1e-12)


@pytest.mark.parametrize("dtype", [np.int32, np.float32])
def test_inputs_of_any_numeric_dtype_act_as_float64(dtype):
    """int32 / float32 anchors and ranges (an orbiter ~60 km out: squares above 2^31)
    give exactly the fixes of the same values as float64."""
    rng = np.random.default_rng(50)
    p = rng.uniform(-6e4, 6e4, (3, 5, 3))
    x = rng.uniform(-3e4, 3e4, (3, 3)) + [0.0, 0.0, 6e4]
    r = np.linalg.norm(x[:, None] - p, axis=-1) + rng.normal(0, 0.5, (3, 5))
    pq, rq = p.astype(dtype), r.astype(dtype)
    pf, rf = pq.astype(float), rq.astype(float)
    pairs = [
        (lls_batch(pq, rq), lls_batch(pf, rf)),
        (gauss_newton_batch(pq, rq), gauss_newton_batch(pf, rf)),
        (
            three_sphere_batch(pq[:, :3], rq[:, :3], prior_r_m=x),
            three_sphere_batch(pf[:, :3], rf[:, :3], prior_r_m=x),
        ),
    ]
    for a, b in pairs:
        assert a.ok.all()
        _assert_same(a, b)
    for i in range(3):
        a = least_squares_fix(pq[i], rq[i], x[i])
        b = least_squares_fix(pf[i], rf[i], x[i])
        np.testing.assert_allclose(a.position_m, b.position_m, rtol=0, atol=1e-9)
        assert a.status == b.status == "ok"
        a = trilaterate(pq[i], rq[i], "lls")
        np.testing.assert_array_equal(
            a.position_m, lls_batch(pf[i : i + 1], rf[i : i + 1]).position_m[0]
        )


# --- _solve_sym3 ------------------------------------------------------------------------


def test_solve_sym3_matches_numpy_and_returns_zero_when_singular():
    """Symmetric positive definite systems at any scale: numpy.linalg.solve. Matrices
    singular to working precision give 0: diag(1, 1, 0), zeros, and [[a, 1, 0], [1, d,
    0], [0, 0, f]] with a d - 1 = 2^-50 exactly (condition ~1e30 and more), at f = 1
    and f = 2^10 (a, d, f powers of two or nearly: det exact)."""
    rng = np.random.default_rng(60)
    a = rng.normal(size=(20, 3, 3))
    m = a @ np.swapaxes(a, 1, 2) + 0.1 * np.eye(3)
    g = rng.normal(size=(20, 3))
    for scale in (1e-8, 1.0, 1e8):
        np.testing.assert_allclose(
            _solve_sym3(scale * m, g), np.linalg.solve(scale * m, g[..., None])[..., 0], rtol=1e-8
        )
    np.testing.assert_allclose(_solve_sym3(1e-5 * np.eye(3)[None], g[:1]), 1e5 * g[:1], rtol=1e-12)
    blocks = []
    for ad, f in (((2.0**-20, 2.0**20 + 2.0**-30), 1.0), ((1.0, 1.0 + 2.0**-50), 2.0**10)):
        blk = np.array([[ad[0], 1.0, 0.0], [1.0, ad[1], 0.0], [0.0, 0.0, f]])
        blocks.append(blk)
    sing = np.array([np.diag([1.0, 1.0, 0.0]), np.zeros((3, 3)), *blocks])
    np.testing.assert_array_equal(_solve_sym3(sing, np.ones((4, 3))), np.zeros((4, 3)))


# --- least squares (scipy) ---------------------------------------------------------------


def test_least_squares_fix_statuses_and_fields():
    """Three anchors, a start off the plane: the truth. A target in the plane of three
    anchors: degenerate, and says why. trf with xtol = 0 cannot meet ftol = gtol = 1e-15
    on noisy ranges: not converged, with scipy's reason. Fields as defined."""
    rng = np.random.default_rng(70)
    p, x, n = _mirror_case(rng, 1.0)
    f = least_squares_fix(p, _ranges(x, p), x + 300.0 * n, range_sigma_m=SIGMA)
    assert f.status == "ok" and f.method == "least-squares" and f.n_anchors == 3
    np.testing.assert_allclose(f.position_m, x, atol=1e-6)
    assert f.pdop == pytest.approx(_pdop_ref(x, p), rel=1e-6)
    assert f.crlb_m == pytest.approx(SIGMA * f.pdop, rel=1e-12)
    tri3 = np.array([[0.0, 0, 0], [1000, 0, 0], [0, 1000, 0]])
    xin = np.array([3000.0, 2500.0, 0.0])
    f = least_squares_fix(tri3, _ranges(xin, tri3), xin + [5.0, 5.0, 0.0])
    assert f.status == "degenerate" and f.message == DEGENERATE_MSG
    q, xq, rq = _geometry(rng, 1, 5)
    with warnings.catch_warnings():  # scipy: xtol < eps disables that test; trf's 0/0
        warnings.simplefilter("ignore")
        f = least_squares_fix(q[0], rq[0], xq[0], solver="trf", xtol=0.0)
    assert np.isfinite(f.position_m).all() and np.isfinite(f.pdop)
    assert f.status == "not-converged" and "maximum number of function evaluations" in f.message
    ok = least_squares_fix(q[0], rq[0], xq[0] + 100.0)
    ref = _gn_ref(q[0], rq[0], xq[0], 1e-12)[0]
    assert ok.status == "ok" and ok.message == "ok"
    np.testing.assert_allclose(ok.position_m, ref, atol=1e-5)


def test_least_squares_batch_is_least_squares_fix_per_fix():
    rng = np.random.default_rng(71)
    p, x, r = _geometry(rng, 4, 5)
    for x0 in (x[0], x + 50.0):
        out = least_squares_batch(p, r, x0, solver="trf", range_sigma_m=SIGMA)
        assert len(out) == 4
        x0b = np.broadcast_to(x0, (4, 3))
        for i, f in enumerate(out):
            ref = least_squares_fix(p[i], r[i], x0b[i], solver="trf", range_sigma_m=SIGMA)
            np.testing.assert_array_equal(f.position_m, ref.position_m)
            assert f.status == ref.status == "ok" and f.crlb_m == ref.crlb_m
            assert f.iterations == ref.iterations and f.method == "least-squares"
    with pytest.raises(ValueError, match="anchors must be"):
        least_squares_batch(p[0], r[0], x[0])


# --- trilaterate / trilaterate_batch ----------------------------------------------------


def test_trilaterate_batch_dispatches_by_name():
    rng = np.random.default_rng(80)
    p, x, r = _geometry(rng, 3, 5)
    _assert_same(
        trilaterate_batch(p, r, "lls", range_sigma_m=SIGMA), lls_batch(p, r, range_sigma_m=SIGMA)
    )
    _assert_same(
        trilaterate_batch(p, r, x0_m=x, iterations=3),
        gauss_newton_batch(p, r, x0_m=x, iterations=3),
    )
    msg = "unknown fix method 'bogus'; valid: gauss-newton, lls"
    for call in (
        lambda: trilaterate_batch(p, r, "bogus"),
        lambda: trilaterate(p[0], r[0], "bogus"),
    ):
        with pytest.raises(ValueError) as err:
            call()
        assert str(err.value) == msg


def test_trilaterate_takes_any_three_element_prior_and_lls_ignores_gn_settings():
    rng = np.random.default_rng(81)
    p, x, n = _mirror_case(rng, -1.0)
    r = _ranges(x, p)
    for key, v in (("x0_m", x + 40.0), ("prior_r_m", x + 40.0), ("prior_normal", -n)):
        for shaped in (v, v.reshape(3, 1), v.reshape(1, 3), list(v)):
            f = trilaterate(p, r, "gauss-newton", **{key: shaped})
            assert f.status == "ok", (key, np.shape(shaped))
            np.testing.assert_allclose(f.position_m, x, atol=1e-6)
    q = ANCHORS
    rq = _ranges(TARGET, q) + [0.3, -0.2, 0.1, 0.4]
    plain = trilaterate(q, rq, "lls", range_sigma_m=SIGMA)
    gn_kw = {"x0_m": TARGET + 9.0, "iterations": 4, "tol_m": 1e-3, "max_iterations": 7}
    f = trilaterate(q, rq, "lls", range_sigma_m=SIGMA, **gn_kw)
    np.testing.assert_array_equal(f.position_m, plain.position_m)
    np.testing.assert_allclose(f.position_m, _lls_ref(q, rq), atol=1e-6)


def test_fallback_keeps_sigma_and_max_condition():
    """Gauss-Newton stopped after 2 iterations from 3 km off: Levenberg-Marquardt takes
    over with the caller's range_sigma_m (its bound = sigma x PDOP) and max_condition
    (1.0: nothing passes, so the LM fix is flagged degenerate)."""
    r = _ranges(TARGET, ANCHORS)
    kw = {"x0_m": TARGET + [3000.0, -2000.0, 1000.0], "max_iterations": 2}
    f = trilaterate(ANCHORS, r, "gauss-newton", range_sigma_m=SIGMA, **kw)
    assert f.status == "ok" and f.message.startswith("LM fallback")
    assert f.method == "least-squares"
    np.testing.assert_allclose(f.position_m, TARGET, atol=1e-6)
    assert f.crlb_m == pytest.approx(SIGMA * _pdop_ref(TARGET, ANCHORS), rel=1e-6)
    f = trilaterate(ANCHORS, r, "gauss-newton", max_condition=1.0, **kw)
    assert f.status == "degenerate" and f.message.startswith("LM fallback: geometry degenerate")
    assert f.crlb_m is None
