"""Earliest-arrival routing on the networkx contact graph against brute force."""

import math

import numpy as np
import pytest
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


def test_graph_edge_attributes_and_earth_windows():
    # every probe<->orbiter edge carries the pair's windows (as floats), the link rate and
    # the pair's light time (0 when not given); orbiter->earth the Earth link's
    w = {("o1", "p1"): [[10, 20]], ("o1", "p2"): [[30, 40]], ("o2", "p1"): [[50, 60]]}
    ew = np.array([[5.0, 10.0], [70.0, 80.0]])
    g = network_graph(w, {("o1", "p1"): 0.25}, 1e5, ew, 2e6, duration_s=100.0)
    assert g.number_of_edges() == 2 * 3 + 2
    for (o, p), win in w.items():
        for u, v in ((p, o), (o, p)):
            (data,) = g.get_edge_data(u, v).values()
            assert data["windows"].dtype == float
            np.testing.assert_array_equal(data["windows"], np.asarray(win, float))
            assert data["rate_bps"] == 1e5
            assert data["owlt_s"] == (0.25 if (o, p) == ("o1", "p1") else 0.0)
    for o in ("o1", "o2"):
        (data,) = g.get_edge_data(o, "earth").values()
        np.testing.assert_array_equal(data["windows"], ew)
        assert data["rate_bps"] == 2e6 and data["owlt_s"] == 0.0
    # p1 reaches o1 at 10.25 (after light time), Earth at its next window, 70
    assert earliest_arrival(g, "p1", "earth") == (70.0, ["p1", "o1", "earth"])
    # a flat list of edges is read as (K, 2) too
    g2 = network_graph({("o1", "p1"): [10.0, 20.0, 30.0, 40.0]}, earth_windows=[1.0, 2.0])
    (data,) = g2.get_edge_data("p1", "o1").values()
    assert data["windows"].shape == (2, 2)
    (data,) = g2.get_edge_data("o1", "earth").values()
    np.testing.assert_array_equal(data["windows"], [[1.0, 2.0]])
    # integer Earth windows are stored as float seconds too, like the probes' windows
    g3 = network_graph({("o1", "p1"): [[0, 5]]}, earth_windows=[[1, 2], [6, 9]])
    (data,) = g3.get_edge_data("o1", "earth").values()
    assert data["windows"].dtype == float
    np.testing.assert_array_equal(data["windows"], [[1.0, 2.0], [6.0, 9.0]])


def test_earth_always_up_from_time_zero():
    # earth_windows None: the orbiter->earth link is up on [0, duration_s], so data at
    # the orbiter at t >= 0 goes at once; after duration_s never
    g = network_graph({("o1", "p1"): np.array([[0.0, 50.0]])}, duration_s=100.0)
    (data,) = g.get_edge_data("o1", "earth").values()
    np.testing.assert_array_equal(data["windows"], [[0.0, 100.0]])
    assert earliest_arrival(g, "p1", "earth", 0.5) == (0.5, ["p1", "o1", "earth"])
    assert earliest_arrival(g, "o1", "earth", 0.0) == (0.0, ["o1", "earth"])
    assert earliest_arrival(g, "o1", "earth", 150.0) == (math.inf, [])


@settings(max_examples=60, deadline=None)
@given(
    st.integers(2, 6),
    st.lists(
        st.tuples(st.integers(0, 7), st.integers(0, 7), st.sampled_from([0.0, 0.5, 1.0, 3.0])),
        min_size=1,
        max_size=25,
    ),
    st.floats(0.0, 2.0),
)
def test_earliest_arrival_always_up_equals_networkx_shortest_path(n_orb, edges, t0):
    # With every link always up, the earliest arrival is t0 + the light-time-weighted
    # shortest path through orbiters (networkx Dijkstra on the subgraph src + orbiters +
    # dst). Orbiter crosslinks give several routes per node, so Dijkstra meets labels
    # improved after being pushed (stale heap entries).
    import networkx as nx

    names = ["src", "dst"] + [f"o{k}" for k in range(n_orb)]
    g = nx.MultiDiGraph()
    g.add_node("src", kind="probe")
    g.add_node("dst", kind="probe")
    for k in range(n_orb):
        g.add_node(f"o{k}", kind="orbiter")
    always = np.array([[0.0, math.inf]])
    for a, b, lt in edges:
        u, v = names[a % len(names)], names[b % len(names)]
        if u != v and u != "dst" and v != "src":
            g.add_edge(u, v, windows=always, owlt_s=lt)
    t, path = earliest_arrival(g, "src", "dst", t0)
    simple = nx.DiGraph()
    for u, v, d in g.edges(data=True):
        if not simple.has_edge(u, v) or d["owlt_s"] < simple[u][v]["weight"]:
            simple.add_edge(u, v, weight=d["owlt_s"])
    try:
        ref = t0 + nx.dijkstra_path_length(simple, "src", "dst")
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        assert (t, path) == (math.inf, [])
        return
    assert t == pytest.approx(ref, abs=1e-12)
    assert path[0] == "src" and path[-1] == "dst"
    assert all(g.nodes[n]["kind"] == "orbiter" for n in path[1:-1])
    hops = zip(path, path[1:], strict=False)
    total = sum(min(d["owlt_s"] for d in g.get_edge_data(u, v).values()) for u, v in hops)
    assert total == pytest.approx(ref - t0)


def test_earliest_arrival_does_not_relay_through_a_probe():
    # src -> p3 -> dst would arrive first, but a probe does not relay for another probe
    g = network_graph(
        {("o1", "src"): [[0.0, 100.0]], ("o1", "p3"): [[0.0, 100.0]],
         ("o1", "dst"): [[60.0, 100.0]]},
        duration_s=100.0,
    )  # fmt: skip
    assert earliest_arrival(g, "src", "dst") == (60.0, ["src", "o1", "dst"])
    assert earliest_arrival(g, "src", "dst", 0.0, via="probe") == (math.inf, [])


def test_earliest_arrival_through_an_improved_label():
    # src -> o1 directly takes 3 s, via o2 and a crosslink 0.5 + 0.5 s: o1's label
    # improves after it was queued, and its stale entry (3 s) is popped before dst is
    # reached (1 + 3 = 4 s); the search must go on past it
    import networkx as nx

    g = nx.MultiDiGraph()
    g.add_node("src", kind="probe")
    g.add_node("dst", kind="probe")
    g.add_node("o1", kind="orbiter")
    g.add_node("o2", kind="orbiter")
    up = np.array([[0.0, 100.0]])
    for u, v, lt in [("src", "o1", 3.0), ("src", "o2", 0.5), ("o2", "o1", 0.5), ("o1", "dst", 3.0)]:
        g.add_edge(u, v, windows=up, owlt_s=lt)
    assert earliest_arrival(g, "src", "dst") == (4.0, ["src", "o2", "o1", "dst"])


@settings(max_examples=80, deadline=None)
@given(
    st.lists(st.integers(0, 40), min_size=0, max_size=10, unique=True),
    st.lists(st.integers(-2, 42), min_size=1, max_size=10),
)
def test_window_lookups_against_a_scan(edges, times):
    # is_visible: t in some [start, end); first_up_s: the first t' >= t in some
    # [start, end] (inf if none); reference: a scan over the windows (integers: the
    # edges themselves are hit exactly)
    from relaysim.network.contacts import is_visible

    w = np.sort(np.array(edges, dtype=float))[: len(edges) // 2 * 2].reshape(-1, 2)
    for t in map(float, times):
        assert is_visible(w, t) == any(a <= t < b for a, b in w), (w, t)
        ref = min((max(a, t) for a, b in w if b >= t), default=math.inf)
        assert first_up_s(w, t) == ref, (w, t)


# --- contact plans: validation, unions, fractions, the synthetic plan (issue 17) ---------


def test_validate_windows_errors_name_the_plan():
    from relaysim.network.contacts import validate_windows

    cases = [
        (np.zeros((2, 3)), "w1: expected a (K, 2) array of [start_s, end_s], got (2, 3)"),
        (np.zeros(4), "w1: expected a (K, 2) array of [start_s, end_s], got (4,)"),
        ([[0.0, np.inf]], "w1: windows must be finite"),
        ([[0.0, np.nan]], "w1: windows must be finite"),
        ([[0.0, 1.0], [3.0, 2.0]], "w1: a window ends before it starts"),
        ([[0.0, 2.0], [1.5, 3.0]], "w1: windows must be sorted and disjoint"),
        ([[4.0, 5.0], [1.0, 2.0]], "w1: windows must be sorted and disjoint"),
        ([[-1e-6, 2.0]], "w1: windows must lie inside [0, 10.0] s"),
        ([[1.0, 10.0 + 1e-6]], "w1: windows must lie inside [0, 10.0] s"),
    ]
    for w, msg in cases:
        with pytest.raises(ValueError) as e:
            validate_windows(w, 10.0, "w1")
        assert str(e.value) == msg, w
    with pytest.raises(ValueError, match="^windows: a window ends"):
        validate_windows([[2.0, 1.0]], 10.0)


def test_validate_windows_accepts_touching_clips_rounding_and_drops_empty():
    from relaysim.network.contacts import validate_windows

    for empty in ([], np.zeros((0, 2)), np.zeros((0, 5))):
        out = validate_windows(empty, 10.0)
        assert out.shape == (0, 2) and out.dtype == float
    # touching windows are fine; zero-length ones go; ints become floats
    out = validate_windows([[0, 2], [2, 2], [2, 5], [7, 7]], 10.0)
    assert out.dtype == float
    np.testing.assert_array_equal(out, [[0.0, 2.0], [2.0, 5.0]])
    # within 1e-9 x max(1, duration) of the ends: clipped onto them
    big = 1e6
    out = validate_windows([[-0.9e-9 * big, 1.0], [5.0, big * (1 + 0.9e-9)]], big)
    np.testing.assert_array_equal(out, [[0.0, 1.0], [5.0, big]])
    with pytest.raises(ValueError, match="inside"):
        validate_windows([[-1.1e-9 * big, 1.0]], big)
    out = validate_windows([[-0.9e-9, 0.25]], 0.5)  # short run: tolerance 1e-9 s
    np.testing.assert_array_equal(out, [[0.0, 0.25]])
    with pytest.raises(ValueError, match="inside"):
        validate_windows([[-1.1e-9, 0.25]], 0.5)
    # a window squeezed to nothing by the clip is dropped
    out = validate_windows([[-0.5e-9, 0.0], [1.0, 2.0]], 10.0)
    np.testing.assert_array_equal(out, [[1.0, 2.0]])


def _merge_ref(windows):
    """Union of intervals by the textbook sweep: sort by start, extend while touching."""
    out = []
    for a, b in sorted(map(tuple, windows)):
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return np.array(out, dtype=float).reshape(-1, 2)


@settings(max_examples=80, deadline=None)
@given(
    st.lists(
        st.lists(st.tuples(st.integers(0, 30), st.integers(0, 8)), max_size=6),
        min_size=0,
        max_size=4,
    )
)
def test_union_windows_against_a_sweep(plans_raw):
    from relaysim.network.contacts import union_windows, visible_fraction

    plans = [np.array([[a, a + d] for a, d in p], dtype=float).reshape(-1, 2) for p in plans_raw]
    got = union_windows(plans)
    ref = _merge_ref([w for p in plans for w in p])
    np.testing.assert_array_equal(got, ref)
    assert got.shape[1] == 2
    # the covered time: a unit grid (integer edges) counts it exactly
    grid = np.arange(0, 40) + 0.5
    covered = sum(any(a <= x < b for p in plans for a, b in p) for x in grid)
    assert visible_fraction(got, 40.0) * 40.0 == pytest.approx(covered)
    # flat arrays are read as (K, 2)
    np.testing.assert_array_equal(union_windows([p.ravel() for p in plans]), ref)


def test_union_and_fraction_edge_cases():
    from relaysim.network.contacts import union_windows, visible_fraction

    assert union_windows([]).shape == (0, 2)
    assert union_windows([np.zeros((0, 2)), []]).shape == (0, 2)
    np.testing.assert_array_equal(union_windows([[[5.0, 6.0]], [[0.0, 1.0], [1.0, 2.0]]]),
                                  [[0.0, 2.0], [5.0, 6.0]])  # fmt: skip
    np.testing.assert_array_equal(union_windows([[[0.0, 10.0]], [[2.0, 3.0]]]), [[0.0, 10.0]])
    w = np.array([[0.0, 1.0], [3.0, 4.5]])
    assert visible_fraction(w, 10.0) == 0.25
    assert visible_fraction(np.zeros((0, 2)), 10.0) == 0.0
    assert visible_fraction(w, 0.0) == 0.0 and visible_fraction(w, -1.0) == 0.0


def test_synthetic_plan_is_orbit_like():
    # one pass per orbit of length mean_fraction x period x U(0.6, 1.4) x (1 +- modulation),
    # centres a period apart (+- 5 % jitter), sorted, disjoint, inside the run; seeded
    from relaysim.network.contacts import synthetic_contact_plan, validate_windows

    period, n, f = 1000.0, 400, 0.2
    plan, dur = synthetic_contact_plan(n_probes=3, n_orbits=n, period_s=period, seed=5,
                                       orbiter="o7", mean_fraction=f, modulation=0.0)  # fmt: skip
    assert dur == n * period and sorted(plan) == [("o7", "p1"), ("o7", "p2"), ("o7", "p3")]
    for w in plan.values():
        np.testing.assert_array_equal(validate_windows(w, dur), w)
        assert n - 1 <= len(w) <= n
        inner = w[1:-1]  # the first and last may be cut by the ends of the run
        length = (inner[:, 1] - inner[:, 0]) / (f * period)
        assert 0.6 - 1e-9 <= length.min() < 0.62 and 1.38 < length.max() <= 1.4 + 1e-9
        assert np.mean(length) == pytest.approx(1.0, abs=0.04)  # U(0.6, 1.4): 0.23 / sqrt(n)
        gaps = np.diff(inner.mean(axis=1)) / period
        assert 0.6 < gaps.min() and gaps.max() < 1.4
        assert np.std(gaps) == pytest.approx(0.05 * np.sqrt(2), rel=0.2)
        assert np.mean(gaps) == pytest.approx(1.0, abs=0.01)
    # the phases differ between probes, and the plan is a function of the seed
    starts = [plan[("o7", f"p{k}")][2, 0] % period for k in (1, 2, 3)]
    assert len({round(s) for s in starts}) == 3
    again, _ = synthetic_contact_plan(n_probes=3, n_orbits=n, period_s=period, seed=5,
                                      orbiter="o7", mean_fraction=f, modulation=0.0)  # fmt: skip
    other, _ = synthetic_contact_plan(n_probes=3, n_orbits=n, period_s=period, seed=6,
                                      orbiter="o7", mean_fraction=f, modulation=0.0)  # fmt: skip
    assert all(np.array_equal(plan[k], again[k]) for k in plan)
    assert not np.array_equal(plan[("o7", "p1")], other[("o7", "p1")])
    # modulation: pass lengths swing slowly by (1 +- modulation) around the mean
    mod, _ = synthetic_contact_plan(n_probes=6, n_orbits=n, period_s=period, seed=5,
                                    mean_fraction=f, modulation=0.5)  # fmt: skip
    for w in mod.values():
        length = (w[1:-1, 1] - w[1:-1, 0]) / (f * period)
        assert length.max() > 1.5 and length.min() < 0.45
        assert 0.3 - 1e-9 <= length.min() and length.max() <= 2.1 + 1e-9
        smooth = np.convolve(length, np.ones(40) / 40, mode="valid")  # the slow part
        assert smooth.max() - smooth.min() > 0.4


def test_synthetic_plan_defaults():
    # 6 probes, 100 orbits of 20,000 s, one orbiter "relay", seed 0, passes of 30 % of
    # the period on average, modulated by +- 50 %
    from relaysim.network.contacts import synthetic_contact_plan, visible_fraction

    plan, dur = synthetic_contact_plan()
    assert dur == 2e6 and sorted(plan) == [("relay", f"p{k}") for k in range(1, 7)]
    same, _ = synthetic_contact_plan(6, 100, 20_000.0, 0, "relay", 0.3, 0.5)
    assert all(np.array_equal(plan[k], same[k]) for k in plan)
    frac = [visible_fraction(w, dur) for w in plan.values()]
    assert np.mean(frac) == pytest.approx(0.3, abs=0.03)
    length = np.concatenate([(w[1:-1, 1] - w[1:-1, 0]) / 6000.0 for w in plan.values()])
    assert length.min() < 0.45 and length.max() > 1.6
