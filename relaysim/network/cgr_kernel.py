"""The CGR walk of every probe pair as one compiled loop (numba, the ``fast`` extra).

:func:`walk_pairs` is plain Python over numpy arrays, written so that numba can compile
it; :func:`compiled` is that compiled function, or None without numba (then
:mod:`relaysim.network.cgr_matrix` walks the pairs in numpy lock-step instead). The walk
is ``routing.cgr_delivered_bits`` operation for operation: the same cut (the merge of the
two probes' cuts), the same flags, the same greedy, in the same floating-point order, so
the bits are equal to it bit for bit. Compiling costs one to two seconds; where the
compiled code is cached: :mod:`relaysim.physics.jit`.
"""

from __future__ import annotations

import functools

import numpy as np

from relaysim.physics.jit import compile_or_none, numba_available


def walk_pairs(cuts, cut_off, flags, src, dst, up_bps, down_bps):
    """Bits each orbiter carries for each pair (src[p] -> dst[p]), by the CGR greedy.

    Parameters
    ----------
    cuts : numpy.ndarray
        (C,) every probe's cut points [s] laid end to end; probe q's are
        ``cuts[cut_off[q]:cut_off[q + 1]]``, sorted and unique, 0 and the run's end
        included.
    cut_off : numpy.ndarray
        (P + 1,) int64 offsets into ``cuts``.
    flags : numpy.ndarray
        (O, C) bool: whether probe q sees orbiter o in its interval starting at each cut
        point (the last cut point of each probe starts no interval; its flag is unused).
    src, dst : numpy.ndarray
        (N,) int64 source and destination probe of each pair.
    up_bps, down_bps : float
        Uplink and downlink rates [bit/s].

    Returns
    -------
    numpy.ndarray
        (N, O) bits carried [bit].
    """
    n_orb = flags.shape[0]
    n = len(src)
    widest = 0
    for q in range(len(cut_off) - 1):
        widest = max(widest, cut_off[q + 1] - cut_off[q])
    size = 2 * widest
    up = np.zeros((n_orb, size), np.bool_)
    res = np.zeros((n_orb, size))
    vol = np.zeros(size)
    ptr = np.zeros(n_orb, np.int64)
    carried = np.zeros((n, n_orb))
    for p in range(n):
        i0, i1 = cut_off[src[p]], cut_off[src[p] + 1]
        j0, j1 = cut_off[dst[p]], cut_off[dst[p] + 1]
        ia, ib, m = i0 + 1, j0 + 1, 0  # both cuts begin at 0, the first point
        prev = cuts[i0]
        while ia < i1 or ib < j1:  # merge the cuts; each new point ends interval m
            a, b = ia - 1, ib - 1  # the probes' intervals holding [prev, next point)
            if ib >= j1 or (ia < i1 and cuts[ia] < cuts[ib]):
                t = cuts[ia]
                ia += 1
            elif ia >= i1 or cuts[ib] < cuts[ia]:
                t = cuts[ib]
                ib += 1
            else:
                t = cuts[ia]
                ia += 1
                ib += 1
            length = t - prev
            for o in range(n_orb):
                up[o, m] = flags[o, a]
                res[o, m] = down_bps * length * (1.0 if flags[o, b] else 0.0)
            vol[m] = up_bps * length
            m += 1
            prev = t
        for o in range(n_orb):
            ptr[o] = 0
        for k in range(m):
            seen = False
            for o in range(n_orb):
                seen = seen or up[o, k]
            if not seen:
                continue
            v = vol[k]
            while v > 0:
                best, best_m = -1, m
                for o in range(n_orb):
                    if not up[o, k]:
                        continue
                    j = max(ptr[o], k)
                    while j < m and res[o, j] <= 0:
                        j += 1
                    ptr[o] = j
                    if j < best_m:
                        best, best_m = o, j
                if best < 0:
                    break
                x = min(v, res[best, best_m])
                res[best, best_m] -= x
                v -= x
                carried[p, best] += x
    return carried


@functools.cache
def compiled():
    """:func:`walk_pairs` compiled by numba (nogil), or None without numba.

    numba is imported, and the walk compiled or loaded from the cache
    (:mod:`relaysim.physics.jit`), at the first call.

    Returns
    -------
    callable or None
        The compiled walk; None when numba cannot be imported.
    """
    return compile_or_none(walk_pairs, __file__)


def available() -> bool:
    """Whether numba is installed (without importing it).

    Returns
    -------
    bool
        True if :func:`compiled` will compile.
    """
    return numba_available()


__all__ = ["available", "compiled", "walk_pairs"]
