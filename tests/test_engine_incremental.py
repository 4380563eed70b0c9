"""The incremental engine against the full recompute it replaced (issues 10 and 11).

:class:`~relaysim.bench.full_recompute.FullRecomputeEngine` advances, settles and
re-decides every buffer and link at every event; the incremental engine touches only what
an event changes. Both run on the same buffer classes, so on any contact plan and any
choice of policy they must give the same bits, peaks, means, ages and buffer curves, to
rounding: 1e-9 of the bits generated (the bit indices are sums over every event, summed
in another order), 1e-9 relative (and 1 us) on the ages. Bundle mode has no second engine;
it is checked against the fluid elsewhere (test_network_bundle).

The incremental promise itself (cost per event independent of the number of nodes) is a
benchmark ratio (``relaysim bench``); here it is counted, not timed: the buffers an event
touches.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest

from relaysim.bench.full_recompute import FullRecomputeEngine
from relaysim.network.contacts import synthetic_contact_plan
from relaysim.network.engine import NetworkEngine
from relaysim.network.simulate import NetworkConfig, simulate_network


def two_orbiter_plan(n_probes: int, n_orbits: int, seed: int):
    """Two orbiters' synthetic plans over the same probes, at different periods."""
    w1, d1 = synthetic_contact_plan(n_probes, n_orbits, 20_000.0, seed, "o1")
    w2, d2 = synthetic_contact_plan(n_probes, n_orbits, 23_000.0, seed + 1, "o2", 0.2)
    duration = min(d1, d2)
    w = {}
    for k, v in (w1 | w2).items():
        v = v[v[:, 0] < duration].copy()
        v[:, 1] = np.minimum(v[:, 1], duration)
        w[k] = v
    return w, duration


def _variants(probes, duration):
    dest = {p: probes[(k + 1) % len(probes)] for k, p in enumerate(probes)}
    dest[probes[0]] = "earth"
    earth = np.array([[0.1, 0.4], [0.6, 0.9]]) * duration
    base = NetworkConfig(relay_pairs=False, data_rate_bps=5e3, send_rate_bps=4e4)
    return {
        "independent": base,
        "finite, Earth windows and light time": dc.replace(
            base, capacity_bits=2e7, orbiter_capacity_bits=3e7, earth_availability=earth,
            earth_owlt_s=20.0, earth_rate_bps=2e4,
        ),
        "drop-oldest, largest-buffer-first": dc.replace(
            base, capacity_bits=2e7, drop_policy="drop-oldest", scheduling="largest-buffer-first"
        ),
        "round-robin, earliest-delivery": dc.replace(
            base, scheduling="round-robin", routing="earliest-delivery",
            earth_availability=earth,
        ),
        "probe to probe": dc.replace(
            base, destinations=dest, routing="earliest-delivery", orbiter_capacity_bits=1e7
        ),
        "saturated, probe to probe, shared receiver": dc.replace(
            base, destinations=dest, scheduling="largest-buffer-first",
            data_rate_bps=math.inf,
        ),
    }  # fmt: skip


def _close(a: float, b: float, atol: float, rtol: float = 0.0) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= atol + rtol * max(abs(a), abs(b))


def assert_same_results(ours, ref):
    bits = 1e-9 * max(ref.generated_bits, 1.0)  # 1e-9 of the bits generated [bit]
    for name in ("generated_bits", "delivered_bits", "held_bits", "in_flight_bits"):
        assert _close(getattr(ours, name), getattr(ref, name), bits), name
    assert _close(ours.dropped_bits, ref.dropped_bits, bits)
    assert abs(ours.balance_error_bits) <= bits
    for n, r in ref.nodes.items():
        o = ours.nodes[n]
        for f in (
            "generated_bits",
            "delivered_bits",
            "dropped_bits",
            "final_bits",
            "peak_bits",
            "mean_bits",
            "in_flight_bits",
            "received_end_to_end_bits",
        ):
            assert _close(getattr(o, f), getattr(r, f), bits), (n, f)
        for f in ("mean_delivery_age_s", "max_delivery_age_s", "final_oldest_age_s"):
            assert _close(getattr(o, f), getattr(r, f), 1e-6, 1e-9), (n, f)  # fmt: skip
    for n, s in ref.timeseries.items():
        mine = ours.timeseries[n]
        t = np.union1d(s[:, 0], mine[:, 0])
        mid = 0.5 * (t[1:] + t[:-1])  # the curves between breakpoints (no jumps in fluid)
        diff = np.abs(np.interp(mid, *mine.T) - np.interp(mid, *s.T))
        assert diff.max(initial=0.0) <= bits, n


@pytest.mark.parametrize("seed", [3, 11])
def test_the_incremental_engine_gives_the_full_recompute_results(seed):
    w, duration = two_orbiter_plan(8, 40, seed)
    owlt = {k: 1e-3 * (1 + i % 5) for i, k in enumerate(sorted(w))}  # 1-5 ms per pair
    probes = sorted({p for _, p in w})
    for label, cfg in _variants(probes, duration).items():
        ours = simulate_network(cfg, w, owlt, duration)
        ref = simulate_network(cfg, w, owlt, duration, engine=FullRecomputeEngine)
        try:
            assert_same_results(ours, ref)
        except AssertionError as e:
            raise AssertionError(f"{label}: {e}") from e
        # the same events happen: both engines resolve the same contact edges; buffer
        # events may differ by a few that rounding dust makes (a level 1e-9 above zero)
        edges = [sum(e.kind.startswith("contact") for e in r.events) for r in (ours, ref)]
        assert edges[0] == edges[1] > 0, label


def test_the_comparison_sees_a_wrong_result():
    w, duration = two_orbiter_plan(4, 10, 5)
    cfg = NetworkConfig(relay_pairs=False, data_rate_bps=5e3, send_rate_bps=4e4)
    ref = simulate_network(cfg, w, None, duration, engine=FullRecomputeEngine)
    other = simulate_network(dc.replace(cfg, send_rate_bps=3.9e4), w, None, duration)
    with pytest.raises(AssertionError):
        assert_same_results(other, ref)


def test_an_event_touches_only_what_it_changes(monkeypatch):
    # independent receivers: a contact edge touches its probe and the orbiter's queue,
    # a buffer event its buffer and what lies downstream; so the buffers touched per
    # SimPy event do not grow with the number of probes (the full recompute: all of them)
    touches = {"n": 0}
    original = NetworkEngine._touch

    def counting(self, buf, t_s):
        touches["n"] += 1
        original(self, buf, t_s)

    monkeypatch.setattr(NetworkEngine, "_touch", counting)
    per_event = {}
    for n in (6, 48):
        touches["n"] = 0
        w, duration = synthetic_contact_plan(n, 30, seed=2)
        res = simulate_network(NetworkConfig(relay_pairs=False), w, None, duration)
        per_event[n] = touches["n"] / res.event_count
    assert per_event[48] <= 1.25 * per_event[6] and per_event[6] < 6, per_event


def test_the_baseline_is_fluid_only():
    from relaysim.network.engine import EngineSpec

    spec = EngineSpec((), {}, {}, 1.0, None, 0.0, 1.0, fidelity="bundle")
    with pytest.raises(ValueError, match="fluid only"):
        FullRecomputeEngine(spec)
