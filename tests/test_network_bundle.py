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


# the 30-seed checks run in CI (slow); three seeds of each stay fast (mutation testing)
FAST_SEEDS = SEEDS[:3]


@pytest.mark.parametrize(
    "owlt_s, seeds",
    [
        (0.0, FAST_SEEDS),
        pytest.param(0.0, SEEDS, marks=pytest.mark.slow),
        pytest.param(0.7, SEEDS, marks=pytest.mark.slow),
    ],
)
def test_bundle_agrees_with_fluid_within_the_derived_bound(owlt_s, seeds):
    tol = 1e-6  # bits: float accumulation over ~1e4 events
    worst = 0.0
    for seed in seeds:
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
    assert worst > BUNDLE or seeds is FAST_SEEDS


@pytest.mark.parametrize("seeds", [FAST_SEEDS, pytest.param(SEEDS, marks=pytest.mark.slow)])
def test_bundle_with_finite_buffers_within_bundles_per_fill(seeds):
    # A finite store C adds, per episode where the fluid store fills (at most one per gap
    # between windows, K + 1 for K windows, as r > g empties it in a window), a
    # resynchronisation at "full" where the two differ by what the bundle model counts:
    # it admits only whole bundles and counts its half-sent head whole, so it can hold
    # up to 2 B less work (-> up to 2 B more dropped); and it receives the bundle being
    # made at a window start after room appeared, bits the full fluid store dropped
    # (-> up to B less dropped). So -B (K + 1) <= D_f - D_b <= 2 B (K + 1) + 2 B.
    cap = 2e6  # 40 bundles; every gap (~1,400 s x 20 kbit/s) overfills it
    lo_seen = hi_seen = 0.0
    for seed in seeds:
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
    # the per-fill term is needed (beyond the 2 B of inf)
    assert hi_seen > 2 * BUNDLE or seeds is FAST_SEEDS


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


def test_bundle_source_makes_bundles_on_time_and_on_demand():
    from relaysim.network.bundle_link import BundleSource

    # 20 bit/s, 50-bit bundles: the n-th is complete at n x 2.5 s
    src = BundleSource("p1", "earth", 20.0, 50.0)
    assert src.next_creation_s() == 2.5
    got = src.settle(7.5)  # the third exactly at 7.5 s is due
    assert [(b.created_s, b.entered_s, b.bits) for b in got] == [(2.5, 2.5, 50.0),
                                                                 (5.0, 5.0, 50.0),
                                                                 (7.5, 7.5, 50.0)]  # fmt: skip
    assert src.count == 3 and src.next_creation_s() == 10.0 and src.settle(9.9) == []
    # a saturated source makes bundles only on demand, each made at the time asked
    sat = BundleSource("p2", "p1", math.inf, 50.0)
    assert sat.next_creation_s() == math.inf and sat.settle(1e9) == []
    made = [sat.make(t) for t in (1.0, 1.0, 4.0)]
    assert sat.count == 3
    for b, t in zip(made, (1.0, 1.0, 4.0), strict=True):
        assert (b.src, b.dst, b.bits, b.created_s) == ("p2", "p1", 50.0, t)
        assert b.entered_s == t or math.isnan(b.entered_s)  # NaN: its creation time
    assert BundleSource("p3", "earth", 0.0, 50.0).next_creation_s() == math.inf
    with pytest.raises(ValueError, match="bundle_bits"):
        BundleSource("p1", "earth", 20.0, 0.0)


def _one_probe_bundles(window, T, **kw):
    kw = {**dict(fidelity="bundle", data_rate_bps=1.0, bundle_bits=1.0, send_rate_bps=10.0,
                 earth_rate_bps=10.0, relay_pairs=False), **kw}  # fmt: skip
    return simulate_network(NetworkConfig(**kw), {("relay", "p1"): np.array([window])}, None, T)


def test_bundle_latency_with_an_earth_light_time_by_hand():
    # 1-bit bundles made each second; in [0.5, 9.5] each leaves at once: 0.1 s to the
    # relay, 0.1 s to Earth, 0.5 s of light time: 0.7 s from creation to Earth, for the
    # 9 made at 1 .. 9 s; the 11 made later (the last at 20 s) stay on the probe
    res = _one_probe_bundles([0.5, 9.5], 20.0, earth_owlt_s=0.5)
    lat = res.nodes["p1"].latency
    assert lat.n == 9
    for v in (lat.mean_s, lat.p50_s, lat.p95_s, lat.max_s):
        assert v == pytest.approx(0.7, abs=1e-9)
    assert res.delivered_by_dest["earth"] == 9.0 and res.nodes["p1"].final_bits == 11.0
    assert res.nodes["relay"].latency is None


def test_bundles_on_a_link_slower_than_one_bit_per_second():
    # 0.25 bit/s makes a 1-bit bundle every 4 s; at 0.5 bit/s each takes 2 s to send,
    # then 0.1 s to Earth: latency 2.1 s for the 24 made before the end (the 25th at 100 s)
    res = _one_probe_bundles([0.0, 100.0], 100.0, data_rate_bps=0.25, send_rate_bps=0.5)
    lat = res.nodes["p1"].latency
    assert lat.n == 24 and lat.max_s == pytest.approx(2.1) and lat.mean_s == pytest.approx(2.1)
    assert res.delivered_by_dest["earth"] == 24.0


def test_bundle_events_do_not_grow_with_bundles_made_out_of_contact():
    # 1000 bundles made before the only contact (0.45 s at 10 bit/s: 4 of them sent, the
    # 5th cut off); 1002 made by the end: the engine wakes at contact edges and for the
    # bundles it moves, not for each one made
    res = _one_probe_bundles([1000.55, 1001.0], 1002.0)
    assert res.delivered_by_dest["earth"] == 4.0 and res.nodes["p1"].final_bits == 998.0
    assert res.event_count < 60


def test_a_saturated_bundle_source_makes_bundles_only_when_served():
    # saturated, 1-bit bundles at 0.5 bit/s in [10, 19]: a bundle is made when the link
    # can take it, at 10, 12, 14, 16 (each sent in 2 s, age 2 s on leaving) and 18 (cut
    # off at 19, still held); nothing is made out of contact
    res = _one_probe_bundles([10.0, 19.0], 30.0, data_rate_bps=math.inf, send_rate_bps=0.5,
                             earth_rate_bps=1e6)  # fmt: skip
    p = res.nodes["p1"]
    assert (p.generated_bits, p.delivered_bits, p.final_bits) == (5.0, 4.0, 1.0)
    assert p.mean_delivery_age_s == pytest.approx(2.0) and p.max_delivery_age_s == 2.0
    assert res.delivered_by_dest["earth"] == 4.0
    assert p.final_oldest_age_s == pytest.approx(12.0)  # made at 18 s


def test_bundle_event_log_by_hand():
    # 1-bit bundles made each second, sent at 10 bit/s in [0.5, 3.5]: bundle k leaves
    # the probe over [k, k + 0.1] (its store then empty) and the relay (Earth 100 kbit/s)
    # 10 us later; no other event
    res = _one_probe_bundles([0.5, 3.5], 4.0, earth_rate_bps=1e5)
    log = [(e.t_s, e.kind, e.subject) for e in res.events]
    want = [(0.5, "contact-start", "p1->relay")]
    for k in (1, 2, 3):
        want += [(k + 0.1, "buffer-empty", "p1"), (k + 0.1 + 1e-5, "buffer-empty", "relay:earth")]
    want.append((3.5, "contact-end", "p1->relay"))
    assert [(k, s) for _t, k, s in log] == [(k, s) for _t, k, s in want]
    assert [t for t, _k, _s in log] == pytest.approx([t for t, _k, _s in want], abs=1e-9)


def test_bundles_smaller_than_the_completion_tolerance():
    # bundles of 1e-7 bit (below the 1e-6 bit completion snap) made while out of contact
    # wait for the link like any other; against the fluid model, within two bundles
    kw = dict(data_rate_bps=1e-6, send_rate_bps=1e-5, bundle_bits=1e-7, relay_pairs=False)
    w = {("relay", "p1"): np.array([[5.0, 10.0]])}
    fl = simulate_network(NetworkConfig(**kw), w, None, 20.0)
    bu = simulate_network(NetworkConfig(fidelity="bundle", **kw), w, None, 20.0)
    assert bu.nodes["p1"].delivered_bits == pytest.approx(fl.nodes["p1"].delivered_bits,
                                                          abs=2e-7)  # fmt: skip
    assert fl.nodes["p1"].delivered_bits == pytest.approx(1e-5, rel=1e-9)  # all made by 10 s
    assert abs(bu.balance_error_bits) <= 1e-18


def test_bundle_link_defaults_and_light_time():
    from relaysim.network.bundle import Bundle
    from relaysim.network.bundle_link import BundleLink

    b = Bundle("p1", "earth", 2.0, 0.0)
    link = BundleLink("p1", "relay", 10.0)  # no light time, always up
    assert (link.owlt_s, link.windows, link.up, link.name) == (0.0, None, True, "p1->relay")
    link.send(b, 3.0)
    assert (link.departed_bits, link.in_flight_bits, link.next_arrival_s()) == (2.0, 2.0, 3.0)
    assert link.settle(3.0) == [b] and link.arrived_bits == 2.0 and link.in_flight_bits == 0.0
    slow = BundleLink("p1", "relay", 10.0, 0.5, np.array([[0.0, 9.0]]))
    assert not slow.up
    slow.send(b, 3.0)
    assert slow.next_arrival_s() == 3.5 and slow.settle(3.4) == [] and slow.in_flight_bits == 2.0
    assert slow.settle(3.5) == [b] and slow.next_arrival_s() == math.inf


def test_every_result_field_of_a_bundle_hand_plan():
    # 2-bit bundles made every 2 s (1 bit/s); uplink 5 bit/s (0.4 s a bundle) in [5, 11]
    # with 0.25 s light time; Earth 2 bit/s (1 s a bundle) in [8, 14], 0.5 s light time;
    # run 14 s. By hand:
    # p1: b2, b4 wait; sent over [5, 5.4], [5.4, 5.8]; b6, b8, b10 leave at once (0.4 s);
    #   b12 and b14 (made at the end) stay. Ages on leaving 3.4, 1.8, 0.4 x 3 s.
    # relay: receives at 5.65, 6.05, 6.65, 8.65, 10.65; sends one per second from 8:
    #   done at 9, 10, 11, 12, 13 (ages 3.35, 3.95, 4.35, 3.35, 2.35 s); at Earth 0.5 s
    #   later: latencies 7.5, 6.5, 5.5, 4.5, 3.5 s.
    w = {("relay", "p1"): np.array([[5.0, 11.0]])}
    cfg = NetworkConfig(fidelity="bundle", data_rate_bps=1.0, bundle_bits=2.0, send_rate_bps=5.0,
                        earth_rate_bps=2.0, earth_owlt_s=0.5, relay_pairs=False,
                        earth_availability=np.array([[8.0, 14.0]]))  # fmt: skip
    T = 14.0
    res = simulate_network(cfg, w, {("relay", "p1"): 0.25}, T)
    assert (res.status, res.fidelity, res.generated_bits, res.delivered_bits) == (
        "ok", "bundle", 14.0, 10.0
    )  # fmt: skip
    assert (res.held_bits, res.in_flight_bits, res.dropped_bits, res.balance_error_bits) == (
        4.0, 0.0, 0.0, 0.0
    )  # fmt: skip
    p = res.nodes["p1"]
    assert (p.generated_bits, p.delivered_bits, p.final_bits, p.peak_bits) == (14, 10, 4, 4)
    assert p.mean_bits == pytest.approx(16.8 / T)
    assert p.mean_delivery_age_s == pytest.approx(6.4 / 5) and p.max_delivery_age_s == (
        pytest.approx(3.4)
    )  # fmt: skip
    assert p.final_oldest_age_s == pytest.approx(2.0)
    lat = p.latency
    assert (lat.n, lat.mean_s, lat.p50_s, lat.max_s) == (
        5, pytest.approx(5.5), pytest.approx(5.5), pytest.approx(7.5)
    )  # fmt: skip
    assert lat.p95_s == pytest.approx(7.3)
    o = res.nodes["relay"]
    assert (o.generated_bits, o.delivered_bits, o.final_bits, o.peak_bits) == (10, 10, 0, 8)
    assert o.mean_bits == pytest.approx(34.7 / T) and o.latency is None
    assert o.mean_delivery_age_s == pytest.approx(17.35 / 5)
    assert o.max_delivery_age_s == pytest.approx(4.35) and math.isnan(o.final_oldest_age_s)
    assert res.nodes["earth"].received_end_to_end_bits == 10.0
    steps = [(0, 0), (5.65, 2), (6.05, 4), (6.65, 6), (8.65, 8), (9, 6), (10, 4), (10.65, 6),
             (11, 4), (12, 2), (13, 0)]  # fmt: skip
    s = res.timeseries["relay"]
    for t, level in steps:  # a step function: the level just after each change
        assert np.interp(t + 1e-9, s[:, 0], s[:, 1]) == pytest.approx(level, abs=1e-6), t
    s = res.timeseries["p1"]
    for t, level in [(2, 2), (4, 4), (5.4, 2), (5.8, 0), (6, 2), (6.4, 0), (12, 2), (14, 4)]:
        assert np.interp(t + 1e-9 if t < T else T, s[:, 0], s[:, 1]) == pytest.approx(
            level, abs=1e-6
        ), t
    log = [(round(e.t_s, 9), e.kind, e.subject) for e in res.events]
    assert log == [(5.0, "contact-start", "p1->relay"), (5.8, "buffer-empty", "p1"),
                   (6.4, "buffer-empty", "p1"), (8.0, "contact-start", "relay->earth"),
                   (8.4, "buffer-empty", "p1"), (10.4, "buffer-empty", "p1"),
                   (11.0, "contact-end", "p1->relay"),
                   (13.0, "buffer-empty", "relay:earth")]  # fmt: skip


def test_bundle_buffer_names_an_unknown_drop_policy():
    from relaysim.network.bundle import BundleBuffer
    from relaysim.physics.registry import UnknownNameError

    with pytest.raises(UnknownNameError) as err:
        BundleBuffer("p1", "p1", "earth", 10.0, "drop-newest")
    assert str(err.value) == "unknown drop policy 'drop-newest'; valid: drop-oldest, drop-tail"
    assert err.value.what == "drop policy"


def test_bundles_due_at_a_clock_a_rounding_short_are_settled():
    # SimPy's clock and a due time computed another way (n x bits / rate, t_send + owlt)
    # may differ in their last bits: a clock one ulp short of the due time settles it
    from relaysim.network.bundle import Bundle
    from relaysim.network.bundle_link import BundleLink, BundleSource

    src = BundleSource("p1", "earth", 1e-3, 1.0)  # the n-th bundle at n x 1000 s
    due = 1001 * 1.0 / 1e-3
    got = src.settle(np.nextafter(due, 0.0))
    assert len(got) == 1001 and got[-1].created_s == due
    link = BundleLink("p1", "relay", 10.0, owlt_s=0.3)
    link.send(Bundle("p1", "earth", 1.0, 0.0), 1e5)
    assert link.settle(np.nextafter(1e5 + 0.3, 0.0)) != [] and link.in_flight_bits == 0.0


# --- the engine's timers and level records (issue 17) -----------------------------------


def test_bundle_timers_by_hand():
    # 10-bit bundles made at 1 bit/s (at 10, 20, ...), sent at 2 bit/s in [15, 37] (5 s
    # each), 3 s light time to the relay, 1 s there (10 bit/s to Earth) and 10 s to Earth.
    # b1: queued 10, sent 15..20, relay 23..24, Earth at 34 (latency 24); b2: 20..25,
    # 28..29, 39 (19); b3: 30..35, 38..39, 49 (19). SimPy events: the contact process
    # (start, 2 edges, end), one timer per bundle move (made at 20 and 30 while served;
    # sent; arrived at the relay; sent on; arrived at Earth: 3 x 4 + 2), the source's
    # timer for 40 made stale by the contact end, and the end of the run: 4 + 14 + 1 + 1.
    # A timer already set for the right time is not set again, so none fires for nothing
    # else (at 37 the bundles in flight on both hops keep theirs).
    cfg = NetworkConfig(fidelity="bundle", bundle_bits=10.0, data_rate_bps=1.0,
                        send_rate_bps=2.0, earth_rate_bps=10.0, earth_owlt_s=10.0,
                        relay_pairs=False)  # fmt: skip
    w = {("relay", "p1"): np.array([[15.0, 37.0]])}
    res = simulate_network(cfg, w, {("relay", "p1"): 3.0}, 50.0)
    lat = res.nodes["p1"].latency
    assert (lat.n, lat.max_s, lat.p50_s) == (3, pytest.approx(24.0), pytest.approx(19.0))
    assert [(e.t_s, e.kind, e.subject) for e in res.events] == [
        (15.0, "contact-start", "p1->relay"), (24.0, "buffer-empty", "relay:earth"),
        (25.0, "buffer-empty", "p1"), (29.0, "buffer-empty", "relay:earth"),
        (35.0, "buffer-empty", "p1"), (37.0, "contact-end", "p1->relay"),
        (39.0, "buffer-empty", "relay:earth")]  # fmt: skip
    assert res.delivered_bits == 30.0 and res.nodes["p1"].final_bits == 20.0
    assert res.event_count == 20


def test_bundle_levels_of_a_probe_out_of_contact():
    # p2 makes a 10-bit bundle every 5 s and sees the relay only from 15; meanwhile the
    # saturated p1 keeps the relay busy in [0, 10] (a bundle each 2 s). p2's bundles made
    # while it waits enter its store at their creation times: its level is a staircase,
    # whatever the other nodes do, and every series runs forward in time.
    w = {("relay", "p1"): np.array([[0.0, 10.0]]), ("relay", "p2"): np.array([[15.0, 16.0]])}
    cfg = NetworkConfig(fidelity="bundle", bundle_bits=10.0,
                        data_rate_bps={"p1": math.inf, "p2": 2.0}, send_rate_bps=5.0,
                        earth_rate_bps=10.0, relay_pairs=False)  # fmt: skip
    res = simulate_network(cfg, w, None, 16.0)
    np.testing.assert_array_equal(res.timeseries["p2"], [[0, 0], [5, 0], [5, 10], [10, 10],
                                                         [10, 20], [15, 20], [15, 30],
                                                         [16, 30]])  # fmt: skip
    for node, s in res.timeseries.items():
        assert np.all(np.diff(s[:, 0]) >= 0), node
    assert res.nodes["p1"].delivered_bits == 50.0  # made at 0, 2, 4, 6, 8; sent by 10
