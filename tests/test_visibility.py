"""Elevation and segment occlusion: analytic cases and the convex-body equivalence."""

import math

import numpy as np
import pytest

from relaysim.physics.body import CATALOGUE, Ellipsoid
from relaysim.physics.surface import site_from_latlon
from relaysim.physics.visibility import (
    elevation_many_rad,
    elevation_rad,
    segment_clear,
    sites_see_each_other,
)

SPHERE = Ellipsoid("sphere", 1000.0, 1000.0, 1000.0, 2000.0, 3600.0)
BODIES = [CATALOGUE["vesta"], CATALOGUE["eros"], CATALOGUE["gaspra"], SPHERE]


def test_elevation_analytic_on_sphere():
    s = site_from_latlon(SPHERE, "p", 0.0, 0.0)  # at (R, 0, 0), normal +x
    pts = np.array([[1500.0, 0, 0], [1000.0, 300.0, 0], [1300.0, 300.0, 0], [700.0, 300.0, 0]])
    expected = [math.pi / 2, 0.0, math.pi / 4, -math.pi / 4]
    assert np.allclose(elevation_rad(s, pts), expected, atol=1e-12)
    # many-site form agrees with the single-site form
    s2 = site_from_latlon(SPHERE, "q", 0.4, 1.0)
    both = elevation_many_rad(np.array([s.r_m, s2.r_m]), np.array([s.normal, s2.normal]), pts)
    assert np.allclose(both[1], elevation_rad(s2, pts), atol=0)


@pytest.mark.parametrize("body", BODIES, ids=lambda b: b.name)
def test_elevation_positive_iff_segment_clear_on_convex_body(body):
    rng = np.random.default_rng(3)
    n = 4000
    lats = np.arcsin(rng.uniform(-1, 1, 40))
    lons = rng.uniform(-np.pi, np.pi, 40)
    checked = 0
    for lat, lon in zip(lats, lons, strict=True):
        s = site_from_latlon(body, "p", lat, lon)
        q = rng.uniform(-3, 3, (n, 3)) * body.semi_axes_m
        el = elevation_rad(s, q)
        keep = np.abs(el) > 1e-9
        p = np.broadcast_to(s.r_m, q.shape)
        clear = segment_clear(body, p, q)
        assert np.array_equal(clear[keep], el[keep] > 0)
        checked += keep.sum()
    assert checked > 0.99 * 40 * n


@pytest.mark.parametrize("body", BODIES, ids=lambda b: b.name)
def test_segment_clear_against_brute_force(body):
    rng = np.random.default_rng(5)
    p = rng.uniform(-2.5, 2.5, (500, 3)) * body.semi_axes_m
    q = rng.uniform(-2.5, 2.5, (500, 3)) * body.semi_axes_m
    s = np.linspace(0.0, 1.0, 4001)[1:-1]
    pts = p[:, None, :] + s[None, :, None] * (q - p)[:, None, :]
    f_min = body.shape_function(pts).min(axis=1)
    clear = segment_clear(body, p, q)
    assert np.all(~clear[f_min < -1e-9])  # a sampled interior point means blocked
    assert np.all(f_min[clear] >= -1e-9)
    assert np.all(f_min[~clear] < 1e-3)  # blocked segments come close to the interior
    assert 0.1 < clear.mean() < 0.9  # both outcomes are exercised


def test_segment_endpoint_on_surface_leaving_outward_is_clear():
    body = CATALOGUE["eros"]
    s = site_from_latlon(body, "p", 0.2, 0.7)
    # tangent-plane directions tilted up/down by 1e-6 rad: clear/blocked
    t = np.cross(s.normal, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    for tilt, expect in [(1e-6, True), (-1e-6, False)]:
        direction = math.cos(tilt) * t + math.sin(tilt) * s.normal
        assert bool(segment_clear(body, s.r_m, s.r_m + 5 * body.a_m * direction)) is expect
    # a site slightly perturbed off the surface (round-off size) still counts as on it
    assert bool(segment_clear(body, s.r_m * (1 - 1e-13), s.r_m + 1e3 * s.normal))


def test_probe_to_probe_line_of_sight():
    body = CATALOGUE["gaspra"]
    a = site_from_latlon(body, "a", 0.1, 0.2)
    b = site_from_latlon(body, "b", 0.1, 0.21)  # close neighbours: chord still dips inside
    c = site_from_latlon(body, "c", -0.3, 2.5)
    assert not sites_see_each_other(body, a, b)
    assert not sites_see_each_other(body, a, c)
    assert sites_see_each_other(body, a, a)
    # two points above the surface on the same side see each other, through it they do not
    up = 100.0
    assert bool(segment_clear(body, a.r_m + up * a.normal, b.r_m + up * b.normal))
    assert not bool(segment_clear(body, a.r_m + up * a.normal, -a.r_m))
