"""Force models: accelerations of many points at a time t, with gradients and partials.

A force model gives the acceleration of points ``r_m`` (N, 3) [m] at time ``t_s`` [s] in
the frame of integration, and on request its Jacobian d a / d r (N, 3, 3) [1/s^2] (for
the variational equations) and its partials with respect to its own parameters
(name -> (N, 3)). A trajectory's right-hand side is the sum of its force models
(:class:`relaysim.physics.dynamics.Dynamics`); the frame's own fictitious forces
(Coriolis, centrifugal) belong to the dynamics, not to a force model.

Today's models are the body's gravity fields (:class:`GravityForce`); the Sun's tidal
pull and radiation pressure will be force models of the same interface, which is why
every method takes the time.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

from .gravity import GravityModel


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
    """A body's gravity field as a force model; its one parameter is mu [m^3/s^2].

    Every field of :mod:`relaysim.physics.gravity` scales with mu, so d a / d mu = a / mu.

    Parameters
    ----------
    field : GravityModel
        The field, evaluated in the body-fixed frame (the frame of integration).
    """

    parameters = ("mu",)
    time_dependent = False

    def __init__(self, field: GravityModel):
        self.field = field
        self.name = field.name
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
        """{"mu": a / mu} (N, 3) [1/m^2]; any other name is refused (ValueError).

        Parameters
        ----------
        t_s : float
            Time [s] (unused: the field is static in the body frame).
        r_m : array_like (N, 3) or (3,)
            Positions [m], body frame; a single (3,) position is treated as (1, 3).
        names : tuple of str
            Parameter names; only "mu" is known.

        Returns
        -------
        dict of str to ndarray (N, 3)
            Name -> d a / d mu = a / mu [1/m^2].

        Raises
        ------
        ValueError
            For a name other than "mu".
        """
        unknown = sorted(set(names) - set(self.parameters))
        if unknown:
            raise ValueError(
                f"force model {self.name!r} has no parameter {', '.join(unknown)}; "
                f"valid: {', '.join(self.parameters)}"
            )
        a = self.acceleration(t_s, r_m)
        return {n: a / self.field.mu_m3_s2 for n in names}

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
        self.time_dependent = True

    def _rot(self, t_s: float) -> np.ndarray:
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
        rot = self._rot(t_s)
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
        rot = self._rot(t_s)
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        return rot @ self.force.gradient(t_s, r @ rot) @ rot.T

    def partials(self, t_s: float, r_m: np.ndarray, names: tuple[str, ...]) -> dict:
        """The body-frame partials turned into the inertial frame.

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
        rot = self._rot(t_s)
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
