"""The SimPy run: contact processes, and a timer per object at its next internal event.

The cost of a run is that of the events that happen, not of the nodes. Every buffer,
link and source has a timer (a SimPy timeout; a stale one is ignored by its generation
number) at its next internal event: a buffer empties or fills, a bundle completes or is
made, a parcel or a rate change reaches the far end of a link. A process per link with
windows yields to its contact edges. An event touches only what it changes: touching a
buffer brings it to now, resolves what is due, hands its parcels to its outgoing link,
sets its rates and passes a changed outflow down the path (probe -> uplink -> orbiter
queue per destination -> downlink -> a :class:`~relaysim.network.links.Sink`), never
upstream. A contact edge re-decides only the routes it can change and, with a shared
receiver, the receivers of the orbiters whose candidates changed.

Both fidelities run through this one path (:data:`FIDELITIES`, the interface in
:mod:`relaysim.network.buffers`). The full recompute it replaced is the naive baseline in
:mod:`relaysim.bench.full_recompute`; both give the same results.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np

from relaysim.network.buffers import Buffer
from relaysim.network.links import Link, Sink, next_available_s
from relaysim.network.policies import SCHEDULING_POLICIES
from relaysim.network.records import EventRecord, LevelRecorder
from relaysim.network.routing import ROUTE_CHOICES
from relaysim.network.spec import FIDELITIES, CountingEnvironment, EngineSpec, SourceSpec
from relaysim.physics.registry import lookup

_INF = math.inf

__all__ = ["FIDELITIES", "CountingEnvironment", "EngineSpec", "NetworkEngine", "SourceSpec"]


class NetworkEngine:
    """State of one run; build it, call :meth:`run`, then read its attributes.

    Parameters
    ----------
    spec : EngineSpec
        The run.
    env : CountingEnvironment, optional
        The SimPy environment to run in (default: a new one).

    Attributes
    ----------
    probe_buf : dict of str to Buffer
        Each probe's store.
    orb_buf : dict of tuple[str, str] to Buffer
        Each orbiter's queue per destination, by (orbiter, destination).
    uplinks : dict of tuple[str, str] to Link
        By (probe, orbiter), for the pairs with windows.
    downlinks : dict of tuple[str, str] to Link
        By (orbiter, destination).
    sinks : dict of str to Sink
        The destinations.
    recorders : dict of str to LevelRecorder
        Breakpoints of each node's total level (probes and orbiters).
    events : list of EventRecord
        The event log (empty when ``spec.event_log`` is False).
    """

    def __init__(self, spec: EngineSpec, env: CountingEnvironment | None = None):
        fid = lookup(FIDELITIES, spec.fidelity, "fidelity")
        self._sched = lookup(SCHEDULING_POLICIES, spec.scheduling, "scheduling policy")
        self._route = lookup(ROUTE_CHOICES, spec.routing, "routing")
        self.spec = spec
        self.env = env or CountingEnvironment()
        kw = {"drop_policy": spec.drop_policy}
        self.orbiters = orbiters = spec.orbiters or tuple(sorted({o for o, _ in spec.windows}))
        self.probe_buf: dict[str, Buffer] = {}
        self.sources, self.uplinks = {}, {}
        self.uplinks_of: dict[str, list[Link]] = {}  # probe -> its uplinks, orbiter order
        self._probe_index = {s.probe: k for k, s in enumerate(spec.sources)}
        for s in spec.sources:
            b = fid.buffer(s.probe, s.probe, s.dest, s.capacity_bits, **kw)
            b.saturated = math.isinf(s.data_rate_bps)
            self.probe_buf[s.probe] = b
            self.sources[s.probe] = fid.source(s.probe, s.dest, s.data_rate_bps, spec.bundle_bits)
            ups = self.uplinks_of[s.probe] = []
            for o in (o for o in orbiters if (o, s.probe) in spec.windows):
                owlt, rate = spec.owlt_s.get((o, s.probe), 0.0), s.uplink_rate_bps.get(o, 0.0)
                ups.append(fid.link(s.probe, o, rate, owlt, spec.windows[(o, s.probe)]))
                self.uplinks[(s.probe, o)] = ups[-1]
        dests = sorted({s.dest for s in spec.sources})
        self.sinks = {d: Sink(d) for d in dests}
        self.orb_buf: dict[tuple[str, str], Buffer] = {}
        self.downlinks: dict[tuple[str, str], Link] = {}
        self.queues_of: dict[str, list[Buffer]] = {o: [] for o in orbiters}
        for o in orbiters:
            for d in dests:
                q = fid.buffer(f"{o}:{d}", o, d, spec.orbiter_capacity_bits, **kw)
                self.orb_buf[(o, d)] = q
                self.queues_of[o].append(q)
                if d == "earth":
                    args = (spec.earth_rate_bps, spec.earth_owlt_s, spec.earth_windows)
                else:
                    w = spec.windows.get((o, d), np.zeros((0, 2)))
                    args = (spec.downlink_rate_bps, spec.owlt_s.get((o, d), 0.0), w)
                self.downlinks[(o, d)] = fid.link(o, d, *args)
        # wiring: what a link feeds, what a buffer sends on, who may use a downlink
        self._feeds: dict[Link, Buffer | Sink] = {}
        for (p, o), up in self.uplinks.items():
            self._feeds[up] = self.orb_buf[(o, self.probe_buf[p].dest)]
        for (_o, d), dl in self.downlinks.items():
            self._feeds[dl] = self.sinks[d]
        self._out: dict[Buffer, Link | None] = dict.fromkeys(self.probe_buf.values())
        for key, q in self.orb_buf.items():
            self._out[q] = self.downlinks[key]
        self._probes_via: dict[tuple[str, str], list[str]] = {k: [] for k in self.downlinks}
        for p, o in self.uplinks:
            self._probes_via[(o, self.probe_buf[p].dest)].append(p)
        self._source_of = {self.probe_buf[p]: src for p, src in self.sources.items()}
        self._parcel_source = {b: s for b, s in self._source_of.items() if s.makes_parcels}
        self._inflow: dict[Buffer, list] = {q: [0.0, 0] for q in self.orb_buf.values()}
        self._applied: dict[Link, float] = {}  # arrival rate each link's far end takes in
        self._route_of: dict[str, str | None] = dict.fromkeys(self.probe_buf)
        self._routed: dict[str, set[str]] = {o: set() for o in orbiters}  # orbiter -> probes
        self.receiver: dict[str, str | None] = dict.fromkeys(orbiters)
        self.recorders = {n: LevelRecorder() for n in [*self.probe_buf, *orbiters]}
        self._recorder_of: dict[Buffer, tuple[LevelRecorder, list[Buffer] | None]] = {
            b: (self.recorders[p], None) for p, b in self.probe_buf.items()
        }  # each buffer's node: its recorder and, at an orbiter, the queues summed
        for (o, _d), q in self.orb_buf.items():
            self._recorder_of[q] = (self.recorders[o], self.queues_of[o])
        self.events: list[EventRecord] = []
        self._timer_t: dict[object, float] = {}
        self._timer_gen: dict[object, int] = {}

    # --- public ------------------------------------------------------------------------

    @property
    def latencies_s(self) -> dict[str, list[float]]:
        """Source probe -> end-to-end delays [s] of its bundles (empty lists in fluid)."""
        out: dict[str, list[float]] = {p: [] for p in self.probe_buf}
        for sink in self.sinks.values():
            for p, lat in sink.latencies_s.items():
                out[p].extend(lat)
        return out

    def serving(self, probe: str) -> Link | None:
        """The uplink a probe sends on now.

        Parameters
        ----------
        probe : str
            The probe.

        Returns
        -------
        Link or None
            Its uplink in use; None while it holds its data.
        """
        return self._out[self.probe_buf[probe]]

    def all_buffers(self) -> list[Buffer]:
        """Every buffer.

        Returns
        -------
        list of Buffer
            The probes' stores, then the orbiters' queues.
        """
        return [*self.probe_buf.values(), *self.orb_buf.values()]

    def all_links(self) -> list[Link]:
        """Every link.

        Returns
        -------
        list of Link
            The uplinks, then the downlinks.
        """
        return [*self.uplinks.values(), *self.downlinks.values()]

    def run(self, duration_s: float) -> None:
        """Run on [0, duration_s] and bring every buffer and link to duration_s.

        Parameters
        ----------
        duration_s : float
            End of the run [s].
        """
        for link in self.all_links():
            if link.windows is not None:
                self.env.process(self._contact_process(link))
        for n in self.recorders:
            self._record(n, 0.0)
        for p in self.probe_buf:
            self._touch(self.probe_buf[p], 0.0)
        for q in self.orb_buf.values():
            self._set_rates(q, 0.0)
        self.env.run(until=duration_s)
        self._finish(duration_s)

    # --- events ------------------------------------------------------------------------

    def _contact_process(self, link: Link):
        for start_s, end_s in link.windows.tolist():
            yield self.env.timeout(max(start_s - self.env.now, 0.0))
            self._on_edge(link, True)
            yield self.env.timeout(max(end_s - self.env.now, 0.0))
            self._on_edge(link, False)

    def _on_edge(self, link: Link, up: bool) -> None:
        """A contact edge: bring the link's sender to now, flip the link, re-decide."""
        t = self.env.now
        uplink = link.dst in self.orbiters
        sender = self.probe_buf[link.src] if uplink else self.orb_buf[(link.src, link.dst)]
        self._touch(sender, t)
        link.up = up
        if self.spec.event_log:
            self.events.append(EventRecord(t, "contact-start" if up else "contact-end", link.name))
        if uplink:
            orbiter, reroute = link.dst, [link.src]
        else:
            orbiter = link.src
            self._set_rates(sender, t)
            reroute = self._probes_via[(orbiter, link.dst)] if self._route.uses_onward else []
        self._decide(t, orbiter, reroute)

    def _fire(self, obj, handler, gen: int, _event) -> None:
        if self._timer_gen[obj] != gen:
            return  # superseded by a later change
        self._timer_t[obj] = math.inf
        handler(obj, self.env.now)

    def _reschedule(self, obj, t_next: float, handler, t_s: float) -> None:
        """Keep one live timer for obj at t_next (inf: none)."""
        if self._timer_t.get(obj, _INF) == t_next:
            return
        gen = self._timer_gen[obj] = self._timer_gen.get(obj, 0) + 1
        self._timer_t[obj] = t_next
        if t_next < _INF:  # finite (a time is never NaN or -inf)
            ev = self.env.timeout(t_next - t_s if t_next > t_s else 0.0)
            ev.callbacks.append(partial(self._fire, obj, handler, gen))

    # --- routing and receivers (at contact edges only) ---------------------------------

    def _next_onward_s(self, orbiter: str, dest: str, t_s: float) -> float:
        return next_available_s(self.downlinks[(orbiter, dest)], t_s)

    def _decide(self, t_s: float, edge_orbiter: str, reroute) -> None:
        """Re-route the probes in ``reroute``; with a shared receiver, re-choose the
        receivers of the edge's orbiter and of every orbiter whose candidates changed;
        then serve every probe whose link changed."""
        changed = {edge_orbiter}
        for p in reroute:
            dest = self.probe_buf[p].dest
            cands = [up.dst for up in self.uplinks_of[p] if up.up]
            new = self._route.choose(cands, lambda o, d=dest: self._next_onward_s(o, d, t_s))
            old = self._route_of[p]
            if new != old:
                self._route_of[p] = new
                for o, op in ((old, set.discard), (new, set.add)):
                    if o is not None:
                        op(self._routed[o], p)
                        changed.add(o)
        if self._sched is None:
            for p in reroute:
                self._serve(p, self._route_of[p], t_s)
            return
        for o in sorted(changed, key=self.orbiters.index):
            vis = sorted(self._routed[o], key=self._probe_index.__getitem__)
            levels = {}
            for p in vis:
                self._touch(self.probe_buf[p], t_s)
                levels[p] = self.probe_buf[p].level_bits
            self.receiver[o] = self._sched(vis, levels, self.receiver[o], o == edge_orbiter)
            for p in vis:
                self._serve(p, o if p == self.receiver[o] else None, t_s)
        for p in reroute:
            if self._route_of[p] is None:
                self._serve(p, None, t_s)

    def _serve(self, probe: str, orbiter: str | None, t_s: float) -> None:
        """Make the probe send on its uplink to ``orbiter`` (None: on none)."""
        buf = self.probe_buf[probe]
        link = self.uplinks[(probe, orbiter)] if orbiter is not None else None
        old = self._out[buf]
        if link is old:
            return
        self._touch(buf, t_s)
        self._out[buf] = link
        if old is not None:
            self._depart(old, 0.0, t_s)
        self._set_rates(buf, t_s)

    # --- the touch: bring one buffer to now and pass what changed downstream -----------

    def _touch(self, buf: Buffer, t_s: float) -> None:
        """Bring buf to t_s, take its source's parcels, resolve what is due, set its
        rates; record its node's breakpoints."""
        src = self._parcel_source.get(buf)
        if src is not None:
            for parcel in src.settle(t_s):  # bundles made since the last touch, each at
                buf.advance_to(parcel.created_s)  # its own time (the level is constant
                self._record_buffer(buf, parcel.created_s)  # in between when not served)
                buf.receive(parcel, parcel.created_s)
                self._record_buffer(buf, parcel.created_s)
        buf.advance_to(t_s)
        if buf.step_levels:
            self._record_buffer(buf, t_s)
        kinds, parcels = buf.settle(t_s)
        if kinds and self.spec.event_log:
            self.events.extend(EventRecord(t_s, k, buf.name) for k in kinds)
        out = self._out[buf]
        for parcel in parcels:
            out.send(parcel, t_s)
        self._set_rates(buf, t_s)
        if parcels:
            self._link_changed(out, t_s)

    def _set_rates(self, buf: Buffer, t_s: float) -> None:
        """Rates of buf from its inflow and its link; a saturated bundle source refills;
        the outflow goes onto the outgoing link; timers follow."""
        out = self._out[buf]
        service = out.rate_bps if out is not None and out.up else 0.0
        src = self._source_of.get(buf)
        inflow = src.inflow_bps if src is not None else self._inflow[buf][0]
        buf.set_rates(inflow, service)
        parcels = src is not None and src.makes_parcels
        if parcels and buf.needs_data():
            buf.receive(src.make(t_s), t_s)
        self._record_buffer(buf, t_s)
        if out is not None and buf.out_bps != out.dep_bps:
            out.set_departure(buf.out_bps, t_s)
            self._link_changed(out, t_s)
        self._reschedule(buf, buf.next_event_s(), self._touch, t_s)
        if parcels:
            t_src = src.next_creation_s() if buf.service_bps > 0 else math.inf
            self._reschedule(src, t_src, self._on_source, t_s)

    def _on_source(self, src, t_s: float) -> None:
        self._touch(self.probe_buf[src.src], t_s)

    def _depart(self, link: Link, rate_bps: float, t_s: float) -> None:
        if rate_bps != link.dep_bps:
            link.set_departure(rate_bps, t_s)
            self._link_changed(link, t_s)

    def _link_changed(self, link: Link, t_s: float) -> None:
        t_next = link.next_event_s()
        if t_next <= t_s or link.arr_bps != self._applied.get(link, 0.0):
            self._arrive(link, t_s)
        else:
            self._reschedule(link, t_next, self._arrive, t_s)

    def _arrive(self, link: Link, t_s: float) -> None:
        """What reaches the far end of link by t_s: parcels, and a new arrival rate."""
        before = self._applied.get(link, 0.0)  # the arrival rate the far end has now
        parcels = link.settle(t_s)
        self._applied[link] = link.arr_bps
        target = self._feeds[link]
        if isinstance(target, Sink):
            for parcel in parcels:
                target.receive(parcel, t_s)
        elif parcels or link.arr_bps != before:
            target.advance_to(t_s)
            if target.step_levels:
                self._record_buffer(target, t_s)
            for parcel in parcels:
                target.receive(parcel, t_s)
            self._add_inflow(target, before, link.arr_bps)
            self._touch(target, t_s)
        self._reschedule(link, link.next_event_s(), self._arrive, t_s)

    def _add_inflow(self, q: Buffer, old_bps: float, new_bps: float) -> None:
        """Running sum of a queue's continuous inflow; exactly 0 when nothing flows in."""
        if old_bps == new_bps:
            return
        acc = self._inflow[q]
        acc[1] += (new_bps != 0) - (old_bps != 0)
        acc[0] = acc[0] + new_bps - old_bps if acc[1] else 0.0

    # --- records -----------------------------------------------------------------------

    def _node_level(self, node: str, t_s: float) -> float:
        if node in self.probe_buf:
            return self.probe_buf[node].level_bits
        total = 0.0
        for q in self.queues_of[node]:
            q.advance_to(t_s)
            total += q.level_bits
        return total

    def _record(self, node: str, t_s: float) -> None:
        self.recorders[node].record(t_s, self._node_level(node, t_s))

    def _record_buffer(self, buf: Buffer, t_s: float) -> None:
        """:meth:`_record` of buf's node (the same level, summed in the same order)."""
        recorder, queues = self._recorder_of[buf]
        if queues is None:
            recorder.record(t_s, buf.level_bits)
            return
        total = 0.0
        for q in queues:
            q.advance_to(t_s)
            total += q.level_bits
        recorder.record(t_s, total)

    def _finish(self, t_s: float) -> None:
        """At the end: resolve what is due at t_s everywhere, bring every link to t_s."""
        for buf in self.probe_buf.values():
            self._touch(buf, t_s)
        for link in self.uplinks.values():
            self._arrive(link, t_s)
        for q in self.orb_buf.values():
            self._touch(q, t_s)
        for link in self.all_links():
            self._arrive(link, t_s)
        for n in self.recorders:
            self._record(n, t_s)
