"""Frozen records appended during a run, and the result dataclasses built afterwards.

Buffer time series are breakpoints (t_s, bits), exact under linear interpolation: a fluid
level is piecewise linear; a bundle level is a step function, two points at each jump.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, slots=True)
class EventRecord:
    """One logged event: time, kind and subject.

    Parameters
    ----------
    t_s : float
        Time of the event [s].
    kind : str
        "contact-start", "contact-end", "buffer-empty" or "buffer-full".
    subject : str
        A link "src->dst" or a buffer name.
    """

    t_s: float
    kind: str
    subject: str


class LevelRecorder:
    """Breakpoints (t_s, bits) of one node's total buffer level.

    A fluid level is piecewise linear, so only the instants where its slope changes (or
    it jumps) are kept: a point in line with the two before it moves the last point
    instead of adding one, and memory grows with the node's own changes.
    """

    RTOL = 1e-10
    """A point within this fraction of the level (or of 1 bit) of the line through the two
    before it is on it (float rounding of a level summed over many events)."""

    def __init__(self) -> None:
        self.t_s: list[float] = []
        self.bits: list[float] = []

    def record(self, t_s: float, bits: float) -> None:
        """Add the level ``bits`` at ``t_s``, or move the last point when it adds nothing.

        A repeat of the last point is ignored; at an instant already recorded twice only
        the last level (after) is kept; a point on the line through the two before it
        (to :attr:`RTOL`) extends that segment.

        Parameters
        ----------
        t_s : float
            Time [s], not before the last point's.
        bits : float
            The node's total buffer level at t_s [bit].
        """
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
        """(M, 2) array of [t_s, bits].

        Returns
        -------
        numpy.ndarray
            (M, 2) breakpoints [t_s, bits] [s, bit]; (0, 2) when nothing was recorded.
        """
        return np.column_stack([self.t_s, self.bits]) if self.t_s else np.zeros((0, 2))


def series_peak_mean(series: np.ndarray, duration_s: float) -> tuple[float, float]:
    """Peak [bit] and time-average [bit] over [0, duration_s] of breakpoints (M, 2).

    The average integrates the linear interpolation of the breakpoints (trapezoids) and
    divides by duration_s.

    Parameters
    ----------
    series : numpy.ndarray
        (M, 2) breakpoints [t_s, bits] [s, bit] (:meth:`LevelRecorder.array`).
    duration_s : float
        Run length [s].

    Returns
    -------
    peak_bits : float
        Largest level [bit]; 0 for no breakpoint or duration_s <= 0.
    mean_bits : float
        Time-average level [bit]; 0 for no breakpoint or duration_s <= 0.
    """
    if len(series) == 0 or duration_s <= 0:
        return 0.0, 0.0
    t, b = series[:, 0], series[:, 1]
    area = float(np.sum(0.5 * (b[1:] + b[:-1]) * np.diff(t)))
    return float(b.max()), area / duration_s


@dataclass(frozen=True)
class LatencyStats:
    """Delivery latency of bundles [s]: count, mean, median, 95th percentile, max.

    Parameters
    ----------
    n : int
        Number of bundles delivered.
    mean_s, p50_s, p95_s : float
        Mean, median and 95th percentile of the latency [s] (NaN when n = 0, as max_s).
    max_s : float
        Largest latency [s].
    """

    n: int
    mean_s: float
    p50_s: float
    p95_s: float
    max_s: float


def latency_stats(latencies_s: list[float] | np.ndarray) -> LatencyStats:
    """Count, mean, median, 95th percentile and max of bundle latencies [s].

    Parameters
    ----------
    latencies_s : list of float or numpy.ndarray
        (N,) latencies [s].

    Returns
    -------
    LatencyStats
        The statistics; n = 0 and NaN for the others when there is none.
    """
    lat = np.asarray(latencies_s, dtype=float)
    if lat.size == 0:
        nan = float("nan")
        return LatencyStats(0, nan, nan, nan, nan)
    p50, p95 = np.percentile(lat, [50, 95])
    return LatencyStats(int(lat.size), float(lat.mean()), float(p50), float(p95), float(lat.max()))


@dataclass(frozen=True)
class NodeStats:
    """Per node totals [bit], buffer levels and ages of one run.

    Local balance: generated = delivered + dropped + final. The sum of
    received_end_to_end over the nodes is the run's end-to-end delivery.

    Ages [s] are the same in both fidelities, NaN when undefined (nothing sent, nothing
    held, a sink).

    Parameters
    ----------
    node : str
        The node's name.
    kind : str
        "probe", "orbiter" or "sink".
    generated_bits : float
        Bits that entered the node's store (made at a probe, received at an orbiter,
        arrived at a sink) [bit].
    delivered_bits : float
        Bits it passed on to the next hop, per hop (for a sink: bits that reached it)
        [bit].
    dropped_bits : float
        Bits it dropped [bit].
    final_bits : float
        Bits held at the end [bit].
    peak_bits : float
        Peak of the node's total buffer level over the run [bit].
    mean_bits : float
        Time-average of the node's total buffer level over [0, duration_s] [bit].
    capacity_bits : float, default inf
        Buffer capacity [bit] (for an orbiter: that of each of its queues, one per
        destination).
    latency : LatencyStats, optional
        Bundle mode: bundles made at this probe, from creation to arrival at their
        destination (end to end); None otherwise.
    in_flight_bits : float, default 0.0
        Bits it passed on that are still on its outgoing links at the end (so
        delivered - in_flight reached the next hop) [bit].
    received_end_to_end_bits : float, default 0.0
        Bits that reached this node as their destination [bit].
    mean_delivery_age_s : float, default nan
        Of the bits this node passed on, the mean time each spent in its store (at a
        probe: since it was generated; at an orbiter: since it arrived), weighted by
        bits [s].
    max_delivery_age_s : float, default nan
        The largest such time [s].
    final_oldest_age_s : float, default nan
        Age of the oldest bit held at the end [s].
    """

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
    """A probe's send rate (seed 003 eq. 7 when auto) and the visible fraction used.

    Parameters
    ----------
    probe : str
        The probe's name.
    visible_fraction : float
        The visible fraction p used (by the configured visibility basis).
    alpha : float
        The margin alpha of eq. (7).
    data_rate_bps : float
        Data generated at the probe [bit/s].
    send_rate_bps : float
        Probe -> orbiter rate [bit/s]: the given one, or eq. (7) (NaN when p = 0).
    """

    probe: str
    visible_fraction: float
    alpha: float
    data_rate_bps: float
    send_rate_bps: float


@dataclass(frozen=True)
class PairRate:
    """Seed 003 §4 rates of one ordered probe pair, src -> dst, through the relay(s).

    The bits a saturated source at src delivered to dst through the relay(s) over
    duration_s, the effective rate, and the approximation link rate x min(p_i, p_j).

    Parameters
    ----------
    src, dst : str
        The source and destination probes.
    link_rate_bps : float
        Rate of both hops [bit/s].
    delivered_bits : float
        Bits delivered to dst over the run [bit].
    effective_rate_bps : float
        delivered_bits / duration_s [bit/s].
    approx_min_p_rate_bps : float
        link rate x min(p_src, p_dst), p the visible fractions [bit/s].
    """

    src: str
    dst: str
    link_rate_bps: float
    delivered_bits: float
    effective_rate_bps: float
    approx_min_p_rate_bps: float


@dataclass(frozen=True)
class RelayMatrix:
    """All ordered probe pairs of one relay experiment.

    Parameters
    ----------
    status : str
        "ok" (the only status :func:`~relaysim.network.relay.relay_matrix` gives).
    message : str
        A note on the experiment; empty from ``relay_matrix``.
    method : str
        The relay method used (a key of ``RELAY_METHODS``, "auto" resolved).
    duration_s : float
        Run length [s].
    link_rate_bps : float
        Rate of both hops [bit/s].
    pairs : tuple of PairRate
        One per ordered pair (src != dst).
    event_count : int, default 0
        The number of SimPy events (0 for the pure computations).
    """

    status: str
    message: str
    method: str
    duration_s: float
    link_rate_bps: float
    pairs: tuple[PairRate, ...]
    event_count: int = 0

    def rate_bps(self, src: str, dst: str) -> float:
        """Effective rate [bit/s] from src to dst.

        Parameters
        ----------
        src, dst : str
            The source and destination probes.

        Returns
        -------
        float
            The pair's ``effective_rate_bps`` [bit/s].

        Raises
        ------
        KeyError
            If there is no such pair.
        """
        for p in self.pairs:
            if p.src == src and p.dst == dst:
                return p.effective_rate_bps
        raise KeyError(f"no pair {src}->{dst}")


@dataclass(frozen=True)
class NetworkResult:
    """One run of the network.

    Totals [bit]: generated (at probes) = delivered (at destinations) + held (in every
    buffer at the end) + in_flight (on links, within light time) + dropped.

    Parameters
    ----------
    status : str
        "ok", or "degraded" (see ``message``).
    message : str
        Empty, or why the run is degraded.
    fidelity : str
        "fluid" or "bundle".
    duration_s : float
        Run length [s].
    nodes : dict of str to NodeStats
        Node name -> its totals.
    timeseries : dict of str to numpy.ndarray
        Node -> (M, 2) breakpoints [t_s, bits].
    rates : tuple of ProbeRate
        The probes' send rates.
    generated_bits : float
        Bits generated at the probes [bit].
    delivered_bits : float
        Bits delivered at their destinations [bit].
    held_bits : float
        Bits in every buffer at the end [bit].
    in_flight_bits : float
        Bits on links at the end, within light time [bit].
    dropped_bits : float
        Bits dropped [bit].
    event_count : int
        SimPy events processed.
    events : tuple of EventRecord, default ()
        The event log (empty when not requested).
    relay : RelayMatrix, optional
        The §4 relay matrix, or None when not computed.
    delivered_by_dest : dict of str to float, default {}
        Destination -> bits delivered there [bit].
    """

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
