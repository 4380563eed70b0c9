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
        """Acceleration (N, 3) [m/s^2] of points r_m (N, 3) [m] at t_s [s]."""
        ...

    def gradient(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """Jacobian d a / d r (N, 3, 3) [1/s^2] at r_m (N, 3) [m]; [n, i, j] = d a_i / d r_j."""
        ...

    def partials(self, t_s: float, r_m: np.ndarray, names: tuple[str, ...]) -> dict:
        """d a / d p (N, 3) for each parameter name in ``names`` (a subset of ``parameters``)."""
        ...

    def acceleration_xyz(self, t_s: float, x: float, y: float, z: float) -> tuple:
        """Acceleration (ax, ay, az) [m/s^2] of one point given as floats [m]."""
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
        """dU/dr (N, 3) [m/s^2]; time-independent in the body frame."""
        return self.field.acceleration(np.atleast_2d(np.asarray(r_m, dtype=float)))

    def gradient(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """d^2U/dr^2 (N, 3, 3) [1/s^2]."""
        return self.field.gradient(np.atleast_2d(np.asarray(r_m, dtype=float)))

    def partials(self, t_s: float, r_m: np.ndarray, names: tuple[str, ...]) -> dict:
        """{"mu": a / mu} (N, 3) [1/m^2]; any other name is refused (ValueError)."""
        unknown = sorted(set(names) - set(self.parameters))
        if unknown:
            raise ValueError(
                f"force model {self.name!r} has no parameter {', '.join(unknown)}; "
                f"valid: {', '.join(self.parameters)}"
            )
        a = self.acceleration(t_s, r_m)
        return {n: a / self.field.mu_m3_s2 for n in names}

    def acceleration_xyz(self, t_s: float, x: float, y: float, z: float) -> tuple:
        """The field's scalar fast path (plain floats) for the integrator's right-hand side."""
        return self.field.acceleration_xyz(x, y, z)


__all__ = ["ForceModel", "GravityForce"]
