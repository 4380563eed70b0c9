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

import numpy as np

from relaysim.network.ages import FifoAges
from relaysim.network.buffers import Buffer
from relaysim.network.contacts import contact_time_s, validate_windows
from relaysim.network.policies import DROP_POLICIES
from relaysim.physics.registry import lookup

_SNAP_S = 1e-6  # a level within (1 us x its net rate) of 0 or capacity is at that bound


class FluidBuffer(Buffer):
    """A queue whose level [bit] is piecewise linear in time.

    The parameters are those of :class:`~relaysim.network.buffers.Buffer`, plus the drop
    policy, which here changes not the level (both policies lose the same amount) but
    which bits are lost, and so the ages of the bits sent on (tracked in ``ages``).

    Parameters
    ----------
    name : str
        Its name in the event log ("p1", or "relay:earth" for an orbiter's queue).
    node : str
        The node it lives at.
    dest : str
        The destination of its data ("earth" or a probe).
    capacity_bits : float, default inf
        Capacity [bit], > 0.
    drop_policy : str, default "drop-tail"
        A name in ``policies.DROP_POLICIES``: "drop-tail" (the arrivals that do not fit are
        refused) or "drop-oldest" (the oldest bits held are discarded).

    Attributes
    ----------
    in_bps : float
        Inflow [bit/s] (the offered link rate for a saturated source).
    out_bps : float
        Outflow onto the outgoing link [bit/s].
    drop_bps : float
        Loss rate while full [bit/s].
    ages : FifoAges
        The arrival segments still held, for the ages of what leaves.

    Raises
    ------
    ValueError
        If capacity_bits is not > 0.
    UnknownNameError
        If drop_policy is not a known drop policy (a KeyError and ValueError).
    """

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
        self._track(t0_s, t1_s, a0, p0, a1, p1)

    def _track(self, t0_s: float, t1_s: float, a0, p0, a1, p1) -> None:
        """The arrival index moved a0 -> a1 and the head p0 -> p1 over [t0_s, t1_s]."""
        if a1 == a0 and not p1 > p0:  # nothing arrived or left: nothing to track
            return
        if a1 < a0:
            self.ages.truncate(a1)
        else:
            self.ages.arrive(t0_s, t1_s, a0, a1)
        mean_s, max_s = self.ages.depart(t0_s, t1_s, p0, p1)
        if not math.isnan(mean_s):
            self.tally_delivery_age(self.sent_bits - self._sent_before, mean_s, max_s)

    def set_rates(self, in_bps: float, service_bps: float) -> None:
        """Set the inflow and the offered link rate [bit/s]; derive outflow and loss.

        While the buffer holds data it sends at the link rate; while empty it passes its
        inflow through, up to the link rate; while full it loses the inflow it cannot send
        (``drop_bps``). A saturated source's store takes the link rate as its inflow.

        Parameters
        ----------
        in_bps : float
            Continuous inflow [bit/s] (ignored for a saturated source).
        service_bps : float
            Link rate offered to this queue [bit/s].
        """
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
        """Net rate of change of the level [bit/s]: inflow - outflow - loss."""
        return self.in_bps - self.out_bps - self.drop_bps

    def _advance_impl(self, dt_s: float) -> None:
        acc0, sent0, drop0 = self.accepted_bits, self.sent_bits, self.dropped_bits
        self._sent_before = sent0
        a, s, d = self.in_bps * dt_s, self.out_bps * dt_s, self.drop_bps * dt_s
        self.accepted_bits = acc1 = acc0 + a
        self.sent_bits = sent1 = sent0 + s
        self.dropped_bits = drop1 = drop0 + d
        self.level_bits += a - s - d
        t0 = self.t_ref_s  # the indices as _indices gives them, without the calls
        if self._head_drops:
            self._track(t0, t0 + dt_s, acc0, sent0 + drop0, acc1, sent1 + drop1)
        else:
            self._track(t0, t0 + dt_s, acc0 - drop0, sent0, acc1 - drop1, sent1)

    def time_to_next_s(self) -> float:
        """Time [s] from t_ref_s until the level, linear in time, reaches 0 or capacity.

        Returns
        -------
        float
            level / -net while emptying, (capacity - level) / net while filling [s]; inf
            if the level is constant or already at the bound it moves towards.
        """
        net = self.in_bps - self.out_bps - self.drop_bps  # net_bps
        if net < 0 and self.level_bits > 0:
            return self.level_bits / -net
        if net > 0 and self.level_bits < self.capacity_bits:
            return (self.capacity_bits - self.level_bits) / net
        return math.inf

    def _settle_impl(self, t_s: float) -> tuple[list[str], list]:
        """Snap a level within tolerance of a bound to it; the remainder snapped out of an
        emptying buffer (at most 1 us of its flow, ``_SNAP_S``) leaves as a parcel.

        A bound is an event ("buffer-empty", "buffer-full") only when the flow reached it;
        a level pushed just past it by a parcel of rounding dust (a negative remainder
        into an empty queue) is snapped back without one. Once empty, the queue holds no
        bit, so the age tracker forgets every arrival (the indices agree only to
        rounding, and a leftover sliver would otherwise count as one very old bit).
        """
        net = self.in_bps - self.out_bps - self.drop_bps  # net_bps
        tol = _SNAP_S * max(abs(net), 1.0)
        level, cap = self.level_bits, self.capacity_bits
        if not (
            level < 0
            or (net < 0 and level <= tol)
            or level > cap
            or (net > 0 and level >= cap - tol)
        ):
            return [], []  # no bound reached (the checks below, on the same level)
        kinds, parcels = [], []
        before, self._sent_before = self._indices(), self.sent_bits
        snapped = False
        if self.level_bits < 0 or (net < 0 and self.level_bits <= tol):
            self.sent_bits += self.level_bits  # the remainder left with the outflow
            if self.level_bits != 0:
                parcels.append(self.level_bits)
            self.level_bits = 0.0
            snapped = True
            if net < 0:
                kinds.append("buffer-empty")
        cap = self.capacity_bits
        if self.level_bits > cap or (net > 0 and self.level_bits >= cap - tol):
            self.dropped_bits += self.level_bits - cap
            self.level_bits = cap
            snapped = True
            if net > 0:
                kinds.append("buffer-full")
        if snapped:
            self._track_ages(t_s, t_s, before)
            if self.level_bits == 0:
                self.ages.clear()
        return kinds, parcels

    def receive(self, parcel: float, t_s: float) -> None:
        """Bits arriving all at once at t_s (a remainder snapped out upstream).

        The state is first advanced to t_s; the bits are accepted whole, and a later
        settle resolves a level pushed past a bound.

        Parameters
        ----------
        parcel : float
            The amount arriving [bit].
        t_s : float
            The arrival time [s].
        """
        self.advance_to(t_s)
        bits = parcel
        before = self._indices()
        self.accepted_bits += bits
        self.level_bits += bits
        (a0, _), (a1, _) = before, self._indices()
        if a1 < a0:
            self.ages.truncate(a1)
        else:
            self.ages.arrive(t_s, t_s, a0, a1)

    def oldest_held_age_s(self, t_s: float) -> float:
        """Age [s] in this buffer of the oldest bit held at t_s; NaN if empty.

        Parameters
        ----------
        t_s : float
            The time [s]; the buffer has been brought to it (:meth:`advance_to`).

        Returns
        -------
        float
            The age of the bit at the head of the FIFO [s]; NaN if the level is not > 0.
        """
        if not self.level_bits > 0:
            return math.nan
        return self.ages.oldest_age_s(t_s, self._indices()[1])


def fluid_peak_closed_form(
    windows: np.ndarray,
    duration_s: float,
    data_rate_bps: float,
    send_rate_bps: float,
    capacity_bits: float = math.inf,
) -> tuple[float, float]:
    """Peak and final level [bit] of one probe buffer, directly from its windows.

    The buffer starts empty, fills at data_rate_bps, drains at send_rate_bps while in a
    window. The level is the reflection of the net input X(t) = g t - r T_c(t) (g the
    data rate, r the send rate, T_c the contact time so far) at 0 (and at
    capacity_bits): L = X - min_{s<=t} X(s) for an infinite buffer, and a clip per
    segment for a finite one (the slope is constant between window edges).

    Parameters
    ----------
    windows : array_like (K, 2)
        Contact windows [start_s, end_s] [s] on [0, duration_s].
    duration_s : float
        Run length [s].
    data_rate_bps : float
        Data generated [bit/s] (g).
    send_rate_bps : float
        Link rate while in a window [bit/s] (r).
    capacity_bits : float, default inf
        Capacity [bit].

    Returns
    -------
    peak_bits : float
        The largest level over [0, duration_s] [bit].
    final_bits : float
        The level at duration_s [bit].

    Raises
    ------
    ValueError
        If the windows are not a valid (K, 2) plan inside [0, duration_s]
        (:func:`~relaysim.network.contacts.validate_windows`).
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
