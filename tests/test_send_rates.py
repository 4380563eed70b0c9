"""Seed 003 eq. (7), send = (1/p + alpha) x data rate, checked from outside the code.

The visible fraction p is rebuilt from the simulated visibility of a real scenario run
(its root-found windows in contacts.csv, and an elevation sampling of its trajectory),
alpha and the data rate from the scenario file; the expected send rate is then compared
with rates.csv and with what the network did with it (each probe's final backlog, from
the Skorokhod closed form on the same windows). Analytic plans pin alpha's effect on the
buffers: a dropped or doubled alpha moves the numbers by alpha x data rate x contact time.
"""

import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.network import NetworkConfig, fluid_peak_closed_form, simulate_network
from relaysim.physics.surface import site_arrays, site_from_latlon
from relaysim.physics.visibility import elevation_many_rad
from relaysim.runner.run import run_scenario, write_result
from relaysim.scenario.load import load_scenario_path

GASPRA = Path(__file__).parents[1] / "scenarios" / "gaspra.toml"
N_ORBITS = 10


@pytest.fixture(scope="module", params=[0.1, 0.4])
def gaspra_run(request, tmp_path_factory):
    """Gaspra (seed 003 Table 1) for 10 orbits at the given alpha, written to disk."""
    alpha = request.param
    sets = [f"duration_orbits={N_ORBITS}", "output.plots=false", "relay.matrix=false"]
    if alpha != 0.1:
        sets.append(f"traffic.alpha={alpha}")
    result = run_scenario(load_scenario_path(str(GASPRA), sets), plots=False)
    out = Path(write_result(result, tmp_path_factory.mktemp("gaspra") / "out"))
    return alpha, result, out


def _file_traffic():
    doc = tomllib.loads(GASPRA.read_text())
    return doc["traffic"]["data_rate_kbps"] * 1e3, doc


def test_eq7_from_the_root_found_windows_of_a_run(gaspra_run):
    alpha, result, out = gaspra_run
    g_bps, _doc = _file_traffic()
    contacts = pd.read_csv(out / "contacts.csv")
    rates = pd.read_csv(out / "rates.csv").set_index("probe")
    duration_s = float(result.trajectories["relay"].t_end_s)
    assert result.trajectories["relay"].status == "ok"
    assert len(rates) == 6
    for probe, row in rates.iterrows():
        mine = contacts[contacts.probe == probe]
        assert len(mine) >= N_ORBITS // 2  # the probe is seen on most orbits
        p = float((mine.end_s - mine.start_s).sum()) / duration_s
        expected = (1.0 / p + alpha) * g_bps
        # both sides add the same window durations: only float rounding differs
        assert row.visible_fraction == pytest.approx(p, rel=1e-12)
        assert row.alpha == alpha
        assert row.send_rate_bps == pytest.approx(expected, rel=1e-12)
        # alpha shows: the margin alpha x g is 2.5-10 % of the rate here, far above 1e-12
        assert abs(row.send_rate_bps - g_bps / p) == pytest.approx(alpha * g_bps, rel=1e-9)


def test_visible_fraction_from_an_elevation_sampling_of_the_trajectory(gaspra_run):
    # independent of the window finder: sample each probe's elevation of the orbiter on a
    # uniform grid of step dt; a sample is counted visible when elevation > mask. Each
    # window edge can move the count by at most one sample, so |p_grid - p| <= 2 K dt / T
    # (K windows), and eq. (7) moves by g / p^2 per unit of p.
    alpha, result, out = gaspra_run
    g_bps, doc = _file_traffic()
    traj = result.trajectories["relay"]
    sc = result.scenario
    mask = math.radians(doc["visibility"]["elevation_mask_deg"])
    sites = [site_from_latlon(sc.body, q.name, q.lat_rad, q.lon_rad) for q in sc.probes]
    r_sites, normals = site_arrays(sites)
    dt = 1.0  # s; orbital period ~1e4 s, so sampling is fine against every window
    n = int(traj.t_end_s // dt)  # samples at the midpoints of [k dt, (k + 1) dt], k < n
    t = (np.arange(n) + 0.5) * dt
    elev = elevation_many_rad(r_sites, normals, traj.position(t))  # (6, N)
    rates = pd.read_csv(out / "rates.csv").set_index("probe")
    contacts = pd.read_csv(out / "contacts.csv")
    for k, s in enumerate(sites):
        p_grid = float(np.mean(elev[k] > mask))
        n_win = int((contacts.probe == s.name).sum())
        tol_p = (2 * n_win + 1) * dt / traj.t_end_s  # + 1: the tail past n dt unsampled
        row = rates.loc[s.name]
        assert row.visible_fraction == pytest.approx(p_grid, abs=tol_p)
        tol_rate = g_bps / p_grid**2 * tol_p * 1.01  # first order in tol_p (~1e-4 here)
        assert row.send_rate_bps == pytest.approx((1 / p_grid + alpha) * g_bps, abs=tol_rate)


def test_the_network_used_the_eq7_rate(gaspra_run):
    # each probe's backlog at the end is the Skorokhod reflection of g t - r T_c(t) with
    # r the expected eq. (7) rate: the network's final level and peak must match it (the
    # closed form is evaluated outside SimPy; fluid events are exact to 1 us of flow)
    alpha, result, out = gaspra_run
    g_bps, _doc = _file_traffic()
    duration_s = float(result.network.duration_s)
    contacts = pd.read_csv(out / "contacts.csv")
    buffers = pd.read_csv(out / "buffers.csv").set_index("node")
    for probe in sorted(set(contacts.probe)):
        mine = contacts[contacts.probe == probe]
        w = np.column_stack([mine.start_s, np.minimum(mine.end_s, duration_s)])
        p = float((w[:, 1] - w[:, 0]).sum()) / duration_s
        r = (1.0 / p + alpha) * g_bps
        peak, final = fluid_peak_closed_form(w, duration_s, g_bps, r)
        row = buffers.loc[probe]
        tol = 1e-6 * r + 1e-9 * g_bps * duration_s  # one snap of 1 us, float accumulation
        assert row.peak_bits == pytest.approx(peak, abs=tol)
        assert row.final_bits == pytest.approx(final, abs=tol)
        assert row.generated_bits == pytest.approx(g_bps * duration_s, rel=1e-12)


def test_alpha_moves_the_final_backlog_by_alpha_g_contact_time():
    # windows [0, 10] and [90, 100] of T = 100 s: p = 0.2, send = (5 + alpha) g. The buffer
    # passes its inflow through in [0, 10] (empty), holds 80 g at t = 90, then drains at
    # (4 + alpha) g for 10 s without emptying: final = 40 g - 10 alpha g exactly.
    g = 1e3
    w = {("relay", "p1"): np.array([[0.0, 10.0], [90.0, 100.0]])}
    for alpha in (0.0, 0.2, 0.5):
        cfg = NetworkConfig(data_rate_bps=g, alpha=alpha, relay_pairs=False)
        res = simulate_network(cfg, w, None, 100.0)
        assert res.rates[0].visible_fraction == pytest.approx(0.2, rel=1e-15)
        assert res.rates[0].send_rate_bps == pytest.approx((5 + alpha) * g, rel=1e-12)
        node = res.nodes["p1"]
        assert node.final_bits == pytest.approx(40 * g - 10 * alpha * g, abs=1e-6)
        assert node.delivered_bits == pytest.approx(60 * g + 10 * alpha * g, abs=1e-6)
        assert node.peak_bits == pytest.approx(80 * g, abs=1e-6)


def test_alpha_in_bundle_fidelity_within_two_bundles():
    # the same plan in bundles of B = 1 kbit (one per second): the probe hop delivers the
    # fluid amount less at most 2 B (a bundle not yet complete, one half-sent), so a
    # change of alpha by 0.1 (10 alpha g = 1 kbit per 0.1) is resolved by the bound below
    g, B = 1e3, 1e3
    w = {("relay", "p1"): np.array([[0.0, 10.0], [90.0, 100.0]])}
    for alpha in (0.2, 0.5):
        cfg = NetworkConfig(
            fidelity="bundle", data_rate_bps=g, alpha=alpha, bundle_bits=B, relay_pairs=False
        )
        sent = simulate_network(cfg, w, None, 100.0).nodes["p1"].delivered_bits
        fluid = 60 * g + 10 * alpha * g
        assert fluid - 2 * B <= sent <= fluid + 1e-6


@pytest.mark.parametrize("basis,p", [("best-orbiter", 0.3), ("union", 0.5)])
def test_eq7_basis_and_per_probe_rates(basis, p):
    # o1 sees p1 on [0, 30], o2 on [20, 50] of 100 s: best single orbiter 0.3, union 0.5;
    # p2 has its own data rate and one 25 s window (p = 0.25)
    w = {
        ("o1", "p1"): np.array([[0.0, 30.0]]),
        ("o2", "p1"): np.array([[20.0, 50.0]]),
        ("o1", "p2"): np.array([[60.0, 85.0]]),
    }
    cfg = NetworkConfig(
        data_rate_bps={"p1": 2e3, "p2": 5e3}, alpha=0.3, visibility_basis=basis,
        relay_pairs=False,
    )  # fmt: skip
    rates = {r.probe: r for r in simulate_network(cfg, w, None, 100.0).rates}
    assert rates["p1"].send_rate_bps == pytest.approx((1 / p + 0.3) * 2e3, rel=1e-12)
    assert rates["p2"].send_rate_bps == pytest.approx((4 + 0.3) * 5e3, rel=1e-12)
