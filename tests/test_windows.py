"""Contact windows: analytic circular orbit, near misses, brute-force sampling on Gaspra."""

import dataclasses
import math

import numpy as np
import pytest

from relaysim.bench.windows import benchmark_windows
from relaysim.physics.body import CATALOGUE, Ellipsoid
from relaysim.physics.gravity import gravity_model
from relaysim.physics.propagate import normalized_to_si, osculating_period_s, propagate
from relaysim.physics.surface import paper_layout, site_from_latlon
from relaysim.physics.visibility import elevation_rad
from relaysim.physics.window_grid import (
    bracket_grid_s,
    default_step_s,
    position_evaluator,
    sample_windows,
    sample_windows_many,
)
from relaysim.physics.window_stats import window_stats, window_stats_many
from relaysim.physics.windows import find_windows, find_windows_many


class CircularEquatorialOrbit:
    """Trajectory stub: circular equatorial orbit of radius r_m, inertial rate n_rad_s,
    around a body spinning at omega_rad_s; positions in the rotating (body) frame."""

    def __init__(self, r_m, n_rad_s, omega_rad_s, duration_s, phase_rad=0.0):
        self.r_m, self.n, self.omega_rad_s = r_m, n_rad_s, omega_rad_s
        self.t0_s, self.t_end_s, self.phase = 0.0, duration_s, phase_rad
        t = np.linspace(0.0, duration_s, 50)
        self.y_nodes = np.column_stack([self.position(t), self._velocity(t)])

    def _angle(self, t):
        return (self.n - self.omega_rad_s) * np.asarray(t, dtype=float) + self.phase

    def position(self, t_s):
        a = self._angle(t_s)
        return self.r_m * np.stack([np.cos(a), np.sin(a), 0.0 * a], axis=-1)

    def _velocity(self, t_s):
        a = self._angle(t_s)
        w = self.n - self.omega_rad_s
        return self.r_m * w * np.stack([-np.sin(a), np.cos(a), 0.0 * a], axis=-1)


R_M = 1000.0
SPHERE = Ellipsoid("sphere", R_M, R_M, R_M, 2000.0, 3600.0)


def central_half_angle_rad(r_m, mask_rad):
    """Earth-central half-angle of the visibility cone above elevation mask:
    lambda = arccos(R cos(mask) / r) - mask (Wertz, Space Mission Analysis and Design,
    sec. 5.2: lambda = 90 deg - eps - eta, sin(eta) = (R/r) cos(eps))."""
    return math.acos(R_M * math.cos(mask_rad) / r_m) - mask_rad


@pytest.mark.parametrize("mask_deg", [0.0, 10.0])
@pytest.mark.parametrize("n_rad_s", [3e-4, -2e-4, 5e-3])  # slower, retrograde, faster than spin
def test_circular_orbit_visible_fraction_matches_synodic_analytic(mask_deg, n_rad_s):
    # Analytic reference: in the rotating frame the orbiter moves on its circle at the
    # synodic rate n - omega, so an equatorial site sees it while the central angle is
    # below lambda: once per synodic period T = 2 pi / |n - omega|, for 2 lambda / |n - omega|.
    # Over whole synodic periods the visible fraction is lambda / pi; with no mask and no
    # rotation that is the textbook arccos(R/r) / pi.
    omega = SPHERE.omega_rad_s
    w_syn = abs(n_rad_s - omega)
    t_syn = 2 * math.pi / w_syn
    r_m = 2.5 * R_M
    mask = math.radians(mask_deg)
    traj = CircularEquatorialOrbit(r_m, n_rad_s, omega, 7 * t_syn, phase_rad=0.4)
    site = site_from_latlon(SPHERE, "eq", 0.0, 0.0)
    w = find_windows(traj, site, mask)
    lam = central_half_angle_rad(r_m, mask)
    stats = window_stats(traj, site, w, traj.t_end_s)
    # each edge is within tol_s / 2 = 5e-5 s of the root
    tol_fraction = 1e-4 * (len(w) + 1) / traj.t_end_s
    assert stats.visible_fraction == pytest.approx(lam / math.pi, abs=tol_fraction)
    full = w[(w[:, 0] > 0) & (w[:, 1] < traj.t_end_s)]
    assert np.allclose(full[:, 1] - full[:, 0], 2 * lam / w_syn, atol=2e-4)
    # edges where the phase angle is +-lambda (to the root tolerance 1e-4 s)
    ang = np.angle(np.exp(1j * traj._angle(full)))
    assert np.allclose(np.abs(ang), lam, atol=1e-4 * w_syn * 1.01)
    # range while visible: between r - R (overhead) and the slant range at the edge; the
    # minimum is sampled (50 points per window: within lambda / 50 of overhead), so it is
    # above r - R by at most r R (lambda / 50)^2 / (2 (r - R))
    sampling = r_m * R_M * (lam / 50) ** 2 / (2 * (r_m - R_M))
    assert r_m - R_M - 1e-9 <= stats.min_range_visible_m <= r_m - R_M + sampling
    slant = math.sqrt(r_m**2 + R_M**2 - 2 * r_m * R_M * math.cos(lam))
    assert stats.max_range_visible_m == pytest.approx(slant, rel=1e-6)
    assert stats.max_gap_s == pytest.approx(t_syn - 2 * lam / w_syn, abs=1e-3)


def test_short_windows_between_grid_points_are_found():
    # Windows of ~32 s with a 97.3 s bracketing step: most lie between two samples and
    # are found only by the near-miss search (a local maximum below the mask).
    omega = SPHERE.omega_rad_s
    n = omega + 2 * math.pi / 10000.0  # synodic period 10000 s
    r_m = 2.0 * R_M
    lam_target = 0.01
    # choose the mask so that lambda(mask) = lam_target
    from scipy.optimize import brentq

    mask = brentq(lambda m: central_half_angle_rad(r_m, m) - lam_target, 0.0, math.pi / 2)
    traj = CircularEquatorialOrbit(r_m, n, omega, 20 * 10000.0, phase_rad=1.0)
    site = site_from_latlon(SPHERE, "eq", 0.0, 0.0)
    w = find_windows(traj, site, mask, step_s=97.3)
    assert len(w) == 20
    assert np.allclose(w[:, 1] - w[:, 0], 2 * lam_target * 10000.0 / (2 * math.pi), atol=1e-3)
    # the plain grid sees almost none of them
    t = np.arange(0.0, traj.t_end_s, 97.3)
    seen = elevation_rad(site, traj.position(t)) > mask
    assert seen.sum() < 12


def test_short_gaps_inside_windows_are_found():
    # Negative mask close to -90 deg: the orbiter is "visible" except for ~83 s per
    # synodic period behind the body; a 200 s step must still find every gap.
    omega = SPHERE.omega_rad_s
    n = omega + 2 * math.pi / 10000.0
    r_m = 2.0 * R_M
    mask = math.radians(-89.0)
    traj = CircularEquatorialOrbit(r_m, n, omega, 10 * 10000.0, phase_rad=2.0)
    site = site_from_latlon(SPHERE, "eq", 0.0, 0.0)
    w = find_windows(traj, site, mask, step_s=197.3)
    lam = central_half_angle_rad(r_m, mask)
    gap_s = 2 * (math.pi - lam) / (2 * math.pi / 10000.0)
    gaps = w[1:, 0] - w[:-1, 1]
    assert len(gaps) == 9 or len(gaps) == 10
    assert np.allclose(gaps, gap_s, atol=1e-3)


@pytest.fixture(scope="module")
def gaspra_case():
    body = CATALOGUE["gaspra"]
    y0 = normalized_to_si([0, 1.25, 0, 2.95, 0, 1.65], body)
    period = osculating_period_s(y0, body)
    traj = propagate("relay", body, gravity_model("c20c22", body), y0, 3 * period)
    sites = paper_layout(body, np.radians([-30.0, 0.0, 30.0]), np.random.default_rng(1))
    sites += [
        site_from_latlon(body, "north", math.radians(70), 1.0),
        site_from_latlon(body, "south", math.radians(-85), -2.0),
    ]
    return body, traj, sites


def test_vectorised_evaluator_equals_dense_output(gaspra_case):
    _, traj, _ = gaspra_case
    t = np.random.default_rng(0).uniform(traj.t0_s, traj.t_end_s, 5000)
    assert np.max(np.abs(position_evaluator(traj)(t) - traj.position(t))) < 1e-6  # m


@pytest.mark.parametrize("mask_deg", [0.0, 10.0])
def test_root_found_windows_agree_with_1s_sampling_on_gaspra(gaspra_case, mask_deg):
    body, traj, sites = gaspra_case
    mask = math.radians(mask_deg)
    found = find_windows_many(traj, sites, mask)
    sampled = sample_windows_many(traj, sites, mask, 1.0)
    duration = traj.t_end_s - traj.t0_s
    total_windows = 0
    for site, w, s in zip(sites, found, sampled, strict=True):
        assert np.all(np.diff(w.ravel()) > 0)  # sorted and disjoint
        assert len(w) == len(s)
        total_windows += len(w)
        frac_found = np.sum(w[:, 1] - w[:, 0]) / duration
        frac_sampled = np.sum(s[:, 1] - s[:, 0]) / duration
        assert abs(frac_found - frac_sampled) <= 2 * max(len(w), 1) * 1.0 / duration
        # every sampled transition within 1 s of a found edge
        edges = np.sort(w.ravel())
        for e in s.ravel():
            assert np.min(np.abs(edges - e)) <= 1.0
        # interior edges are roots of elevation - mask
        inner = edges[(edges > traj.t0_s) & (edges < traj.t_end_s)]
        el = elevation_rad(site, traj.position(inner))
        assert np.max(np.abs(el - mask)) < 1e-6  # rad (1e-4 s times the elevation rate)
        st = window_stats(traj, site, w, duration, body)
        assert st.n_windows == len(w)
        assert st.min_range_visible_m <= st.mean_range_visible_m <= st.max_range_visible_m
        assert 0 < st.mean_altitude_visible_m < st.mean_radius_visible_m
    assert total_windows > 10


def test_single_site_and_sampler_forms_match_many(gaspra_case):
    _, traj, sites = gaspra_case
    many = find_windows_many(traj, sites[:2])
    assert np.array_equal(find_windows(traj, sites[1]), many[1])
    assert np.array_equal(sample_windows(traj, sites[1]), sample_windows_many(traj, sites[:2])[1])


def test_default_step_is_short_compared_with_periods(gaspra_case):
    body, traj, _ = gaspra_case
    step = default_step_s(traj)
    y0 = traj.y_nodes[0]
    assert step <= body.spin_period_s / 200
    assert step <= osculating_period_s(y0, body) / 200


def test_window_stats_edge_cases():
    traj = CircularEquatorialOrbit(2 * R_M, 1e-3, SPHERE.omega_rad_s, 1000.0)
    site = site_from_latlon(SPHERE, "eq", 0.0, 0.0)
    none = window_stats(traj, site, np.empty((0, 2)), 1000.0)
    assert none.visible_fraction == 0 and none.n_windows == 0 and none.max_gap_s == 1000.0
    st = window_stats(traj, site, np.array([[100.0, 200.0], [600.0, 700.0]]), 1000.0)
    assert st.visible_fraction == pytest.approx(0.2)
    assert st.max_gap_s == pytest.approx(400.0)
    assert st.mean_window_s == pytest.approx(100.0)
    st = window_stats(traj, site, np.array([[0.0, 50.0], [60.0, 100.0]]), 1000.0)
    assert st.max_gap_s == pytest.approx(900.0)  # after the last window


def test_window_open_at_both_ends_is_clipped_to_the_trajectory():
    # a geostationary-like orbit over the site: visible throughout
    omega = SPHERE.omega_rad_s
    traj = CircularEquatorialOrbit(3 * R_M, omega, omega, 5000.0)
    site = site_from_latlon(SPHERE, "eq", 0.0, 0.0)
    w = find_windows(traj, site, step_s=100.0)
    assert w.tolist() == [[0.0, 5000.0]]


def test_benchmark_returns_numbers(gaspra_case):
    _, traj, sites = gaspra_case
    out = benchmark_windows(traj, sites[:2], max_sample_duration_s=5000.0, repeats=1)
    assert out["sample_extrapolated"] and 0 < out["sample_fraction"] < 1
    assert out["find_s"] > 0 and out["sample_s"] > 0 and out["n_windows"] > 0


# --- issue 17: prescribed elevation profiles, grids, edge cases, statistics -------------

EQ = site_from_latlon(SPHERE, "eq", 0.0, 0.0)  # exactly (R, 0, 0), normal +x


class ElevationProfile:
    """Trajectory stub seen from EQ at the prescribed elevation e(t) [rad]: the orbiter is
    at EQ + D (sin e, cos e, 0), so elevation_rad(EQ, position(t)) = e(t). No integrator
    nodes: the default step comes from the spin rate omega alone."""

    def __init__(self, e_fn, t0_s, t_end_s, omega_rad_s=1e-4, dist_m=3000.0):
        self.e, self.t0_s, self.t_end_s = e_fn, t0_s, t_end_s
        self.omega_rad_s, self.dist_m = omega_rad_s, dist_m

    def position(self, t_s):
        e = np.asarray(self.e(np.asarray(t_s, dtype=float)), dtype=float)
        return EQ.r_m + self.dist_m * np.stack([np.sin(e), np.cos(e), 0.0 * e], axis=-1)


def _profile_windows(e_fn, t0, t1, mask, n=20001):
    """Reference windows of a profile: sign changes of e - mask on a fine grid, each
    refined by brentq (scipy), with the profile's open ends."""
    from scipy.optimize import brentq

    t = np.linspace(t0, t1, n)
    above = e_fn(t) > mask
    edges = [
        brentq(lambda s: e_fn(s) - mask, t[i], t[i + 1], xtol=1e-9)
        for i in np.flatnonzero(above[1:] != above[:-1])
    ]
    edges = ([t0] if above[0] else []) + edges + ([t1] if above[-1] else [])
    return np.array(edges).reshape(-1, 2)


def _bump(centre_s, width_s):
    """exp(-((t - centre)/width)^2)."""
    return lambda t: np.exp(-(((np.asarray(t, dtype=float) - centre_s) / width_s) ** 2))


MASK = math.radians(5.0)


@pytest.mark.parametrize(
    "label, e_fn",
    [
        # a 10 s window in the first 100 s grid step, the profile falling overall
        ("window after t0", lambda t: MASK - 0.05 - 1e-5 * t + 0.1 * _bump(30.0, 6.0)(t)),
        # a 10 s window in the last step, rising overall (so g_N >= g_N-1)
        ("window before end", lambda t: MASK - 0.05 + 1e-5 * t + 0.1 * _bump(970.0, 6.0)(t)),
        # a 10 s gap in the first step, rising; a 10 s gap in the last step, falling
        ("gap after t0", lambda t: MASK + 0.05 + 1e-5 * t - 0.1 * _bump(30.0, 6.0)(t)),
        ("gap before end", lambda t: MASK + 0.05 - 1e-5 * t - 0.1 * _bump(970.0, 6.0)(t)),
        # open at t0, closing at 50 s inside the first step; opening at 950 s, open at t_end
        ("open at t0", lambda t: MASK + 0.05 - 1e-3 * np.asarray(t)),
        ("open at end", lambda t: MASK - 0.05 + 1e-3 * (np.asarray(t) - 900.0)),
        # a window peaking exactly midway between the samples 100 and 200 s: both samples
        # are equal (a flat discrete derivative), the peak must be found once
        ("flat pair of samples", lambda t: MASK - 0.05 + 0.1 * _bump(150.0, 20.0)(t)),
        ("flat pair, a gap", lambda t: MASK + 0.05 - 0.1 * _bump(150.0, 20.0)(t)),
    ],
)
def test_windows_and_gaps_at_the_grid_ends_and_between_equal_samples(label, e_fn):
    """Every case hides its edge events between two samples of a 100 s grid; the
    reference is brentq on the prescribed elevation e(t) - mask."""
    traj = ElevationProfile(e_fn, 0.0, 1000.0)
    got = find_windows(traj, EQ, MASK, step_s=100.0)
    want = _profile_windows(e_fn, 0.0, 1000.0, MASK)
    assert got.shape == want.shape, (label, got, want)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-4)


def test_windows_over_negative_epochs():
    """Epochs need not be positive: bisection and golden section run on [lo, hi] widths."""
    e_fn = lambda t: MASK - 0.05 + 0.1 * _bump(-4970.0, 6.0)(t) + 0.1 * np.sin(t / 300.0)  # noqa: E731
    traj = ElevationProfile(e_fn, -9000.0, -1000.0)
    got = find_windows(traj, EQ, MASK, step_s=37.0)
    want = _profile_windows(e_fn, -9000.0, -1000.0, MASK)
    assert got.shape == want.shape and len(want) > 4
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-4)


def test_a_fine_step_finds_windows_the_default_grid_cannot():
    """Windows every ~600 s, while the default step from a slow spin (omega = 2 pi / 2e6 s)
    is 1e4 s: the given step_s must be used (and passed through find_windows)."""
    e_fn = lambda t: MASK - 0.02 + 0.05 * np.sin(np.asarray(t) / 100.0)  # noqa: E731
    traj = ElevationProfile(e_fn, 0.0, 2e4, omega_rad_s=2 * math.pi / 2e6)
    assert default_step_s(traj) == pytest.approx(1e4)
    want = _profile_windows(e_fn, 0.0, 2e4, MASK)
    for got in (
        find_windows(traj, EQ, MASK, step_s=50.0),
        find_windows_many(traj, [EQ, EQ], MASK, step_s=50.0)[1],
    ):
        assert got.shape == want.shape and len(want) > 20
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-4)


def test_short_windows_are_found_whatever_the_edge_tolerance():
    """0.2 s windows between samples 100 s apart, with tol_s = 5 s: the edges may be off by
    up to tol_s but every window is still found (the near-miss search locates each peak to
    min(tol_s, 1 ms) whatever tol_s is)."""
    width = 0.1 / math.sqrt(math.log((0.05 + 1e-6) / 0.05))  # above the mask for +-0.1 s
    centres = [433.0, 1261.7, 2048.2, 2815.9, 3377.3, 4150.55, 4999.0, 5621.4]

    def e_fn(t):
        return MASK - 0.05 + (0.05 + 1e-6) * sum(_bump(c, width)(t) for c in centres)

    traj = ElevationProfile(e_fn, 0.0, 6000.0)
    got = find_windows(traj, EQ, MASK, step_s=100.0, tol_s=5.0)
    assert got.shape == (len(centres), 2)
    for (start, end), c in zip(got, centres, strict=True):
        assert c - 5.1 <= start <= end <= c + 5.1


def test_an_orbiter_exactly_on_the_horizon_at_t0_and_setting_has_no_window():
    """Windows are where elevation > mask strictly: at t0 the orbiter is exactly in the
    site's tangent plane (elevation 0.0 in floats) and then sets."""

    class Setting:
        t0_s, t_end_s, omega_rad_s = 0.0, 100.0, 1e-3

        def position(self, t_s):
            t = np.asarray(t_s, dtype=float)
            return np.stack([1000.0 - 2.0 * t, 2000.0 + 0.0 * t, 0.0 * t], axis=-1)

    traj = Setting()
    assert elevation_rad(EQ, traj.position(0.0)) == 0.0
    assert find_windows(traj, EQ, 0.0, step_s=10.0).shape == (0, 2)
    assert sample_windows(traj, EQ, 0.0, step_s=10.0).shape == (0, 2)


def test_find_windows_rejects_bad_arguments_and_handles_empty_spans():
    traj = CircularEquatorialOrbit(2 * R_M, 1e-3, SPHERE.omega_rad_s, 1000.0)
    with pytest.raises(ValueError, match=r"^tol_s must be > 0, got 0.0$"):
        find_windows(traj, EQ, tol_s=0.0)
    for mask in (math.pi / 2, -math.pi / 2, 2.0):
        with pytest.raises(ValueError, match=r"^mask_rad must lie in \(-pi/2, pi/2\), got "):
            find_windows(traj, EQ, mask)
    assert find_windows_many(traj, []) == []
    instant = CircularEquatorialOrbit(2 * R_M, 1e-3, SPHERE.omega_rad_s, 0.0)
    out = find_windows_many(instant, [EQ, EQ], step_s=10.0)
    assert len(out) == 2 and all(w.shape == (0, 2) and w.dtype == np.float64 for w in out)


def test_sites_in_chunks_give_the_same_windows():
    traj = CircularEquatorialOrbit(2.5 * R_M, 3e-4, SPHERE.omega_rad_s, 60000.0, phase_rad=0.3)
    sites = [site_from_latlon(SPHERE, f"s{k}", 0.3 * math.sin(k), 0.7 * k) for k in range(5)]
    whole = find_windows_many(traj, sites, 0.1, step_s=300.0)
    t_size = int(math.ceil(60000.0 / 300.0)) + 1
    for chunk in (t_size, 2 * t_size, 3 * t_size):  # 1, 2, 3 sites per chunk
        parts = find_windows_many(traj, sites, 0.1, step_s=300.0, chunk_elements=chunk)
        assert len(parts) == len(sites)
        for a, b in zip(whole, parts, strict=True):
            assert np.array_equal(a, b)
    assert sum(len(w) for w in whole) > 10


class NodeStub:
    """Trajectory stub with integrator nodes (t_nodes_s, y_nodes) for the grid rules."""

    def __init__(self, t_nodes, y_nodes, omega_rad_s):
        self.t_nodes_s, self.y_nodes = np.asarray(t_nodes, float), np.asarray(y_nodes, float)
        self.t0_s, self.t_end_s = float(self.t_nodes_s[0]), float(self.t_nodes_s[-1])
        self.omega_rad_s = omega_rad_s


W_SPIN = 1e-3
# node states (r [m], v [m/s]) and their fastest rates by hand (design: spin w, |v|/r, and
# the inertial angular rate |r x (v + w z x r)| / r^2):
NODE_RATES = [
    ([1000.0, 0, 0, 0, 0, 0], W_SPIN),  # at rest in the body frame: the spin
    ([1000.0, 0, 0, 0, 2.0, 0], 2e-3 + W_SPIN),  # prograde 2 m/s: inertial (2 + w r)/r
    ([0, 0, 500.0, 3.0, 0, 0], 6e-3),  # over the pole, 3 m/s: |v|/r = inertial = 6e-3
    # 0.5 m/s along z on +y: |v|/r = 5e-4; inertial v (-w r, 0, 0.5) is normal to r
    ([0, 1000.0, 0, 0, 0, 0.5], math.hypot(0.5, W_SPIN * 1000.0) / 1000.0),
]


def test_default_step_is_the_fraction_of_the_fastest_node_rate():
    states = [s for s, _ in NODE_RATES]
    fastest = max(r for _, r in NODE_RATES)
    stub = NodeStub([0.0, 100.0, 250.0, 260.0], states, W_SPIN)
    assert default_step_s(stub) == pytest.approx(2 * math.pi / fastest / 200, rel=1e-12)
    assert default_step_s(stub, 1 / 50) == pytest.approx(2 * math.pi / fastest / 50, rel=1e-12)
    for k, (s, rate) in enumerate(NODE_RATES):  # each pair of nodes [s, s]
        pair = NodeStub([0.0, 1.0], [s, s], W_SPIN)
        assert default_step_s(pair) == pytest.approx(2 * math.pi / rate / 200, rel=1e-12), k
    # one node, no nodes, no spin: the spin alone, then the duration / 200
    one = NodeStub([0.0], [NODE_RATES[2][0]], W_SPIN)
    one.t_end_s = 50.0
    assert default_step_s(one) == pytest.approx(2 * math.pi / W_SPIN / 200, rel=1e-12)
    bare = ElevationProfile(lambda t: t, 0.0, 10.0, omega_rad_s=-2e-3)
    assert default_step_s(bare) == pytest.approx(2 * math.pi / 2e-3 / 200, rel=1e-12)
    still = ElevationProfile(lambda t: t, 300.0, 1300.0, omega_rad_s=0.0)
    assert default_step_s(still) == pytest.approx(1000.0 / 200, rel=1e-15)


def test_adaptive_bracket_grid_follows_the_node_rates():
    """Within each integrator step [t_k, t_k+1]: k = ceil(dt / (fraction 2 pi / faster end
    rate)) >= 1 equal sub-steps (a direct loop over the steps as the reference)."""
    states = [
        NODE_RATES[0][0],
        NODE_RATES[1][0],
        NODE_RATES[2][0],
        NODE_RATES[0][0],
        NODE_RATES[3][0],
    ]
    rates = [
        NODE_RATES[0][1],
        NODE_RATES[1][1],
        NODE_RATES[2][1],
        NODE_RATES[0][1],
        NODE_RATES[3][1],
    ]
    t_nodes = [10.0, 110.0, 260.0, 270.0, 271.0]  # the last step (1 s) needs one sub-step
    for fraction in (1 / 200, 1 / 50):
        want = []
        for k in range(len(t_nodes) - 1):
            step = fraction * 2 * math.pi / max(rates[k], rates[k + 1])
            n = max(math.ceil((t_nodes[k + 1] - t_nodes[k]) / step), 1)
            want += [t_nodes[k] + j * (t_nodes[k + 1] - t_nodes[k]) / n for j in range(n)]
        want.append(t_nodes[-1])
        got = bracket_grid_s(NodeStub(t_nodes, states, W_SPIN), fraction=fraction)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    # a given step_s overrides the nodes: uniform
    got = bracket_grid_s(NodeStub(t_nodes, states, W_SPIN), step_s=100.0)
    np.testing.assert_allclose(got, np.linspace(10.0, 271.0, 4), rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "t0, t1, step, want",
    [
        (100.0, 110.0, 3.0, [100.0, 102.5, 105.0, 107.5, 110.0]),
        (-5.0, 5.0, 2.5, [-5.0, -2.5, 0.0, 2.5, 5.0]),
        (7.0, 8.0, 0.5, [7.0, 7.5, 8.0]),
        (7.0, 8.0, 40.0, [7.0, 8.0]),
    ],
)
def test_uniform_bracket_grid(t0, t1, step, want):
    traj = ElevationProfile(lambda t: t, t0, t1, omega_rad_s=1.0)  # default steps 0.03-0.13 s
    np.testing.assert_allclose(bracket_grid_s(traj, step), want, rtol=0, atol=1e-12)
    # without nodes and without a step: uniform at default_step_s(traj, fraction)
    fine = bracket_grid_s(traj, fraction=1 / 50)
    n = max(math.ceil((t1 - t0) / default_step_s(traj, 1 / 50)), 1)
    np.testing.assert_allclose(fine, np.linspace(t0, t1, n + 1), rtol=0, atol=1e-12)
    for bad in (0.0, -1.0):
        with pytest.raises(ValueError, match=r"^step_s must be > 0, got "):
            bracket_grid_s(traj, bad)


def test_the_golden_section_finds_interior_maxima_anywhere_in_the_bracket():
    from relaysim.physics.windows import _golden_max

    peaks = np.array([0.05, 0.3, 0.5, 0.62, 0.97]) * 200.0 - 100.0  # in [-100, 100]
    a, b = np.full(5, -100.0), np.full(5, 100.0)

    def f(t):
        return -((t - peaks) ** 2)

    t, ft = _golden_max(f, a, b, 1e-6)
    np.testing.assert_allclose(t, peaks, rtol=0, atol=1e-6)
    np.testing.assert_allclose(ft, f(t), rtol=0, atol=0)
    # negative epochs: [-1e4 - 200, -1e4]
    t, _ = _golden_max(
        lambda s: -((s + 10150.0) ** 2), np.array([-10200.0]), np.array([-10000.0]), 1e-6
    )
    assert abs(t[0] + 10150.0) <= 1e-6


def test_pair_edges_walks_unmatched_events():
    """_pair_edges pairs sorted starts with ends; with unequal counts (a grazing case) it
    walks the merged events: a start opens a window when none is open, an end closes an
    open one, the rest are ignored; empty windows are dropped."""
    from relaysim.physics.windows import _pair_edges

    cases = [
        (([1.0, 5.0], [3.0]), [[1.0, 3.0]]),  # an unclosed start
        (([1.0], [0.5, 3.0]), [[1.0, 3.0]]),  # an end before any start
        (([2.0, 2.5], [4.0]), [[2.0, 4.0]]),  # a second start while open
        (([1.0], [3.0, 3.5]), [[1.0, 3.0]]),  # a second end after closing
        (([1.0, 6.0], [2.0, 4.0, 7.0]), [[1.0, 2.0], [6.0, 7.0]]),
        (([1.0, 3.0], [1.0, 4.0]), [[3.0, 4.0]]),  # equal counts: [1, 1] is empty
        (([1.0, 5.0], [1.0]), []),  # an end tied with a start comes first: ignored
        (([], []), []),
    ]
    for (starts, ends), want in cases:
        got = _pair_edges(np.array(starts, float), np.array(ends, float))
        assert got.shape == (len(want), 2) and got.dtype == np.float64, (starts, ends)
        assert got.tolist() == want, (starts, ends)


def test_sampled_windows_span_the_samples_up_to_t_stop():
    """The sampler's grid is t0 + k step, k = 0 .. floor((t_stop - t0)/step) inclusive
    (0.3 / 0.1 = 2.9999999999999996 still includes 0.3); chunks change nothing."""
    e_fn = lambda t: MASK + 0.01 * np.sin(np.asarray(t) / 3.0)  # noqa: E731  period 18.85 s
    traj = ElevationProfile(e_fn, 20.0, 120.0)
    got = sample_windows(traj, EQ, MASK, step_s=0.25)
    t = 20.0 + 0.25 * np.arange(401)
    vis = e_fn(t) > MASK
    starts = t[np.flatnonzero(np.diff(np.concatenate([[0], vis.astype(int)])) == 1)]
    ends = t[np.flatnonzero(np.diff(np.concatenate([vis.astype(int), [0]])) == -1)]
    assert got.tolist() == np.column_stack([starts, ends]).tolist()
    assert got[-1, 1] == 120.0  # visible at the last sample
    for chunk in (7, 100):
        assert np.array_equal(sample_windows_many(traj, [EQ], MASK, 0.25, chunk=chunk)[0], got)
    stop = sample_windows(traj, EQ, MASK, step_s=0.25, t_stop_s=50.0)
    assert stop.tolist() == got[got[:, 0] <= 50.0].clip(max=50.0).tolist()
    short = ElevationProfile(lambda t: MASK + 0.1 + 0.0 * np.asarray(t), 0.0, 0.3)
    assert sample_windows(short, EQ, MASK, step_s=0.1).tolist() == [[0.0, 0.1 * 3]]


class Flyby:
    """Trajectory stub: straight line r(t) = p0 + v (t - tc) in the body frame."""

    def __init__(self, p0, v, tc, t0=0.0, t1=1000.0):
        self.p0, self.v, self.tc = np.asarray(p0, float), np.asarray(v, float), tc
        self.t0_s, self.t_end_s, self.omega_rad_s = t0, t1, 1e-4

    def position(self, t_s):
        t = np.asarray(t_s, dtype=float)
        return self.p0 + self.v * (t - self.tc)[..., None]


def test_window_statistics_against_closed_forms():
    """A straight flyby (closest approach d to site A at tc: range sqrt(|p0 - A|^2 + v^2
    (t - tc)^2)). A's window [100, 400] holds tc between two samples: the minimum range is
    refined to the closed form; the maximum is at an edge. Site C (at A) sees it in
    [300.7, 301.9] only, just after tc: its minimum is the left edge. Site B sees it in
    [0, 50]. Altitude = radius - R on the sphere."""
    from relaysim.physics.surface import Site

    d, v = 50.0, 10.0
    up = np.array([0.0, 0.0, 1.0])
    site_a = Site("a", 0.0, 0.0, np.array([0.0, 0.0, 0.0]), up)
    site_b = Site("b", 0.0, 0.0, np.array([0.0, 0.0, 3000.0]), up)
    site_c = Site("c", 0.0, 0.0, np.array([0.0, 0.0, 0.0]), up)
    traj = Flyby([2000.0, 0.0, d], [0.0, v, 0.0], 300.0)

    def rng(t, site):
        return np.linalg.norm(traj.position(t) - site.r_m, axis=-1)

    wa, wb, wc = np.array([[100.0, 400.0]]), np.array([[0.0, 50.0]]), np.array([[300.7, 301.9]])
    st_a, st_none, st_b, st_c = window_stats_many(
        traj, [site_a, EQ, site_b, site_c], [wa, [], wb, wc], 1000.0, SPHERE
    )
    assert (st_a.n_windows, st_none.n_windows, st_b.n_windows, st_c.n_windows) == (1, 0, 1, 1)
    assert st_a.visible_fraction == pytest.approx(0.3, rel=1e-12)
    assert st_a.mean_window_s == st_a.max_window_s == pytest.approx(300.0, rel=1e-12)
    assert st_a.max_gap_s == pytest.approx(600.0, rel=1e-12)  # [400, 1000] after the window
    assert st_a.min_range_visible_m == pytest.approx(math.hypot(2000.0, d), abs=1e-6)
    assert st_a.max_range_visible_m == pytest.approx(rng(100.0, site_a), abs=1e-6)
    assert st_c.min_range_visible_m == pytest.approx(rng(300.7, site_c), abs=1e-6)
    assert st_c.max_range_visible_m == pytest.approx(rng(301.9, site_c), abs=1e-6)
    assert st_b.min_range_visible_m == pytest.approx(rng(50.0, site_b), abs=1e-6)
    assert st_b.max_range_visible_m == pytest.approx(rng(0.0, site_b), abs=1e-6)
    assert st_b.max_gap_s == pytest.approx(950.0)
    # closest approach within the first / last of the 64 sub-steps of a window, at 100 m/s
    fast = Flyby([2000.0, 0.0, d], [0.0, 100.0, 0.0], 300.0)
    first, last = window_stats_many(
        fast, [site_a, site_a], [[[299.99, 301.9]], [[298.1, 300.01]]], 1000.0
    )
    assert first.min_range_visible_m == pytest.approx(math.hypot(2000.0, d), abs=1e-6)
    assert last.min_range_visible_m == pytest.approx(math.hypot(2000.0, d), abs=1e-6)
    # no windows: nan statistics, the whole span is the gap
    assert st_none.visible_fraction == 0.0 and st_none.max_gap_s == 1000.0
    for field in dataclasses.fields(st_none):
        if field.name not in ("visible_fraction", "n_windows", "max_gap_s"):
            assert math.isnan(getattr(st_none, field.name)), field.name
    # B's radius over [0, 50] is not linear: the documented rule, a trapezoid on 65 points
    # per window (numpy.trapezoid); altitude extremes are the sampled ones
    tt = np.linspace(0.0, 50.0, 65)
    radius = np.linalg.norm(traj.position(tt), axis=1)
    mean_radius = np.trapezoid(radius, tt) / 50.0
    assert st_b.mean_radius_visible_m == pytest.approx(mean_radius, abs=1e-9)
    assert st_b.mean_altitude_visible_m == pytest.approx(mean_radius - R_M, abs=1e-9)
    mean_range = np.trapezoid(rng(tt, site_b), tt) / 50.0
    assert st_b.mean_range_visible_m == pytest.approx(mean_range, abs=1e-9)
    assert st_b.min_altitude_visible_m == pytest.approx(radius.min() - R_M, abs=1e-6)
    assert st_b.max_altitude_visible_m == pytest.approx(radius.max() - R_M, abs=1e-6)


def test_time_means_are_trapezoid_means_over_the_windows():
    """A radial orbiter whose distance from the site and from the centre are linear in
    time: the time-weighted mean over the windows is exact for the trapezoid rule."""
    from relaysim.physics.surface import Site

    site = Site("c", 0.0, 0.0, np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    traj = Flyby([1500.0, 0.0, 0.0], [2.0, 0.0, 0.0], 0.0)  # |r| = 1500 + 2 t
    w = np.array([[10.0, 30.0], [100.0, 160.0]])
    st = window_stats(traj, site, w, 1000.0, SPHERE)
    # mean over both windows, time-weighted: (20 * r(20) + 60 * r(130)) / 80
    want = (20.0 * (1500 + 2 * 20.0) + 60.0 * (1500 + 2 * 130.0)) / 80.0
    assert st.mean_range_visible_m == pytest.approx(want, rel=1e-13)
    assert st.mean_radius_visible_m == pytest.approx(want, rel=1e-13)
    assert st.mean_altitude_visible_m == pytest.approx(want - R_M, rel=1e-13)
    assert st.min_range_visible_m == pytest.approx(1520.0, rel=1e-13)
    assert st.max_range_visible_m == pytest.approx(1820.0, rel=1e-13)
    assert st.min_altitude_visible_m == pytest.approx(520.0, rel=1e-13)
    assert st.max_altitude_visible_m == pytest.approx(820.0, rel=1e-13)


def test_window_stats_in_chunks_equal_one_site_at_a_time():
    traj = CircularEquatorialOrbit(2.5 * R_M, 3e-4, SPHERE.omega_rad_s, 20000.0, phase_rad=0.3)
    sites = [site_from_latlon(SPHERE, f"s{k}", 0.2 * k, 0.9 * k) for k in range(5)]
    windows = [
        np.array([[0.0, 100.0], [200.0, 350.0]]),
        np.empty((0, 2)),
        np.array([[50.0, 60.0]]),
        np.array([[10.0, 20.0], [30.0, 40.0], [900.0, 990.0]]),
        np.array([[5000.0, 5400.0]]),
    ]
    single = [
        window_stats(traj, s, w, 20000.0, SPHERE) for s, w in zip(sites, windows, strict=True)
    ]
    for chunk in (1, 2, 3, 20_000):
        many = window_stats_many(traj, sites, windows, 20000.0, SPHERE, chunk_windows=chunk)
        assert len(many) == len(sites)
        for a, b in zip(single, many, strict=True):
            for x, y in zip(dataclasses.astuple(a), dataclasses.astuple(b), strict=True):
                assert x == pytest.approx(y, rel=1e-12, nan_ok=True), chunk
    with pytest.raises(ValueError, match=r"^windows must hold one array per site: 1 != 2$"):
        window_stats_many(traj, sites[:2], windows[:1], 20000.0)
