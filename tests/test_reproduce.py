"""`relaysim reproduce` end to end: every experiment's table exists, names its scenario and
carries the paper's numbers beside ours; the paper's own arithmetic checks out.

Seeds 003 and 000 only: the session's ``paper`` fixture (tests/conftest.py, shared with
test_golden.py) runs ``reproduce --only 003,000`` once, about 50 s on two cores. Seeds 002 and
001 take minutes and are tested by test_seed002_reproduction.py and
test_seed001_reproduction.py, their wiring by test_reproduce_seeds.py.
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.experiments import paper_data
from relaysim.experiments.index import RECORD, SEED_TITLES

ROOT = Path(__file__).resolve().parents[1]
TABLES = {  # file -> a column of ours that must exist
    "orbit_statistics.csv": "mean_speed_rotating_m_s",
    "visibility_probability.csv": "visible_fraction",
    "send_rates.csv": "send_rate_bps",
    "networking_rates.csv": "effective_rate_bps",
    "delay_analysis.csv": "value",
    "orbiter_fix_error.csv": "rms_error_m",
    "surface_fix_error.csv": "rms_error_m",
    "visibility_regression.csv": "visible_fraction",
    "tempel2_ensemble.csv": "std",
    "tempel2_ensemble_members.csv": "visible_fraction",
    "relay_loss_whatif.csv": "t_acq_fit_s",
}


def test_the_index_has_a_section_per_seed_and_names_the_seeds_it_covers(paper):
    readme = (paper / "README.md").read_text()
    heads = [ln for ln in readme.splitlines() if ln.startswith("## Seed ")]
    assert heads == [f"## Seed {s}: {SEED_TITLES[s]}" for s in ("003", "000", "002", "001")]
    assert "This run covered seeds 003, 000." in readme
    assert "Kept: none; not covered: 002, 001." in readme
    s002 = readme[readme.index("## Seed 002") :]
    assert s002.count("*Not covered by this index:*") == 2  # 002 and 001, nothing else
    rec = json.loads((paper / RECORD).read_text())["seeds"]
    assert set(rec) == {"003", "000"}
    assert (
        "orbit_statistics.csv" in rec["003"]["files"] and "vesta1/run.json" in rec["003"]["files"]
    )
    assert "delay_analysis.csv" in rec["000"]["files"]
    assert rec["000"]["inputs"] == {
        "orbit_statistics.csv": rec["003"]["files"]["orbit_statistics.csv"]
    }
    for seed in ("003", "000"):
        assert rec[seed]["section"].rstrip() in readme


def test_every_table_names_its_scenario_and_has_paper_values(paper):
    assert (paper / "README.md").exists()
    for name, col in TABLES.items():
        df = pd.read_csv(paper / name)
        assert "scenario" in df.columns and col in df.columns, name
    for name in ("orbit_statistics.csv", "visibility_probability.csv", "send_rates.csv",
                 "networking_rates.csv", "delay_analysis.csv"):  # fmt: skip
        df = pd.read_csv(paper / name)
        assert df["paper_value"].notna().any(), name
    assert len(pd.read_csv(paper / "networking_rates.csv")) == 6 * 30


def test_seed003_claims(paper):
    """Table 3 against eq. (7) of the paper's own Table 2: the implied alpha of each entry,
    recomputed here from the bundled paper data, and the README's numbers on it; the
    paper's relay rates stay below link rate x min(p_i, p_j), ours reach it."""
    sr = pd.read_csv(paper / "send_rates.csv")
    t2 = paper_data.load("seed003_table2_visibility.csv")
    t3 = paper_data.load("seed003_table3_send_rates.csv")
    ref = t2.merge(t3, on=["scenario", "probe"])
    ref["implied"] = ref.send_rate_kbps / 20.0 - 1.0 / ref.visible_fraction
    got = sr.merge(ref, on=["scenario", "probe"])
    np.testing.assert_allclose(got.paper_implied_alpha, got.implied, rtol=0, atol=1e-12)
    a = ref.implied
    readme = (paper / "README.md").read_text()
    inside = int(((a >= 0.1) & (a <= 0.2)).sum())
    assert f"it runs {a.min():.2f}-{a.max():.2f}" in readme
    assert f"{inside} of {len(a)} fall in 0.1-0.2" in readme
    assert "shows which α" not in readme
    net = pd.read_csv(paper / "networking_rates.csv")
    ours = net.effective_rate_bps / net.approx_min_p_rate_bps
    theirs = net.paper_value / net.paper_link_x_min_p_bps
    assert ours.max() <= 1.0 + 1e-9 and ours.max() > 0.999 and ours.mean() > 0.95
    assert theirs.max() < 0.985 and theirs.mean() < ours.mean()
    assert f"never exceeds {theirs.max():.3f}" in readme


def test_relay_whatif_starts_from_the_run_and_reaches_the_paper(paper):
    """At t_acq = 0 the what-if's relay is the run's (same windows, light times,
    duration); at the fitted t_acq it gives the paper's mean ratio."""
    w = pd.read_csv(paper / "relay_loss_whatif.csv").set_index("scenario")
    net = pd.read_csv(paper / "networking_rates.csv")
    ours = (net.effective_rate_bps / net.approx_min_p_rate_bps).groupby(net.scenario).mean()
    np.testing.assert_allclose(w.ours_ratio, ours.loc[w.index], rtol=1e-9)
    assert (w.t_acq_fit_s > 0).all() and (w.overhead_fit > 0).all()
    np.testing.assert_allclose(w.paper_ratio, (1 - w.overhead_fit) * w.ours_ratio, rtol=1e-12)


def test_delay_section_uses_the_orbit_section_range(paper):
    """Must show: one distance for the orbit and delay sections; the 100 ms Vesta row of
    the paper's formula within 1 % of 33.545 m."""
    orbit = pd.read_csv(paper / "orbit_statistics.csv").set_index("scenario")
    delay = pd.read_csv(paper / "delay_analysis.csv")
    for body, scen in (("vesta", "vesta2"), ("gaspra", "gaspra")):
        d = delay[(delay.body == body) & (delay.quantity == "distance_to_surface_m")]
        for stat in ("mean", "min", "max"):
            got = d[d.statistic == stat].value.iloc[0]
            assert got == orbit.loc[scen, f"{stat}_range_visible_m"], (body, stat)
    v = delay[(delay.body == "vesta") & (delay.quantity == "distance_moved_paper_m")]
    row = v[(v.delay_ms == 100.0) & (v.statistic == "mean")].iloc[0]
    assert row.value == pytest.approx(33.545, rel=0.01)
    assert f"Vesta's mean row is {row.value:.3f} m" in (paper / "README.md").read_text()


def test_tempel2_ensemble_and_regression_tables(paper):
    """Must show: >= 20 members, spread per probe; the unperturbed member is the run.
    The regression table: six fixed sites for each of the six scenarios."""
    ens = pd.read_csv(paper / "tempel2_ensemble.csv")
    vf = ens[ens.quantity == "visible_fraction"].set_index("probe")
    assert len(vf) == 6 and (vf.n_members >= 20).all() and (vf["std"] > 0).all()
    assert ((vf["min"] <= vf["mean"]) & (vf["mean"] <= vf["max"])).all()
    vis = pd.read_csv(paper / "visibility_probability.csv")
    run = vis[vis.scenario == "tempel2"].set_index("probe").visible_fraction
    np.testing.assert_allclose(vf.nominal, run.loc[vf.index], rtol=1e-12)
    reg = pd.read_csv(paper / "visibility_regression.csv")
    assert reg.groupby("scenario").site.nunique().to_dict() == dict.fromkeys(
        ["vesta1", "vesta2", "eros", "gaspra", "tempel2", "ida"], 6
    )
    assert (reg.gravity == "c20c22").all() and (reg.n_orbits == 100).all()


def test_seed000_orbiter_fixes_reach_the_bound(paper):
    fx = pd.read_csv(paper / "orbiter_fix_error.csv")
    gn = fx[fx.method == "gauss-newton"]
    np.testing.assert_allclose(gn.rms_error_m, gn.rms_crlb_m, rtol=0.10)
    lls = fx[fx.method == "lls"]
    assert (lls.rms_error_m > 2 * lls.rms_crlb_m).all()  # the linear method's excess
