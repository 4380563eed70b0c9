"""The one-orbiter relay matrix of every ordered probe pair at once (min-plus, vectorised).

For a pair (i, j) through one orbiter the delivered bits are (``relay.min_plus_delivered_bits``)
D_ij = rate * min_s [A_i(s) + S_j(T'_j) - S_j(s)], s in [0, T'_j], T'_j = T - d_j, with
A_i(s) = C_i(s - u_i) the contact time of i delayed by its uplink light time u_i and S_j
= C_j the contact time of j (d_j its downlink light time). The bracket is piecewise linear
with breakpoints at the edges of i (shifted by u_i) and of j, so its minimum is at one of
them, at 0 or at T'_j. A contact-time curve is linear between consecutive window edges,
so it is ``numpy.interp`` on its edges; evaluating every destination's curve at once is
one ``interp`` on their curves laid end to end (destination k shifted by k * span). So a
source costs one pass over every probe's edges and the P * (P - 1) pairs cost
O(P * E) numpy work (E the edges of all probes), not P^2 Python calls.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _curve(windows: np.ndarray, shift_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(edges, contact time at the edges) of windows delayed by shift_s: C is linear between."""
    w = np.asarray(windows, dtype=float).reshape(-1, 2)
    edges = w.ravel() + shift_s
    held = np.zeros(len(edges))
    held[1::2] = np.cumsum(w[:, 1] - w[:, 0])  # at each end: all windows so far
    held[2::2] = held[1:-1:2]  # at the next start: unchanged
    return edges, held


def min_plus_matrix(
    windows: Sequence[np.ndarray],
    rate_bps: float,
    duration_s: float,
    owlt_up_s: Sequence[float] | None = None,
    owlt_down_s: Sequence[float] | None = None,
) -> np.ndarray:
    """Bits delivered for every ordered pair of probes through one orbiter.

    Parameters
    ----------
    windows : sequence of numpy.ndarray
        Per probe k, its (K_k, 2) windows [s] with the orbiter, sorted and disjoint.
    rate_bps : float
        Rate of both hops [bit/s].
    duration_s : float
        Run length T [s].
    owlt_up_s, owlt_down_s : sequence of float, optional
        Per probe, its uplink (probe -> orbiter) and downlink (orbiter -> probe) one-way
        light times [s] (default 0).

    Returns
    -------
    numpy.ndarray
        (P, P) delivered bits [bit], row the source, column the destination; the diagonal
        is NaN (no pair).
    """
    n = len(windows)
    up = np.zeros(n) if owlt_up_s is None else np.asarray(owlt_up_s, dtype=float)
    down = np.zeros(n) if owlt_down_s is None else np.asarray(owlt_down_s, dtype=float)
    t_end = duration_s - down  # (P,) the last instant data can leave for each destination
    last = max([duration_s, *(float(np.max(w)) for w in windows if np.size(w))])
    span = 2.0 * (last + float(up.max(initial=0.0)) + 1.0)  # one destination's slot [s]
    # every destination's curve S_j laid end to end, a knot at 0 and at span / 2 of each
    dst = [_curve(w) for w in windows]
    knots_x = np.concatenate(
        [np.concatenate([[0.0], e, [span / 2]]) + k * span for k, (e, _) in enumerate(dst)]
    )
    knots_y = np.concatenate([[0.0, *h, h[-1] if len(h) else 0.0] for _, h in dst])
    # candidates of the destinations' own: 0, their edges and T'_j, clamped to [0, T'_j]
    t_clip = np.maximum(t_end, 0.0)
    own = [
        np.clip(np.concatenate([[0.0], e, [t]]), 0.0, t)
        for (e, _), t in zip(dst, t_clip, strict=True)
    ]
    own_len = np.array([len(o) for o in own])
    own_at = np.concatenate(own)
    own_block = np.repeat(np.arange(n), own_len)
    own_start = np.concatenate([[0], np.cumsum(own_len)[:-1]])
    s_own = np.interp(own_at + own_block * span, knots_x, knots_y)  # S_j at its own edges
    s_end = np.interp(t_clip + np.arange(n) * span, knots_x, knots_y)
    out = np.full((n, n), np.nan)
    for i in range(n):
        a_x, a_y = _curve(windows[i], up[i])  # A_i, knots; 0 before the first
        # the source's edges at every destination, clamped to that destination's T'_j
        s_i = np.clip(a_x[None, :], 0.0, t_clip[:, None])
        a_src = np.interp(s_i, a_x, a_y, left=0.0) if len(a_x) else np.zeros_like(s_i)
        s_src = np.interp(s_i + (np.arange(n) * span)[:, None], knots_x, knots_y)
        best = (a_src - s_src).min(axis=1, initial=np.inf)
        a_own = np.interp(own_at, a_x, a_y, left=0.0) if len(a_x) else np.zeros_like(own_at)
        best = np.minimum(best, np.minimum.reduceat(a_own - s_own, own_start))
        row = rate_bps * (best + s_end)
        row[t_end <= 0] = 0.0
        out[i] = np.maximum(row, 0.0)
    np.fill_diagonal(out, np.nan)
    return out
