"""Surface sites: on the ellipsoid, unit outward normals, the seed-003 layout rule."""

import math

import numpy as np
import pytest

from relaysim.physics.body import CATALOGUE, Ellipsoid
from relaysim.physics.surface import paper_layout, site_from_latlon

SPHERE = Ellipsoid("sphere", 1000.0, 1000.0, 1000.0, 2000.0, 3600.0)
BODIES = [CATALOGUE["vesta"], CATALOGUE["eros"], CATALOGUE["gaspra"], SPHERE]


@pytest.mark.parametrize("body", BODIES, ids=lambda b: b.name)
def test_sites_lie_on_surface_with_unit_gradient_normal(body):
    rng = np.random.default_rng(7)
    for lat, lon in zip(
        rng.uniform(-np.pi / 2, np.pi / 2, 50), rng.uniform(-4, 4, 50), strict=True
    ):
        s = site_from_latlon(body, "p", lat, lon)
        assert abs(body.shape_function(s.r_m)) < 1e-9
        assert abs(np.linalg.norm(s.normal) - 1.0) < 1e-12
        # planetocentric: r_m points along (cos lat cos lon, cos lat sin lon, sin lat)
        u = np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
        assert np.linalg.norm(np.cross(s.r_m / np.linalg.norm(s.r_m), u)) < 1e-12
        assert np.dot(s.r_m, u) > 0
        # normal = normalised gradient of the shape function, by central differences
        h = 1e-3 * body.c_m
        grad = np.array(
            [
                (body.shape_function(s.r_m + h * e) - body.shape_function(s.r_m - h * e)) / (2 * h)
                for e in np.eye(3)
            ]
        )
        assert np.linalg.norm(grad / np.linalg.norm(grad) - s.normal) < 1e-8
        # outward: a step along the normal leaves the body
        assert body.shape_function(s.r_m + 1.0 * s.normal) > 0.0


def test_sphere_normal_is_radial():
    for lat, lon in [(0.0, 0.0), (0.3, 2.0), (-1.2, -2.5), (math.pi / 2, 0.0)]:
        s = site_from_latlon(SPHERE, "p", lat, lon)
        assert np.linalg.norm(s.normal - s.r_m / SPHERE.a_m) < 1e-12
        assert abs(np.linalg.norm(s.r_m) - SPHERE.a_m) < 1e-9


def test_axis_points_of_triaxial_body():
    body = CATALOGUE["ida"]
    assert np.allclose(site_from_latlon(body, "x", 0, 0).r_m, [body.a_m, 0, 0], atol=1e-6)
    assert np.allclose(site_from_latlon(body, "y", 0, math.pi / 2).r_m, [0, body.b_m, 0], atol=1e-6)
    assert np.allclose(site_from_latlon(body, "z", math.pi / 2, 0).r_m, [0, 0, body.c_m], atol=1e-6)


@pytest.mark.parametrize(
    "lat, lon, arg",
    [
        (math.radians(95), 0.0, "lat_rad"),
        (float("nan"), 0.0, "lat_rad"),
        (0.0, float("inf"), "lon_rad"),
    ],
)
def test_bad_angles_rejected_naming_argument(lat, lon, arg):
    with pytest.raises(ValueError, match=arg):
        site_from_latlon(SPHERE, "p", lat, lon)


def test_paper_layout_pairs_split_across_latitudes():
    body = CATALOGUE["ida"]
    lats = np.radians([-30.0, 0.0, 30.0])
    sites = paper_layout(body, lats, np.random.default_rng(1))
    assert [s.name for s in sites] == ["p1", "p2", "p3", "p4", "p5", "p6"]
    for k in range(3):
        a, b = sites[k], sites[k + 3]
        assert a.lat_rad == pytest.approx(lats[k])
        assert b.lat_rad == pytest.approx(lats[(k + 1) % 3])
        dlon = (b.lon_rad - a.lon_rad) % (2 * math.pi)
        assert dlon == pytest.approx(math.pi, abs=1e-12)
    # every latitude carries two probes
    assert sorted(np.round(np.degrees([s.lat_rad for s in sites]), 9)) == [-30, -30, 0, 0, 30, 30]
    # seeded: same seed, same layout; another seed, other longitudes
    again = paper_layout(body, lats, np.random.default_rng(1))
    assert all(np.array_equal(s.r_m, t.r_m) for s, t in zip(sites, again, strict=True))
    other = paper_layout(body, lats, np.random.default_rng(2))
    assert not np.allclose([s.lon_rad for s in sites], [s.lon_rad for s in other])


def test_paper_layout_validates_inputs():
    with pytest.raises(ValueError, match="lats_rad"):
        paper_layout(SPHERE, [0.0, 0.1], np.random.default_rng(0))
    with pytest.raises(ValueError, match="names"):
        paper_layout(SPHERE, [0.0, 0.1, 0.2], np.random.default_rng(0), names=["a"])


# --- issue 17: messages, read-only sites, the documented draw of paper_layout ------------


@pytest.mark.parametrize(
    "lat, lon, message",
    [
        ("north", 0.0, "lat_rad must be a real number, got 'north'"),
        (None, 0.0, "lat_rad must be a real number, got None"),
        (0.0, [1.0], "lon_rad must be a real number, got [1.0]"),
        (float("nan"), 0.0, "lat_rad must be finite, got nan"),
        (0.0, float("-inf"), "lon_rad must be finite, got -inf"),
        (2.0, 0.0, "lat_rad must lie in [-pi/2, pi/2], got 2.0 rad"),
    ],
)
def test_bad_angles_are_refused_with_a_message_naming_the_argument(lat, lon, message):
    with pytest.raises(ValueError) as err:
        site_from_latlon(SPHERE, "p", lat, lon)
    assert str(err.value) == message


def test_site_arrays_are_read_only():
    s = site_from_latlon(CATALOGUE["eros"], "p", 0.3, 1.0)
    for arr in (s.r_m, s.normal):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 0.0


def test_paper_layout_follows_the_documented_draw():
    """theta = rng.uniform(0, 2 pi, 3), one call, consuming exactly those three draws:
    probe k at (lat_k, theta_k), probe k+3 at (lat_(k+1) mod 3, theta_k + pi), longitudes
    wrapped to (-pi, pi]."""
    body = CATALOGUE["ida"]
    lats = [-0.5, 0.1, 0.6]
    rng = np.random.default_rng(42)
    sites = paper_layout(body, lats, rng, names=list("abcdef"))
    ref = np.random.default_rng(42)
    theta = ref.uniform(0.0, 2.0 * math.pi, 3)
    assert rng.uniform() == ref.uniform()  # the caller's stream continues after 3 draws
    want = [(lats[k], theta[k]) for k in range(3)]
    want += [(lats[(k + 1) % 3], theta[k] + math.pi) for k in range(3)]
    assert [s.name for s in sites] == list("abcdef")
    for s, (lat, lon) in zip(sites, want, strict=True):
        wrapped = (lon + math.pi) % (2 * math.pi) - math.pi
        wrapped = math.pi if wrapped == -math.pi else wrapped
        assert s.lat_rad == lat and -math.pi < s.lon_rad <= math.pi
        assert s.lon_rad == pytest.approx(wrapped, abs=1e-12)
        np.testing.assert_allclose(s.r_m, site_from_latlon(body, "x", lat, lon).r_m, atol=1e-6)


def test_site_arrays_stack_positions_and_normals():
    from relaysim.physics.surface import site_arrays

    sites = [site_from_latlon(SPHERE, str(k), 0.1 * k, 0.3 * k) for k in range(4)]
    r, n = site_arrays(sites)
    assert r.shape == n.shape == (4, 3) and r.dtype == n.dtype == np.float64
    assert r.tolist() == [s.r_m.tolist() for s in sites]
    assert n.tolist() == [s.normal.tolist() for s in sites]
    r0, n0 = site_arrays([])
    assert r0.shape == n0.shape == (0, 3)
    # a hand-made site with integer coordinates: still float arrays
    from relaysim.physics.surface import Site

    hand = Site("h", 0.0, 0.0, np.array([1000, 0, 0]), np.array([1, 0, 0]))
    r1, n1 = site_arrays([hand])
    assert r1.dtype == n1.dtype == np.float64 and r1.tolist() == [[1000.0, 0.0, 0.0]]
