"""Drop policies that do what their names say: the ages of what is delivered (fluid and
bundle), and a bundle on the link is never evicted."""

import math
from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relaysim.network import DROP_POLICIES, NetworkConfig, simulate_network
from relaysim.network.bundle import Bundle
from relaysim.network.contacts import synthetic_contact_plan

# Hand plan: g = 1 bit/s, capacity 10 bit, one contact [20, 30] at r = 3 bit/s, run 40 s.
# The buffer fills at t = 10 and loses 1 bit/s until 20; in contact it drains at 2 bit/s
# (empty at 25), then passes the 1 bit/s through (age 0) until 30; 10 bit held at 40.
# drop-tail keeps the bits made in [0, 10] and then [20, ...]: the head index D(t) =
#   3 (t - 20) reaches bit 10 at t = 70/3, so the age is t - 3 (t - 20) = 60 - 2t over
#   [20, 70/3] (20 -> 40/3 s, 10 bit), then t - (3t - 50) = 50 - 2t (10/3 -> 0 s, 5 bit),
#   then 0 (5 bit): mean (10 * 50/3 + 5 * 5/3) / 20 = 8.75 s, max 20 s.
# drop-oldest keeps the bits made in [10, 20]: head index D + L = 10 + 3 (t - 20), age
#   50 - 2t over [20, 25] (10 -> 0 s, 15 bit), then 0 (5 bit): mean 15 * 5 / 20 = 3.75 s,
#   max 10 s.
# Both: 20 bit delivered, 10 dropped, the oldest bit held at 40 s made at 30 s (10 s).
HAND = {
    "drop-tail": {"mean": 8.75, "max": 20.0, "oldest": 10.0},
    "drop-oldest": {"mean": 3.75, "max": 10.0, "oldest": 10.0},
}
G_BPS, R_BPS, CAP_BITS, T_S = 1.0, 3.0, 10.0, 40.0
HAND_W = {("relay", "p1"): np.array([[20.0, 30.0]])}


def _hand(policy, fidelity="fluid", bundle_bits=1000.0):
    cfg = NetworkConfig(
        fidelity=fidelity, data_rate_bps=G_BPS, send_rate_bps=R_BPS, capacity_bits=CAP_BITS,
        drop_policy=policy, bundle_bits=bundle_bits, relay_pairs=False,
    )  # fmt: skip
    return simulate_network(cfg, HAND_W, None, T_S)


@pytest.mark.parametrize("policy", sorted(HAND))
def test_fluid_delivery_ages_of_the_hand_plan(policy):
    res = _hand(policy)
    p = res.nodes["p1"]
    assert p.delivered_bits == pytest.approx(20.0, abs=1e-9)
    assert p.dropped_bits == pytest.approx(10.0, abs=1e-9)
    assert p.mean_delivery_age_s == pytest.approx(HAND[policy]["mean"], abs=1e-9)
    assert p.max_delivery_age_s == pytest.approx(HAND[policy]["max"], abs=1e-9)
    assert p.final_oldest_age_s == pytest.approx(HAND[policy]["oldest"], abs=1e-9)


@pytest.mark.parametrize("policy", sorted(HAND))
def test_small_bundles_agree_with_the_fluid_ages(policy):
    # a bundle's last bit sets its age: bundle ages lag the fluid's by at most the time
    # to make one bundle plus the time to send it
    bundle_bits = 0.03  # 333 bundles fit in 10 bit, with room to spare for rounding
    tol_s = bundle_bits / G_BPS + bundle_bits / R_BPS
    fl = _hand(policy).nodes["p1"]
    bu = _hand(policy, "bundle", bundle_bits).nodes["p1"]
    for name in ("mean_delivery_age_s", "max_delivery_age_s", "final_oldest_age_s"):
        assert getattr(bu, name) == pytest.approx(getattr(fl, name), abs=tol_s), name
    # quantisation: a bundle per contact edge
    assert bu.delivered_bits == pytest.approx(fl.delivered_bits, abs=2 * bundle_bits)


def test_policies_differ_in_ages_not_in_amounts_on_a_random_plan():
    plan, T = synthetic_contact_plan(n_probes=3, n_orbits=6, period_s=1000.0, seed=2)
    kw = dict(capacity_bits=2e6, relay_pairs=False, event_log=False)
    tail = simulate_network(NetworkConfig(drop_policy="drop-tail", **kw), plan, None, T)
    old = simulate_network(NetworkConfig(drop_policy="drop-oldest", **kw), plan, None, T)
    assert tail.dropped_bits > 0
    assert old.dropped_bits == pytest.approx(tail.dropped_bits, rel=1e-12)
    for q in ("p1", "p2", "p3"):
        a, b = tail.nodes[q], old.nodes[q]
        assert b.delivered_bits == pytest.approx(a.delivered_bits, rel=1e-12)
        if a.dropped_bits > 0:
            # drop-oldest discards the head of the backlog: what it delivers is younger
            assert b.mean_delivery_age_s < a.mean_delivery_age_s - 1.0
        # a bit's age lies within the run
        assert 0.0 <= b.mean_delivery_age_s <= b.max_delivery_age_s <= T


@pytest.mark.parametrize("policy", sorted(DROP_POLICIES))
@pytest.mark.parametrize("n_orbits", [1, pytest.param(3, marks=pytest.mark.slow)])
def test_bundle_ages_follow_the_fluid_on_a_random_plan(policy, n_orbits):
    # several contacts, an Earth link with gaps (so the orbiter queues hold data), light
    # time: the per-hop ages of probes and orbiter agree to a few bundle times (one orbit
    # stays fast for mutation testing, three run in CI)
    plan, T = synthetic_contact_plan(n_probes=2, n_orbits=n_orbits, period_s=400.0, seed=7)
    bundle_bits = 200.0  # 20 kbit/s: one bundle every 10 ms
    kw = dict(
        capacity_bits=1.5e6, bundle_bits=bundle_bits, drop_policy=policy, relay_pairs=False,
        earth_availability=np.array([[0.2 * T, 0.5 * T], [0.7 * T, 0.95 * T]]),
        earth_rate_bps=50e3, event_log=False,
    )  # fmt: skip
    owlt = dict.fromkeys(plan, 0.01)
    fl = simulate_network(NetworkConfig(**kw), plan, owlt, T)
    bu = simulate_network(NetworkConfig(fidelity="bundle", **kw), plan, owlt, T)
    n_contacts = max(len(w) for w in plan.values()) + 2
    tol_s = n_contacts * bundle_bits / 20e3 + 0.02
    for node in ("p1", "p2", "relay"):
        f, b = fl.nodes[node], bu.nodes[node]
        assert b.mean_delivery_age_s == pytest.approx(f.mean_delivery_age_s, abs=tol_s), node
        assert b.max_delivery_age_s == pytest.approx(f.max_delivery_age_s, abs=tol_s), node


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(0.0, 0.85), min_size=0, max_size=10),
    st.one_of(st.just(math.inf), st.floats(5.0, 500.0)),
    st.sampled_from([0.0, 0.3]),
)
def test_little_law_for_a_drained_drop_tail_buffer(edges, cap_bits, owlt_s):
    # Little's law, independent of the age tracking: a buffer that is empty at the end
    # and loses only refused arrivals (drop-tail) holds, integrated over the run, exactly
    # the sum of the times its delivered bits spent in it: mean level x T = mean age x
    # delivered. The last window [0.9 T, T] at 20 g drains any backlog.
    T, g = 100.0, 1.0
    e = np.sort(np.asarray(edges) * T)
    w = e[: len(e) // 2 * 2].reshape(-1, 2)
    w = np.vstack([w[w[:, 1] > w[:, 0]], [[0.9 * T, T]]])
    cfg = NetworkConfig(
        data_rate_bps=g, send_rate_bps=20 * g, capacity_bits=cap_bits, relay_pairs=False,
        event_log=False,
    )  # fmt: skip
    res = simulate_network(cfg, {("relay", "p1"): w}, {("relay", "p1"): owlt_s}, T)
    p = res.nodes["p1"]
    assert p.final_bits <= 1e-9 and math.isnan(p.final_oldest_age_s)
    assert p.mean_bits * T == pytest.approx(p.mean_delivery_age_s * p.delivered_bits, abs=1e-6)
    assert 0.0 <= p.mean_delivery_age_s <= p.max_delivery_age_s <= T


def _busy_queue():
    q = deque(Bundle("p1", "earth", 1.0, float(k)) for k in range(3))
    return q


def test_drop_oldest_never_evicts_the_bundle_on_the_link():
    admit = DROP_POLICIES["drop-oldest"].admit
    q = _busy_queue()
    ok, evicted = admit(q, 3.0, 3.0, 1.0, 1)  # full; the head (made at 0 s) is on the link
    assert ok and [b.created_s for b in evicted] == [1.0]
    assert [b.created_s for b in q] == [0.0, 2.0]
    q = _busy_queue()
    ok, evicted = admit(q, 3.0, 3.0, 1.0, 0)  # idle queue: the oldest goes
    assert ok and [b.created_s for b in evicted] == [0.0]
    q = _busy_queue()
    ok, evicted = admit(q, 3.0, 3.0, 2.5, 1)  # cannot fit beside the head: arrival lost
    assert not ok and evicted == [] and len(q) == 3


def test_saturated_downlink_with_a_tiny_orbiter_store_delivers_its_capacity():
    # a saturated probe uplinks at 3 kbit/s all the time; the orbiter store holds three
    # 100-bit bundles; Earth is in view on [20, 120] s at 1 kbit/s. The downlink is busy
    # for the whole window whatever the policy: 1 kbit/s x 100 s, to within one bundle
    # (drop-oldest used to evict the bundle on the link at each arrival: 0 delivered).
    bundle_bits = 100.0
    for policy in ("drop-oldest", "drop-tail"):
        cfg = NetworkConfig(
            fidelity="bundle", data_rate_bps=math.inf, send_rate_bps=3e3,
            bundle_bits=bundle_bits, earth_rate_bps=1e3,
            earth_availability=np.array([[20.0, 120.0]]), orbiter_capacity_bits=3 * bundle_bits,
            drop_policy=policy, relay_pairs=False,
        )  # fmt: skip
        res = simulate_network(cfg, {("relay", "p1"): np.array([[0.0, 200.0]])}, None, 200.0)
        assert res.balance_error_bits == 0.0
        assert res.delivered_by_dest["earth"] == pytest.approx(1e3 * 100.0, abs=bundle_bits), policy


def test_admit_rules_by_hand():
    # the registry rules called directly (BundleBuffer only asks when a bundle does not
    # fit, but the rule itself answers for any state): an exact fit is taken whole
    tail, oldest = DROP_POLICIES["drop-tail"].admit, DROP_POLICIES["drop-oldest"].admit
    assert tail(_busy_queue(), 2.0, 3.0, 1.0, 1) == (True, [])
    assert tail(_busy_queue(), 2.5, 3.0, 1.0, 1) == (False, [])
    q = _busy_queue()
    assert oldest(q, 2.0, 3.0, 1.0, 1) == (True, []) and len(q) == 3
    # beside the bundle on the link (1 bit) a 2-bit arrival fits exactly: the two
    # queued bundles go, oldest first
    q = _busy_queue()
    ok, evicted = oldest(q, 3.0, 3.0, 2.0, 1)
    assert ok and [b.created_s for b in evicted] == [1.0, 2.0]
    assert [b.created_s for b in q] == [0.0]
    # five 1-bit bundles, full at 5 bit, idle queue: a 3-bit arrival evicts three
    q = deque(Bundle("p1", "earth", 1.0, float(k)) for k in range(5))
    ok, evicted = oldest(q, 5.0, 5.0, 3.0, 0)
    assert ok and [b.created_s for b in evicted] == [0.0, 1.0, 2.0]
    assert [b.created_s for b in q] == [3.0, 4.0]


def test_head_on_link_at_any_positive_rate():
    from relaysim.network.bundle import BundleBuffer

    buf = BundleBuffer("p1", "p1", "earth", 10.0)
    assert not buf.head_on_link()
    buf.accept(Bundle("p1", "earth", 1.0, 0.0))
    assert not buf.head_on_link()  # not served
    buf.set_service(0.25)  # a slow link is still a link
    assert buf.head_on_link()
    buf.set_service(0.0)
    assert not buf.head_on_link()


def test_fifo_ages_truncation_by_hand():
    from relaysim.network.ages import FifoAges

    # bits 0..10 arrive at 1 bit/s over [0, 10], bits 10..30 at 2 bit/s over [10, 20]
    a = FifoAges()
    a.arrive(0.0, 10.0, 0.0, 10.0)
    a.arrive(10.0, 20.0, 10.0, 30.0)
    # refused after the fact down to index 20: bit 20 arrived at 15 s, the rest is gone
    a.truncate(20.0)
    # then bits 20..25 arrive at 1 bit/s over [20, 25]
    a.arrive(20.0, 25.0, 20.0, 25.0)
    assert a.oldest_age_s(30.0, 5.0) == pytest.approx(25.0)  # arrived at 5 s
    assert a.oldest_age_s(30.0, 15.0) == pytest.approx(30.0 - 12.5)
    assert a.oldest_age_s(30.0, 22.0) == pytest.approx(8.0)
    assert math.isnan(a.oldest_age_s(30.0, 25.0))  # all gone
    # truncating at a segment's first index removes the segment
    b = FifoAges()
    b.arrive(0.0, 10.0, 0.0, 10.0)
    b.arrive(10.0, 20.0, 10.0, 30.0)
    b.truncate(10.0)
    b.arrive(30.0, 40.0, 10.0, 20.0)
    assert b.oldest_age_s(50.0, 15.0) == pytest.approx(15.0)  # arrived at 35 s
    # a whole later segment refused: a head overshooting the arrivals (float rounding) is
    # aged from the last admitted bit (10 s), not from the refused ones (20 s)
    d = FifoAges()
    d.arrive(0.0, 10.0, 0.0, 10.0)
    d.arrive(20.0, 30.0, 10.0, 20.0)
    d.truncate(10.0)
    assert d.depart(30.0, 31.0, 10.0, 10.5) == (pytest.approx(20.5), pytest.approx(21.0))
    # the head leaving: bits 0..10 (made over [0, 10]) sent over [5, 10], age 5 -> 0 s
    c = FifoAges()
    c.arrive(0.0, 10.0, 0.0, 10.0)
    mean, largest = c.depart(5.0, 10.0, 0.0, 10.0)
    assert (mean, largest) == (pytest.approx(2.5), pytest.approx(5.0))


def test_bundle_buffer_accept_by_hand():
    from relaysim.network.bundle import BundleBuffer

    def bun(bits, t):
        return Bundle("p1", "p9", bits, t)

    # room left: taken, nothing lost, entered now (its record otherwise unchanged)
    buf = BundleBuffer("o:p9", "o", "p9", 4.0, "drop-oldest")
    assert buf.accept(bun(1.0, 0.0), 5.0) == []
    (b,) = buf.queue
    assert (b.src, b.dst, b.bits, b.created_s, b.entered_s) == ("p1", "p9", 1.0, 0.0, 5.0)
    assert buf.accept(bun(3.0, 1.0), 6.0) == []  # an exact fit
    assert (buf.level_bits, buf.accepted_bits, buf.dropped_bits) == (4.0, 4.0, 0.0)
    # the head half-sent, then its contact ends (not on the link): drop-oldest may evict
    buf.set_service(1.0)
    buf.advance_to(0.5)
    assert buf.head_remaining_bits == pytest.approx(0.5)
    buf.set_service(0.0)
    lost = buf.accept(bun(1.0, 2.0), 7.0)
    assert [x.created_s for x in lost] == [0.0]
    # the new head (3 bit) starts whole
    assert [x.bits for x in buf.queue] == [3.0, 1.0] and buf.head_remaining_bits == 3.0
    assert (buf.level_bits, buf.dropped_bits) == (4.0, 1.0)
    # an arrival that needs every bundle gone: the queue empties, then holds it alone
    lost = buf.accept(bun(4.0, 3.0), 8.0)
    assert [x.created_s for x in lost] == [1.0, 2.0]
    assert [x.bits for x in buf.queue] == [4.0] and buf.head_remaining_bits == 4.0
    # larger than the whole store, into an empty one: lost itself, whatever the policy
    for pol in ("drop-tail", "drop-oldest"):
        small = BundleBuffer("p1", "p1", "earth", 1.0, pol)
        (x,) = small.accept(bun(2.0, 0.0))
        assert x.bits == 2.0 and not small.queue and small.dropped_bits == 2.0
    # the default policy is drop-tail: a full store refuses the arrival
    tail = BundleBuffer("p1", "p1", "earth", 1.0)
    tail.accept(bun(1.0, 0.0))
    assert [x.created_s for x in tail.accept(bun(1.0, 1.0))] == [1.0]


def _arrival_time_s(segments, p_bits):
    """Reference: the arrival time of bit p_bits of arrivals given as (t0, t1, a0, a1)
    pieces (bits a0..a1 linearly over [t0, t1]), p strictly inside one piece."""
    for t0, t1, a0, a1 in segments:
        if a0 < p_bits < a1:
            return t0 + (p_bits - a0) / (a1 - a0) * (t1 - t0)
    raise AssertionError(p_bits)


@pytest.mark.parametrize(
    "segments",
    [
        # all at once: bits 0..10 at 5 s, then 10..20 over [5, 15]
        [(5.0, 5.0, 0.0, 10.0), (5.0, 15.0, 10.0, 20.0)],
        # rates 1 then 4 bit/s (equal products bits x seconds: 10 x 10 = 20 x 5)
        [(0.0, 10.0, 0.0, 10.0), (10.0, 15.0, 10.0, 30.0)],
        # rates 1 then 1/3 bit/s (equal (a0 + a1) / duration: 10 / 10 = 30 / 30)
        [(0.0, 10.0, 0.0, 10.0), (10.0, 40.0, 10.0, 20.0)],
        # rates 1 then 3 bit/s (equal bits / (t0 + t1): 10 / 10 = 30 / 30)
        [(0.0, 10.0, 0.0, 10.0), (10.0, 20.0, 10.0, 40.0)],
        # one rate, 10 bit/s, with gaps in time (the index runs ahead of the clock)
        [(0.0, 10.0, 0.0, 100.0), (50.0, 60.0, 100.0, 200.0), (100.0, 110.0, 200.0, 300.0)],
        # one rate without gaps: the pieces merge, the arrival times stay
        [(0.0, 10.0, 0.0, 20.0), (10.0, 20.0, 20.0, 40.0), (20.0, 25.0, 40.0, 50.0)],
    ],
)
def test_fifo_ages_of_piecewise_arrivals_against_the_arrival_curve(segments):
    from relaysim.network.ages import FifoAges

    a = FifoAges()
    for seg in segments:
        a.arrive(*seg)
    t_s = 200.0
    for _t0, _t1, a0, a1 in segments:  # heads in increasing index (reading pops the past)
        for f in (0.25, 0.5, 0.75):
            p = a0 + f * (a1 - a0)
            want = t_s - _arrival_time_s(segments, p)
            assert a.oldest_age_s(t_s, p) == pytest.approx(want, abs=1e-9), (p, segments)


def test_fifo_ages_of_a_head_past_the_arrivals():
    from relaysim.network.ages import FifoAges

    # an interval with no arrival (a1 = a0) adds no segment: a head overshooting the
    # arrivals (float rounding) is aged from the last bit that arrived (10 s)
    a = FifoAges()
    a.arrive(0.0, 10.0, 0.0, 10.0)
    a.arrive(10.0, 20.0, 10.0, 10.0)
    assert a.depart(30.0, 31.0, 10.0, 10.5) == (pytest.approx(20.5), pytest.approx(21.0))
    # ... also once that segment has left: bits 0..10 sent over [5, 10] (ages 5 -> 0 s),
    # then 0.5 bit more over [10, 11]: ages 0 -> 1 s from the last bit's arrival
    b = FifoAges()
    b.arrive(0.0, 10.0, 0.0, 10.0)
    assert b.depart(5.0, 10.0, 0.0, 10.0) == (pytest.approx(2.5), pytest.approx(5.0))
    assert b.depart(10.0, 11.0, 10.0, 10.5) == (pytest.approx(0.5), pytest.approx(1.0))
    assert b.depart(12.0, 12.0, 10.5, 10.6) == (pytest.approx(2.0), pytest.approx(2.0))  # at once
    # nothing arrived yet: the start of the run (0 s) is the reference
    c = FifoAges()
    assert c.depart(5.0, 6.0, 0.0, 1.0) == (pytest.approx(5.5), pytest.approx(6.0))
    # arrivals all at once at 5 s leave over [6, 7]: ages 1 -> 2 s
    d = FifoAges()
    d.arrive(5.0, 5.0, 0.0, 10.0)
    assert d.depart(6.0, 7.0, 0.0, 10.0) == (pytest.approx(1.5), pytest.approx(2.0))
    # a head that did not move: no age
    assert all(math.isnan(x) for x in d.depart(7.0, 8.0, 10.0, 10.0))


def test_drop_oldest_at_a_served_buffer_keeps_only_the_head():
    # the queue is served: only its head is on the link; a full store evicts the oldest
    # of the others (the second bundle), not the third
    from relaysim.network.bundle import BundleBuffer

    buf = BundleBuffer("p1", "p1", "earth", 3.0, "drop-oldest")
    for k in range(3):
        assert buf.accept(Bundle("p1", "earth", 1.0, float(k))) == []
    buf.set_service(1.0)
    lost = buf.accept(Bundle("p1", "earth", 1.0, 3.0))
    assert [b.created_s for b in lost] == [1.0]
    assert [b.created_s for b in buf.queue] == [0.0, 2.0, 3.0]
    assert (buf.level_bits, buf.dropped_bits, buf.accepted_bits) == (3.0, 1.0, 4.0)
