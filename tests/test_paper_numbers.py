"""The papers' numbers that we reproduce, computed here by running the code (not read from
reports/paper/), each with the tolerance the reproduction supports; and the direction of
the claims that reports/paper/README.md makes about them.

Sources: seed 000 Table 1 (mean orbital speed), Table 2 (distance moved during a 100 ms
delay); seed 003 Table 2 (visible fractions) and Tables 4-9 (relay rates), as bundled in
relaysim/data (relaysim.experiments.paper_data).
"""

from pathlib import Path

import numpy as np
import pytest

from relaysim.experiments import paper_data
from relaysim.experiments.seed000.delay import delay_experiment
from relaysim.physics.surface import site_from_latlon
from relaysim.physics.window_stats import window_stats_many
from relaysim.physics.windows import find_windows_many
from relaysim.runner.run import propagate_all, run_scenario
from relaysim.scenario.load import load_scenario_path

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _scenario(name):
    return load_scenario_path(str(SCENARIOS / f"{name}.toml"))


@pytest.mark.parametrize(
    "scenario, paper_m_s, rel",  # seed 000 Table 1 'Average Velocity'
    [("vesta2", 329.99, 3e-3), ("gaspra", 7.605, 1e-3)],
)
def test_mean_rotating_speed_matches_seed000_table1(scenario, paper_m_s, rel):
    """Seed 000 Table 1's average velocity is the time-mean rotating-frame speed over seed
    003's 100 orbits (Vesta: orbit 2). Ours: 329.06 (0.28 % low) and 7.6024 m/s (0.034 %
    low). The paper says neither its sampling nor its integrator, so the tolerance is
    what each reproduction has shown, rounded up: 0.3 % and 0.1 %. The speed is mostly
    omega x r (the state is in units of a omega), so gravity enters weakly: G 1 % high
    moves Vesta's mean out of its 0.3 %."""
    _, stats = propagate_all(_scenario(scenario))
    assert stats[0].status == "ok"
    assert stats[0].mean_speed_rotating_m_s == pytest.approx(paper_m_s, rel=rel)


def test_distance_moved_in_100_ms_matches_seed000_table2():
    """Seed 000 Table 2, 100 ms row, the paper's formula (mean speed x (range/c + d)):
    Vesta 33.545 m (ours 33.494), Gaspra 0.7609 m (ours 0.7606). The term speed x d
    (33.0 m) dominates, so 1 % allows the 0.3 % speed tolerance above plus the range
    term (0.5 m on Vesta, ours 8 % above the paper's range)."""
    d = delay_experiment(delays_s=(0.1,), n_samples=200)
    d = d[(d.quantity == "distance_moved_paper_m") & (d.statistic == "mean")]
    got = d.set_index("body").value
    assert got["vesta"] == pytest.approx(33.5454, rel=0.01)
    assert got["gaspra"] == pytest.approx(0.7609, rel=0.01)


def _mean_fraction_over_longitude_shifts(name, shifts_deg):
    """Mean over the six probes of the visible fraction, for each global longitude shift of
    the rule-based sites."""
    sc = _scenario(name)
    trajs, _ = propagate_all(sc)
    traj = trajs[sc.orbiters[0].name]
    out = []
    for shift in np.radians(shifts_deg):
        sites = [site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad + shift) for p in sc.probes]
        found = find_windows_many(traj, sites, sc.elevation_mask_rad)
        stats = window_stats_many(traj, sites, found, traj.duration_s, sc.body)
        out.append(np.mean([s.visible_fraction for s in stats]))
    return np.array(out)


@pytest.mark.parametrize(
    "scenario, step_deg",
    [("vesta2", 30.0), ("ida", 45.0)],  # the two where the paper's mean falls in our range
)
def test_table2_scenario_mean_within_the_unknown_longitude_range(scenario, step_deg):
    """Seed 003 gives its placement rule but not its longitudes, so what the reproduction
    supports is the per-scenario mean over the six probes as the rule's sites turn
    together in longitude: the paper's mean must lie within [min, max] of ours over the
    shifts (a coarse grid of shifts only narrows that range, so it is conservative). It
    does for vesta2 (paper 0.2959, ours 0.2942-0.2966) and ida (0.2765 in 0.255-0.287);
    not for vesta1, eros, gaspra (reports/paper/README.md, 'Visibility probability')."""
    table2 = paper_data.load("seed003_table2_visibility.csv")
    paper_mean = table2[table2.scenario == scenario].visible_fraction.mean()
    means = _mean_fraction_over_longitude_shifts(scenario, np.arange(0.0, 360.0, step_deg))
    assert means.min() <= paper_mean <= means.max(), (paper_mean, means)
    # and the range is narrow: the rule fixes the mean to about 1 % (vesta2) - 12 % (ida)
    assert means.max() - means.min() < 0.15 * paper_mean


@pytest.fixture(scope="module")
def gaspra_run():
    return run_scenario(_scenario("gaspra"), plots=False)


def test_relay_rate_claims_of_the_reproduction(gaspra_run):
    """reports/paper/README.md, Tables 4-9: (1) store-and-forward through one relay cannot
    beat link rate x min(p_src, p_dst) (the destination receives only while it sees the
    relay, the source sends only while it does), and ours reach it within a few %; (2) the
    paper's own rates over its own Table 2 never exceed 0.98 of that bound, below our
    largest ratio and our mean. min p is recomputed here from the run's visibility."""
    net = gaspra_run.tables["network"]
    p = gaspra_run.tables["visibility"].set_index("probe").visible_fraction
    bound = net.link_rate_bps * np.minimum(p[net.src].to_numpy(), p[net.dst].to_numpy())
    ours = net.effective_rate_bps / bound
    assert len(net) == 30
    assert ours.max() <= 1.0 + 1e-9
    assert ours.min() > 0.9  # README: 0.903-1.000 over all six scenarios

    t2 = paper_data.load("seed003_table2_visibility.csv").set_index(["scenario", "probe"])
    t49 = paper_data.load("seed003_tables4to9_networking.csv")
    pp = t2.visible_fraction
    p_src = pp.loc[list(zip(t49.scenario, t49.src, strict=True))].to_numpy()
    p_dst = pp.loc[list(zip(t49.scenario, t49.dst, strict=True))].to_numpy()
    theirs = t49.effective_rate_kbps * 1e3 / (100e3 * np.minimum(p_src, p_dst))
    assert len(theirs) == 180
    assert theirs.max() <= 0.981  # README: 'never exceeds 0.980'
    assert theirs.max() < ours.max()
    gaspra = theirs[(t49.scenario == "gaspra").to_numpy()]
    assert gaspra.mean() < ours.mean()  # README: paper 0.971, ours 0.990 for gaspra
