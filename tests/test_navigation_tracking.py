"""DSN and optical tracking fed to the navigation filter beside the relay's ranges (issue 14).

The schedule (tracking_plan), the camera model's partials and its regularity where the
ecliptic angles are singular, the time order of ranges and tracking in one filter, and
an end-to-end run at Gaspra (navigation-gaspra's spread probes, a heliocentric Sun for
Earth's position) in which DSN range and Doppler pin the orbiter.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from relaysim.estimation.consistency import chi2_band
from relaysim.estimation.navigation_config import NavigationConfig
from relaysim.estimation.observables import CameraAngles, OpticalAngles, RelayRange
from relaysim.physics.sun import AU_M, SunEphemeris
from relaysim.runner.navigation import tracking_plan
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import load_scenario_path
from relaysim.scenario.model import SunSpec

ROOT = Path(__file__).resolve().parents[1]


def test_tracking_plan_follows_the_schedule():
    cfg = NavigationConfig(dsn_range_sigma_m=5.0, dsn_doppler_sigma_m_s=1e-4,
                           dsn_interval_s=600.0, dsn_pass_h=8.0, optical_sigma_rad=25e-6,
                           optical_interval_s=7 * 3600.0)  # fmt: skip
    plan = tracking_plan(cfg, 2 * 86400.0)
    t = np.array([i.t_s for i in plan])
    assert np.all(np.diff(t) >= 0.0)
    dsn = [i for i in plan if i.kind != "camera"]
    # two days of 8-h passes, a point every 600 s, each a range and a Doppler, and the
    # third day's first point at the run's last instant
    assert len(dsn) == 2 * (2 * 48 + 1) and all((i.t_s % 86400.0) < 8 * 3600.0 for i in dsn)
    cams = [i.t_s for i in plan if i.kind == "camera"]
    assert cams == [7 * 3600.0 * k for k in range(1, 7)]
    assert tracking_plan(NavigationConfig(), 86400.0) == []  # none by default


def _fd(model, t, x):
    h = np.zeros((2, 6))
    for k in range(6):
        d = np.zeros(6)
        d[k] = 1e-3 if k < 3 else 1e-6
        h[:, k] = (model.predict(t, x + d) - model.predict(t, x - d)).ravel() / (2 * d[k])
    return h


@pytest.mark.parametrize("frame", ["inertial", "rotating"])
def test_camera_partials_match_differences(frame):
    x = np.array([1.2e4, 3e3, 8e3, 1.0, 2.0, -1.0])
    m = CameraAngles([-1.0, -0.3, -0.6], frame=frame, omega_rad_s=2.5e-4)
    h = m.jacobian(1234.0, x)
    # measured: 2e-14 against partials of 7e-5 rad/m
    assert np.max(np.abs(h - _fd(m, 1234.0, x))) < 1e-9 * np.max(np.abs(h))


def test_camera_is_regular_over_the_pole():
    # The body straight below the frame's pole: the ecliptic longitude is undefined there
    # (its partial blows up as 1 / rho), the camera's angles are not.
    x = np.array([1.0, 0.0, 1.5e4, 0.0, 0.0, 0.0])
    cam = CameraAngles(-x[:3])
    assert np.max(np.abs(cam.jacobian(0.0, x))) < 2.0 / 1.5e4  # ~ 1 / range
    assert np.max(np.abs(OpticalAngles().jacobian(0.0, x))) > 0.5  # 1 / (1 m)


@pytest.fixture(scope="module")
def runs():
    sc = load_scenario_path(str(ROOT / "scenarios" / "navigation-gaspra.toml"),
                            ["duration_days=0.5", "seed=3"])  # fmt: skip
    # Gaspra's heliocentric orbit (a 2.21 AU, e 0.17, i 4.1 deg), for Earth's position only:
    # the Sun's tide and pressure are off, the filter flies the same dynamics either way
    sun = SunSpec(SunEphemeris(2.21 * AU_M, 0.17, np.radians(4.1)), third_body=False)
    nav = dataclasses.replace(sc.navigation, dsn_range_sigma_m=5.0, dsn_doppler_sigma_m_s=1e-4,
                              dsn_pass_h=24.0, optical_sigma_rad=25e-6,
                              optical_interval_s=3 * 3600.0)  # fmt: skip
    plain = run_scenario(dataclasses.replace(sc, sun=sun), plots=False)
    tracked = run_scenario(dataclasses.replace(sc, sun=sun, navigation=nav), plots=False)
    return plain, tracked


def test_dsn_and_images_reach_the_filter_in_time_order(runs):
    plain, tracked = runs
    nav = tracked.tables["navigation"]
    assert np.all(np.diff(nav.t_s.to_numpy()) >= 0.0)
    kinds = set(nav.measurement)
    assert "range" in kinds and "camera" in kinds
    assert any(k.startswith("dsn_range_") for k in kinds)
    assert any(k.startswith("dsn_doppler_") for k in kinds)
    assert (nav.measurement == "camera").sum() == 4  # 3 h, 6 h, 9 h, 12 h
    # the ranges are the network's, with or without tracking
    ranges = nav[nav.measurement == "range"]
    assert len(ranges) == len(plain.tables["navigation"]) == len(tracked.tables["ranges"])
    assert (nav[nav.measurement != "range"].probe.fillna("") == "").all()


def test_each_measurement_type_is_consistent(runs):
    _, tracked = runs
    nav = tracked.tables["navigation"]
    kind = nav.measurement.str.replace(r"_(goldstone|canberra|madrid)$", "", regex=True)
    for name, g in nav.groupby(kind):
        dim = 2 if name == "camera" else 1
        # the mean NIS of each type against its 99.9 % band (innovations are white)
        lo, hi = chi2_band(dim, len(g), 0.999)
        assert lo <= g.nis.mean() <= hi, (name, g.nis.mean(), len(g))
    summary = tracked.tables["navigation_summary"]
    assert set(summary.status) == {"ok"}


def test_dsn_pins_the_orbiter(runs):
    plain, tracked = runs
    a = plain.tables["navigation"].iloc[-1]
    b = tracked.tables["navigation"].iloc[-1]
    # Measured (seed 3, half a day, the spread probes of navigation-gaspra): with the
    # relay's ranges alone the joint UKF ends 104 m off with a sigma of 8.1 m (one of this
    # geometry's divergences); with DSN range (5 m) and Doppler (0.1 mm/s) beside them,
    # 0.11 m off with a sigma of 0.14 m.
    assert b.position_sigma_m < 0.1 * a.position_sigma_m
    assert b.position_error_m < 3.0 * b.position_sigma_m


@pytest.mark.parametrize("frame", ["inertial", "rotating"])
def test_range_hessian_matches_differences_of_its_jacobian(frame):
    # The second-order EKF's curvature term: d^2 h / dx^2 of the relay range, with the
    # probe estimated (its (r, p) blocks), against central differences of the analytic H.
    x = np.array([1.2e4, 3e3, 8e3, 1.0, 2.0, -1.0, 4e3, -5e3, 2e3])
    m = RelayRange(probe_index=6, frame=frame, omega_rad_s=2.5e-4)
    t = 1234.0
    got = m.hessian(t, x)[0]
    fd = np.zeros((9, 9))
    for k in range(9):
        d = np.zeros(9)
        d[k] = 1e-2
        fd[:, k] = (m.jacobian(t, x + d)[0] - m.jacobian(t, x - d)[0]) / 2e-2
    # the velocity enters the range linearly: no curvature there, in either frame
    assert np.allclose(got[3:6], 0.0) and np.allclose(got[:, 3:6], 0.0)
    # measured: 1e-13 against entries of 1e-4 1/m
    assert np.max(np.abs(got - fd)) < 1e-8 * np.max(np.abs(got))
    assert np.allclose(got, got.T)
