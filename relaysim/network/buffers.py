"""Base classes that keep the bookkeeping of buffers and links; fidelities add the rule.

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
  ``(event kinds, departing bundles)``;
- ``oldest_held_age_s(t_s)``: time in the queue of the oldest bit held, NaN if empty.

A :class:`Link` is one directed hop (probe->orbiter, orbiter->earth, orbiter->probe) with a
rate, a one-way light time and an availability; it counts ``departed_bits`` and
``arrived_bits``, the difference being in flight.
"""

from __future__ import annotations

import math

import numpy as np


class Buffer:
    """One queue: name, node it lives at, destination of its data, capacity [bit]."""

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
        """Add ``bits`` sent on with mean age mean_age_s and largest age max_age_s [s]."""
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
        """Evolve the state to t_s >= t_ref_s with the current rates."""
        dt = t_s - self.t_ref_s
        if dt > 0:
            self._advance_impl(dt)
            self.t_ref_s = t_s

    def settle(self, t_s: float) -> tuple[list[str], list]:
        """Resolve what is due at event time t_s: (event kinds, departing bundles)."""
        return self._settle_impl(t_s)

    def set_service(self, rate_bps: float) -> None:
        self.service_bps = float(rate_bps)

    def _advance_impl(self, dt_s: float) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def _settle_impl(self, t_s: float) -> tuple[list[str], list]:  # pragma: no cover
        raise NotImplementedError

    def time_to_next_s(self) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def oldest_held_age_s(self, t_s: float) -> float:  # pragma: no cover - abstract
        raise NotImplementedError


class Link:
    """A directed hop src -> dst: rate [bit/s], one-way light time [s], windows (K, 2) [s]
    or None for always available."""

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
        if not owlt_s >= 0:
            raise ValueError(f"owlt_s must be >= 0 (got {owlt_s}) on {src}->{dst}")
        self.src = src
        self.dst = dst
        self.name = f"{src}->{dst}"
        self.rate_bps = float(rate_bps)
        self.owlt_s = float(owlt_s)
        self.windows = windows
        self.up = windows is None
        self.departed_bits = 0.0
        self.arrived_bits = 0.0
        self.t_ref_s = 0.0

    @property
    def in_flight_bits(self) -> float:
        return self.departed_bits - self.arrived_bits

    def advance_to(self, t_s: float) -> None:
        dt = t_s - self.t_ref_s
        if dt > 0:
            self._advance_impl(dt)
            self.t_ref_s = t_s

    def _advance_impl(self, dt_s: float) -> None:
        """Fluid links integrate their rates; bundle links move only at events."""

    def next_arrival_s(self) -> float:  # pragma: no cover - abstract
        raise NotImplementedError
