"""Orbit propagation in the rotating frame of a uniformly spinning body.

Equations of motion (seed 003 eqs. 2-4), body frame spinning at omega about +z:

    x'' - 2 omega y' - omega^2 x = dU/dx
    y'' + 2 omega x' - omega^2 y = dU/dy
    z''                          = dU/dz

The right-hand side is a :class:`~relaysim.physics.dynamics.Dynamics`, the sum of the
trajectory's force models (today one gravity field). Integrated by DOP853 with dense
output. Terminal events end the run with status
``impact`` (the orbiter meets the ellipsoid surface) or ``escape`` (it leaves a sphere
of ``escape_radius_m``); both are results, never exceptions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import ode, solve_ivp
from scipy.optimize import brentq

from . import degree2_kernel
from .body import Ellipsoid
from .dynamics import Dynamics
from .forces import GravityForce
from .gravity import GravityModel
from .registry import lookup
from .trajectory import QuinticHermite, StackedDop853, Trajectory, body_to_inertial


@dataclass(frozen=True)
class PropagationSettings:
    """Integrator settings. Tolerances are relative; atol scales with a and a*omega.

    Parameters
    ----------
    rtol : float, default 1e-11
        Relative tolerance of the integrator.
    atol_scale : float, default 1e-12
        Absolute tolerances are atol_scale * a [m] for positions and atol_scale * a omega
        [m/s] for velocities (DOP853 takes the smaller of the two).
    escape_radius_factor : float, default 200.0
        The escape sphere's radius in units of the body's largest semi-axis a.
    method : str, default "dop853"
        The integrator, a key of :data:`INTEGRATORS`.
    """

    rtol: float = 1e-11
    atol_scale: float = 1e-12
    escape_radius_factor: float = 200.0
    method: str = "dop853"


def normalized_to_si(state_n: np.ndarray, body: Ellipsoid) -> np.ndarray:
    """Seed 003 Table 1 normalised rotating state (length a, time 1/omega) -> SI (6,).

    Parameters
    ----------
    state_n : array_like (6,)
        Rotating-frame state in units of a (position) and a omega (velocity).
    body : Ellipsoid
        The body supplying a [m] and omega [rad/s].

    Returns
    -------
    ndarray (6,)
        Rotating-frame state, position [m] and velocity [m/s].
    """
    s = np.asarray(state_n, dtype=float)
    a = body.a_m
    v = a * body.omega_rad_s
    return np.concatenate([s[:3] * a, s[3:] * v])


def jacobi_integral(state: np.ndarray, gravity: GravityModel, omega_rad_s: float) -> np.ndarray:
    """J = |v|^2/2 - omega^2 (x^2 + y^2)/2 - U for rotating states (N, 6) or (6,) [m^2/s^2].

    Parameters
    ----------
    state : array_like (N, 6) or (6,)
        Rotating-frame states, position [m] and velocity [m/s].
    gravity : GravityModel
        The field giving U.
    omega_rad_s : float
        Spin rate of the frame [rad/s].

    Returns
    -------
    ndarray (N,) or float
        Jacobi integral [m^2/s^2].
    """
    s = np.asarray(state, dtype=float)
    r = s[..., :3]
    v = s[..., 3:]
    u = gravity.potential(r)
    return 0.5 * np.sum(v * v, -1) - 0.5 * omega_rad_s**2 * (r[..., 0] ** 2 + r[..., 1] ** 2) - u


def osculating_period_s(state: np.ndarray, body: Ellipsoid) -> float:
    """Two-body period of the inertial osculating orbit at the rotating state (6,) [s].

    Raises ValueError when the osculating orbit is not bound (energy >= 0).

    Parameters
    ----------
    state : array_like (6,)
        Rotating-frame state at t = 0, position [m] and velocity [m/s].
    body : Ellipsoid
        The body supplying mu [m^3/s^2] and omega [rad/s].

    Returns
    -------
    float
        2 pi sqrt(a^3 / mu) of the inertial osculating orbit [s].

    Raises
    ------
    ValueError
        If the osculating orbit is unbound (specific energy >= 0).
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
    gravity: GravityModel | Dynamics,
    state0: np.ndarray,
    duration_s: float,
    settings: PropagationSettings | None = None,
) -> Trajectory:
    """Propagate a rotating-frame SI state (6,) for duration_s; returns a :class:`Trajectory`.

    ``gravity`` is the body's field (the one force) or the whole :class:`Dynamics`, whose
    frame spins with the body, or is inertial (omega 0: the body frame at t = 0, with the
    body's field as a :class:`~relaysim.physics.forces.BodyFixedForce`); an inertial
    integration is returned in the body frame like the others (nodes turned into it, a
    quintic Hermite interpolant on them; impact tested in the body frame).
    ``settings.method`` picks the integrator from :data:`INTEGRATORS`.

    Parameters
    ----------
    name : str
        The orbiter's name, kept on the trajectory.
    body : Ellipsoid
        The body (surface for the impact event, unless the field is a polyhedron: then
        its mesh; spin rate; escape sphere).
    gravity : GravityModel or Dynamics
        The body's field, or the whole equations of motion in the body frame.
    state0 : array_like (6,)
        Initial state at t = 0, position [m] and velocity [m/s], body (rotating) frame.
    duration_s : float
        Time to propagate [s].
    settings : PropagationSettings, optional
        Integrator settings; the defaults when None.

    Returns
    -------
    Trajectory
        Body-frame trajectory over [0, t_end]; status "ok", "impact", "escape" or
        "failed" (an initial state inside the body or outside the escape sphere gives a
        zero-length "impact" or "escape" trajectory).

    Raises
    ------
    UnknownNameError
        If ``settings.method`` is not an integrator.
    ValueError
        If the dynamics' frame does not spin at the body's rate.
    """
    settings = settings or PropagationSettings()
    integrate = lookup(INTEGRATORS, settings.method, "integrator")
    y0 = np.asarray(state0, dtype=float)
    w = body.omega_rad_s
    r_esc = settings.escape_radius_factor * body.a_m
    dynamics = gravity if isinstance(gravity, Dynamics) else Dynamics([GravityForce(gravity)], w)
    mesh = _mesh_of(dynamics)  # a polyhedron field: impact against its mesh
    inside = mesh.inside(y0[None, :3])[0] if mesh is not None else body.shape_function(y0[:3]) <= 0
    for bad, status, why in (
        (inside, "impact", "initial state is inside or on the body"),
        (np.linalg.norm(y0[:3]) >= r_esc, "escape", "initial state is outside the escape sphere"),
    ):
        if bad:
            return Trajectory(name, w, 0.0, 0.0, status, why, np.array([0.0]), y0[None, :].copy())
    inertial = dynamics.omega_rad_s == 0.0 and w != 0.0
    if dynamics.omega_rad_s != w and not inertial:
        raise ValueError(
            f"the dynamics' frame spins at {dynamics.omega_rad_s} rad/s, the body at {w} rad/s "
            "(or 0: the inertial frame)"
        )
    p = _Problem(body, dynamics, r_esc, spin=w if inertial else 0.0, mesh=mesh)
    if inertial:  # the body frame at t = 0: the same position, v + omega x r
        y0 = np.concatenate([y0[:3], y0[3:] + np.cross([0.0, 0.0, w], y0[:3])])
    out = integrate(p, y0, float(duration_s), settings)
    if inertial:
        out = _to_body_frame(out, p, w)
    t_event, kind = out.t_event, out.event
    if out.failed:
        status, msg = "failed", f"integrator failed: {out.message}"
    elif kind == "impact":
        status, msg = "impact", f"met the surface at t = {t_event:.3f} s"
    elif kind == "escape":
        status, msg = "escape", f"left r = {r_esc:.4g} m at t = {t_event:.3f} s"
    else:
        status, msg = "ok", "ran the full duration"
    return Trajectory(
        name, w, 0.0, float(out.t[-1]), status, msg, out.t, out.y, out.interpolant, out.nfev
    )


def _mesh_of(dynamics: Dynamics):
    """The Polyhedron of a polyhedron field among the dynamics' forces (None if none)."""
    for f in dynamics.forces:
        field = getattr(getattr(f, "force", f), "field", None)
        poly = getattr(field, "polyhedron", None)
        if poly is not None:
            return poly
    return None


def _to_body_frame(out: _Integration, p: _Problem, w: float) -> _Integration:
    """An inertial integration's nodes in the body frame, with a quintic Hermite
    interpolant on them: r' = R r, v' = R v - w x r', a' = R a - 2 w x v' - w x (w x r'),
    R the rotation by -w t."""
    t, y = out.t, out.y
    a_in = p.accelerations(t, y)
    c, s = np.cos(w * t), np.sin(w * t)

    def turn(v):  # R(-w t) v, row by row
        return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], v[:, 2]], 1)

    omega = np.array([0.0, 0.0, w])
    r = turn(y[:, :3])
    v = turn(y[:, 3:]) - np.cross(omega, r)
    a = turn(a_in) - 2.0 * np.cross(omega, v) - np.cross(omega, np.cross(omega, r))
    y_rot = np.hstack([r, v])
    return _Integration(t, y_rot, QuinticHermite(t, y_rot, a), out.nfev, out.event,
                        out.t_event, out.failed, out.message)  # fmt: skip


class _Problem:
    """The right-hand side and the terminal event functions of one propagation."""

    def __init__(self, body, dynamics, r_esc_m, spin: float = 0.0, mesh=None):
        self.body, self.dynamics, self.r_esc2 = body, dynamics, r_esc_m * r_esc_m
        self.mesh = mesh  # a Polyhedron: the surface is its mesh, not the ellipsoid
        self.spin = spin  # inertial integration: the body turns at spin under the states
        self.inv_axes2 = 1.0 / body.semi_axes_m**2
        self.nfev = 0
        f = dynamics.rhs

        def rhs(t, y):
            self.nfev += 1
            return f(t, y)

        self.rhs = rhs

    def accelerations(self, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Rotating-frame accelerations (N, 3) at times t (N,) and states y (N, 6)."""
        if not any(f.time_dependent for f in self.dynamics.forces):  # one vectorised call
            return self.dynamics.acceleration(0.0, y)
        return np.vstack([self.dynamics.acceleration(ti, yi) for ti, yi in zip(t, y, strict=True)])

    def impact(self, y, t: float = 0.0) -> float:
        """x^2/a^2 + y^2/b^2 + z^2/c^2 - 1 in the body frame (the state turned by -spin t
        for an inertial integration): crosses zero downward at the surface."""
        r = np.asarray(y[:3], dtype=float)
        if self.spin:
            c, s = math.cos(self.spin * t), math.sin(self.spin * t)
            r = np.array([c * r[0] + s * r[1], -s * r[0] + c * r[1], r[2]])
        if self.mesh is not None:  # 2 pi - the solid angle of the mesh: -2 pi inside
            return 2.0 * math.pi - self.mesh.solid_angle_xyz(r[0], r[1], r[2])
        return float(np.dot(r**2, self.inv_axes2)) - 1.0

    def escape(self, y, t: float = 0.0) -> float:
        """|r|^2 - r_esc^2: crosses zero upward at the escape sphere."""
        return float(np.dot(y[:3], y[:3])) - self.r_esc2


class _Integration:
    """What an integrator returns: nodes, interpolant, terminal event, cost."""

    def __init__(self, t, y, interpolant, nfev, event=None, t_event=None, failed=False, message=""):
        self.t, self.y, self.interpolant, self.nfev = t, y, interpolant, nfev
        self.event, self.t_event, self.failed, self.message = event, t_event, failed, message


def _atol(body: Ellipsoid, settings: PropagationSettings) -> np.ndarray:
    """Absolute tolerances scaled by a (positions) and a omega (velocities), (6,)."""
    v = body.a_m * body.omega_rad_s
    return settings.atol_scale * np.array([body.a_m] * 3 + [v] * 3)


def _integrate_fortran(p: _Problem, y0, t_end, settings) -> _Integration:
    """Hairer's DOP853 (scipy.integrate.ode's, C since scipy 1.17) stepping; every accepted step
    recorded; quintic Hermite interpolation on the nodes with exact accelerations.

    The events are monitored at each step (``solout`` stops the run at the first step
    that crosses one) and then root-found on the interpolant to 1 µs. Several times
    faster than scipy's Python DOP853 for the same steps (its per-step overhead). A lone
    point-mass or c20c22 field in the rotating frame takes the same steps compiled
    (:func:`_compiled_steps`), another ~30x faster.
    """
    stepped = _compiled_steps(p, y0, t_end, settings)
    if stepped is not None:
        return _finish(p, *stepped)
    ts, ys = [0.0], [y0.copy()]
    hit = {}

    def solout(t, y):
        if t <= ts[-1]:
            return 0
        ts.append(t)
        ys.append(y.copy())
        if p.impact(y, t) <= 0.0:
            hit["event"] = "impact"
            return -1
        if p.escape(y) >= 0.0:
            hit["event"] = "escape"
            return -1
        return 0

    r = ode(p.rhs).set_integrator(
        "dop853", rtol=settings.rtol, atol=float(np.min(_atol(p.body, settings))),
        nsteps=2**31 - 1,
    )  # fmt: skip
    r.set_solout(solout)
    r.set_initial_value(y0, 0.0)
    r.integrate(t_end)
    code = r.get_return_code()
    failed = not r.successful() and "event" not in hit
    msg = f"scipy ode/dop853 return code {code}" if failed else ""
    return _finish(p, np.array(ts), np.array(ys), p.nfev, hit.get("event"), failed, msg)


def _compiled_steps(p: _Problem, y0, t_end, settings):
    """scipy's DOP853 steps by the compiled :func:`.degree2_kernel.trajectory`:
    (t, y, nfev, event, failed, message), or None when it does not apply (not one
    time-independent degree-2 field in the rotating frame, a polyhedron's surface, no
    numba). The same algorithm with the same right-hand side: the same nodes to rounding
    (tests/test_propagate.py), without a Python call per stage."""
    c = p.dynamics.degree2
    if c is None or p.spin or p.mesh is not None or not t_end > 0.0:
        return None
    kernel = degree2_kernel.compiled_trajectory()
    if kernel is None:
        return None
    a, b, _, _, e5 = degree2_kernel.tableau()
    atol = float(np.min(_atol(p.body, settings)))
    t, y, nfev, code, kind = kernel(
        np.ascontiguousarray(y0, dtype=float), float(t_end), float(settings.rtol), atol, *c,
        np.ascontiguousarray(p.inv_axes2, dtype=float), float(p.r_esc2), a, b, e5,
    )  # fmt: skip
    event = {0: None, 1: "impact", 2: "escape"}[int(kind)]
    failed = code < 0
    return t, y, int(nfev), event, failed, f"compiled dop853 return code {code}" if failed else ""


def _finish(p: _Problem, t, y, nfev, event, failed, msg) -> _Integration:
    """Nodes to an integration: the quintic Hermite interpolant on them with exact
    accelerations; a terminal event root-found on it to 1 µs, the last node moved there."""
    interp = QuinticHermite(t, y, p.accelerations(t, y))
    t_event = None
    if event:
        fn = p.impact if event == "impact" else p.escape
        t_event = brentq(lambda s: fn(interp(np.array([s]))[0], s), t[-2], t[-1], xtol=1e-6)
        y_end = interp(np.array([t_event]))
        t, y = np.append(t[:-1], t_event), np.vstack([y[:-1], y_end])
        interp = QuinticHermite(t, y, p.accelerations(t, y))
    return _Integration(t, y, interp, nfev, event, t_event, failed, msg)


def _integrate_solve_ivp(p: _Problem, y0, t_end, settings) -> _Integration:
    """scipy.integrate.solve_ivp's DOP853 with its 7th-order dense output (slower)."""

    def impact(t, y):
        return p.impact(y, t)

    impact.terminal = True
    impact.direction = -1

    def escape(_t, y):
        return p.escape(y)

    escape.terminal = True
    escape.direction = 1

    sol = solve_ivp(
        p.rhs, (0.0, t_end), y0, method="DOP853", rtol=settings.rtol,
        atol=_atol(p.body, settings), dense_output=True, events=(impact, escape),
    )  # fmt: skip
    event = t_event = None
    for kind, te in zip(("impact", "escape"), sol.t_events, strict=True):
        if te.size:
            event, t_event = kind, float(te[0])
    interp = StackedDop853.build(sol.sol) or (lambda t: sol.sol(t).T)
    return _Integration(sol.t, sol.y.T.copy(), interp, sol.nfev, event, t_event,
                        sol.status < 0, sol.message)  # fmt: skip


FRAMES = {
    "rotating": "the body-fixed frame, spinning at omega (Coriolis and centrifugal terms)",
    "inertial": "the body frame at t = 0, not spinning (the body's field turned with it)",
}
"""Frames of integration (``propagation.frame``); both give body-frame trajectories."""

INTEGRATORS = {
    "dop853": _integrate_fortran,
    "dop853-dense": _integrate_solve_ivp,
}
"""Integrators keyed by ``propagation.method``: Hairer's DOP853 (scipy's ode) with quintic
Hermite interpolation (default, fast), or scipy's solve_ivp DOP853 with its own 7th-order
dense output (the cross-check)."""


__all__ = [
    "FRAMES",
    "INTEGRATORS",
    "PropagationSettings",
    "propagate",
    "jacobi_integral",
    "osculating_period_s",
    "normalized_to_si",
]
