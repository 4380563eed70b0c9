"""Orbit propagation in the rotating frame of a uniformly spinning body.

Equations of motion (seed 003 eqs. 2-4), body frame spinning at omega about +z:

    x'' - 2 omega y' - omega^2 x = dU/dx
    y'' + 2 omega x' - omega^2 y = dU/dy
    z''                          = dU/dz

Integrated by DOP853 with dense output. Terminal events end the run with status
``impact`` (the orbiter meets the ellipsoid surface) or ``escape`` (it leaves a sphere
of ``escape_radius_m``); both are results, never exceptions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .body import Ellipsoid
from .gravity import GravityModel
from .trajectory import Trajectory, body_to_inertial


@dataclass(frozen=True)
class PropagationSettings:
    """Integrator settings. Tolerances are relative; atol scales with a and a*omega."""

    rtol: float = 1e-11
    atol_scale: float = 1e-12
    escape_radius_factor: float = 200.0
    method: str = "DOP853"


def normalized_to_si(state_n: np.ndarray, body: Ellipsoid) -> np.ndarray:
    """Seed 003 Table 1 normalised rotating state (length a, time 1/omega) -> SI (6,)."""
    s = np.asarray(state_n, dtype=float)
    a = body.a_m
    v = a * body.omega_rad_s
    return np.concatenate([s[:3] * a, s[3:] * v])


def jacobi_integral(state: np.ndarray, gravity: GravityModel, omega_rad_s: float) -> np.ndarray:
    """J = |v|^2/2 - omega^2 (x^2 + y^2)/2 - U for rotating states (N, 6) or (6,) [m^2/s^2]."""
    s = np.asarray(state, dtype=float)
    r = s[..., :3]
    v = s[..., 3:]
    u = gravity.potential(r)
    return 0.5 * np.sum(v * v, -1) - 0.5 * omega_rad_s**2 * (r[..., 0] ** 2 + r[..., 1] ** 2) - u


def osculating_period_s(state: np.ndarray, body: Ellipsoid) -> float:
    """Two-body period of the inertial osculating orbit at the rotating state (6,) [s].

    Raises ValueError when the osculating orbit is not bound (energy >= 0).
    """
    si = body_to_inertial(np.asarray(state, dtype=float), 0.0, body.omega_rad_s)
    r = float(np.linalg.norm(si[:3]))
    v2 = float(np.dot(si[3:], si[3:]))
    mu = body.mu_m3_s2
    energy = 0.5 * v2 - mu / r
    if energy >= 0.0:
        raise ValueError(
            f"osculating orbit is unbound (specific energy {energy:.4g} m^2/s^2 >= 0): "
            "an orbit period is undefined"
        )
    sma = -mu / (2.0 * energy)
    return 2.0 * math.pi * math.sqrt(sma**3 / mu)


def propagate(
    name: str,
    body: Ellipsoid,
    gravity: GravityModel,
    state0: np.ndarray,
    duration_s: float,
    settings: PropagationSettings | None = None,
) -> Trajectory:
    """Propagate a rotating-frame SI state (6,) for duration_s; returns a :class:`Trajectory`."""
    settings = settings or PropagationSettings()
    y0 = np.asarray(state0, dtype=float)
    w = body.omega_rad_s
    a2, b2, c2 = (body.a_m**2, body.b_m**2, body.c_m**2)
    r_esc = settings.escape_radius_factor * body.a_m
    if body.shape_function(y0[:3]) <= 0.0:
        return Trajectory(
            name,
            w,
            0.0,
            0.0,
            "impact",
            "initial state is inside or on the body",
            np.array([0.0]),
            y0[None, :].copy(),
            None,
            0,
        )
    if np.linalg.norm(y0[:3]) >= r_esc:
        return Trajectory(
            name,
            w,
            0.0,
            0.0,
            "escape",
            "initial state is outside the escape sphere",
            np.array([0.0]),
            y0[None, :].copy(),
            None,
            0,
        )

    acc = gravity.acceleration_xyz
    w2 = w * w

    def rhs(_t, y):
        x, yy, z, vx, vy, vz = y.tolist()
        ax, ay, az = acc(x, yy, z)
        return [vx, vy, vz, ax + 2.0 * w * vy + w2 * x, ay - 2.0 * w * vx + w2 * yy, az]

    def impact(_t, y):
        return y[0] * y[0] / a2 + y[1] * y[1] / b2 + y[2] * y[2] / c2 - 1.0

    impact.terminal = True
    impact.direction = -1

    def escape(_t, y):
        return y[0] * y[0] + y[1] * y[1] + y[2] * y[2] - r_esc * r_esc

    escape.terminal = True
    escape.direction = 1

    scale_r = body.a_m
    scale_v = body.a_m * w
    atol = settings.atol_scale * np.array([scale_r] * 3 + [scale_v] * 3)
    sol = solve_ivp(
        rhs,
        (0.0, float(duration_s)),
        y0,
        method=settings.method,
        rtol=settings.rtol,
        atol=atol,
        dense_output=True,
        events=(impact, escape),
    )
    if sol.status < 0:
        status, msg = "failed", f"integrator failed: {sol.message}"
    elif sol.t_events[0].size:
        status, msg = "impact", f"met the surface at t = {sol.t_events[0][0]:.3f} s"
    elif sol.t_events[1].size:
        status, msg = "escape", f"left r = {r_esc:.4g} m at t = {sol.t_events[1][0]:.3f} s"
    else:
        status, msg = "ok", "ran the full duration"
    return Trajectory(
        name, w, 0.0, float(sol.t[-1]), status, msg, sol.t, sol.y.T.copy(), sol.sol, sol.nfev
    )


__all__ = [
    "PropagationSettings",
    "propagate",
    "jacobi_integral",
    "osculating_period_s",
    "normalized_to_si",
]
