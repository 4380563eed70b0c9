"""Fidelity "bundle": discrete bundles with creation and delivery times.

A probe creates a bundle of ``bundle_bits`` each time that many bits have been generated
(its creation time is that of its last bit). A queue transmits its head bundle at the
offered link rate while in contact; a transmission pauses at a contact end and resumes
at the next one, and a bundle moves on only when its last bit is sent. Drop policies
act per bundle (``policies.DROP_POLICIES``); the head bundle is on the link while its
queue is served, and is then never evicted (a transmission paused by the end of a
contact is not on the link: drop-oldest may evict it, and the next head starts whole).

Delivery ages (as in the fluid model): a bundle leaving a queue at t has the age
t - ``entered_s``, the time it entered that queue (its creation time at a probe, its
arrival at an orbiter); the tallies weight each bundle by its size.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from relaysim.network.buffers import Buffer, Link
from relaysim.network.policies import DROP_POLICIES
from relaysim.physics.registry import lookup


@dataclass(frozen=True, slots=True)
class Bundle:
    """One bundle: source probe, destination node, size [bit], creation time [s], and
    the time it entered the queue that holds it [s] (NaN: its creation time).

    Frozen: a queue that takes a bundle at another entry time holds a copy
    (:meth:`BundleBuffer.accept`).

    Parameters
    ----------
    src : str
        The source probe.
    dst : str
        The destination node ("earth" or a probe).
    bits : float
        Size [bit].
    created_s : float
        Creation time [s] (that of its last bit).
    entered_s : float, default nan
        The time it entered the queue that holds it [s]; :meth:`BundleBuffer.accept`
        sets it to the arrival time (its creation time if none is given).
    """

    src: str
    dst: str
    bits: float
    created_s: float
    entered_s: float = math.nan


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


class BundleBuffer(Buffer):
    """A FIFO of bundles; the level [bit] counts every bundle held, the head included.

    The parameters are those of :class:`~relaysim.network.buffers.Buffer`, plus the drop
    policy, which here acts per bundle. The level jumps at events (``step_levels``): a
    bundle counts in full until its last bit is sent.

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
        A name in ``policies.DROP_POLICIES``: "drop-tail" (an arriving bundle that does
        not fit is lost) or "drop-oldest" (queued bundles are evicted oldest first, never
        the one on the link).

    Attributes
    ----------
    queue : collections.deque of Bundle
        The bundles held, head first.
    head_remaining_bits : float
        Bits of the head bundle still to send [bit] (0 when empty).

    Raises
    ------
    ValueError
        If capacity_bits is not > 0.
    UnknownNameError
        If drop_policy is not a known drop policy (a KeyError and ValueError).
    """

    step_levels = True

    def __init__(
        self,
        name: str,
        node: str,
        dest: str,
        capacity_bits: float = math.inf,
        drop_policy: str = "drop-tail",
    ):
        super().__init__(name, node, dest, capacity_bits)
        self._admit = lookup(DROP_POLICIES, drop_policy, "drop policy").admit
        self.queue: deque[Bundle] = deque()
        self.head_remaining_bits = 0.0

    def set_rates(self, in_bps: float, service_bps: float) -> None:
        """Set the offered link rate [bit/s]; bundles arrive as parcels, so in_bps is 0.

        Parameters
        ----------
        in_bps : float
            Continuous inflow [bit/s]; must be 0.
        service_bps : float
            Link rate offered to this queue [bit/s].

        Raises
        ------
        ValueError
            If in_bps is not 0.
        """
        if in_bps != 0:
            raise ValueError(f"a bundle queue takes bundles, not a rate (got {in_bps} bit/s)")
        self.set_service(service_bps)

    def needs_data(self) -> bool:
        """A saturated source's queue is empty while served: it needs a bundle now.

        Returns
        -------
        bool
            True if the queue is saturated, served (``service_bps`` > 0) and empty.
        """
        return self.saturated and self.service_bps > 0 and not self.queue

    def receive(self, parcel: Bundle, t_s: float) -> None:
        """A bundle arriving at t_s (:meth:`accept`, the losses counted in dropped_bits).

        The state is first advanced to t_s; the bundle enters at t_s.

        Parameters
        ----------
        parcel : Bundle
            The arriving bundle.
        t_s : float
            The arrival time [s].
        """
        self.advance_to(t_s)
        self.accept(parcel, t_s)

    def head_on_link(self) -> bool:
        """True if the head bundle is being transmitted (the queue is served now).

        Returns
        -------
        bool
            True if the queue holds a bundle and ``service_bps`` > 0.
        """
        return bool(self.queue) and self.service_bps > 0

    def accept(self, bundle: Bundle, t_s: float | None = None) -> list[Bundle]:
        """Take a bundle arriving at t_s [s] (default: its creation time) under the drop
        policy; return the bundles lost (evicted ones, or the arrival itself).

        The bundle counts in accepted_bits, the lost ones in dropped_bits. If the head
        changes (drop-oldest evicted a paused head), the new head starts whole.

        Parameters
        ----------
        bundle : Bundle
            The arriving bundle; it is held with entered_s = the arrival time.
        t_s : float, optional
            The arrival time [s]; None: its creation time.

        Returns
        -------
        list of Bundle
            The bundles lost: those evicted, or the arrival itself; empty if it fitted.
        """
        self.accepted_bits += bundle.bits
        t_in = bundle.created_s if t_s is None else t_s
        if t_in != bundle.entered_s:
            bundle = Bundle(bundle.src, bundle.dst, bundle.bits, bundle.created_s, t_in)
        queue = self.queue
        lost: list[Bundle] = []
        if self.level_bits + bundle.bits > self.capacity_bits:  # else all policies take it
            busy = 1 if self.head_on_link() else 0
            head = queue[0] if queue else None
            ok, evicted = self._admit(queue, self.level_bits, self.capacity_bits, bundle.bits, busy)
            lost = list(evicted)
            for b in lost:
                self.level_bits -= b.bits
            if lost and (not queue or queue[0] is not head):  # a new head starts whole
                self.head_remaining_bits = queue[0].bits if queue else 0.0
            if not ok:
                lost.append(bundle)
                self.dropped_bits += sum(b.bits for b in lost)
                return lost
            self.dropped_bits += sum(b.bits for b in lost)
        queue.append(bundle)
        self.level_bits += bundle.bits
        if len(queue) == 1:
            self.head_remaining_bits = bundle.bits
        return lost

    def _advance_impl(self, dt_s: float) -> None:
        if self.queue and self.service_bps > 0:
            self.head_remaining_bits -= self.service_bps * dt_s

    def time_to_next_s(self) -> float:
        """Time [s] from t_ref_s until the head bundle's last bit is sent.

        Returns
        -------
        float
            head_remaining_bits / service_bps [s] while served and not empty; inf if not.
        """
        if self.queue and self.service_bps > 0:
            return max(self.head_remaining_bits, 0.0) / self.service_bps
        return math.inf

    def _settle_impl(self, t_s: float) -> tuple[list[str], list]:
        done = []
        tol = 1e-6 * max(self.service_bps, 1.0)
        while self.queue and self.service_bps > 0 and self.head_remaining_bits <= tol:
            b = self.queue.popleft()
            self.level_bits -= b.bits
            self.sent_bits += b.bits
            age_s = t_s - b.entered_s  # tally_delivery_age, inlined (once per bundle)
            self.age_bit_s += b.bits * age_s
            self.aged_bits += b.bits
            if not age_s <= self.max_age_s:  # max_age_s starts NaN
                self.max_age_s = age_s
            done.append(b)
            self.head_remaining_bits = self.queue[0].bits if self.queue else 0.0
        if done and not self.queue:
            return ["buffer-empty"], done
        return [], done

    def oldest_held_age_s(self, t_s: float) -> float:
        """Age [s] in this queue of the oldest bundle held at t_s; NaN if empty.

        Parameters
        ----------
        t_s : float
            The time [s].

        Returns
        -------
        float
            t_s - the head bundle's ``entered_s`` [s]; NaN if the queue is empty.
        """
        return t_s - self.queue[0].entered_s if self.queue else math.nan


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
