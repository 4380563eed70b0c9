"""Links and sinks: the hops data crosses and the destinations it ends at.

The interface is described in :mod:`relaysim.network.buffers`; the fluid and bundle links
are :class:`~relaysim.network.fluid_link.FluidLink` and
:class:`~relaysim.network.bundle_link.BundleLink`.
"""

from __future__ import annotations

import math

import numpy as np


class Link:
    """A directed hop src -> dst: rate [bit/s], one-way light time [s], windows (K, 2) [s]
    or None for always available.

    The base class of :class:`~relaysim.network.fluid.FluidLink` and
    :class:`~relaysim.network.bundle.BundleLink`: it keeps the bit counts; a fidelity adds
    what crosses (a rate, or parcels) and when it arrives.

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

    Attributes
    ----------
    name : str
        "src->dst".
    up : bool
        True while the link is available; starts True only when windows is None (the
        engine flips it at the window edges).
    departed_bits, arrived_bits : float
        Bits that left src and that reached dst [bit].
    dep_bps, arr_bps : float
        Continuous departure rate, and arrival rate at the far end [bit/s] (0 for bundles).
    t_ref_s : float
        The time the continuous rates are integrated to [s].

    Raises
    ------
    ValueError
        If rate_bps is negative or not finite, or owlt_s is not >= 0.
    """

    def __init__(
        self,
        src: str,
        dst: str,
        rate_bps: float,
        owlt_s: float = 0.0,
        windows: np.ndarray | None = None,
    ):
        if not rate_bps >= 0 or not math.isfinite(rate_bps):
            raise ValueError(f"rate_bps must be finite and >= 0 (got {rate_bps}) on {src}->{dst}")
        if not owlt_s >= 0 or not math.isfinite(owlt_s):
            raise ValueError(f"owlt_s must be finite and >= 0 (got {owlt_s}) on {src}->{dst}")
        self.src = src
        self.dst = dst
        self.name = f"{src}->{dst}"
        self.rate_bps = float(rate_bps)
        self.owlt_s = float(owlt_s)
        self.windows = windows
        self.up = windows is None
        self.departed_bits = 0.0
        self.arrived_bits = 0.0
        self.dep_bps = 0.0  # continuous departure rate [bit/s]
        self.arr_bps = 0.0  # continuous arrival rate at the far end [bit/s]
        self.t_ref_s = 0.0

    @property
    def in_flight_bits(self) -> float:
        """Bits that left and have not arrived [bit]."""
        return self.departed_bits - self.arrived_bits

    def advance_to(self, t_s: float) -> None:
        """Integrate the continuous rates up to t_s >= t_ref_s.

        Parameters
        ----------
        t_s : float
            The time to integrate to [s]; a time <= t_ref_s changes nothing.
        """
        dt = t_s - self.t_ref_s
        if dt > 0:
            self._advance_impl(dt)
            self.t_ref_s = t_s

    def _advance_impl(self, dt_s: float) -> None:
        """Fluid links integrate their rates; bundle links move only at events."""

    def next_event_s(self) -> float:
        """Time [s] of the next arrival (a parcel, or a rate change); inf if none.

        Returns
        -------
        float
            :meth:`next_arrival_s` [s].
        """
        return self.next_arrival_s()

    def next_arrival_s(self) -> float:  # pragma: no cover - abstract
        """Time [s] of the next arrival at the far end (abstract).

        Returns
        -------
        float
            The time of the next parcel or arrival-rate change [s]; inf if none.

        Raises
        ------
        NotImplementedError
            Always: a fidelity implements it.
        """
        raise NotImplementedError

    def send(self, parcel, t_s: float) -> None:  # pragma: no cover - abstract
        """Put a parcel leaving at t_s on the link (abstract).

        Parameters
        ----------
        parcel : Bundle or float
            A bundle, or (fluid) a remainder [bit] snapped out of the sending buffer.
        t_s : float
            The departure time [s].

        Raises
        ------
        NotImplementedError
            Always: a fidelity implements it.
        """
        raise NotImplementedError

    def set_departure(self, rate_bps: float, t_s: float) -> None:  # pragma: no cover
        """Set the continuous departure rate from t_s on (abstract).

        Parameters
        ----------
        rate_bps : float
            The new departure rate [bit/s] (the sending buffer's ``out_bps``).
        t_s : float
            The time it takes effect [s].

        Raises
        ------
        NotImplementedError
            Always: a fidelity implements it.
        """
        raise NotImplementedError

    def settle(self, t_s: float) -> list:  # pragma: no cover - abstract
        """Resolve the arrivals due by t_s (abstract).

        Parameters
        ----------
        t_s : float
            The event time [s].

        Returns
        -------
        list
            The parcels that arrive at the far end; a fidelity also updates ``arr_bps``.

        Raises
        ------
        NotImplementedError
            Always: a fidelity implements it.
        """
        raise NotImplementedError


class Sink:
    """A destination node ("earth", or a probe data is relayed to): parcels end here.

    Parameters
    ----------
    name : str
        The node.

    Attributes
    ----------
    latencies_s : dict of str to list of float
        Source probe -> end-to-end delays [s] of the parcels that carry a creation time
        (bundles), in arrival order.
    """

    def __init__(self, name: str):
        self.name = name
        self.latencies_s: dict[str, list[float]] = {}

    def receive(self, parcel, t_s: float) -> None:
        """A parcel arriving at t_s: a bundle's delay is kept; a fluid remainder ends here.

        Parameters
        ----------
        parcel : Bundle or float
            A bundle (its delay t_s - ``created_s`` is appended to ``latencies_s`` under
            its ``src``), or a fluid remainder [bit] (nothing is kept).
        t_s : float
            The arrival time [s].
        """
        created = getattr(parcel, "created_s", None)
        if created is not None:
            self.latencies_s.setdefault(parcel.src, []).append(t_s - created)


def next_available_s(link: Link, t_s: float) -> float:
    """Earliest time >= t_s the link is available (its state and windows at t_s).

    Parameters
    ----------
    link : Link
        The link (``windows`` None: always available).
    t_s : float
        Now [s].

    Returns
    -------
    float
        t_s if it is up, else the start of its next window [s]; inf if none is left.
    """
    if link.windows is None or link.up:
        return t_s
    w = link.windows
    k = int(np.searchsorted(w[:, 1], t_s, side="right"))  # first window ending after t_s
    return max(float(w[k, 0]), t_s) if k < len(w) else math.inf
