"""Seed 001's equations of motion as one compiled kernel: Nereus, the Sun's tide, SRP.

The spacecraft relative to Nereus' centre in the J2000 ecliptic axes (the paper's
"Nereus-centred J2000 frame"), x = [r (3) m, v (3) m/s, GM m^3/s^2, Cr -]:

    r' = v,    v' = -GM r / |r|^3 + a_sun(t, r) + Cr (A/m) P_1 AU^2 d / |d|^3,

a_sun the Sun's tidal pull in Battin's form (as :class:`relaysim.physics.sun.SunThirdBody`)
and the last term cannonball radiation pressure (as :class:`relaysim.physics.sun.
SolarRadiationPressure`, no shadow: no arc of seed 001 passes behind Nereus), d = r - s
with s the Sun relative to Nereus on its Keplerian heliocentric orbit (the formula of
:meth:`relaysim.physics.sun.SunEphemeris.position_m`, Newton on Kepler's equation).

The variational equations M' = A M + [0 | B] for M = d y(t) / d [y(t0), GM, Cr] (6, 8)
are integrated with the state by a fixed-step classical Runge-Kutta scheme, the step
the smaller of ``max_step_s`` and 1/``steps_per_orbit`` of the local Keplerian period
about Nereus. This is the existing :class:`relaysim.physics.dynamics.Dynamics` of those
three force models (tests compare the two to 1e-9 relative over a week), compiled with
numba so that a filter step costs tens of microseconds instead of ~8 ms; without numba
the same Python runs (slowly).
"""

from __future__ import annotations

import math

import numpy as np

from ...physics.jit import compile_or_none
from ...physics.sun import AU_M, P1_N_M2


def _sun(t, el):
    """The Sun relative to the asteroid at t [s]; el = (a, e, n, m0, P(3), Q(3), mu_sun)."""
    a, e, n, m0 = el[0], el[1], el[2], el[3]
    m = (m0 + n * t) % (2.0 * math.pi)
    big_e = m if e < 0.8 else math.pi
    for _ in range(50):
        f = big_e - e * math.sin(big_e) - m
        step = f / (1.0 - e * math.cos(big_e))
        big_e -= step
        if abs(step) < 1e-15:
            break
    x = a * (math.cos(big_e) - e)
    y = a * math.sqrt(1.0 - e * e) * math.sin(big_e)
    return (
        -(x * el[4] + y * el[7]),
        -(x * el[5] + y * el[8]),
        -(x * el[6] + y * el[9]),
    )


def _derivative(t, z, gm, cr, k_srp, el, variational, out):
    """out = z' for z = [y (6), M (6 x 8) row-major] (or y alone)."""
    rx, ry, rz = z[0], z[1], z[2]
    sx, sy, sz = _sun(t, el)
    mu_sun = el[10]
    r2 = rx * rx + ry * ry + rz * rz
    rn = math.sqrt(r2)
    r3 = r2 * rn
    dx, dy, dz = rx - sx, ry - sy, rz - sz
    dn = math.sqrt(dx * dx + dy * dy + dz * dz)
    d3 = dn * dn * dn
    q = (r2 - 2.0 * (rx * sx + ry * sy + rz * sz)) / (sx * sx + sy * sy + sz * sz)
    big_f = q * (3.0 + q * (3.0 + q)) / (1.0 + (1.0 + q) ** 1.5)
    kt = -mu_sun / d3
    ks = cr * k_srp / d3
    out[0], out[1], out[2] = z[3], z[4], z[5]
    out[3] = -gm * rx / r3 + kt * (rx + big_f * sx) + ks * dx
    out[4] = -gm * ry / r3 + kt * (ry + big_f * sy) + ks * dy
    out[5] = -gm * rz / r3 + kt * (rz + big_f * sz) + ks * dz
    if not variational:
        return
    r = (rx, ry, rz)
    u = (dx / dn, dy / dn, dz / dn)
    g = np.empty((3, 3))
    r5 = r3 * r2
    kd = ks + kt  # the tide and SRP gradients share (I - 3 u u^T) / |d|^3
    for i in range(3):
        for j in range(3):
            eye = 1.0 if i == j else 0.0
            g[i, j] = gm * (3.0 * r[i] * r[j] / r5 - eye / r3) + kd * (eye - 3.0 * u[i] * u[j])
    b_gm = (-rx / r3, -ry / r3, -rz / r3)
    b_cr = (k_srp * dx / d3, k_srp * dy / d3, k_srp * dz / d3)
    # rows 0-2 of M' are rows 3-5 of M; rows 3-5 are G @ rows 0-2 (+ B in columns 6, 7)
    for c in range(8):
        out[6 + c] = z[6 + 24 + c]
        out[6 + 8 + c] = z[6 + 32 + c]
        out[6 + 16 + c] = z[6 + 40 + c]
        for i in range(3):
            out[6 + 24 + 8 * i + c] = (
                g[i, 0] * z[6 + c] + g[i, 1] * z[6 + 8 + c] + g[i, 2] * z[6 + 16 + c]
            )
    for i in range(3):
        out[6 + 24 + 8 * i + 6] += b_gm[i]
        out[6 + 24 + 8 * i + 7] += b_cr[i]


def _integrate(t0, z0, times, gm, cr, k_srp, el, gm_step, max_step, per_orbit, variational, reset):
    """Classical RK4 from t0 through the monotonic times (forward or backward); the state
    (and M) at each; with ``reset``, M restarts at [I | 0] after each output (step STMs)."""
    nz = z0.shape[0]
    out = np.empty((times.shape[0], nz))
    z = z0.copy()
    k1, k2, k3, k4 = np.empty(nz), np.empty(nz), np.empty(nz), np.empty(nz)
    tmp = np.empty(nz)
    t = t0
    for k in range(times.shape[0]):
        t_end = times[k]
        sgn = 1.0 if t_end >= t else -1.0
        while (t_end - t) * sgn > 0.0:
            rn = math.sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2])
            h = min(max_step, 2.0 * math.pi * math.sqrt(rn**3 / gm_step) / per_orbit)
            n_left = math.ceil(abs(t_end - t) / h - 1e-9)
            h = (t_end - t) / max(n_left, 1)
            _derivative(t, z, gm, cr, k_srp, el, variational, k1)
            for i in range(nz):
                tmp[i] = z[i] + 0.5 * h * k1[i]
            _derivative(t + 0.5 * h, tmp, gm, cr, k_srp, el, variational, k2)
            for i in range(nz):
                tmp[i] = z[i] + 0.5 * h * k2[i]
            _derivative(t + 0.5 * h, tmp, gm, cr, k_srp, el, variational, k3)
            for i in range(nz):
                tmp[i] = z[i] + h * k3[i]
            _derivative(t + h, tmp, gm, cr, k_srp, el, variational, k4)
            for i in range(nz):
                z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            t = t + h if n_left > 1 else t_end
        out[k] = z
        if variational and reset:
            for i in range(48):
                z[6 + i] = 1.0 if (i % 8) == (i // 8) else 0.0
    return out


_sun_c = compile_or_none(_sun, __file__)
if _sun_c is not None:  # the compiled helpers call each other compiled
    _sun = _sun_c
    _derivative = compile_or_none(_derivative, __file__)
    _integrate = compile_or_none(_integrate, __file__)


def elements_array(ephemeris) -> np.ndarray:
    """The kernel's view of a :class:`~relaysim.physics.sun.SunEphemeris`, (11,).

    Parameters
    ----------
    ephemeris : SunEphemeris
        The body's heliocentric Keplerian orbit (not a fixed Sun).

    Returns
    -------
    ndarray (11,)
        a [m], e, mean motion [rad/s], M0 [rad], P (3), Q (3), mu_sun [m^3/s^2].
    """
    if ephemeris.fixed_m is not None:
        raise ValueError("the seed 001 kernel needs the body's heliocentric orbit")
    co, so = math.cos(ephemeris.raan_rad), math.sin(ephemeris.raan_rad)
    cw, sw = math.cos(ephemeris.argp_rad), math.sin(ephemeris.argp_rad)
    ci, si = math.cos(ephemeris.i_rad), math.sin(ephemeris.i_rad)
    p = [co * cw - so * sw * ci, so * cw + co * sw * ci, sw * si]
    q = [-co * sw - so * cw * ci, -so * sw + co * cw * ci, cw * si]
    n = math.sqrt(ephemeris.mu_sun_m3_s2 / ephemeris.a_m**3)
    head = [ephemeris.a_m, ephemeris.e, n, ephemeris.m0_rad]
    return np.array(head + p + q + [ephemeris.mu_sun_m3_s2])


class NereusPropagator:
    """The filters' :class:`~relaysim.estimation.models.Propagator` for x = [r, v, GM, Cr].

    Parameters
    ----------
    ephemeris : SunEphemeris
        Nereus' heliocentric orbit.
    area_m2 : float
        The spacecraft's SRP area [m^2].
    mass_kg : float
        Its mass [kg].
    gm_step_m3_s2 : float
        GM used only to choose the step (the nominal GM; the state's may be anything).
    max_step_s : float, default 600
        Largest RK4 step [s].
    steps_per_orbit : float, default 500
        Steps per local Keplerian period about the body.
    """

    n = 8

    def __init__(
        self, ephemeris, area_m2, mass_kg, gm_step_m3_s2, max_step_s=600.0, steps_per_orbit=500.0
    ):
        self.ephemeris = ephemeris
        self.elements = elements_array(ephemeris)
        self.k_srp = float(area_m2) / float(mass_kg) * P1_N_M2 * AU_M**2
        self.gm_step = float(gm_step_m3_s2)
        self.max_step_s = float(max_step_s)
        self.steps_per_orbit = float(steps_per_orbit)

    def _run(self, t0_s, x, times, variational, reset=False):
        x = np.asarray(x, dtype=float)
        z0 = x[:6].copy()
        if variational:
            m0 = np.zeros((6, 8))
            m0[:, :6] = np.eye(6)
            z0 = np.concatenate([z0, m0.ravel()])
        times = np.ascontiguousarray(np.atleast_1d(np.asarray(times, dtype=float)))
        steps = np.diff(np.concatenate([[t0_s], times]))
        if not (np.all(steps >= 0.0) or np.all(steps <= 0.0)):
            raise ValueError("output times must run monotonically away from t0_s")
        return _integrate(float(t0_s), z0, times, float(x[6]), float(x[7]), self.k_srp,
                          self.elements, self.gm_step, self.max_step_s, self.steps_per_orbit,
                          variational, reset)  # fmt: skip

    def propagate(self, t0_s: float, t1_s: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state at t1 and Phi = d x(t1) / d x(t0) (8, 8).

        Parameters
        ----------
        t0_s, t1_s : float
            Start and end [s], t1 >= t0.
        x : ndarray (8,)
            [r, v, GM, Cr] at t0 [m, m/s, m^3/s^2, -].

        Returns
        -------
        x1 : ndarray (8,)
            The state at t1 (GM and Cr unchanged).
        phi : ndarray (8, 8)
            The state-transition matrix.
        """
        x1, phi = self.propagate_grid(t0_s, x, [t1_s])
        return x1[0], phi[0]

    def propagate_grid(
        self, t0_s: float, x: np.ndarray, times, steps: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """States and Phi(t_k, t0) (or Phi(t_k, t_k-1)) at many monotonic times from one start.

        Parameters
        ----------
        t0_s : float
            Start [s].
        x : ndarray (8,)
            The state at t0.
        times : array_like (K,)
            Times [s] running monotonically away from t0 (backward too).
        steps : bool, default False
            Return the step matrices Phi(t_k, t_k-1) (t_-1 = t0) instead of Phi(t_k, t0).

        Returns
        -------
        states : ndarray (K, 8)
            [r, v, GM, Cr] at each time.
        phi : ndarray (K, 8, 8)
            d x(t_k) / d x(t0), or the step matrices.
        """
        x = np.asarray(x, dtype=float)
        z = self._run(t0_s, x, times, True, steps)
        k = len(z)
        states = np.empty((k, 8))
        states[:, :6] = z[:, :6]
        states[:, 6:] = x[6:]
        phi = np.zeros((k, 8, 8))
        phi[:, :6, :] = z[:, 6:].reshape(k, 6, 8)
        phi[:, 6, 6] = phi[:, 7, 7] = 1.0
        return states, phi

    def states(self, t0_s: float, x: np.ndarray, times) -> np.ndarray:
        """States only (no variational equations) at increasing times, (K, 8).

        Parameters
        ----------
        t0_s : float
            Start [s].
        x : ndarray (8,)
            The state at t0.
        times : array_like (K,)
            Times [s] running monotonically away from t0 (backward too).

        Returns
        -------
        ndarray (K, 8)
            [r, v, GM, Cr] at each time.
        """
        x = np.asarray(x, dtype=float)
        z = self._run(t0_s, x, times, False)
        return np.hstack([z, np.broadcast_to(x[6:], (len(z), 2))])


__all__ = ["NereusPropagator", "elements_array"]
