"""The validated scenario: frozen dataclasses, SI floats inside.

Built only by :func:`relaysim.scenario.load.load_scenario`; every field is already
checked and converted (km -> m, h -> s, kbit/s -> bit/s, deg -> rad).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..estimation.navigation_config import NavigationConfig
from ..network.ranging import RangingConfig
from ..physics.body import CATALOGUE, Ellipsoid
from ..physics.dynamics import Dynamics
from ..physics.fields import FieldSource, real_field
from ..physics.forces import BodyFixedForce, GravityForce
from ..physics.gravity import GravityModel, gravity_model
from ..physics.propagate import PropagationSettings
from ..physics.sun import SolarRadiationPressure, SunEphemeris, SunThirdBody

if TYPE_CHECKING:
    from .cost import CostEstimate


@dataclass(frozen=True)
class OrbiterSpec:
    """One orbiter of a scenario.

    Parameters
    ----------
    name : str
        Node name.
    state0 : tuple of float
        Initial rotating-frame state (6,) [m, m/s], body frame.
    """

    name: str
    state0: tuple[float, ...]
    """Initial rotating-frame state (6,) [m, m/s]."""

    @property
    def state0_array(self) -> np.ndarray:
        """The initial state as a new array (6,) [m, m/s]."""
        return np.array(self.state0)


@dataclass(frozen=True)
class ProbeSpec:
    """One probe (surface site) of a scenario.

    Parameters
    ----------
    name : str
        Node name.
    lat_rad, lon_rad : float
        Planetocentric latitude and longitude of the site on the ellipsoid [rad].
    """

    name: str
    lat_rad: float
    lon_rad: float


@dataclass(frozen=True)
class TrafficSpec:
    """The probes' traffic ([traffic] table), SI units.

    Parameters
    ----------
    data_rate_bps : float
        Data generation rate of each probe [bit/s].
    alpha : float
        Margin of seed 003 eq. (7): send = (1/p + alpha) data rate.
    send_rate_bps : float or None
        Probe-to-orbiter link rate [bit/s]; None: "auto", eq. (7).
    buffer_capacity_bits : float
        Probe buffer capacity [bit] (may be inf).
    drop_policy : str
        What a full buffer loses (a name of ``DROP_POLICIES``).
    fidelity : str
        Network model, "fluid" or "bundle".
    bundle_bits : float
        Bundle size in bundle fidelity [bit].
    """

    data_rate_bps: float
    alpha: float
    send_rate_bps: float | None  # None: "auto", eq. (7)
    buffer_capacity_bits: float
    drop_policy: str
    fidelity: str
    bundle_bits: float


@dataclass(frozen=True)
class RelaySpec:
    """The probe-to-probe relay ([relay] table).

    Parameters
    ----------
    link_rate_bps : float
        Probe<->orbiter rate for the relay matrix [bit/s].
    matrix : bool
        Compute the effective rate of every ordered probe pair.
    scheduling : str
        Orbiter receiver policy (a name of ``SCHEDULING_POLICIES``).
    """

    link_rate_bps: float
    matrix: bool
    scheduling: str


@dataclass(frozen=True)
class SunSpec:
    """The Sun ([sun] and [srp] tables): where it is and which of its forces act.

    Parameters
    ----------
    ephemeris : SunEphemeris
        The Sun relative to the body (inertial frame).
    third_body : bool
        Its tidal pull acts.
    srp_area_m2, srp_mass_kg, srp_cr : float or None
        Cannonball radiation pressure (None: no [srp] table).
    srp_shadow : bool
        The body's cylindrical shadow (radius a) switches it off.
    """

    ephemeris: SunEphemeris
    third_body: bool = True
    srp_area_m2: float | None = None
    srp_mass_kg: float | None = None
    srp_cr: float = 1.0
    srp_shadow: bool = True

    def forces(self, body: Ellipsoid, inertial: bool = False) -> list:
        """The force models in the body's rotating frame (or the inertial frame).

        Parameters
        ----------
        body : Ellipsoid
            The body (spin rate; a for the shadow).
        inertial : bool, default False
            For an inertial frame of integration.

        Returns
        -------
        list
            SunThirdBody and/or SolarRadiationPressure.
        """
        w = 0.0 if inertial else body.omega_rad_s
        out = [SunThirdBody(self.ephemeris, w)] if self.third_body else []
        if self.srp_area_m2 is not None:
            shadow = body.a_m if self.srp_shadow else None
            out.append(SolarRadiationPressure(
                self.ephemeris, self.srp_area_m2, self.srp_mass_kg, self.srp_cr, shadow, w
            ))  # fmt: skip
        return out


@dataclass(frozen=True)
class EarthSpec:
    """The orbiters' link to Earth ([earth] table).

    Parameters
    ----------
    link_rate_bps : float
        Orbiter-to-Earth rate [bit/s] (may be inf).
    orbiter_buffer_capacity_bits : float
        Orbiter store capacity [bit] (may be inf).
    """

    link_rate_bps: float
    orbiter_buffer_capacity_bits: float


@dataclass(frozen=True)
class PropagationSpec:
    """The integrator settings ([propagation] table).

    Parameters
    ----------
    rtol : float
        Integrator relative tolerance.
    escape_radius_a : float
        Escape sphere radius [units of the body's a].
    sample_step_s : float
        Step of the orbit statistics sampling [s] (0: period/2000).
    method : str, default "dop853"
        Integrator (a name of ``INTEGRATORS``).
    frame : str, default "rotating"
        Frame of integration (a name of ``FRAMES``).
    """

    rtol: float
    escape_radius_a: float
    sample_step_s: float
    method: str = "dop853"
    frame: str = "rotating"

    def settings(self) -> PropagationSettings:
        """The integrator settings of :func:`relaysim.physics.propagate.propagate`.

        Returns
        -------
        PropagationSettings
            ``rtol``, ``escape_radius_factor`` = ``escape_radius_a`` and ``method``.
        """
        return PropagationSettings(
            rtol=self.rtol, escape_radius_factor=self.escape_radius_a, method=self.method
        )


@dataclass(frozen=True)
class Scenario:
    """A validated scenario, SI floats inside (see the module docstring).

    Parameters
    ----------
    name : str
        Scenario name (one directory component; default: the file stem).
    source : str
        The file it was loaded from (or a label such as "<scenario>").
    description : str
        Free text.
    seed : int
        Seed of every random draw (probe layout, noise).
    duration_s : float
        Run length [s].
    duration_key : str
        Which of ``duration_orbits``, ``duration_days``, ``duration_s`` gave it.
    duration_value : float
        The value given, in that key's unit.
    period_s : float or None
        Osculating two-body period of the first orbiter [s] (None if unbound).
    body : Ellipsoid
        The body.
    gravity : str
        Gravity model name.
    orbiters : tuple of OrbiterSpec
        In file order.
    probes : tuple of ProbeSpec
        Explicit probes, then the laid-out ones.
    probe_layout : dict or None
        The validated [probe_layout] table (key -> value), if the file has one.
    elevation_mask_rad : float
        Minimum elevation above the local tangent plane [rad].
    traffic : TrafficSpec
        Probe traffic.
    relay : RelaySpec
        Probe-to-probe relay.
    earth : EarthSpec
        Orbiter-to-Earth link.
    ranging : RangingConfig or None
        Ranging settings, if the file has a [ranging] table.
    propagation : PropagationSpec
        Integrator settings.
    plots : bool
        Write PNG plots.
    table_format : str, default "csv"
        File format of the tables (a name of ``output.tables.TABLE_FORMATS``).
    cost : CostEstimate, optional
        What the run will cost, set by the loader.
    field : FieldSource, optional
        Where a "harmonics" or "polyhedron" field comes from (its files, read and checked
        by the loader); None for the ellipsoid models.
    sun : SunSpec, optional
        The Sun's tidal pull and radiation pressure ([sun], [srp]); None: none.
    compare_gravity : str, default "none"
        With a real field, the ellipsoid model of the what-if rerun (``output``).
    navigation : NavigationConfig, optional
        The orbiters' navigation filter on the relay's ranges ([navigation], which needs
        [ranging]); None: no navigation.
    """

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
    table_format: str = "csv"
    cost: CostEstimate | None = None
    """What the run will cost (:func:`relaysim.scenario.cost.estimate_cost`), set by the loader."""
    field: FieldSource | None = None
    """Where a "harmonics" or "polyhedron" field comes from (None for the ellipsoid models)."""
    sun: SunSpec | None = None
    """The Sun's forces (None: the body's field alone)."""
    compare_gravity: str = "none"
    """With a real field: the ellipsoid model of the summary's what-if rerun ("none": no
    rerun; the loader's default is "c20c22")."""
    navigation: NavigationConfig | None = None
    """The orbiters' navigation filter ([navigation]; None: no navigation)."""

    def dynamics(self, frame: str | None = None):
        """The orbiters' equations of motion: the field alone, or with the Sun's forces.

        Parameters
        ----------
        frame : str, optional
            "rotating" or "inertial" (default: ``propagation.frame``); a navigation filter
            asks for its own frame.

        Returns
        -------
        GravityModel or Dynamics
            What :func:`relaysim.physics.propagate.propagate` takes (a Dynamics whenever
            ``frame`` is given).
        """
        field = self.gravity_field()
        inertial = (frame or self.propagation.frame) == "inertial"
        sun = self.sun.forces(self.body, inertial) if self.sun is not None else []
        if not sun and not inertial and frame is None:
            return field
        w = self.body.omega_rad_s
        if inertial:
            return Dynamics([BodyFixedForce(GravityForce(field), w), *sun], 0.0)
        return Dynamics([GravityForce(field), *sun], w)

    def compare_twin(self) -> Scenario | None:
        """The what-if twin: this run with its real field replaced by ``compare_gravity``.

        Everything else is equal (orbits, probes, traffic, the Sun's forces, duration),
        without ranging, navigation or plots. The ellipsoid's mass: when the real field's GM comes
        from its coefficient file and the body is a seed body of the catalogue with this
        scenario's semi-axes, the seed's density (seed 003's own model: Vesta (2) at
        3.5 g/cm^3, against Dawn's GM in the real field); otherwise the same GM (a
        scenario's gm_m3_s2 or density, e.g. Eros' mesh fields).

        Returns
        -------
        Scenario or None
            The twin; None without a real field or with ``compare_gravity`` "none".
        """
        if self.field is None or self.compare_gravity == "none":
            return None
        body = self.body
        seed = CATALOGUE.get(body.name)
        same = seed is not None and np.max(np.abs(body.semi_axes_m - seed.semi_axes_m)) < 1.0
        if same and self.field.harmonics_file is not None:
            body = body.with_overrides(density_kg_m3=seed.density_kg_m3)
        return dataclasses.replace(
            self, gravity=self.compare_gravity, field=None, body=body, ranging=None,
            navigation=None, plots=False, compare_gravity="none", cost=None,
        )  # fmt: skip

    def gravity_field(self) -> GravityModel:
        """The scenario's gravity field for its body (a real field is built once, cached).

        Returns
        -------
        GravityModel
            The model named by ``gravity``.
        """
        if self.field is not None:
            return real_field(self.field, self.body)
        return gravity_model(self.gravity, self.body)


__all__ = [
    "Scenario",
    "SunSpec",
    "OrbiterSpec",
    "ProbeSpec",
    "TrafficSpec",
    "RelaySpec",
    "EarthSpec",
    "PropagationSpec",
]
