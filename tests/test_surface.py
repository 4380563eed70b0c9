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
