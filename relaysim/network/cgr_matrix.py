"""Contact graph routing for every ordered probe pair at once (the "cgr" relay matrix).

:func:`routing.cgr_delivered_bits` walks one pair's elementary intervals in Python; a
matrix of P probes is P(P - 1) such walks, about 5 ms each at 96 probes and 4 orbiters
over 100 orbits of Gaspra (45 s for the matrix). Two faster walks, both equal to the
scalar one bit for bit (the same cut, flags and greedy in the same floating-point order;
``tests/test_cgr_matrix.py``):

- compiled (:mod:`~relaysim.network.cgr_kernel`, with numba, the ``fast`` extra): every
  pair in one compiled loop, about 40 us a pair plus a second to compile;
- numpy lock-step (:func:`_walk`, without numba): the walks of many pairs advance
  together as arrays, one allocation of every pair still walking per step, so a step
  costs a few numpy operations whatever the number of pairs; about 4x the scalar speed.

The work shared across pairs: each probe's cut of time (its edges with every orbiter)
and which orbiters it sees in each interval are computed once; a pair's cut is the merge
of its two probes' cuts, and its flags are read from theirs by index. In the lock-step
the pointer that the scalar walk advances one interval at a time jumps through a
precomputed "next interval with capacity" array. Its memory is bounded: pairs are taken
in chunks of at most ``max_entries`` pair-intervals, about 64 bytes each.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from relaysim.network.cgr_kernel import compiled
from relaysim.network.routing import covered, elementary_intervals

MAX_ENTRIES = 1_500_000
"""Pair-intervals held at once by :func:`cgr_matrix` (about 64 bytes each)."""


def _probe_cuts(windows, probes, orbiters, duration_s):
    """Per probe: its cut of [0, duration_s] (E,) and the (orbiters, E - 1) visibility flags."""
    empty = np.zeros((0, 2))
    cuts, flags = [], []
    for q in probes:
        plans = [windows.get((o, q), empty) for o in orbiters]
        t = elementary_intervals(plans, duration_s)
        cuts.append(t)
        flags.append(np.array([covered(w, t) for w in plans]).reshape(len(orbiters), -1))
    return cuts, flags


def _next_true(flag: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Per row k (axis 0 of flag (K, ...)), the first row >= k where flag is True or that
    is the stop row ``rows`` (per column) or beyond; int32 row numbers."""
    n = flag.shape[0]
    k = np.arange(n, dtype=np.int32).reshape((n,) + (1,) * (flag.ndim - 1))
    stop = k >= rows.reshape((1, -1) + (1,) * (flag.ndim - 2))
    at = np.where(flag | stop, k, np.int32(n))
    return np.minimum.accumulate(at[::-1], axis=0)[::-1]


def _chunks(sizes: np.ndarray, max_entries: int):
    """Slices of consecutive pairs (sorted by size, largest first) whose padded size
    (pairs x the first one's size) is at most max_entries (at least one pair each)."""
    start = 0
    while start < len(sizes):
        n = max(int(max_entries // max(int(sizes[start]), 1)), 1)
        yield slice(start, min(start + n, len(sizes)))
        start += n


def _walk(up, res, length, rows, uplink_rate_bps):
    """The greedy walk of one chunk of pairs in lock-step; returns carried (pairs, O).

    up, res: (K, B, O) the source's visibility and the destination's capacity [bit] of
    each pair (column b) in its interval k; length (K, B) [s]; rows (B,) each pair's
    number of intervals, its stop row. Time-major layout: the pairs' current intervals
    lie close together in memory, as the walks advance at about the same pace.
    """
    n_k, n, n_orb = res.shape
    any_up = _next_true(up.any(axis=2), rows)  # (K, B) next row seeing an orbiter
    has_cap = _next_true(res > 0, rows)  # (K, B, O) per orbiter the next row with capacity
    volume = uplink_rate_bps * length
    carried = np.zeros((n, n_orb))
    pid = np.arange(n)
    end = rows.astype(np.int32)
    k = any_up[0]
    cur = has_cap[k, pid]  # (B, O): per orbiter its first row >= k with capacity left
    vol = volume[k, pid]
    live = k < end
    pid, end, k, cur, vol = pid[live], end[live], k[live], cur[live], vol[live]
    big = np.int32(n_k)
    while len(k):
        lane = np.arange(len(k))
        j = np.where(up[k, pid], cur, big)  # the candidates' next row with capacity
        best = j.argmin(axis=1)  # earliest delivery; ties: the first orbiter
        bj = j[lane, best]
        has = bj < end
        at = (np.where(has, bj, end), pid, best)  # a stop row holds no capacity
        r = res[at]
        a = np.minimum(vol, r)
        left = r - a
        res[at] = left
        vol = vol - a
        carried[pid, best] += a
        gone = has & (left <= 0)  # used up: that orbiter's next row with capacity
        if gone.any():
            g = np.flatnonzero(gone)
            cur[g, best[g]] = has_cap[bj[g] + 1, pid[g], best[g]]
        move = ~has | (vol <= 0)
        if move.any():
            m = np.flatnonzero(move)
            k_new = any_up[k[m] + 1, pid[m]]
            k[m] = k_new
            vol[m] = volume[k_new, pid[m]]
            c = cur[m]
            cur[m] = np.where(c >= k_new[:, None], c, has_cap[k_new, pid[m]])
            live = k < end
            if not live.all():
                pid, end, k, cur, vol = pid[live], end[live], k[live], cur[live], vol[live]
    return carried


def cgr_matrix(
    windows: Mapping[tuple[str, str], np.ndarray],
    probes: Sequence[str],
    orbiters: Sequence[str],
    uplink_rate_bps: float,
    downlink_rate_bps: float,
    duration_s: float,
    max_entries: int = MAX_ENTRIES,
    use_numba: bool | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Bits delivered by CGR for every ordered pair (routing.cgr_delivered_bits for each).

    Parameters
    ----------
    windows : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) windows [s], sorted and disjoint; a pair not listed
        has none.
    probes : sequence of str
        The P probes, in matrix order.
    orbiters : sequence of str
        The orbiters, sorted (their order breaks ties, as in the scalar walk).
    uplink_rate_bps, downlink_rate_bps : float
        Source -> orbiter and orbiter -> destination rates [bit/s].
    duration_s : float
        Length of the run [s].
    max_entries : int, default MAX_ENTRIES
        Pair-intervals held at once by the lock-step walk (about 64 bytes each).
    use_numba : bool, optional
        True: the compiled walk (:mod:`~relaysim.network.cgr_kernel`; ImportError
        without numba); False: the numpy lock-step; None: compiled if numba is installed.

    Returns
    -------
    delivered : numpy.ndarray
        (P, P) bits delivered [bit], row the source; the diagonal is NaN (no pair).
    carried : numpy.ndarray
        (orbiters, P, P) bits carried by each orbiter [bit]; the diagonal is 0.
    """
    n_p, n_orb = len(probes), len(orbiters)
    cuts, flags = _probe_cuts(windows, probes, orbiters, duration_s)
    walk = compiled() if use_numba is not False else None
    if use_numba and walk is None:
        raise ImportError("cgr_matrix(use_numba=True) needs numba (pip install relaysim[fast])")
    if walk is not None:
        carried = _compiled(walk, cuts, flags, n_orb, uplink_rate_bps, downlink_rate_bps)
    else:
        carried = _lock_step(cuts, flags, n_orb, uplink_rate_bps, downlink_rate_bps, max_entries)
    delivered = carried[0].copy() if n_orb else np.zeros((n_p, n_p))
    for o in range(1, n_orb):
        delivered += carried[o]
    np.fill_diagonal(delivered, np.nan)
    return delivered, carried


WALK_PAIRS_PER_THREAD = 2000
"""The compiled walk (which releases the GIL) runs in one thread per this many pairs, up
to the cores this process may use; each pair's walk is independent, so the bits do not
depend on the split."""


def _walk_threads(n_pairs: int) -> int:
    """Threads for the compiled walk of n_pairs pairs (at least 1)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(cores or 1, n_pairs // WALK_PAIRS_PER_THREAD))


def _compiled(walk, cuts, flags, n_orb, up_bps, down_bps):
    """carried (O, P, P) by the compiled walk (cgr_kernel), in :func:`_walk_threads`
    threads over contiguous runs of pairs."""
    n_p = len(cuts)
    off = np.concatenate([[0], np.cumsum([len(c) for c in cuts])]).astype(np.int64)
    flat = np.zeros((n_orb, int(off[-1])), bool)
    for q, f in enumerate(flags):
        flat[:, off[q] : off[q + 1] - 1] = f
    src, dst = (a.ravel() for a in np.indices((n_p, n_p)))
    keep = src != dst
    src, dst = src[keep].astype(np.int64), dst[keep].astype(np.int64)
    args = (np.concatenate(cuts), off, flat)
    parts = np.array_split(np.arange(len(src)), _walk_threads(len(src)))
    with ThreadPoolExecutor(len(parts), thread_name_prefix="cgr-walk") as pool:
        runs = [pool.submit(walk, *args, src[k], dst[k], float(up_bps), float(down_bps))
                for k in parts]  # fmt: skip
        got = np.concatenate([r.result() for r in runs])
    carried = np.zeros((n_orb, n_p, n_p))
    carried[:, src, dst] = got.T
    return carried


def _lock_step(cuts, flags, n_orb, uplink_rate_bps, downlink_rate_bps, max_entries):
    """carried (O, P, P) by the numpy lock-step walk (:func:`_walk`), chunk by chunk."""
    n_p = len(cuts)
    pairs = [(i, j) for i in range(n_p) for j in range(n_p) if i != j]
    grids = [np.union1d(cuts[i], cuts[j]) for i, j in pairs]
    sizes = np.array([len(g) for g in grids], dtype=np.int64)  # intervals + 1 stop row
    order = np.argsort(-sizes, kind="stable")
    carried = np.zeros((n_orb, n_p, n_p))
    for part in _chunks(sizes[order], max_entries):
        members = order[part]
        n_k, n = int(sizes[members[0]]), len(members)
        up = np.zeros((n_k, n, n_orb), bool)
        dn = np.zeros((n_k, n, n_orb), bool)
        length = np.zeros((n_k, n))
        for b, q in enumerate(members.tolist()):
            (i, j), t = pairs[q], grids[q]
            lo = t[:-1]
            m = len(lo)
            up[:m, b] = flags[i][:, cuts[i].searchsorted(lo, "right") - 1].T
            dn[:m, b] = flags[j][:, cuts[j].searchsorted(lo, "right") - 1].T
            length[:m, b] = np.diff(t)
        res = downlink_rate_bps * length[:, :, None] * dn
        del dn
        got = _walk(up, res, length, sizes[members] - 1, uplink_rate_bps)
        src = np.array([pairs[q][0] for q in members.tolist()])
        dst = np.array([pairs[q][1] for q in members.tolist()])
        carried[:, src, dst] = got.T
    return carried


__all__ = ["MAX_ENTRIES", "cgr_matrix"]
