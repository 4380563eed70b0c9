"""Fluid fidelity: exact event log, closed-form peaks, bit conservation, capacities."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relaysim.network import NetworkConfig, fluid_peak_closed_form, simulate_network
from relaysim.network.contacts import synthetic_contact_plan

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


@st.composite
def _plans(draw):
    T = draw(st.floats(100.0, 5000.0))
    orbiters = ["o1", "o2"][: draw(st.integers(1, 2))]
    probes = [f"p{i}" for i in range(draw(st.integers(1, 4)))]
    plan = {}
    for o in orbiters:
        for p in probes:
            edges = np.sort(draw(st.lists(st.floats(0, T), min_size=0, max_size=12)))
            edges = edges[: len(edges) // 2 * 2].reshape(-1, 2)
            plan[(o, p)] = edges[edges[:, 1] > edges[:, 0]]
    owlt = {k: draw(st.sampled_from([0.0, 1e-3, 0.5])) for k in plan}
    return plan, owlt, T, probes


@settings(max_examples=60, deadline=None)
@given(
    _plans(),
    st.floats(1.0, 1e4),
    st.one_of(st.just(math.inf), st.floats(10.0, 1e6)),
    st.sampled_from(["drop-tail", "drop-oldest"]),
    st.sampled_from(["independent", "largest-buffer-first", "round-robin"]),
    st.sampled_from(["first-visible", "earliest-delivery"]),
    st.one_of(st.just("always"), st.just("windows")),
    st.booleans(),
)
def test_conservation_and_capacity_random_plans(
    plan_owlt, rate, cap, drop, sched, routing, earth, p2p
):
    plan, owlt, T, probes = plan_owlt
    earth_w = "always" if earth == "always" else np.array([[0.1 * T, 0.3 * T], [0.6 * T, 0.9 * T]])
    dests = {probes[0]: probes[-1]} if p2p and len(probes) > 1 else None
    cfg = _cfg(
        data_rate_bps=rate, send_rate_bps=3 * rate, capacity_bits=cap, drop_policy=drop,
        scheduling=sched, routing=routing, earth_availability=earth_w, earth_rate_bps=2 * rate,
        orbiter_capacity_bits=cap * 3, destinations=dests, relay_link_rate_bps=2 * rate,
    )  # fmt: skip
    res = simulate_network(cfg, plan, owlt, T)
    assert res.generated_bits == pytest.approx(rate * T * len(probes), rel=1e-9)
    assert abs(res.balance_error_bits) <= 1e-9 * res.generated_bits
    for q in probes:
        s = res.timeseries[q]
        assert s[:, 1].max() <= cap * (1 + 1e-12)
        assert s[:, 1].min() >= -1e-6
        n = res.nodes[q]
        local = n.generated_bits - n.delivered_bits - n.dropped_bits - n.final_bits
        assert abs(local) <= 1e-9 * n.generated_bits
    # the orbiter keeps one queue per destination, each of capacity 3 cap; its series is
    # their sum
    n_queues = len({"earth", *(dests or {}).values()})
    for o in {o for o, _ in plan}:
        assert res.timeseries[o][:, 1].max() <= n_queues * 3 * cap * (1 + 1e-12)
    assert res.in_flight_bits >= -1e-6
    # ages of what each store sent on: within the run, mean <= max (both policies)
    for n in res.nodes.values():
        if n.kind != "sink" and not math.isnan(n.mean_delivery_age_s):
            assert -1e-6 <= n.mean_delivery_age_s <= n.max_delivery_age_s + 1e-6
            assert n.max_delivery_age_s <= T * (1 + 1e-12)
        if n.kind != "sink" and n.final_bits > 1e-6:
            assert 0.0 <= n.final_oldest_age_s <= T * (1 + 1e-12)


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
