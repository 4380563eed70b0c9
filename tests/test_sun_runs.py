"""Runs with the Sun's forces ([sun], [srp]): the peaks the summary reports against hand
values, and a rotating-frame propagation against an independent inertial integration."""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from relaysim.physics.propagate import PropagationSettings, propagate
from relaysim.physics.sun import AU_M, MU_SUN_M3_S2, P1_N_M2
from relaysim.physics.trajectory import rotate_z
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import load_scenario_path

SCEN = Path(__file__).resolve().parents[1] / "scenarios" / "eros-sun-350km.toml"
D = 218.155e9


def test_the_summary_gives_each_forces_peak_and_they_are_the_hand_values():
    sc = load_scenario_path(str(SCEN), ["duration_orbits=1"])
    res = run_scenario(sc, plots=False)
    note = next(n for n in res.notes if n.startswith("forces on 'probe-orbiter'"))
    orbit = res.tables["orbit"].iloc[0]
    r_max = orbit["max_radius_m"]
    sun = float(note.split("sun ")[1].split(" m/s^2")[0])
    srp = float(note.split("srp ")[1].split(" m/s^2")[0])
    # tidal along the Sun line at most 2 mu r / d^3; SRP Cr A/m P1 (AU/d)^2 (seed 002's case)
    assert sun <= 2 * MU_SUN_M3_S2 * r_max / D**3 * 1.01
    assert sun >= 0.5 * 2 * MU_SUN_M3_S2 * r_max / D**3
    assert srp == pytest.approx(2.0 / 1000.0 * P1_N_M2 * (AU_M / D) ** 2, rel=2e-3)
    assert any("jacobi_rel_drift is empty" in n for n in res.notes)
    soi = next(n for n in res.notes if n.startswith("sphere of influence"))
    # seed 002's mu 440,135 m^3/s^2 at 218.155e6 km: 352.4 km (by hand, test_sun.py); the
    # 350 km circular orbit, perturbed, reaches beyond it
    reach = float(soi.split("reach ")[1].split(" km")[0])
    assert ": 352.4 km;" in soi and reach == pytest.approx(r_max / 1e3, abs=0.5)
    assert ("(beyond)" if reach > 352.4 else "(inside)") in soi
    assert math.isnan(orbit["jacobi_rel_drift"])


def test_a_rotating_frame_orbit_with_the_sun_equals_an_inertial_integration():
    # point-mass body, the Sun fixed in the inertial frame: the run's rotating-frame
    # propagation turned to the inertial frame against scipy's DOP853 on the inertial
    # equations written here (independent of the force models' code)
    sc = load_scenario_path(str(SCEN), ["body.gravity=point", "duration_orbits=0.45"])
    mu, w = sc.body.mu_m3_s2, sc.body.omega_rad_s
    tr = propagate("o", sc.body, sc.dynamics(), sc.orbiters[0].state0_array, sc.duration_s,
                   PropagationSettings())  # fmt: skip
    s = np.array([D, 0.0, 0.0])
    k_srp = 1.0 * 2.0 / 1000.0 * P1_N_M2 * AU_M**2
    a_body = sc.body.a_m

    def rhs(t, y):
        r = y[:3]
        d = r - s
        a = -mu * r / np.linalg.norm(r) ** 3
        a += -MU_SUN_M3_S2 * (d / np.linalg.norm(d) ** 3 + s / np.linalg.norm(s) ** 3)
        along = r @ s / np.linalg.norm(s)
        shadow = along < 0 and np.linalg.norm(r - along * s / np.linalg.norm(s)) < a_body
        a += 0.0 if shadow else k_srp * d / np.linalg.norm(d) ** 3
        return np.concatenate([y[3:], a])

    y0 = sc.orbiters[0].state0_array.copy()
    y0[3:] += np.cross([0.0, 0.0, w], y0[:3])  # to the inertial frame at t = 0
    t_end = sc.duration_s
    ref = solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-9)
    ours = rotate_z(tr.position(t_end)[None], w * t_end)[0]  # body frame -> inertial
    assert np.linalg.norm(ours - ref.y[:3, -1]) < 1e-2  # [m] after 10 days
    assert math.isclose(np.linalg.norm(ref.y[:3, -1]), np.linalg.norm(ours), rel_tol=1e-6)


def test_a_circular_orbit_from_its_radius_and_inclination():
    sc = load_scenario_path(
        str(SCEN), ["orbiters.0.circular_radius_km=500", "orbiters.0.inclination_deg=30"]
    )
    y = np.array(sc.orbiters[0].state0_array)
    mu, w = sc.body.mu_m3_s2, sc.body.omega_rad_s
    v_in = y[3:] + np.cross([0.0, 0.0, w], y[:3])
    assert np.linalg.norm(y[:3]) == pytest.approx(500e3, rel=1e-15)
    assert np.linalg.norm(v_in) == pytest.approx(math.sqrt(mu / 500e3), rel=1e-14)
    assert math.degrees(math.atan2(v_in[2], v_in[1])) == pytest.approx(30.0, rel=1e-12)
    assert (
        abs(v_in @ y[:3]) < 1e-12 * np.linalg.norm(v_in) * 500e3
    )  # circular: v perpendicular to r
    assert sc.period_s == pytest.approx(2 * math.pi * math.sqrt(500e3**3 / mu), rel=1e-12)
