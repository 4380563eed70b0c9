"""The Tempel 2 ensemble: seeded perturbations of the stated size, member 0 is the run
itself, and the summary is the statistics of its members."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.experiments.seed003.ensemble import (
    REL_MAX,
    REL_MIN,
    ensemble_member,
    ensemble_tables,
    perturbations,
)
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import load_scenario_path

ROOT = Path(__file__).resolve().parents[1]
SHORT = ("duration_orbits=5",)  # Gaspra, 5 orbits: a fraction of a second per member


def test_perturbations_are_seeded_unit_directions_in_the_stated_range():
    rel, u = perturbations(20, seed=3)
    rel2, u2 = perturbations(20, seed=3)
    np.testing.assert_array_equal(rel, rel2)
    np.testing.assert_array_equal(u, u2)
    assert rel[0] == 0.0 and not u[0].any()  # member 0: the unperturbed state
    assert np.all((rel[1:] >= REL_MIN) & (rel[1:] <= REL_MAX))
    np.testing.assert_allclose(np.linalg.norm(u[1:], axis=1), 1.0, rtol=1e-12)
    assert len(set(rel[1:])) == 20
    with pytest.raises(ValueError, match="n_members"):
        perturbations(-1)


def test_member_zero_is_the_scenario_run_and_a_perturbed_member_differs():
    path = str(ROOT / "scenarios" / "gaspra.toml")
    res = run_scenario(load_scenario_path(path, list(SHORT)), plots=False)
    vis = res.tables["visibility"].set_index("probe")["visible_fraction"]
    net = res.tables["network"]
    nominal = pd.DataFrame(ensemble_member(path, 0, 0.0, (0.0,) * 6, SHORT)).set_index("probe")
    np.testing.assert_allclose(nominal.visible_fraction, vis.loc[nominal.index], rtol=1e-12)
    # the run adds the light time (~40 us at Gaspra) to each hop; the member has none
    rate = nominal.mean_relay_rate_bps.iloc[0]
    assert rate == pytest.approx(net.effective_rate_bps.mean(), rel=1e-6)
    moved = pd.DataFrame(ensemble_member(path, 1, 1e-4, (1.0, 0, 0, 0, 0, 0), SHORT))
    assert (moved.status == "ok").all()
    diff = np.abs(moved.set_index("probe").visible_fraction - nominal.visible_fraction)
    assert 0.0 < diff.max() < 0.05  # nearby: a small change, not none


def test_ensemble_summary_is_the_members_statistics():
    rng = np.random.default_rng(0)
    rows = []
    for k in range(6):
        for p in ("p1", "p2"):
            rows.append(
                {
                    "scenario": "x",
                    "member": k,
                    "relative_perturbation": 0.0 if k == 0 else 1e-5,
                    "status": "impact" if k == 5 else "ok",
                    "end_s": 1.0,
                    "probe": p,
                    "visible_fraction": float(rng.uniform()),
                    "n_windows": 3,
                    "mean_relay_rate_bps": 100.0 + k,
                }
            )
    members, summary = ensemble_tables(rows)
    ok = members[(members.member.between(1, 4))]
    s = summary.set_index("probe")
    for p in ("p1", "p2"):
        x = ok[ok.probe == p].visible_fraction.to_numpy()
        assert s.loc[p, "n_members"] == 4
        assert s.loc[p, "mean"] == pytest.approx(x.mean())
        assert s.loc[p, "std"] == pytest.approx(np.std(x, ddof=1))
        assert (s.loc[p, "min"], s.loc[p, "max"]) == (x.min(), x.max())
        m0 = members[(members.member == 0) & (members.probe == p)]
        assert s.loc[p, "nominal"] == m0.visible_fraction.iloc[0]
    assert s.loc["all pairs", "mean"] == pytest.approx(102.5)  # members 1-4, impact left out
    assert (summary.n_not_ok == 1).all()
