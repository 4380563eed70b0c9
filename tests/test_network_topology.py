"""Earliest-arrival routing on the networkx contact graph against brute force."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from relaysim.network.topology import earliest_arrival, first_up_s, network_graph


def _windows(draw_list):
    t = np.sort(np.array(draw_list, dtype=float))
    return t[: len(t) // 2 * 2].reshape(-1, 2)


def _brute_force(windows, src, dst, orbiters, owlt, t0=0.0, dt=0.25, t_end=200.0):
    """Scan time on a grid: data reaches an orbiter at the first up instant of src's link
    (+ owlt), then dst at the first up instant of that orbiter's link to dst (+ owlt)."""
    grid = np.arange(t0, t_end, dt)
    best = math.inf
    for o in orbiters:
        up = windows.get((o, src), np.zeros((0, 2)))
        down = windows.get((o, dst), np.zeros((0, 2)))
        t_up = next((t for t in grid if any(a <= t <= b for a, b in up)), math.inf)
        if not math.isfinite(t_up):
            continue
        t_at = t_up + owlt
        t_dn = next((t for t in grid if t >= t_at and any(a <= t <= b for a, b in down)), math.inf)
        best = min(best, t_dn + owlt)
    return best


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.lists(st.integers(0, 190), min_size=2, max_size=8), min_size=4, max_size=4),
    st.sampled_from([0.0, 0.5]),
)
def test_earliest_arrival_matches_brute_force(edge_lists, owlt):
    keys = [("o1", "p1"), ("o1", "p2"), ("o2", "p1"), ("o2", "p2")]
    windows = {k: _windows(v) for k, v in zip(keys, edge_lists, strict=True)}
    windows = {k: w[w[:, 1] > w[:, 0]] for k, w in windows.items()}
    g = network_graph(windows, dict.fromkeys(keys, owlt), duration_s=200.0)
    t, path = earliest_arrival(g, "p1", "p2")
    ref = _brute_force(windows, "p1", "p2", ["o1", "o2"], owlt)
    if math.isinf(ref):
        assert math.isinf(t) or t >= 199.0  # only a grid-edge case could differ
    else:
        assert abs(t - ref) <= 0.25 + 1e-9  # the grid step
        assert path[0] == "p1" and path[-1] == "p2" and path[1] in ("o1", "o2")


def test_graph_nodes_and_edges():
    w = {("relay", "p1"): np.array([[10.0, 20.0]]), ("relay", "p2"): np.array([[30.0, 40.0]])}
    g = network_graph(w, {("relay", "p1"): 0.01, ("relay", "p2"): 0.02}, 1e5, duration_s=100.0)
    assert dict(g.nodes(data="kind")) == {"earth": "sink", "relay": "orbiter", "p1": "probe",
                                          "p2": "probe"}  # fmt: skip
    assert g.number_of_edges() == 5  # p1<->relay, p2<->relay, relay->earth
    t, path = earliest_arrival(g, "p1", "p2", 0.0)
    assert path == ["p1", "relay", "p2"] and t == 30.0 + 0.02
    assert earliest_arrival(g, "p1", "earth", 15.0) == (15.01, ["p1", "relay", "earth"])
    assert first_up_s(np.array([[10.0, 20.0]]), 25.0) == math.inf
