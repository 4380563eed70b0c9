"""Public entry points: NetworkConfig, simulate_network.

Call from ``relaysim run`` as::

    cfg = NetworkConfig(data_rate_bps=20e3, alpha=0.1, capacity_bits=math.inf)
    res = simulate_network(cfg, windows, owlt, duration_s)   # windows {(orbiter, probe): (K, 2)}
    res.nodes, res.timeseries, res.rates, res.relay            # -> output.network_tables
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from relaysim.network.contacts import probe_windows, validate_windows
from relaysim.network.engine import FIDELITIES, EngineSpec, NetworkEngine, SourceSpec
from relaysim.network.policies import (
    DROP_POLICIES,
    SCHEDULING_POLICIES,
    VISIBILITY_BASES,
    send_rate_eq7_bps,
)
from relaysim.network.records import (
    NetworkResult,
    NodeStats,
    ProbeRate,
    latency_stats,
    series_peak_mean,
)
from relaysim.network.relay import RELAY_METHODS, start_relay_matrix
from relaysim.network.routing import ROUTE_CHOICES, orbiters_of, probes_of
from relaysim.physics.registry import lookup

PerProbe = float | Mapping[str, float]


@dataclass(frozen=True)
class NetworkConfig:
    """Network settings, SI units.

    A ``PerProbe`` field is one value for every probe or a {probe: value} mapping (probes
    not listed fall back to the field's default).

    Parameters
    ----------
    fidelity : str, default "fluid"
        "fluid" (exact piecewise-linear) | "bundle".
    data_rate_bps : float or mapping of str to float, default 20e3
        Data generated per probe [bit/s] (seed 003); math.inf = saturated. PerProbe.
    alpha : float, default 0.1
        Margin of seed 003 eq. (7), >= 0.
    send_rate_bps : float or mapping of str to float, optional
        Probe -> orbiter rate [bit/s]; None = auto by eq. (7). PerProbe.
    visibility_basis : str, default "best-orbiter"
        p of eq. (7): "best-orbiter" | "union" (any orbiter).
    capacity_bits : float or mapping of str to float, default math.inf
        Probe buffer capacity [bit]. PerProbe.
    drop_policy : str, default "drop-tail"
        "drop-tail" | "drop-oldest".
    bundle_bits : float, default 1000.0
        Bundle size in bundle fidelity [bit], > 0.
    destinations : mapping of str to str, optional
        {probe: "earth" | other probe}; None = every probe to "earth".
    earth_rate_bps : float, default 1e6
        Orbiter -> Earth rate [bit/s], >= 0.
    earth_availability : str or numpy.ndarray, default "always"
        "always" or (K, 2) windows [s] of the Earth link.
    earth_owlt_s : float, default 0.0
        Orbiter -> Earth light time [s] (bits within it are in flight).
    orbiter_capacity_bits : float, default math.inf
        Capacity of each orbiter queue (one per destination) [bit], > 0.
    scheduling : str, default "independent"
        "independent" (a channel per probe, seed 003) | "largest-buffer-first" |
        "round-robin" (one probe per orbiter receiver).
    routing : str, default "first-visible"
        Orbiter choice of a probe seeing several: "first-visible" | "earliest-delivery".
    relay_link_rate_bps : float, default 100e3
        Orbiter -> probe rate, and both hops of the §4 relay matrix [bit/s] (seed 003),
        > 0.
    relay_method : str, default "auto"
        "auto" | "min-plus" | "cgr" | "fluid" | "bundle".
    relay_pairs : bool, default True
        Compute the §4 relay matrix in simulate_network.
    event_log : bool, default True
        Keep the event log (contact edges, buffer empty/full).

    Raises
    ------
    UnknownNameError
        For an unknown fidelity, drop policy, scheduling policy, routing, visibility
        basis or relay method.
    ValueError
        If bundle_bits, relay_link_rate_bps or orbiter_capacity_bits is not > 0,
        earth_rate_bps or alpha not >= 0, or earth_availability a string other than
        "always".
    """

    fidelity: str = "fluid"
    data_rate_bps: PerProbe = 20e3
    alpha: float = 0.1
    send_rate_bps: PerProbe | None = None
    visibility_basis: str = "best-orbiter"
    capacity_bits: PerProbe = math.inf
    drop_policy: str = "drop-tail"
    bundle_bits: float = 1000.0
    destinations: Mapping[str, str] | None = None
    earth_rate_bps: float = 1e6
    earth_availability: str | np.ndarray = "always"
    earth_owlt_s: float = 0.0
    orbiter_capacity_bits: float = math.inf
    scheduling: str = "independent"
    routing: str = "first-visible"
    relay_link_rate_bps: float = 100e3
    relay_method: str = "auto"
    relay_pairs: bool = True
    event_log: bool = True

    def __post_init__(self):
        lookup(FIDELITIES, self.fidelity, "fidelity")
        lookup(DROP_POLICIES, self.drop_policy, "drop policy")
        lookup(SCHEDULING_POLICIES, self.scheduling, "scheduling policy")
        lookup(ROUTE_CHOICES, self.routing, "routing")
        lookup(VISIBILITY_BASES, self.visibility_basis, "visibility basis")
        if self.relay_method != "auto":
            lookup(RELAY_METHODS, self.relay_method, "relay method")
        for name in ("bundle_bits", "relay_link_rate_bps", "orbiter_capacity_bits"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0 (got {getattr(self, name)})")
        if not self.earth_rate_bps >= 0 or not self.alpha >= 0:
            raise ValueError("earth_rate_bps and alpha must be >= 0")
        if isinstance(self.earth_availability, str) and self.earth_availability != "always":
            raise ValueError("earth_availability: 'always' or a (K, 2) array of windows [s]")


def _per_probe(value, probe: str, default):
    if isinstance(value, Mapping):
        return value.get(probe, default)
    return default if value is None else value


def probe_rates(cfg: NetworkConfig, windows, duration_s: float, probes) -> tuple[ProbeRate, ...]:
    """Visible fraction, data rate and send rate (given, or eq. 7) of every probe.

    Parameters
    ----------
    cfg : NetworkConfig
        The settings (visibility basis, alpha, data and send rates).
    windows : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) windows [s].
    duration_s : float
        Run length [s].
    probes : iterable of str
        The probes, in output order.

    Returns
    -------
    tuple of ProbeRate
        One per probe; the send rate is NaN for eq. (7) with a visible fraction of 0.
    """
    basis = VISIBILITY_BASES[cfg.visibility_basis]
    out = []
    for q in probes:
        p = basis(probe_windows(windows, q), duration_s)
        g = _per_probe(cfg.data_rate_bps, q, 20e3)
        given = _per_probe(cfg.send_rate_bps, q, None)
        send = send_rate_eq7_bps(p, cfg.alpha, g) if given is None else float(given)
        out.append(ProbeRate(q, p, cfg.alpha, g, send))
    return tuple(out)


def simulate_network(
    config: NetworkConfig,
    windows: Mapping[tuple[str, str], np.ndarray],
    owlt: Mapping[tuple[str, str], float] | None,
    duration_s: float,
    *,
    engine: type = NetworkEngine,
) -> NetworkResult:
    """Run the network on [0, duration_s].

    Parameters
    ----------
    config : NetworkConfig
        The settings.
    windows : mapping of tuple[str, str] to numpy.ndarray
        {(orbiter, probe): (K, 2) [s]}, sorted disjoint, on [0, duration_s].
    owlt : mapping of tuple[str, str] to float or None
        {(orbiter, probe): one-way light time [s]} or None (0).
    duration_s : float
        Run length [s], > 0.
    engine : type, default NetworkEngine
        The engine class, built from an ``EngineSpec`` (the benchmark passes the naive
        baseline, :class:`relaysim.bench.full_recompute.FullRecomputeEngine`).

    Returns
    -------
    NetworkResult
        Status "ok", or "degraded" with a message, e.g. a probe that never sees an
        orbiter, whose eq. (7) send rate is undefined and set to 0.

    Raises
    ------
    ValueError
        If duration_s is not > 0, a window array (or the Earth windows) is invalid
        (:func:`~relaysim.network.contacts.validate_windows`), or a destination is
        neither "earth" nor a probe.
    """
    if not duration_s > 0:
        raise ValueError(f"duration_s must be > 0 (got {duration_s})")
    w = {k: validate_windows(v, duration_s, f"windows[{k}]") for k, v in windows.items()}
    owlt = dict(owlt or {})
    probes, orbiters = probes_of(w), orbiters_of(w)
    rates = probe_rates(config, w, duration_s, probes)
    messages = []
    sources = []
    for r in rates:
        send = r.send_rate_bps
        if not math.isfinite(send):
            messages.append(
                f"probe {r.probe} never sees an orbiter: eq. (7) has no finite send rate "
                "(empty in rates.csv), its link rate is 0 and its data stays on the probe"
            )
            send = 0.0
        dest = (config.destinations or {}).get(r.probe, "earth")
        if dest != "earth" and dest not in probes:
            raise ValueError(f"destinations[{r.probe!r}] = {dest!r}: not 'earth' nor a probe")
        cap = _per_probe(config.capacity_bits, r.probe, math.inf)
        sources.append(
            SourceSpec(r.probe, r.data_rate_bps, dest, cap, dict.fromkeys(orbiters, send))
        )
    earth_w = config.earth_availability
    earth_w = None if isinstance(earth_w, str) else validate_windows(earth_w, duration_s, "earth")
    spec = EngineSpec(
        sources=tuple(sources),
        windows=w,
        owlt_s=owlt,
        earth_rate_bps=config.earth_rate_bps,
        earth_windows=earth_w,
        earth_owlt_s=config.earth_owlt_s,
        downlink_rate_bps=config.relay_link_rate_bps,
        orbiter_capacity_bits=config.orbiter_capacity_bits,
        drop_policy=config.drop_policy,
        scheduling=config.scheduling,
        routing=config.routing,
        fidelity=config.fidelity,
        bundle_bits=config.bundle_bits,
        event_log=config.event_log,
        orbiters=tuple(orbiters),
    )
    eng = engine(spec)
    relay = None
    if config.relay_pairs and len(probes) > 1:  # in a worker process while the engine runs
        args = (w, config.relay_link_rate_bps, duration_s, config.relay_method, owlt)
        finish = start_relay_matrix(*args, config.bundle_bits)
        try:
            eng.run(duration_s)
        except BaseException:
            finish(cancel=True)
            raise
        relay = finish()
    else:
        eng.run(duration_s)
    return _result(eng, config, rates, relay, duration_s, "; ".join(messages))


def _ages(bufs, t_s: float) -> dict[str, float]:
    """Delivery ages [s] of a node's queues together (see NodeStats)."""
    aged = sum(b.aged_bits for b in bufs)
    maxes = [b.max_age_s for b in bufs if b.aged_bits > 0]
    oldest = [a for b in bufs if not math.isnan(a := b.oldest_held_age_s(t_s))]
    nan = math.nan
    return {
        "mean_delivery_age_s": sum(b.age_bit_s for b in bufs) / aged if aged > 0 else nan,
        "max_delivery_age_s": max(maxes) if maxes else nan,
        "final_oldest_age_s": max(oldest) if oldest else nan,
    }


def _result(eng, cfg, rates, relay, duration_s: float, message: str):
    nodes, series = {}, {}
    by_dest: dict[str, float] = {}
    for (_o, d), link in eng.downlinks.items():
        by_dest[d] = by_dest.get(d, 0.0) + link.arrived_bits
    latencies = eng.latencies_s if cfg.fidelity == "bundle" else None
    for q, b in eng.probe_buf.items():
        s = series[q] = eng.recorders[q].array()
        peak, mean = series_peak_mean(s, duration_s)
        lat = latency_stats(latencies[q]) if latencies is not None else None
        nodes[q] = NodeStats(
            q, "probe", b.accepted_bits, b.sent_bits, b.dropped_bits, b.level_bits, peak, mean,
            b.capacity_bits, lat, sum(u.in_flight_bits for u in eng.uplinks_of[q]),
            by_dest.get(q, 0.0), **_ages([b], duration_s),
        )  # fmt: skip
    for o in eng.orbiters:
        bufs = eng.queues_of[o]
        downs = [eng.downlinks[(o, b.dest)] for b in bufs]
        s = series[o] = eng.recorders[o].array()
        peak, mean = series_peak_mean(s, duration_s)
        nodes[o] = NodeStats(
            o, "orbiter", sum(b.accepted_bits for b in bufs), sum(b.sent_bits for b in bufs),
            sum(b.dropped_bits for b in bufs), sum(b.level_bits for b in bufs), peak, mean,
            cfg.orbiter_capacity_bits, None, sum(d.in_flight_bits for d in downs), 0.0,
            **_ages(bufs, duration_s),
        )  # fmt: skip
    if "earth" in by_dest:
        e = by_dest["earth"]
        nodes["earth"] = NodeStats(
            "earth", "sink", e, e, 0.0, 0.0, 0.0, 0.0, received_end_to_end_bits=e
        )
    bufs = eng.all_buffers()
    links = eng.all_links()
    return NetworkResult(
        status="degraded" if message else "ok",
        message=message,
        fidelity=cfg.fidelity,
        duration_s=duration_s,
        nodes=nodes,
        timeseries=series,
        rates=rates,
        generated_bits=sum(b.accepted_bits for b in eng.probe_buf.values()),
        delivered_bits=sum(by_dest.values()),
        held_bits=sum(b.level_bits for b in bufs),
        in_flight_bits=sum(link.in_flight_bits for link in links),
        dropped_bits=sum(b.dropped_bits for b in bufs),
        event_count=eng.env.event_count,
        events=tuple(eng.events),
        relay=relay,
        delivered_by_dest=by_dest,
    )
