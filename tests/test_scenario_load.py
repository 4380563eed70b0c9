"""The loader converts units once, at the edge, and applies overrides before validation."""

import io
import math
from pathlib import Path

import pytest

from relaysim.physics.body import CATALOGUE
from relaysim.physics.propagate import normalized_to_si, osculating_period_s
from relaysim.scenario.load import ScenarioError, load_scenario

BASE = b"""
name = "t"
duration_days = 2.5
[body]
catalogue = "vesta"
density_g_cm3 = 3.0
[[orbiters]]
name = "relay"
position_km = [0.0, 400.0, 0.0]
velocity_m_s = [250.0, 0.0, 80.0]
[[probes]]
name = "p1"
lat_deg = 30.0
lon_deg = -120.0
[traffic]
data_rate_kbps = 12.5
buffer_capacity_kbit = 500
"""


def _load(text=BASE, sets=None, values=None):
    return load_scenario(io.BytesIO(text), "t.toml", sets, values)


def test_units_converted_at_the_edge():
    sc = _load()
    assert sc.duration_s == 2.5 * 86400.0
    assert sc.body.a_m == CATALOGUE["vesta"].a_m  # from the catalogue
    assert sc.body.density_kg_m3 == 3000.0  # overridden
    assert sc.orbiters[0].state0 == (0.0, 400e3, 0.0, 250.0, 0.0, 80.0)
    assert sc.probes[0].lat_rad == pytest.approx(math.radians(30.0))
    assert sc.traffic.data_rate_bps == 12500.0
    assert sc.traffic.buffer_capacity_bits == 500e3
    assert sc.traffic.send_rate_bps is None  # "auto": eq. (7)
    assert sc.ranging is None  # no [ranging] table: no ranging


def test_duration_orbits_is_the_osculating_period():
    text = BASE.replace(b"duration_days = 2.5", b"duration_orbits = 3").replace(
        b"position_km = [0.0, 400.0, 0.0]\nvelocity_m_s = [250.0, 0.0, 80.0]",
        b"state_normalized = [0.0, 1.8, 1.2, 3.5, 0.0, -0.85]",
    )
    sc = _load(text)
    body = sc.body
    y0 = normalized_to_si([0.0, 1.8, 1.2, 3.5, 0.0, -0.85], body)
    assert sc.duration_s == pytest.approx(3 * osculating_period_s(y0, body), rel=1e-12)


def test_overrides_strings_and_values():
    sc = _load(sets=["traffic.alpha=0.2", "probes.0.lat_deg=-10"], values={"seed": 9})
    assert sc.traffic.alpha == 0.2 and sc.seed == 9
    assert sc.probes[0].lat_rad == pytest.approx(math.radians(-10.0))
    sc = _load(sets=['traffic.buffer_capacity_kbit="inf"'])
    assert sc.traffic.buffer_capacity_bits == math.inf


def test_probe_layout_follows_seed003_rule():
    text = BASE.replace(
        b'[[probes]]\nname = "p1"\nlat_deg = 30.0\nlon_deg = -120.0\n',
        b"[probe_layout]\nlatitudes_deg = [-30.0, 0.0, 30.0]\nseed = 4\n",
    )
    sc = _load(text)
    assert [p.name for p in sc.probes] == [f"p{k}" for k in range(1, 7)]
    lats = [round(math.degrees(p.lat_rad), 9) for p in sc.probes]
    assert lats == [-30.0, 0.0, 30.0, 0.0, 30.0, -30.0]  # pair k, k+3 split across latitudes
    for k in range(3):  # longitudes theta and theta + pi
        d = (sc.probes[k + 3].lon_rad - sc.probes[k].lon_rad) % (2 * math.pi)
        assert d == pytest.approx(math.pi, abs=1e-12)
    assert [p.lon_rad for p in _load(text).probes] == [p.lon_rad for p in sc.probes]  # seeded


def test_a_byte_order_mark_is_skipped():
    """Editors on Windows write a UTF-8 BOM; the file is still UTF-8 TOML."""
    sc = _load(b"\xef\xbb\xbf" + BASE)
    assert sc.name == "t" and sc.traffic.data_rate_bps == 12500.0


def test_ranging_defaults_give_snapshot_fixes():
    """A [ranging] table on its defaults ranges all probes in view at once (issue 9 item 7),
    and those ranges make orbiter fixes that pass the sanity gates."""
    from relaysim.runner.run import run_scenario

    text = (Path(__file__).parents[1] / "scenarios" / "ranging-orbiter.toml").read_bytes()
    head, _ = text.split(b"[ranging]")
    sc = load_scenario(io.BytesIO(head + b"[ranging]\n"), "r.toml", ["duration_orbits=1"])
    assert sc.ranging.schedule == "simultaneous"
    fixes = run_scenario(sc, plots=False).tables["fix_summary"]
    orbiter = fixes[fixes.target == "relay"]
    assert orbiter.n_ok.sum() > 0


RANGED = (
    BASE
    + b"""
[[probes]]
name = "p2"
lat_deg = -30.0
lon_deg = 60.0
[[probes]]
name = "p3"
lat_deg = 0.0
lon_deg = 150.0
[ranging]
processing_delay_ms = 2.0
processing_delay_offset_us = -0.5
"""
)


def test_navigation_table_turns_navigation_on_in_si_units():
    """[navigation]'s keys as written (issue 14 item 3), us -> s, 0 -> no gate; the seed is
    the scenario's; without the table there is no navigation."""
    assert _load(RANGED).navigation is None
    nav = b"""[navigation]
filter = "ukf"
estimate = ["mu", "probe_positions", "transponder_delay"]
process_noise_psd_m2_s3 = 1e-10
a_priori_position_sigma_m = 50.0
a_priori_velocity_sigma_m_s = 0.02
a_priori_delay_sigma_us = 0.25
gate_probability = 0
"""
    sc = _load(RANGED + nav, values={"seed": 11})
    n = sc.navigation
    assert (n.filter, n.frame) == ("ukf", "rotating")
    assert n.estimate == ("mu", "probe_positions", "transponder_delay")
    assert (n.process_noise_psd_m2_s3, n.a_priori_position_sigma_m) == (1e-10, 50.0)
    assert n.a_priori_velocity_sigma_m_s == 0.02 and n.a_priori_probe_sigma_m == 100.0
    assert n.a_priori_delay_sigma_s == pytest.approx(0.25e-6, rel=1e-15)
    assert n.gate_probability is None and n.seed == 11
    assert sc.ranging.processing_delay_offset_s == pytest.approx(-0.5e-6, rel=1e-15)
    assert _load(RANGED + b"[navigation]\n").navigation.gate_probability == 0.9999


def test_a_duration_override_replaces_the_file_s_duration_key():
    """(test_cost runs every bundled scenario, duration_days ones too, with duration_orbits=5)"""
    sc = _load(sets=["duration_s=600"])
    assert (sc.duration_key, sc.duration_s) == ("duration_s", 600.0)
    with pytest.raises(ScenarioError, match="give exactly one of"):
        _load(values={"duration_s": 600.0, "duration_orbits": 2.0})
