"""Registries, eq. (7), public API, output tables and the buffer plot."""

import math

import matplotlib
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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
    # two such probes (a zero-length window is no contact): one sentence each, "; "
    w = {("o1", "p1"): np.zeros((0, 2)), ("o1", "p2"): np.array([[0.0, 5.0]]),
         ("o1", "p3"): np.array([[3.0, 3.0]])}  # fmt: skip
    res = simulate_network(NetworkConfig(relay_pairs=False), w, None, 10.0)
    say = ("probe {} never sees an orbiter: eq. (7) has no finite send rate (empty in "
           "rates.csv), its link rate is 0 and its data stays on the probe")  # fmt: skip
    assert res.message == say.format("p1") + "; " + say.format("p3")
    assert res.nodes["p3"].delivered_bits == 0.0 and res.nodes["p3"].final_bits == 20e3 * 10


def test_a_send_rate_given_as_infinite_is_no_link():
    # a non-finite send rate is never put on a link: the run is degraded, the probe keeps
    # its data although it is in contact, and the other probe is unaffected
    w = {("o1", "p1"): np.array([[0.0, 5.0]]), ("o1", "p2"): np.array([[0.0, 5.0]])}
    cfg = NetworkConfig(data_rate_bps=1.0, send_rate_bps={"p1": math.inf, "p2": 2.0},
                        relay_pairs=False)  # fmt: skip
    res = simulate_network(cfg, w, None, 10.0)
    assert res.status == "degraded" and res.message.startswith("probe p1 ")
    assert res.nodes["p1"].delivered_bits == 0.0 and res.nodes["p1"].final_bits == 10.0
    assert res.nodes["p2"].delivered_bits == pytest.approx(5.0)


def test_an_empty_plan_runs_to_an_empty_result():
    res = simulate_network(NetworkConfig(), {}, None, 10.0)
    assert (res.status, res.nodes, res.rates, res.relay) == ("ok", {}, (), None)
    assert res.generated_bits == res.delivered_bits == res.held_bits == 0.0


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
    assert list(ts.columns) == ["t_s", "node", "bits", "rate_bps"] and len(ts) > 10
    for node, g in ts.groupby("node", sort=False):  # the rates rebuild the level
        t, bits, rate = g["t_s"].to_numpy(), g["bits"].to_numpy(), g["rate_bps"].to_numpy()
        step = np.diff(t) > 0
        rebuilt = bits[:-1][step] + rate[:-1][step] * np.diff(t)[step]
        assert rebuilt == pytest.approx(bits[1:][step], abs=1e-6 * max(bits.max(), 1.0)), node
        assert rate[-1] == 0.0 and np.all(rate[:-1][~step] == 0.0)
        if fidelity == "bundle":  # a step function: flat between jumps
            assert np.all(rate == 0.0)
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


# --- records: series, latencies, the level recorder (issue 17) ---------------------------


def test_latency_stats_by_hand():
    from relaysim.network.records import latency_stats

    s = latency_stats([4.0, 1.0, 3.0, 2.0])
    # mean 2.5; percentiles interpolate linearly between order statistics: the median
    # sits halfway between 2 and 3, the 95th at 0.95 x 3 = 2.85 -> 3 + 0.85 (4 - 3)
    assert (s.n, s.mean_s, s.p50_s, s.max_s) == (4, 2.5, 2.5, 4.0)
    assert s.p95_s == pytest.approx(3.85, abs=1e-12)
    assert all(type(v) is float for v in (s.mean_s, s.p50_s, s.p95_s, s.max_s))
    one = latency_stats(np.array([7.0]))
    assert (one.n, one.mean_s, one.p50_s, one.p95_s, one.max_s) == (1, 7.0, 7.0, 7.0, 7.0)
    none = latency_stats([])
    assert none.n == 0 and all(math.isnan(v) for v in (none.mean_s, none.p50_s, none.p95_s,
                                                        none.max_s))  # fmt: skip


def test_series_peak_and_time_average_by_hand():
    from relaysim.network.records import series_peak_mean

    # 0 -> 10 bit over [0, 2], flat to 4, a jump to 4 bit at 4 (two points), 4 -> 0 by 6:
    # area 10 + 20 + 4 = 34 bit s over 8 s (0 after 6 s)
    s = np.array([[0.0, 0.0], [2.0, 10.0], [4.0, 10.0], [4.0, 4.0], [6.0, 0.0], [8.0, 0.0]])
    assert series_peak_mean(s, 8.0) == (10.0, pytest.approx(34.0 / 8.0))
    assert series_peak_mean(s, 16.0)[1] == pytest.approx(34.0 / 16.0)
    assert series_peak_mean(np.zeros((0, 2)), 8.0) == (0.0, 0.0)
    assert series_peak_mean(s, 0.0) == (0.0, 0.0)
    assert series_peak_mean(np.array([[0.0, 3.0]]), 5.0) == (3.0, 0.0)


@settings(max_examples=80, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 3), st.sampled_from([-2.0, 0.0, 1.0, 2.5]), st.booleans()),
        min_size=1,
        max_size=25,
    )
)
def test_level_recorder_keeps_the_breakpoints_of_a_piecewise_linear_level(steps):
    # Build a level with slopes and jumps, record it at every step (as the engine does at
    # every event) and also at points in between on the same segment: the kept points,
    # linearly interpolated, give the level everywhere, with one point per slope change
    # or jump side at most; collinear points are merged.
    from relaysim.network.records import LevelRecorder

    rec = LevelRecorder()
    t, level = 0.0, 5.0
    truth = [(t, level)]
    rec.record(t, level)
    breaks = 0
    last_slope = None
    for dt, slope, jump in steps:
        if jump:
            rec.record(t, level)  # the level before the jump, again (ignored)
            level += 3.0
            rec.record(t, level)
            truth.append((t, level))
            breaks += 2
        for _ in range(dt):  # events in between on the same segment
            t += 1.0
            level += slope
            rec.record(t, level)
            truth.append((t, level))
        if dt and slope != last_slope:
            breaks += 1
        last_slope = slope if dt else last_slope
    arr = rec.array()
    assert arr.shape[1] == 2 and len(arr) <= breaks + 2
    ts = np.array([x for x, _ in truth])
    # at a jump the recorder keeps (before, after); np.interp takes the later value
    after = {}
    for x, y in truth:
        after[x] = y
    for x, y in after.items():
        k = np.flatnonzero(arr[:, 0] == x)
        if len(k):
            assert arr[k[-1], 1] == pytest.approx(y, abs=1e-9)
        else:
            assert np.interp(x, arr[:, 0], arr[:, 1]) == pytest.approx(y, abs=1e-9)
    assert arr[:, 0].min() == 0.0 and arr[:, 0].max() == ts.max()
    assert np.all(np.diff(arr[:, 0]) >= 0)


def test_level_recorder_by_hand():
    from relaysim.network.records import LevelRecorder

    r = LevelRecorder()
    assert r.array().shape == (0, 2)
    for t, b in [(0, 0), (1, 2), (2, 4), (3, 6)]:  # one segment: 2 points
        r.record(float(t), float(b))
    np.testing.assert_array_equal(r.array(), [[0, 0], [3, 6]])
    r.record(3.0, 6.0)  # the same point again: nothing
    r.record(3.0, 1.0)  # a jump: (before, after)
    r.record(3.0, 2.0)  # a later value at the same instant replaces "after"
    r.record(4.0, 2.0)  # flat from there
    r.record(5.0, 2.0)
    np.testing.assert_array_equal(r.array(), [[0, 0], [3, 6], [3, 2], [5, 2]])
    # within RTOL (1e-10 of the level, or of 1 bit) of the line: the same segment
    r.record(6.0, 2.0 + 1e-11)
    assert len(r.array()) == 4 and r.array()[-1, 0] == 6.0
    r.record(7.0, 2.0 + 1e-9)  # off the line by more: a new breakpoint
    assert len(r.array()) == 5
    big = LevelRecorder()
    for t, b in [(0.0, 1e12), (1.0, 1e12), (2.0, 1e12 + 50.0)]:  # 50 bit < 1e-10 x 1e12
        big.record(t, b)
    assert len(big.array()) == 2


def test_config_checks_name_the_field():
    cases = [
        ({"visibility_basis": "x"}, "unknown visibility basis 'x'; valid: best-orbiter, union"),
        ({"scheduling": "x"},
         "unknown scheduling policy 'x'; valid: independent, largest-buffer-first, round-robin"),
        ({"routing": "x"}, "unknown routing 'x'; valid: earliest-delivery, first-visible"),
        ({"relay_method": "x"}, "unknown relay method 'x'; valid: bundle, cgr, fluid, min-plus"),
        ({"fidelity": "x"}, "unknown fidelity 'x'; valid: bundle, fluid"),
        ({"bundle_bits": 0.0}, "bundle_bits must be > 0 (got 0.0)"),
        ({"relay_link_rate_bps": -1.0}, "relay_link_rate_bps must be > 0 (got -1.0)"),
        ({"orbiter_capacity_bits": 0.0}, "orbiter_capacity_bits must be > 0 (got 0.0)"),
        ({"earth_rate_bps": -1.0}, "earth_rate_bps and alpha must be >= 0"),
        ({"alpha": -0.1}, "earth_rate_bps and alpha must be >= 0"),
        ({"alpha": math.nan}, "earth_rate_bps and alpha must be >= 0"),
        ({"earth_availability": "never"}, "earth_availability: 'always' or a (K, 2) array"),
    ]  # fmt: skip
    for kw, msg in cases:
        with pytest.raises(ValueError) as e:
            NetworkConfig(**kw)
        assert str(e.value).startswith(msg), kw  # the message as the user reads it
    # the edges allowed: no Earth link, no margin, tiny positive sizes, windows for Earth
    NetworkConfig(earth_rate_bps=0.0, alpha=0.0, bundle_bits=1e-9, relay_method="cgr",
                  earth_availability=np.array([[0.0, 1.0]]))  # fmt: skip
    with pytest.raises(ValueError, match=r"unknown drop policy \[1\]; valid"):
        NetworkConfig(drop_policy=[1])  # unhashable: still the listing, not a TypeError


def test_eq7_and_the_visibility_bases_by_hand():
    from relaysim.network.policies import VISIBILITY_BASES

    assert send_rate_eq7_bps(0.5, 0.1, 1000.0) == pytest.approx(2100.0)
    assert send_rate_eq7_bps(1.0, 0.0, 1000.0) == 1000.0
    assert math.isnan(send_rate_eq7_bps(-0.2, 0.1, 1000.0))
    assert math.isnan(send_rate_eq7_bps(math.nan, 0.1, 1000.0))
    by = {"o1": np.array([[0.0, 30.0]]), "o2": np.array([[20.0, 50.0], [60.0, 70.0]])}
    assert VISIBILITY_BASES["best-orbiter"](by, 100.0) == pytest.approx(0.4)
    assert VISIBILITY_BASES["union"](by, 100.0) == pytest.approx(0.6)
    assert VISIBILITY_BASES["best-orbiter"]({}, 100.0) == 0.0
    assert VISIBILITY_BASES["union"]({}, 100.0) == 0.0


def test_probe_rates_given_per_probe_or_by_eq7():
    from relaysim.network import probe_rates

    w = {("o1", "a"): np.array([[0.0, 25.0]]), ("o1", "b"): np.array([[0.0, 50.0]]),
         ("o2", "b"): np.array([[50.0, 75.0]])}  # fmt: skip
    cfg = NetworkConfig(data_rate_bps={"a": 1e3}, alpha=0.2, visibility_basis="union")
    a, b = probe_rates(cfg, w, 100.0, ["a", "b"])
    assert (a.probe, a.visible_fraction, a.alpha, a.data_rate_bps) == ("a", 0.25, 0.2, 1e3)
    assert a.send_rate_bps == pytest.approx((4 + 0.2) * 1e3)
    # b is not listed: the default 20 kbit/s; union of both orbiters p = 0.75
    assert (b.visible_fraction, b.data_rate_bps) == (0.75, 20e3)
    assert b.send_rate_bps == pytest.approx((1 / 0.75 + 0.2) * 20e3)
    given = NetworkConfig(send_rate_bps={"b": 5e3}, data_rate_bps=2e3)
    a, b = probe_rates(given, w, 100.0, ["a", "b"])
    assert a.send_rate_bps == pytest.approx((4 + 0.1) * 2e3) and b.send_rate_bps == 5e3
    assert b.visible_fraction == 0.5  # best single orbiter
    one = NetworkConfig(send_rate_bps=7)
    assert [r.send_rate_bps for r in probe_rates(one, w, 100.0, ["a", "b"])] == [7.0, 7.0]
    # None for a value is the field's default (20 kbit/s, eq. 7)
    a, b = probe_rates(NetworkConfig(data_rate_bps=None), w, 100.0, ["a", "b"])
    assert (a.data_rate_bps, b.data_rate_bps) == (20e3, 20e3)
    assert a.send_rate_bps == pytest.approx((4 + 0.1) * 20e3)


def test_capacities_per_probe_default_to_unbounded():
    # p1 given 5 bit, p2 not listed (or every probe None): no capacity, nothing dropped
    w = {("o1", "p1"): np.array([[8.0, 10.0]]), ("o1", "p2"): np.array([[8.0, 10.0]])}
    for caps in ({"p1": 5.0}, None):
        cfg = NetworkConfig(data_rate_bps=1.0, send_rate_bps=4.0, capacity_bits=caps,
                            relay_pairs=False)  # fmt: skip
        res = simulate_network(cfg, w, None, 10.0)
        p2 = res.nodes["p2"]
        assert (p2.capacity_bits, p2.dropped_bits, p2.peak_bits) == (math.inf, 0.0, 8.0)
    p1 = simulate_network(NetworkConfig(data_rate_bps=1.0, send_rate_bps=4.0,
                                        capacity_bits={"p1": 5.0}, relay_pairs=False),
                          w, None, 10.0).nodes["p1"]  # fmt: skip
    assert (p1.capacity_bits, p1.dropped_bits) == (5.0, pytest.approx(3.0))


def test_simulate_network_argument_errors():
    w = {("o1", "p1"): np.array([[0.0, 5.0]]), ("o1", "p2"): np.array([[5.0, 8.0]])}
    for dur in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match=r"duration_s must be > 0 \(got"):
            simulate_network(NetworkConfig(), w, None, dur)
    # any positive duration is a run, a fraction of a second too
    half = simulate_network(NetworkConfig(), {("o1", "p1"): np.array([[0.0, 0.25]])}, None, 0.5)
    assert half.generated_bits == pytest.approx(20e3 * 0.5)
    with pytest.raises(ValueError, match=r"destinations\['p1'\] = 'p9': not 'earth' nor a probe"):
        simulate_network(NetworkConfig(destinations={"p1": "p9"}), w, None, 10.0)
    with pytest.raises(ValueError, match=r"windows\[\('o1', 'p2'\)\]: windows must lie inside"):
        simulate_network(NetworkConfig(), w, None, 7.0)
    with pytest.raises(ValueError, match="^earth: windows must be sorted"):
        earth = np.array([[3.0, 4.0], [1.0, 2.0]])
        simulate_network(NetworkConfig(earth_availability=earth), w, None, 10.0)


def _engine_spec(**kw):
    from relaysim.network.engine import EngineSpec

    base = dict(sources=(), windows={}, owlt_s={}, earth_rate_bps=1.0, earth_windows=None,
                earth_owlt_s=0.0, downlink_rate_bps=1.0)  # fmt: skip
    return EngineSpec(**{**base, **kw})


def test_engine_built_from_a_spec_names_an_unknown_choice():
    # the engine checks its names itself (a spec need not come from NetworkConfig)
    from relaysim.network.engine import NetworkEngine

    cases = [
        ({"fidelity": "x"}, "unknown fidelity 'x'; valid: bundle, fluid"),
        ({"scheduling": "x"},
         "unknown scheduling policy 'x'; valid: independent, largest-buffer-first, round-robin"),
        ({"routing": "x"}, "unknown routing 'x'; valid: earliest-delivery, first-visible"),
    ]  # fmt: skip
    for kw, msg in cases:
        with pytest.raises(ValueError) as e:
            NetworkEngine(_engine_spec(**kw))
        assert str(e.value) == msg, kw


def test_counting_environment_counts_processed_events():
    from relaysim.network.engine import CountingEnvironment

    env = CountingEnvironment(5.0)
    assert (env.now, env.event_count) == (5.0, 0)
    env.timeout(1.0)
    env.timeout(2.0)
    env.run(until=10.0)  # the two timeouts, then the event that ends the run
    assert (env.now, env.event_count) == (10.0, 3)


def test_event_log_off_keeps_every_total():
    w = {("relay", "p1"): np.array([[10.0, 30.0]])}
    for fid in ("fluid", "bundle"):
        kw = dict(fidelity=fid, data_rate_bps=1.0, send_rate_bps=3.0, bundle_bits=5.0,
                  relay_pairs=False)  # fmt: skip
        on = simulate_network(NetworkConfig(**kw), w, None, 40.0)
        off = simulate_network(NetworkConfig(event_log=False, **kw), w, None, 40.0)
        assert len(on.events) >= 3 and off.events == ()
        assert (off.generated_bits, off.delivered_bits, off.held_bits) == (
            on.generated_bits, on.delivered_bits, on.held_bits
        )  # fmt: skip


def test_relay_matrix_only_when_asked_and_with_two_probes():
    one = {("o1", "p1"): np.array([[0.0, 5.0]])}
    two = {**one, ("o1", "p2"): np.array([[5.0, 8.0]])}
    assert simulate_network(NetworkConfig(), one, None, 10.0).relay is None  # no pair
    assert simulate_network(NetworkConfig(relay_pairs=False), two, None, 10.0).relay is None
    rel = simulate_network(NetworkConfig(), two, None, 10.0).relay
    assert rel is not None and {(p.src, p.dst) for p in rel.pairs} == {("p1", "p2"), ("p2", "p1")}


def test_delivery_ages_of_less_than_one_bit():
    # the hand plan of test_every_result_field_of_a_hand_plan with every rate / 100: the
    # same times, so the same ages (p1: mean 2.5, max 10 s; relay: mean 14.5, max 17 s),
    # although each node sends on only 0.3 bit
    w = {("relay", "p1"): np.array([[10.0, 30.0]])}
    cfg = NetworkConfig(data_rate_bps=0.01, send_rate_bps=0.03, earth_rate_bps=0.02,
                        earth_owlt_s=1.0, earth_availability=np.array([[25.0, 40.0]]),
                        relay_pairs=False)  # fmt: skip
    res = simulate_network(cfg, w, {("relay", "p1"): 0.5}, 40.5)
    p, o = res.nodes["p1"], res.nodes["relay"]
    assert (p.delivered_bits, o.delivered_bits) == (pytest.approx(0.3), pytest.approx(0.3))
    assert (p.mean_delivery_age_s, p.max_delivery_age_s) == (pytest.approx(2.5), pytest.approx(10))
    assert (o.mean_delivery_age_s, o.max_delivery_age_s) == (
        pytest.approx(14.5), pytest.approx(17.0)
    )  # fmt: skip


def test_level_recorder_jumps_at_any_instant():
    from relaysim.network.records import LevelRecorder

    # a jump at the very first instant: (before, after), the later value replacing "after"
    r = LevelRecorder()
    for b in (0.0, 5.0, 7.0):
        r.record(0.0, b)
    np.testing.assert_array_equal(r.array(), [[0, 0], [0, 7]])
    # ... and after a slope change (three points before the jump)
    r = LevelRecorder()
    for t, b in [(0.0, 0.0), (1.0, 2.0), (2.0, 2.0), (2.0, 5.0), (2.0, 7.0)]:
        r.record(t, b)
    np.testing.assert_array_equal(r.array(), [[0, 0], [1, 2], [2, 2], [2, 7]])


def test_level_recorder_tolerance_is_of_the_level_or_one_bit():
    from relaysim.network.records import LevelRecorder

    def kept(points):
        r = LevelRecorder()
        for t, b in points:
            r.record(t, b)
        return len(r.array())

    # RTOL = 1e-10: of 1 bit near an empty buffer ...
    assert kept([(0.0, 0.0), (1.0, 0.0), (2.0, 0.5e-10)]) == 2  # rounding: one segment
    assert kept([(0.0, 0.0), (1.0, 0.0), (2.0, 1.5e-10)]) == 3  # off the line
    # ... of the level at either end of the new piece, rising or falling: 50 bit off the
    # line at 1e12 bit is rounding (tolerance 100 bit)
    assert kept([(0.0, 2e12), (1.0, 1e12), (2.0, 50.0)]) == 2
    assert kept([(0.0, 0.0), (1.0, 1e3), (1e9, 1e12 + 50.0)]) == 2
    # ... not of an earlier, larger level: 50 bit off at an empty buffer is a breakpoint,
    # after a 1e12-bit peak as after a level falling from 1e12 bit
    assert kept([(0.0, 0.0), (1.0, 1e12), (2.0, 0.0), (3.0, 0.0), (4.0, 50.0)]) == 5
    assert kept([(0.0, 1e12), (1.0, 1e6), (1.0 + 1e-6, 51.0)]) == 3


def test_series_time_average_of_a_short_run():
    from relaysim.network.records import series_peak_mean

    # 0 -> 1 bit over [0, 0.5] s: area 0.25 bit s over 0.5 s
    assert series_peak_mean(np.array([[0.0, 0.0], [0.5, 1.0]]), 0.5) == (1.0, 0.5)
