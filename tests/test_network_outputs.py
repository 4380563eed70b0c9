"""Registries, eq. (7), public API, output tables and the buffer plot."""

import math

import matplotlib
import numpy as np
import pytest

import relaysim.network as net
from relaysim.network import NetworkConfig, send_rate_eq7_bps, simulate_network
from relaysim.network.contacts import synthetic_contact_plan, union_windows
from relaysim.output.buffer_plot import plot_buffers
from relaysim.output.network_tables import (
    buffer_timeseries_table,
    buffers_table,
    network_matrix,
    network_table,
    rates_table,
)


def test_public_api():
    assert sorted(net.__all__) == sorted(set(net.__all__))
    for name in net.__all__:
        assert hasattr(net, name), name


@pytest.mark.parametrize(
    "field,value,valid",
    [("fidelity", "packet", "bundle, fluid"), ("drop_policy", "random", "drop-oldest"),
     ("scheduling", "fifo", "round-robin"), ("routing", "x", "earliest-delivery")],
)  # fmt: skip
def test_unknown_names_list_valid_ones(field, value, valid):
    with pytest.raises(ValueError, match=valid):
        NetworkConfig(**{field: value})


def test_eq7_against_seed003_table3():
    # seed 003 Table 2 -> Table 3 (alpha 0.1, 20 kbit/s): Gaspra probe 1 p = 0.23172 ->
    # 88.3 kbit/s (the paper prints 90, rounded up); Tempel2 probe 2 p = 0.48868 -> 42.9 (44)
    assert send_rate_eq7_bps(0.23172, 0.1, 20e3) == pytest.approx(88.311e3, abs=1.0)
    assert send_rate_eq7_bps(0.48868, 0.1, 20e3) == pytest.approx(42.927e3, abs=1.0)
    assert math.isnan(send_rate_eq7_bps(0.0, 0.1, 20e3))  # undefined, never inf


def test_visibility_basis_union_vs_best():
    w = {("o1", "p1"): np.array([[0.0, 30.0]]), ("o2", "p1"): np.array([[20.0, 50.0]])}
    best = simulate_network(NetworkConfig(relay_pairs=False), w, None, 100.0).rates[0]
    uni = simulate_network(
        NetworkConfig(relay_pairs=False, visibility_basis="union"), w, None, 100.0
    ).rates[0]
    assert best.visible_fraction == pytest.approx(0.3)
    assert uni.visible_fraction == pytest.approx(0.5)
    assert union_windows(w.values()).tolist() == [[0.0, 50.0]]


def test_probe_never_visible_is_degraded_not_an_exception():
    w = {("o1", "p1"): np.zeros((0, 2)), ("o1", "p2"): np.array([[0.0, 5.0]])}
    res = simulate_network(NetworkConfig(), w, None, 10.0)
    assert res.status == "degraded" and "p1" in res.message
    assert res.nodes["p1"].final_bits == pytest.approx(20e3 * 10)


@pytest.mark.parametrize("fidelity", ["fluid", "bundle"])
def test_tables_and_plot(fidelity):
    w, T = synthetic_contact_plan(n_probes=3, n_orbits=2, period_s=300.0, seed=1)
    res = simulate_network(NetworkConfig(fidelity=fidelity, bundle_bits=2e4), w, None, T)
    rt = rates_table(res)
    assert list(rt.columns) == ["probe", "visible_fraction", "alpha", "data_rate_bps",
                                "send_rate_bps"]  # fmt: skip
    bt = buffers_table(res)
    assert set(bt["node"]) == {"p1", "p2", "p3", "relay", "earth"}
    assert ("latency_p95_s" in bt.columns) == (fidelity == "bundle")
    ts = buffer_timeseries_table(res)
    assert list(ts.columns) == ["node", "t_s", "bits"] and len(ts) > 10
    nt = network_table(res)
    assert len(nt) == 6 and "approx_min_p_rate_bps" in nt.columns
    assert network_matrix(res.relay).shape == (3, 3)
    ax = plot_buffers(res.timeseries, nodes=["p1", "p2", "p3"])
    assert matplotlib.get_backend().lower() == "agg"
    assert len(ax.lines) == 3 and ax.get_xlabel() == "time [h]"
    x, y = ax.lines[0].get_data()
    assert np.max(y) == pytest.approx(res.nodes["p1"].peak_bits / 1e3)


def test_probe_that_never_sees_an_orbiter_gets_no_infinite_rate():
    """Issue 9: no inf into outputs. p = 0 leaves eq. (7) undefined: NaN, a message, and
    every bit the probe makes stays on it."""
    windows = {("o", "p1"): np.empty((0, 2)), ("o", "p2"): np.array([[10.0, 60.0]])}
    res = simulate_network(NetworkConfig(data_rate_bps=1e3), windows, None, 100.0)
    rates = {r.probe: r for r in res.rates}
    assert math.isnan(rates["p1"].send_rate_bps)
    assert math.isfinite(rates["p2"].send_rate_bps) and rates["p2"].send_rate_bps > 1e3
    assert "p1 never sees an orbiter" in res.message
    p1 = res.nodes["p1"]
    assert p1.final_bits == pytest.approx(1e3 * 100.0) and p1.delivered_bits == 0.0


def test_level_series_grow_with_each_node_not_with_the_network():
    """The engine records every node at every event; the recorder keeps only slope
    changes, so a probe's breakpoints follow its own windows (a few per window), while
    its peak still equals the closed form from its windows alone."""
    from relaysim.network.fluid import fluid_peak_closed_form

    windows, duration = synthetic_contact_plan(n_probes=40, n_orbits=20, seed=3)
    cfg = NetworkConfig(data_rate_bps=2e3, relay_pairs=False)
    res = simulate_network(cfg, windows, None, duration)
    rates = {r.probe: r.send_rate_bps for r in res.rates}
    for (_o, p), w in windows.items():
        series = res.timeseries[p]
        assert len(series) <= 4 * len(w) + 4, (p, len(series), len(w))
        peak, _final = fluid_peak_closed_form(w, duration, 2e3, rates[p])
        assert series[:, 1].max() == pytest.approx(peak, rel=1e-9, abs=1e-6)
