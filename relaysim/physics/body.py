"""Homogeneous triaxial ellipsoid bodies and the catalogue of the seed papers' bodies.

Body frame: origin at the centre of mass, x, y, z along the semi-axes a >= b >= c,
spin about +z (the axis of largest moment of inertia) at omega = 2 pi / spin period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .constants import G_M3_KG_S2
from .registry import lookup


@dataclass(frozen=True)
class Ellipsoid:
    """A uniformly rotating homogeneous triaxial ellipsoid.

    Attributes are SI: semi-axes [m] with a >= b >= c > 0, density [kg/m^3], spin period [s].

    Parameters
    ----------
    name : str
        The body's name (the catalogue key for a catalogue body).
    a_m : float
        Largest semi-axis, along body x [m].
    b_m : float
        Intermediate semi-axis, along body y [m].
    c_m : float
        Smallest semi-axis, along body z (the spin axis) [m].
    density_kg_m3 : float
        Uniform bulk density [kg/m^3].
    spin_period_s : float
        Rotation period about +z [s].

    Raises
    ------
    ValueError
        If not a >= b >= c > 0, or the density or spin period is not > 0.
    """

    name: str
    a_m: float
    b_m: float
    c_m: float
    density_kg_m3: float
    spin_period_s: float

    def __post_init__(self) -> None:
        if not (self.a_m >= self.b_m >= self.c_m > 0.0):
            raise ValueError(
                f"semi-axes must satisfy a >= b >= c > 0, got {self.a_m}, {self.b_m}, {self.c_m} m"
            )
        if not self.density_kg_m3 > 0.0:
            raise ValueError(f"density must be > 0, got {self.density_kg_m3} kg/m^3")
        if not self.spin_period_s > 0.0:
            raise ValueError(f"spin period must be > 0, got {self.spin_period_s} s")

    @property
    def semi_axes_m(self) -> np.ndarray:
        """Semi-axes (a, b, c), shape (3,) [m]."""
        return np.array([self.a_m, self.b_m, self.c_m])

    @property
    def volume_m3(self) -> float:
        """Volume (4/3) pi a b c [m^3]."""
        return 4.0 / 3.0 * math.pi * self.a_m * self.b_m * self.c_m

    @property
    def mass_kg(self) -> float:
        """Mass density * volume [kg]."""
        return self.density_kg_m3 * self.volume_m3

    @property
    def mu_m3_s2(self) -> float:
        """Gravitational parameter mu = G rho (4/3) pi a b c [m^3/s^2]."""
        return G_M3_KG_S2 * self.mass_kg

    @property
    def omega_rad_s(self) -> float:
        """Spin rate 2 pi / spin period [rad/s]."""
        return 2.0 * math.pi / self.spin_period_s

    @property
    def c20r2_m2(self) -> float:
        """C20 R0^2 of a homogeneous ellipsoid, (2c^2 - a^2 - b^2)/10 [m^2]."""
        return (2.0 * self.c_m**2 - self.a_m**2 - self.b_m**2) / 10.0

    @property
    def c22r2_m2(self) -> float:
        """C22 R0^2 of a homogeneous ellipsoid, (a^2 - b^2)/20 [m^2]."""
        return (self.a_m**2 - self.b_m**2) / 20.0

    def shape_function(self, r_m: np.ndarray) -> np.ndarray:
        """x^2/a^2 + y^2/b^2 + z^2/c^2 - 1 for positions r_m (N, 3) or (3,) [m], body frame.

        Negative inside the body, zero on the surface, positive outside.

        Parameters
        ----------
        r_m : array_like (N, 3) or (3,)
            Positions [m], body frame.

        Returns
        -------
        ndarray (N,) or float
            The shape function (dimensionless), one per position.
        """
        r = np.asarray(r_m, dtype=float)
        return np.sum((r / self.semi_axes_m) ** 2, axis=-1) - 1.0

    def altitude_approx_m(self, r_m: np.ndarray) -> np.ndarray:
        """Height above the surface along the radial direction, (N,) or scalar [m].

        The radial altitude |r| - R(direction), where R is the ellipsoid radius in the
        direction of r. Exact on the axes; it is the quantity the seed papers call
        "distance to surface" when measured from the centre outward.

        Parameters
        ----------
        r_m : array_like (N, 3) or (3,)
            Positions [m], body frame (not the origin: the direction is undefined there).

        Returns
        -------
        ndarray (N,) or float
            Radial altitude [m]; negative inside the body.
        """
        r = np.asarray(r_m, dtype=float)
        rn = np.linalg.norm(r, axis=-1)
        s = np.sqrt(np.sum((r / self.semi_axes_m) ** 2, axis=-1))
        return rn - rn / s

    def with_overrides(self, **changes: float | str) -> Ellipsoid:
        """A copy with some fields replaced (validated again).

        Parameters
        ----------
        **changes : float or str
            Field name -> new value (``name``, ``a_m``, ``b_m``, ``c_m``, ``density_kg_m3``,
            ``spin_period_s``; SI units as the fields).

        Returns
        -------
        Ellipsoid
            The new body.

        Raises
        ------
        TypeError
            For a keyword that is not a field.
        ValueError
            If the changed body fails the field checks.
        """
        fields = {
            "name": self.name,
            "a_m": self.a_m,
            "b_m": self.b_m,
            "c_m": self.c_m,
            "density_kg_m3": self.density_kg_m3,
            "spin_period_s": self.spin_period_s,
        }
        fields.update(changes)
        return Ellipsoid(**fields)  # type: ignore[arg-type]


def _body(name: str, a_km: float, b_km: float, c_km: float, rho_g_cm3: float, p_h: float):
    return Ellipsoid(name, a_km * 1e3, b_km * 1e3, c_km * 1e3, rho_g_cm3 * 1e3, p_h * 3600.0)


CATALOGUE: dict[str, Ellipsoid] = {
    # Seed 003 (Nelson et al., "Analysis of communication rates ...") Table 1.
    "vesta": _body("vesta", 265.0, 250.0, 220.0, 3.5, 5.3),
    "eros": _body("eros", 20.0, 7.0, 7.0, 3.2, 5.27),
    "gaspra": _body("gaspra", 9.5, 6.0, 5.5, 3.5, 7.0),
    "tempel2": _body("tempel2", 8.0, 4.25, 4.25, 1.0, 8.9),
    "ida": _body("ida", 28.0, 12.0, 10.5, 3.5, 4.63),
    # Seed 001 Table 1: mean radius 165 m, density 1400 kg/m^3 (a sphere). The seed gives
    # no spin period; 15.16 h is the published lightcurve period of 4660 Nereus, an
    # assumption of this catalogue, not of the seed.
    "nereus": _body("nereus", 0.165, 0.165, 0.165, 1.4, 15.16),
}
"""Bodies of the seed papers, keyed by the name a scenario uses in ``body.catalogue``."""


def catalogue_body(name: str) -> Ellipsoid:
    """The catalogue body called ``name``; an unknown name lists the valid ones.

    Parameters
    ----------
    name : str
        A key of :data:`CATALOGUE` ("vesta", "eros", "gaspra", "tempel2", "ida", "nereus").

    Returns
    -------
    Ellipsoid
        The body.

    Raises
    ------
    UnknownNameError
        If ``name`` is not in the catalogue; the message lists the valid names.
    """
    return lookup(CATALOGUE, name, "body")


__all__ = ["Ellipsoid", "CATALOGUE", "catalogue_body"]
