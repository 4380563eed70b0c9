"""The inertial frame of integration (propagation.frame = "inertial") against the
rotating one: the same body-frame orbit, the same impact time, the same run."""

import math
from pathlib import Path

import numpy as np
import pytest

from relaysim.physics.body import CATALOGUE
from relaysim.physics.dynamics import Dynamics
from relaysim.physics.forces import BodyFixedForce, GravityForce
from relaysim.physics.gravity import gravity_model
from relaysim.physics.propagate import normalized_to_si, propagate
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import load_scenario_path

GASPRA = CATALOGUE["gaspra"]
SCEN = Path(__file__).resolve().parents[1] / "scenarios"


def _both(state_n, periods=10.0, model="c20c22"):
    g = gravity_model(model, GASPRA)
    y0 = normalized_to_si(np.array(state_n), GASPRA)
    t = periods * GASPRA.spin_period_s
    inertial = Dynamics([BodyFixedForce(GravityForce(g), GASPRA.omega_rad_s)], 0.0)
    return propagate("rot", GASPRA, g, y0, t), propagate("in", GASPRA, inertial, y0, t)


def test_the_same_orbit_in_both_frames():
    rot, ine = _both([0.0, 1.25, 0.0, 2.95, 0.0, 1.65], model="ellipsoid")
    assert rot.status == ine.status == "ok"
    t = np.linspace(0.0, rot.t_end_s, 400)
    # measured ~1 mm after 10 spins at ~12 km (both at rtol 1e-11)
    assert np.max(np.linalg.norm(rot.position(t) - ine.position(t), axis=1)) < 0.01
    assert np.max(np.linalg.norm(rot.state(t)[:, 3:] - ine.state(t)[:, 3:], axis=1)) < 1e-5


def test_an_impact_at_the_same_time_in_both_frames():
    rot, ine = _both([0.0, 1.2, 0.0, 0.3, 0.0, 0.2])
    assert rot.status == ine.status == "impact"
    assert ine.t_end_s == pytest.approx(rot.t_end_s, abs=1e-5)  # [s] (measured 1e-6)


def test_the_body_fixed_force_turns_with_the_body():
    g = GravityForce(gravity_model("c20c22", GASPRA))
    f = BodyFixedForce(g, GASPRA.omega_rad_s)
    t = 0.25 * GASPRA.spin_period_s  # the body has turned 90 degrees
    r_in = np.array([[0.0, 30e3, 0.0]])  # inertial +y is the body's +x now
    a_body = g.acceleration(t, np.array([[30e3, 0.0, 0.0]]))[0]
    np.testing.assert_allclose(f.acceleration(t, r_in)[0], [-a_body[1], a_body[0], a_body[2]],
                               rtol=1e-12, atol=1e-20)  # fmt: skip
    assert f.acceleration_xyz(t, *r_in[0]) == pytest.approx(tuple(f.acceleration(t, r_in)[0]))
    h = 1.0
    fd = np.stack(
        [(f.acceleration(t, r_in + h * e) - f.acceleration(t, r_in - h * e)) / (2 * h)
         for e in np.eye(3)],
        2,
    )  # fmt: skip
    g3 = f.gradient(t, r_in)
    np.testing.assert_allclose(fd, g3, rtol=1e-6, atol=1e-7 * np.abs(g3).max())


def test_a_run_in_the_inertial_frame_gives_the_same_tables():
    sc = ["duration_orbits=3", "output.plots=false"]
    rot = run_scenario(load_scenario_path(str(SCEN / "gaspra.toml"), sc))
    ine = run_scenario(
        load_scenario_path(str(SCEN / "gaspra.toml"), [*sc, "propagation.frame=inertial"])
    )
    a, b = rot.tables["visibility"], ine.tables["visibility"]
    np.testing.assert_allclose(b.visible_fraction, a.visible_fraction, rtol=0, atol=1e-7)
    assert list(a.n_windows) == list(b.n_windows)
    assert ine.tables["orbit"].iloc[0]["jacobi_rel_drift"] < 1e-8
    assert math.isfinite(ine.tables["orbit"].iloc[0]["jacobi_rel_drift"])
