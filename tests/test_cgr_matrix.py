"""The CGR relay matrix of every pair at once (network/cgr_matrix.py, cgr_kernel.py).

Both fast walks, the compiled one and the numpy lock-step, must equal the scalar walk
(routing.cgr_delivered_bits) bit for bit on every pair and every orbiter; with one orbiter
all of them equal the exact tandem queue (min-plus), an independent reference.
"""

import importlib

import numpy as np
import pytest

from relaysim.network.cgr_kernel import available, walk_pairs
from relaysim.network.contacts import contact_time_s, union_windows
from relaysim.network.min_plus import min_plus_matrix
from relaysim.network.relay import relay_matrix
from relaysim.network.routing import cgr_delivered_bits

# the module, not the function relaysim.network exports under the same name
cm = importlib.import_module("relaysim.network.cgr_matrix")

R = 1e4

needs_numba = pytest.mark.skipif(not available(), reason="numba not installed")


def _plan(rng, n_probes, n_orb, T, k=4, touching=False):
    """Random sorted disjoint windows for each (orbiter, probe); some pairs have none."""
    w = {}
    for o in range(n_orb):
        for q in range(n_probes):
            if rng.random() < 0.15:
                continue  # this probe never sees this orbiter
            e = np.sort(rng.uniform(0.0, T, 2 * k))
            if touching and k > 1:
                e[2] = e[1]  # a window ending where the next one starts
            if rng.random() < 0.2:
                e[0] = 0.0  # open at the start of the run
            w[(f"o{o}", f"p{q}")] = e.reshape(-1, 2)
    return w


def _scalar(w, probes, orbs, up, down, T):
    """(P, P) delivered and (O, P, P) carried, pair by pair with the scalar walk."""
    n = len(probes)
    d, c = np.full((n, n), np.nan), np.zeros((len(orbs), n, n))
    for a, i in enumerate(probes):
        for b, j in enumerate(probes):
            if a == b:
                continue
            u = {o: w[(o, i)] for o in orbs if (o, i) in w}
            v = {o: w[(o, j)] for o in orbs if (o, j) in w}
            d[a, b], per = cgr_delivered_bits(u, v, up, down, T)
            for k, o in enumerate(orbs):
                c[k, a, b] = per.get(o, 0.0)
    return d, c


WALKS = {
    "lock-step": dict(use_numba=False),
    "lock-step, tiny chunks": dict(use_numba=False, max_entries=7),
    "kernel, interpreted": "interpreted",
    "kernel, compiled": pytest.param(dict(use_numba=True), marks=needs_numba),
    "kernel, compiled, 3 threads": pytest.param("threads", marks=needs_numba),
}


def _run(walk, monkeypatch, *args):
    if walk == "interpreted":  # the kernel's own Python, not compiled: what numba compiles
        monkeypatch.setattr(cm, "compiled", lambda: walk_pairs)
        return cm.cgr_matrix(*args)
    if walk == "threads":  # the pairs split over threads, as on a big matrix
        monkeypatch.setattr(cm, "_walk_threads", lambda n_pairs: 3)
        return cm.cgr_matrix(*args, use_numba=True)
    return cm.cgr_matrix(*args, **walk)


@pytest.mark.parametrize("walk", WALKS.values(), ids=WALKS.keys())
@pytest.mark.parametrize("seed", range(4))
def test_every_pair_equals_the_scalar_walk_bit_for_bit(walk, seed, monkeypatch):
    rng = np.random.default_rng(seed)
    T = 1000.0
    n_p, n_orb = 5, 1 + seed % 3 + 1
    w = _plan(rng, n_p, n_orb, T, k=3 + seed, touching=seed % 2 == 1)
    probes = [f"p{q}" for q in range(n_p)]
    orbs = [f"o{o}" for o in range(n_orb)]
    up, down = (R, R) if seed < 2 else (R, 0.37 * R * (seed - 1))  # unequal rates too
    ref_d, ref_c = _scalar(w, probes, orbs, up, down, T)
    got_d, got_c = _run(walk, monkeypatch, w, probes, orbs, up, down, T)
    np.testing.assert_array_equal(got_d, ref_d)  # NaN diagonal included
    np.testing.assert_array_equal(got_c, ref_c)
    assert np.nanmax(ref_d) > 0  # the case carries something


@pytest.mark.parametrize("walk", WALKS.values(), ids=WALKS.keys())
def test_one_orbiter_is_the_exact_tandem_queue(walk, monkeypatch):
    rng = np.random.default_rng(11)
    T = 500.0
    w = _plan(rng, 6, 1, T, k=5)
    probes = [f"p{q}" for q in range(6)]
    for q in probes:
        w.setdefault(("o0", q), np.zeros((0, 2)))
    got, carried = _run(walk, monkeypatch, w, probes, ["o0"], R, R, T)
    ref = min_plus_matrix([w[("o0", q)] for q in probes], R, T)
    off = ~np.eye(6, dtype=bool)
    np.testing.assert_allclose(got[off], ref[off], rtol=1e-12, atol=1e-6)  # [bit]
    np.testing.assert_array_equal(carried[0][off], got[off])


def test_bounds_and_conservation_on_a_constellation():
    # the source has one transmitter: no more than rate x its contact time with any
    # orbiter (the union); the destination takes each orbiter's downlink: no more than
    # rate x the sum of its contact times; the orbiters' shares add up; none is negative
    rng = np.random.default_rng(5)
    T = 2000.0
    w = _plan(rng, 8, 3, T, k=6)
    probes, orbs = [f"p{q}" for q in range(8)], ["o0", "o1", "o2"]
    d, c = cm.cgr_matrix(w, probes, orbs, R, R, T, use_numba=False)
    empty = np.zeros((0, 2))
    sends = np.array(
        [
            float(contact_time_s(union_windows([w.get((o, q), empty) for o in orbs]), T))
            for q in probes
        ]
    )
    takes = np.array(
        [sum(float(contact_time_s(w.get((o, q), empty), T)) for o in orbs) for q in probes]
    )
    off = ~np.eye(8, dtype=bool)
    bound = R * np.minimum(sends[:, None], takes[None, :])
    assert np.any(d[off] > R * np.minimum(sends[:, None], sends[None, :])[off])  # both taken
    assert np.all(d[off] >= 0.0)
    assert np.all(d[off] <= bound[off] * (1 + 1e-12))
    np.testing.assert_allclose(c.sum(axis=0)[off], d[off], rtol=1e-12)
    assert np.all(np.diag(c.sum(axis=0)) == 0.0)


def test_relay_matrix_cgr_reads_the_whole_matrix():
    rng = np.random.default_rng(8)
    T = 800.0
    w = _plan(rng, 4, 2, T)
    probes = [f"p{q}" for q in range(4)]
    m = relay_matrix(w, R, T, "cgr", probes=probes)
    ref, _ = _scalar(w, probes, ["o0", "o1"], R, R, T)
    for p in m.pairs:
        a, b = probes.index(p.src), probes.index(p.dst)
        assert p.delivered_bits == ref[a, b]
        assert p.effective_rate_bps == ref[a, b] / T
    assert m.method == "cgr" and m.event_count == 0
    assert relay_matrix(w, R, T, probes=probes).method == "cgr"  # auto, two orbiters


def test_asking_for_numba_without_it_names_the_extra(monkeypatch):
    monkeypatch.setattr(cm, "compiled", lambda: None)
    w = {("o0", "a"): np.array([[0.0, 1.0]]), ("o0", "b"): np.array([[1.0, 2.0]])}
    with pytest.raises(ImportError, match=r"needs numba \(pip install relaysim\[fast\]\)"):
        cm.cgr_matrix(w, ["a", "b"], ["o0"], R, R, 2.0, use_numba=True)
    d, _ = cm.cgr_matrix(w, ["a", "b"], ["o0"], R, R, 2.0)  # None: falls back
    assert d[0, 1] == pytest.approx(R) and d[1, 0] == 0.0


def test_chunks_cover_every_pair_once_and_hold_at_least_one():
    sizes = np.array([9, 5, 5, 4, 2, 2])
    parts = list(cm._chunks(sizes, 10))
    assert [(s.start, s.stop) for s in parts] == [(0, 1), (1, 3), (3, 5), (5, 6)]
    assert [(s.start, s.stop) for s in cm._chunks(sizes, 3)] == [
        (k, k + 1) for k in range(6)
    ]  # a pair larger than the budget still gets its own chunk


def test_the_compiled_walk_is_cached_only_in_the_package_or_where_the_user_says(monkeypatch):
    import relaysim.network.cgr_kernel as kernel
    from relaysim.physics import jit

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(jit.os, "access", lambda path, mode: False)
    assert not jit.may_cache(kernel.__file__)  # numba would fall back to the home: none
    monkeypatch.setattr(jit.os, "access", lambda path, mode: True)
    assert jit.may_cache(kernel.__file__)  # the package's own __pycache__
    monkeypatch.setattr(jit.os, "access", lambda path, mode: False)
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/somewhere/the/user/chose")
    assert jit.may_cache(kernel.__file__)


def _wide_plan(n_probes=34, n_orb=2, seed=5):
    rng = np.random.default_rng(seed)
    return _plan(rng, n_probes, n_orb, 2000.0, k=3)


def test_a_background_matrix_equals_the_one_computed_here():
    from relaysim.network import relay

    w = _wide_plan()
    assert relay.usable_workers(2)  # Linux, 2 cores: the worker is really used
    got = relay.start_relay_matrix(w, R, 2000.0, "cgr", background=True)()
    ref = relay.relay_matrix(w, R, 2000.0, "cgr")
    assert len(ref.pairs) >= relay.BACKGROUND_MIN_PAIRS
    assert got == ref  # every pair's bits, rates and approximation, exactly
    assert sum(p.delivered_bits for p in got.pairs) > 0


def test_a_cancelled_background_matrix_gives_nothing_and_an_error_comes_back():
    from relaysim.network import relay

    w = _wide_plan()
    assert relay.start_relay_matrix(w, R, 2000.0, "cgr")(cancel=True) is None
    finish = relay.start_relay_matrix(w, R, 2000.0, "min-plus")  # 2 orbiters: an error
    with pytest.raises(ValueError, match="exactly one orbiter"):
        finish()


def test_no_worker_where_fork_is_unsafe(monkeypatch):
    from relaysim.physics import workers

    monkeypatch.setattr(workers.sys, "platform", "darwin")
    assert workers.usable_workers(4) == 0
    monkeypatch.setattr(workers.sys, "platform", "linux")
    monkeypatch.setattr(workers.os, "sched_getaffinity", lambda pid: {0})
    assert workers.usable_workers(4) == 0  # one core: nothing to overlap
    monkeypatch.setattr(workers.os, "sched_getaffinity", lambda pid: {0, 1, 2})
    assert workers.usable_workers(4) == 3
    assert workers.usable_workers(2) == 2


def _square_pid(x):
    import os

    return x * x, os.getpid()


def test_map_tasks_keeps_the_order_and_uses_workers():
    import os

    from relaysim.physics import workers

    got = workers.map_tasks(_square_pid, [(k,) for k in range(5)])
    assert [v for v, _ in got] == [0, 1, 4, 9, 16]
    assert all(pid != os.getpid() for _, pid in got)  # computed in the workers
    here = workers.map_tasks(_square_pid, [(3,)], parallel=False)
    assert here == [(9, os.getpid())]
