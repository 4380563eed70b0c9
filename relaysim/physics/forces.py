"""Force models: accelerations of many points at a time t, with gradients and partials.

A force model gives the acceleration of points ``r_m`` (N, 3) [m] at time ``t_s`` [s] in
the frame of integration, and on request its Jacobian d a / d r (N, 3, 3) [1/s^2] (for
the variational equations) and its partials with respect to its own parameters
(name -> (N, 3)). A trajectory's right-hand side is the sum of its force models
(:class:`relaysim.physics.dynamics.Dynamics`); the frame's own fictitious forces
(Coriolis, centrifugal) belong to the dynamics, not to a force model.

The models are the body's gravity fields (:class:`GravityForce`, seen from the inertial
frame through :class:`BodyFixedForce`) and the Sun's tidal pull and radiation pressure
(:mod:`relaysim.physics.sun`), which is why every method takes the time. A field of
spherical harmonics has, besides "mu", one parameter per fully normalised coefficient,
named "C_n_m" and "S_n_m" (:mod:`relaysim.physics.parameters`; never C_0_0, which mu
stands for, nor S_n_0).
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

from .gravity import GravityModel
from .harmonics import SphericalHarmonics
from .parameters import coefficient_names, coefficient_term, unknown_parameters


@runtime_checkable
class ForceModel(Protocol):
    """The interface every force model offers.

    Attributes
    ----------
    name : str
        Short label (the registry or scenario name).
    parameters : tuple of str
        Names of the parameters ``partials`` can differentiate with respect to.
    time_dependent : bool
        Whether the acceleration depends on t (a body field in its own frame does not).
    """

    name: str
    parameters: tuple[str, ...]
    time_dependent: bool

    def acceleration(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """Acceleration (N, 3) [m/s^2] of points r_m (N, 3) [m] at t_s [s].

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Positions [m] in the frame of integration.

        Returns
        -------
        ndarray (N, 3)
            Acceleration [m/s^2].
        """
        ...

    def gradient(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """Jacobian d a / d r (N, 3, 3) [1/s^2] at r_m (N, 3) [m]; [n, i, j] = d a_i / d r_j.

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Positions [m] in the frame of integration.

        Returns
        -------
        ndarray (N, 3, 3)
            d a_i / d r_j [1/s^2].
        """
        ...

    def partials(self, t_s: float, r_m: np.ndarray, names: tuple[str, ...]) -> dict:
        """d a / d p (N, 3) for each parameter name in ``names`` (a subset of ``parameters``).

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Positions [m] in the frame of integration.
        names : tuple of str
            Parameter names, a subset of ``parameters``.

        Returns
        -------
        dict of str to ndarray (N, 3)
            Name -> d a / d p (acceleration units per unit of the parameter).
        """
        ...

    def acceleration_xyz(self, t_s: float, x: float, y: float, z: float) -> tuple:
        """Acceleration (ax, ay, az) [m/s^2] of one point given as floats [m].

        Parameters
        ----------
        t_s : float
            Time [s].
        x, y, z : float
            Position [m] in the frame of integration.

        Returns
        -------
        tuple of float
            (ax, ay, az) [m/s^2].
        """
        ...


class GravityForce:
    """A body's gravity field as a force model; its parameters are mu [m^3/s^2] and, for
    spherical harmonics, the coefficients.

    Every field scales with mu, so d a / d mu = a / mu. A :class:`SphericalHarmonics`
    field also has the parameters C_n_m, S_n_m of degrees 1 ... its degree
    (:func:`~relaysim.physics.parameters.coefficient_names`), with d a / d C̄_nm from its
    ``coefficient_partials``.

    Parameters
    ----------
    field : GravityModel
        The field, evaluated in the body-fixed frame (the frame of integration).

    Attributes
    ----------
    parameters : tuple of str
        "mu", then the coefficients' names (degree order).
    parameter_set : frozenset of str
        The same names, for cheap membership tests.
    """

    time_dependent = False

    def __init__(self, field: GravityModel):
        self.field = field
        self.name = field.name
        harmonic = isinstance(field, SphericalHarmonics) and field.degree >= 1
        self.parameters = ("mu", *(coefficient_names(1, field.degree) if harmonic else ()))
        self.parameter_set = frozenset(self.parameters)
        self.static_xyz = field.acceleration_xyz
        """The field's scalar fast path without the time: (x, y, z) [m] -> (ax, ay, az)."""

    def acceleration(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """dU/dr (N, 3) [m/s^2]; time-independent in the body frame.

        Parameters
        ----------
        t_s : float
            Time [s] (unused: the field is static in the body frame).
        r_m : array_like (N, 3) or (3,)
            Positions [m], body frame; a single (3,) position is treated as (1, 3).

        Returns
        -------
        ndarray (N, 3)
            Acceleration [m/s^2].
        """
        return self.field.acceleration(np.atleast_2d(np.asarray(r_m, dtype=float)))

    def gradient(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """d^2U/dr^2 (N, 3, 3) [1/s^2].

        Parameters
        ----------
        t_s : float
            Time [s] (unused: the field is static in the body frame).
        r_m : array_like (N, 3) or (3,)
            Positions [m], body frame; a single (3,) position is treated as (1, 3).

        Returns
        -------
        ndarray (N, 3, 3)
            d a_i / d r_j [1/s^2].
        """
        return self.field.gradient(np.atleast_2d(np.asarray(r_m, dtype=float)))

    def partials(self, t_s: float, r_m: np.ndarray, names: tuple[str, ...]) -> dict:
        """{"mu": a / mu [1/m^2], "C_n_m": d a / d C̄_nm [m/s^2], ...} (N, 3) each.

        Parameters
        ----------
        t_s : float
            Time [s] (unused: the field is static in the body frame).
        r_m : array_like (N, 3) or (3,)
            Positions [m], body frame; a single (3,) position is treated as (1, 3).
        names : tuple of str
            Parameter names, of ``parameters``.

        Returns
        -------
        dict of str to ndarray (N, 3)
            Name -> d a / d p: a / mu for "mu", the single-term acceleration for a
            coefficient (all evaluated in one recursion).

        Raises
        ------
        ValueError
            For a name not in ``parameters``.
        """
        unknown_parameters(self, names)
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        terms = {n: coefficient_term(n) for n in names if n != "mu"}
        out = {}
        if terms:
            got = self.field.coefficient_partials(r, set(terms.values()))
            out = {n: got[t] for n, t in terms.items()}
        if "mu" in names:
            out["mu"] = self.acceleration(t_s, r) / self.field.mu_m3_s2
        return {n: out[n] for n in names}

    def acceleration_xyz(self, t_s: float, x: float, y: float, z: float) -> tuple:
        """The field's scalar fast path (plain floats) for the integrator's right-hand side.

        Parameters
        ----------
        t_s : float
            Time [s] (unused: the field is static in the body frame).
        x, y, z : float
            Position [m], body frame.

        Returns
        -------
        tuple of float
            Acceleration (ax, ay, az) [m/s^2].
        """
        return self.field.acceleration_xyz(x, y, z)


class BodyFixedForce:
    """A body-fixed force model (a field) seen from the inertial frame.

    The frame of integration is the body frame at t = 0; the body turns at omega about
    +z, so a(t, r) = R(omega t) a_body(t, R(-omega t) r), and the Jacobian is
    R G R^T.

    Parameters
    ----------
    force : ForceModel
        The force in the body frame (e.g. :class:`GravityForce`).
    omega_rad_s : float
        The body's spin rate [rad/s].
    """

    def __init__(self, force, omega_rad_s: float):
        self.force = force
        self.omega_rad_s = float(omega_rad_s)
        self.name = force.name
        self.parameters = force.parameters
        self.parameter_set = getattr(force, "parameter_set", frozenset(force.parameters))
        self.time_dependent = True

    def rotation(self, t_s: float) -> np.ndarray:
        """R(omega t) (3, 3): body-frame vectors to inertial ones (r_body = r_in @ R).

        Parameters
        ----------
        t_s : float
            Time [s].

        Returns
        -------
        ndarray (3, 3)
            The rotation about +z by omega t.
        """
        th = self.omega_rad_s * t_s
        c, s = np.cos(th), np.sin(th)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def acceleration(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """Inertial-frame acceleration (N, 3) [m/s^2] of points r_m (N, 3) [m] at t_s.

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Inertial positions [m].

        Returns
        -------
        ndarray (N, 3)
            The acceleration.
        """
        rot = self.rotation(t_s)
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        return self.force.acceleration(t_s, r @ rot) @ rot.T

    def gradient(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """R G R^T (N, 3, 3) [1/s^2].

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Inertial positions [m].

        Returns
        -------
        ndarray (N, 3, 3)
            The Jacobian.
        """
        rot = self.rotation(t_s)
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        return rot @ self.force.gradient(t_s, r @ rot) @ rot.T

    def partials(self, t_s: float, r_m: np.ndarray, names: tuple[str, ...]) -> dict:
        """The body-frame partials turned into the inertial frame: R (d a_body / d p).

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Inertial positions [m].
        names : tuple of str
            Parameter names of the wrapped force.

        Returns
        -------
        dict of str to ndarray (N, 3)
            Name -> d a / d p.
        """
        rot = self.rotation(t_s)
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        return {k: v @ rot.T for k, v in self.force.partials(t_s, r @ rot, names).items()}

    def acceleration_xyz(self, t_s: float, x: float, y: float, z: float) -> tuple:
        """One point given as floats [m] (the integrator's path).

        Parameters
        ----------
        t_s : float
            Time [s].
        x, y, z : float
            Inertial position [m].

        Returns
        -------
        tuple of float
            (ax, ay, az) [m/s^2].
        """
        th = self.omega_rad_s * t_s
        c, s = math.cos(th), math.sin(th)
        bx, by = c * x + s * y, -s * x + c * y
        ax, ay, az = self.force.acceleration_xyz(t_s, bx, by, z)
        return c * ax - s * ay, s * ax + c * ay, az


__all__ = ["BodyFixedForce", "ForceModel", "GravityForce"]
