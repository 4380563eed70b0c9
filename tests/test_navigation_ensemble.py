"""The navigation filters' consistency over an ensemble of draws (issue 14).

One run of a filter is one draw of its a-priori error and of the range noise; NEES of
one run over time is strongly correlated (a probe's error hardly moves between ranges),
so its fraction of epochs in band says little. The test of consistency is the ensemble:
N runs with their own seeds, the mean NEES per update against the chi-square band of
the mean of N (Bar-Shalom, Li & Kirubarajan 2001, sec. 5.4). Here N = 6 seeds of the
Gaspra case (tests/navigation_cases.py), runs in a pool of two processes; then the
same through ``relaysim sweep --samples`` on a short bundled scenario.
"""

import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from navigation_cases import column, lite_run, make_filter, probe_errors, scenario_at

from relaysim.estimation.consistency import chi2_band

SEEDS = range(100, 106)
ROOT = Path(__file__).resolve().parents[1]


def _member(args):
    tmp, seed = args
    sc = scenario_at(Path(tmp), seed)
    res = lite_run(sc)
    out = {}
    cases = {
        "ekf": dict(filter="ekf"),
        "ukf-joint": dict(filter="ukf", estimate=("probe_positions",)),
        "iekf-joint": dict(filter="ekf", estimate=("probe_positions",), ekf_iterations=3),
    }
    for name, opts in cases.items():
        r = make_filter(sc, res, seed=seed, **opts).run(res.ranging.ranges)
        out[name] = {
            "nees": column(r, "nees"),
            "err": column(r, "position_error_m"),
            "sig": column(r, "position_sigma_m"),
            "status": r.status,
            "probe": probe_errors(r.records[-1]) if "estimate" in opts else np.zeros(1),
        }
    return out


@pytest.fixture(scope="module")
def ensemble(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ens")
    with ProcessPoolExecutor(2) as pool:
        members = list(pool.map(_member, [(str(tmp), s) for s in SEEDS]))
    return members


def _in_band(members, case, dim):
    nees = np.array([m[case]["nees"] for m in members])
    lo, hi = chi2_band(dim, len(members))
    mean = nees.mean(axis=0)
    return mean, lo, hi


def test_orbiter_ekf_is_consistent_over_the_ensemble(ensemble):
    # Measured (6 seeds, 620 updates): the ensemble mean NEES (6 states) in its band at
    # 95 % of updates (above 5 %, below 0); 99.9 % of all updates within 3 sigma; RMS over
    # every update 7.3-17.9 m per member (the a-priori transient). The first-order EKF
    # (no curvature term) averaged 74 over the first two hours (12 seeds); q = 1e-15 took
    # the last hours' mean from 6 to 3.3.
    mean, lo, hi = _in_band(ensemble, "ekf", 6)
    assert np.mean((mean >= lo) & (mean <= hi)) >= 0.75
    assert np.mean(mean > 2.0 * hi) <= 0.05
    err = np.concatenate([m["ekf"]["err"] for m in ensemble])
    sig = np.concatenate([m["ekf"]["sig"] for m in ensemble])
    assert np.mean(err <= 3.0 * sig) >= 0.95
    assert all(m["ekf"]["status"] == "ok" for m in ensemble)


def test_joint_ukf_converges_with_nees_in_band(ensemble):
    # Measured (6 seeds): every member's final probe errors below 1 m (largest 0.37 m);
    # the ensemble mean NEES (18 states) in its band at 93 % of updates (above 2 %, below
    # 5 %). With alpha 1 (points at 4.2 sigma) it was conservative: 44 % in band (12 seeds).
    mean, lo, hi = _in_band(ensemble, "ukf-joint", 18)
    for m in ensemble:
        assert m["ukf-joint"]["status"] == "ok"
        assert np.all(m["ukf-joint"]["probe"] < 1.0)
    assert np.mean((mean >= lo) & (mean <= hi)) >= 0.75
    assert np.mean(mean > 2.0 * hi) <= 0.05


def test_a_diverged_joint_ekf_is_flagged_by_its_own_statistics(ensemble):
    # The iterated EKF on the joint problem diverged in 5 of 12 seeds (final probe errors
    # 9-80 m; here 5 of 6, 13-42 m): every member whose probes end more than 2 m off is
    # "doubtful" (hundreds of ranges edited, the mean NIS of its last 100 out of band),
    # and no member that converged is.
    for m in ensemble:
        r = m["iekf-joint"]
        diverged = bool(np.any(r["probe"] > 2.0))
        assert r["status"] == ("doubtful" if diverged else "ok"), r["probe"]
    assert any(np.any(m["iekf-joint"]["probe"] > 2.0) for m in ensemble)  # the case exists


def test_sweep_samples_gives_the_nees_band_per_update(tmp_path):
    out = tmp_path / "sw"
    scen = ROOT / "scenarios" / "navigation-gaspra.toml"
    cmd = [sys.executable, "-m", "relaysim", "sweep", str(scen), "--samples", "3",
           "--workers", "0", "--quiet", "--out", str(out), "--set",
           "duration_days=0.1"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    sweep = pd.read_csv(out / "sweep.csv")
    ens = pd.read_csv(out / "navigation_ensemble.csv")
    assert (out / "navigation_ensemble.png").is_file()
    assert list(sweep.seed) == [0, 1, 2] and set(sweep.status) == {"ok"}
    series = [pd.read_csv(out / "navigation" / n) for n in sweep.navigation_series]
    n = min(len(s) for s in series)
    assert len(ens) == n and set(ens.n_members) == {3} and set(ens.nees_dim) == {18}
    # the table is the members' own mean, against the band of the mean of 3 chi2(18)
    mean = np.mean([s.nees.to_numpy()[:n] for s in series], axis=0)
    np.testing.assert_allclose(ens.nees_mean, mean, rtol=1e-12)
    lo, hi = chi2_band(18, 3)
    assert np.allclose(ens.band_lower, lo) and np.allclose(ens.band_upper, hi)
    assert np.array_equal(ens.in_band, (mean >= lo) & (mean <= hi))
    assert ens.t_spread_s.max() <= 1.0  # the k-th update at one epoch in every member
