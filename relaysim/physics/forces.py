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


__all__ = ["ForceModel", "GravityForce"]
