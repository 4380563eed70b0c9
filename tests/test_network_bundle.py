"""Bundle fidelity: agreement with fluid within one bundle, conservation, drop policies."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relaysim.network import NetworkConfig, simulate_network
from relaysim.network.contacts import synthetic_contact_plan

BUNDLE = 5e4  # bits; 20 kbit/s -> a bundle every 2.5 s
SEEDS = range(30)  # the seeds 1 and 3 (62,292 and 55,884 bit) among them
PROBES = ("p1", "p2", "p3")

# The bundle-vs-fluid bound, from the model (B = one bundle). Let A(t) be a probe's
# arrivals and S(t) the service its windows offer (rate x contact time). A
# work-conserving infinite queue serves W[A](t) = min_{s<=t} A(s) + S(t) - S(s) (Reich),
# which is monotone in A and shifts with it. Two bundle effects per hop:
#   queued: a bundle enters when its last bit is made, so A_f - B < A_b <= A_f, hence
#           W[A_f] - B <= W[A_b] <= W[A_f];
#   half-sent: a bundle counts as delivered when its last bit leaves, so the head may
#           hold up to B of served work not yet counted: W[A_b] - B < D_b <= W[A_b].
# Hence per probe hop 0 <= D_f - D_b < 2 B. The level L = A - D then lies within
# [-B, 2 B] of the fluid level (the workload moves by at most B either way, plus the
# uncounted half of the head), so the peaks too. At the orbiter (one queue for Earth,
# always up) the arrivals are the P probes' deliveries, each short by < 2 B, and its own
# head may be half-sent: 0 <= D_f - D_b < (2 P + 1) B end to end. In flight: a light
# time delays arrivals by the same owlt in both models (a bundle arrives owlt after its
# last bit left, the fluid rate owlt after it changed), so it adds nothing to the bound.
# The generated amounts differ by the bundle being made: 0 <= G_f - G_b < B.


def _pair(w, T, cap, owlt=None, **kw):
    kw = dict(relay_pairs=False, capacity_bits=cap, bundle_bits=BUNDLE, event_log=False, **kw)
    fl = simulate_network(NetworkConfig(**kw), w, owlt, T)
    bu = simulate_network(NetworkConfig(fidelity="bundle", **kw), w, owlt, T)
    return fl, bu


@pytest.mark.parametrize("owlt_s", [0.0, pytest.param(0.7, marks=pytest.mark.slow)])
def test_bundle_agrees_with_fluid_within_the_derived_bound(owlt_s):
    tol = 1e-6  # bits: float accumulation over ~1e4 events
    worst = 0.0
    for seed in SEEDS:
        w, T = synthetic_contact_plan(n_probes=3, n_orbits=4, period_s=2000.0, seed=seed)
        fl, bu = _pair(w, T, math.inf, dict.fromkeys(w, owlt_s))
        for q in PROBES:
            f, b = fl.nodes[q], bu.nodes[q]
            d = f.delivered_bits - b.delivered_bits
            assert -tol <= d < 2 * BUNDLE, (seed, q, d)
            worst = max(worst, d)
            assert -BUNDLE - tol <= b.peak_bits - f.peak_bits <= 2 * BUNDLE + tol, (seed, q)
            assert -tol <= f.generated_bits - b.generated_bits < BUNDLE
            # a latency per bundle that reached Earth: no more than the probe sent
            assert 0 < b.latency.n * BUNDLE <= b.delivered_bits
        assert sum(bu.nodes[q].latency.n for q in PROBES) * BUNDLE == bu.delivered_bits
        e2e = fl.delivered_bits - bu.delivered_bits
        assert -tol <= e2e < (2 * len(PROBES) + 1) * BUNDLE, (seed, e2e)
        assert bu.balance_error_bits == 0.0
    # the bound is not loose by an order of magnitude: some seed uses more than one bundle
    assert worst > BUNDLE


def test_bundle_with_finite_buffers_within_bundles_per_fill():
    # A finite store C adds, per episode where the fluid store fills (at most one per gap
    # between windows, K + 1 for K windows, as r > g empties it in a window), a
    # resynchronisation at "full" where the two differ by what the bundle model counts:
    # it admits only whole bundles and counts its half-sent head whole, so it can hold
    # up to 2 B less work (-> up to 2 B more dropped); and it receives the bundle being
    # made at a window start after room appeared, bits the full fluid store dropped
    # (-> up to B less dropped). So -B (K + 1) <= D_f - D_b <= 2 B (K + 1) + 2 B.
    cap = 2e6  # 40 bundles; every gap (~1,400 s x 20 kbit/s) overfills it
    lo_seen = hi_seen = 0.0
    for seed in SEEDS:
        w, T = synthetic_contact_plan(n_probes=3, n_orbits=4, period_s=2000.0, seed=seed)
        fl, bu = _pair(w, T, cap)
        for q in PROBES:
            f, b = fl.nodes[q], bu.nodes[q]
            n_fill = len(w[("relay", q)]) + 1
            d = f.delivered_bits - b.delivered_bits
            assert -BUNDLE * n_fill <= d <= 2 * BUNDLE * n_fill + 2 * BUNDLE, (seed, q, d)
            lo_seen, hi_seen = min(lo_seen, d), max(hi_seen, d)
            assert f.dropped_bits > 0 and b.dropped_bits > 0
            assert b.peak_bits <= cap and f.peak_bits == pytest.approx(cap)
        assert bu.balance_error_bits == 0.0
    assert hi_seen > 2 * BUNDLE  # the per-fill term is needed (beyond the 2 B of inf)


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
