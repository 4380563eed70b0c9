"""Routing: which orbiter a probe hands its data to, and contact graph routing (CGR).

``ROUTE_CHOICES`` (the scenario's ``routing`` string, used by the SimPy engine at every
event): among the orbiters a probe sees now,
- "first-visible": the first in orbiter order;
- "earliest-delivery": the one whose onward link (to Earth, or to the destination
  probe) is available soonest (ties: orbiter order). Volume is not accounted here.

:func:`cgr_delivered_bits` is the volume-aware contact graph routing of a saturated bulk
transfer probe i -> orbiter(s) -> probe j (like ION's CGR): the time-expanded contact
graph is cut at every window edge into elementary intervals, so that each
sub-contact lies wholly before, after, or at the same time as any other; data sent in an
interval takes the route with the earliest delivery (hop count as tie-break, equal here
for two-hop routes; then orbiter order) among contacts with volume left, and that volume
is deducted. Within one interval an orbiter forwards what it receives (cut-through of a
fluid), so with one orbiter this equals the exact tandem-queue result.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Route:
    """A routing choice: which of the orbiters a probe sees now it hands its data to.

    Parameters
    ----------
    name : str
        The scenario name.
    choose : callable
        ``choose(candidates, next_onward_s) -> orbiter or None``: candidates in orbiter
        order; ``next_onward_s(orbiter)`` the earliest time [s] that orbiter's onward link
        is available.
    uses_onward : bool
        True if ``choose`` reads ``next_onward_s``, so that the engine re-decides it at the
        onward links' contact edges too, not only at the probe's own.
    """

    name: str
    choose: Callable[[Sequence[str], Callable[[str], float]], str | None]
    uses_onward: bool


def _first_visible(cands: Sequence[str], next_onward_s: Callable[[str], float]) -> str | None:
    return cands[0] if cands else None


def _earliest_delivery(cands: Sequence[str], next_onward_s: Callable[[str], float]) -> str | None:
    if not cands:
        return None
    return min(cands, key=next_onward_s)  # min keeps the first among ties


ROUTE_CHOICES: dict[str, Route] = {
    "first-visible": Route("first-visible", _first_visible, False),
    "earliest-delivery": Route("earliest-delivery", _earliest_delivery, True),
}


def elementary_intervals(plans: Sequence[np.ndarray], duration_s: float) -> np.ndarray:
    """The cut of [0, duration_s] at every window edge of every plan.

    Parameters
    ----------
    plans : sequence of numpy.ndarray
        Contact windows, each (K, 2) [s].
    duration_s : float
        Length of the run [s].

    Returns
    -------
    numpy.ndarray
        Breakpoints (M+1,) [s], sorted and unique: 0, duration_s and every edge inside.
    """
    edges = [np.array([0.0, duration_s])] + [np.asarray(w, float).ravel() for w in plans]
    t = np.unique(np.concatenate(edges))
    return t[(t >= 0) & (t <= duration_s)]


def covered(windows: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Which intervals [t_k, t_k+1] of a cut lie inside one of the windows.

    Decided by index, not by arithmetic: interval k is covered when some window has
    start <= t_k and t_k+1 <= end, so a window edge that is a cut point counts exactly
    (no rounding of contact-time differences).

    Parameters
    ----------
    windows : numpy.ndarray
        (K, 2) [start_s, end_s] windows [s]; edges inside [t_0, t_M] must be cut points.
    t : numpy.ndarray
        (M+1,) sorted, unique cut points [s] (:func:`elementary_intervals`).

    Returns
    -------
    numpy.ndarray
        (M,) bool.
    """
    w = np.asarray(windows, dtype=float).reshape(-1, 2)
    n = len(t)
    opened = np.bincount(np.searchsorted(t, w[:, 0]), minlength=n + 1)
    closed = np.bincount(np.searchsorted(t, w[:, 1]), minlength=n + 1)
    return np.cumsum(opened - closed)[: max(n - 1, 0)] > 0


def cgr_delivered_bits(
    up_windows: Mapping[str, np.ndarray],
    down_windows: Mapping[str, np.ndarray],
    uplink_rate_bps: float,
    downlink_rate_bps: float,
    duration_s: float,
) -> tuple[float, dict[str, float]]:
    """Bits a saturated source delivers through orbiters by duration_s, routed by CGR.

    The source has one transmitter (one orbiter at a time); see the module docstring for
    the routing rule.

    Parameters
    ----------
    up_windows : mapping of str to numpy.ndarray
        Orbiter -> (K, 2) [s] windows of the source probe.
    down_windows : mapping of str to numpy.ndarray
        Orbiter -> (K, 2) [s] windows of the destination probe.
    uplink_rate_bps : float
        Source -> orbiter rate [bit/s].
    downlink_rate_bps : float
        Orbiter -> destination rate [bit/s].
    duration_s : float
        Length of the run [s].

    Returns
    -------
    delivered_bits : float
        Bits that reached the destination by duration_s [bit].
    carried : dict of str to float
        Bits carried by each orbiter [bit].
    """
    orbiters = sorted(set(up_windows) | set(down_windows))
    t = elementary_intervals([*up_windows.values(), *down_windows.values()], duration_s)
    length = np.diff(t)
    m = len(length)
    empty = np.zeros((0, 2))
    up_arr = {o: covered(up_windows.get(o, empty), t) for o in orbiters}
    any_up = np.zeros(m, bool)
    for o in orbiters:
        any_up |= up_arr[o]
    # the greedy walk below is sequential: Python lists, not numpy scalars (5x faster)
    up = {o: u.tolist() for o, u in up_arr.items()}
    res = {
        o: (downlink_rate_bps * length * covered(down_windows.get(o, empty), t)).tolist()
        for o in orbiters
    }
    volume = (uplink_rate_bps * length).tolist()
    ptr = dict.fromkeys(orbiters, 0)
    carried = dict.fromkeys(orbiters, 0.0)
    for k in np.flatnonzero(any_up).tolist():
        vol = volume[k]
        cands = [o for o in orbiters if up[o][k]]
        while vol > 0:
            best, best_m = None, m
            for o in cands:
                j = max(ptr[o], k)
                r = res[o]
                while j < m and r[j] <= 0:
                    j += 1
                ptr[o] = j  # everything in [max(ptr, k), j) is used up
                if j < best_m:
                    best, best_m = o, j
            if best is None:
                break
            a = min(vol, res[best][best_m])
            res[best][best_m] -= a
            vol -= a
            carried[best] += a
    return float(sum(carried.values())), carried


def orbiters_of(windows: Mapping[tuple[str, str], np.ndarray]) -> list[str]:
    """The orbiters of a contact plan, sorted.

    Parameters
    ----------
    windows : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) [s] windows.

    Returns
    -------
    list of str
        The orbiter names.
    """
    return sorted({o for o, _ in windows})


def probes_of(windows: Mapping[tuple[str, str], np.ndarray]) -> list[str]:
    """The probes of a contact plan, sorted.

    Parameters
    ----------
    windows : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) [s] windows.

    Returns
    -------
    list of str
        The probe names.
    """
    return sorted({p for _, p in windows})


__all__ = [
    "ROUTE_CHOICES",
    "Route",
    "cgr_delivered_bits",
    "covered",
    "elementary_intervals",
    "orbiters_of",
    "probes_of",
]
