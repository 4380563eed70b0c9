"""Fidelity "fluid": data as a continuous amount, exact with events only at rate changes.

Between events every rate is constant, so every buffer level is linear in time; the
only internal events are the instants a buffer empties or fills (and, with light time,
the instants a rate change reaches the far end of a link). A buffer serves at its link
rate while it holds data, and passes its inflow through (up to the link rate) while
empty; when full it loses what it cannot pass. Drop-tail and drop-oldest lose the same
amount (the level does not depend on which bits leave) but not the same bits: drop-tail
refuses the arrivals, drop-oldest discards the oldest held, so the bits it sends on
are younger. Each buffer tracks the ages of the bits it sends exactly from its
cumulative curves (:mod:`relaysim.network.ages`).

:func:`fluid_peak_closed_form` is the independent reference: the Skorokhod reflection of
the net input of one probe buffer, computed directly from the windows without SimPy.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from relaysim.network.ages import FifoAges
from relaysim.network.buffers import Buffer, Link
from relaysim.network.contacts import contact_time_s, validate_windows
from relaysim.network.policies import DROP_POLICIES
from relaysim.physics.registry import lookup

_SNAP_S = 1e-6  # a level within (1 us x its net rate) of 0 or capacity is at that bound


class FluidBuffer(Buffer):
    """A queue whose level [bit] is piecewise linear in time."""

    def __init__(
        self,
        name: str,
        node: str,
        dest: str,
        capacity_bits: float = math.inf,
        drop_policy: str = "drop-tail",
    ):
        super().__init__(name, node, dest, capacity_bits)
        self._head_drops = lookup(DROP_POLICIES, drop_policy, "drop policy").head_drops
        self.in_bps = 0.0
        self.out_bps = 0.0
        self.drop_bps = 0.0
        self.ages = FifoAges()
        self._sent_before = 0.0

    def _indices(self) -> tuple[float, float]:
        """(arrival index, head index) [bit] of the FIFO under the drop policy."""
        if self._head_drops:
            return self.accepted_bits, self.sent_bits + self.dropped_bits
        return self.accepted_bits - self.dropped_bits, self.sent_bits

    def _track_ages(self, t0_s: float, t1_s: float, before: tuple[float, float]) -> None:
        """Feed the index motion since ``before`` to the age tracker."""
        (a0, p0), (a1, p1) = before, self._indices()
        if a1 < a0:
            self.ages.truncate(a1)
        else:
            self.ages.arrive(t0_s, t1_s, a0, a1)
        mean_s, max_s = self.ages.depart(t0_s, t1_s, p0, p1)
        if not math.isnan(mean_s):
            self.tally_delivery_age(self.sent_bits - self._sent_before, mean_s, max_s)

    def set_rates(self, in_bps: float, service_bps: float) -> None:
        """Set the inflow and the offered link rate [bit/s]; derive outflow and loss."""
        self.service_bps = float(service_bps)
        self.in_bps = self.service_bps if self.saturated else float(in_bps)
        if self.level_bits > 0:
            self.out_bps = self.service_bps
        else:
            self.out_bps = min(self.in_bps, self.service_bps)
        full = self.level_bits >= self.capacity_bits
        self.drop_bps = max(self.in_bps - self.out_bps, 0.0) if full else 0.0

    @property
    def net_bps(self) -> float:
        return self.in_bps - self.out_bps - self.drop_bps

    def _advance_impl(self, dt_s: float) -> None:
        before, self._sent_before = self._indices(), self.sent_bits
        a, s, d = self.in_bps * dt_s, self.out_bps * dt_s, self.drop_bps * dt_s
        self.accepted_bits += a
        self.sent_bits += s
        self.dropped_bits += d
        self.level_bits += a - s - d
        self._track_ages(self.t_ref_s, self.t_ref_s + dt_s, before)

    def time_to_next_s(self) -> float:
        net = self.net_bps
        if net < 0 and self.level_bits > 0:
            return self.level_bits / -net
        if net > 0 and self.level_bits < self.capacity_bits:
            return (self.capacity_bits - self.level_bits) / net
        return math.inf

    def _settle_impl(self, t_s: float) -> tuple[list[str], list]:
        kinds = []
        before, self._sent_before = self._indices(), self.sent_bits
        net = self.net_bps
        tol = _SNAP_S * max(abs(net), 1.0)
        if self.level_bits < 0 or (net < 0 and self.level_bits <= tol):
            self.sent_bits += self.level_bits  # the remainder left with the outflow
            self.level_bits = 0.0
            kinds.append("buffer-empty")
        cap = self.capacity_bits
        if self.level_bits > cap or (net > 0 and self.level_bits >= cap - tol):
            self.dropped_bits += self.level_bits - cap
            self.level_bits = cap
            kinds.append("buffer-full")
        if kinds:
            self._track_ages(t_s, t_s, before)
        return kinds, []

    def inject(self, t_s: float, bits: float) -> None:
        """Bits arriving all at once at t_s (a remainder snapped out upstream); a later
        settle resolves a level pushed past a bound."""
        before = self._indices()
        self.accepted_bits += bits
        self.level_bits += bits
        (a0, _), (a1, _) = before, self._indices()
        if a1 < a0:
            self.ages.truncate(a1)
        else:
            self.ages.arrive(t_s, t_s, a0, a1)

    def oldest_held_age_s(self, t_s: float) -> float:
        """Age [s] in this buffer of the oldest bit held at t_s; NaN if empty."""
        if not self.level_bits > 0:
            return math.nan
        return self.ages.oldest_age_s(t_s, self._indices()[1])


class FluidLink(Link):
    """A hop carrying a piecewise-constant rate; changes reach the far end owlt_s later."""

    def __init__(self, src, dst, rate_bps, owlt_s=0.0, windows=None):
        super().__init__(src, dst, rate_bps, owlt_s, windows)
        self.dep_bps = 0.0
        self.arr_bps = 0.0
        self._pending: deque[tuple[float, float]] = deque()  # (t_s, new arrival rate)

    def set_departure(self, rate_bps: float, t_s: float) -> None:
        if rate_bps == self.dep_bps:
            return
        self.dep_bps = rate_bps
        if self.owlt_s == 0:
            self.arr_bps = rate_bps
        else:
            self._pending.append((t_s + self.owlt_s, rate_bps))

    def _advance_impl(self, dt_s: float) -> None:
        self.departed_bits += self.dep_bps * dt_s
        self.arrived_bits += self.arr_bps * dt_s

    def next_arrival_s(self) -> float:
        return self._pending[0][0] if self._pending else math.inf

    def settle(self, t_s: float) -> bool:
        """Apply the arrival-rate changes due by t_s; True if any."""
        tol = 1e-12 * max(1.0, abs(t_s))
        changed = False
        while self._pending and self._pending[0][0] <= t_s + tol:
            self.arr_bps = self._pending.popleft()[1]
            changed = True
        return changed


def fluid_peak_closed_form(
    windows: np.ndarray,
    duration_s: float,
    data_rate_bps: float,
    send_rate_bps: float,
    capacity_bits: float = math.inf,
) -> tuple[float, float]:
    """Peak and final level [bit] of one probe buffer, directly from its windows.

    windows (K, 2) [s] on [0, duration_s]; the buffer starts empty, fills at
    data_rate_bps, drains at send_rate_bps while in a window. The level is the reflection
    of the net input X(t) = g t - r T_c(t) (T_c the contact time so far) at 0 (and at
    capacity_bits): L = X - min_{s<=t} X(s) for an infinite buffer, and a clip per
    segment for a finite one (the slope is constant between window edges).
    Returns (peak_bits, final_bits).
    """
    w = validate_windows(windows, duration_s)
    t = np.unique(np.concatenate([[0.0, duration_s], w.ravel()]))
    inc = data_rate_bps * np.diff(t) - send_rate_bps * np.diff(contact_time_s(w, t))
    if math.isinf(capacity_bits):
        x = np.concatenate([[0.0], np.cumsum(inc)])
        level = x - np.minimum.accumulate(x)
        return float(level.max()), float(level[-1])
    level = peak = 0.0
    for d in inc:
        level = min(max(level + d, 0.0), capacity_bits)
        peak = max(peak, level)
    return float(peak), float(level)
