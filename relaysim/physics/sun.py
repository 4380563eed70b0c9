"""The Sun as force models: its tidal third-body pull and solar radiation pressure.

Both take the Sun's position s(t) relative to the asteroid's centre, in the frame of
integration (:class:`SunEphemeris`): from the asteroid's heliocentric Keplerian orbit
(elements as scenario keys), or a fixed distance and direction (seed 002: 218.155e6
km); in the body-fixed rotating frame the direction turns at -omega
(:meth:`SunEphemeris.in_rotating_frame`).

- Third body, tidal form (the asteroid falls towards the Sun too), design's formula:
  a = -mu_sun [(r - s)/|r - s|^3 + s/|s|^3] (0 at the asteroid's centre).
  Its one parameter is a scale of mu_sun ("sun_scale").
- Cannonball radiation pressure: a = Cr (A/m) P_1 (AU/d)^2 u, u the unit vector from the
  Sun to the spacecraft, d its distance from the Sun, P_1 = Phi_1/c with Phi_1 = 1361
  W/m^2 at 1 AU (4.54e-6 N/m^2; seed 002's 2.073e-7 N/m^2 at Eros is a factor 10 low:
  622 W/m^2 / c = 2.07e-6 N/m^2, design.md). Its parameter is Cr ("srp_scale"), with an
  optional cylindrical shadow of the body (radius ``shadow_radius_m``).

:func:`sphere_of_influence_m` gives Laplace's radius d (mu / mu_sun)^(2/5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .constants import C_M_S

MU_SUN_M3_S2 = 1.32712440018e20
"""GM of the Sun [m^3/s^2] (IAU 2015 nominal)."""

AU_M = 149_597_870_700.0
"""The astronomical unit [m] (IAU 2012)."""

SOLAR_FLUX_1AU_W_M2 = 1361.0
"""Total solar irradiance at 1 AU [W/m^2] (IAU 2015 nominal)."""

P1_N_M2 = SOLAR_FLUX_1AU_W_M2 / C_M_S
"""Radiation pressure on a black surface at 1 AU [N/m^2] (4.54e-6)."""


def sphere_of_influence_m(
    distance_m: float, mu_m3_s2: float, mu_sun_m3_s2: float = MU_SUN_M3_S2
) -> float:
    """Laplace's sphere of influence d (mu / mu_sun)^(2/5) [m].

    Parameters
    ----------
    distance_m : float
        The body's distance from the Sun [m].
    mu_m3_s2 : float
        The body's GM [m^3/s^2].
    mu_sun_m3_s2 : float, default MU_SUN_M3_S2
        The Sun's GM [m^3/s^2].

    Returns
    -------
    float
        The radius [m].
    """
    return distance_m * (mu_m3_s2 / mu_sun_m3_s2) ** 0.4


def _kepler_e(mean_anomaly: np.ndarray, e: float) -> np.ndarray:
    """Eccentric anomaly from the mean anomaly (Newton, to 1e-15), elliptic orbits."""
    m = np.mod(mean_anomaly, 2.0 * np.pi)
    big_e = np.where(e < 0.8, m, np.pi)
    for _ in range(50):
        f = big_e - e * np.sin(big_e) - m
        step = f / (1.0 - e * np.cos(big_e))
        big_e = big_e - step
        if np.all(np.abs(step) < 1e-15):
            break
    return big_e


@dataclass(frozen=True)
class SunEphemeris:
    """The Sun's position relative to the asteroid, inertial frame (the body frame at t = 0).

    Either the asteroid's heliocentric Keplerian orbit (a_m, e, i, raan, argp, m0 at
    t = 0, in the ecliptic frame, which is taken as the inertial frame of the run) or,
    with ``e`` None, a fixed position ``fixed_m`` (3,).

    Parameters
    ----------
    a_m : float
        Semi-major axis of the asteroid's heliocentric orbit [m] (or the fixed distance
        when ``fixed_m`` is given).
    e, i_rad, raan_rad, argp_rad, m0_rad : float
        Eccentricity (< 1), inclination, ascending node, argument of perihelion and mean
        anomaly at t = 0 [rad].
    mu_sun_m3_s2 : float, default MU_SUN_M3_S2
        The Sun's GM [m^3/s^2].
    fixed_m : tuple of float, optional
        A fixed Sun position (3,) [m] relative to the asteroid (inertial frame).
    """

    a_m: float
    e: float = 0.0
    i_rad: float = 0.0
    raan_rad: float = 0.0
    argp_rad: float = 0.0
    m0_rad: float = 0.0
    mu_sun_m3_s2: float = MU_SUN_M3_S2
    fixed_m: tuple | None = None

    @classmethod
    def fixed(cls, distance_m: float, direction=(1.0, 0.0, 0.0)) -> SunEphemeris:
        """The Sun at a fixed distance [m] along ``direction`` (inertial frame).

        Parameters
        ----------
        distance_m : float
            Distance [m], > 0.
        direction : sequence of float, default (1, 0, 0)
            Direction (normalised here).

        Returns
        -------
        SunEphemeris
            The fixed ephemeris.
        """
        u = np.asarray(direction, dtype=float)
        u = u / np.linalg.norm(u)
        return cls(a_m=float(distance_m), fixed_m=tuple(float(x) for x in distance_m * u))

    def position_m(self, t_s) -> np.ndarray:
        """The Sun relative to the asteroid at t_s (scalar or (T,)) [s]: (3,) or (T, 3) [m].

        Parameters
        ----------
        t_s : float or ndarray (T,)
            Times [s] from the run's start.

        Returns
        -------
        ndarray (3,) or (T, 3)
            Inertial-frame position [m].
        """
        t = np.asarray(t_s, dtype=float)
        if self.fixed_m is not None:
            return np.broadcast_to(np.asarray(self.fixed_m), t.shape + (3,)).copy()
        n = math.sqrt(self.mu_sun_m3_s2 / self.a_m**3)
        big_e = _kepler_e(self.m0_rad + n * t, self.e)
        x = self.a_m * (np.cos(big_e) - self.e)
        y = self.a_m * math.sqrt(1.0 - self.e**2) * np.sin(big_e)
        co, so = math.cos(self.raan_rad), math.sin(self.raan_rad)
        cw, sw = math.cos(self.argp_rad), math.sin(self.argp_rad)
        ci, si = math.cos(self.i_rad), math.sin(self.i_rad)
        p = np.array([co * cw - so * sw * ci, so * cw + co * sw * ci, sw * si])
        q = np.array([-co * sw - so * cw * ci, -so * sw + co * cw * ci, cw * si])
        helio = x[..., None] * p + y[..., None] * q  # the asteroid seen from the Sun
        return -helio

    def in_rotating_frame(self, t_s, omega_rad_s: float) -> np.ndarray:
        """The Sun's position in the body frame rotating at omega about z: (3,) or (T, 3).

        Parameters
        ----------
        t_s : float or ndarray (T,)
            Times [s].
        omega_rad_s : float
            The body's spin rate [rad/s].

        Returns
        -------
        ndarray (3,) or (T, 3)
            Body-frame position [m] (the inertial one turned by -omega t).
        """
        s = self.position_m(t_s)
        th = -omega_rad_s * np.asarray(t_s, dtype=float)
        c, sn = np.cos(th), np.sin(th)
        out = np.empty_like(s)
        out[..., 0] = c * s[..., 0] - sn * s[..., 1]
        out[..., 1] = sn * s[..., 0] + c * s[..., 1]
        out[..., 2] = s[..., 2]
        return out


OBLIQUITY_J2000_RAD = math.radians(84381.406 / 3600.0)
"""Obliquity of the ecliptic at J2000 (IAU 2006) [rad]: ICRS equator -> J2000 ecliptic."""

JD_J2000 = 2451545.0
"""Julian date of J2000.0 (TDB)."""


def equatorial_to_ecliptic(p: np.ndarray) -> np.ndarray:
    """J2000 equatorial vectors (..., 3) -> J2000 ecliptic axes (the obliquity about x).

    Parameters
    ----------
    p : ndarray (..., 3)
        Vectors in equatorial axes (any unit).

    Returns
    -------
    ndarray (..., 3)
        The same vectors in ecliptic axes.
    """
    c, s = math.cos(OBLIQUITY_J2000_RAD), math.sin(OBLIQUITY_J2000_RAD)
    out = np.empty_like(p)
    out[..., 0] = p[..., 0]
    out[..., 1] = c * p[..., 1] + s * p[..., 2]
    out[..., 2] = -s * p[..., 1] + c * p[..., 2]
    return out


def earth_heliocentric_ecliptic_m(jd_tdb, day_fraction=0.0) -> np.ndarray:
    """Earth's heliocentric position in the J2000 ecliptic frame [m], from erfa.epv00.

    The date is given in two parts (as erfa takes it), so that seconds after an epoch keep
    their precision: one float Julian date resolves only ~40 us, 1.2 m of Earth's motion.

    Parameters
    ----------
    jd_tdb : float or ndarray (T,)
        Julian dates (TDB), or their first part.
    day_fraction : float or ndarray (T,), default 0
        The second part [days], added to ``jd_tdb``.

    Returns
    -------
    ndarray (3,) or (T, 3)
        Position [m] (epv00's ICRS-aligned vector turned by the J2000 obliquity).
    """
    import erfa

    jd, frac = np.broadcast_arrays(np.asarray(jd_tdb, float), np.asarray(day_fraction, float))
    pvh, _ = erfa.epv00(jd, frac)
    return equatorial_to_ecliptic(np.asarray(pvh["p"]) * AU_M)  # p [AU], v [AU/d]


def earth_from_body_m(t_s, ephemeris: SunEphemeris, epoch_jd_tdb: float) -> np.ndarray:
    """Earth relative to the body at t_s [s] after epoch_jd_tdb, the run's inertial frame.

    The body's Keplerian heliocentric elements (``ephemeris``) are taken in the J2000
    ecliptic frame; Earth's position comes from erfa.epv00 (for DSN geometry). Earth -
    body = Earth's heliocentric position + the Sun's position relative to the body.

    Parameters
    ----------
    t_s : float or ndarray (T,)
        Times [s] from the epoch.
    ephemeris : SunEphemeris
        The body's heliocentric orbit (not a fixed Sun: Earth needs the orbit).
    epoch_jd_tdb : float
        Julian date (TDB) of t = 0.

    Returns
    -------
    ndarray (3,) or (T, 3)
        Position [m].

    Raises
    ------
    ValueError
        For a fixed-Sun ephemeris.
    """
    if ephemeris.fixed_m is not None:
        raise ValueError("Earth's position needs the body's heliocentric orbit, not a fixed Sun")
    t = np.asarray(t_s, dtype=float)
    return earth_heliocentric_ecliptic_m(epoch_jd_tdb, t / 86400.0) + ephemeris.position_m(t)


def _inverse_square_jacobian(d: np.ndarray, k) -> np.ndarray:
    """d/dr of k d / |d|^3 with d = r - s: k (I - 3 u uᵀ) / |d|^3, (N, 3, 3).

    Both of the Sun's forces have this form (k = -mu_sun, or the SRP constant)."""
    dn = np.linalg.norm(d, axis=1)
    u = d / dn[:, None]
    scale = np.asarray(k, dtype=float) / dn**3
    return scale[:, None, None] * (np.eye(3)[None] - 3.0 * u[:, :, None] * u[:, None, :])


class _SunForce:
    """Common part: the Sun's position in the frame of integration at t."""

    time_dependent = True

    def __init__(self, ephemeris: SunEphemeris, omega_rad_s: float = 0.0):
        self.ephemeris = ephemeris
        self.omega_rad_s = float(omega_rad_s)  # 0: inertial frame of integration

    def sun_m(self, t_s: float) -> np.ndarray:
        """The Sun's position (3,) [m] in the frame of integration at t_s [s].

        Parameters
        ----------
        t_s : float
            Time [s].

        Returns
        -------
        ndarray (3,)
            Position [m].
        """
        if self.omega_rad_s == 0.0:
            return self.ephemeris.position_m(t_s)
        return self.ephemeris.in_rotating_frame(t_s, self.omega_rad_s)

    def sun_xyz(self, t_s: float) -> tuple[float, float, float]:
        """:meth:`sun_m` as floats (the integrator's one-point path).

        Parameters
        ----------
        t_s : float
            Time [s].

        Returns
        -------
        tuple of float
            (sx, sy, sz) [m].
        """
        eph = self.ephemeris
        if eph.fixed_m is not None:
            sx, sy, sz = eph.fixed_m
        else:
            sx, sy, sz = (float(v) for v in eph.position_m(t_s))
        if self.omega_rad_s == 0.0:
            return sx, sy, sz
        th = -self.omega_rad_s * t_s
        c, sn = math.cos(th), math.sin(th)
        return c * sx - sn * sy, sn * sx + c * sy, sz

    def _check(self, names):
        unknown = sorted(set(names) - set(self.parameters))
        if unknown:
            raise ValueError(
                f"force model {self.name!r} has no parameter {', '.join(unknown)}; "
                f"valid: {', '.join(self.parameters)}"
            )


def _battin_f(q):
    """(1 + q)^(3/2) - 1 without the cancellation (Battin 1987, eq. 8.60), floats or arrays."""
    return q * (3.0 + q * (3.0 + q)) / (1.0 + (1.0 + q) ** 1.5)


class SunThirdBody(_SunForce):
    """The Sun's tidal pull: a = -k mu_sun [(r - s)/|r - s|^3 + s/|s|^3], k = 1 (``sun_scale``).

    Evaluated as -k mu_sun (r + F(q) s) / |r - s|^3 with q = (r.r - 2 r.s) / s.s and
    F(q) = (1 + q)^(3/2) - 1 = |r - s|^3 / |s|^3 - 1 (Battin's form): the bracket is a
    difference of two terms 10^7 times larger than itself near an asteroid, whose direct
    evaluation keeps only ~8 digits (noise that forced the sensitivity to sun_scale into
    tiny steps); this form keeps all of them.

    Parameters
    ----------
    ephemeris : SunEphemeris
        The Sun relative to the asteroid.
    omega_rad_s : float, default 0.0
        The spin rate of the frame of integration (0: inertial).
    """

    name = "sun"
    parameters = ("sun_scale",)

    def acceleration_xyz(self, t_s: float, x: float, y: float, z: float) -> tuple:
        """:meth:`acceleration` of one point given as floats [m] (the integrator's path).

        Parameters
        ----------
        t_s : float
            Time [s].
        x, y, z : float
            Position [m], frame of integration.

        Returns
        -------
        tuple of float
            (ax, ay, az) [m/s^2].
        """
        sx, sy, sz = self.sun_xyz(t_s)
        dx, dy, dz = x - sx, y - sy, z - sz
        q = (x * x + y * y + z * z - 2.0 * (x * sx + y * sy + z * sz)) / (
            sx * sx + sy * sy + sz * sz
        )
        f = _battin_f(q)
        k = -self.ephemeris.mu_sun_m3_s2 / math.sqrt(dx * dx + dy * dy + dz * dz) ** 3
        return k * (x + f * sx), k * (y + f * sy), k * (z + f * sz)

    def acceleration(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """Tidal acceleration (N, 3) [m/s^2] of points r_m (N, 3) [m] at t_s [s].

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Positions [m], frame of integration.

        Returns
        -------
        ndarray (N, 3)
            The acceleration.
        """
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        s = self.sun_m(t_s)
        q = (np.sum(r * r, axis=1) - 2.0 * (r @ s)) / (s @ s)
        dn = np.linalg.norm(r - s, axis=1)
        k = -self.ephemeris.mu_sun_m3_s2 / dn**3
        return k[:, None] * (r + _battin_f(q)[:, None] * s)

    def gradient(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """d a / d r = -mu_sun (I - 3 u uᵀ) / |r - s|^3 (N, 3, 3) [1/s^2].

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Positions [m], frame of integration.

        Returns
        -------
        ndarray (N, 3, 3)
            The Jacobian.
        """
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        return _inverse_square_jacobian(r - self.sun_m(t_s), -self.ephemeris.mu_sun_m3_s2)

    def partials(self, t_s: float, r_m: np.ndarray, names: tuple[str, ...]) -> dict:
        """{"sun_scale": a} (N, 3): the acceleration is linear in the scale of mu_sun.

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Positions [m].
        names : tuple of str
            Parameter names (only "sun_scale").

        Returns
        -------
        dict of str to ndarray (N, 3)
            d a / d k [m/s^2].

        Raises
        ------
        ValueError
            For another name.
        """
        self._check(names)
        return {n: self.acceleration(t_s, r_m) for n in names}


class SolarRadiationPressure(_SunForce):
    """Cannonball SRP: a = Cr (A/m) P_1 (AU/d)^2 u, u from the Sun to the spacecraft.

    Parameters
    ----------
    ephemeris : SunEphemeris
        The Sun relative to the asteroid.
    area_m2 : float
        Cross-section A [m^2], > 0.
    mass_kg : float
        Spacecraft mass m [kg], > 0.
    cr : float, default 1.0
        Reflectivity coefficient (the parameter "srp_scale"), >= 0.
    shadow_radius_m : float, optional
        Radius [m] of the body's cylindrical shadow (None: no shadow).
    omega_rad_s : float, default 0.0
        The spin rate of the frame of integration (0: inertial).
    """

    name = "srp"
    parameters = ("srp_scale",)

    def acceleration_xyz(self, t_s: float, x: float, y: float, z: float) -> tuple:
        """:meth:`acceleration` of one point given as floats [m] (the integrator's path).

        Parameters
        ----------
        t_s : float
            Time [s].
        x, y, z : float
            Position [m], frame of integration.

        Returns
        -------
        tuple of float
            (ax, ay, az) [m/s^2] (0 in the shadow).
        """
        sx, sy, sz = self.sun_xyz(t_s)
        if self.shadow_radius_m is not None:
            sn = math.sqrt(sx * sx + sy * sy + sz * sz)
            along = (x * sx + y * sy + z * sz) / sn
            px, py, pz = x - along * sx / sn, y - along * sy / sn, z - along * sz / sn
            if along < 0.0 and math.sqrt(px * px + py * py + pz * pz) < self.shadow_radius_m:
                return 0.0, 0.0, 0.0
        dx, dy, dz = x - sx, y - sy, z - sz
        d3 = math.sqrt(dx * dx + dy * dy + dz * dz) ** 3
        k = self._k / d3
        return k * dx, k * dy, k * dz

    def __init__(self, ephemeris, area_m2, mass_kg, cr=1.0, shadow_radius_m=None, omega_rad_s=0.0):
        super().__init__(ephemeris, omega_rad_s)
        if not (area_m2 > 0 and mass_kg > 0 and cr >= 0):
            raise ValueError(
                f"SRP needs area > 0, mass > 0, Cr >= 0 (got {area_m2}, {mass_kg}, {cr})"
            )
        self.area_m2, self.mass_kg, self.cr = float(area_m2), float(mass_kg), float(cr)
        self._k = self.cr * self.area_m2 / self.mass_kg * P1_N_M2 * AU_M**2  # a = k d / d^3
        self.shadow_radius_m = shadow_radius_m

    def _lit(self, r: np.ndarray, s: np.ndarray) -> np.ndarray:
        """1 where sunlit, 0 in the body's cylindrical shadow (N,)."""
        if self.shadow_radius_m is None:
            return np.ones(len(r))
        u_sun = s / np.linalg.norm(s)
        along = r @ u_sun
        perp = np.linalg.norm(r - along[:, None] * u_sun, axis=1)
        return np.where((along < 0.0) & (perp < self.shadow_radius_m), 0.0, 1.0)

    def acceleration(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """SRP acceleration (N, 3) [m/s^2] of points r_m (N, 3) [m] at t_s [s].

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Positions [m], frame of integration.

        Returns
        -------
        ndarray (N, 3)
            The acceleration (0 in the shadow).
        """
        return self._scaled(t_s, r_m, self._k)

    def _scaled(self, t_s: float, r_m: np.ndarray, k: float) -> np.ndarray:
        """k d / |d|^3 (N, 3) where sunlit, d from the Sun to r_m (N, 3) [m] at t_s."""
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        s = self.sun_m(t_s)
        d = r - s
        dn = np.linalg.norm(d, axis=1)[:, None]
        return (k * self._lit(r, s))[:, None] * d / dn**3 if len(r) else d

    def gradient(self, t_s: float, r_m: np.ndarray) -> np.ndarray:
        """d a / d r = K (I - 3 u uᵀ) / d^3 (N, 3, 3) [1/s^2] (0 in the shadow).

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Positions [m], frame of integration.

        Returns
        -------
        ndarray (N, 3, 3)
            The Jacobian (the shadow's edge is not differentiated).
        """
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        s = self.sun_m(t_s)
        return _inverse_square_jacobian(r - s, self._k * self._lit(r, s))

    def partials(self, t_s: float, r_m: np.ndarray, names: tuple[str, ...]) -> dict:
        """{"srp_scale": a / Cr} (N, 3).

        Parameters
        ----------
        t_s : float
            Time [s].
        r_m : ndarray (N, 3)
            Positions [m].
        names : tuple of str
            Parameter names (only "srp_scale").

        Returns
        -------
        dict of str to ndarray (N, 3)
            d a / d Cr [m/s^2].

        Raises
        ------
        ValueError
            For another name.
        """
        self._check(names)
        unit = 1.0 * self.area_m2 / self.mass_kg * P1_N_M2 * AU_M**2  # _k at Cr = 1
        return {n: self._scaled(t_s, r_m, unit) for n in names}


__all__ = [
    "AU_M",
    "JD_J2000",
    "OBLIQUITY_J2000_RAD",
    "earth_from_body_m",
    "earth_heliocentric_ecliptic_m",
    "equatorial_to_ecliptic",
    "MU_SUN_M3_S2",
    "P1_N_M2",
    "SOLAR_FLUX_1AU_W_M2",
    "SolarRadiationPressure",
    "SunEphemeris",
    "SunThirdBody",
    "sphere_of_influence_m",
]
