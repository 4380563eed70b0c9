"""Per-orbiter work in worker processes gives the run that the calling process gives.

The propagation, the windows and their statistics of each orbiter may be computed in
forked workers (relaysim.physics.workers); every table must be the same, exactly.
"""

import math
from pathlib import Path

import pytest

import relaysim.runner.stages as stages
from relaysim.physics.workers import usable_workers
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import load_scenario_path

TWO = Path(__file__).parent.parent / "scenarios" / "gaspra-two-relays.toml"


@pytest.mark.skipif(usable_workers(2) < 2, reason="needs Linux and 2 cores")
def test_workers_give_every_table_exactly(monkeypatch):
    sc = load_scenario_path(str(TWO), ["duration_orbits=6", "output.plots=false"])
    monkeypatch.setattr(stages, "PARALLEL_MIN_ORBITS", math.inf)
    assert not stages.per_orbiter_in_workers(sc)
    here = run_scenario(sc)
    monkeypatch.setattr(stages, "PARALLEL_MIN_ORBITS", 0.0)
    assert stages.per_orbiter_in_workers(sc)
    there = run_scenario(sc)
    assert set(here.tables) == set(there.tables)
    for name, table in here.tables.items():
        assert table.equals(there.tables[name]), name
    for name, tr in here.trajectories.items():
        assert (tr.y_nodes == there.trajectories[name].y_nodes).all()
    assert here.windows.keys() == there.windows.keys()
    assert all((here.windows[k] == there.windows[k]).all() for k in here.windows)


def test_one_orbiter_or_a_short_run_stays_in_this_process():
    sc = load_scenario_path(str(TWO), ["duration_orbits=6"])
    assert not stages.per_orbiter_in_workers(sc)  # 2 x 6 periods < PARALLEL_MIN_ORBITS
    one = load_scenario_path(str(TWO.with_name("gaspra.toml")))
    assert not stages.per_orbiter_in_workers(one)
