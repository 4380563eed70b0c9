"""Seed 003 §4 relay: min-plus vs SimPy fluid vs CGR vs brute force; the min(p) bound."""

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
