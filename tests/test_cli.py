"""End to end from the command line: every bundled scenario runs; outputs keep the contract."""

import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.cli import main
from relaysim.output.ccsds_oem import read_oem
from relaysim.output.ccsds_tdm import read_tdm
from relaysim.output.contact_plan import read_ion_contact_plan

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))

CONTRACT = {
    "orbit.csv": [
        "orbiter",
        "status",
        "end_s",
        "mean_speed_rotating_m_s",
        "mean_speed_inertial_m_s",
        "min_altitude_m",
        "max_altitude_m",
        "min_radius_m",
        "max_radius_m",
        "jacobi_rel_drift",
    ],
    "visibility.csv": [
        "orbiter",
        "probe",
        "lat_deg",
        "lon_deg",
        "visible_fraction",
        "n_windows",
        "mean_window_s",
        "max_window_s",
        "max_gap_s",
        "mean_range_visible_m",
        "min_range_visible_m",
        "max_range_visible_m",
    ],
    "contacts.csv": ["orbiter", "probe", "start_s", "end_s"],
    "rates.csv": ["probe", "visible_fraction", "alpha", "data_rate_bps", "send_rate_bps"],
    "buffers.csv": [
        "node",
        "generated_bits",
        "delivered_bits",
        "dropped_bits",
        "final_bits",
        "peak_bits",
        "mean_bits",
    ],
    "network.csv": ["src", "dst", "link_rate_bps", "delivered_bits", "effective_rate_bps"],
}
RANGING_CONTRACT = {
    "ranges.csv": ["t_tx_s", "t_rx_s", "orbiter", "probe", "true_range_m", "measured_range_m"],
    "fixes.csv": ["t_s", "target", "method", "n_anchors", "error_m", "crlb_m"],
}


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_bundled_scenario_runs_to_completion(path, tmp_path):
    out = tmp_path / path.stem
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    assert (out / "summary.md").exists()
    contract = dict(CONTRACT)
    tables = tomllib.loads(path.read_text())  # the tables, not words in the comments
    if "ranging" in tables:
        contract.update(RANGING_CONTRACT)
    if tables.get("relay", {}).get("matrix", True) is False:
        contract.pop("network.csv")
    for name, cols in contract.items():
        df = pd.read_csv(out / name)
        missing = [c for c in cols if c not in df.columns]
        assert not missing, f"{name} lacks {missing}"
    orbit = pd.read_csv(out / "orbit.csv")
    assert (orbit.status == "ok").all()
    if "sun" in tables:  # not conserved with the Sun's forces: no value to check
        assert orbit.jacobi_rel_drift.isna().all()
    else:
        assert (orbit.jacobi_rel_drift < 1e-6).all()
    vis = pd.read_csv(out / "visibility.csv")
    assert vis.visible_fraction.between(0, 1).all()
    # every bit accounted for at every probe: generated = delivered + held + dropped
    buf = pd.read_csv(out / "buffers.csv")
    probes = buf[buf.node.isin(vis.probe)]
    held = probes.delivered_bits + probes.final_bits + probes.dropped_bits
    np.testing.assert_allclose(held, probes.generated_bits, rtol=1e-9)
    gen = probes.generated_bits.sum()
    earth = buf[buf.node == "earth"].delivered_bits.sum()
    orbiters = buf[buf.node.isin(orbit.orbiter)].final_bits.sum()
    assert earth + orbiters + probes.final_bits.sum() + probes.dropped_bits.sum() == pytest.approx(
        gen, rel=1e-6
    )  # the rest is in flight on a link (light time, ~1e-6 of the total)


def test_impact_mid_run_is_a_result(tmp_path):
    """Vesta with [0, 1.5, 0, 3, 0, 1.0] hits the surface: status impact, partial tables."""
    out = tmp_path / "impact"
    rc = main(
        [
            "run",
            str(ROOT / "scenarios" / "vesta1.toml"),
            "--out",
            str(out),
            "--quiet",
            "--set",
            "orbiters.0.state_normalized=[0.0, 1.5, 0.0, 3.0, 0.0, 1.0]",
            "--set",
            "duration_orbits=20",
        ]
    )
    assert rc == 0
    orbit = pd.read_csv(out / "orbit.csv")
    assert orbit.status.item() == "impact"
    assert 0 < orbit.end_s.item()
    contacts = pd.read_csv(out / "contacts.csv")
    assert (contacts.end_s <= orbit.end_s.item() + 1e-6).all()
    assert "impact" in (out / "summary.md").read_text()


def test_exports_round_trip(tmp_path):
    src = tmp_path / "r.toml"
    src.write_text(
        (ROOT / "scenarios" / "gaspra.toml")
        .read_text()
        .replace("duration_orbits = 100", "duration_orbits = 2")
        + "\n[ranging]\ninterval_s = 120.0\n"
    )
    out = tmp_path / "out"
    assert (
        main(
            [
                "run",
                str(src),
                "--out",
                str(out),
                "--quiet",
                "--export",
                "ion,oem",
                "--export",
                "tdm",
            ]
        )
        == 0
    )
    with open(out / "contact_plan.ion") as fh:
        plan = read_ion_contact_plan(fh)
    contacts = pd.read_csv(out / "contacts.csv")
    long_enough = (np.floor(contacts.end_s) - np.ceil(contacts.start_s)) > 0
    local = [c for c in plan.contacts if 1 not in (c.from_node, c.to_node)]
    assert len(local) == 2 * long_enough.sum()
    to_earth = [c for c in plan.contacts if c.to_node == 1]
    assert len(to_earth) == 1  # one orbiter, its downlink over the whole trajectory
    seg = read_oem(out / "orbit.oem")[0]
    assert seg.state_m.shape[1] == 6 and len(seg.t_s) > 100
    tracks = read_tdm(out / "ranges.tdm")
    ranges = pd.read_csv(out / "ranges.csv")
    assert sum(len(t.range_m) for t in tracks) == len(ranges)
    got = np.sort(np.concatenate([t.range_m for t in tracks]))
    np.testing.assert_allclose(got, np.sort(ranges.measured_range_m), atol=1e-6)


def test_bad_vary_exits_2_naming_the_key(tmp_path, capsys):
    scen = str(ROOT / "scenarios" / "gaspra.toml")
    for spec, key in (
        ("visibility.elevation_mask=0,5", "visibility.elevation_mask"),
        ("visibility.elevation_mask_deg=0,95", "visibility.elevation_mask_deg"),
        ("traffic.alpha", "traffic.alpha"),
        ("traffic.alpha=", "traffic.alpha"),
    ):
        rc = main(["sweep", scen, "--vary", spec, "--out", str(tmp_path / "s"), "--quiet"])
        err = capsys.readouterr().err
        assert rc == 2, spec
        assert key in err and "Traceback" not in err, err
    assert not (tmp_path / "s" / "sweep.csv").exists()


def test_sweep_end_to_end(tmp_path):
    out = tmp_path / "s"
    rc = main(["sweep", str(ROOT / "scenarios" / "gaspra.toml"), "--vary",
               "visibility.elevation_mask_deg=0,10", "--set", "duration_orbits=3", "--out",
               str(out), "--workers", "0", "--quiet"])  # fmt: skip
    assert rc == 0
    df = pd.read_csv(out / "sweep.csv")
    assert list(df["visibility.elevation_mask_deg"]) == [0, 10]
    assert (df.status == "ok").all()
    # a higher mask can only shorten every window
    assert (
        df.orbiter_probe_visible_fraction_mean.iloc[1]
        < df.orbiter_probe_visible_fraction_mean.iloc[0]
    )
    assert (out / "sweep.png").exists()


def test_unknown_export_is_bad_input(tmp_path, capsys):
    rc = main(
        [
            "run",
            str(ROOT / "scenarios" / "gaspra.toml"),
            "--out",
            str(tmp_path / "o"),
            "--export",
            "kml",
        ]
    )
    assert rc == 2 and "kml" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
