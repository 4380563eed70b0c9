"""Bundle fidelity: agreement with fluid within one bundle, conservation, drop policies."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relaysim.network import NetworkConfig, simulate_network
from relaysim.network.contacts import synthetic_contact_plan

BUNDLE = 5e4  # bits; 20 kbit/s -> a bundle every 2.5 s


@pytest.fixture(scope="module")
def plan():
    return synthetic_contact_plan(n_probes=3, n_orbits=4, period_s=2000.0, seed=5)


@pytest.mark.parametrize("cap", [math.inf, 2e6])
def test_bundle_agrees_with_fluid_within_one_bundle(plan, cap):
    w, T = plan
    kw = dict(relay_pairs=False, capacity_bits=cap, bundle_bits=BUNDLE, event_log=False)
    fl = simulate_network(NetworkConfig(**kw), w, None, T)
    bu = simulate_network(NetworkConfig(fidelity="bundle", **kw), w, None, T)
    for q in ("p1", "p2", "p3"):
        f, b = fl.nodes[q], bu.nodes[q]
        assert abs(f.peak_bits - b.peak_bits) <= BUNDLE
        # a full bundle buffer counts its half-sent head whole, so it may lose one more
        # bundle per contact than the fluid: within one bundle only for infinite buffers
        n_contacts = 1 if math.isinf(cap) else len(w[("relay", q)])
        assert abs(f.delivered_bits - b.delivered_bits) <= BUNDLE * n_contacts
        assert abs(f.generated_bits - b.generated_bits) <= BUNDLE
        assert b.latency is not None and b.latency.n == round(b.delivered_bits / BUNDLE)
    # end to end: per probe, its own difference plus one bundle held at the orbiter
    per_probe = sum(
        abs(fl.nodes[q].delivered_bits - bu.nodes[q].delivered_bits)
        for q in fl.rates and ("p1", "p2", "p3")
    )
    assert abs(fl.delivered_bits - bu.delivered_bits) <= per_probe + 3 * BUNDLE
    assert bu.balance_error_bits == 0.0


def test_latency_of_a_single_pass():
    # g = 1 kbit/s, bundles of 1 kbit, one contact [100, 200] at 10 kbit/s, Earth 1 Mbit/s.
    # Bundle k is made at k s; the 100 made by t=100 leave back to back from t=100.
    w = {("relay", "p1"): np.array([[100.0, 200.0]])}
    cfg = NetworkConfig(
        fidelity="bundle", data_rate_bps=1e3, send_rate_bps=1e4, bundle_bits=1e3,
        earth_rate_bps=1e6, relay_pairs=False,
    )  # fmt: skip
    res = simulate_network(cfg, w, None, 250.0)
    lat = res.nodes["p1"].latency
    # first bundle: made at 1 s, sent 100.0..100.1, relayed 100.1..100.101 -> 99.101 s
    assert lat.max_s == pytest.approx(99.101, abs=1e-9)
    assert res.nodes["p1"].peak_bits == pytest.approx(100e3)
    assert res.balance_error_bits == 0.0


def test_drop_policies_differ_per_bundle():
    # capacity 3 bundles, 10 bundles made before the only contact: drop-tail keeps the
    # first 3 (made at 1, 2, 3 s), drop-oldest the last 3 (8, 9, 10 s).
    w = {("relay", "p1"): np.array([[10.5, 10.8]])}
    out = {}
    for pol in ("drop-tail", "drop-oldest"):
        cfg = NetworkConfig(
            fidelity="bundle", data_rate_bps=1.0, send_rate_bps=1e3, bundle_bits=1.0,
            capacity_bits=3.0, drop_policy=pol, earth_rate_bps=1e6, relay_pairs=False,
        )  # fmt: skip
        out[pol] = simulate_network(cfg, w, None, 10.9)
    assert out["drop-tail"].dropped_bits == out["drop-oldest"].dropped_bits == 7.0
    # the oldest bundle kept leaves at 10.5 s, 1 ms on the uplink, 1 us to Earth
    assert out["drop-tail"].nodes["p1"].latency.max_s == pytest.approx(10.501001 - 1.0)
    assert out["drop-oldest"].nodes["p1"].latency.max_s == pytest.approx(10.501001 - 8.0)


@settings(max_examples=25, deadline=None)
@given(
    st.integers(0, 1000),
    st.one_of(st.just(math.inf), st.floats(1e5, 1e6)),
    st.sampled_from(["drop-tail", "drop-oldest"]),
    st.sampled_from([0.0, 0.01, 1.0]),
    st.sampled_from(["independent", "largest-buffer-first"]),
)
def test_bundle_conservation_random(seed, cap, drop, owlt_s, sched):
    w, T = synthetic_contact_plan(n_probes=2, n_orbits=2, period_s=500.0, seed=seed)
    owlt = dict.fromkeys(w, owlt_s)
    cfg = NetworkConfig(
        fidelity="bundle", bundle_bits=BUNDLE, capacity_bits=cap, drop_policy=drop,
        scheduling=sched, relay_pairs=False, event_log=False,
    )  # fmt: skip
    res = simulate_network(cfg, w, owlt, T)
    assert abs(res.balance_error_bits) <= 1e-9 * max(res.generated_bits, 1.0)
    for q in ("p1", "p2"):
        assert res.timeseries[q][:, 1].max() <= cap
