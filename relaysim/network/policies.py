"""Named network choices, each a registry keyed by the scenario string.

- ``DROP_POLICIES``: what a full buffer loses, a :class:`DropPolicy` per name.
  "drop-tail": the arriving data that does not fit is refused; what is held stays.
  "drop-oldest": the oldest data held is discarded to make room for the arrival, except
  the bundle being transmitted (it is on the link; only queued bundles, and a bundle
  whose transmission a contact end paused, are evictable), so no link time is wasted.
  An arrival that cannot fit beside the bundle on the link is itself lost (as in
  drop-tail). In the fluid model both policies lose the same amount
  (the level does not depend on which bits leave) but deliver different bits: under
  drop-tail the bit sent at t is the one admitted at A^-1(D(t)), under drop-oldest the
  one that arrived at A^-1(D(t) + L(t)) (A, D, L: cumulative arrivals, departures,
  drops), so drop-oldest delivers fresher data (``buffers.csv`` ``*_delivery_age_s``).
- ``SCHEDULING_POLICIES``: how an orbiter's receiver is shared among the probes in view
  ("independent": one channel per probe, seed 003's assumption; "largest-buffer-first",
  "round-robin": one probe at a time, decided only at the orbiter's contact edges, so
  the fluid model stays exact and free of Zeno switching; a served probe whose buffer
  is empty keeps the receiver, passing its data through).
- ``VISIBILITY_BASES``: which visible fraction p enters seed 003 eq. (7)
  ("best-orbiter": the probe's best single orbiter; "union": any orbiter in view).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from relaysim.network.contacts import union_windows, visible_fraction

# --- drop policies ------------------------------------------------------------------


def _admit_tail(queue: deque, level_bits: float, capacity_bits: float, bits: float, n_busy: int):
    """Drop-tail: the arriving bundle is lost when it does not fit."""
    return level_bits + bits <= capacity_bits, []


def _admit_oldest(queue: deque, level_bits: float, capacity_bits: float, bits: float, n_busy: int):
    """Drop-oldest: queued bundles are evicted oldest first until the arrival fits; the
    first ``n_busy`` bundles of the queue (the one on the link) are never evicted. An
    arrival that cannot fit even with every evictable bundle gone is itself lost, and
    nothing is evicted for it."""
    if level_bits + bits <= capacity_bits:
        return True, []
    busy = [queue[k] for k in range(min(n_busy, len(queue)))]
    if sum(b.bits for b in busy) + bits > capacity_bits:
        return False, []
    for _ in busy:
        queue.popleft()
    evicted = []
    while queue and level_bits + bits > capacity_bits:
        b = queue.popleft()
        evicted.append(b)
        level_bits -= b.bits
    queue.extendleft(reversed(busy))
    return True, evicted


@dataclass(frozen=True)
class DropPolicy:
    """What a full buffer loses.

    Parameters
    ----------
    name : str
        The scenario name ("drop-tail", "drop-oldest").
    head_drops : bool
        Fluid model: True if the lost bits leave from the head of the FIFO (the oldest
        held), False if they are refused arrivals.
    admit : callable
        Bundle model: ``admit(queue, level_bits, capacity_bits, bits, n_busy) ->
        (accept, evicted)``, the rule for one arriving bundle of ``bits`` [bit] at a queue
        holding ``level_bits`` of ``capacity_bits``, whose first ``n_busy`` bundles are on
        the link (not evictable); it pops the evicted bundles from ``queue`` and returns
        them.
    """

    name: str
    head_drops: bool
    admit: Callable


DROP_POLICIES: dict[str, DropPolicy] = {
    "drop-tail": DropPolicy("drop-tail", False, _admit_tail),
    "drop-oldest": DropPolicy("drop-oldest", True, _admit_oldest),
}


# --- shared-receiver scheduling ------------------------------------------------------


def _largest_buffer_first(
    visible: Sequence[str], levels: Mapping[str, float], current: str | None, at_edge: bool
) -> str | None:
    """At each contact edge of the orbiter: the visible probe holding most data (ties:
    the current one, else first in order); between edges the choice stands."""
    if not visible:
        return None
    if current in visible and not at_edge:
        return current
    best = max(visible, key=lambda p: levels[p])  # max keeps the first among ties
    if current in visible and levels[best] <= levels[current]:
        return current
    return best


def _round_robin(
    visible: Sequence[str], levels: Mapping[str, float], current: str | None, at_edge: bool
) -> str | None:
    """The served probe keeps the receiver until its contact ends; then the next visible
    probe in cyclic node order (sorted names) after the current one that holds data,
    else the next visible one."""
    if not visible:
        return None
    if current in visible:
        return current
    order = sorted(visible)
    if current is not None:  # cyclic: the names after the current one come first
        order = [p for p in order if p > current] + [p for p in order if p < current]
    with_data = [p for p in order if levels[p] > 0]
    return with_data[0] if with_data else order[0]


SCHEDULING_POLICIES: dict[str, Callable | None] = {
    "independent": None,
    "largest-buffer-first": _largest_buffer_first,
    "round-robin": _round_robin,
}


# --- visible fraction for the send rate ----------------------------------------------


def _best_orbiter(by_orbiter: Mapping[str, np.ndarray], duration_s: float) -> float:
    return max((visible_fraction(w, duration_s) for w in by_orbiter.values()), default=0.0)


def _union(by_orbiter: Mapping[str, np.ndarray], duration_s: float) -> float:
    return visible_fraction(union_windows(by_orbiter.values()), duration_s)


VISIBILITY_BASES: dict[str, Callable[[Mapping[str, np.ndarray], float], float]] = {
    "best-orbiter": _best_orbiter,
    "union": _union,
}


def send_rate_eq7_bps(visible_fraction_: float, alpha: float, data_rate_bps: float) -> float:
    """Seed 003 eq. (7): send_rate = (1/p + alpha) * data_rate [bit/s].

    Parameters
    ----------
    visible_fraction_ : float
        p, the fraction of the run the probe sees an orbiter, in [0, 1].
    alpha : float
        The margin, >= 0.
    data_rate_bps : float
        Data the probe generates [bit/s].

    Returns
    -------
    float
        The send rate [bit/s]; NaN (never ``inf``) when p = 0: a probe that never sees an
        orbiter has no rate that would clear its buffer, and the network engine then sets
        its link to 0 and says so.
    """
    if not visible_fraction_ > 0:
        return float("nan")
    return (1.0 / visible_fraction_ + alpha) * data_rate_bps
