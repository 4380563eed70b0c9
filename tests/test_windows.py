"""Contact windows: analytic circular orbit, near misses, brute-force sampling on Gaspra."""

import math

import numpy as np
import pytest

from relaysim.bench.windows import benchmark_windows
from relaysim.physics.body import CATALOGUE, Ellipsoid
from relaysim.physics.gravity import gravity_model
from relaysim.physics.propagate import normalized_to_si, osculating_period_s, propagate
from relaysim.physics.surface import paper_layout, site_from_latlon
from relaysim.physics.visibility import elevation_rad
from relaysim.physics.windows import (
    default_step_s,
    find_windows,
    find_windows_many,
    position_evaluator,
    sample_windows,
    sample_windows_many,
    window_stats,
)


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
