"""The one interface of both fidelities: buffers, links, sources and sinks.

The engine (:mod:`relaysim.network.engine`) moves data through these four kinds of
object without knowing the fidelity. :class:`Buffer` is here, :class:`Link` and
:class:`Sink` in :mod:`relaysim.network.links`; :mod:`relaysim.network.fluid` with
:mod:`~relaysim.network.fluid_link`, and :mod:`relaysim.network.bundle` with
:mod:`~relaysim.network.bundle_link`, implement them. Data moves in two ways, and each fidelity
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
