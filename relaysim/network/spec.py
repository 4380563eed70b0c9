"""What one network run is made of: the fidelities' classes and the run's specification.

:data:`FIDELITIES` names the classes of each fidelity; :class:`EngineSpec` (with a
:class:`SourceSpec` per probe) is everything the engine (:mod:`relaysim.network.engine`)
needs, in SI units; :class:`CountingEnvironment` is the SimPy environment it runs in.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import simpy

from relaysim.network.buffers import Buffer
from relaysim.network.bundle import BundleBuffer
from relaysim.network.bundle_link import BundleLink, BundleSource
from relaysim.network.fluid import FluidBuffer
from relaysim.network.fluid_link import FluidLink, FluidSource
from relaysim.network.links import Link


@dataclass(frozen=True)
class Fidelity:
    """The classes of one fidelity (the sink is common to both).

    Parameters
    ----------
    name : str
        The scenario name ("fluid", "bundle").
    buffer : type
        Its :class:`~relaysim.network.buffers.Buffer` subclass.
    link : type
        Its :class:`~relaysim.network.buffers.Link` subclass.
    source : type
        Its source class, ``source(probe, dest, data_rate_bps, bundle_bits)``.
    """

    name: str
    buffer: type[Buffer]
    link: type[Link]
    source: type


FIDELITIES = {
    "fluid": Fidelity("fluid", FluidBuffer, FluidLink, FluidSource),
    "bundle": Fidelity("bundle", BundleBuffer, BundleLink, BundleSource),
}


class CountingEnvironment(simpy.Environment):
    """A SimPy Environment that counts the events it processes (``event_count``).

    Parameters
    ----------
    initial_time : float, default 0.0
        The clock at the start [s].
    """

    def __init__(self, initial_time: float = 0.0):
        super().__init__(initial_time)
        self.event_count = 0

    def step(self) -> None:
        """Process the next event, counting it."""
        self.event_count += 1
        super().step()


@dataclass(frozen=True)
class SourceSpec:
    """A data source at a probe.

    Parameters
    ----------
    probe : str
        The probe.
    data_rate_bps : float
        Data generated [bit/s]; math.inf: saturated, it always has data.
    dest : str
        The destination ("earth" or another probe).
    capacity_bits : float
        The probe's buffer capacity [bit].
    uplink_rate_bps : mapping of str to float
        Orbiter -> uplink rate [bit/s] (an orbiter not listed: 0).
    """

    probe: str
    data_rate_bps: float
    dest: str
    capacity_bits: float
    uplink_rate_bps: Mapping[str, float]


@dataclass(frozen=True)
class EngineSpec:
    """Everything one run needs, in SI units (see simulate.NetworkConfig for defaults).

    Parameters
    ----------
    sources : tuple of SourceSpec
        One per probe.
    windows : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) contact windows [s].
    owlt_s : mapping of tuple[str, str] to float
        (orbiter, probe) -> one-way light time [s] (a pair not listed: 0).
    earth_rate_bps : float
        Orbiter -> Earth rate [bit/s].
    earth_windows : numpy.ndarray or None
        (K, 2) windows [s] of the Earth link; None: always available.
    earth_owlt_s : float
        Orbiter -> Earth light time [s].
    downlink_rate_bps : float
        Orbiter -> probe rate [bit/s].
    orbiter_capacity_bits : float, default inf
        Capacity of each orbiter queue (one per destination) [bit].
    drop_policy : str, default "drop-tail"
        A name of ``DROP_POLICIES``.
    scheduling : str, default "independent"
        A name of ``SCHEDULING_POLICIES``.
    routing : str, default "first-visible"
        A name of ``ROUTE_CHOICES``.
    fidelity : str, default "fluid"
        A name of :data:`FIDELITIES`.
    bundle_bits : float, default 1000.0
        Bundle size in bundle fidelity [bit].
    event_log : bool, default True
        Keep the event log.
    orbiters : tuple of str, default ()
        The orbiters, in routing order; () for those of ``windows``, sorted.
    """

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
