"""Fidelity "fluid": the link (a piecewise-constant rate with light time) and the source.

See :mod:`relaysim.network.fluid` for the fluid model and its buffer.
"""

from __future__ import annotations

import math
from collections import deque

from relaysim.network.links import Link


class FluidLink(Link):
    """A hop carrying a piecewise-constant rate; changes reach the far end owlt_s later.

    A parcel (a remainder snapped out of the sending buffer, at most 1 us of its flow)
    crosses at once, so that every bit stays accounted for.

    The parameters are those of :class:`~relaysim.network.buffers.Link`; what crosses is
    the sending buffer's outflow (``dep_bps``), and the light time delays only its
    changes.

    Parameters
    ----------
    src : str
        The sending node.
    dst : str
        The receiving node.
    rate_bps : float
        Link rate [bit/s], finite and >= 0.
    owlt_s : float, default 0.0
        One-way light time [s], >= 0: the delay of a rate change, not of a parcel.
    windows : ndarray (K, 2), optional
        Contact windows [start_s, end_s] [s]; None: always available (an empty array:
        never).

    Raises
    ------
    ValueError
        If rate_bps is negative or not finite, or owlt_s is not >= 0.
    """

    def __init__(self, src, dst, rate_bps, owlt_s=0.0, windows=None):
        super().__init__(src, dst, rate_bps, owlt_s, windows)
        self._pending: deque[tuple[float, float]] = deque()  # (t_s, new arrival rate)
        self._at_once: list[float] = []

    def set_departure(self, rate_bps: float, t_s: float) -> None:
        """The departure rate [bit/s] from t_s on; it arrives owlt_s later.

        The link is first integrated to t_s. With owlt_s = 0 the arrival rate changes at
        once; otherwise the change is queued until :meth:`settle` at t_s + owlt_s. An
        unchanged rate changes nothing.

        Parameters
        ----------
        rate_bps : float
            The new departure rate [bit/s].
        t_s : float
            The time it takes effect [s].
        """
        if rate_bps == self.dep_bps:
            return
        self.advance_to(t_s)
        self.dep_bps = rate_bps
        if self.owlt_s == 0:
            self.arr_bps = rate_bps
        else:
            self._pending.append((t_s + self.owlt_s, rate_bps))

    def _advance_impl(self, dt_s: float) -> None:
        self.departed_bits += self.dep_bps * dt_s
        self.arrived_bits += self.arr_bps * dt_s

    def send(self, parcel: float, t_s: float) -> None:
        """A remainder of ``parcel`` bits leaving at t_s; it arrives at once.

        It is counted as departed and arrived at t_s (no light time), and handed on by the
        next :meth:`settle`.

        Parameters
        ----------
        parcel : float
            The remainder [bit].
        t_s : float
            The departure time [s].
        """
        self.advance_to(t_s)
        self.departed_bits += parcel
        self.arrived_bits += parcel
        self._at_once.append(parcel)

    def next_arrival_s(self) -> float:
        """Time [s] of the next arrival: now if a remainder waits, else the next rate change.

        Returns
        -------
        float
            t_ref_s if a parcel is waiting to be handed on; else the time the next queued
            departure-rate change reaches the far end [s]; inf if none.
        """
        if self._at_once:
            return self.t_ref_s
        return self._pending[0][0] if self._pending else math.inf

    def settle(self, t_s: float) -> list[float]:
        """Apply the arrival-rate changes due by t_s (``arr_bps``); return the arrivals.

        The changes due by t_s (within a relative 1e-12) take effect in order; the bits
        arrived are counted as if each had switched the rate at its own time, so that
        they stay exact when the call comes a little before or after it.

        Parameters
        ----------
        t_s : float
            The event time [s].

        Returns
        -------
        list of float
            The parcels that arrive (remainders sent at once) [bit], in sending order.
        """
        self.advance_to(t_s)
        tol = 1e-12 * max(1.0, abs(t_s))
        while self._pending and self._pending[0][0] <= t_s + tol:
            t_change, rate = self._pending.popleft()
            self.arrived_bits += (rate - self.arr_bps) * (t_s - t_change)
            self.arr_bps = rate
        out, self._at_once = self._at_once, []
        return out


class FluidSource:
    """A probe's data as a constant rate [bit/s] (math.inf: saturated, the buffer then
    takes what its link offers). It makes no parcels.

    Parameters
    ----------
    src : str
        The probe.
    dst : str
        The destination of its data.
    data_rate_bps : float
        Data generated [bit/s], >= 0 or math.inf.
    bundle_bits : float, optional
        Unused: the fluid has no bundles (the same signature as ``BundleSource``).

    Attributes
    ----------
    inflow_bps : float
        data_rate_bps, the inflow of the probe's store [bit/s].
    """

    makes_parcels = False
    """It makes no parcels (the engine neither settles it nor keeps a timer for it)."""

    def __init__(self, src: str, dst: str, data_rate_bps: float, bundle_bits: float = 0.0):
        self.src, self.dst = src, dst
        self.inflow_bps = float(data_rate_bps)

    def next_creation_s(self) -> float:
        """Inf: a continuous source has no events.

        Returns
        -------
        float
            math.inf.
        """
        return math.inf

    def settle(self, t_s: float) -> list:
        """No parcels: a continuous source feeds its buffer's inflow.

        Parameters
        ----------
        t_s : float
            The event time [s] (unused).

        Returns
        -------
        list
            An empty list.
        """
        return []

    def make(self, t_s: float) -> None:  # pragma: no cover - a fluid buffer never asks
        """Refuse to make a parcel on demand: a fluid buffer never asks for one.

        Parameters
        ----------
        t_s : float
            The time [s] (unused).

        Raises
        ------
        RuntimeError
            Always: a fluid source makes no parcels.
        """
        raise RuntimeError("a fluid source makes no parcels")
