"""Catalogue bodies from real data (eros-near, vesta-dawn) and the real-field what-if."""

import math
from pathlib import Path

import numpy as np
import pytest

from relaysim.physics.fields import COMPARE_GRAVITY
from relaysim.physics.polyhedron import check_closed, read_mesh
from relaysim.physics.real_bodies import REAL_BODIES, bundled_file, equal_volume_ellipsoid_m
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import ScenarioError, load_scenario_path

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"


def test_the_equal_volume_ellipsoid_of_an_ellipsoid_mesh_is_that_ellipsoid(ellipsoid_mesh):
    axes = np.array([3000.0, 2000.0, 1000.0])
    v, f = ellipsoid_mesh(axes, 160, 320)
    assert check_closed(v, f) > 0  # closed and outward
    got = equal_volume_ellipsoid_m(v, f)
    np.testing.assert_allclose(got, axes, atol=2.0)  # metres, a 160 x 320 mesh


def test_the_eros_entry_is_the_meshs_equal_volume_ellipsoid_with_the_near_gm():
    v, f = read_mesh(bundled_file("eros007790.tab"))
    entry = REAL_BODIES["eros-near"]
    b = entry.body
    np.testing.assert_allclose(b.semi_axes_m, equal_volume_ellipsoid_m(v, f), atol=1.0)
    assert b.mu_m3_s2 == pytest.approx(4.46275e5, rel=1e-12)
    assert 4 / 3 * math.pi * np.prod(b.semi_axes_m) == pytest.approx(2.526e12, rel=1e-3)
    assert b.spin_period_s == pytest.approx(5.27025547 * 3600.0)


def _write(tmp_path, body_lines, radius_km=35.0):
    p = tmp_path / "s.toml"
    p.write_text(
        'name = "real"\nduration_orbits = 1\n[body]\n' + body_lines + "\n"
        '[[orbiters]]\nname = "o"\n'
        f"circular_radius_km = {radius_km}\ninclination_deg = 90.0\n"
        '[[probes]]\nname = "p"\nlat_deg = 10.0\nlon_deg = 20.0\n[output]\nplots = false\n'
    )
    return str(p)


def test_a_real_catalogue_body_brings_its_field_and_a_choice_of_model(tmp_path):
    sc = load_scenario_path(_write(tmp_path, 'catalogue = "eros-near"'))
    assert sc.gravity == "harmonics" and sc.field.degree == 16
    assert Path(sc.field.shape_file).name == "eros007790.tab" and sc.field.facets == 7790
    assert sc.body.mu_m3_s2 == pytest.approx(4.46275e5)
    sc = load_scenario_path(_write(tmp_path, 'catalogue = "eros-near"\ngravity = "polyhedron"'))
    assert sc.gravity == "polyhedron" and Path(sc.field.shape_file).name == "eros007790.tab"
    sc = load_scenario_path(_write(tmp_path, 'catalogue = "eros-near"\ngravity = "c20c22"'))
    assert sc.field is None and sc.body.a_m == pytest.approx(16809.96)
    sc = load_scenario_path(_write(tmp_path, 'catalogue = "vesta-dawn"', 600.0))
    assert Path(sc.field.harmonics_file).name == "VESTA20H.txt" and sc.field.file_degree == 20
    assert sc.body.mu_m3_s2 == pytest.approx(1.72882449693e10, rel=1e-12)


def test_a_real_body_without_the_models_data_is_refused_naming_the_key(tmp_path):
    with pytest.raises(ScenarioError, match=r"body\.shape_file"):
        load_scenario_path(
            _write(tmp_path, 'catalogue = "vesta-dawn"\ngravity = "polyhedron"', 600.0)
        )


def test_the_vesta_what_if_twin_is_seed_003s_vesta2_and_the_table_holds_both_runs():
    dawn = load_scenario_path(str(SCEN / "vesta2-dawn.toml"), ["duration_orbits=3"])
    seed = load_scenario_path(str(SCEN / "vesta2.toml"))
    twin = dawn.compare_twin()
    assert dawn.compare_gravity == "c20c22" and list(COMPARE_GRAVITY)[0] == "none"
    assert twin.field is None and twin.gravity == seed.gravity == "c20c22"
    assert twin.body.density_kg_m3 == seed.body.density_kg_m3 == 3500.0
    np.testing.assert_array_equal(twin.body.semi_axes_m, seed.body.semi_axes_m)
    assert twin.orbiters == seed.orbiters and twin.probes == seed.probes
    res = run_scenario(dawn, plots=False)
    table = res.tables["field_whatif"]
    alone = run_scenario(twin, plots=False).tables["visibility"].set_index("probe")
    np.testing.assert_array_equal(
        table.set_index("probe")["visible_fraction_compare"], alone["visible_fraction"]
    )
    mine = res.tables["visibility"].set_index("probe")["visible_fraction"]
    np.testing.assert_array_equal(table.set_index("probe")["visible_fraction"], mine)
    assert np.all(np.isfinite(table["mean_relay_rate_compare_bps"]))
    assert any(n.startswith("what-if (field_whatif)") for n in res.notes)
    off = load_scenario_path(str(SCEN / "vesta2-dawn.toml"),
                             ["duration_orbits=1", "output.compare_gravity=none"])  # fmt: skip
    assert "field_whatif" not in run_scenario(off, plots=False).tables
