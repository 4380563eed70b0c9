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
def test_bundle_ages_follow_the_fluid_on_a_random_plan(policy):
    # several contacts, an Earth link with gaps (so the orbiter queues hold data), light
    # time: the per-hop ages of probes and orbiter agree to a few bundle times
    plan, T = synthetic_contact_plan(n_probes=2, n_orbits=3, period_s=400.0, seed=7)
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
