"""Propagation for filters: one state with its variational equations, or many at once.

:func:`propagate_stm` integrates a state with its state-transition matrix and parameter
sensitivities (the variational equations of :mod:`relaysim.physics.dynamics`) from a
start time t0 (the Sun's forces depend on t) at given parameter values (default: the
nominal ones); :func:`propagate_points` integrates K states, each with its own
parameter values (a UKF's sigma points), as one vectorised ODE. Both use DOP853 and
raise RuntimeError when the integration fails: impact and escape are the callers'
business.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import solve_ivp

from . import degree2_kernel

if TYPE_CHECKING:  # pragma: no cover
    from .dynamics import Dynamics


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
    t0_s: float = 0.0,
    values: np.ndarray | None = None,
    first_step_s: float | None = None,
) -> StmSolution:
    """Integrate the state with its variational equations (DOP853) from t0_s to the times t_s.

    Parameters
    ----------
    dynamics : Dynamics
        The equations of motion.
    y0 : ndarray (6,)
        State at t0_s [m, m/s].
    t_s : ndarray (K,)
        Increasing output times >= t0_s [s].
    parameters : sequence of str
        Force-model parameters to carry sensitivities for (e.g. ``("mu", "C_2_2")``).
    rtol : float
        Relative tolerance; absolute tolerances follow the scales of |r0| and |v0|.
    t0_s : float, default 0.0
        The start time [s] (Phi = d y(t) / d y(t0_s), S = 0 there).
    values : array_like (P,), optional
        Values of ``parameters`` to integrate with (default: the nominal ones; then the
        dynamics is evaluated exactly as built); the Jacobian and the partials are taken
        at these values (:meth:`~relaysim.physics.dynamics.Dynamics.variational_with`).
    first_step_s : float, optional
        The integrator's first step [s] (default: its own estimate, two evaluations and a
        cautious step); a filter's short interval between measurements is one step.

    Returns
    -------
    StmSolution
        States, Phi and sensitivities at the integrator's output times (t_s).

    Raises
    ------
    ValueError
        If an output time is before t0_s, or for bad parameter names or values.
    RuntimeError
        If the integration fails.
    """
    y0 = np.asarray(y0, dtype=float)
    t_s = np.asarray(t_s, dtype=float)
    if np.any(t_s < t0_s):
        raise ValueError(f"output times must be >= t0_s = {t0_s} s (got {t_s.min()} s)")
    names = tuple(parameters)
    n_p = len(names)
    ncol = 6 + n_p
    scale = state_scales(y0)[0]
    col_scale = np.concatenate([scale, _parameter_scales(dynamics, y0, names, t0_s)])
    atol = rtol * np.concatenate([scale, (scale[:, None] / col_scale[None, :]).ravel()])
    if values is None:

        def step(t, y):  # y' by the scalar fast path (the integrator's), A by jacobian_one
            partials = dynamics.parameter_partials(t, y[:3], names)[0] if n_p else None
            return np.array(dynamics.rhs(t, y)), dynamics.jacobian_one(t, y), partials

    else:
        values = dynamics.values_array(names, values, 1)

        def step(t, y):
            derivative, jacobian, partials = dynamics.variational_with(t, y, names, values)
            return derivative[0], jacobian[0], partials[0]

    def rhs(t, z):
        derivative, jacobian, partials = step(t, z[:6])
        dm = jacobian @ z[6:].reshape(6, ncol)
        if n_p:
            dm[3:, 6:] += partials
        return np.concatenate([derivative, dm.ravel()])

    compiled = dynamics.flat_stm_derivative() if (values is None and not n_p) else None
    if compiled is not None:  # the same equations, compiled (degree2_kernel)

        def rhs(t, z):  # noqa: F811
            return compiled(z)

    m0 = np.zeros((6, ncol))
    m0[:, :6] = np.eye(6)
    z0 = np.concatenate([y0, m0.ravel()])
    # one output time (a filter's step): the integrator's own end point, no dense output
    # (DOP853's interpolant costs 3 evaluations a step)
    single = len(t_s) == 1
    leg = None
    if compiled is not None and single:  # one state and its 6 x 6 Phi: the kernel's 42
        leg = _compiled_leg(dynamics, 1, z0, float(t0_s), float(t_s[-1]), rtol, atol,
                            first_step_s)  # fmt: skip
    if leg is not None:
        m = leg[0][6:].reshape(1, 6, ncol)
        return StmSolution(t_s[-1:].copy(), leg[0][None, :6], m[:, :, :6], m[:, :, 6:], names,
                           leg[1])  # fmt: skip
    sol = solve_ivp(rhs, (float(t0_s), float(t_s[-1])), z0, method="DOP853",
                    t_eval=None if single else t_s, rtol=rtol, atol=atol,
                    first_step=first_step_s)  # fmt: skip
    if sol.status < 0:
        raise RuntimeError(f"variational integration failed: {sol.message}")
    t_out, z = (sol.t[-1:], sol.y.T[-1:]) if single else (sol.t, sol.y.T)
    m = z[:, 6:].reshape(-1, 6, ncol)
    return StmSolution(t_out, z[:, :6], m[:, :, :6], m[:, :, 6:], names, sol.nfev)


def _compiled_leg(dynamics, kind, z0, t0_s, t1_s, rtol, atol, first_step_s):
    """DOP853 on a compiled degree-2 kernel (:func:`.degree2_kernel.integrate`), or None
    when it does not apply (other forces, no numba, backwards, no first step given).
    RuntimeError as solve_ivp's failure would be."""
    c = dynamics.degree2
    if c is None or first_step_s is None or not t1_s > t0_s or not first_step_s > 0.0:
        return None
    kernels = degree2_kernel.compiled()
    if kernels is None:
        return None
    h0 = min(float(first_step_s), t1_s - t0_s)
    atol = np.ascontiguousarray(np.broadcast_to(atol, z0.shape), dtype=float)
    z0 = np.ascontiguousarray(z0, dtype=float)
    tab = degree2_kernel.tableau()
    z1, nfev, status = kernels[2](kind, z0, t0_s, t1_s, float(rtol), atol, h0, *c, *tab)
    if status < 0:
        raise RuntimeError(f"integration failed: the step fell below its floor before {t1_s} s")
    return z1, int(nfev)


def _parameter_scales(
    dynamics: Dynamics, y0: np.ndarray, names: tuple[str, ...], t0_s: float = 0.0
) -> np.ndarray:
    """A typical size of each parameter (|a| / |d a / d p| at y0, t0_s), for the tolerances."""
    if not names:
        return np.zeros(0)
    a = np.linalg.norm(sum(f.acceleration(t0_s, y0[None, :3]) for f in dynamics.forces))
    dp = np.linalg.norm(dynamics.parameter_partials(t0_s, y0[:3], names)[0], axis=0)
    return np.where(dp > 0.0, a / np.where(dp > 0.0, dp, 1.0), 1.0)


def state_scales(y: np.ndarray) -> np.ndarray:
    """Typical sizes (K, 6) of states (K, 6): |r| for the positions, |v| for the velocities.

    Parameters
    ----------
    y : ndarray (K, 6)
        States [m, m/s].

    Returns
    -------
    ndarray (K, 6)
        |r| [m] three times, then max(|v|, 1e-12) [m/s] three times, per state.
    """
    y = np.atleast_2d(y)
    r = np.linalg.norm(y[:, :3], axis=1)
    v = np.maximum(np.linalg.norm(y[:, 3:], axis=1), 1e-12)
    return np.repeat(np.stack([r, v], axis=1), 3, axis=1)


def propagate_points(
    dynamics: Dynamics,
    t0_s: float,
    t1_s: float,
    y: np.ndarray,
    names: Sequence[str] = (),
    values: np.ndarray | None = None,
    rtol: float = 1e-12,
    first_step_s: float | None = None,
) -> np.ndarray:
    """Integrate K states, each with its own parameter values, as one vectorised ODE.

    One DOP853 solve on the stacked K * 6 state (e.g. a UKF's sigma points), the
    right-hand side :meth:`~relaysim.physics.dynamics.Dynamics.derivative_with` for all
    at once. The solver's error norm is the RMS over all K * 6 components, which would
    let one state's error be sqrt(K) times what it may have alone; the tolerances are
    divided by sqrt(K), so that every state is integrated at least as accurately as on
    its own (with absolute tolerances rtol |r_k| and rtol |v_k| per state), down to
    DOP853's floor of 100 machine epsilons.

    Parameters
    ----------
    dynamics : Dynamics
        The equations of motion.
    t0_s : float
        Start time [s] (the Sun's forces depend on it).
    t1_s : float
        End time [s] (before t0_s integrates backwards).
    y : ndarray (K, 6) or (6,)
        States at t0_s [m, m/s].
    names : sequence of str, default ()
        Parameters given values (none: all nominal).
    values : ndarray (K, P) or (P,), optional
        Their values per state (default: the nominal ones).
    rtol : float, default 1e-12
        Relative tolerance of each state.
    first_step_s : float, optional
        The integrator's first step [s] (default: its own estimate).

    Returns
    -------
    ndarray (K, 6)
        The states at t1_s.

    Raises
    ------
    RuntimeError
        If the integration fails (with the solver's message).
    """
    y = np.atleast_2d(np.asarray(y, dtype=float))
    k = len(y)
    names = tuple(names)
    if t1_s == t0_s:
        return y.copy()
    values = dynamics.values_array(names, values, k) if names else None

    flat = None if names else dynamics.flat_derivative()

    def rhs(t, z):
        if flat is not None:  # compiled (degree2_kernel)
            return flat(z)
        z = z.reshape(k, 6)
        if names:
            return dynamics.derivative_with(t, z, names, values).ravel()
        return dynamics.derivative(t, z).ravel()

    tol = max(rtol / np.sqrt(k), 100.0 * np.finfo(float).eps)  # DOP853's floor
    atol = tol * state_scales(y).ravel()
    if flat is not None:
        leg = _compiled_leg(dynamics, 0, y.ravel(), float(t0_s), float(t1_s), tol, atol,
                            first_step_s)  # fmt: skip
        if leg is not None:
            return leg[0].reshape(k, 6)
    sol = solve_ivp(rhs, (float(t0_s), float(t1_s)), y.ravel(), "DOP853", rtol=tol, atol=atol,
                    first_step=first_step_s)  # fmt: skip
    if sol.status < 0:
        raise RuntimeError(f"integration of {k} states failed: {sol.message}")
    return sol.y[:, -1].reshape(k, 6)


__all__ = ["StmSolution", "propagate_points", "propagate_stm", "state_scales"]
