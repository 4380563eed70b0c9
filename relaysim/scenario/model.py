"""The validated scenario: frozen dataclasses, SI floats inside.

Built only by :func:`relaysim.scenario.load.load_scenario`; every field is already
checked and converted (km -> m, h -> s, kbit/s -> bit/s, deg -> rad).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..network.ranging import RangingConfig
from ..physics.body import Ellipsoid
from ..physics.propagate import PropagationSettings

if TYPE_CHECKING:
    from .cost import CostEstimate


@dataclass(frozen=True)
class OrbiterSpec:
    name: str
    state0: tuple[float, ...]
    """Initial rotating-frame state (6,) [m, m/s]."""

    @property
    def state0_array(self) -> np.ndarray:
        return np.array(self.state0)


@dataclass(frozen=True)
class ProbeSpec:
    name: str
    lat_rad: float
    lon_rad: float


@dataclass(frozen=True)
class TrafficSpec:
    data_rate_bps: float
    alpha: float
    send_rate_bps: float | None  # None: "auto", eq. (7)
    buffer_capacity_bits: float
    drop_policy: str
    fidelity: str
    bundle_bits: float


@dataclass(frozen=True)
class RelaySpec:
    link_rate_bps: float
    matrix: bool
    scheduling: str


@dataclass(frozen=True)
class EarthSpec:
    link_rate_bps: float
    orbiter_buffer_capacity_bits: float


@dataclass(frozen=True)
class PropagationSpec:
    rtol: float
    escape_radius_a: float
    sample_step_s: float
    method: str = "dop853"

    def settings(self) -> PropagationSettings:
        """The integrator settings of :func:`relaysim.physics.propagate.propagate`."""
        return PropagationSettings(
            rtol=self.rtol, escape_radius_factor=self.escape_radius_a, method=self.method
        )


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str
    description: str
    seed: int
    duration_s: float
    duration_key: str
    duration_value: float
    period_s: float | None
    """Osculating two-body period of the first orbiter [s] (None if unbound)."""
    body: Ellipsoid
    gravity: str
    orbiters: tuple[OrbiterSpec, ...]
    probes: tuple[ProbeSpec, ...]
    probe_layout: dict | None
    elevation_mask_rad: float
    traffic: TrafficSpec
    relay: RelaySpec
    earth: EarthSpec
    ranging: RangingConfig | None
    propagation: PropagationSpec
    plots: bool
    cost: CostEstimate | None = None
    """What the run will cost (:func:`relaysim.scenario.cost.estimate_cost`), set by the loader."""


__all__ = [
    "Scenario",
    "OrbiterSpec",
    "ProbeSpec",
    "TrafficSpec",
    "RelaySpec",
    "EarthSpec",
    "PropagationSpec",
]
