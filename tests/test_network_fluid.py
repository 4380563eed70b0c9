"""Fluid fidelity: exact event log, closed-form peaks, bit conservation, capacities."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relaysim.network import NetworkConfig, fluid_peak_closed_form, simulate_network
from relaysim.network.contacts import synthetic_contact_plan, union_windows, visible_fraction

BIT = 1.0


def _cfg(**kw):
    kw.setdefault("relay_pairs", False)
    return NetworkConfig(**kw)


def test_event_log_tiny_plan_exact_sequence():
    # g = 1 bit/s, r = 3 bit/s, windows [10, 30], [50, 52]; buffer: 10 bit at t=10,
    # drains at 2 bit/s -> empty at t=15; 20 bit at t=50, drains 4 bit by t=52.
    w = {("relay", "p1"): np.array([[10.0, 30.0], [50.0, 52.0]])}
    res = simulate_network(_cfg(data_rate_bps=1.0, send_rate_bps=3.0), w, None, 60.0)
    log = [(e.t_s, e.kind, e.subject) for e in res.events]
    assert log == [
        (10.0, "contact-start", "p1->relay"),
        (15.0, "buffer-empty", "p1"),
        (30.0, "contact-end", "p1->relay"),
        (50.0, "contact-start", "p1->relay"),
        (52.0, "contact-end", "p1->relay"),
    ]
    s = res.timeseries["p1"]
    assert np.interp([10, 15, 30, 50, 52, 60], s[:, 0], s[:, 1]) == pytest.approx(
        [10, 0, 0, 20, 16, 24], abs=1e-9
    )
    assert res.nodes["p1"].peak_bits == pytest.approx(24.0)


def test_event_log_buffer_full_and_drops():
    # capacity 5 bit: fills at t=5, loses 1 bit/s until contact at 10; drains 2 bit/s.
    # (an edge exactly at the end of the run is not an event: the run stops there)
    w = {("relay", "p1"): np.array([[10.0, 20.0]])}
    res = simulate_network(
        _cfg(data_rate_bps=1.0, send_rate_bps=3.0, capacity_bits=5.0), w, None, 24.0
    )
    log = [(e.t_s, e.kind) for e in res.events]
    assert log == [(5.0, "buffer-full"), (10.0, "contact-start"), (12.5, "buffer-empty"),
                   (20.0, "contact-end")]  # fmt: skip
    assert res.nodes["p1"].dropped_bits == pytest.approx(5.0)


@pytest.mark.parametrize("cap", [math.inf, 2e8, 5e7])
def test_fluid_peak_equals_closed_form(cap):
    plan, T = synthetic_contact_plan(n_probes=4, n_orbits=30, seed=3)
    res = simulate_network(_cfg(capacity_bits=cap), plan, None, T)
    for r in res.rates:
        peak, final = fluid_peak_closed_form(
            plan[("relay", r.probe)], T, r.data_rate_bps, r.send_rate_bps, cap
        )
        node = res.nodes[r.probe]
        assert node.peak_bits == pytest.approx(peak, abs=1e-3 * BIT, rel=1e-12)
        assert node.final_bits == pytest.approx(final, abs=1e-3 * BIT, rel=1e-12)
        # a probe's fluid level is continuous: one breakpoint per instant, inside [0, cap]
        s = res.timeseries[r.probe]
        assert np.all(np.diff(s[:, 0]) > 0) and np.all(s[:, 1] >= 0) and np.all(s[:, 1] <= cap)


def test_closed_form_by_brute_force_steps():
    # independent check of the closed form: 1 ms Euler steps of dL = g - r * in_contact
    w = np.array([[3.0, 4.0], [7.5, 9.0]])
    dt, T, g, r, cap = 1e-3, 12.0, 10.0, 25.0, 30.0
    t = np.arange(0, T, dt) + dt / 2
    inside = ((t[:, None] >= w[:, 0]) & (t[:, None] < w[:, 1])).any(axis=1)
    level = peak = 0.0
    for c in inside:
        level = min(max(level + (g - r * c) * dt, 0.0), cap)
        peak = max(peak, level)
    assert fluid_peak_closed_form(w, T, g, r, cap) == pytest.approx((peak, level), abs=1e-6)


def test_drop_policies_lose_the_same_in_fluid():
    plan, T = synthetic_contact_plan(n_probes=3, n_orbits=10, seed=1)
    a = simulate_network(_cfg(capacity_bits=1e8, drop_policy="drop-tail"), plan, None, T)
    b = simulate_network(_cfg(capacity_bits=1e8, drop_policy="drop-oldest"), plan, None, T)
    assert a.dropped_bits > 0
    assert a.dropped_bits == pytest.approx(b.dropped_bits, rel=1e-12)


def _segment_reference(windows, T, g, r, cap, t_stop=None):
    """(sent, dropped, final) [bit] of one probe store, segment by segment, no SimPy.

    Between window edges the inflow g and the service c (r in a window, else 0) are
    constant: with g >= c the store sends c dt and rises by (g - c) dt, losing what
    passes cap; with g < c it falls by (c - g) dt to 0 at most and sends what it held
    plus its inflow, less what it keeps. Evaluated on [0, t_stop] (default T).
    """
    t_stop = T if t_stop is None else t_stop
    edges = np.clip(np.asarray(windows, float).ravel(), 0.0, t_stop)
    t = np.unique(np.concatenate([[0.0, t_stop], edges]))
    level = sent = dropped = 0.0
    for a, b in zip(t[:-1], t[1:], strict=True):
        mid, dt = 0.5 * (a + b), b - a
        c = r if np.any((windows[:, 0] <= mid) & (mid < windows[:, 1])) else 0.0
        if g >= c:
            sent += c * dt
            level += (g - c) * dt
            dropped += max(level - cap, 0.0)
            level = min(level, cap)
        else:
            new = max(level - (c - g) * dt, 0.0)
            sent += level + g * dt - new
            level = new
    return sent, dropped, level


@st.composite
def _lossy_plans(draw):
    """Plans where every probe sees an orbiter and loses data: 1-2 orbiters, 1-4 probes,
    1-5 windows per (orbiter, probe), all after 0.1 T; each probe's store (capacity a
    fraction of what it makes before its first contact) is full before that contact."""
    T = draw(st.floats(200.0, 5000.0))
    g = draw(st.floats(1.0, 1e4))
    orbiters = ["o1", "o2"][: draw(st.integers(1, 2))]
    probes = [f"p{i}" for i in range(draw(st.integers(1, 4)))]
    plan, caps, owlt = {}, {}, {}
    for p in probes:
        owlt[p] = draw(st.sampled_from([0.0, 1e-3, 0.5, 7.0]))
        for o in orbiters:
            n = draw(st.integers(1, 5))
            f = draw(st.lists(st.floats(0.1, 1.0), min_size=2 * n, max_size=2 * n, unique=True))
            plan[(o, p)] = T * np.sort(np.array(f)).reshape(-1, 2)
        first = min(plan[(o, p)][0, 0] for o in orbiters)
        caps[p] = draw(st.floats(0.05, 0.9)) * g * first
    return plan, owlt, T, g, probes, caps


@settings(max_examples=60, deadline=None)
@given(
    _lossy_plans(),
    st.floats(1.2, 5.0),
    st.sampled_from(["drop-tail", "drop-oldest"]),
    st.sampled_from(["first-visible", "earliest-delivery"]),
    st.sampled_from(["always", "windows"]),
    st.booleans(),
)
def test_lossy_fluid_matches_the_segment_reference(plan_etc, ratio, drop, routing, earth, p2p):
    # Independent channels: each probe store sees inflow g and its send rate r whenever
    # any orbiter is in view (both routings pick one of those), whatever happens
    # downstream, so its sent / dropped / final amounts are the segment reference's on
    # the union of its windows. With Earth always up, infinite orbiter stores and an
    # Earth link faster than all uplinks together, nothing waits at an orbiter: Earth
    # receives each probe's sends on [0, T - owlt]. Tolerance: each event may snap up to
    # 1 us of flow (fluid._SNAP_S), at most a few events per window edge.
    plan, owlt_p, T, g, probes, caps = plan_etc
    r = ratio * g
    owlt = {(o, p): owlt_p[p] for o, p in plan}
    earth_w = "always" if earth == "always" else np.array([[0.1 * T, 0.3 * T], [0.6 * T, 0.9 * T]])
    dests = {probes[0]: probes[-1]} if p2p and len(probes) > 1 else None
    cfg = _cfg(
        data_rate_bps=g, send_rate_bps=r, capacity_bits=caps, drop_policy=drop,
        routing=routing, earth_availability=earth_w, earth_rate_bps=r * len(probes) * 1.01,
        destinations=dests, relay_link_rate_bps=r,
    )  # fmt: skip
    res = simulate_network(cfg, plan, owlt, T)
    n_edges = sum(w.size for w in plan.values())
    tol = 1e-6 * (g + r) * (4 * n_edges + 8) + 1e-9 * g * T
    expect_earth = 0.0
    for q in probes:
        wq = union_windows([w for (_o, p), w in plan.items() if p == q])
        sent, dropped, final = _segment_reference(wq, T, g, r, caps[q])
        n = res.nodes[q]
        assert dropped > 0 and n.dropped_bits > 0  # by construction: full before contact
        assert n.generated_bits == pytest.approx(g * T, rel=1e-12)
        assert n.delivered_bits == pytest.approx(sent, abs=tol)
        assert n.dropped_bits == pytest.approx(dropped, abs=tol)
        assert n.final_bits == pytest.approx(final, abs=tol)
        assert res.timeseries[q][:, 1].max() <= caps[q] * (1 + 1e-12)
        if (dests or {}).get(q, "earth") == "earth":
            expect_earth += _segment_reference(wq, T, g, r, caps[q], T - owlt_p[q])[0]
    got_earth = res.delivered_by_dest.get("earth", 0.0)
    if earth == "always":
        assert got_earth == pytest.approx(expect_earth, abs=tol * len(probes))
    else:  # Earth only on 50 % of the run: never more than it could take, nor was sent
        assert got_earth <= expect_earth + tol * len(probes)
        assert got_earth <= 0.5 * T * cfg.earth_rate_bps * len({o for o, _ in plan})
    # ages of what each store sent on: within the run, mean <= max (both policies)
    for n in res.nodes.values():
        if n.kind != "sink" and not math.isnan(n.mean_delivery_age_s):
            assert -1e-6 <= n.mean_delivery_age_s <= n.max_delivery_age_s + 1e-6
            assert n.max_delivery_age_s <= T * (1 + 1e-12)
    assert abs(res.balance_error_bits) <= 1e-9 * res.generated_bits


@settings(max_examples=40, deadline=None)
@given(
    _lossy_plans(),
    st.floats(1.2, 5.0),
    st.sampled_from(["drop-tail", "drop-oldest"]),
    st.sampled_from(["largest-buffer-first", "round-robin"]),
    st.floats(0.2, 3.0),
)
def test_shared_receiver_within_contact_bounds(plan_etc, ratio, drop, sched, orb_cap_factor):
    # One probe per orbiter receiver at a time: no closed form, but two-sided bounds.
    # A probe sends no more than its rate over its contact time, nor more than it made;
    # before its first contact it loses exactly g t_first - C (nothing is served yet),
    # and it can only lose more later. Earth receives no more than the probes sent.
    plan, owlt_p, T, g, probes, caps = plan_etc
    r = ratio * g
    owlt = {(o, p): owlt_p[p] for o, p in plan}
    orb_cap = orb_cap_factor * sum(caps.values())
    cfg = _cfg(
        data_rate_bps=g, send_rate_bps=r, capacity_bits=caps, drop_policy=drop,
        scheduling=sched, orbiter_capacity_bits=orb_cap, earth_rate_bps=0.5 * r,
    )  # fmt: skip
    res = simulate_network(cfg, plan, owlt, T)
    tol = 1e-6 * (g + r) * (4 * sum(w.size for w in plan.values()) + 8) + 1e-9 * g * T
    sent_total = 0.0
    for q in probes:
        wq = union_windows([w for (_o, p), w in plan.items() if p == q])
        n = res.nodes[q]
        t_first = wq[0, 0]
        assert n.delivered_bits <= min(r * visible_fraction(wq, T) * T, g * T) + tol
        assert n.dropped_bits >= g * t_first - caps[q] - tol > 0
        assert n.dropped_bits + n.delivered_bits + n.final_bits == pytest.approx(g * T, rel=1e-9)
        assert 0.0 <= n.final_bits <= caps[q] * (1 + 1e-12)
        sent_total += n.delivered_bits
    assert res.delivered_bits <= sent_total + tol
    for o in {o for o, _ in plan}:
        assert res.timeseries[o][:, 1].max() <= orb_cap * (1 + 1e-12)
        assert res.nodes[o].dropped_bits >= 0.0
    assert abs(res.balance_error_bits) <= 1e-9 * res.generated_bits


def test_light_time_in_flight_accounted():
    # contact to the end of the run: the last owlt of uplinked bits are in flight
    w = {("relay", "p1"): np.array([[0.0, 100.0]])}
    res = simulate_network(
        _cfg(data_rate_bps=10.0, send_rate_bps=20.0), w, {("relay", "p1"): 2.0}, 100.0
    )
    assert res.in_flight_bits == pytest.approx(10.0 * 2.0)
    assert res.delivered_bits == pytest.approx(10.0 * 98.0)
    assert abs(res.balance_error_bits) < 1e-9


def test_shared_receiver_serves_one_probe_at_a_time():
    # two probes, data 10 bit/s, send 30 bit/s. Independent channels on [50, 90]: each
    # sends its 500 bit backlog + 400 new = 900. One receiver, decided at contact edges:
    # p1 (first among equal buffers) keeps it for the whole contact: 500 + 400 = 900 in
    # all (p1 empties at t = 75 and then passes its 10 bit/s through), p2 waits.
    w = {("relay", "p1"): np.array([[50.0, 90.0]]), ("relay", "p2"): np.array([[50.0, 90.0]])}
    kw = dict(data_rate_bps=10.0, send_rate_bps=30.0)
    ind = simulate_network(_cfg(**kw), w, None, 100.0)
    assert ind.delivered_bits == pytest.approx(1800.0)
    for pol in ("largest-buffer-first", "round-robin"):
        one = simulate_network(_cfg(scheduling=pol, **kw), w, None, 100.0)
        assert one.nodes["p1"].delivered_bits == pytest.approx(900.0)
        assert one.nodes["p2"].delivered_bits == pytest.approx(0.0, abs=1e-9)
        assert [(e.t_s, e.kind, e.subject) for e in one.events if e.kind == "buffer-empty"] == [
            (75.0, "buffer-empty", "p1")
        ]


def test_largest_buffer_first_and_round_robin_differ():
    # p2's contact starts while p1 is served: LBF re-decides at that edge (p2 holds more),
    # round-robin keeps p1 until its contact ends at 60, then serves p2.
    w = {("relay", "p1"): np.array([[10.0, 60.0]]), ("relay", "p2"): np.array([[40.0, 80.0]])}
    kw = dict(data_rate_bps=10.0, send_rate_bps=30.0)
    lbf = simulate_network(_cfg(scheduling="largest-buffer-first", **kw), w, None, 100.0)
    rr = simulate_network(_cfg(scheduling="round-robin", **kw), w, None, 100.0)
    # LBF: p1 served 10..40 (30 bit/s to empty at 15, then 10 bit/s), p2 (400 bit)
    # served 40..80 (empty at 60, then 10 bit/s)
    assert lbf.nodes["p1"].delivered_bits == pytest.approx(30.0 * 5 + 10.0 * 25)
    assert lbf.nodes["p2"].delivered_bits == pytest.approx(30.0 * 20 + 10.0 * 20)
    # RR: p1 served 10..60 -> 150 + 450; p2 (600 bit at 60) served 60..80 -> 600
    assert rr.nodes["p1"].delivered_bits == pytest.approx(30.0 * 5 + 10.0 * 45)
    assert rr.nodes["p2"].delivered_bits == pytest.approx(600.0)


def test_largest_buffer_first_rule_by_hand():
    from relaysim.network.policies import SCHEDULING_POLICIES

    lbf = SCHEDULING_POLICIES["largest-buffer-first"]
    levels = {"a": 5.0, "b": 1.0, "c": 5.0}
    assert lbf(["a", "b"], levels, None, True) == "a"  # the largest, not the last name
    assert lbf(["b", "c", "a"], levels, None, True) == "c"  # ties: first in the list
    assert lbf(["a", "b", "c"], levels, "c", True) == "c"  # ties: the current one
    assert lbf(["a", "b"], levels, "b", True) == "a"  # at an edge: re-decided
    assert lbf(["a", "b"], levels, "b", False) == "b"  # between edges: kept
    assert lbf(["a"], levels, "b", False) == "a"  # the current one left: re-decided
    assert lbf([], levels, "a", True) is None
    rr = SCHEDULING_POLICIES["round-robin"]
    levels = {"a": 0.0, "b": 2.0, "c": 0.0, "d": 1.0}
    assert rr(["a", "c"], levels, "c", False) == "c"  # keeps it while in view
    assert rr(["a", "c", "d"], levels, "b", True) == "d"  # next after b holding data
    assert rr(["a", "c"], levels, "b", True) == "c"  # none holds data: the next one
    assert rr(["a", "b"], levels, None, True) == "b"  # from the start: first with data
    empty = dict.fromkeys("abcd", 0.0)
    assert rr(["a", "d"], empty, "b", True) == "d"  # cyclic order goes on after b
    assert rr(["a", "c"], empty, None, True) == "a"  # nobody served yet: from the start


def test_closed_form_keeps_what_is_not_sent():
    # no contact before the end: a finite store holds g T (below capacity), or its
    # capacity; one contact that drains it for good: 0 at the end, peak at the start
    assert fluid_peak_closed_form(np.zeros((0, 2)), 10.0, 1.0, 5.0, 100.0) == (10.0, 10.0)
    assert fluid_peak_closed_form(np.zeros((0, 2)), 10.0, 1.0, 5.0, 4.0) == (4.0, 4.0)
    assert fluid_peak_closed_form(np.zeros((0, 2)), 10.0, 1.0, 5.0) == (10.0, 10.0)
    w = np.array([[2.0, 10.0]])
    assert fluid_peak_closed_form(w, 10.0, 1.0, 5.0, 100.0) == (2.0, 0.0)
    assert fluid_peak_closed_form(w, 10.0, 1.0, 5.0) == (2.0, 0.0)


def test_every_result_field_of_a_hand_plan():
    # p1 makes 1 bit/s and sends 3 bit/s in [10, 30] (0.5 s light time) to the relay,
    # which has Earth (2 bit/s, 1 s light time) in [25, 40]; run 40.5 s. By hand:
    # p1: 10 bit at 10, empty at 15 (15 bit sent at age 10 -> 0 s), passes 1 bit/s on to
    #   30 (15 bit, age 0), then fills to 10.5 bit at 40.5; ages: mean 2.5, max 10 s;
    #   the oldest bit held was made at 30 s (10.5 s old). Area 50 + 25 + 55.125 bit s.
    # relay: receives 3 bit/s over [10.5, 15.5] and 1 bit/s over [15.5, 30.5], holds
    #   24.5 bit at 25, then sends 2 bit/s: 19 bit at 30.5, empty at 40. Bit x of its
    #   arrivals came at 10.5 + x/3 (x <= 15), 15.5 + (x - 15) after; it leaves at
    #   25 + x/2: ages 14.5 -> 17 s (first 15 bit), 17 -> 9.5 s (last 15): mean 14.5,
    #   max 17. Area 37.5 + 187.625 + 119.625 + 90.25 = 435 bit s.
    # Earth: what left by 39.5 s arrived (29 bit), 1 bit in flight.
    w = {("relay", "p1"): np.array([[10.0, 30.0]])}
    cfg = _cfg(data_rate_bps=1.0, send_rate_bps=3.0, earth_rate_bps=2.0, earth_owlt_s=1.0,
               earth_availability=np.array([[25.0, 40.0]]))  # fmt: skip
    T = 40.5
    res = simulate_network(cfg, w, {("relay", "p1"): 0.5}, T)
    assert (res.status, res.message, res.fidelity, res.duration_s) == ("ok", "", "fluid", T)
    assert (res.generated_bits, res.delivered_bits, res.held_bits) == (
        pytest.approx(40.5), pytest.approx(29.0), pytest.approx(10.5)
    )  # fmt: skip
    assert res.in_flight_bits == pytest.approx(1.0) and res.dropped_bits == 0.0
    assert res.delivered_by_dest == {"earth": pytest.approx(29.0)} and res.relay is None
    (rate,) = res.rates
    assert (rate.probe, rate.alpha, rate.data_rate_bps, rate.send_rate_bps) == ("p1", 0.1, 1.0, 3.0)
    assert rate.visible_fraction == pytest.approx(20.0 / T)
    p = res.nodes["p1"]
    assert (p.node, p.kind, p.capacity_bits, p.latency) == ("p1", "probe", math.inf, None)
    assert (p.generated_bits, p.delivered_bits, p.dropped_bits, p.final_bits) == (
        pytest.approx(40.5), pytest.approx(30.0), 0.0, pytest.approx(10.5)
    )  # fmt: skip
    assert (p.peak_bits, p.mean_bits) == (pytest.approx(10.5), pytest.approx(130.125 / T))
    assert (p.in_flight_bits, p.received_end_to_end_bits) == (pytest.approx(0.0, abs=1e-9), 0.0)
    assert (p.mean_delivery_age_s, p.max_delivery_age_s, p.final_oldest_age_s) == (
        pytest.approx(2.5), pytest.approx(10.0), pytest.approx(10.5)
    )  # fmt: skip
    o = res.nodes["relay"]
    assert (o.node, o.kind, o.capacity_bits, o.latency) == ("relay", "orbiter", math.inf, None)
    assert (o.generated_bits, o.delivered_bits, o.dropped_bits, o.final_bits) == (
        pytest.approx(30.0), pytest.approx(30.0), 0.0, pytest.approx(0.0, abs=1e-9)
    )  # fmt: skip
    assert (o.peak_bits, o.mean_bits) == (pytest.approx(24.5), pytest.approx(435.0 / T))
    assert (o.in_flight_bits, o.received_end_to_end_bits) == (pytest.approx(1.0), 0.0)
    assert (o.mean_delivery_age_s, o.max_delivery_age_s) == (
        pytest.approx(14.5),
        pytest.approx(17.0),
    )
    assert math.isnan(o.final_oldest_age_s)
    e = res.nodes["earth"]
    assert (e.node, e.kind, e.dropped_bits, e.final_bits, e.peak_bits, e.mean_bits) == (
        "earth", "sink", 0.0, 0.0, 0.0, 0.0
    )  # fmt: skip
    assert e.generated_bits == e.delivered_bits == e.received_end_to_end_bits == pytest.approx(29.0)
    assert math.isnan(e.mean_delivery_age_s) and math.isnan(e.final_oldest_age_s)
    # the level series: breakpoints where the slope changes
    np.testing.assert_allclose(res.timeseries["p1"], [[0, 0], [10, 10], [15, 0], [30, 0],
                                                      [40.5, 10.5]], atol=1e-9)  # fmt: skip
    np.testing.assert_allclose(res.timeseries["relay"], [[0, 0], [10.5, 0], [15.5, 15], [25, 24.5],
                                                         [30.5, 19], [40, 0], [40.5, 0]],
                               atol=1e-9)  # fmt: skip
    log = [(ev.t_s, ev.kind, ev.subject) for ev in res.events]
    assert log[:4] == [(10.0, "contact-start", "p1->relay"), (15.0, "buffer-empty", "p1"),
                       (25.0, "contact-start", "relay->earth"),
                       (30.0, "contact-end", "p1->relay")]  # fmt: skip
    assert sorted(log[4:]) == [(40.0, "buffer-empty", "relay:earth"),
                               (40.0, "contact-end", "relay->earth")]  # fmt: skip
    assert res.event_count > len(log) and res.balance_error_bits == pytest.approx(0.0, abs=1e-9)


def test_fill_times_from_a_partly_full_store():
    # g = 2, r = 3, capacity 5, one contact [10, 12]: full at 2.5 s (5 / 2), losing 2 bit/s
    # to 10; the contact drains 1 bit/s to 3 bit at 12; full again at 12 + 2 / 2 = 13.
    # Lost 15 + 14, sent 6, held 5 of the 40 made.
    w = {("relay", "p1"): np.array([[10.0, 12.0]])}
    res = simulate_network(_cfg(data_rate_bps=2.0, send_rate_bps=3.0, capacity_bits=5.0),
                           w, None, 20.0)  # fmt: skip
    log = [(e.t_s, e.kind) for e in res.events]
    assert log == [(2.5, "buffer-full"), (10.0, "contact-start"), (12.0, "contact-end"),
                   (13.0, "buffer-full")]  # fmt: skip
    p = res.nodes["p1"]
    assert (p.dropped_bits, p.delivered_bits, p.final_bits) == (
        pytest.approx(29.0), pytest.approx(6.0), pytest.approx(5.0)
    )  # fmt: skip


def test_a_fluid_buffer_on_its_own():
    from relaysim.network.fluid import FluidBuffer

    # fresh: no rates until the engine sets them, so nothing moves
    buf = FluidBuffer("q1", "p1", "earth")
    assert (buf.in_bps, buf.out_bps, buf.drop_bps, buf.net_bps) == (0.0, 0.0, 0.0, 0.0)
    assert buf.time_to_next_s() == math.inf
    buf.advance_to(10.0)
    assert (buf.level_bits, buf.accepted_bits, buf.sent_bits, buf.dropped_bits) == (0, 0, 0, 0)
    # drop-tail by default: the lost bits are refused arrivals, not the head
    assert not buf._head_drops and FluidBuffer("q", "p", "earth", 1.0, "drop-oldest")._head_drops
    with pytest.raises(ValueError, match="unknown drop policy 'x'; valid: drop-oldest, drop-tail"):
        FluidBuffer("q1", "p1", "earth", 1.0, "x")
    # 0.1 bit/s for 5 s with no link: 0.5 bit held, the oldest made 5 s ago
    buf.set_rates(0.1, 0.0)
    buf.advance_to(15.0)
    assert buf.level_bits == pytest.approx(0.5)
    assert buf.oldest_held_age_s(15.0) == pytest.approx(5.0)


def test_an_orbiter_with_two_queues_adds_them_up():
    # p1 sends to Earth, p2 to p1, through one relay: its two queues (one per
    # destination) share nothing with independent channels, so the run is the sum of the
    # two flows run alone (the other probe making nothing): the relay's totals add up,
    # its delivery age is the bit-weighted mean of the two, its largest and oldest ages
    # the larger of the two
    w = {("relay", "p1"): np.array([[0.0, 20.0], [40.0, 60.0]]),
         ("relay", "p2"): np.array([[10.0, 30.0]])}  # fmt: skip
    kw = dict(send_rate_bps=3.0, destinations={"p2": "p1"}, relay_link_rate_bps=2.0,
              earth_rate_bps=0.5, earth_availability=np.array([[25.0, 35.0]]))  # fmt: skip
    both = simulate_network(_cfg(data_rate_bps=1.0, **kw), w, None, 70.0)
    a = simulate_network(_cfg(data_rate_bps={"p1": 1.0, "p2": 0.0}, **kw), w, None, 70.0)
    b = simulate_network(_cfg(data_rate_bps={"p1": 0.0, "p2": 1.0}, **kw), w, None, 70.0)
    o, oa, ob = both.nodes["relay"], a.nodes["relay"], b.nodes["relay"]
    assert oa.delivered_bits > 0 and ob.delivered_bits > 0 and oa.final_bits > 0
    # each run alone leaves one of the relay's queues unused: its ages are those of the other
    for r in (oa, ob):
        assert r.max_delivery_age_s > 0 and r.mean_delivery_age_s > 0
    for f in ("generated_bits", "delivered_bits", "dropped_bits", "final_bits",
              "in_flight_bits"):  # fmt: skip
        assert getattr(o, f) == pytest.approx(getattr(oa, f) + getattr(ob, f), abs=1e-9), f
    mean = oa.mean_delivery_age_s * oa.delivered_bits + ob.mean_delivery_age_s * ob.delivered_bits
    assert o.mean_delivery_age_s == pytest.approx(mean / (oa.delivered_bits + ob.delivered_bits))
    assert oa.max_delivery_age_s != pytest.approx(ob.max_delivery_age_s)
    assert o.max_delivery_age_s == pytest.approx(max(oa.max_delivery_age_s, ob.max_delivery_age_s))
    olds = [x for x in (oa.final_oldest_age_s, ob.final_oldest_age_s) if not math.isnan(x)]
    assert o.final_oldest_age_s == pytest.approx(max(olds))
    assert both.delivered_by_dest == {"earth": pytest.approx(a.delivered_by_dest["earth"]),
                                      "p1": pytest.approx(b.delivered_by_dest["p1"])}  # fmt: skip
    assert both.nodes["p1"].received_end_to_end_bits == pytest.approx(b.delivered_by_dest["p1"])
    assert both.nodes["earth"].received_end_to_end_bits == pytest.approx(
        a.delivered_by_dest["earth"]
    )
    # its level series is the sum of the two
    t = np.linspace(0.0, 70.0, 141)
    lvl = lambda r: np.interp(t, r.timeseries["relay"][:, 0], r.timeseries["relay"][:, 1])  # noqa: E731
    np.testing.assert_allclose(lvl(both), lvl(a) + lvl(b), atol=1e-9)
    assert max(oa.peak_bits, ob.peak_bits) <= o.peak_bits + 1e-9
    assert o.peak_bits <= oa.peak_bits + ob.peak_bits + 1e-9
    assert o.mean_bits == pytest.approx(oa.mean_bits + ob.mean_bits)


# --- the synthetic plans these tests run on (issue 17) ----------------------------------


def test_synthetic_plan_phases_spread_over_the_orbit():
    # "random phase" per probe, uniform over the period: of 40 probes, each third of the
    # orbit holds the pass centres of about 13 (binomial sd 3); a phase drawn over a
    # fraction of the period would leave a third empty
    period = 1000.0
    plan, _ = synthetic_contact_plan(n_probes=40, n_orbits=4, period_s=period, seed=3)
    phase = np.array([w[1:-1].mean(axis=1)[0] % period for w in plan.values()])
    counts = np.histogram(phase, bins=[0.0, period / 3, 2 * period / 3, period])[0]
    assert counts.min() >= 6, counts


def test_synthetic_plan_passes_cut_by_the_ends_of_the_run():
    # short passes (5 % of the period), 200 probes, 2 orbits: passes in progress at the
    # start or the end of the run are cut there (start exactly 0, end exactly the
    # duration), passes wholly outside are dropped, never kept as empty windows: every
    # plan is a valid one, unchanged by validation (which drops zero-length windows)
    from relaysim.network.contacts import validate_windows

    plan, dur = synthetic_contact_plan(n_probes=200, n_orbits=2, period_s=1000.0, seed=11,
                                       mean_fraction=0.05)  # fmt: skip
    assert dur == 2000.0
    for w in plan.values():
        np.testing.assert_array_equal(validate_windows(w, dur), w)
        assert np.all(w[:, 1] > w[:, 0])
    assert sum(w[0, 0] == 0.0 for w in plan.values()) >= 2
    assert sum(w[-1, 1] == dur for w in plan.values()) >= 2


def test_union_of_integer_windows_is_a_float_plan():
    # contact plans are float arrays [s], whatever the input's type
    u = union_windows([[[0, 5], [10, 12]], [[3, 8]], np.array([[11, 20]])])
    assert u.dtype == np.float64 and u.tolist() == [[0.0, 8.0], [10.0, 20.0]]
    u = union_windows([[[0, 5]]])
    assert u.dtype == np.float64 and u.tolist() == [[0.0, 5.0]]


def test_contact_plan_checks_and_fraction_of_a_short_run():
    from relaysim.network.contacts import validate_windows

    # a missing value (a scenario's null) is a non-finite window, reported as such
    with pytest.raises(ValueError, match="^p1: windows must be finite$"):
        validate_windows([[0.0, None]], 10.0, "p1")
    # every window is checked against the one before it, not only against the first
    with pytest.raises(ValueError, match="^p1: windows must be sorted and disjoint$"):
        validate_windows([[0.0, 1.0], [5.0, 6.0], [3.0, 4.0]], 10.0, "p1")
    # the visible fraction of a run shorter than a second
    assert visible_fraction(np.array([[0.0, 0.25]]), 0.5) == 0.5


def test_a_fluid_level_pushed_past_the_capacity_is_snapped_onto_it():
    # 2 bit/s into a 10-bit store, no link: full at 5 s; brought to 5.0000001 s (an
    # event a little late), the level overshoots by 2e-7 bit: settling puts it at the
    # capacity and counts the excess as dropped, so the store's balance still closes
    from relaysim.network.fluid import FluidBuffer

    buf = FluidBuffer("q1", "p1", "earth", 10.0)
    buf.set_rates(2.0, 0.0)
    assert buf.time_to_next_s() == pytest.approx(5.0)
    buf.advance_to(5.0000001)
    assert buf.level_bits > 10.0
    kinds, _ = buf.settle(5.0000001)
    assert kinds == ["buffer-full"] and buf.level_bits == 10.0
    assert buf.dropped_bits == pytest.approx(2e-7, rel=1e-6)
    balance = buf.accepted_bits - buf.sent_bits - buf.dropped_bits - buf.level_bits
    assert balance == pytest.approx(0.0, abs=1e-12)


# --- the engine's own bookkeeping (issue 17) --------------------------------------------


def test_simpy_events_of_a_hand_plan():
    # g = 1, r = 2 bit/s, capacity 5 bit; contact [10, 14]; Earth windows [2, 3]; 20 s.
    # Full at 5 (the Earth edges at 2 and 3 leave that time as it is: no new wakeup);
    # drains from 10 (empty due at 15), but the contact ends at 14 at 1 bit: full again
    # at 18, and the wakeup for 15 is stale (it fires, and is ignored). SimPy events: two
    # contact processes (start, 2 edges, end: 4 each), wakeups at 5, 15 (stale) and 18,
    # and the end of the run: 12.
    w = {("relay", "p1"): np.array([[10.0, 14.0]])}
    cfg = _cfg(data_rate_bps=1.0, send_rate_bps=2.0, capacity_bits=5.0,
               earth_availability=np.array([[2.0, 3.0]]))  # fmt: skip
    res = simulate_network(cfg, w, None, 20.0)
    assert [(e.t_s, e.kind) for e in res.events] == [
        (2.0, "contact-start"), (3.0, "contact-end"), (5.0, "buffer-full"),
        (10.0, "contact-start"), (14.0, "contact-end"), (18.0, "buffer-full")]  # fmt: skip
    np.testing.assert_allclose(res.timeseries["p1"], [[0, 0], [5, 5], [10, 5], [14, 1],
                                                      [18, 5], [20, 5]])  # fmt: skip
    assert res.event_count == 12


def test_a_receiver_is_re_decided_at_a_downlink_edge():
    # p1 in view [10, 100], p2 [20, 100]; 10 bit/s made, 30 bit/s sent; Earth from 40.
    # One receiver, largest buffer first: p1 from 10 (empty at 15); at p2's edge (20) p2
    # holds more: p2 (empty at 30, then passes its 10 bit/s on); at the Earth edge (40)
    # the orbiter decides again: p1 (200 bit) gets it, empty at 50, then passes its own
    # on to 100. p1 sends 150 + 50 + 300 + 500 = 1000 bit, p2 300 + 100 = 400 bit.
    w = {("relay", "p1"): np.array([[10.0, 100.0]]), ("relay", "p2"): np.array([[20.0, 100.0]])}
    cfg = _cfg(data_rate_bps=10.0, send_rate_bps=30.0, scheduling="largest-buffer-first",
               earth_availability=np.array([[40.0, 120.0]]))  # fmt: skip
    res = simulate_network(cfg, w, None, 120.0)
    assert res.nodes["p1"].delivered_bits == pytest.approx(1000.0)
    assert res.nodes["p2"].delivered_bits == pytest.approx(400.0)


def test_an_orbiter_queue_drops_by_its_policy():
    # p1 passes 1 bit/s on to the relay over [0, 100]; the relay queue (10 bit) is full at
    # 10 s and loses 1 bit/s until Earth comes (10 bit/s from 50): 40 bit lost either way.
    # drop-tail keeps the bits that came over [0, 10]: bit x leaves at 50 + x / 10, age
    # 50 - 0.9 x (max 50, mean 45.5 over those 10 bit); drop-oldest keeps [40, 50]: ages
    # 10 - 0.9 x (max 10, mean 5.5). The 10/9 bit that come while it drains average 0.5 s,
    # the 50 - 10/9 bit after it empties 0 s: 60 bit sent in all.
    w = {("relay", "p1"): np.array([[0.0, 100.0]])}
    for drop, (mean, mx) in {"drop-tail": (45.5, 50.0), "drop-oldest": (5.5, 10.0)}.items():
        cfg = _cfg(data_rate_bps=1.0, send_rate_bps=10.0, earth_rate_bps=10.0,
                   orbiter_capacity_bits=10.0, drop_policy=drop,
                   earth_availability=np.array([[50.0, 100.0]]))  # fmt: skip
        o = simulate_network(cfg, w, None, 100.0).nodes["relay"]
        assert (o.dropped_bits, o.delivered_bits) == (pytest.approx(40.0), pytest.approx(60.0))
        assert o.max_delivery_age_s == pytest.approx(mx), drop
        assert o.mean_delivery_age_s == pytest.approx((10 * mean + 10 / 9 * 0.5) / 60), drop


def test_an_engine_spec_on_its_own():
    # built without NetworkConfig: the orbiters default to those of the windows (sorted),
    # and an orbiter the source gives no uplink rate for is a link of rate 0
    from relaysim.network.engine import EngineSpec, NetworkEngine, SourceSpec

    w = {("o2", "p1"): np.array([[20.0, 30.0]]), ("o1", "p1"): np.array([[0.0, 10.0]])}
    src = SourceSpec("p1", 1.0, "earth", math.inf, {"o1": 2.0})
    kw = dict(sources=(src,), windows=w, owlt_s={}, earth_rate_bps=100.0, earth_windows=None,
              earth_owlt_s=0.0, downlink_rate_bps=1.0)  # fmt: skip
    eng = NetworkEngine(EngineSpec(**kw))
    assert eng.orbiters == ("o1", "o2") and eng.uplinks[("p1", "o2")].rate_bps == 0.0
    eng.run(30.0)
    p1 = eng.probe_buf["p1"]
    assert (p1.sent_bits, p1.level_bits) == (pytest.approx(10.0), pytest.approx(20.0))
    assert eng.downlinks[("o1", "earth")].arrived_bits == pytest.approx(10.0)
    # orbiters given: kept as given, one without windows too (its queue stays empty)
    eng = NetworkEngine(EngineSpec(orbiters=("o2", "o1", "o3"), **kw))
    assert eng.orbiters == ("o2", "o1", "o3") and ("o3", "earth") in eng.orb_buf
