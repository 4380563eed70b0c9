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
S(t0) = 0. :func:`~relaysim.physics.variational.propagate_stm` integrates them
alongside the state, from any start time and at any parameter values (it,
:class:`~relaysim.physics.variational.StmSolution` and ``propagate_points`` are
re-exported here).

The ``*_with`` methods evaluate the same right-hand side at K states each with its own
values of some parameters (a filter's sigma points), exactly
(:mod:`relaysim.physics.parametric`);
:func:`~relaysim.physics.variational.propagate_points` integrates such states together.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from . import degree2_kernel, parametric
from .forces import ForceModel
from .gravity import C20C22, GravityModel, PointMass
from .parameters import describe_parameters

# re-exported: propagate_stm lived here (and tests/test_dynamics.py reads _parameter_scales)
from .variational import StmSolution, _parameter_scales, propagate_points, propagate_stm  # noqa: F401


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
        self.degree2 = _degree2_constants(self.forces, self.omega_rad_s)
        """(mu, k20, k22, omega) when the dynamics are one time-independent point-mass or
        c20c22 field (the compiled kernels of :mod:`.degree2_kernel` apply), else None."""
        self.rhs = _scalar_rhs(self.forces, self.omega_rad_s)
        """Scalar fast path: y' (list of 6 floats) for one state y (6,) [m, m/s] at t [s]."""
        self._owners: dict[str, list[int]] = {}
        for i, f in enumerate(self.forces):
            for name in f.parameters:
                self._owners.setdefault(name, []).append(i)

    def _groups(self, names: Sequence[str], distinct: bool = False) -> dict[int, list[int]]:
        """Force index -> the columns of ``names`` it owns; ValueError for a name with no
        owner or several (or, if ``distinct``, a name given twice)."""
        groups: dict[int, list[int]] = {}
        for k, name in enumerate(names):
            owners = self._owners.get(name, [])
            if len(owners) != 1:
                why = "no force model has" if not owners else "several force models have"
                valid = describe_parameters(self._owners)
                raise ValueError(f"{why} a parameter {name!r}; valid: {valid}")
            groups.setdefault(owners[0], []).append(k)
        if distinct and len(set(names)) != len(names):
            raise ValueError(f"parameter names repeat: {', '.join(names)}")
        return groups

    def _frame_acceleration(self, a: np.ndarray, y: np.ndarray) -> np.ndarray:
        """a (N, 3) plus the Coriolis and centrifugal terms at y (N, 6), in place."""
        w = self.omega_rad_s
        a[:, 0] += 2.0 * w * y[:, 4] + w * w * y[:, 0]
        a[:, 1] += -2.0 * w * y[:, 3] + w * w * y[:, 1]
        return a

    def _frame_jacobian(self, g: np.ndarray) -> np.ndarray:
        """A (N, 6, 6) from the forces' d a / d r (N, 3, 3) and the frame's terms."""
        w = self.omega_rad_s
        a = np.zeros((len(g), 6, 6))
        a[:, :3, 3:] = np.eye(3)
        a[:, 3:, :3] = g
        a[:, 3, 0] += w * w
        a[:, 4, 1] += w * w
        a[:, 3, 4] += 2.0 * w
        a[:, 4, 3] -= 2.0 * w
        return a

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
        return self._frame_acceleration(sum(f.acceleration(t_s, y[:, :3]) for f in self.forces), y)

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
        kernel = self.flat_derivative()
        if kernel is not None:
            return kernel(np.ascontiguousarray(y).ravel()).reshape(-1, 6)
        return np.concatenate([y[:, 3:], self.acceleration(t_s, y)], axis=1)

    def flat_derivative(self):
        """The compiled y' of K states stacked flat, when it applies (:attr:`degree2`).

        Returns
        -------
        callable or None
            zf (K * 6,) -> y' (K * 6,) (time-independent), or None (no such kernel for
            these forces, or no numba).
        """
        kernels = degree2_kernel.compiled() if self.degree2 is not None else None
        if kernels is None:
            return None
        fn, c = kernels[0], self.degree2
        return lambda zf: fn(zf, c[0], c[1], c[2], c[3])

    def flat_stm_derivative(self):
        """The compiled [y', vec(A Phi)] of one state with its Phi (42), when it applies.

        Returns
        -------
        callable or None
            zf (42,) -> its derivative (time-independent), or None.
        """
        kernels = degree2_kernel.compiled() if self.degree2 is not None else None
        if kernels is None:
            return None
        fn, c = kernels[1], self.degree2
        return lambda zf: fn(zf, c[0], c[1], c[2], c[3])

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
        return self._frame_jacobian(sum(f.gradient(t_s, y[:, :3]) for f in self.forces))

    def jacobian_one(self, t_s: float, y: np.ndarray) -> np.ndarray:
        """A = d y' / d y (6, 6) at one state: :meth:`jacobian` for the variational path.

        One time-independent gravity force whose field has a plain-float gradient
        (``gradient_xyz``) is evaluated without numpy's per-call cost; anything else
        takes :meth:`jacobian`. Both give the same matrix to rounding.

        Parameters
        ----------
        t_s : float
            Time [s].
        y : array_like (6,)
            The state (position [m], velocity [m/s]) in the dynamics' frame.

        Returns
        -------
        ndarray (6, 6)
            A.
        """
        f = self.forces[0]
        field = getattr(f, "field", None)
        fast = len(self.forces) == 1 and not f.time_dependent and field is not None
        if not fast or type(field).gradient_xyz is GravityModel.gradient_xyz:
            return self.jacobian(t_s, y)[0]
        g = np.array(field.gradient_xyz(float(y[0]), float(y[1]), float(y[2]))).reshape(1, 3, 3)
        return self._frame_jacobian(g)[0]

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
        for i, cols in self._groups(names).items():
            own = tuple(names[k] for k in cols)
            got = self.forces[i].partials(t_s, r, own)  # one call per force model
            for k, name in zip(cols, own, strict=True):
                out[:, :, k] = got[name]
        return out

    def parameter_values(self, names: Sequence[str]) -> np.ndarray:
        """The nominal values (P,) of parameters: the ones the force models are built with.

        Parameters
        ----------
        names : sequence of str
            P parameter names of the force models.

        Returns
        -------
        ndarray (P,)
            mu [m^3/s^2], C̄nm / S̄nm of the field, sun_scale 1, srp_scale the SRP's Cr.

        Raises
        ------
        ValueError
            For an unknown or shared name, or a force model with no known values.
        """
        groups = self._groups(names)
        out = np.zeros(len(names))
        for i, cols in groups.items():
            for k in cols:
                out[k] = parametric.nominal_value(self.forces[i], names[k])
        return out

    def values_array(self, names: Sequence[str], values, k: int) -> np.ndarray:
        """Parameter values as a (K, P) array: one row for every point.

        Parameters
        ----------
        names : sequence of str
            P parameter names.
        values : array_like (K, P) or (P,) or None
            Values per point, one vector for all, or None for the nominal ones.
        k : int
            The number of points K.

        Returns
        -------
        ndarray (K, P)
            The values.

        Raises
        ------
        ValueError
            If the shape is neither (K, P) nor (P,).
        """
        values = self.parameter_values(names) if values is None else values
        values = np.asarray(values, dtype=float)
        if values.shape not in ((len(names),), (k, len(names))):
            raise ValueError(f"values must be ({k}, {len(names)}) or ({len(names)},), "
                             f"got {values.shape}")  # fmt: skip
        return np.broadcast_to(values, (k, len(names)))

    def _with(self, t_s, r_m, names, values, gradient, partials=True):
        names = tuple(names)
        groups = self._groups(names, distinct=True)
        values = self.values_array(names, values, len(r_m))
        return parametric.forces_with(self.forces, groups, t_s, r_m, names, values, gradient,
                                      partials)  # fmt: skip

    def acceleration_with(
        self, t_s: float, r_m: np.ndarray, names: Sequence[str], values: np.ndarray
    ) -> np.ndarray:
        """The force models' acceleration (K, 3) at K points each with its own values.

        Exact (see :mod:`relaysim.physics.parametric`); the frame's terms, which need the
        velocity, are not included: this is the sum of the force models, as the velocity
        part of :meth:`acceleration` without the Coriolis and centrifugal terms
        (:meth:`derivative_with` includes them).

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : array_like (K, 3) or (3,)
            Positions [m] in the dynamics' frame.
        names : sequence of str
            P distinct parameter names (the others stay nominal).
        values : array_like (K, P) or (P,)
            Their values per point (or one vector for all).

        Returns
        -------
        ndarray (K, 3)
            Sum of the force models at those values [m/s^2].

        Raises
        ------
        ValueError
            For an unknown, shared or repeated name, or values of the wrong shape.
        """
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        return self._with(t_s, r, names, values, False, False)[0]

    def derivative_with(
        self, t_s: float, y: np.ndarray, names: Sequence[str], values: np.ndarray
    ) -> np.ndarray:
        """y' (K, 6) at K states each with its own parameter values, frame terms included.

        Parameters
        ----------
        t_s : float
            Time [s].
        y : array_like (K, 6) or (6,)
            States (position [m], velocity [m/s]) in the dynamics' frame.
        names : sequence of str
            P distinct parameter names (the others stay nominal).
        values : array_like (K, P) or (P,)
            Their values per state (or one vector for all).

        Returns
        -------
        ndarray (K, 6)
            (v [m/s], v' [m/s^2]) per state; equal to :meth:`derivative` at nominal values.

        Raises
        ------
        ValueError
            For an unknown, shared or repeated name, or values of the wrong shape.
        """
        y = np.atleast_2d(np.asarray(y, dtype=float))
        a = self._frame_acceleration(self._with(t_s, y[:, :3], names, values, False, False)[0], y)
        return np.concatenate([y[:, 3:], a], axis=1)

    def variational_with(
        self, t_s: float, y: np.ndarray, names: Sequence[str], values: np.ndarray
    ) -> tuple:
        """y', A = d y' / d y and d v' / d p at K states each with its own values.

        All three at the given values (mu scales the gradient and the coefficients'
        partials too), from one evaluation of the forces.

        Parameters
        ----------
        t_s : float
            Time [s].
        y : array_like (K, 6) or (6,)
            States (position [m], velocity [m/s]) in the dynamics' frame.
        names : sequence of str
            P distinct parameter names (the others stay nominal).
        values : array_like (K, P) or (P,)
            Their values per state (or one vector for all).

        Returns
        -------
        derivative : ndarray (K, 6)
            As :meth:`derivative_with`.
        jacobian : ndarray (K, 6, 6)
            As :meth:`jacobian`, at the values.
        partials : ndarray (K, 3, P)
            As :meth:`parameter_partials`, at the values.

        Raises
        ------
        ValueError
            For an unknown, shared or repeated name, or values of the wrong shape.
        """
        y = np.atleast_2d(np.asarray(y, dtype=float))
        a, g, partials = self._with(t_s, y[:, :3], names, values, True)
        a = self._frame_acceleration(a, y)
        return np.concatenate([y[:, 3:], a], axis=1), self._frame_jacobian(g), partials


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


__all__ = ["Dynamics", "StmSolution", "propagate_points", "propagate_stm"]


def _degree2_constants(forces, omega_rad_s: float):
    """(mu, k20, k22, omega) of one time-independent point-mass or c20c22 field, else None."""
    if len(forces) != 1 or forces[0].time_dependent:
        return None
    field = getattr(forces[0], "field", None)
    if type(field) is PointMass:
        return (float(field.mu_m3_s2), 0.0, 0.0, float(omega_rad_s))
    if type(field) is C20C22:
        mu = float(field.mu_m3_s2)
        return (mu, 0.5 * mu * field.c20r2_m2, 3.0 * mu * field.c22r2_m2, float(omega_rad_s))
    return None
