"""The network as a networkx graph, and earliest-arrival routes over its contacts.

Nodes: probes (``kind="probe"``), orbiters (``"orbiter"``) and ``"earth"`` (``"sink"``).
Directed edges carry ``windows`` ((K, 2) [s]: when the link is up), ``rate_bps`` and
``owlt_s`` (one-way light time). Probe<->orbiter edges exist in both directions with the
contact windows of that pair; orbiter->earth with the Earth link's availability.

:func:`earliest_arrival` is Dijkstra's algorithm on the time-expanded contact graph (the
earliest-delivery rule of contact graph routing, for one bit: no volume): from a node
reached at time t, an edge can be taken at its first up instant >= t and delivers
``owlt_s`` later. Label-setting is exact because arrival times are non-decreasing along a
path (FIFO links).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Mapping

import networkx as nx
import numpy as np


def network_graph(
    windows: Mapping[tuple[str, str], np.ndarray],
    owlt_s: Mapping[tuple[str, str], float] | None = None,
    link_rate_bps: float = math.inf,
    earth_windows: np.ndarray | None = None,
    earth_rate_bps: float = math.inf,
    duration_s: float = math.inf,
) -> nx.MultiDiGraph:
    """Build the graph from {(orbiter, probe): (K, 2) windows [s]}.

    ``earth_windows`` None means the orbiter->earth link is always up on [0, duration_s].

    Parameters
    ----------
    windows : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) [start_s, end_s] contact windows [s], sorted.
    owlt_s : mapping of tuple[str, str] to float, optional
        (orbiter, probe) -> one-way light time [s]; a pair not listed (or None): 0.
    link_rate_bps : float, default inf
        Rate of every probe<->orbiter edge [bit/s].
    earth_windows : numpy.ndarray, optional
        (K, 2) windows [s] of every orbiter->earth edge; None: always up.
    earth_rate_bps : float, default inf
        Rate of every orbiter->earth edge [bit/s].
    duration_s : float, default inf
        Run length [s], the end of the always-up Earth window.

    Returns
    -------
    networkx.MultiDiGraph
        Nodes with a ``kind`` attribute; edges with ``windows``, ``rate_bps`` and
        ``owlt_s`` (0 on the orbiter->earth edges).
    """
    g = nx.MultiDiGraph()
    g.add_node("earth", kind="sink")
    owlt_s = owlt_s or {}
    always = np.array([[0.0, duration_s]])
    for (orb, probe), w in windows.items():
        g.add_node(orb, kind="orbiter")
        g.add_node(probe, kind="probe")
        w = np.asarray(w, dtype=float).reshape(-1, 2)
        lt = float(owlt_s.get((orb, probe), 0.0))
        g.add_edge(probe, orb, windows=w, rate_bps=link_rate_bps, owlt_s=lt)
        g.add_edge(orb, probe, windows=w, rate_bps=link_rate_bps, owlt_s=lt)
    for orb in [n for n, k in g.nodes(data="kind") if k == "orbiter"]:
        ew = always if earth_windows is None else np.asarray(earth_windows, float).reshape(-1, 2)
        g.add_edge(orb, "earth", windows=ew, rate_bps=earth_rate_bps, owlt_s=0.0)
    return g


def first_up_s(windows: np.ndarray, t_s: float) -> float:
    """The first instant >= t_s at which one of the windows (K, 2), sorted, is up.

    t_s itself inside a window, else the next window's start (inf if none).

    Parameters
    ----------
    windows : numpy.ndarray
        (K, 2) [start_s, end_s] windows [s], sorted and disjoint.
    t_s : float
        Time [s].

    Returns
    -------
    float
        The first up instant [s]; inf if no window ends at or after t_s.
    """
    if len(windows) == 0:
        return math.inf
    k = int(np.searchsorted(windows[:, 1], t_s, side="left"))
    if k >= len(windows):
        return math.inf
    return max(float(windows[k, 0]), t_s)


def earliest_arrival(
    g: nx.MultiDiGraph, src: str, dst: str, t0_s: float = 0.0, via: str = "orbiter"
) -> tuple[float, list[str]]:
    """Earliest time data present at ``src`` from ``t0_s`` can reach ``dst``, and the path.

    Intermediate nodes must be of kind ``via`` (a probe does not relay for another
    probe).

    Parameters
    ----------
    g : networkx.MultiDiGraph
        The graph of :func:`network_graph`.
    src, dst : str
        Source and destination nodes.
    t0_s : float, default 0.0
        Time the data is present at src [s].
    via : str, default "orbiter"
        The ``kind`` every intermediate node must have.

    Returns
    -------
    t_s : float
        Earliest arrival time at dst [s]; inf if never.
    path : list of str
        The nodes from src to dst; [] if never.
    """
    t, paths = earliest_arrivals(g, src, t0_s, via)
    return t.get(dst, math.inf), paths(dst)


def earliest_arrivals(g: nx.MultiDiGraph, src: str, t0_s: float = 0.0, via: str = "orbiter"):
    """Earliest arrival from ``src`` at every node, one time-dependent Dijkstra.

    A contact graph is FIFO (leaving later never arrives earlier), so Dijkstra's order
    holds; one run serves every destination of a source, which is what the pair table
    of many probes needs (P runs, not P^2).

    Parameters
    ----------
    g : networkx.MultiDiGraph
        The graph of :func:`network_graph`.
    src : str
        Source node.
    t0_s : float, default 0.0
        Time the data is present at src [s].
    via : str, default "orbiter"
        The ``kind`` every intermediate node must have.

    Returns
    -------
    times : dict of str to float
        Node -> earliest arrival [s] (nodes never reached are absent).
    path : callable
        ``path(dst)``: the nodes from src to dst; [] if never reached.
    """
    best = {src: t0_s}
    prev: dict[str, str] = {}
    heap = [(t0_s, src)]
    done: set[str] = set()
    while heap:
        t, u = heapq.heappop(heap)
        if t > best.get(u, math.inf) or u in done:
            continue
        done.add(u)
        if u != src and g.nodes[u].get("kind") != via:
            continue
        for _, v, data in g.out_edges(u, data=True):
            dep = first_up_s(data["windows"], t)
            arr = dep + data["owlt_s"]
            if arr < best.get(v, math.inf):
                best[v], prev[v] = arr, u
                heapq.heappush(heap, (arr, v))

    def path(dst: str) -> list[str]:
        if dst not in best or math.isinf(best[dst]):
            return []
        out = [dst]
        while out[-1] != src:
            out.append(prev[out[-1]])
        return out[::-1]

    return {k: v for k, v in best.items() if math.isfinite(v)}, path


__all__ = ["network_graph", "earliest_arrival", "earliest_arrivals", "first_up_s"]
