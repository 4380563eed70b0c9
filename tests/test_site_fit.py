"""The fit of seed 003's probe layout to a Table 2 (relaysim.experiments.seed003.site_fit).

References: the rule of physics.surface.paper_layout, site_from_latlon, and root-found
windows (physics.windows.find_windows_many) for the visible fractions. The end-to-end
cases run Gaspra for 2 orbits (seconds): sites are compared modulo the rule's mirror
images (each latitude negated; each pair angle theta, theta + 180, -theta, 180 - theta).
"""

import io
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import RectBivariateSpline

from relaysim.experiments.seed003 import site_fit as sf
from relaysim.experiments.seed003 import site_fit_map as sm
from relaysim.experiments.seed003 import site_fit_uniqueness as su
from relaysim.experiments.seed003.site_fit_report import fitted_values
from relaysim.physics.surface import paper_layout, site_from_latlon
from relaysim.physics.windows import find_windows_many
from relaysim.runner.run import propagate_all
from relaysim.scenario.load import load_scenario, load_scenario_path

GASPRA = Path(__file__).resolve().parents[1] / "scenarios" / "gaspra.toml"
TRUTH_DEG = np.array([-30.0, 10.0, 45.0, 20.0, 140.0, 280.0])


@pytest.fixture(scope="module")
def gaspra():
    sc = load_scenario_path(str(GASPRA), ["duration_orbits=2"])
    trajs, _ = propagate_all(sc)
    traj = trajs["relay"]
    return sc, traj, sm.visibility_map(traj, sc.body)


def _distance_deg(x, truth):
    """Largest parameter difference [deg] from ``truth`` over x's mirror images (min)."""
    im = su.symmetry_images(x)
    d_lat = np.max(np.abs(im[:, :3] - truth[:3]), axis=1)
    d_lon = np.max(np.abs((im[:, 3:] - truth[3:] + 180.0) % 360.0 - 180.0), axis=1)
    return float(np.min(np.maximum(d_lat, d_lon)))


def test_layout_follows_paper_layout(gaspra):
    sc = gaspra[0]
    lats = np.radians([20.0, -35.0, 60.0])
    sites = paper_layout(sc.body, lats, np.random.default_rng(7))
    theta = np.degrees(np.random.default_rng(7).uniform(0.0, 2.0 * math.pi, 3))
    lat, lon = sf.layout_latlon_deg(np.concatenate([np.degrees(lats), theta]))
    assert np.allclose(lat, [math.degrees(s.lat_rad) for s in sites], atol=1e-9)
    gap = (lon - np.array([math.degrees(s.lon_rad) for s in sites]) + 180.0) % 360.0 - 180.0
    assert np.allclose(gap, 0.0, atol=1e-9)


def test_surface_points_are_site_from_latlon(gaspra):
    body = gaspra[0].body
    lat, lon = np.radians([-80.0, 0.0, 33.0, 90.0]), np.radians([10.0, 200.0, -45.0, 0.0])
    r, n = sm.surface_points(body, lat, lon)
    for k in range(len(lat)):
        s = site_from_latlon(body, "p", lat[k], lon[k])
        assert np.allclose(r[k], s.r_m, rtol=0.0, atol=1e-6)  # m
        assert np.allclose(n[k], s.normal, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("mask_deg", [0.0, 10.0])
def test_sampled_fraction_within_the_sampling_bound(gaspra, mask_deg):
    """Midpoint sampling misplaces each window edge by at most half a step and misses
    only windows shorter than a step: |error| <= (windows + 1) / samples."""
    sc, traj, _ = gaspra
    lat, lon = np.radians([0.0, 40.0, -65.0]), np.radians([0.0, 120.0, 250.0])
    r, n = sm.surface_points(sc.body, lat, lon)
    n_samples = 4096
    got = sm.sampled_fraction(sm.sample_positions(traj, n_samples), r, n, math.radians(mask_deg))
    sites = [site_from_latlon(sc.body, f"s{k}", lat[k], lon[k]) for k in range(3)]
    for w, g in zip(find_windows_many(traj, sites, math.radians(mask_deg)), got, strict=True):
        exact = float(np.sum(w[:, 1] - w[:, 0])) / traj.duration_s
        assert abs(g - exact) <= (len(w) + 1) / n_samples
        assert 0.05 < exact < 0.95  # the sites see the orbiter, and not always


def test_map_interpolates_its_samples(gaspra):
    sc, traj, vmap = gaspra
    assert np.allclose(vmap(vmap.lat_deg[:, None], vmap.lon_deg[None, :]), vmap.fraction,
                       atol=1e-9)  # fmt: skip
    rng = np.random.default_rng(3)
    lat, lon = rng.uniform(-85.0, 85.0, 40), rng.uniform(0.0, 360.0, 40)
    r, n = sm.surface_points(sc.body, np.radians(lat), np.radians(lon))
    direct = sm.sampled_fraction(sm.sample_positions(traj, vmap.n_samples), r, n)
    assert np.max(np.abs(vmap(lat, lon) - direct)) < 0.01  # visible fraction


def test_images_of_a_symmetric_map_fit_equally():
    """A map even in latitude and in cos(2 lon) has every mirror image as a solution."""
    lat = np.linspace(-90.0, 90.0, 91)
    lon = np.arange(0.0, 360.0, 2.0)
    la, lo = np.meshgrid(np.radians(lat), np.radians(lon), indexing="ij")
    frac = 0.3 + 0.1 * np.sin(la) ** 2 + 0.05 * np.cos(2.0 * lo) * np.cos(la)
    pad = sm.PAD
    spline = RectBivariateSpline(
        lat,
        np.concatenate([lon[-pad:] - 360.0, lon, lon[:pad] + 360.0]),
        np.concatenate([frac[:, -pad:], frac, frac[:, :pad]], axis=1),
    )
    vmap = sm.VisibilityMap(lat, lon, frac, 1, spline)
    x = np.array([25.0, -50.0, 10.0, 30.0, 75.0, 300.0])
    lat6, lon6 = sf.layout_latlon_deg(x)
    target = vmap(lat6, lon6)
    images = su.symmetry_images(x)
    assert images.shape == (512, 6) and np.allclose(images[0], x)
    assert np.max(sf.rms_residual(images.T, vmap, target)) < 1e-5
    fits = [sf.LayoutFit(x, 0.0, 0, "ok", ""), sf.LayoutFit(images[77], 0.0, 1, "ok", "")]
    u = su.uniqueness(vmap, target, fits)
    assert u.statement.startswith("unique") and u.n_images == 512


def test_fit_matches_its_own_table2_and_recovers_the_sites(gaspra):
    """End to end on Gaspra (2 orbits), Table 2 simulated from known sites.

    All six parameters free: the best fit reproduces the six fractions (RMS below 5e-4,
    the map's error), and the known sites are among the exact answers the optimiser
    seeds find, to within 1 deg modulo the mirror images. Table 2 alone may have several
    exact layouts (here a second one, about 48 deg away): the report says so, and the
    uniqueness statement must not claim "unique" then. With the three latitudes given,
    the pair angles are recovered by the best fit itself.
    """
    sc, traj, vmap = gaspra
    target = sf.exact_fractions(traj, sc.body, TRUTH_DEG)
    fits = sf.fit_layout(vmap, target, range(8))
    x, f, _ = sf.refine_exact(traj, sc.body, vmap, fits[0].params_deg, target)
    assert np.sqrt(np.mean((f - target) ** 2)) < 5e-4
    exact = [fit for fit in fits if fit.rms < 5e-4]
    assert min(_distance_deg(fit.params_deg, TRUTH_DEG) for fit in exact) <= 1.0
    far = max(_distance_deg(fit.params_deg, TRUTH_DEG) for fit in exact)
    u = su.uniqueness(vmap, target, fits)
    assert u.statement.startswith("unique") == (far <= 1.0), (u.statement, far)
    known = [(v - 0.01, v + 0.01) for v in TRUTH_DEG[:3]] + [sf.THETA_BOUNDS_DEG] * 3
    fits = sf.fit_layout(vmap, target, range(2), bounds=known)
    x, f, _ = sf.refine_exact(traj, sc.body, vmap, fits[0].params_deg, target)
    assert _distance_deg(x, TRUTH_DEG) <= 1.0
    assert np.sqrt(np.mean((f - target) ** 2)) < 5e-4


def test_fitted_sites_go_through_the_loader():
    x = np.array([12.5, -40.0, 70.0, 350.0, 10.0, 200.0])
    values = fitted_values(x, [f"p{k + 1}" for k in range(6)])
    sc = load_scenario(io.BytesIO(GASPRA.read_bytes()), str(GASPRA), values=values)
    lat, lon = sf.layout_latlon_deg(x)
    got = {p.name: (math.degrees(p.lat_rad), math.degrees(p.lon_rad)) for p in sc.probes}
    for k in range(6):
        g_lat, g_lon = got[f"p{k + 1}"]
        assert g_lat == pytest.approx(lat[k], abs=1e-12)
        assert -180.0 < g_lon <= 180.0
        assert (g_lon - lon[k]) % 360.0 == pytest.approx(0.0, abs=1e-9)
