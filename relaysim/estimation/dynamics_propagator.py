"""The filters' propagator from the physics: force models, their parameters as states.

:class:`DynamicsPropagator` puts a :class:`~relaysim.physics.dynamics.Dynamics` (any
sum of force models, in the rotating or the inertial frame) behind the
:class:`~relaysim.estimation.models.Propagator` protocol. The state is
x = [r, v, p] (:class:`~relaysim.estimation.state.StateLayout`); the parameters that a
force model owns (``mu``, ``C_n_m``/``S_n_m``, ``sun_scale``, ``srp_scale``) enter the
dynamics at their current values, exactly (:mod:`relaysim.physics.parametric`); the
others (biases, delays, probe positions) are constants of the motion. So

    Phi = [[Phi_rv, S_p], [0, I]],

Phi_rv = d y(t1) / d y(t0) and S_p = d y(t1) / d p from the variational equations at the
state's own parameter values (:func:`~relaysim.physics.dynamics.propagate_stm`), and
every sigma point of a UKF is integrated with its own values in one vectorised ODE
(:func:`~relaysim.physics.dynamics.propagate_points`).
"""

from __future__ import annotations

import numpy as np

from ..physics.dynamics import Dynamics, propagate_points, propagate_stm
from .state import StateLayout


class DynamicsPropagator:
    """Propagate [r, v, p] states with a Dynamics; dynamic parameters from the state.

    Parameters
    ----------
    dynamics : Dynamics
        The equations of motion, in the layout's frame (omega 0 for "inertial").
    layout : StateLayout
        The state; its parameters that a force model owns are the dynamic ones.
    rtol : float, default 1e-11
        The integrator's relative tolerance.

    Raises
    ------
    ValueError
        If the layout's frame does not match the dynamics' (a spinning frame for
        "inertial", or none for "rotating").
    """

    def __init__(self, dynamics: Dynamics, layout: StateLayout, rtol: float = 1e-11):
        spinning = dynamics.omega_rad_s != 0.0
        if spinning != (layout.frame == "rotating"):
            raise ValueError(
                f"the state's frame is {layout.frame!r} but the dynamics "
                f"{'spin' if spinning else 'do not spin'} (omega = {dynamics.omega_rad_s:g})"
            )
        self.dynamics = dynamics
        self.layout = layout
        self.rtol = float(rtol)
        owned = {p for f in dynamics.forces for p in f.parameters}
        names = [p.name for p in layout.parameters if p.name in owned]
        self.names = tuple(names)
        """The layout's parameters that enter the dynamics."""
        self.indices = np.array([layout.index(n) for n in names], dtype=int)
        """Their indices in the state."""

    @property
    def n(self) -> int:
        """The state's dimension.

        Returns
        -------
        int
            6 + the layout's parameters.
        """
        return self.layout.n

    def propagate(self, t0_s: float, t1_s: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state at t1 and Phi = d x(t1) / d x(t0).

        Parameters
        ----------
        t0_s, t1_s : float
            Start and end [s] (t1 >= t0).
        x : ndarray (n,)
            The state at t0.

        Returns
        -------
        x1 : ndarray (n,)
            The state at t1 (the parameters unchanged).
        phi : ndarray (n, n)
            The state-transition matrix.
        """
        x = np.asarray(x, dtype=float)
        phi = np.eye(self.n)
        if t1_s == t0_s:
            return x.copy(), phi
        values = x[self.indices] if self.names else None
        sol = propagate_stm(self.dynamics, x[:6], np.array([t1_s]), self.names, self.rtol,
                            t0_s=t0_s, values=values, first_step_s=t1_s - t0_s)  # fmt: skip
        x1 = x.copy()
        x1[:6] = sol.y[-1]
        phi[:6, :6] = sol.phi[-1]
        if self.names:
            phi[:6, self.indices] = sol.sensitivity[-1]
        return x1, phi

    def transitions(self, t0_s: float, x0: np.ndarray, t_s: np.ndarray):
        """States and Phi(t_k, t0) at many increasing times, in one integration.

        Parameters
        ----------
        t0_s : float
            Start [s].
        x0 : ndarray (n,)
            The state at t0.
        t_s : ndarray (K,)
            Increasing times >= t0_s [s].

        Returns
        -------
        x : ndarray (K, n)
            The states (the parameters unchanged).
        phi : ndarray (K, n, n)
            d x(t_k) / d x(t0).
        """
        x0 = np.asarray(x0, dtype=float)
        t_s = np.asarray(t_s, dtype=float)
        values = x0[self.indices] if self.names else None
        sol = propagate_stm(self.dynamics, x0[:6], t_s, self.names, self.rtol, t0_s=t0_s,
                            values=values)  # fmt: skip
        k = len(t_s)
        x = np.repeat(x0[None, :], k, axis=0)
        x[:, :6] = sol.y
        phi = np.repeat(np.eye(self.n)[None], k, axis=0)
        phi[:, :6, :6] = sol.phi
        if self.names:
            phi[:, :6, self.indices] = sol.sensitivity
        return x, phi

    def propagate_back(self, t0_s: float, t1_s: float, x: np.ndarray) -> np.ndarray:
        """One state from t0 back (or on) to t1, without its Phi.

        Parameters
        ----------
        t0_s, t1_s : float
            Start and end [s], in either order.
        x : ndarray (n,)
            The state at t0.

        Returns
        -------
        ndarray (n,)
            The state at t1.
        """
        out = np.array(x, dtype=float)
        if t1_s == t0_s:
            return out
        values = out[None, self.indices] if self.names else None
        out[:6] = propagate_points(self.dynamics, t0_s, t1_s, out[None, :6], self.names,
                                   values, rtol=self.rtol)[0]  # fmt: skip
        return out

    def propagate_points(self, t0_s: float, t1_s: float, points: np.ndarray) -> np.ndarray:
        """Many states from t0 to t1, each with its own parameter values, in one ODE.

        Parameters
        ----------
        t0_s, t1_s : float
            Start and end [s].
        points : ndarray (k, n)
            States at t0 (e.g. sigma points).

        Returns
        -------
        ndarray (k, n)
            States at t1 (the parameters unchanged).
        """
        pts = np.array(points, dtype=float)
        if t1_s == t0_s:
            return pts
        values = pts[:, self.indices] if self.names else None
        pts[:, :6] = propagate_points(self.dynamics, t0_s, t1_s, pts[:, :6], self.names,
                                      values, rtol=self.rtol, first_step_s=t1_s - t0_s)  # fmt: skip
        return pts


__all__ = ["DynamicsPropagator"]
