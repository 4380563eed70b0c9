"""Equations of motion as a sum of force models, with the variational equations.

In a frame spinning at omega about +z (the body-fixed frame; omega = 0 is inertial):

    r' = v
    v' = sum_k a_k(t, r) - 2 w x v - w x (w x r)         (w = omega e_z)

which for one gravity field is seed 003 eqs. 2-4. Linearised about a trajectory, the
deviations obey dy' = A(t) dy + B(t) dp with

    A = [[0, I], [G + omega^2 diag(1, 1, 0), -2 [w x]]],   G = sum_k d a_k / d r,
    B = [[0], [sum_k d a_k / d p]],

so the state-transition matrix Phi = d y(t) / d y(t0) (6, 6) obeys Phi' = A Phi,
Phi(t0) = I, and the parameter sensitivity S = d y(t) / d p (6, P) obeys S' = A S + B,
S(t0) = 0. :func:`propagate_stm` integrates them alongside the state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .forces import ForceModel


class Dynamics:
    """The right-hand side of the equations of motion: a sum of force models.

    Parameters
    ----------
    forces : sequence of ForceModel
        Summed; at least one.
    omega_rad_s : float
        Spin rate of the frame about +z [rad/s]; 0 for an inertial frame.

    Raises
    ------
    ValueError
        If ``forces`` is empty.
    """

    def __init__(self, forces: Sequence[ForceModel], omega_rad_s: float = 0.0):
        self.forces = tuple(forces)
        if not self.forces:
            raise ValueError("Dynamics needs at least one force model")
        self.omega_rad_s = float(omega_rad_s)
        self.rhs = _scalar_rhs(self.forces, self.omega_rad_s)
        """Scalar fast path: y' (list of 6 floats) for one state y (6,) [m, m/s] at t [s]."""

    def acceleration(self, t_s: float, y: np.ndarray) -> np.ndarray:
        """Total acceleration v' (N, 3) [m/s^2] at states y (N, 6), frame terms included.

        Parameters
        ----------
        t_s : float
            Time [s].
        y : array_like (N, 6) or (6,)
            States (position [m], velocity [m/s]) in the dynamics' frame.

        Returns
        -------
        ndarray (N, 3)
            Sum of the force models plus the Coriolis and centrifugal terms [m/s^2].
        """
        y = np.atleast_2d(np.asarray(y, dtype=float))
        a = sum(f.acceleration(t_s, y[:, :3]) for f in self.forces)
        w = self.omega_rad_s
        a[:, 0] += 2.0 * w * y[:, 4] + w * w * y[:, 0]
        a[:, 1] += -2.0 * w * y[:, 3] + w * w * y[:, 1]
        return a

    def derivative(self, t_s: float, y: np.ndarray) -> np.ndarray:
        """y' (N, 6) at states y (N, 6), vectorised (e.g. all sigma points of a filter).

        Parameters
        ----------
        t_s : float
            Time [s].
        y : array_like (N, 6) or (6,)
            States (position [m], velocity [m/s]) in the dynamics' frame.

        Returns
        -------
        ndarray (N, 6)
            (v [m/s], v' [m/s^2]) per state.
        """
        y = np.atleast_2d(np.asarray(y, dtype=float))
        return np.concatenate([y[:, 3:], self.acceleration(t_s, y)], axis=1)

    def jacobian(self, t_s: float, y: np.ndarray) -> np.ndarray:
        """A = d y' / d y (N, 6, 6) at states y (N, 6).

        Parameters
        ----------
        t_s : float
            Time [s].
        y : array_like (N, 6) or (6,)
            States (position [m], velocity [m/s]) in the dynamics' frame.

        Returns
        -------
        ndarray (N, 6, 6)
            [[0, I], [G + omega^2 diag(1, 1, 0), -2 [w x]]] per state (units [1/s^2] in the
            lower-left block, [1/s] in the lower-right, 1 in the upper-right).
        """
        y = np.atleast_2d(np.asarray(y, dtype=float))
        w = self.omega_rad_s
        a = np.zeros((len(y), 6, 6))
        a[:, :3, 3:] = np.eye(3)
        a[:, 3:, :3] = sum(f.gradient(t_s, y[:, :3]) for f in self.forces)
        a[:, 3, 0] += w * w
        a[:, 4, 1] += w * w
        a[:, 3, 4] += 2.0 * w
        a[:, 4, 3] -= 2.0 * w
        return a

    def parameter_partials(self, t_s: float, r_m: np.ndarray, names: Sequence[str]) -> np.ndarray:
        """d v' / d p (N, 3, P) for the parameters ``names`` of the force models.

        Each name must belong to exactly one force model (ValueError otherwise).

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : array_like (N, 3) or (3,)
            Positions [m] in the dynamics' frame.
        names : sequence of str
            P parameter names (e.g. ``("mu",)``), each of one force model's ``parameters``.

        Returns
        -------
        ndarray (N, 3, P)
            d v' / d p; column k is the partial for ``names[k]`` (units of the
            acceleration per unit of that parameter, e.g. [1/m^2] for mu).

        Raises
        ------
        ValueError
            If a name belongs to no force model or to several.
        """
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        out = np.zeros((len(r), 3, len(names)))
        for k, name in enumerate(names):
            owners = [f for f in self.forces if name in f.parameters]
            if len(owners) != 1:
                valid = sorted({p for f in self.forces for p in f.parameters})
                why = "no force model has" if not owners else "several force models have"
                raise ValueError(f"{why} a parameter {name!r}; valid: {', '.join(valid)}")
            out[:, :, k] = owners[0].partials(t_s, r, (name,))[name]
        return out


def _scalar_rhs(forces: tuple[ForceModel, ...], w: float):
    """y' for one state, on plain floats: the integrator calls it once per stage, where
    numpy's per-call overhead would dominate. A time-independent force with a
    ``static_xyz(x, y, z)`` method is called without the time (one call less)."""
    w2 = w * w
    if len(forces) == 1 and not forces[0].time_dependent and hasattr(forces[0], "static_xyz"):
        acc = forces[0].static_xyz

        def rhs(t, y):
            x, yy, z, vx, vy, vz = y.tolist()
            ax, ay, az = acc(x, yy, z)
            return [vx, vy, vz, ax + 2.0 * w * vy + w2 * x, ay - 2.0 * w * vx + w2 * yy, az]

        return rhs
    fast = [f.acceleration_xyz for f in forces]

    def rhs_sum(t, y):
        x, yy, z, vx, vy, vz = y.tolist()
        ax = ay = az = 0.0
        for acc in fast:
            fx, fy, fz = acc(t, x, yy, z)
            ax, ay, az = ax + fx, ay + fy, az + fz
        return [vx, vy, vz, ax + 2.0 * w * vy + w2 * x, ay - 2.0 * w * vx + w2 * yy, az]

    return rhs_sum


@dataclass(frozen=True)
class StmSolution:
    """States, state-transition matrices and parameter sensitivities at the asked times.

    Parameters
    ----------
    t_s : ndarray (K,)
        Times [s].
    y : ndarray (K, 6)
        States [m, m/s].
    phi : ndarray (K, 6, 6)
        d y(t) / d y(t0).
    sensitivity : ndarray (K, 6, P)
        d y(t) / d p for the parameters ``parameters``.
    parameters : tuple of str
        Names of the sensitivity's columns.
    nfev : int
        Right-hand-side evaluations.
    """

    t_s: np.ndarray
    y: np.ndarray
    phi: np.ndarray
    sensitivity: np.ndarray
    parameters: tuple[str, ...]
    nfev: int


def propagate_stm(
    dynamics: Dynamics,
    y0: np.ndarray,
    t_s: np.ndarray,
    parameters: Sequence[str] = (),
    rtol: float = 1e-12,
) -> StmSolution:
    """Integrate the state with its variational equations (DOP853) to the times t_s.

    Parameters
    ----------
    dynamics : Dynamics
        The equations of motion.
    y0 : ndarray (6,)
        State at t = 0 [m, m/s].
    t_s : ndarray (K,)
        Increasing output times >= 0 [s].
    parameters : sequence of str
        Force-model parameters to carry sensitivities for (e.g. ``("mu",)``).
    rtol : float
        Relative tolerance; absolute tolerances follow the scales of |r0| and |v0|.

    Returns
    -------
    StmSolution
        States, Phi and sensitivities at the integrator's output times (t_s).

    Raises
    ------
    RuntimeError
        If the integration fails.
    """
    y0 = np.asarray(y0, dtype=float)
    t_s = np.asarray(t_s, dtype=float)
    names = tuple(parameters)
    n_p = len(names)
    ncol = 6 + n_p
    scale = np.array([np.linalg.norm(y0[:3])] * 3 + [max(np.linalg.norm(y0[3:]), 1e-12)] * 3)
    p_scale = _parameter_scales(dynamics, y0, names)
    col_scale = np.concatenate([scale, p_scale])
    atol = rtol * np.concatenate([scale, (scale[:, None] / col_scale[None, :]).ravel()])

    def rhs(t, z):
        y = z[:6]
        m = z[6:].reshape(6, ncol)
        dm = dynamics.jacobian(t, y)[0] @ m
        if n_p:
            dm[3:, 6:] += dynamics.parameter_partials(t, y[:3], names)[0]
        return np.concatenate([dynamics.derivative(t, y)[0], dm.ravel()])

    m0 = np.zeros((6, ncol))
    m0[:, :6] = np.eye(6)
    z0 = np.concatenate([y0, m0.ravel()])
    sol = solve_ivp(rhs, (0.0, float(t_s[-1])), z0, method="DOP853", t_eval=t_s, rtol=rtol,
                    atol=atol)  # fmt: skip
    if sol.status < 0:
        raise RuntimeError(f"variational integration failed: {sol.message}")
    z = sol.y.T
    m = z[:, 6:].reshape(-1, 6, ncol)
    return StmSolution(sol.t, z[:, :6], m[:, :, :6], m[:, :, 6:], names, sol.nfev)


def _parameter_scales(dynamics: Dynamics, y0: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    """A typical size of each parameter (|a| / |d a / d p| at y0), for the tolerances."""
    if not names:
        return np.zeros(0)
    a = np.linalg.norm(sum(f.acceleration(0.0, y0[None, :3]) for f in dynamics.forces))
    dp = np.linalg.norm(dynamics.parameter_partials(0.0, y0[:3], names)[0], axis=0)
    return np.where(dp > 0.0, a / np.where(dp > 0.0, dp, 1.0), 1.0)


__all__ = ["Dynamics", "StmSolution", "propagate_stm"]
