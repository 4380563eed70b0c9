"""The naive baseline of the fluid engine: every event revisits every buffer and link.

This is the engine relaysim had before the incremental one (:mod:`relaysim.network.engine`),
kept, fluid fidelity only, as the second method the incremental engine is checked
against (tests) and timed against (``relaysim bench``). At every event it advances and
settles every buffer and link, recomputes every route and rate, records every node and
schedules one global wakeup at the earliest internal event, so its cost per event grows
with the number of nodes. It builds on the same buffer and link classes and the same
policies, so a difference between the two engines is a difference of bookkeeping.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np

from ..network.engine import CountingEnvironment, EngineSpec
from ..network.fluid import FluidBuffer
from ..network.fluid_link import FluidLink
from ..network.links import next_available_s
from ..network.policies import SCHEDULING_POLICIES
from ..network.records import EventRecord, LevelRecorder
from ..network.routing import ROUTE_CHOICES
from ..physics.registry import lookup


class FullRecomputeEngine:
    """Fluid run of an :class:`~relaysim.network.engine.EngineSpec`, recomputing all.

    Parameters
    ----------
    spec : EngineSpec
        The run; its ``fidelity`` must be "fluid".

    Attributes
    ----------
    probe_buf, orb_buf : dict
        The buffers, by probe and by (orbiter, destination).
    uplinks, downlinks : dict
        The links, by (probe, orbiter) and by (orbiter, destination).
    recorders : dict of str to LevelRecorder
        Breakpoints of every node's level.
    env : CountingEnvironment
        The SimPy environment (``event_count`` after the run).
    """

    def __init__(self, spec: EngineSpec):
        if spec.fidelity != "fluid":
            raise ValueError(f"the full-recompute baseline is fluid only (got {spec.fidelity!r})")
        self._sched = lookup(SCHEDULING_POLICIES, spec.scheduling, "scheduling policy")
        self._route = lookup(ROUTE_CHOICES, spec.routing, "routing").choose
        self.spec = spec
        self.env = CountingEnvironment()
        kw = {"drop_policy": spec.drop_policy}
        self.orbiters = orbiters = spec.orbiters or tuple(sorted({o for o, _ in spec.windows}))
        self.probe_buf, self.uplinks = {}, {}
        for s in spec.sources:
            b = FluidBuffer(s.probe, s.probe, s.dest, s.capacity_bits, **kw)
            b.saturated = math.isinf(s.data_rate_bps)
            self.probe_buf[s.probe] = b
            for o in orbiters:
                if (o, s.probe) in spec.windows:
                    rate = s.uplink_rate_bps.get(o, 0.0)
                    owlt = spec.owlt_s.get((o, s.probe), 0.0)
                    w = spec.windows[(o, s.probe)]
                    self.uplinks[(s.probe, o)] = FluidLink(s.probe, o, rate, owlt, w)
        self.data_rate = {s.probe: s.data_rate_bps for s in spec.sources}
        self.orb_buf, self.downlinks = {}, {}
        for o in orbiters:
            for d in sorted({s.dest for s in spec.sources}):
                self.orb_buf[(o, d)] = FluidBuffer(
                    f"{o}:{d}", o, d, spec.orbiter_capacity_bits, **kw
                )
                if d == "earth":
                    args = (spec.earth_rate_bps, spec.earth_owlt_s, spec.earth_windows)
                else:
                    w = spec.windows.get((o, d), np.zeros((0, 2)))
                    args = (spec.downlink_rate_bps, spec.owlt_s.get((o, d), 0.0), w)
                self.downlinks[(o, d)] = FluidLink(o, d, *args)
        self.uplinks_of = {
            p: [u for (q, _o), u in self.uplinks.items() if q == p] for p in self.probe_buf
        }
        self.queues_of = {
            o: [b for (oo, _d), b in self.orb_buf.items() if oo == o] for o in orbiters
        }
        self.latencies_s: dict[str, list[float]] = {p: [] for p in self.probe_buf}
        self.serving: dict[str, FluidLink | None] = dict.fromkeys(self.probe_buf)
        self.receiver: dict[str, str | None] = dict.fromkeys(orbiters)
        self.recorders = {n: LevelRecorder() for n in [*self.probe_buf, *orbiters]}
        self.events: list[EventRecord] = []
        self._gen = 0
        self._pending_t = math.inf

    def all_buffers(self) -> list[FluidBuffer]:
        """Every buffer.

        Returns
        -------
        list of FluidBuffer
            The probes' stores, then the orbiters' queues.
        """
        return [*self.probe_buf.values(), *self.orb_buf.values()]

    def all_links(self) -> list[FluidLink]:
        """Every link.

        Returns
        -------
        list of FluidLink
            The uplinks, then the downlinks.
        """
        return [*self.uplinks.values(), *self.downlinks.values()]

    def _contact_process(self, link):
        for start_s, end_s in link.windows.tolist():
            yield self.env.timeout(max(start_s - self.env.now, 0.0))
            self._on_event(link, True)
            yield self.env.timeout(max(end_s - self.env.now, 0.0))
            self._on_event(link, False)

    def _on_event(self, link, up: bool | None, gen: int | None = None, _event=None) -> None:
        if link is None and gen != self._gen:
            return  # a wakeup superseded by a later edge
        now = self.env.now
        self._pending_t = math.inf if link is None else self._pending_t
        self._advance_and_settle(now)
        edge = None
        if link is not None:
            link.up = up
            if self.spec.event_log:
                self.events.append(
                    EventRecord(now, "contact-" + ("start" if up else "end"), link.name)
                )
            edge = link.dst if link.dst in self.orbiters else link.src
        self._recompute(now, edge)
        self._schedule(now)

    def run(self, duration_s: float) -> None:
        """Run on [0, duration_s] and bring every buffer to duration_s.

        Parameters
        ----------
        duration_s : float
            End of the run [s].
        """
        for link in self.all_links():
            if link.windows is not None:
                self.env.process(self._contact_process(link))
        for n, rec in self.recorders.items():
            rec.record(0.0, self._node_level(n))
        self._recompute(0.0, "*")
        self._schedule(0.0)
        self.env.run(until=duration_s)
        self._advance_and_settle(duration_s)

    def _node_level(self, node: str) -> float:
        if node in self.probe_buf:
            return self.probe_buf[node].level_bits
        return sum(b.level_bits for (o, _d), b in self.orb_buf.items() if o == node)

    def _advance_and_settle(self, t_s: float) -> None:
        for b in self.all_buffers():
            b.advance_to(t_s)
        for link in self.all_links():
            link.advance_to(t_s)
        for p, buf in self.probe_buf.items():
            self._settle_buffer(buf, self.serving[p], t_s)
        for link in self.uplinks.values():
            link.settle(t_s)
        for (o, d), buf in self.orb_buf.items():
            self._settle_buffer(buf, self.downlinks[(o, d)], t_s)
        for link in self.downlinks.values():
            link.settle(t_s)
        for n, rec in self.recorders.items():
            rec.record(t_s, self._node_level(n))

    def _settle_buffer(self, buf, link, t_s: float) -> None:
        kinds, remainders = buf.settle(t_s)
        if self.spec.event_log:
            self.events.extend(EventRecord(t_s, k, buf.name) for k in kinds)
        for bits in remainders:  # crosses the link at once (fluid._SNAP_S)
            link.departed_bits += bits
            link.arrived_bits += bits
            if link.dst in self.orbiters:
                self.orb_buf[(link.dst, buf.dest)].receive(bits, t_s)

    def _recompute(self, t_s: float, edge: str | None) -> None:
        requested = {}
        for p in self.probe_buf:
            cands = [o for o in self.orbiters if (p, o) in self.uplinks and self.uplinks[(p, o)].up]
            dest = self.probe_buf[p].dest
            requested[p] = self._route(
                cands, lambda o, d=dest: next_available_s(self.downlinks[(o, d)], t_s)
            )
        if self._sched is not None:
            levels = {p: b.level_bits for p, b in self.probe_buf.items()}
            for o in self.orbiters:
                vis = [p for p in self.probe_buf if requested[p] == o]
                self.receiver[o] = self._sched(vis, levels, self.receiver[o], edge in ("*", o))
                for p in vis:
                    if p != self.receiver[o]:
                        requested[p] = None
        for p, buf in self.probe_buf.items():
            o = requested[p]
            link = self.uplinks[(p, o)] if o is not None else None
            self.serving[p] = link
            buf.set_rates(self.data_rate[p], link.rate_bps if link is not None else 0.0)
            for o in self.orbiters:
                up = self.uplinks.get((p, o))
                if up is not None:
                    up.set_departure(buf.out_bps if up is link else 0.0, t_s)
        for (o, d), buf in self.orb_buf.items():
            dl = self.downlinks[(o, d)]
            inflow = sum(
                up.arr_bps
                for (p, oo), up in self.uplinks.items()
                if oo == o and self.probe_buf[p].dest == d
            )
            buf.set_rates(inflow, dl.rate_bps if dl.up else 0.0)
            dl.set_departure(buf.out_bps, t_s)

    def _schedule(self, t_s: float) -> None:
        dts = [b.time_to_next_s() for b in self.all_buffers()]
        dts += [link.next_event_s() - t_s for link in self.all_links()]
        t_next = t_s + max(min(dts, default=math.inf), 0.0)
        if t_next == self._pending_t:
            return
        self._gen += 1
        self._pending_t = t_next
        if math.isfinite(t_next):
            ev = self.env.timeout(t_next - t_s)
            ev.callbacks.append(partial(self._on_event, None, None, self._gen))
