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

from relaysim.network.buffers import Buffer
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
