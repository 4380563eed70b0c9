"""The estimated state: position, velocity and chosen parameters, in one frame.

A state vector is x = [r (3) m, v (3) m/s, p (P)] with p the estimated parameters in
their own SI units (μ in m^3/s^2, a C̄nm in -, a range bias in m, ...), in the frame
"inertial" or "rotating" (the body-fixed frame, rotating with the body). A
:class:`StateLayout` names the components, gives their indices and slices, and builds
the a-priori mean and the diagonal a-priori covariance from the parameters' a-priori
values and sigmas. The layout is bookkeeping only: the filters take the state as a plain
float array of length ``layout.n`` and the dynamics and measurements as callables.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FRAMES = ("inertial", "rotating")
"""Frames a state may be expressed in."""

KINEMATIC_NAMES = ("x", "y", "z", "vx", "vy", "vz")
"""Names of the six kinematic components, in order: position [m], velocity [m/s]."""


@dataclass(frozen=True)
class Parameter:
    """One estimated parameter: a name, its SI unit, an a-priori value and sigma.

    Parameters
    ----------
    name : str
        Name, unique in a layout and not one of :data:`KINEMATIC_NAMES` ("mu", "C20",
        "range_bias_dss14").
    unit : str
        SI unit, for reports only ("m^3/s^2", "-", "m").
    apriori : float
        A-priori value [unit].
    sigma : float
        A-priori standard deviation [unit], finite and > 0.
    """

    name: str
    unit: str
    apriori: float
    sigma: float

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"Parameter name must be a non-empty string, got {self.name!r}")
        if self.name in KINEMATIC_NAMES:
            raise ValueError(f"Parameter {self.name!r}: the name is one of {KINEMATIC_NAMES}")
        if not math.isfinite(self.apriori):
            raise ValueError(f"Parameter {self.name!r}: apriori must be finite, got {self.apriori}")
        if not (math.isfinite(self.sigma) and self.sigma > 0.0):
            raise ValueError(
                f"Parameter {self.name!r}: sigma must be finite and > 0, got {self.sigma}"
            )


@dataclass(frozen=True)
class StateLayout:
    """Names and indices of a state x = [r, v, p] in one frame.

    Parameters
    ----------
    frame : str, default "inertial"
        One of :data:`FRAMES`.
    parameters : tuple of Parameter, default ()
        The estimated parameters, in state order after the six kinematic components.
    """

    frame: str = "inertial"
    parameters: tuple[Parameter, ...] = ()

    def __post_init__(self):
        if self.frame not in FRAMES:
            raise ValueError(f"StateLayout frame {self.frame!r}: valid frames are {FRAMES}")
        object.__setattr__(self, "parameters", tuple(self.parameters))
        seen = set()
        for p in self.parameters:
            if not isinstance(p, Parameter):
                raise ValueError(f"StateLayout parameters must be Parameter, got {p!r}")
            if p.name in seen:
                raise ValueError(f"StateLayout: parameter {p.name!r} appears twice")
            seen.add(p.name)

    @property
    def n(self) -> int:
        """Length of the state vector, 6 + number of parameters.

        Returns
        -------
        int
            6 + P.
        """
        return 6 + len(self.parameters)

    @property
    def names(self) -> tuple[str, ...]:
        """Component names in state order.

        Returns
        -------
        tuple of str
            ("x", "y", "z", "vx", "vy", "vz", *parameter names).
        """
        return KINEMATIC_NAMES + tuple(p.name for p in self.parameters)

    @property
    def units(self) -> tuple[str, ...]:
        """Component units in state order.

        Returns
        -------
        tuple of str
            ("m",) * 3 + ("m/s",) * 3 + the parameters' units.
        """
        return ("m",) * 3 + ("m/s",) * 3 + tuple(p.unit for p in self.parameters)

    @property
    def position(self) -> slice:
        """Slice of the position components.

        Returns
        -------
        slice
            slice(0, 3).
        """
        return slice(0, 3)

    @property
    def velocity(self) -> slice:
        """Slice of the velocity components.

        Returns
        -------
        slice
            slice(3, 6).
        """
        return slice(3, 6)

    @property
    def parameter_slice(self) -> slice:
        """Slice of the parameter components.

        Returns
        -------
        slice
            slice(6, n).
        """
        return slice(6, self.n)

    def index(self, name: str) -> int:
        """Index of a component in the state vector.

        Parameters
        ----------
        name : str
            A component name (see :attr:`names`).

        Returns
        -------
        int
            Its index.
        """
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(f"unknown state component {name!r}; valid: {self.names}") from None

    def a_priori_state(self, r_m: np.ndarray, v_m_s: np.ndarray) -> np.ndarray:
        """A-priori mean: the given position and velocity, then the parameters' apriori.

        Parameters
        ----------
        r_m : array_like (3,)
            Position [m], in :attr:`frame`.
        v_m_s : array_like (3,)
            Velocity [m/s], in :attr:`frame`.

        Returns
        -------
        ndarray (n,)
            x0 = [r, v, p_apriori].
        """
        r = np.asarray(r_m, dtype=float).reshape(3)
        v = np.asarray(v_m_s, dtype=float).reshape(3)
        p = np.array([q.apriori for q in self.parameters], dtype=float)
        return np.concatenate([r, v, p])

    def a_priori_covariance(self, position_sigma_m: float, velocity_sigma_m_s: float) -> np.ndarray:
        """Diagonal a-priori covariance from the kinematic sigmas and the parameters' sigmas.

        Parameters
        ----------
        position_sigma_m : float
            Sigma of each position component [m], > 0.
        velocity_sigma_m_s : float
            Sigma of each velocity component [m/s], > 0.

        Returns
        -------
        ndarray (n, n)
            diag(sigma^2) in state order [unit^2].
        """
        for label, s in (
            ("position_sigma_m", position_sigma_m),
            ("velocity_sigma_m_s", velocity_sigma_m_s),
        ):
            if not (math.isfinite(s) and s > 0.0):
                raise ValueError(f"a_priori_covariance: {label} must be finite and > 0, got {s}")
        sigma = [position_sigma_m] * 3 + [velocity_sigma_m_s] * 3
        sigma += [p.sigma for p in self.parameters]
        return np.diag(np.square(np.asarray(sigma, dtype=float)))
