"""The one interface of both fidelities: buffers, links, sources and sinks.

The engine (:mod:`relaysim.network.engine`) moves data through these four kinds of
object without knowing the fidelity; :mod:`relaysim.network.fluid` and
:mod:`relaysim.network.bundle` implement them. Data moves in two ways, and each fidelity
uses the ones it needs: as a *rate* (fluid: a buffer's outflow ``out_bps`` becomes its
link's departure rate, which reaches the far end as ``arr_bps`` one light time later and
joins the next buffer's inflow) and as *parcels* (discrete amounts handed over at an
instant: a bundle, or a fluid remainder snapped out of a buffer).

A :class:`Buffer` is one queue at a node (a probe's store, or an orbiter's queue for one
destination). It counts bits in (``accepted_bits``: generated at a probe, received at an
orbiter), out towards the next hop (``sent_bits``) and lost (``dropped_bits``), so that
``accepted = sent + dropped + level`` holds by construction. It also tallies the age
of the bits it sends on (the time each spent in this queue: since generation at a
probe, since arrival at an orbiter), weighted by bits. Subclasses implement:

- ``_advance_impl(dt_s)``: evolve over dt_s with the rates set at the last event;
- ``time_to_next_s()``: time to the next internal event (buffer empties or fills, a
  bundle completes), inf if none;
- ``_settle_impl(t_s)``: at an event time, resolve what is due; return
  ``(event kinds, departing parcels)``;
- ``set_rates(in_bps, service_bps)``: the continuous inflow and the offered link rate;
- ``receive(parcel, t_s)``: a parcel arriving at t_s;
- ``oldest_held_age_s(t_s)``: time in the queue of the oldest bit held, NaN if empty.

A :class:`Link` is one directed hop (probe->orbiter, orbiter->earth, orbiter->probe) with a
rate, a one-way light time and an availability; it counts ``departed_bits`` and
``arrived_bits``, the difference being in flight. A source makes a probe's data (a
continuous ``inflow_bps``, or parcels with a ``created_s``); a sink is a destination,
where parcels end (:class:`Sink`).
"""

from __future__ import annotations

import math

import numpy as np


class Buffer:
    """One queue: name, node it lives at, destination of its data, capacity [bit].

    The base class of :class:`~relaysim.network.fluid.FluidBuffer` and
    :class:`~relaysim.network.bundle.BundleBuffer`: it keeps the bookkeeping (bits in, out
    and lost, the delivery ages, the time the state is known at); a fidelity adds the rule
    by which the level evolves.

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

    Attributes
    ----------
    level_bits : float
        Bits held [bit].
    accepted_bits, sent_bits, dropped_bits : float
        Bits in (generated at a probe, received at an orbiter), sent on towards the next
        hop, and lost [bit]; ``accepted_bits = sent_bits + dropped_bits + level_bits``.
    service_bps : float
        Link rate currently offered to this queue [bit/s].
    saturated : bool
        True for a saturated source's store: it always has data (generates on demand).
    t_ref_s : float
        The time the state is known at [s].
    age_bit_s : float
        Sum over the sent bits of their age [bit s].
    aged_bits : float
        Bits in ``age_bit_s`` [bit].
    max_age_s : float
        Oldest age of a sent bit [s]; NaN until a bit is sent.

    Raises
    ------
    ValueError
        If capacity_bits is not > 0.
    """

    step_levels = False
    """True if the level jumps at events (bundles), False if it is continuous (fluid)."""
    out_bps = 0.0
    """Continuous outflow [bit/s] onto the outgoing link (0 where data leaves as parcels)."""

    def __init__(self, name: str, node: str, dest: str, capacity_bits: float = math.inf):
        if not capacity_bits > 0:
            raise ValueError(f"capacity_bits must be > 0 (got {capacity_bits}) for {name}")
        self.name = name
        self.node = node
        self.dest = dest
        self.capacity_bits = float(capacity_bits)
        self.level_bits = 0.0
        self.accepted_bits = 0.0
        self.sent_bits = 0.0
        self.dropped_bits = 0.0
        self.service_bps = 0.0  # link rate currently offered to this queue
        self.saturated = False  # a saturated source always has data (generates on demand)
        self.t_ref_s = 0.0  # the state is known at this time
        self.age_bit_s = 0.0  # sum over sent bits of their age [bit s]
        self.aged_bits = 0.0  # bits in age_bit_s [bit]
        self.max_age_s = math.nan  # oldest age of a sent bit [s]

    def tally_delivery_age(self, bits: float, mean_age_s: float, max_age_s: float) -> None:
        """Add ``bits`` sent on with mean age mean_age_s and largest age max_age_s [s].

        Nothing is added unless bits > 0.

        Parameters
        ----------
        bits : float
            Bits sent on [bit].
        mean_age_s : float
            Their mean age in this queue [s].
        max_age_s : float
            The largest age among them [s].
        """
        if bits > 0:
            self.age_bit_s += bits * mean_age_s
            self.aged_bits += bits
            if math.isnan(self.max_age_s) or max_age_s > self.max_age_s:
                self.max_age_s = float(max_age_s)

    @property
    def mean_age_s(self) -> float:
        """Mean age [s] of the bits sent on (weighted by bits); NaN if none."""
        return self.age_bit_s / self.aged_bits if self.aged_bits > 0 else math.nan

    def advance_to(self, t_s: float) -> None:
        """Evolve the state to t_s >= t_ref_s with the current rates.

        Parameters
        ----------
        t_s : float
            The time to bring the state to [s]; a time <= t_ref_s changes nothing.
        """
        dt = t_s - self.t_ref_s
        if dt > 0:
            self._advance_impl(dt)
            self.t_ref_s = t_s

    def settle(self, t_s: float) -> tuple[list[str], list]:
        """Resolve what is due at event time t_s: (event kinds, departing parcels).

        Parameters
        ----------
        t_s : float
            The event time [s]; the state has been brought to it (:meth:`advance_to`).

        Returns
        -------
        kinds : list of str
            Event kinds ("buffer-empty", "buffer-full").
        parcels : list
            The parcels that leave now for the outgoing link: bundles, or a fluid
            remainder [bit].
        """
        return self._settle_impl(t_s)

    def set_service(self, rate_bps: float) -> None:
        """Set the link rate offered to this queue [bit/s].

        Parameters
        ----------
        rate_bps : float
            The offered link rate [bit/s] (0 while the queue is not served).
        """
        self.service_bps = float(rate_bps)

    def next_event_s(self) -> float:
        """Time [s] of the next internal event at the current rates; inf if none.

        Returns
        -------
        float
            ``t_ref_s + time_to_next_s()`` [s].
        """
        return self.t_ref_s + self.time_to_next_s()

    def needs_data(self) -> bool:
        """True if a saturated source must hand this queue a parcel now (bundles only).

        Returns
        -------
        bool
            Always False here (a fluid saturated source is a rate, see
            :meth:`~relaysim.network.fluid.FluidBuffer.set_rates`).
        """
        return False

    def set_rates(self, in_bps: float, service_bps: float) -> None:  # pragma: no cover
        """Set the continuous inflow and the offered link rate [bit/s] (abstract).

        Parameters
        ----------
        in_bps : float
            Continuous inflow [bit/s] (a source's rate, or what the incoming links
            deliver).
        service_bps : float
            Link rate offered to this queue [bit/s].

        Raises
        ------
        NotImplementedError
            Always: a fidelity implements it.
        """
        raise NotImplementedError

    def receive(self, parcel, t_s: float) -> None:  # pragma: no cover - abstract
        """Take a parcel arriving at t_s (abstract).

        Parameters
        ----------
        parcel : Bundle or float
            A bundle, or (fluid) an amount [bit] arriving all at once.
        t_s : float
            The arrival time [s].

        Raises
        ------
        NotImplementedError
            Always: a fidelity implements it.
        """
        raise NotImplementedError

    def _advance_impl(self, dt_s: float) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def _settle_impl(self, t_s: float) -> tuple[list[str], list]:  # pragma: no cover
        raise NotImplementedError

    def time_to_next_s(self) -> float:  # pragma: no cover - abstract
        """Time [s] from t_ref_s to the next internal event, at the current rates (abstract).

        The internal events are the buffer emptying or filling, a bundle completing.

        Returns
        -------
        float
            The time to it [s]; inf if none.

        Raises
        ------
        NotImplementedError
            Always: a fidelity implements it.
        """
        raise NotImplementedError

    def oldest_held_age_s(self, t_s: float) -> float:  # pragma: no cover - abstract
        """Time [s] in this queue of the oldest bit held at t_s (abstract).

        Parameters
        ----------
        t_s : float
            The time [s].

        Returns
        -------
        float
            Its age [s]; NaN if the queue is empty.

        Raises
        ------
        NotImplementedError
            Always: a fidelity implements it.
        """
        raise NotImplementedError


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
