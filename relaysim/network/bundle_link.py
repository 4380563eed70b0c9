"""Fidelity "bundle": the source that makes bundles and the link that carries them whole.

See :mod:`relaysim.network.bundle` for the bundle model and its queue.
"""

from __future__ import annotations

import math
from collections import deque

from relaysim.network.bundle import Bundle
from relaysim.network.links import Link


class BundleSource:
    """Creates bundles from a constant data rate [bit/s]: the n-th at n * bits / rate [s].

    A saturated source (rate math.inf) makes no bundles on its own: its queue asks for one
    (:meth:`make`) whenever it is served and empty. A rate <= 0 makes none.

    Parameters
    ----------
    src : str
        The probe.
    dst : str
        The destination of its data.
    data_rate_bps : float
        Data generated [bit/s], >= 0 or math.inf.
    bundle_bits : float
        Bundle size [bit], > 0.

    Attributes
    ----------
    count : int
        Bundles made so far (on schedule or on demand).

    Raises
    ------
    ValueError
        If bundle_bits is not > 0.
    """

    inflow_bps = 0.0
    """No continuous inflow: the data comes as bundles."""

    makes_parcels = True
    """It makes bundles (the engine settles it and keeps a timer for the next one)."""

    def __init__(self, src: str, dst: str, data_rate_bps: float, bundle_bits: float):
        if not bundle_bits > 0:
            raise ValueError(f"bundle_bits must be > 0 (got {bundle_bits})")
        self.src, self.dst = src, dst
        self.data_rate_bps = float(data_rate_bps)
        self.bundle_bits = float(bundle_bits)
        self.count = 0

    def next_creation_s(self) -> float:
        """Creation time [s] of the next bundle; inf for a saturated or silent source.

        Returns
        -------
        float
            (count + 1) * bundle_bits / data_rate_bps [s]; inf if the rate is <= 0 or
            infinite.
        """
        if self.data_rate_bps <= 0 or math.isinf(self.data_rate_bps):
            return math.inf
        return (self.count + 1) * self.bundle_bits / self.data_rate_bps

    def settle(self, t_s: float) -> list[Bundle]:
        """The bundles completed by t_s, in creation order.

        Parameters
        ----------
        t_s : float
            The time [s]; a bundle due within a relative 1e-12 of it is included.

        Returns
        -------
        list of Bundle
            The bundles made since the last call, each created (and entered) at its own
            creation time.
        """
        out = []
        tol = 1e-12 * max(1.0, abs(t_s))
        while (t_next := self.next_creation_s()) <= t_s + tol:
            self.count += 1
            out.append(Bundle(self.src, self.dst, self.bundle_bits, t_next, t_next))
        return out

    def make(self, t_s: float) -> Bundle:
        """A bundle made on demand (saturated source).

        Parameters
        ----------
        t_s : float
            The time it is made [s].

        Returns
        -------
        Bundle
            A bundle of bundle_bits created (and entered) at t_s.
        """
        self.count += 1
        return Bundle(self.src, self.dst, self.bundle_bits, t_s, t_s)


class BundleLink(Link):
    """A hop carrying whole bundles; each arrives owlt_s after its last bit left.

    The parameters are those of :class:`~relaysim.network.buffers.Link`; the rate is not
    used here (the sending queue transmits at it), and no continuous rate crosses
    (``dep_bps`` and ``arr_bps`` stay 0). A bundle being transmitted is still in its
    queue's level; it counts as in flight from its last bit on.

    Parameters
    ----------
    src : str
        The sending node.
    dst : str
        The receiving node.
    rate_bps : float
        Link rate [bit/s], finite and >= 0.
    owlt_s : float, default 0.0
        One-way light time [s], >= 0.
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
        self._flying: deque[tuple[float, Bundle]] = deque()

    def send(self, bundle: Bundle, t_s: float) -> None:
        """A bundle whose last bit left at t_s; it arrives owlt_s later.

        Parameters
        ----------
        bundle : Bundle
            The bundle; its bits count in departed_bits now.
        t_s : float
            The time its last bit left [s].
        """
        self.departed_bits += bundle.bits
        self._flying.append((t_s + self.owlt_s, bundle))

    def set_departure(self, rate_bps: float, t_s: float) -> None:
        """Bundles leave whole (:meth:`send`); a continuous rate is always 0 here.

        Parameters
        ----------
        rate_bps : float
            The departure rate [bit/s]; must be 0.
        t_s : float
            The time [s] (unused).

        Raises
        ------
        ValueError
            If rate_bps is not 0.
        """
        if rate_bps != 0:
            raise ValueError(f"a bundle link carries bundles, not a rate (got {rate_bps} bit/s)")

    def next_arrival_s(self) -> float:
        """Time [s] the earliest bundle in flight arrives.

        Returns
        -------
        float
            Its arrival time [s]; inf if none is in flight.
        """
        return self._flying[0][0] if self._flying else math.inf

    def settle(self, t_s: float) -> list[Bundle]:
        """The bundles that have arrived by t_s.

        Parameters
        ----------
        t_s : float
            The event time [s]; an arrival within a relative 1e-12 of it is included.

        Returns
        -------
        list of Bundle
            The bundles arrived, in sending order; their bits count in arrived_bits.
        """
        tol = 1e-12 * max(1.0, abs(t_s))
        out = []
        while self._flying and self._flying[0][0] <= t_s + tol:
            b = self._flying.popleft()[1]
            self.arrived_bits += b.bits
            out.append(b)
        return out
