"""The SimPy run: one Environment, contact processes, an internal-event wakeup.

Processes stay thin. One process per link with windows yields timeouts to its contact
edges and flips the link; the engine then advances every buffer and link to now (pure
linear evolution), resolves what is due (buffer empties/fills, bundles completed, light
time elapsed), recomputes every rate (routing, receiver scheduling, service) and
schedules a single wakeup at the next internal event; a wakeup made stale by a later
edge is ignored (its generation number no longer matches). The same processes serve
both fidelities: only the buffer and link classes differ (fluid.py, bundle.py).

Topology: source probe -> uplink (probe->orbiter, in the (orbiter, probe) windows) ->
orbiter queue for the destination -> downlink (orbiter->earth, or orbiter->probe in that
probe's windows) -> destination.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import partial

import numpy as np
import simpy

from relaysim.network.bundle import BundleBuffer, BundleLink, BundleSource
from relaysim.network.fluid import FluidBuffer, FluidLink
from relaysim.network.policies import SCHEDULING_POLICIES
from relaysim.network.records import EventRecord, LevelRecorder
from relaysim.network.routing import ROUTE_CHOICES
from relaysim.physics.registry import lookup

FIDELITIES = {"fluid": (FluidBuffer, FluidLink), "bundle": (BundleBuffer, BundleLink)}


class CountingEnvironment(simpy.Environment):
    """A SimPy Environment that counts the events it processes (``event_count``)."""

    def __init__(self, initial_time: float = 0.0):
        super().__init__(initial_time)
        self.event_count = 0

    def step(self) -> None:
        self.event_count += 1
        super().step()


@dataclass(frozen=True)
class SourceSpec:
    """A data source at a probe: data rate [bit/s] (math.inf: saturated, it always has
    data), destination node, buffer capacity [bit], uplink rate per orbiter [bit/s]."""

    probe: str
    data_rate_bps: float
    dest: str
    capacity_bits: float
    uplink_rate_bps: Mapping[str, float]


@dataclass(frozen=True)
class EngineSpec:
    """Everything one run needs, in SI units (see simulate.NetworkConfig for defaults)."""

    sources: tuple[SourceSpec, ...]
    windows: Mapping[tuple[str, str], np.ndarray]  # (orbiter, probe) -> (K, 2) [s]
    owlt_s: Mapping[tuple[str, str], float]
    earth_rate_bps: float
    earth_windows: np.ndarray | None  # None: always available
    earth_owlt_s: float
    downlink_rate_bps: float  # orbiter -> probe
    orbiter_capacity_bits: float = math.inf
    drop_policy: str = "drop-tail"
    scheduling: str = "independent"
    routing: str = "first-visible"
    fidelity: str = "fluid"
    bundle_bits: float = 1000.0
    event_log: bool = True
    orbiters: tuple[str, ...] = field(default=())


class NetworkEngine:
    """State of one run; build it, call :meth:`run`, then read its attributes."""

    def __init__(self, spec: EngineSpec, env: CountingEnvironment | None = None):
        buf_cls, link_cls = lookup(FIDELITIES, spec.fidelity, "fidelity")
        self._sched = lookup(SCHEDULING_POLICIES, spec.scheduling, "scheduling policy")
        self._route = lookup(ROUTE_CHOICES, spec.routing, "routing")
        self.spec = spec
        self.env = env or CountingEnvironment()
        self.bundle = spec.fidelity == "bundle"
        kw = {"drop_policy": spec.drop_policy}
        orbiters = spec.orbiters or tuple(sorted({o for o, _ in spec.windows}))
        self.orbiters = orbiters
        self.probe_buf, self.sources, self.uplinks = {}, {}, {}
        for s in spec.sources:
            b = buf_cls(s.probe, s.probe, s.dest, s.capacity_bits, **kw)
            b.saturated = math.isinf(s.data_rate_bps)
            self.probe_buf[s.probe] = b
            if self.bundle:
                self.sources[s.probe] = BundleSource(
                    s.probe, s.dest, s.data_rate_bps, spec.bundle_bits
                )
            for o in orbiters:
                if (o, s.probe) in spec.windows:
                    w = spec.windows[(o, s.probe)]
                    owlt = spec.owlt_s.get((o, s.probe), 0.0)
                    rate = s.uplink_rate_bps[o] if o in s.uplink_rate_bps else 0.0
                    self.uplinks[(s.probe, o)] = link_cls(s.probe, o, rate, owlt, w)
        self.data_rate = {s.probe: s.data_rate_bps for s in spec.sources}
        dests = sorted({s.dest for s in spec.sources})
        self.orb_buf, self.downlinks = {}, {}
        for o in orbiters:
            for d in dests:
                self.orb_buf[(o, d)] = buf_cls(f"{o}:{d}", o, d, spec.orbiter_capacity_bits, **kw)
                if d == "earth":
                    link = link_cls(
                        o, d, spec.earth_rate_bps, spec.earth_owlt_s, spec.earth_windows
                    )
                else:
                    w = spec.windows.get((o, d), np.zeros((0, 2)))
                    owlt = spec.owlt_s.get((o, d), 0.0)
                    link = link_cls(o, d, spec.downlink_rate_bps, owlt, w)
                self.downlinks[(o, d)] = link
        self.serving: dict[str, object] = {p: None for p in self.probe_buf}
        self.receiver: dict[str, str | None] = {o: None for o in orbiters}
        nodes = list(self.probe_buf) + list(orbiters)
        self.recorders = {n: LevelRecorder() for n in nodes}
        self.events: list[EventRecord] = []
        self.latencies_s: dict[str, list[float]] = {p: [] for p in self.probe_buf}
        self.t_last = 0.0
        self._gen = 0
        self._pending_t = math.inf
        self._timer_gen: dict[tuple, int] = {}
        self._timer_t: dict[tuple, float] = {}

    # --- processes -------------------------------------------------------------------

    def _contact_process(self, link):
        for start_s, end_s in link.windows.tolist():
            yield self.env.timeout(max(start_s - self.env.now, 0.0))
            self._on_link(link, True, "contact-start")
            yield self.env.timeout(max(end_s - self.env.now, 0.0))
            self._on_link(link, False, "contact-end")

    def _on_link(self, link, up: bool, kind: str) -> None:
        now = self.env.now
        self._advance_and_settle(now)
        link.up = up
        if self.spec.event_log:
            self.events.append(EventRecord(now, kind, link.name))
        edge = link.dst if link.dst in self.orbiters else link.src  # the orbiter involved
        self._recompute(now, edge)
        self._schedule(now)

    def _on_wakeup(self, gen: int, _event) -> None:
        if gen != self._gen:
            return  # superseded by a later edge: cancelled
        now = self.env.now
        self._pending_t = math.inf
        self._advance_and_settle(now)
        self._recompute(now, None)
        self._schedule(now)

    def run(self, duration_s: float) -> None:
        """Run on [0, duration_s] and bring every buffer to duration_s."""
        for link in [*self.uplinks.values(), *self.downlinks.values()]:
            if link.windows is not None:
                self.env.process(self._contact_process(link))
        self._record(0.0)
        self._recompute(0.0, "*")
        self._schedule(0.0)
        self.env.run(until=duration_s)
        self._advance_and_settle(duration_s)
        self._record(duration_s)

    # --- pure steps --------------------------------------------------------------------

    def _all_buffers(self):
        return [*self.probe_buf.values(), *self.orb_buf.values()]

    def _node_level(self, node: str) -> float:
        if node in self.probe_buf:
            return self.probe_buf[node].level_bits
        return sum(b.level_bits for (o, _d), b in self.orb_buf.items() if o == node)

    def _record(self, t_s: float, nodes=None) -> None:
        for n in self.recorders if nodes is None else nodes:
            self.recorders[n].record(t_s, self._node_level(n))

    def _log(self, t_s: float, kinds: list[str], subject: str) -> None:
        if self.spec.event_log:
            self.events.extend(EventRecord(t_s, k, subject) for k in kinds)

    def _advance_and_settle(self, t_s: float) -> None:
        """Bring every buffer and link to t_s and resolve what is due (both fidelities)."""
        for b in self._all_buffers():
            b.advance_to(t_s)
        for link in [*self.uplinks.values(), *self.downlinks.values()]:
            link.advance_to(t_s)
        for p in self.probe_buf:
            if self.bundle:
                self._flush_source(p, t_s)
            self._settle_buffer(self.probe_buf[p], t_s)
        for link in self.uplinks.values():
            self._arrive(link, t_s)
        for buf in self.orb_buf.values():
            self._settle_buffer(buf, t_s)
        for link in self.downlinks.values():
            self._arrive(link, t_s)
        if not self.bundle:
            self._record(t_s)

    def _flush_source(self, p: str, t_s: float) -> None:
        """Bundles made by t_s enter p's buffer at their creation times (the level is
        constant in between, so the (before, after) steps are recorded exactly)."""
        buf, rec = self.probe_buf[p], self.recorders[p]
        for b in self.sources[p].settle(t_s):
            buf.advance_to(b.created_s)
            rec.record(b.created_s, buf.level_bits)
            buf.accept(b)
            rec.record(b.created_s, buf.level_bits)

    def _settle_buffer(self, buf, t_s: float) -> None:
        before, sent_before = buf.level_bits, buf.sent_bits
        kinds, done = buf.settle(t_s)
        self._log(t_s, kinds, buf.name)
        link = (
            self.serving[buf.node]
            if buf.node in self.probe_buf
            else self.downlinks[(buf.node, buf.dest)]
        )
        for b in done:
            link.send(b, t_s)
        if not self.bundle and buf.sent_bits != sent_before and link is not None:
            self._cross_at_once(link, buf.dest, buf.sent_bits - sent_before, t_s)
        if self.bundle and buf.level_bits != before:
            self.recorders[buf.node].record(
                t_s, self._node_level(buf.node) - buf.level_bits + before
            )
            self._record(t_s, [buf.node])
        if done and link.owlt_s == 0:
            self._arrive(link, t_s)

    def _cross_at_once(self, link, dest: str, bits: float, t_s: float) -> None:
        """Fluid: a remainder a buffer snapped out at t_s (at most 1 us of its flow, see
        fluid._SNAP_S) crosses the link at once, so every bit stays accounted for."""
        link.departed_bits += bits
        link.arrived_bits += bits
        if link.dst in self.orbiters:
            self.orb_buf[(link.dst, dest)].inject(t_s, bits)

    def _arrive(self, link, t_s: float) -> None:
        got = link.settle(t_s)
        if not self.bundle:
            return
        for b in got:
            if link.dst in self.orbiters:
                q = self.orb_buf[(link.dst, b.dst)]
                q.advance_to(t_s)
                before = self._node_level(link.dst)
                q.accept(b, t_s)
                self.recorders[link.dst].record(t_s, before)
                self._record(t_s, [link.dst])
                self._settle_buffer(q, t_s)  # a zero-length head completes at once
                self._schedule_obj(("buf", q.name), q, t_s)
            else:
                self.latencies_s[b.src].append(t_s - b.created_s)

    # --- bundle mode: one timer per object, O(1) work per bundle ------------------------

    def _schedule_obj(self, key, obj, t_s: float) -> None:
        if key[0] == "buf":
            t_next = t_s + obj.time_to_next_s()
        elif key[0] == "src":
            served = self.probe_buf[obj.src].service_bps > 0
            t_next = obj.next_creation_s() if served else math.inf
        else:
            t_next = obj.next_arrival_s()
        if self._timer_t.get(key) == t_next:
            return
        gen = self._timer_gen[key] = self._timer_gen.get(key, 0) + 1
        self._timer_t[key] = t_next
        if math.isfinite(t_next):
            ev = self.env.timeout(max(t_next - t_s, 0.0))
            ev.callbacks.append(partial(self._on_obj, key, obj, gen))

    def _on_obj(self, key, obj, gen: int, _event) -> None:
        if self._timer_gen[key] != gen:
            return
        now = self.env.now
        self._timer_t[key] = math.inf
        if key[0] == "src":
            self._flush_source(obj.src, now)
            buf = self.probe_buf[obj.src]
            self._schedule_obj(("buf", buf.name), buf, now)
        elif key[0] == "buf":
            obj.advance_to(now)
            self._settle_buffer(obj, now)
            if obj.saturated:
                self._refill(obj, now)
            link = self.serving.get(obj.node) if obj.node in self.probe_buf else None
            if link is not None and link.owlt_s > 0:
                self._schedule_obj(("link", link.name), link, now)
            elif obj.node in self.orbiters and self.downlinks[(obj.node, obj.dest)].owlt_s > 0:
                dl = self.downlinks[(obj.node, obj.dest)]
                self._schedule_obj(("link", dl.name), dl, now)
        else:
            self._arrive(obj, now)
        self._schedule_obj(key, obj, now)

    def _refill(self, buf, t_s: float) -> None:
        if buf.saturated and buf.service_bps > 0 and not buf.queue:
            self._record(t_s, [buf.node])
            buf.accept(self.sources[buf.node].make(t_s))
            self._record(t_s, [buf.node])

    def _next_downlink_s(self, orbiter: str, dest: str, t_s: float) -> float:
        """Earliest time >= t_s the orbiter -> dest link is available."""
        link = self.downlinks[(orbiter, dest)]
        if link.windows is None or link.up:
            return t_s
        w = link.windows
        k = int(np.searchsorted(w[:, 1], t_s, side="right"))  # first window ending after t_s
        return max(float(w[k, 0]), t_s) if k < len(w) else math.inf

    def _recompute(self, t_s: float, edge: str | None) -> None:
        requested = {}
        for p in self.probe_buf:
            cands = [o for o in self.orbiters if (p, o) in self.uplinks and self.uplinks[(p, o)].up]
            dest = self.probe_buf[p].dest
            requested[p] = self._route(cands, lambda o, d=dest: self._next_downlink_s(o, d, t_s))
        if self._sched is not None:
            levels = {p: b.level_bits for p, b in self.probe_buf.items()}
            for o in self.orbiters:
                vis = [p for p in self.probe_buf if requested[p] == o]
                at_edge = edge in ("*", o)
                self.receiver[o] = self._sched(vis, levels, self.receiver[o], at_edge)
                for p in vis:
                    if p != self.receiver[o]:
                        requested[p] = None
        for p, buf in self.probe_buf.items():
            o = requested[p]
            link = self.uplinks[(p, o)] if o is not None else None
            self.serving[p] = link
            rate = link.rate_bps if link is not None else 0.0
            if self.bundle:
                buf.set_service(rate)
                self._refill(buf, t_s)
            else:
                buf.set_rates(self.data_rate[p], rate)
                for o in self.orbiters:
                    up = self.uplinks.get((p, o))
                    if up is not None:
                        up.set_departure(buf.out_bps if up is link else 0.0, t_s)
        for (o, d), buf in self.orb_buf.items():
            dl = self.downlinks[(o, d)]
            rate = dl.rate_bps if dl.up else 0.0
            if self.bundle:
                buf.set_service(rate)
            else:
                inflow = sum(
                    up.arr_bps
                    for (p, oo), up in self.uplinks.items()
                    if oo == o and self.probe_buf[p].dest == d
                )
                buf.set_rates(inflow, rate)
                dl.set_departure(buf.out_bps, t_s)

    def _schedule(self, t_s: float) -> None:
        """Schedule the next internal event: fluid, one global wakeup; bundle, a timer
        per buffer, link and source."""
        if self.bundle:
            for p, src in self.sources.items():
                self._schedule_obj(("src", p), src, t_s)
            for b in self._all_buffers():
                self._schedule_obj(("buf", b.name), b, t_s)
            for link in [*self.uplinks.values(), *self.downlinks.values()]:
                self._schedule_obj(("link", link.name), link, t_s)
            return
        dts = [b.time_to_next_s() for b in self._all_buffers()]
        dts += [link.next_arrival_s() - t_s for link in self.uplinks.values()]
        dts += [link.next_arrival_s() - t_s for link in self.downlinks.values()]
        dt = max(min(dts, default=math.inf), 0.0)
        t_next = t_s + dt
        if t_next == self._pending_t:
            return
        self._gen += 1
        self._pending_t = t_next
        if math.isfinite(dt):
            ev = self.env.timeout(dt)
            ev.callbacks.append(partial(self._on_wakeup, self._gen))
