"""Seed 003 §4 relay: min-plus vs SimPy fluid vs CGR vs brute force; the min(p) bound."""

import math

import numpy as np
import pytest

from relaysim.network import (
    NetworkConfig,
    cgr_delivered_bits,
    min_plus_delivered_bits,
    relay_matrix,
    simulate_network,
)
from relaysim.network.contacts import synthetic_contact_plan

R = 100e3  # seed 003: 100 kbit/s both hops


def _brute_force(wi, wj, rate, T, dt=0.01):
    """Time-stepped tandem queue: saturated source, orbiter store, dt steps."""
    t = np.arange(0, T, dt) + dt / 2
    vi = ((t[:, None] >= wi[:, 0]) & (t[:, None] < wi[:, 1])).any(1)
    vj = ((t[:, None] >= wj[:, 0]) & (t[:, None] < wj[:, 1])).any(1)
    store = out = 0.0
    for a, b in zip(vi, vj, strict=True):
        store += rate * dt * a
        d = min(store, rate * dt * b)
        store -= d
        out += d
    return out


def test_asymmetric_pair_analytic():
    # i sees the orbiter on [0, 10], j on [5, 30]: i -> j carries all 10 s of uplink
    # (5 s cut-through, 5 s stored and sent later); j -> i only j's [5, 10] overlap.
    wi, wj = np.array([[0.0, 10.0]]), np.array([[5.0, 30.0]])
    assert min_plus_delivered_bits(wi, wj, R, 40.0) == pytest.approx(10 * R)
    assert min_plus_delivered_bits(wj, wi, R, 40.0) == pytest.approx(5 * R)


def test_min_plus_matches_brute_force_and_cgr():
    rng = np.random.default_rng(7)
    T = 200.0
    for _ in range(5):
        e = np.sort(rng.uniform(0, T, 8)).reshape(-1, 2)
        f = np.sort(rng.uniform(0, T, 8)).reshape(-1, 2)
        ref = _brute_force(e, f, R, T)
        assert min_plus_delivered_bits(e, f, R, T) == pytest.approx(ref, abs=2 * R * 0.01)
        cgr, _ = cgr_delivered_bits({"o": e}, {"o": f}, R, R, T)
        assert cgr == pytest.approx(min_plus_delivered_bits(e, f, R, T), rel=1e-12)


def test_matrix_methods_agree_and_obey_min_p_bound():
    # a stationary plan (no slow modulation): the loss is only at the ends and gaps
    w, T = synthetic_contact_plan(n_probes=4, n_orbits=100, seed=2, modulation=0.0)
    mp = relay_matrix(w, R, T, "min-plus")
    fl = relay_matrix(w, R, T, "fluid")
    cg = relay_matrix(w, R, T, "cgr")
    assert len(mp.pairs) == 12 and fl.event_count > 0
    asym = 0.0
    for a, b, c in zip(mp.pairs, fl.pairs, cg.pairs, strict=True):
        assert b.delivered_bits == pytest.approx(a.delivered_bits, abs=1e-3)
        assert c.delivered_bits == pytest.approx(a.delivered_bits, abs=1e-3)
        # never above the bottleneck, and only a little below it
        assert a.effective_rate_bps <= a.approx_min_p_rate_bps * (1 + 1e-12)
        assert a.effective_rate_bps >= 0.95 * a.approx_min_p_rate_bps
        asym = max(asym, abs(a.effective_rate_bps - mp.rate_bps(a.dst, a.src)))
    assert asym > 0  # i -> j and j -> i differ, as in seed 003 Tables 4-9


def test_bundle_relay_within_one_bundle_per_contact():
    w, T = synthetic_contact_plan(n_probes=2, n_orbits=2, period_s=100.0, seed=4)
    mp = relay_matrix(w, 1e3, T, "min-plus")
    bu = relay_matrix(w, 1e3, T, "bundle", bundle_bits=100.0)
    for a, b in zip(mp.pairs, bu.pairs, strict=True):
        assert b.delivered_bits <= a.delivered_bits + 1e-9
        assert a.delivered_bits - b.delivered_bits <= 100.0 * (len(w[("relay", a.dst)]) + 1)


def test_two_orbiters_cgr_uses_both():
    # o1 links i then j early, o2 late; CGR carries both; min-plus refuses 2 orbiters
    w = {
        ("o1", "pi"): np.array([[0.0, 10.0]]),
        ("o1", "pj"): np.array([[20.0, 25.0]]),
        ("o2", "pi"): np.array([[30.0, 40.0]]),
        ("o2", "pj"): np.array([[50.0, 60.0]]),
    }
    m = relay_matrix(w, R, 70.0)
    assert m.method == "cgr"
    assert m.rate_bps("pi", "pj") * 70.0 == pytest.approx(5 * R + 10 * R)
    assert m.rate_bps("pj", "pi") * 70.0 == pytest.approx(0.0)
    with pytest.raises(ValueError, match="exactly one orbiter"):
        relay_matrix(w, R, 70.0, "min-plus")
    fl = relay_matrix(w, R, 70.0, "fluid")  # SimPy, earliest-delivery routing
    assert fl.rate_bps("pi", "pj") == pytest.approx(m.rate_bps("pi", "pj"))


def test_simulate_network_p2p_flow_matches_min_plus():
    # a probe-to-probe flow inside simulate_network: data rate above the link rate
    w, T = synthetic_contact_plan(n_probes=2, n_orbits=5, seed=9)
    cfg = NetworkConfig(
        data_rate_bps=float("inf"), send_rate_bps=R, destinations={"p1": "p2"},
        relay_link_rate_bps=R, relay_pairs=False,
    )  # fmt: skip
    res = simulate_network(cfg, {k: v for k, v in w.items()}, None, T)
    ref = min_plus_delivered_bits(w[("relay", "p1")], w[("relay", "p2")], R, T)
    assert res.delivered_by_dest["p2"] == pytest.approx(ref, rel=1e-12)


def test_light_times_analytic():
    # i on [0, 10], j on [20, 25], run 26 s, uplink light time 1 s, downlink 2 s: the 10 s
    # of uplink reach the orbiter by t = 11, before j's window; the orbiter transmits over
    # [20, 25] but only what leaves by 26 - 2 = 24 arrives in the run: 4 s of downlink.
    # (ignoring the downlink light time would give 5 s, the uplink one changes nothing)
    wi, wj = np.array([[0.0, 10.0]]), np.array([[20.0, 25.0]])
    assert min_plus_delivered_bits(wi, wj, R, 26.0, 1.0, 2.0) == pytest.approx(4 * R)
    assert min_plus_delivered_bits(wi, wj, R, 26.0, 1.0, 0.0) == pytest.approx(5 * R)
    # j -> i: j's uplink [20, 25] reaches the orbiter at [21, 26]; i is never in view later
    assert min_plus_delivered_bits(wj, wi, R, 26.0, 1.0, 2.0) == pytest.approx(0.0)
    # an uplink light time that makes data reach the orbiter after j's window has closed
    late = np.array([[0.0, 5.0]])
    assert min_plus_delivered_bits(np.array([[3.0, 8.0]]), late, R, 20.0, 4.0, 0.0) == (
        pytest.approx(0.0)
    )
    owlt = {("relay", "pi"): 1.0, ("relay", "pj"): 2.0}
    w = {("relay", "pi"): wi, ("relay", "pj"): wj}
    for method in ("min-plus", "fluid"):
        m = relay_matrix(w, R, 26.0, method, owlt=owlt)
        assert m.rate_bps("pi", "pj") * 26.0 == pytest.approx(4 * R, abs=1e-6)


def _brute_force_delayed(wi, wj, rate, T, up_steps, down_steps, dt):
    """Time-stepped tandem queue with light times of whole steps: a step's uplink reaches
    the orbiter up_steps later; what it sends in step k arrives down_steps later."""
    n = int(round(T / dt))
    t = (np.arange(n) + 0.5) * dt
    vi = ((t[:, None] >= wi[:, 0]) & (t[:, None] < wi[:, 1])).any(1)
    vj = ((t[:, None] >= wj[:, 0]) & (t[:, None] < wj[:, 1])).any(1)
    arrive = np.zeros(n)
    arrive[up_steps:] = rate * dt * vi[: n - up_steps]
    store = out = 0.0
    for k in range(n - down_steps):  # later departures land after the run
        store += arrive[k]
        d = min(store, rate * dt * vj[k])
        store -= d
        out += d
    return out


@pytest.mark.parametrize("up_s,down_s", [(0.0, 3.0), (2.0, 5.0), (7.5, 0.5)])
def test_min_plus_with_light_times_against_brute_force_and_simpy(up_s, down_s):
    # reference 1: a 0.01 s time-stepped queue; each of the K window edges is resolved to
    # one step, so |error| <= rate x dt per edge. Reference 2: the SimPy fluid engine run
    # per pair through relay_matrix, exact to its 1 us snapping (1e-3 bit here).
    rng = np.random.default_rng(11)
    T, dt = 200.0, 0.01
    for _ in range(4):
        e = np.sort(rng.uniform(0, T, 8)).reshape(-1, 2)
        f = np.sort(rng.uniform(0, T, 8)).reshape(-1, 2)
        got = min_plus_delivered_bits(e, f, R, T, up_s, down_s)
        ref = _brute_force_delayed(e, f, R, T, round(up_s / dt), round(down_s / dt), dt)
        assert got == pytest.approx(ref, abs=R * dt * (e.size + f.size))
        w = {("relay", "pi"): e, ("relay", "pj"): f}
        owlt = {("relay", "pi"): up_s, ("relay", "pj"): down_s}
        mp = relay_matrix(w, R, T, "min-plus", owlt=owlt)
        fl = relay_matrix(w, R, T, "fluid", owlt=owlt)
        assert mp.rate_bps("pi", "pj") * T == pytest.approx(got, rel=1e-12)
        assert fl.rate_bps("pi", "pj") * T == pytest.approx(got, abs=1e-3)
        # the reverse pair swaps the roles of the two light times
        rev = min_plus_delivered_bits(f, e, R, T, down_s, up_s)
        assert fl.rate_bps("pj", "pi") * T == pytest.approx(rev, abs=1e-3)


def test_engine_pair_runners_built_at_call_time_match_min_plus():
    # RELAY_METHODS["fluid"] / ["bundle"] are made by _pair_engine at import; a runner
    # made now must do the same: a saturated source at i, every other probe's windows
    # ignored, light times applied, i -> j only (j -> i is the asymmetric case), and the
    # SimPy events counted. Reference: min-plus (exact) and, for bundles, the bound of
    # one bundle per destination window.
    import relaysim.network.relay as relay

    wi, wj, wk = np.array([[0.0, 10.0]]), np.array([[5.0, 30.0]]), np.array([[0.0, 40.0]])
    w = {("relay", "pi"): wi, ("relay", "pj"): wj, ("relay", "pk"): wk}
    owlt = {("relay", "pi"): 1.0, ("relay", "pj"): 2.0, ("relay", "pk"): 0.5}
    for fid in ("fluid", "bundle"):
        run = relay._pair_engine(fid)
        bits, n = run(w, "pi", "pj", ["relay"], R, 40.0, owlt, 1e4)
        ref = min_plus_delivered_bits(wi, wj, R, 40.0, 1.0, 2.0)
        assert ref == pytest.approx(10 * R)
        tol = 1e-3 if fid == "fluid" else 1e4 * (len(wj) + 1)
        assert ref - tol <= bits <= ref + 1e-3, fid
        assert n > 0
        back, _ = run(w, "pj", "pi", ["relay"], R, 40.0, owlt, 1e4)
        ref_back = min_plus_delivered_bits(wj, wi, R, 40.0, 2.0, 1.0)
        assert ref_back - (0.0 if fid == "fluid" else 2e4) - 1e-3 <= back <= ref_back + 1e-3
    # an orbiter that does not see i or j changes nothing (two orbiters: no min-plus)
    w2 = {**w, ("o2", "pk"): wk}
    bits2, _ = relay._pair_engine("fluid")(w2, "pi", "pj", ["o2", "relay"], R, 40.0, owlt, 1e4)
    assert bits2 == pytest.approx(10 * R, abs=1e-3)


def test_pure_relay_methods_process_no_simpy_event():
    # RelayMatrix.event_count: SimPy events; 0 for the pure computations
    w, T = synthetic_contact_plan(n_probes=3, n_orbits=3, period_s=100.0, seed=5)
    for method in ("min-plus", "cgr", "auto"):
        assert relay_matrix(w, R, T, method).event_count == 0, method
    assert relay_matrix(w, R, T, "fluid").event_count > 0


def test_elementary_intervals_are_every_edge_within_the_run():
    from relaysim.network.routing import elementary_intervals

    plans = [np.array([[2.0, 3.0], [8.0, 12.0]]), [[3, 5]], np.zeros((0, 2))]
    np.testing.assert_array_equal(elementary_intervals(plans, 10.0), [0, 2, 3, 5, 8, 10])
    np.testing.assert_array_equal(elementary_intervals([], 0.5), [0.0, 0.5])
    np.testing.assert_array_equal(elementary_intervals([[[-1.0, 0.25]]], 0.5), [0, 0.25, 0.5])


@pytest.mark.parametrize("rate", [1e-3, 0.7, R])
def test_cgr_equals_min_plus_at_any_rate_and_from_time_zero(rate):
    # one orbiter: CGR is the exact tandem queue (min-plus), linear in the rate, also for
    # volumes below one bit per interval and for contacts open at t = 0 (cut-through
    # from the first interval)
    rng = np.random.default_rng(3)
    T = 100.0
    cases = [
        (np.array([[0.0, 10.0]]), np.array([[0.0, 10.0]])),
        (np.array([[0.0, 10.0]]), np.array([[0.0, 4.0], [6.0, 20.0]])),
    ]
    for _ in range(6):
        e = np.sort(rng.uniform(0, T, 6)).reshape(-1, 2)
        f = np.sort(rng.uniform(0, T, 6)).reshape(-1, 2)
        cases.append((np.vstack([[0.0, e[0, 0] / 2], e]), f))
    for e, f in cases:
        ref = min_plus_delivered_bits(e, f, rate, T)
        assert ref == pytest.approx(rate * min_plus_delivered_bits(e, f, 1.0, T), rel=1e-12)
        got, per = cgr_delivered_bits({"o": e}, {"o": f}, rate, rate, T)
        assert got == pytest.approx(ref, rel=1e-12)
        assert per == {"o": pytest.approx(got, rel=1e-15)}
    assert cgr_delivered_bits({"o": cases[0][0]}, {"o": cases[0][1]}, rate, rate, T)[0] == (
        pytest.approx(10.0 * rate)
    )


def test_cgr_reports_every_orbiter_even_one_missing_from_a_side():
    # o2 sees only the source, o3 only the destination: neither can carry anything, but
    # both are listed; o1 carries the cut-through of [5, 10]
    up = {"o1": np.array([[0.0, 10.0]]), "o2": np.array([[10.0, 20.0]])}
    down = {"o1": np.array([[5.0, 15.0]]), "o3": np.array([[0.0, 30.0]])}
    got, per = cgr_delivered_bits(up, down, R, R, 30.0)
    assert per == {"o1": pytest.approx(10 * R), "o2": 0.0, "o3": 0.0}
    assert got == pytest.approx(10 * R)


def test_relay_matrix_rate_lookup_by_ordered_pair():
    # three probes, each window a different length: every ordered pair has its own rate
    w = {"a": np.array([[0.0, 10.0]]), "b": np.array([[20.0, 40.0]]),
         "c": np.array([[50.0, 100.0]])}  # fmt: skip
    m = relay_matrix(w, R, 100.0)
    for p in m.pairs:
        assert m.rate_bps(p.src, p.dst) == p.effective_rate_bps
    # only later windows carry: a -> b 10 s, a -> c 10 s, b -> c 20 s, nothing backwards
    assert m.rate_bps("a", "b") == pytest.approx(10 * R / 100.0)
    assert m.rate_bps("b", "c") == pytest.approx(20 * R / 100.0)
    assert m.rate_bps("c", "a") == 0.0
    with pytest.raises(KeyError, match="no pair a->a"):
        m.rate_bps("a", "a")


def test_relay_matrix_result_fields_and_argument_checks():
    w = {"a": np.array([[0.0, 10.0]]), "b": np.array([[20.0, 40.0]]),
         "c": np.array([[50.0, 100.0]])}  # fmt: skip
    m = relay_matrix(w, R, 100.0)  # one orbiter: auto is min-plus
    assert (m.status, m.message, m.method, m.duration_s, m.link_rate_bps) == (
        "ok", "", "min-plus", 100.0, R
    )  # fmt: skip
    assert all(p.link_rate_bps == R for p in m.pairs) and len(m.pairs) == 6
    # rates and durations below 1 are fine; 0 is not, either of them
    assert relay_matrix(w, 0.5, 100.0).rate_bps("a", "b") == pytest.approx(0.5 * 10 / 100)
    assert relay_matrix(w, R, 0.5).rate_bps("a", "b") == pytest.approx(0.0)
    for rate, dur in ((0.0, 100.0), (R, 0.0), (-1.0, 100.0), (R, float("nan"))):
        with pytest.raises(ValueError, match="^link_rate_bps and duration_s must be > 0$"):
            relay_matrix(w, rate, dur)
    with pytest.raises(ValueError, match="unknown relay method 'x'; valid: bundle, cgr, fluid"):
        relay_matrix(w, R, 100.0, "x")


def test_engine_relay_matrix_defaults_and_event_totals():
    # bundle method, default 1000-bit bundles: whole bundles reach the destination; the
    # matrix's SimPy events are the sum over its pairs (each pair its own Environment)
    w = {"a": np.array([[0.0, 10.0]]), "b": np.array([[20.0, 40.0]]),
         "c": np.array([[50.0, 100.0]])}  # fmt: skip
    bu = relay_matrix(w, 1e3, 100.0, "bundle")
    assert bu.rate_bps("a", "b") * 100.0 == pytest.approx(1e4)
    for p in bu.pairs:
        assert p.delivered_bits % 1000.0 == 0.0
    fl = relay_matrix(w, R, 100.0, "fluid")
    by_pair = sum(
        relay_matrix(w, R, 100.0, "fluid", probes=list(q)).event_count
        for q in (("a", "b"), ("a", "c"), ("b", "c"))
    )
    assert fl.event_count == by_pair > 0


def test_min_plus_short_runs_and_light_time_defaults():
    # runs shorter than a second still deliver; a downlink light time as long as the run
    # delivers nothing; by default there is no light time (downlink capacity 7 s by 12 s)
    wi, wj = np.array([[0.0, 0.5]]), np.array([[0.0, 0.8]])
    assert min_plus_delivered_bits(wi, wj, R, 0.8) == pytest.approx(0.5 * R)
    assert min_plus_delivered_bits(wi, wj, R, 0.8, 0.0, 0.8) == 0.0
    assert min_plus_delivered_bits(wi, wj, R, 0.8, 0.0, 5.0) == 0.0
    wi, wj = np.array([[0.0, 10.0]]), np.array([[5.0, 12.0]])
    assert min_plus_delivered_bits(wi, wj, R, 12.0) == pytest.approx(7 * R)
    assert min_plus_delivered_bits(wi, wj, R, 12.0, 0.0, 1.0) == pytest.approx(6 * R)
    # the destination's only window closes before the first bit reaches the orbiter
    assert min_plus_delivered_bits(np.array([[0.0, 10.0]]), np.array([[0.0, 1.0]]), R, 20.0,
                                   5.0) == 0.0  # fmt: skip


def test_relay_matrix_one_orbiter_named_relay_and_probes_without_windows():
    # {probe: windows} is one orbiter named "relay": light times keyed ("relay", probe)
    # apply; a listed probe without windows exchanges nothing
    w = {"a": np.array([[0.0, 10.0]]), "b": np.array([[20.0, 25.0]])}
    owlt = {("relay", "a"): 1.0, ("relay", "b"): 2.0}
    for method in ("min-plus", "cgr", "fluid"):
        m = relay_matrix(w, R, 26.0, method, owlt=owlt if method != "cgr" else None,
                         probes=["a", "b", "zz"])  # fmt: skip
        want = 4 * R if method != "cgr" else 5 * R  # CGR takes no light time
        assert m.rate_bps("a", "b") * 26.0 == pytest.approx(want, abs=1e-3), method
        for src, dst in (("a", "zz"), ("zz", "a"), ("zz", "b"), ("b", "zz")):
            assert m.rate_bps(src, dst) == 0.0, (method, src, dst)
        zz = [p for p in m.pairs if "zz" in (p.src, p.dst)]
        assert all(p.approx_min_p_rate_bps == 0.0 for p in zz)


def test_earliest_delivery_picks_the_orbiter_that_reaches_the_destination_first():
    # pi sees o1 and o2 on [0, 10] and sends 10 s at R (pj makes no data); pj sees o2 on
    # [20, 60] and o1 only on [25, 30]: o2 (next downlink at 20, not o1's 25) carries all
    # 10 R by t = 30; o1 (first in order, or the earlier window end) would deliver 5 R
    w = {("o1", "pi"): np.array([[0.0, 10.0]]), ("o2", "pi"): np.array([[0.0, 10.0]]),
         ("o1", "pj"): np.array([[25.0, 30.0]]),
         ("o2", "pj"): np.array([[20.0, 60.0]])}  # fmt: skip
    cfg = NetworkConfig(data_rate_bps={"pi": float("inf"), "pj": 0.0}, send_rate_bps=R,
                        destinations={"pi": "pj"}, relay_link_rate_bps=R,
                        routing="earliest-delivery", relay_pairs=False)  # fmt: skip
    res = simulate_network(cfg, w, None, 70.0)
    assert res.delivered_by_dest["pj"] == pytest.approx(10 * R)
    assert res.nodes["o1"].generated_bits == pytest.approx(0.0, abs=1e-9)
    first = simulate_network(
        NetworkConfig(**{**cfg.__dict__, "routing": "first-visible"}), w, None, 70.0
    )
    assert first.delivered_by_dest["pj"] == pytest.approx(5 * R)


def test_earliest_delivery_re_decides_at_each_downlink_edge():
    # pi sees o1 and o2 throughout [0, 40] and sends at R (saturated; pj makes no data);
    # pj sees o2 on
    # [0, 10] and [35, 40], o1 on [20, 30]. By hand, the next downlink of each orbiter:
    #   [0, 10)  o2 up now            -> o2, cut-through: 10 R delivered
    #   [10, 20) o1 at 20, o2 at 35   -> o1 stores 10 R
    #   [20, 30) o1 up now            -> o1 passes R through, keeps its 10 R
    #   [30, 35) o1 never, o2 at 35   -> o2 stores 5 R
    #   [35, 40) o2 up now            -> o2 passes R through, keeps its 5 R
    # delivered 10 + 10 + 5 = 25 R; o1 ends with 10 R, o2 with 5 R (40 R generated)
    w = {("o1", "pi"): np.array([[0.0, 40.0]]), ("o2", "pi"): np.array([[0.0, 40.0]]),
         ("o1", "pj"): np.array([[20.0, 30.0]]),
         ("o2", "pj"): np.array([[0.0, 10.0], [35.0, 40.0]])}  # fmt: skip
    cfg = NetworkConfig(data_rate_bps={"pi": float("inf"), "pj": 0.0}, send_rate_bps=R,
                        destinations={"pi": "pj"}, relay_link_rate_bps=R,
                        routing="earliest-delivery", relay_pairs=False)  # fmt: skip
    res = simulate_network(cfg, w, None, 40.0)
    assert res.delivered_by_dest["pj"] == pytest.approx(25 * R)
    assert res.nodes["o1"].final_bits == pytest.approx(10 * R)
    assert res.nodes["o2"].final_bits == pytest.approx(5 * R)
    assert res.generated_bits == pytest.approx(40 * R)


def test_engine_relay_methods_route_by_earliest_delivery():
    # pi sees o1 and o2 on [0, 10]; pj sees o1 on [25, 30], o2 on [20, 60]. By hand: the
    # earliest-delivery rule sends pi's 10 s of uplink to o2 (next downlink at 20, not
    # o1's 25), which delivers all 10 R by 30; first-visible (o1, first in order) would
    # deliver 5 R. CGR (its own earliest-delivery search) agrees. Nothing goes pj -> pi.
    w = {("o1", "pi"): np.array([[0.0, 10.0]]), ("o2", "pi"): np.array([[0.0, 10.0]]),
         ("o1", "pj"): np.array([[25.0, 30.0]]),
         ("o2", "pj"): np.array([[20.0, 60.0]])}  # fmt: skip
    for method in ("fluid", "bundle", "cgr"):
        m = relay_matrix(w, R, 70.0, method)
        assert m.rate_bps("pi", "pj") * 70.0 == pytest.approx(10 * R, abs=1e-3), method
        assert m.rate_bps("pj", "pi") == 0.0, method


def test_bundle_relay_moves_whole_bundles_of_the_given_size():
    # 1 kbit/s, 3000-bit bundles: a's 10 s window uplinks floor(10 000 / 3000) = 3 whole
    # bundles (the 4th is cut by the window end), b's 20 s window 6; every later window
    # is long enough to send them all: a -> b, a -> c 9000 bits, b -> c 18 000. The fluid
    # engine moves the 10 000 and 20 000 bits themselves (the min-plus values).
    w = {"a": np.array([[0.0, 10.0]]), "b": np.array([[20.0, 40.0]]),
         "c": np.array([[50.0, 100.0]])}  # fmt: skip
    bu = relay_matrix(w, 1e3, 100.0, "bundle", bundle_bits=3000.0)
    fl = relay_matrix(w, 1e3, 100.0, "fluid", bundle_bits=3000.0)
    mp = relay_matrix(w, 1e3, 100.0, "min-plus")
    want = {("a", "b"): 9000.0, ("a", "c"): 9000.0, ("b", "c"): 18000.0}
    for p, q, r in zip(bu.pairs, fl.pairs, mp.pairs, strict=True):
        assert p.delivered_bits == pytest.approx(want.get((p.src, p.dst), 0.0), abs=1e-6)
        assert p.delivered_bits % 3000.0 == pytest.approx(0.0, abs=1e-6)
        assert q.delivered_bits == pytest.approx(r.delivered_bits, abs=1e-6)
    assert fl.rate_bps("a", "b") * 100.0 == pytest.approx(1e4)


def test_uplink_light_time_longer_than_the_run_delivers_nothing():
    # the first uplinked bit reaches the orbiter at owlt_up = 25 s > the 20 s run: nothing
    # can be delivered, however long the destination is in view (min-plus, SimPy fluid)
    wi, wj = np.array([[0.0, 10.0]]), np.array([[0.0, 30.0]])
    assert min_plus_delivered_bits(wi, wj, R, 20.0, 25.0, 0.0) == 0.0
    assert min_plus_delivered_bits(wi, wj, R, 20.0, 20.0, 0.0) == 0.0  # arrives at the end
    w = {("relay", "pi"): wi, ("relay", "pj"): wj}
    owlt = {("relay", "pi"): 25.0, ("relay", "pj"): 0.0}
    for method in ("min-plus", "fluid"):
        m = relay_matrix(w, R, 20.0, method, owlt=owlt)
        assert m.rate_bps("pi", "pj") == pytest.approx(0.0, abs=1e-9), method


def test_simulate_network_relay_matrix_uses_its_light_times_and_bundles():
    # a in view [0, 10], b [20, 40], 100 bit/s both hops, 15 s light time to b, 300-bit
    # bundles, run 42 s: a's saturated source sends 3 whole bundles by 9 s (the 4th cut
    # at 10); the relay sends them to b over [20, 29], arriving 15 s later at 38, 41 and
    # 44 s: 600 bit by the end. Nothing goes back from b (a is not seen after 10 s).
    w = {("relay", "a"): np.array([[0.0, 10.0]]), ("relay", "b"): np.array([[20.0, 40.0]])}
    cfg = NetworkConfig(relay_method="bundle", bundle_bits=300.0, relay_link_rate_bps=100.0)
    rel = simulate_network(cfg, w, {("relay", "b"): 15.0}, 42.0).relay
    got = {(p.src, p.dst): p.delivered_bits for p in rel.pairs}
    assert got == {("a", "b"): 600.0, ("b", "a"): 0.0}


def test_probe_to_probe_event_log_names_every_link():
    # p1 -> p2 through the relay (p2 -> Earth); a second orbiter o2 sees p1 only, so its
    # downlink to p2 has no window and logs nothing. g = 1, send 3, relay -> p2 4 bit/s.
    # p1: 10 bit at 10, empty at 15, 20 bit to the relay by 20; the relay's p2 queue
    # drains from 30 (4 bit/s), empty at 35; p2 (30 bit at 30, drains 2 bit/s) is still
    # sending at 40; p1 sees o2 over [50, 60] (30 bit at 50, 30 sent, 10 left at 60).
    w = {("relay", "p1"): np.array([[10.0, 20.0]]), ("relay", "p2"): np.array([[30.0, 40.0]]),
         ("o2", "p1"): np.array([[50.0, 60.0]])}  # fmt: skip
    cfg = NetworkConfig(data_rate_bps=1.0, send_rate_bps=3.0, destinations={"p1": "p2"},
                        relay_link_rate_bps=4.0, relay_pairs=False)  # fmt: skip
    res = simulate_network(cfg, w, None, 70.0)
    assert sorted((e.t_s, e.kind, e.subject) for e in res.events) == [
        (10.0, "contact-start", "p1->relay"), (15.0, "buffer-empty", "p1"),
        (20.0, "contact-end", "p1->relay"), (30.0, "contact-start", "p2->relay"),
        (30.0, "contact-start", "relay->p2"), (35.0, "buffer-empty", "relay:p2"),
        (40.0, "contact-end", "p2->relay"), (40.0, "contact-end", "relay->p2"),
        (50.0, "contact-start", "p1->o2"), (60.0, "contact-end", "p1->o2")]  # fmt: skip
    assert res.delivered_by_dest["p2"] == pytest.approx(20.0)
    assert res.nodes["p2"].received_end_to_end_bits == pytest.approx(20.0)
    assert res.nodes["o2"].final_bits == pytest.approx(30.0)  # for p2, which o2 never sees


def test_the_vectorised_matrix_equals_the_pair_by_pair_min_plus():
    # every ordered pair at once (min_plus.min_plus_matrix) against the per-pair formula,
    # with light times, a probe without windows and windows running past the end
    from relaysim.network.contacts import synthetic_contact_plan
    from relaysim.network.min_plus import min_plus_matrix

    for seed, n, cut in ((0, 7, 1.0), (4, 12, 0.7)):
        w, duration = synthetic_contact_plan(n, 20, seed=seed)
        ws = [w[("relay", f"p{k + 1}")] for k in range(n)]
        ws[2] = np.zeros((0, 2))
        rng = np.random.default_rng(seed)
        up, down = rng.uniform(0.0, 30.0, n), rng.uniform(0.0, 30.0, n)
        t = cut * duration  # cut < 1: the windows run past the end
        got = min_plus_matrix(ws, R, t, up, down)
        for i in range(n):
            assert math.isnan(got[i, i])
            for j in (j for j in range(n) if j != i):
                ref = min_plus_delivered_bits(ws[i], ws[j], R, t, up[i], down[j])
                assert got[i, j] == pytest.approx(ref, rel=1e-12, abs=1e-9 * R * t), (i, j)
    assert min_plus_matrix(ws[:2], R, 10.0, None, [20.0, 20.0])[0, 1] == 0.0  # T' < 0
