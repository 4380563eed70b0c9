"""Frozen records appended during a run, and the result dataclasses built afterwards.

Buffer time series are breakpoints (t_s, bits): in fluid mode the level is piecewise
linear between them (exact); in bundle mode it is a step function, recorded as two
points (before, after) at each jump, so linear interpolation is exact in both cases.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, slots=True)
class EventRecord:
    """One logged event: time [s], kind ("contact-start", "contact-end", "buffer-empty",
    "buffer-full"), subject (a link "src->dst" or a buffer name)."""

    t_s: float
    kind: str
    subject: str


class LevelRecorder:
    """Breakpoints (t_s, bits) of one node's total buffer level.

    A fluid level is piecewise linear, so only the instants where its slope changes (or
    it jumps) are kept: a point in line with the two before it moves the last point
    instead of adding one. Memory then grows with the node's own changes, not with every
    event of the network (the engine records every node at every event).
    """

    RTOL = 1e-10
    """A point within this fraction of the level (or of 1 bit) of the line through the two
    before it is on that line: float rounding of a level accumulated over many events."""

    def __init__(self) -> None:
        self.t_s: list[float] = []
        self.bits: list[float] = []

    def record(self, t_s: float, bits: float) -> None:
        t, b = self.t_s, self.bits
        if t and t[-1] == t_s and b[-1] == bits:
            return
        if len(t) >= 2 and t[-1] == t[-2] == t_s:
            b[-1] = bits  # keep only (before, after) at one instant
            return
        if len(t) >= 2 and t_s > t[-1] > t[-2]:
            on_line = b[-2] + (b[-1] - b[-2]) * (t_s - t[-2]) / (t[-1] - t[-2])
            if abs(bits - on_line) <= self.RTOL * max(abs(bits), abs(b[-1]), 1.0):
                t[-1], b[-1] = t_s, bits  # the same segment, extended
                return
        t.append(t_s)
        b.append(bits)

    def array(self) -> np.ndarray:
        """(M, 2) array of [t_s, bits]."""
        return np.column_stack([self.t_s, self.bits]) if self.t_s else np.zeros((0, 2))


def series_peak_mean(series: np.ndarray, duration_s: float) -> tuple[float, float]:
    """Peak [bit] and time-average [bit] over [0, duration_s] of breakpoints (M, 2)."""
    if len(series) == 0 or duration_s <= 0:
        return 0.0, 0.0
    t, b = series[:, 0], series[:, 1]
    area = float(np.sum(0.5 * (b[1:] + b[:-1]) * np.diff(t)))
    return float(b.max()), area / duration_s


@dataclass(frozen=True)
class LatencyStats:
    """Delivery latency of bundles [s]: count, mean, median, 95th percentile, max."""

    n: int
    mean_s: float
    p50_s: float
    p95_s: float
    max_s: float


def latency_stats(latencies_s: list[float] | np.ndarray) -> LatencyStats:
    lat = np.asarray(latencies_s, dtype=float)
    if lat.size == 0:
        nan = float("nan")
        return LatencyStats(0, nan, nan, nan, nan)
    p50, p95 = np.percentile(lat, [50, 95])
    return LatencyStats(int(lat.size), float(lat.mean()), float(p50), float(p95), float(lat.max()))


@dataclass(frozen=True)
class NodeStats:
    """Per node totals [bit]. generated = bits that entered the node's store (made at a
    probe, received at an orbiter, arrived at a sink); delivered = bits it passed on to
    the next hop, per hop (for a sink: bits that reached it). Local balance:
    generated = delivered + dropped + final. in_flight = bits it passed on that are
    still on its outgoing links at the end (so delivered - in_flight reached the next
    hop); received_end_to_end = bits that reached this node as their destination
    (summed over the nodes: the run's end-to-end delivery).

    Ages [s], the same in both fidelities: mean_delivery_age / max_delivery_age, of the
    bits this node passed on, the time each spent in its store (at a probe: since it was
    generated; at an orbiter: since it arrived), mean weighted by bits; final_oldest_age,
    that of the oldest bit held at the end. NaN when undefined (nothing sent, nothing
    held, a sink). ``latency`` (bundle mode): bundles made at this probe, from creation
    to arrival at their destination (end to end)."""

    node: str
    kind: str  # "probe" | "orbiter" | "sink"
    generated_bits: float
    delivered_bits: float
    dropped_bits: float
    final_bits: float
    peak_bits: float
    mean_bits: float
    capacity_bits: float = float("inf")
    latency: LatencyStats | None = None
    in_flight_bits: float = 0.0
    received_end_to_end_bits: float = 0.0
    mean_delivery_age_s: float = float("nan")
    max_delivery_age_s: float = float("nan")
    final_oldest_age_s: float = float("nan")


@dataclass(frozen=True)
class ProbeRate:
    """A probe's send rate (seed 003 eq. 7 when auto) and the visible fraction used."""

    probe: str
    visible_fraction: float
    alpha: float
    data_rate_bps: float
    send_rate_bps: float


@dataclass(frozen=True)
class PairRate:
    """Seed 003 §4: bits a saturated source at src delivered to dst through the relay(s)
    over duration_s, the effective rate, and the approximation link rate x min(p_i, p_j)."""

    src: str
    dst: str
    link_rate_bps: float
    delivered_bits: float
    effective_rate_bps: float
    approx_min_p_rate_bps: float


@dataclass(frozen=True)
class RelayMatrix:
    """All ordered probe pairs of one relay experiment; event_count is the number of
    SimPy events (0 for the pure computations)."""

    status: str
    message: str
    method: str
    duration_s: float
    link_rate_bps: float
    pairs: tuple[PairRate, ...]
    event_count: int = 0

    def rate_bps(self, src: str, dst: str) -> float:
        for p in self.pairs:
            if p.src == src and p.dst == dst:
                return p.effective_rate_bps
        raise KeyError(f"no pair {src}->{dst}")


@dataclass(frozen=True)
class NetworkResult:
    """One run. Totals [bit]: generated (at probes) = delivered (at destinations) + held
    (in every buffer at the end) + in_flight (on links, within light time) + dropped.
    ``timeseries``: node -> (M, 2) breakpoints [t_s, bits]. ``event_count``: SimPy events
    processed. ``events``: the event log (empty when not requested)."""

    status: str
    message: str
    fidelity: str
    duration_s: float
    nodes: dict[str, NodeStats]
    timeseries: dict[str, np.ndarray]
    rates: tuple[ProbeRate, ...]
    generated_bits: float
    delivered_bits: float
    held_bits: float
    in_flight_bits: float
    dropped_bits: float
    event_count: int
    events: tuple[EventRecord, ...] = ()
    relay: RelayMatrix | None = None
    delivered_by_dest: dict[str, float] = field(default_factory=dict)

    @property
    def balance_error_bits(self) -> float:
        """generated - (delivered + held + in flight + dropped); ~0 to rounding."""
        accounted = self.delivered_bits + self.held_bits + self.in_flight_bits
        return self.generated_bits - accounted - self.dropped_bits
