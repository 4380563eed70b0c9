"""Ages of the bits leaving a fluid FIFO, exactly, from its cumulative curves.

A fluid queue is described by two cumulative curves of bit index: the arrival index
A(t) (the bits that entered, in arrival order) and the head index P(t) (the bits that
have left the head, sent or dropped there). Both are piecewise linear between the
engine's events, so the bit at the head at t arrived at tau*(t) = A^-1(P(t)), and its
age t - tau*(t) is piecewise linear too: :class:`FifoAges` integrates it exactly.

Which index a policy uses (``policies.DropPolicy.head_drops``): under drop-tail the
lost bits are refused arrivals, A = admitted arrivals (accepted - dropped) and P =
departures D; under drop-oldest every arrival is admitted, A = accepted and P = D + L
(L the drops, which leave from the head). The bits sent over an interval are weighted
uniformly in time (the send rate is constant between events).
"""

from __future__ import annotations

import math
from collections import deque

INDEX_RTOL = 1e-10
"""Bit indices agree to this fraction of their size: they are sums over every event of
rate x time, so two ways of summing the same flow differ by rounding (1e5 events at an
index of 1e10 bit: ~1e-1 bit). What is left of an arrival segment within it of the head
is consumed: a sliver of rounding is no bit, and kept it would count as the oldest one."""


class FifoAges:
    """Arrival segments still in a FIFO; the ages of what leaves its head.

    A segment is ``[tau0_s, tau1_s, a0_bits, a1_bits, rate_bps]``: the bits of index
    a0..a1 arrived linearly over [tau0_s, tau1_s] [s]. Segments are contiguous in index;
    an interval with no arrival adds none, one at the same rate extends the last.
    """

    def __init__(self) -> None:
        self._segs: deque[list[float]] = deque()
        self._last_tau_s = 0.0  # arrival time of the last bit of a consumed segment

    def arrive(self, t0_s: float, t1_s: float, a0_bits: float, a1_bits: float) -> None:
        """Bits of index a0..a1 arrived at a constant rate over [t0_s, t1_s].

        t0 = t1: all at once. Nothing is recorded unless a1_bits > a0_bits and
        t1_s >= t0_s.

        Parameters
        ----------
        t0_s, t1_s : float
            Start and end of the arrival interval [s].
        a0_bits, a1_bits : float
            Arrival index before and after it [bit]; a0_bits continues the last segment.
        """
        if not a1_bits > a0_bits or t1_s < t0_s:
            return
        rate = (a1_bits - a0_bits) / (t1_s - t0_s) if t1_s > t0_s else math.nan
        if self._segs:
            last = self._segs[-1]
            if last[1] == t0_s and abs(rate - last[4]) <= 1e-12 * rate:
                last[1], last[3] = t1_s, a1_bits
                return
        self._segs.append([t0_s, t1_s, a0_bits, a1_bits, rate])

    def truncate(self, a_bits: float) -> None:
        """The arrival index fell to a_bits (arrivals refused after the fact).

        Parameters
        ----------
        a_bits : float
            The new arrival index [bit]; the arrivals of index above it are forgotten.
        """
        segs = self._segs
        while segs and segs[-1][2] >= a_bits:
            segs.pop()
        if segs and segs[-1][3] > a_bits:
            last = segs[-1]
            last[1] = self._tau(last, a_bits)
            last[3], last[4] = a_bits, math.nan  # nan: never merged again

    @staticmethod
    def _tau(seg: list[float], p_bits: float) -> float:
        """Arrival time [s] of the bit of index p_bits within segment seg (clamped)."""
        tau0, tau1, a0, a1, _ = seg
        if a1 <= a0:
            return tau1
        return tau0 + min(max((p_bits - a0) / (a1 - a0), 0.0), 1.0) * (tau1 - tau0)

    def _pop_consumed(self, p_bits: float, keep_one: bool) -> None:
        segs = self._segs
        p_bits += INDEX_RTOL * max(abs(p_bits), 1.0)  # see INDEX_RTOL
        while len(segs) > (1 if keep_one else 0) and segs[0][3] <= p_bits:
            self._last_tau_s = segs.popleft()[1]

    def depart(
        self, t0_s: float, t1_s: float, p0_bits: float, p1_bits: float
    ) -> tuple[float, float]:
        """The head index moved linearly from p0 to p1 over [t0_s, t1_s] (t0 = t1: at once).

        Returns the mean and the largest age [s] of the bits that left, the mean weighted
        uniformly in time (NaN, NaN if the head did not move).

        Parameters
        ----------
        t0_s, t1_s : float
            Start and end of the interval [s].
        p0_bits, p1_bits : float
            Head index before and after it [bit].

        Returns
        -------
        mean_age_s : float
            Mean age of the bits that left [s]; NaN if p1_bits <= p0_bits.
        max_age_s : float
            Largest age of the bits that left [s]; NaN if p1_bits <= p0_bits.
        """
        span = p1_bits - p0_bits
        if not span > 0:
            return math.nan, math.nan
        # _pop_consumed and _tau inlined (the same operations, in the same order): this
        # runs at every event that moves a queue's head
        segs, dt = self._segs, t1_s - t0_s
        integral, largest = 0.0, -math.inf
        u, p = 0.0, p0_bits
        while True:
            cut = p + INDEX_RTOL * max(abs(p), 1.0)
            while len(segs) > 1 and segs[0][3] <= cut:
                self._last_tau_s = segs.popleft()[1]
            if not segs:  # head past the last arrival (rounding): the last bit
                age_a = t0_s + u * dt - self._last_tau_s
                age_b = t1_s - self._last_tau_s
                integral += 0.5 * (age_a + age_b) * (1.0 - u)
                largest = max(largest, age_a, age_b)
                break
            tau0, tau1, a0, a1, _ = segs[0]
            p_end = min(p1_bits, a1) if len(segs) > 1 else p1_bits
            u_end = (p_end - p0_bits) / span
            if a1 <= a0:
                tau_a = tau_b = tau1
            else:
                tau_a = tau0 + min(max((p - a0) / (a1 - a0), 0.0), 1.0) * (tau1 - tau0)
                tau_b = tau0 + min(max((p_end - a0) / (a1 - a0), 0.0), 1.0) * (tau1 - tau0)
            age_a = t0_s + u * dt - tau_a
            age_b = t0_s + u_end * dt - tau_b
            integral += 0.5 * (age_a + age_b) * (u_end - u)
            largest = max(largest, age_a, age_b)
            u, p = u_end, p_end
            if p >= p1_bits:
                break
        cut = p1_bits + INDEX_RTOL * max(abs(p1_bits), 1.0)  # _pop_consumed(p1, False)
        while segs and segs[0][3] <= cut:
            self._last_tau_s = segs.popleft()[1]
        return integral, largest

    def clear(self) -> None:
        """The FIFO is empty: forget every arrival (the last one's time is kept)."""
        if self._segs:
            self._last_tau_s = self._segs[-1][1]
            self._segs.clear()

    def oldest_age_s(self, t_s: float, p_bits: float) -> float:
        """Age [s] at t_s of the bit of index p_bits (the head); NaN if none is held.

        Parameters
        ----------
        t_s : float
            Time [s].
        p_bits : float
            The head index [bit]; segments wholly below it are discarded as consumed.

        Returns
        -------
        float
            Age of the head bit [s], or NaN when no arrival beyond p_bits is held.
        """
        self._pop_consumed(p_bits, keep_one=False)
        if not self._segs:
            return math.nan
        return t_s - self._tau(self._segs[0], p_bits)
