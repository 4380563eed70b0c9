"""Store-and-forward relay between probes (seed 003 §4): the effective-rate matrix.

For every ordered pair (i, j) an independent experiment: a saturated source at probe i
sends to probe j through the orbiter(s), uplink only while i sees an orbiter, downlink
only while j does, both at ``link_rate_bps``; effective rate = bits delivered to j /
duration. Methods (``RELAY_METHODS``):

- "min-plus" (one orbiter): exact tandem fluid queue. With A(s) the bits uplinked by s
  (rate x contact time of i, delayed by the uplink light time) and S(s) the downlink
  capacity offered by s (rate x contact time of j), the bits delivered by T are
  D = min_{s <= T'} [A(s) + S(T') - S(s)], T' = T - downlink light time (Reich's formula
  for a work-conserving server; the minimum is attained at a window edge).
- "cgr": contact graph routing over any number of orbiters (routing.cgr_delivered_bits,
  every pair at once by cgr_matrix.cgr_matrix).
- "fluid", "bundle": the SimPy engine, one Environment per pair (for cross-checks and
  the benchmark).
- "auto": "min-plus" with one orbiter, else "cgr".

Why i -> j differs from j -> i: D <= rate x min(p_i, p_j) x T always (neither hop can
carry more than its contact time), with equality only if every uplinked bit finds
downlink time later in the run. What is lost depends on the order of the windows: the
destination's contacts before the source's first one carry nothing, and bits uplinked
after the destination's last usable contact stay at the orbiter. Swapping the roles
swaps which probe's early and late windows are wasted, so the two directions differ.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np

from relaysim.network.cgr_matrix import cgr_matrix
from relaysim.network.contacts import contact_time_s, union_windows, visible_fraction
from relaysim.network.engine import EngineSpec, NetworkEngine, SourceSpec
from relaysim.network.min_plus import min_plus_matrix
from relaysim.network.records import PairRate, RelayMatrix
from relaysim.network.routing import orbiters_of, probes_of
from relaysim.physics.registry import lookup
from relaysim.physics.workers import fork_pool, usable_workers


def as_pair_windows(windows: Mapping, orbiter: str = "relay") -> dict[tuple[str, str], np.ndarray]:
    """Accept {probe: (K, 2)} (one orbiter, named ``orbiter``) or {(orbiter, probe): (K, 2)}.

    Parameters
    ----------
    windows : mapping
        {probe: (K, 2)} or {(orbiter, probe): (K, 2)} windows [s] (a key that is not a
        tuple is a probe of ``orbiter``).
    orbiter : str, default "relay"
        The orbiter of the str keys.

    Returns
    -------
    dict of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) float windows [s].
    """
    out = {}
    for key, w in windows.items():
        k = key if isinstance(key, tuple) else (orbiter, key)
        out[k] = np.asarray(w, dtype=float).reshape(-1, 2)
    return out


def min_plus_delivered_bits(
    src_windows: np.ndarray,
    dst_windows: np.ndarray,
    rate_bps: float,
    duration_s: float,
    owlt_up_s: float = 0.0,
    owlt_down_s: float = 0.0,
) -> float:
    """Exact delivered bits of the one-orbiter tandem fluid queue (module docstring).

    Parameters
    ----------
    src_windows : numpy.ndarray
        (K, 2) windows [s] of the source probe with the orbiter, sorted and disjoint.
    dst_windows : numpy.ndarray
        (K, 2) windows [s] of the destination probe with the orbiter, sorted and disjoint.
    rate_bps : float
        Rate of both hops [bit/s].
    duration_s : float
        Run length T [s].
    owlt_up_s : float, default 0.0
        Source -> orbiter one-way light time [s].
    owlt_down_s : float, default 0.0
        Orbiter -> destination one-way light time [s].

    Returns
    -------
    float
        Bits delivered to the destination by duration_s [bit] (0 if duration_s <=
        owlt_down_s).
    """
    t_end = duration_s - owlt_down_s
    if t_end <= 0:
        return 0.0
    cand = np.concatenate([[0.0, t_end], src_windows.ravel() + owlt_up_s, dst_windows.ravel()])
    s = cand[(cand >= 0) & (cand <= t_end)]
    arrived = rate_bps * contact_time_s(src_windows, np.maximum(s - owlt_up_s, 0.0))
    arrived = np.where(s >= owlt_up_s, arrived, 0.0)
    served = rate_bps * contact_time_s(dst_windows, s)
    served_end = rate_bps * float(contact_time_s(dst_windows, t_end))
    return float(np.min(arrived + served_end - served))


def _matrix_lookup(m, probes):
    """The pair function of a method that builds the whole (P, P) matrix m first."""
    index = {q: k for k, q in enumerate(probes)}
    return lambda _w, i, j, *_: (float(m[index[i], index[j]]), 0)


def _min_plus_whole(w, probes, orbs, rate, duration_s, owlt):
    """Method "min-plus": the (P, P) bits of every pair at once (min_plus.min_plus_matrix)."""
    if len(orbs) != 1:
        raise ValueError(f"relay method 'min-plus' needs exactly one orbiter (got {orbs})")
    o = orbs[0]
    empty = np.zeros((0, 2))
    lt = [owlt.get((o, q), 0.0) for q in probes]
    return min_plus_matrix([w.get((o, q), empty) for q in probes], rate, duration_s, lt, lt)


def _cgr_whole(w, probes, orbs, rate, duration_s, owlt):
    """Method "cgr": the (P, P) bits of every pair at once (cgr_matrix.cgr_matrix; light
    time not modelled)."""
    return cgr_matrix(w, probes, orbs, rate, rate, duration_s)[0]


WHOLE_MATRIX_METHODS = {"min-plus": _min_plus_whole, "cgr": _cgr_whole}
"""The methods that compute the whole (P, P) matrix at once, ``(windows, probes,
orbiters, rate_bps, duration_s, owlt) -> (P, P) bits``; they may run in a background
process (:func:`start_relay_matrix`)."""


def _whole(method):
    """The builder of a whole-matrix method: its matrix, looked up pair by pair."""
    return lambda w, probes, *rest: _matrix_lookup(
        WHOLE_MATRIX_METHODS[method](w, probes, *rest), probes
    )


def _pair_engine(fidelity):
    def run(w, i, j, orbs, rate, duration_s, owlt, bundle_bits):
        spec = EngineSpec(
            sources=(SourceSpec(i, math.inf, j, math.inf, dict.fromkeys(orbs, rate)),),
            windows={k: v for k, v in w.items() if k[1] in (i, j)},
            owlt_s=owlt,
            earth_rate_bps=0.0,
            earth_windows=None,
            earth_owlt_s=0.0,
            downlink_rate_bps=rate,
            routing="earliest-delivery",
            fidelity=fidelity,
            bundle_bits=bundle_bits,
            event_log=False,
            orbiters=tuple(orbs),
        )
        eng = NetworkEngine(spec)
        eng.run(duration_s)
        return sum(link.arrived_bits for link in eng.downlinks.values()), eng.env.event_count

    return run


def _pair_by_pair(pair):
    """A method computed pair by pair: its builder ignores the whole plan."""
    return lambda *_plan: pair


RELAY_METHODS = {
    "min-plus": _whole("min-plus"),
    "cgr": _whole("cgr"),
    "fluid": _pair_by_pair(_pair_engine("fluid")),
    "bundle": _pair_by_pair(_pair_engine("bundle")),
}
"""Method -> ``build(windows, probes, orbiters, rate_bps, duration_s, owlt)``, which returns
the pair function ``(windows, i, j, orbiters, rate_bps, duration_s, owlt, bundle_bits) ->
(delivered bits, SimPy events)``; "min-plus" and "cgr" build the whole matrix first."""


def relay_matrix(
    windows: Mapping,
    link_rate_bps: float,
    duration_s: float,
    method: str = "auto",
    owlt: Mapping[tuple[str, str], float] | None = None,
    bundle_bits: float = 1000.0,
    probes: list[str] | None = None,
) -> RelayMatrix:
    """Effective rates for every ordered probe pair (seed 003 §4, Tables 4-9).

    Parameters
    ----------
    windows : mapping
        {probe: (K, 2)} for one orbiter or {(orbiter, probe): (K, 2)} [s].
    link_rate_bps : float
        Rate of both hops [bit/s], > 0.
    duration_s : float
        Run length [s], > 0.
    method : str, default "auto"
        A key of :data:`RELAY_METHODS`, or "auto": "min-plus" with one orbiter, else
        "cgr".
    owlt : mapping of tuple[str, str] to float, optional
        {(orbiter, probe): one-way light time [s]} (default 0).
    bundle_bits : float, default 1000.0
        Bundle size of the "bundle" method [bit].
    probes : list of str, optional
        The probes to pair, in order; None: every probe of ``windows``, sorted.

    Returns
    -------
    RelayMatrix
        Its pairs carry delivered bits, effective rate [bit/s] and the approximation
        link rate x min(p_i, p_j) (p: visible fraction, union over orbiters).

    Raises
    ------
    ValueError
        If link_rate_bps or duration_s is not > 0, or "min-plus" is asked for with other
        than one orbiter.
    UnknownNameError
        For an unknown ``method``.
    """
    args = (windows, link_rate_bps, duration_s, method, owlt, bundle_bits, probes)
    return start_relay_matrix(*args, background=False)()


BACKGROUND_MIN_PAIRS = 1000
"""A whole-matrix method runs in a background process from this many ordered pairs on
(about 32 probes), where it costs more than starting the process."""


def start_relay_matrix(
    windows: Mapping,
    link_rate_bps: float,
    duration_s: float,
    method: str = "auto",
    owlt: Mapping[tuple[str, str], float] | None = None,
    bundle_bits: float = 1000.0,
    probes: list[str] | None = None,
    background: bool = True,
) -> Callable[[], RelayMatrix]:
    """:func:`relay_matrix`, started: returns ``finish()``, which gives the RelayMatrix.

    With ``background`` (and a whole-matrix method, at least BACKGROUND_MIN_PAIRS pairs,
    and a worker available: Linux and two cores), the matrix is computed in a forked
    worker process while the caller goes on (the network engine runs meanwhile; the
    matrix needs only the windows; :mod:`relaysim.physics.workers`). The worker computes
    exactly what the caller would (the same function on the same arrays). Otherwise the
    work is done here, before this returns.
    ``finish(cancel=True)`` abandons a background matrix (after an error elsewhere).

    Parameters
    ----------
    windows : mapping
        As :func:`relay_matrix`.
    link_rate_bps : float
        Rate of both hops [bit/s], > 0.
    duration_s : float
        Run length [s], > 0.
    method : str, default "auto"
        As :func:`relay_matrix`.
    owlt : mapping of tuple[str, str] to float, optional
        One-way light times [s].
    bundle_bits : float, default 1000.0
        Bundle size of the "bundle" method [bit].
    probes : list of str, optional
        As :func:`relay_matrix`.
    background : bool, default True
        Whether a worker process may be used.

    Returns
    -------
    callable
        ``finish(cancel=False) -> RelayMatrix`` (None when cancelled).

    Raises
    ------
    ValueError, UnknownNameError
        As :func:`relay_matrix` (from ``finish`` for an error in the worker).
    """
    if not link_rate_bps > 0 or not duration_s > 0:
        raise ValueError("link_rate_bps and duration_s must be > 0")
    w = as_pair_windows(windows)
    orbs = orbiters_of(w)
    if method == "auto":
        method = "min-plus" if len(orbs) == 1 else "cgr"
    build = lookup(RELAY_METHODS, method, "relay method")
    probes = probes or probes_of(w)
    owlt = dict(owlt or {})
    plan = (w, probes, orbs, link_rate_bps, duration_s, owlt)
    n_pairs = len(probes) * (len(probes) - 1)
    whole = WHOLE_MATRIX_METHODS.get(method)
    if background and whole and n_pairs >= BACKGROUND_MIN_PAIRS and usable_workers(2):
        pool = fork_pool(1)  # one worker beside this process (physics.workers)
        job = pool.submit(whole, *plan)

        def finish(cancel: bool = False) -> RelayMatrix | None:
            if cancel:
                pool.shutdown(wait=False, cancel_futures=True)
                return None
            try:
                m = job.result()
            finally:
                pool.shutdown()
            return _assemble(_matrix_lookup(m, probes), method, bundle_bits, *plan)

        return finish
    done = _assemble(build(*plan), method, bundle_bits, *plan)
    return lambda cancel=False: None if cancel else done


def _assemble(fn, method, bundle_bits, w, probes, orbs, rate, duration_s, owlt) -> RelayMatrix:
    """The RelayMatrix of the pair function fn (see :data:`RELAY_METHODS`)."""
    p = {
        q: visible_fraction(union_windows([w[(o, q)] for o in orbs if (o, q) in w]), duration_s)
        for q in probes
    }
    pairs, events = [], 0
    for i in probes:
        for j in probes:
            if i == j:
                continue
            bits, n = fn(w, i, j, orbs, rate, duration_s, owlt, bundle_bits)
            events += n
            pairs.append(PairRate(i, j, rate, bits, bits / duration_s, rate * min(p[i], p[j])))
    return RelayMatrix("ok", "", method, duration_s, rate, tuple(pairs), events)
