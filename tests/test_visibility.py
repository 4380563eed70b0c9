"""Elevation and segment occlusion: analytic cases and the convex-body equivalence."""

import math
import warnings

import numpy as np
import pytest

from relaysim.physics.body import CATALOGUE, Ellipsoid
from relaysim.physics.surface import site_from_latlon
from relaysim.physics.visibility import (
    elevation_many_rad,
    elevation_rad,
    on_surface,
    segment_clear,
    sites_see_each_other,
    visible_site_pairs,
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


# --- issue 17: round-off at the zenith, warnings, the surface band, site pairs ----------


def test_elevation_straight_up_and_down_is_exactly_plus_minus_90_degrees():
    """Along the normal |n . d| / |d| rounds above 1 for about half the points; the
    elevation must still be +-pi/2, never nan."""
    body = CATALOGUE["eros"]
    rng = np.random.default_rng(0)
    sites = [
        site_from_latlon(body, "p", la, lo)
        for la, lo in zip(np.arcsin(rng.uniform(-1, 1, 60)), rng.uniform(-3, 3, 60), strict=True)
    ]
    h = np.array([1.0, 37.0, 1e3, 1.3e4])
    for s in sites:
        for sign in (1.0, -1.0):
            el = elevation_rad(s, s.r_m + sign * h[:, None] * s.normal)
            assert np.all(np.isfinite(el))
            np.testing.assert_allclose(el, sign * math.pi / 2, rtol=0, atol=5e-8)


def test_points_at_the_site_give_nan_without_warnings():
    s = site_from_latlon(SPHERE, "p", 0.2, 0.3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        el = elevation_rad(s, np.array([s.r_m, s.r_m + 10.0 * s.normal]))
        assert math.isnan(el[0]) and el[1] == pytest.approx(math.pi / 2)
        # a zero-length segment: no 0/0 warning either; a surface point sees itself
        assert bool(segment_clear(SPHERE, s.r_m, s.r_m))
        assert not bool(segment_clear(SPHERE, 0.5 * s.r_m, 0.5 * s.r_m))  # inside


def _on_unit_sphere_band_edge(f_target):
    """A point (x, 0, 0) with x * x - 1.0 == f_target exactly (stepping x by ulps)."""
    x0 = math.sqrt(1.0 + f_target)
    for k in range(-64, 65):
        x = x0 + k * math.ulp(x0)
        if x * x - 1.0 == f_target:
            return x
    raise AssertionError("no exact point found")


def test_surface_band_is_two_tol_over_a_inclusive():
    """On a unit sphere (a = 1 m) the band is |f| <= 2 tol / a; with tol = 2^-10 m that is
    2^-9 exactly: a point at f = -2^-9 exactly counts as on the surface (snapped: a segment
    leaving it outward is clear), one 1.25 tol deep does not (blocked)."""
    unit = Ellipsoid("unit", 1.0, 1.0, 1.0, 1000.0, 3600.0)
    tol = 2.0**-10
    x = _on_unit_sphere_band_edge(-(2.0**-9))
    out = np.array([5.0, 0.0, 0.0])
    assert bool(on_surface(unit, np.array([x, 0.0, 0.0]), tol)[0])
    assert bool(segment_clear(unit, np.array([x, 0.0, 0.0]), out, tol))
    assert bool(segment_clear(unit, out, np.array([x, 0.0, 0.0]), tol))  # either end
    deep = np.array([1.0 - 1.25 * tol, 0.0, 0.0])
    assert not bool(on_surface(unit, deep, tol)[0])
    assert not bool(segment_clear(unit, deep, out, tol))
    assert not bool(segment_clear(unit, out, deep, tol))


@pytest.mark.parametrize("tol_m", [1e-3, 0.01])
def test_on_surface_marks_the_band_around_the_surface(tol_m):
    """Heights h along the outward normal of a 1 km sphere: f = (1 + h/R)^2 - 1, inside the
    band |f| <= 2 tol / R for |h| up to ~tol."""
    pts, want = [], []
    for lat, lon in [(0.0, 0.0), (0.4, -2.0), (-1.1, 2.9), (math.pi / 2, 0.0)]:
        s = site_from_latlon(SPHERE, "p", lat, lon)
        for frac, inside in [
            (0.0, True),
            (0.5, True),
            (-0.5, True),
            (2.0, False),
            (-2.0, False),
            (-1.25, False),
        ]:
            pts.append(s.r_m + frac * tol_m * s.normal)
            want.append(inside)
    got = on_surface(SPHERE, np.array(pts), tol_m)
    assert got.shape == (len(pts),) and got.tolist() == want
    one = on_surface(SPHERE, pts[1], tol_m)
    assert one.shape == (1,) and bool(one[0])
    # the default tolerance is 1 mm: 0.5 mm off is on it, 5 mm off is not
    s = site_from_latlon(SPHERE, "p", 0.3, 0.3)
    assert on_surface(
        SPHERE, np.array([s.r_m + 5e-4 * s.normal, s.r_m - 5e-3 * s.normal])
    ).tolist() == [True, False]  # noqa: E501
    # and segment_clear snaps with the same default: 5 mm deep is blocked, 0.5 mm deep not
    far = s.r_m + 1e4 * s.normal
    assert bool(segment_clear(SPHERE, s.r_m - 5e-4 * s.normal, far))
    assert not bool(segment_clear(SPHERE, s.r_m - 5e-3 * s.normal, far))


def _pairs_brute_force(body, r, tol_m=1e-3):
    """Every pair i < j tested by segment_clear, in a plain double loop."""
    return [
        [i, j]
        for i in range(len(r))
        for j in range(i + 1, len(r))
        if bool(segment_clear(body, r[i], r[j], tol_m))
    ]


def test_visible_site_pairs_on_the_surface_group_coincident_sites(monkeypatch):
    """All on the surface: only coincident sites see each other (chords dip inside); found
    by grouping, without testing pairs; -0.0 and 0.0 coordinates are the same point; two
    sites one ulp apart are distinct (blocked) even where their scaled rows multiplied
    back would round together."""
    body = CATALOGUE["gaspra"]
    a = site_from_latlon(body, "a", 0.2, 0.4).r_m
    b = site_from_latlon(body, "b", -0.7, 2.0).r_m
    pole = np.array([0.0, 0.0, body.c_m])
    neg_pole = np.array([-0.0, 0.0, body.c_m])
    r = np.array([a, b, b, pole, a, b, neg_pole, a + [0.0, 0.0, 0.0]])
    want = _pairs_brute_force(body, r)
    assert want == [[0, 4], [0, 7], [1, 2], [1, 5], [2, 5], [3, 6], [4, 7]]
    import relaysim.physics.visibility as vis

    def no_pair_tests(*args, **kwargs):
        raise AssertionError("the on-surface path must not test pairs")

    monkeypatch.setattr(vis, "segment_clear", no_pair_tests)
    got = visible_site_pairs(body, r)
    assert got.tolist() == want and got.dtype == np.int64
    assert visible_site_pairs(body, r[[0, 1, 3]]).shape == (0, 2)
    assert visible_site_pairs(body, r[[0, 1, 3]]).dtype == np.int64
    assert visible_site_pairs(body, r[[1, 2]]).tolist() == [[0, 1]]
    for m in (0, 1):
        out = visible_site_pairs(body, r[:m])
        assert out.shape == (0, 2) and out.dtype == np.int64
    # 0.5 m-ish below the surface with a 1 m tolerance: still the grouping path
    deep = r - 0.2 * r / np.linalg.norm(r, axis=1)[:, None]
    assert visible_site_pairs(body, deep, surface_tol_m=1.0).tolist() == want


def test_visible_site_pairs_one_ulp_apart_are_distinct():
    body = CATALOGUE["gaspra"]
    axes = body.semi_axes_m
    rng = np.random.default_rng(11)
    for _ in range(2000):  # find p, q one ulp apart in x, equal once multiplied by the axes
        s = site_from_latlon(body, "p", rng.uniform(-1.2, 1.2), rng.uniform(-3, 3)).r_m
        q = s.copy()
        q[0] = np.nextafter(s[0], np.inf)
        if np.array_equal(s * axes, q * axes) and not np.array_equal(s / axes, q / axes):
            break
    else:
        raise AssertionError("no such pair found")
    r = np.array([s, q])
    assert _pairs_brute_force(body, r) == []
    assert visible_site_pairs(body, r).tolist() == []


def test_visible_site_pairs_off_the_surface_test_every_pair_in_chunks():
    """Sites 5 m above the surface, close together: nearby pairs see each other over the
    curve; each pair tested once whatever the chunk size; a site 5 mm deep is inside
    unless the tolerance covers it."""
    body = CATALOGUE["gaspra"]
    sites = [site_from_latlon(body, "p", 0.1 + 0.0005 * k, 0.2) for k in range(4)]
    sites += [site_from_latlon(body, "q", -0.5, 2.0)]
    r = np.array([s.r_m + 5.0 * s.normal for s in sites])
    want = _pairs_brute_force(body, r)
    assert [0, 1] in want and len(want) >= 3
    for chunk in (1, 2, 3, 100):
        got = visible_site_pairs(body, r, chunk_pairs=chunk)
        assert got.tolist() == want and got.dtype == np.int64
    assert visible_site_pairs(body, r[:2]).tolist() == [[0, 1]]
    # two sites 5 mm deep at the same point: blocked by default (inside), on the surface
    # (and so coincident: visible) with a 1 cm tolerance
    deep = np.array([sites[0].r_m - 5e-3 * sites[0].normal] * 2)
    assert visible_site_pairs(body, deep).tolist() == []
    assert visible_site_pairs(body, deep, surface_tol_m=0.01).tolist() == [[0, 1]]
    # a pair 5 mm above and one 5 mm deep (not all on the surface): each pair tested with
    # the given tolerance
    mixed = np.array(
        [
            sites[0].r_m + 5e-3 * sites[0].normal,
            sites[0].r_m - 5e-3 * sites[0].normal,
            sites[1].r_m + 5.0 * sites[1].normal,
        ]
    )
    for tol in (1e-3, 0.01):
        assert visible_site_pairs(body, mixed, tol).tolist() == _pairs_brute_force(body, mixed, tol)
    assert (
        visible_site_pairs(body, mixed, 1e-3).tolist()
        != visible_site_pairs(body, mixed, 0.01).tolist()
    )
