"""The fast paths of the visibility stage against the straightforward forms they replace.

Position-only evaluation of the interpolants (bit for bit the states' first 3 columns),
the ITP root finder against bisection, the grid scan's near-miss candidates against the
full-array formulation, the component-wise g grid, and block-wise window statistics.
"""

import math

import numpy as np
import pytest

import relaysim.physics.window_stats as window_stats_module
import relaysim.physics.windows as windows_module
from relaysim.physics.body import Ellipsoid
from relaysim.physics.gravity import gravity_model
from relaysim.physics.propagate import PropagationSettings, normalized_to_si, propagate
from relaysim.physics.surface import site_arrays, site_from_latlon
from relaysim.physics.trajectory import QuinticHermite, StackedDop853, Trajectory
from relaysim.physics.window_grid import _h_grid, _h_pairs
from relaysim.physics.window_stats import window_stats_many
from relaysim.physics.windows import _itp, _scan_grid, find_windows_many

BODY = Ellipsoid("blob", 9500.0, 6000.0, 5500.0, 3500.0, 7 * 3600.0)


def _old_hermite_states(q: QuinticHermite, t):
    """The states as QuinticHermite computed them row by row before (the reference)."""
    n = q.t.size
    i = np.clip(np.searchsorted(q.t, t, side="right") - 1, 0, max(n - 2, 0))
    t0 = q.t[i]
    h = (q.t[np.minimum(i + 1, n - 1)] - t0)[:, None]
    hs = np.where(h > 0, h, 1.0)
    s = (t - t0)[:, None] / hs
    p0, v0, a0 = q.y[i, :3], q.y[i, 3:], q.acc[i]
    j = np.minimum(i + 1, n - 1)
    p1, v1, a1 = q.y[j, :3], q.y[j, 3:], q.acc[j]
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s2
    h00, h01 = 1 - 10 * s3 + 15 * s4 - 6 * s5, 10 * s3 - 15 * s4 + 6 * s5
    h10, h11 = s - 6 * s3 + 8 * s4 - 3 * s5, -4 * s3 + 7 * s4 - 3 * s5
    h20, h21 = 0.5 * (s2 - 3 * s3 + 3 * s4 - s5), 0.5 * (s3 - 2 * s4 + s5)
    pos = h00 * p0 + h01 * p1 + hs * (h10 * v0 + h11 * v1) + hs * hs * (h20 * a0 + h21 * a1)
    d00, d01 = -30 * s2 + 60 * s3 - 30 * s4, 30 * s2 - 60 * s3 + 30 * s4
    d10, d11 = 1 - 18 * s2 + 32 * s3 - 15 * s4, -12 * s2 + 28 * s3 - 15 * s4
    d20, d21 = 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4), 0.5 * (3 * s2 - 8 * s3 + 5 * s4)
    vel = (d00 * p0 + d01 * p1) / hs + d10 * v0 + d11 * v1 + hs * (d20 * a0 + d21 * a1)
    return np.concatenate([pos, vel], axis=1)


def _old_stacked_states(sd: StackedDop853, t):
    """The states as StackedDop853 computed them on (N, 6) rows before (the reference)."""
    seg = np.clip(np.searchsorted(sd.t_old, t, side="right") - 1, 0, len(sd.t_old) - 1)
    x = ((t - np.take(sd.t_old, seg)) / np.take(sd.h, seg))[:, None]
    y = np.take(sd.coef[0], seg, axis=0) * x
    for i in range(1, sd.coef.shape[0]):
        y += np.take(sd.coef[i], seg, axis=0)
        y *= x if i % 2 == 0 else 1.0 - x
    return y + np.take(sd.y_old, seg, axis=0)


@pytest.fixture(scope="module")
def orbits():
    """One orbiter propagated by each integrator (Hermite and stacked DOP853 output)."""
    y0 = normalized_to_si([0.0, 1.25, 0.0, 2.95, 0.0, 1.65], BODY)
    grav = gravity_model("c20c22", BODY)
    return {
        m: propagate("relay", BODY, grav, y0, 60000.0, PropagationSettings(method=m))
        for m in ("dop853", "dop853-dense")
    }


@pytest.mark.parametrize("method", ["dop853", "dop853-dense"])
def test_position_only_evaluation_is_bit_for_bit_the_states(orbits, method):
    """More times than one block (20,000 > 8192), the nodes, the span's ends and a hair
    beyond: positions equal the states' first 3 columns, and both equal the old row-wise
    evaluation, bit for bit; an (N, 1) array of times keeps its shape."""
    tr = orbits[method]
    ip = tr.interpolant
    assert isinstance(ip, {"dop853": QuinticHermite, "dop853-dense": StackedDop853}[method])
    rng = np.random.default_rng(3)
    t = np.concatenate([rng.uniform(tr.t0_s, tr.t_end_s, 20000), tr.t_nodes_s])
    t = np.concatenate([t, [tr.t0_s - 1e-10, tr.t_end_s + 1e-10]])
    old = _old_hermite_states(ip, t) if method == "dop853" else _old_stacked_states(ip, t)
    states, positions = ip(t), ip.position(t)
    assert states.shape == (t.size, 6) and positions.shape == (t.size, 3)
    assert states.flags.c_contiguous and positions.flags.c_contiguous
    assert np.array_equal(states, old)
    assert np.array_equal(positions, old[:, :3])
    assert np.array_equal(tr.position(t), tr.state(t)[:, :3])
    col = t[:7, None]
    assert tr.position(col).shape == (7, 1, 3)
    assert np.array_equal(tr.position(col), tr.state(col)[..., :3])
    assert np.array_equal(tr.position(t[5]), tr.state(t[5])[:3]) and tr.position(t[5]).shape == (3,)
    with pytest.raises(ValueError, match="time outside the trajectory"):
        tr.position(np.array([tr.t0_s, tr.t_end_s + 1.0]))


def test_position_without_a_position_method_or_interpolant():
    """An interpolant giving whole states only is sliced; a trajectory of one instant
    gives its one position at any time."""
    y = np.array([[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]])

    def states(t):
        return np.outer(t, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0])

    tr = Trajectory("s", 0.0, 0.0, 10.0, "ok", "", np.array([0.0, 10.0]), y, states)
    t = np.array([0.0, 2.5, 10.0])
    assert np.array_equal(tr.position(t), states(t)[:, :3])
    one = Trajectory("i", 0.0, 0.0, 0.0, "impact", "", np.array([0.0]), y, None)
    assert np.array_equal(one.position(np.array([5.0, 6.0])), [[1.0, 2.0, 3.0]] * 2)
    assert one.position(1.0).shape == (3,)


def _old_bisect(g, lo, hi, rising, tol_s):
    """The bisection as it was: every midpoint evaluated (the reference)."""
    lo, hi = lo.copy(), hi.copy()
    n_iter = max(math.ceil(math.log2(max(float(np.max(hi - lo)) / tol_s, 1.0))), 0)
    for _ in range(n_iter):
        mid = 0.5 * (lo + hi)
        move_hi = (g(mid) > 0.0) == rising
        hi, lo = np.where(move_hi, mid, hi), np.where(move_hi, lo, mid)
    return 0.5 * (lo + hi)


def _brackets(fn, n, seed):
    """n brackets [lo, hi] (widths 5-50 s) around sign changes of fn on a fine scan."""
    t = np.linspace(0.0, 30000.0, 600001)
    v = fn(t)
    i = np.nonzero((v[:-1] > 0) != (v[1:] > 0))[0]
    rng = np.random.default_rng(seed)
    i = i[rng.choice(i.size, size=min(n, i.size), replace=False)]
    width = rng.uniform(5.0, 50.0, i.size)
    lo = t[i] - rng.uniform(0.0, 1.0, i.size) * (width - 0.1)
    return lo, lo + width, ~(v[i] > 0)


FUNCTIONS = {
    "smooth": lambda t: np.sin(0.01 * t + 0.3) - 0.2,
    "flat near the roots": lambda t: np.sin(0.01 * t) ** 3 - 1e-9,
    "a step: no slope to use": lambda t: np.where(np.sin(0.01 * t) > 0.1, 1.0, -1.0),
}


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_bisection_gives_the_plain_bisection_midpoints_with_fewer_evaluations(name):
    """The midpoints of evaluating every bisection step, bit for bit; for a smooth g
    about a third of the evaluations; where interpolation cannot help, at most 5 more
    (ITP's n_max for tol / 8, then at most one midpoint inside its bracket)."""
    fn, tol = FUNCTIONS[name], 1e-4
    lo, hi, rising = _brackets(fn, 60, seed=len(name))
    evals = np.zeros(lo.size, dtype=int)

    def g(x, sel):
        evals[sel] += 1
        return fn(x)

    got = windows_module._bisect(g, lo, hi, fn(lo), fn(hi), rising, tol)
    assert lo.size >= 40
    assert np.array_equal(got, _old_bisect(fn, lo, hi, rising, tol))
    n_iter = math.ceil(math.log2(np.max(hi - lo) / tol))
    assert np.all(evals <= n_iter + 5)
    if name == "smooth":
        assert np.mean(evals) <= 8 < n_iter


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_itp_narrows_each_sign_change_within_n_max_evaluations(name):
    """[a, b] at most 2 eps wide, g evaluated on the right side at both ends (the sides
    bisection keeps), the root inside, at most n_max = ceil(log2(w / 2 eps)) + 1
    evaluations for a bracket of width w."""
    fn, eps = FUNCTIONS[name], 1e-6
    lo, hi, rising = _brackets(fn, 60, seed=2 * len(name))
    evals = np.zeros(lo.size, dtype=int)

    def g(x, sel):
        evals[sel] += 1
        return fn(x)

    a, b = _itp(g, lo, hi, fn(lo), fn(hi), rising, eps)
    assert np.all(b - a <= 2 * eps * (1 + 1e-6)) and np.all((lo <= a) & (b <= hi))
    assert np.all(((fn(a) > 0) != rising) & ((fn(b) > 0) == rising))
    root = _old_bisect(fn, lo, hi, rising, 1e-9)
    assert np.all((a <= root + 1e-9) & (root - 1e-9 <= b))
    assert np.all(evals <= np.ceil(np.log2((hi - lo) / (2 * eps))) + 1)


def test_itp_keeps_the_sides_bisection_keeps_and_skips_tight_brackets():
    """g = 0 counts as below the mask (as in the bisection), rising or falling; a bracket
    already narrower than 2 eps is not evaluated."""

    def g(x, sel):
        return np.where(x < 10.0, -1.0, np.where(x > 10.0, 1.0, 0.0))

    lo, hi = np.array([0.0, 9.99999]), np.array([20.0, 10.00001])
    calls = []
    a, b = _itp(lambda x, sel: calls.append(sel) or g(x, sel), lo, hi, g(lo, 0), g(hi, 0),
                np.array([True, True]), 1e-5)  # fmt: skip
    assert a[0] <= 10.0 < b[0] and b[0] - a[0] <= 2e-5 and g(a, 0)[0] <= 0 < g(b, 0)[0]
    assert (a[1], b[1]) == (lo[1], hi[1]) and all(1 not in sel for sel in calls)
    a, b = _itp(lambda x, sel: -g(x, sel), lo[:1], hi[:1], [1.0], [-1.0], np.array([False]), 1e-5)
    assert a[0] < 10.0 <= b[0] and b[0] - a[0] <= 2e-5


def _old_candidates(g, t):
    """Near misses (site, a, b, peak) as the old full-array formulation found them."""
    pos = g > 0.0
    dg = np.diff(g, axis=1)
    d_left = np.concatenate([np.zeros((len(g), 1)), dg], axis=1)
    d_right = np.concatenate([dg, np.zeros((len(g), 1))], axis=1)
    peak = (d_left >= 0.0) & (d_right <= 0.0) & ~pos
    trough = (d_left <= 0.0) & (d_right >= 0.0) & pos
    peak[:, 1:-1] &= d_left[:, 1:-1] > 0.0
    trough[:, 1:-1] &= d_left[:, 1:-1] < 0.0
    cm, cj = np.nonzero(peak | trough)
    n = t.size - 1
    a, b = t[np.maximum(cj - 1, 0)], t[np.minimum(cj + 1, n)]
    return sorted(zip(cm.tolist(), a.tolist(), b.tolist(), (~pos[cm, cj]).tolist(), strict=True))


@pytest.mark.parametrize("n_samples", [2, 3, 40, 400])
def test_grid_scan_finds_the_old_candidates_and_sign_changes(monkeypatch, n_samples):
    """On samples with many ties (small integers, some sites offset by -0.5), the scan's
    near misses are the old formulation's, its brackets the sign changes, with the
    values of g at the ends of both, and the sites' first and last signs."""
    rng = np.random.default_rng(n_samples)
    g = rng.integers(-2, 3, size=(6, n_samples)) - 0.5 * (rng.random((6, 1)) < 0.5)
    monkeypatch.setattr(windows_module, "_h_grid", lambda *args: g)
    t = np.cumsum(rng.uniform(1.0, 2.0, n_samples))
    (site, lo, hi, g_lo, g_hi, rising), near, (open0, open1) = _scan_grid(
        t, None, np.zeros((6, 3)), None, 0.0, 10
    )
    cm, a, b, g_a, g_b, peak = near
    got = sorted(zip((cm - 10).tolist(), a.tolist(), b.tolist(), peak.tolist(), strict=True))
    assert got == _old_candidates(g, t) and len(got) > 0
    assert np.array_equal(g_a, g[cm - 10, np.searchsorted(t, a)])
    assert np.array_equal(g_b, g[cm - 10, np.searchsorted(t, b)])
    pos = g > 0
    m, i = np.nonzero(pos[:, :-1] != pos[:, 1:])
    assert np.array_equal(site, m + 10) and np.array_equal(rising, ~pos[m, i])
    assert np.array_equal(lo, t[i]) and np.array_equal(hi, t[i + 1])
    assert np.array_equal(g_lo, g[m, i]) and np.array_equal(g_hi, g[m, i + 1])
    assert np.array_equal(open0, pos[:, 0]) and np.array_equal(open1, pos[:, -1])


def test_component_wise_grid_equals_the_pairs_to_rounding():
    """_h_grid (component by component) against _h_pairs at every (site, time)."""
    sites = [site_from_latlon(BODY, f"s{k}", 0.4 * math.sin(k), 0.8 * k) for k in range(7)]
    r_sites, normals = site_arrays(sites)
    r = np.random.default_rng(5).normal(size=(300, 3)) * 2e4
    grid = _h_grid(r, r_sites, normals, 0.1)
    m, i = np.divmod(np.arange(7 * 300), 300)
    pairs = _h_pairs(r[i], r_sites, normals, m, 0.1).reshape(7, 300)
    assert grid.shape == (7, 300) and np.max(np.abs(grid - pairs)) < 1e-14


def test_windows_do_not_depend_on_the_chunks(orbits):
    """Grid chunks of one site to all sites: the same windows bit for bit (the brackets
    of all chunks are refined together)."""
    tr = orbits["dop853"]
    sites = [site_from_latlon(BODY, f"s{k}", 0.5 * math.sin(3 * k), 1.1 * k) for k in range(9)]
    whole = find_windows_many(tr, sites, math.radians(5.0))
    n_grid = windows_module.bracket_grid_s(tr).size
    for per in (1, 4):
        parts = find_windows_many(tr, sites, math.radians(5.0), chunk_elements=per * n_grid)
        assert all(np.array_equal(x, y) for x, y in zip(whole, parts, strict=True))
    assert sum(len(w) for w in whole) > 20


def test_window_statistics_do_not_depend_on_the_sample_blocks(orbits, monkeypatch):
    """Blocks of 1, 7 and all windows: the same statistics bit for bit, and the means are
    the trapezoid rule on the 65 samples of each window (computed here directly)."""
    tr = orbits["dop853"]
    sites = [site_from_latlon(BODY, f"s{k}", 0.3 * k - 0.6, 0.9 * k) for k in range(5)]
    found = find_windows_many(tr, sites, 0.0)
    runs = []
    for block in (1, 7, 10**6):
        monkeypatch.setattr(window_stats_module, "STATS_BLOCK_WINDOWS", block)
        runs.append(window_stats_many(tr, sites, found, tr.duration_s, BODY))
    assert runs[0] == runs[1] == runs[2]
    for site, w, st in zip(sites, found, runs[0], strict=True):
        tt = w[:, :1] + (w[:, 1] - w[:, 0])[:, None] * np.linspace(0.0, 1.0, 65)
        rng = np.linalg.norm(tr.position(tt) - site.r_m, axis=-1)
        mean = np.sum(np.trapezoid(rng, tt, axis=1)) / np.sum(w[:, 1] - w[:, 0])
        assert st.mean_range_visible_m == pytest.approx(mean, rel=1e-12)
        assert st.min_range_visible_m <= rng.min() and st.max_range_visible_m >= rng.max()
        alt = BODY.altitude_approx_m(tr.position(tt).reshape(-1, 3))
        assert (st.min_altitude_visible_m, st.max_altitude_visible_m) == (alt.min(), alt.max())
