"""Real gravity fields from scenario files (body.gravity = "harmonics" | "polyhedron"):
what the loader reads, which field a run uses, and the notes a run leaves."""

from pathlib import Path

import numpy as np
import pytest

from relaysim.physics.fields import PolyhedronField
from relaysim.physics.gravity import gravity_model
from relaysim.physics.harmonics import SphericalHarmonics
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import load_scenario_path

SCEN = Path(__file__).resolve().parents[1] / "scenarios"


def test_eros_harmonics_reads_its_mesh_and_runs_with_a_note():
    sc = load_scenario_path(
        str(SCEN / "eros-harmonics.toml"), ["body.harmonics_degree=4", "duration_orbits=1"]
    )
    f = sc.field
    assert (f.model, f.facets, f.field_degree) == ("harmonics", 7790, 4)
    assert f.brillouin_m == pytest.approx(17.685e3, rel=1e-3)
    assert sc.body.mu_m3_s2 == pytest.approx(4.46275e5, rel=1e-12)
    field = sc.gravity_field()
    assert isinstance(field, SphericalHarmonics) and field.degree == 4
    assert sc.gravity_field() is field  # built once
    res = run_scenario(sc, plots=False)
    assert "gravity: harmonics to degree 4 derived from eros007790.tab (7790 facets)" in res.notes
    orbit = res.tables["orbit"].iloc[0]
    assert orbit["status"] == "ok" and orbit["jacobi_rel_drift"] < 1e-8
    assert not any("Brillouin" in n for n in res.notes)  # 35 km: outside 17.7 km


def test_an_orbit_inside_the_brillouin_sphere_is_flagged():
    # 12 km over the y axis: outside the 20 x 7 x 7 km ellipsoid, inside the mesh's 17.7 km
    sc = load_scenario_path(
        str(SCEN / "eros-harmonics.toml"),
        ["body.harmonics_degree=4", "duration_orbits=0.2",
         "orbiters.0.position_km=[0.0, 12.0, 0.0]", "orbiters.0.velocity_m_s=[0.0, 0.0, 6.0]"],
    )  # fmt: skip
    res = run_scenario(sc, plots=False)
    warn = [n for n in res.notes if "inside the Brillouin sphere (17.685 km)" in n]
    assert warn and "'relay'" in warn[0]


def test_the_dawn_field_takes_the_files_gm_and_coefficients():
    sc = load_scenario_path(str(SCEN / "vesta2-dawn.toml"))
    assert sc.field.file_gm_m3_s2 == pytest.approx(1.728824496930e10, rel=1e-12)
    assert sc.body.mu_m3_s2 == pytest.approx(sc.field.file_gm_m3_s2, rel=1e-12)
    field = sc.gravity_field()
    assert field.degree == 20 and field.radius_m == 265e3
    assert field.cbar[2, 0] == pytest.approx(-0.03177939699038, rel=1e-12)


def test_harmonics_of_the_ellipsoid_to_degree_two_are_the_c20c22_field(tmp_path):
    text = (SCEN / "gaspra.toml").read_text().replace('gravity = "c20c22"', 'gravity = "harmonics"')
    path = tmp_path / "g.toml"
    path.write_text(text)
    sc = load_scenario_path(str(path), ["body.harmonics_degree=2"])
    assert sc.field.describe() == "harmonics to degree 2 of the homogeneous ellipsoid"
    r = np.array([[30e3, 5e3, -2e3], [0.0, 0.0, 25e3]])
    ref = gravity_model("c20c22", sc.body).acceleration(r)
    got = sc.gravity_field().acceleration(r)  # the odd terms are rounding (~1e-17)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max())


def test_the_polyhedron_scenario_uses_the_mesh_at_the_scenarios_gm():
    sc = load_scenario_path(str(SCEN / "eros-polyhedron.toml"))
    field = sc.gravity_field()
    assert isinstance(field, PolyhedronField) and sc.field.facets == 1708
    assert field.mu_m3_s2 == pytest.approx(4.46275e5, rel=1e-12)
    far = np.array([[2e6, 0.0, 0.0]])
    assert field.acceleration(far)[0, 0] == pytest.approx(-4.46275e5 / 4e12, rel=1e-4)
