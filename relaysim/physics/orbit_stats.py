"""Orbit statistics of a propagated trajectory (pure numbers, no formatting)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .body import Ellipsoid
from .gravity import GravityModel
from .propagate import jacobi_integral
from .trajectory import Trajectory


@dataclass(frozen=True)
class OrbitStats:
    """Time-averaged statistics over [t0, t_end] from a uniform sampling (SI units).

    Altitude is radial (|r| minus the body radius in that direction); radius is |r|.
    ``jacobi_rel_drift`` is max |J(t) - J(0)| / |J(0)| over the integrator's nodes.
    Means are trapezoid time averages over the uniform samples.

    Parameters
    ----------
    orbiter : str
        The trajectory's (orbiter's) name.
    status : str
        The trajectory's status ("ok", "impact", "escape", "failed").
    message : str
        The trajectory's status message.
    end_s : float
        End of the trajectory [s] (earlier than asked after an impact or escape).
    n_orbits : float
        end_s / period_s; NaN when the period is 0.
    period_s : float
        The orbit period the statistics were asked over [s].
    mean_speed_rotating_m_s : float
        Mean speed in the body (rotating) frame [m/s].
    mean_speed_inertial_m_s : float
        Mean speed in the inertial frame [m/s].
    min_altitude_m, mean_altitude_m, max_altitude_m : float
        Radial altitude above the surface [m].
    min_radius_m, mean_radius_m, max_radius_m : float
        Distance |r| from the body's centre [m].
    jacobi_rel_drift : float
        max |J(t) - J(0)| / |J(0)| over the integrator's nodes (dimensionless).
    nfev : int
        Right-hand-side evaluations of the propagation.
    n_samples : int
        Number of uniform samples the statistics were computed from.
    """

    orbiter: str
    status: str
    message: str
    end_s: float
    n_orbits: float
    period_s: float
    mean_speed_rotating_m_s: float
    mean_speed_inertial_m_s: float
    min_altitude_m: float
    mean_altitude_m: float
    max_altitude_m: float
    min_radius_m: float
    mean_radius_m: float
    max_radius_m: float
    jacobi_rel_drift: float
    nfev: int
    n_samples: int


def orbit_statistics(
    traj: Trajectory, body: Ellipsoid, gravity: GravityModel, period_s: float, step_s: float = 0.0
) -> OrbitStats:
    """Statistics of ``traj`` sampled every ``step_s`` (0: period/2000) [s].

    Parameters
    ----------
    traj : Trajectory
        The propagated trajectory (body frame, SI).
    body : Ellipsoid
        The body (altitudes, spin rate).
    gravity : GravityModel
        The field the trajectory was propagated in (for the Jacobi integral).
    period_s : float
        Orbit period [s] for ``n_orbits`` and the default step.
    step_s : float, default 0.0
        Sampling step [s]; 0 or less means period_s / 2000. A zero-length trajectory
        is sampled once, at its start.

    Returns
    -------
    OrbitStats
        The statistics.
    """
    step = step_s if step_s > 0 else period_s / 2000.0
    if traj.duration_s > 0:
        t = traj.sample_times(step)
    else:
        t = np.array([traj.t0_s])
    rot = traj.state(t)
    ine = traj.state_inertial(t)
    r = rot[:, :3]
    rad = np.linalg.norm(r, axis=1)
    alt = body.altitude_approx_m(r)
    # the integrator's own states (not the interpolant's) measure its conservation
    jac = jacobi_integral(traj.y_nodes, gravity, body.omega_rad_s)
    drift = float(np.max(np.abs(jac - jac[0])) / abs(jac[0]))
    # Time averages: samples are uniform, so the trapezoid mean is the sample mean with
    # half weights at the ends.
    w = np.ones(t.size)
    if t.size > 1:
        w[0] = w[-1] = 0.5
    w /= w.sum()
    return OrbitStats(
        orbiter=traj.name,
        status=traj.status,
        message=traj.message,
        end_s=traj.t_end_s,
        n_orbits=traj.t_end_s / period_s if period_s else float("nan"),
        period_s=period_s,
        mean_speed_rotating_m_s=float(w @ np.linalg.norm(rot[:, 3:], axis=1)),
        mean_speed_inertial_m_s=float(w @ np.linalg.norm(ine[:, 3:], axis=1)),
        min_altitude_m=float(alt.min()),
        mean_altitude_m=float(w @ alt),
        max_altitude_m=float(alt.max()),
        min_radius_m=float(rad.min()),
        mean_radius_m=float(w @ rad),
        max_radius_m=float(rad.max()),
        jacobi_rel_drift=drift,
        nfev=traj.nfev,
        n_samples=int(t.size),
    )


__all__ = ["OrbitStats", "orbit_statistics"]
