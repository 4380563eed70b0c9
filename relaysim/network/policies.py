"""Named network choices, each a registry keyed by the scenario string.

- ``DROP_POLICIES``: what a full buffer loses ("drop-tail", "drop-oldest"). In the fluid
  model both lose the same amount (they differ only in which bits); for bundles they
  differ per bundle.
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

import numpy as np

from relaysim.network.contacts import union_windows, visible_fraction


def lookup(registry: Mapping[str, object], name: str, what: str):
    """registry[name], or ValueError listing the valid names of ``what``."""
    try:
        return registry[name]
    except (KeyError, TypeError):
        valid = ", ".join(sorted(registry))
        raise ValueError(f"unknown {what} {name!r}; valid: {valid}") from None


# --- drop policies (bundle fidelity) -------------------------------------------------


def _drop_tail(queue: deque, level_bits: float, capacity_bits: float, bits: float):
    """Arriving bundle lost when it does not fit. Returns (accept, evicted bundles)."""
    return level_bits + bits <= capacity_bits, []


def _drop_oldest(queue: deque, level_bits: float, capacity_bits: float, bits: float):
    """Oldest bundles pushed out until the arrival fits (an arrival larger than the
    whole capacity is itself lost). Returns (accept, evicted bundles)."""
    if bits > capacity_bits:
        return False, []
    evicted = []
    while queue and level_bits + bits > capacity_bits:
        b = queue.popleft()
        evicted.append(b)
        level_bits -= b.bits
    return True, evicted


DROP_POLICIES: dict[str, Callable] = {"drop-tail": _drop_tail, "drop-oldest": _drop_oldest}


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
    probe in cyclic node order that holds data, else the next visible one."""
    if not visible:
        return None
    if current in visible:
        return current
    order = sorted(levels)
    start = order.index(current) + 1 if current in order else 0
    cyc = [order[(start + k) % len(order)] for k in range(len(order))]
    cand = [p for p in cyc if p in visible]
    with_data = [p for p in cand if levels[p] > 0]
    return with_data[0] if with_data else cand[0]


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
    """Seed 003 eq. (7): send_rate = (1/p + alpha) * data_rate [bit/s]; inf when p = 0."""
    if visible_fraction_ <= 0:
        return float("inf")
    return (1.0 / visible_fraction_ + alpha) * data_rate_bps
