"""Navigation in a run (issue 14): the [navigation] table's filter fed by the ranging
processes as the exchanges complete; its tables; and no network output changed by it."""

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.cli import main
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import load_scenario_path

SCEN = Path(__file__).resolve().parents[1] / "scenarios" / "navigation-gaspra.toml"


@pytest.fixture(scope="module")
def runs():
    sc = load_scenario_path(str(SCEN), ["duration_days=0.25"])
    with_nav = run_scenario(sc, plots=False)
    without = run_scenario(dataclasses.replace(sc, navigation=None), plots=False)
    return sc, with_nav, without


def test_navigation_changes_no_network_output(runs):
    _, nav, plain = runs
    nav_tables = {"navigation", "navigation_summary", "navigation_vs_fixes"}
    assert set(nav.tables) - set(plain.tables) == nav_tables
    for name, df in plain.tables.items():
        pd.testing.assert_frame_equal(nav.tables[name], df, check_exact=True, obj=name)


def test_navigation_csv_has_the_contract_columns_and_one_row_per_range(runs):
    sc, res, _ = runs
    nav = res.tables["navigation"]
    for col in ("t_s", "orbiter", "position_error_m", "position_sigma_m", "nees"):
        assert col in nav.columns
    ranges = res.tables["ranges"]
    assert len(nav) == len(ranges)  # every range reached the filter, in time order
    assert np.all(np.diff(nav.t_s.to_numpy()) >= 0)
    np.testing.assert_allclose(np.sort(nav.t_s), np.sort(ranges.t_tag_s), rtol=0, atol=1e-6)
    # the probes' positions are states (estimate = ["probe_positions"]): 4 probes x 3
    assert {f"{p.name}_{a}_error" for p in sc.probes for a in "xyz"} <= set(nav.columns)
    summary = res.tables["navigation_summary"]
    assert set(summary.state) >= {"position", "velocity", "p1_x"}
    vs = res.tables["navigation_vs_fixes"]
    assert vs.filter_updates.iloc[0] == len(nav)
    assert any(n.startswith("navigation (ukf, rotating frame") for n in res.notes)


def test_the_cli_writes_the_navigation_files(tmp_path):
    out = tmp_path / "nav"
    rc = main(["run", str(SCEN), "--out", str(out), "--set", "duration_days=0.05", "--quiet"])
    assert rc == 0
    for name in ("navigation.csv", "navigation_summary.csv", "navigation_vs_fixes.csv",
                 "navigation.png"):  # fmt: skip
        assert (out / name).is_file(), name
    assert "navigation_vs_fixes.csv" in (out / "summary.md").read_text()
