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
    the time it entered the queue that holds it [s] (NaN: its creation time)."""

    src: str
    dst: str
    bits: float
    created_s: float
    entered_s: float = math.nan


class BundleSource:
    """Creates bundles from a constant data rate [bit/s]: the n-th at n * bits / rate [s]."""

    def __init__(self, src: str, dst: str, data_rate_bps: float, bundle_bits: float):
        if not bundle_bits > 0:
            raise ValueError(f"bundle_bits must be > 0 (got {bundle_bits})")
        self.src, self.dst = src, dst
        self.data_rate_bps = float(data_rate_bps)
        self.bundle_bits = float(bundle_bits)
        self.count = 0

    def next_creation_s(self) -> float:
        if self.data_rate_bps <= 0 or math.isinf(self.data_rate_bps):
            return math.inf
        return (self.count + 1) * self.bundle_bits / self.data_rate_bps

    def settle(self, t_s: float) -> list[Bundle]:
        """The bundles completed by t_s, in creation order."""
        out = []
        tol = 1e-12 * max(1.0, abs(t_s))
        while (t_next := self.next_creation_s()) <= t_s + tol:
            self.count += 1
            out.append(Bundle(self.src, self.dst, self.bundle_bits, t_next, t_next))
        return out

    def make(self, t_s: float) -> Bundle:
        """A bundle made on demand (saturated source)."""
        self.count += 1
        return Bundle(self.src, self.dst, self.bundle_bits, t_s, t_s)


class BundleBuffer(Buffer):
    """A FIFO of bundles; the level [bit] counts every bundle held, the head included."""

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

    def head_on_link(self) -> bool:
        """True if the head bundle is being transmitted (the queue is served now)."""
        return bool(self.queue) and self.service_bps > 0

    def accept(self, bundle: Bundle, t_s: float | None = None) -> list[Bundle]:
        """Take a bundle arriving at t_s [s] (default: its creation time) under the drop
        policy; return the bundles lost (evicted ones, or the arrival itself)."""
        self.accepted_bits += bundle.bits
        t_in = bundle.created_s if t_s is None else t_s
        if t_in != bundle.entered_s:
            bundle = Bundle(bundle.src, bundle.dst, bundle.bits, bundle.created_s, t_in)
        queue = self.queue
        lost: list[Bundle] = []
        if self.level_bits + bundle.bits > self.capacity_bits:  # it fits: every policy takes it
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
        """Age [s] in this queue of the oldest bundle held at t_s; NaN if empty."""
        return t_s - self.queue[0].entered_s if self.queue else math.nan


class BundleLink(Link):
    """A hop carrying whole bundles; each arrives owlt_s after its last bit left."""

    def __init__(self, src, dst, rate_bps, owlt_s=0.0, windows=None):
        super().__init__(src, dst, rate_bps, owlt_s, windows)
        self._flying: deque[tuple[float, Bundle]] = deque()

    def send(self, bundle: Bundle, t_s: float) -> None:
        self.departed_bits += bundle.bits
        self._flying.append((t_s + self.owlt_s, bundle))

    def next_arrival_s(self) -> float:
        return self._flying[0][0] if self._flying else math.inf

    def settle(self, t_s: float) -> list[Bundle]:
        """The bundles that have arrived by t_s."""
        tol = 1e-12 * max(1.0, abs(t_s))
        out = []
        while self._flying and self._flying[0][0] <= t_s + tol:
            b = self._flying.popleft()[1]
            self.arrived_bits += b.bits
            out.append(b)
        return out
