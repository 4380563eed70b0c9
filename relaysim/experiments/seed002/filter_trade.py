"""Seed 002's filter trade (its Fig. 5): EKF in the inertial frame, UKF in the rotating one.

The case (seed 002, section IV.B): Eros with mu = 440,135 m^3/s^2 and omega = 3.3244e-4
rad/s, a circular equatorial orbit of 100 km radius, position measurements with
sigma = 10 m, 45,000 s; the filters start 1 m/s off per axis in velocity, (100, 0.1,
-1) m off in position and 1,350 m^3/s^2 off in mu, and estimate [r, v, mu] (L = 7).
Both filters fly the same field as the truth (the degree-16 field of the NEAR mesh by
default), with mu as their one parameter; the EKF integrates the inertial equations
(the field turned with the body), the UKF the rotating ones. Choices the seed leaves
open, stated here: the a-priori sigma equal to the initial error's size (100 m, 1 m/s,
1,350 m^3/s^2), no process noise beyond q = 1e-14 m^2/s^3, and measurements every
``step_s`` (seed 002: 1 s; 10 s by default here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...estimation.dynamics_propagator import DynamicsPropagator
from ...estimation.ekf import ExtendedKalmanFilter
from ...estimation.observables import PositionObservable
from ...estimation.process_noise import WhiteNoiseAcceleration
from ...estimation.simulation import CaseResult, run_case, simulate_observations, simulate_truth
from ...estimation.state import Parameter, StateLayout
from ...estimation.ukf import UnscentedKalmanFilter
from ...physics.body import Ellipsoid
from ...physics.dynamics import Dynamics
from ...physics.forces import BodyFixedForce, GravityForce
from ...physics.trajectory import body_to_inertial

MU_M3_S2 = 440_135.0
"""Seed 002's GM of Eros [m^3/s^2]."""
OMEGA_RAD_S = 3.3244e-4
"""Seed 002's spin rate [rad/s] (a 5.25 h period; design.md)."""
DV0_M_S = np.array([1.0, 1.0, 1.0])
DR0_M = np.array([100.0, 0.1, -1.0])
DMU0_M3_S2 = 1350.0


@dataclass(frozen=True)
class TradeResult:
    """Both filters on the same truth and measurements.

    Parameters
    ----------
    ekf, ukf : CaseResult
        Each filter's run with the truth in its frame.
    radius_m, duration_s, step_s : float
        The orbit radius, arc and measurement interval.
    """

    ekf: CaseResult
    ukf: CaseResult
    radius_m: float
    duration_s: float
    step_s: float


def eros_body(field_mu_m3_s2: float = MU_M3_S2) -> Ellipsoid:
    """Eros as seed 002 flies it: the NEAR mesh's ellipsoid, seed 002's mu and omega.

    Parameters
    ----------
    field_mu_m3_s2 : float, default MU_M3_S2
        GM [m^3/s^2].

    Returns
    -------
    Ellipsoid
        The body (density from the GM).
    """
    from ...physics.real_bodies import REAL_BODIES

    b = REAL_BODIES["eros-near"].body
    rho = field_mu_m3_s2 / b.mu_m3_s2 * b.density_kg_m3
    return b.with_overrides(density_kg_m3=rho, spin_period_s=2 * math.pi / OMEGA_RAD_S)


def filter_trade(
    field,
    body: Ellipsoid,
    radius_m: float = 100e3,
    duration_s: float = 45_000.0,
    step_s: float = 10.0,
    sigma_m: float = 10.0,
    seed: int = 2,
    filter_field=None,
) -> TradeResult:
    """Run the EKF (inertial) and the UKF (rotating) on one truth and one measurement set.

    Parameters
    ----------
    field : GravityModel
        The field (truth and filters), body frame; its mu is the truth's.
    body : Ellipsoid
        The body (spin, surface).
    radius_m : float, default 100e3
        Circular equatorial orbit radius [m].
    duration_s : float, default 45,000
        Arc [s].
    step_s : float, default 10
        Measurement interval [s].
    sigma_m : float, default 10
        Position noise per axis [m].
    seed : int, default 2
        The measurement noise's seed.
    filter_field : GravityModel, optional
        The filters' field (default: ``field``, the truth's); e.g. the truth cut at a
        lower degree, whose gradient costs less (the EKF evaluates it at every stage).

    Returns
    -------
    TradeResult
        Both runs.
    """
    mu, w = field.mu_m3_s2, body.omega_rad_s
    r0 = np.array([radius_m, 0.0, 0.0])
    v_in = np.array([0.0, math.sqrt(mu / radius_m), 0.0])
    state0 = np.concatenate([r0, v_in - np.cross([0.0, 0.0, w], r0)])  # rotating frame
    truth_dyn = Dynamics([GravityForce(field)], w)
    times = np.arange(step_s, duration_s + 0.5 * step_s, step_s)
    own = field if filter_field is None else filter_field
    mu_p = Parameter("mu", "m^3/s^2", mu + DMU0_M3_S2, DMU0_M3_S2)
    q = WhiteNoiseAcceleration(1e-14, 7)
    runs = {}
    for frame in ("inertial", "rotating"):
        layout = StateLayout(frame, (mu_p,))
        truth = simulate_truth(body, truth_dyn, state0, duration_s, layout, [mu])
        model = PositionObservable(sigma_m, frame, w)
        obs = simulate_observations(truth, [(t, model) for t in times], np.random.default_rng(seed))
        if frame == "inertial":
            dyn = Dynamics([BodyFixedForce(GravityForce(own), w)], 0.0)
            y0 = body_to_inertial(state0[None], np.array([0.0]), w)[0]
            filt = ExtendedKalmanFilter(DynamicsPropagator(dyn, layout), q)
        else:
            dyn, y0 = Dynamics([GravityForce(own)], w), state0
            filt = UnscentedKalmanFilter(DynamicsPropagator(dyn, layout), q)
        x0 = np.concatenate([y0[:3] + DR0_M, y0[3:] + DV0_M_S, [mu + DMU0_M3_S2]])
        p0 = np.diag([100.0**2] * 3 + [1.0] * 3 + [DMU0_M3_S2**2])
        runs[frame] = run_case(filt, truth, obs, x0, p0, layout)
    return TradeResult(runs["inertial"], runs["rotating"], radius_m, duration_s, step_s)


def mu_history(case: CaseResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t_s, relative error of mu, relative 1-sigma of mu) over the run.

    Parameters
    ----------
    case : CaseResult
        A filter run with mu as a state.

    Returns
    -------
    tuple of ndarray (T,)
        Epochs [s], (mu_hat - mu) / mu and sigma_mu / mu [-].
    """
    k = case.layout.index("mu")
    t, err = case.errors()
    mu = case.truth.parameters[k - 6]
    sig = np.array([r.sigma[k] for r in case.result.records])
    return t, err[:, k] / mu, sig / mu


__all__ = ["MU_M3_S2", "OMEGA_RAD_S", "TradeResult", "eros_body", "filter_trade", "mu_history"]
