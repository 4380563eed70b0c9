"""DSN geometry: the three complexes on the rotating Earth, Earth from the body, light time.

In the run's inertial frame (J2000 ecliptic axes, body-centred):

- Stations: the 70 m antennas of the three complexes (:data:`DSN_SITES`), geodetic on
  WGS84 (``erfa.gd2gc``), turned by the Earth rotation angle (``erfa.era00``, UT1 taken
  as TDB plus ``ut1_minus_tdb_s``, default 0) and the J2000 obliquity. Precession,
  nutation and polar motion are ignored (precession alone moves the pole ~0.3 deg in 23
  years since J2000; truth and filter share the model).
- Earth's centre relative to the body: erfa.epv00 plus the body's Keplerian heliocentric
  orbit, as :func:`relaysim.physics.sun.earth_from_body_m` (to < 3 m, that function's
  one-part Julian date resolving ~5e-5 s), read through a smooth interpolant
  (:meth:`DsnGeometry.earth_m`). ``earth_m=`` replaces it by any function of t.
- Light time (:meth:`DsnGeometry.leg`): with the spacecraft at r at its epoch t, the
  uplink left the station at t - tau_up and the downlink arrives at t + tau_down, each
  solved by the fixed point |r - R(t -/+ tau)| = c tau (contraction |V|/c ~ 1e-4) to
  1e-12 s. Epochs are passed as a base t_s plus small offsets, never summed into one
  double (at t ~ 1e7 s a double resolves 2e-9 s, 6e-5 m of Earth's motion).
- Partials of c tau with respect to r, exact in the light time:
  u / (1 - u.V / c) for the uplink, u / (1 + u.V / c) for the downlink, u the unit
  vector station -> spacecraft and V the station's velocity.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..physics.constants import C_M_S
from ..physics.registry import lookup
from ..physics.sun import AU_M, SunEphemeris, equatorial_to_ecliptic
from ..physics.trajectory import rotate_z


@dataclass(frozen=True)
class DsnSite:
    """A station on WGS84: name, geodetic latitude and longitude [deg], height [m].

    Parameters
    ----------
    antenna : str
        Antenna name ("DSS-14").
    lat_deg : float
        Geodetic latitude [deg].
    lon_deg : float
        East longitude [deg].
    height_m : float
        Height above the ellipsoid [m].
    """

    antenna: str
    lat_deg: float
    lon_deg: float
    height_m: float


DSN_SITES = {
    "goldstone": DsnSite("DSS-14", 35.4259006, -116.8895380, 1001.330),
    "canberra": DsnSite("DSS-43", -35.4024234, 148.9812670, 688.814),
    "madrid": DsnSite("DSS-63", 40.4312098, -4.2480085, 864.817),
}
"""The three complexes' 70 m antennas. Geodetic (WGS84) from ``erfa.gc2gd`` of the ITRF2005
(epoch 2003.0) coordinates of DSS-14 and DSS-43 in JPL's "DSN station coordinates"
(iau-comm4.jpl.nasa.gov/plan-eph-data/stations27oct2008.html) and of DSS-63 in Kim et al.,
JASS 40(2), 79, Table 1 (+4849092.518, -360180.348, +4115109.251 m); ~1 m."""

EARTH_NODE_S = 3600.0
"""Node spacing of the Earth interpolant [s] (cubic Hermite error ~ H^4/384 |d4E/dt4|, ~0.2 mm)."""

ERA_RATE_RAD_S = 2.0 * math.pi * 1.00273781191135448 / 86400.0
"""Rate of the Earth rotation angle [rad/s of UT1] (IERS 2003)."""


@dataclass(frozen=True)
class Leg:
    """One light-time leg between a station and the spacecraft at its epoch t, k states.

    Parameters
    ----------
    tau_s : ndarray (k,)
        Light time [s].
    offset_s : ndarray (k,)
        The station's epoch minus t_s [s].
    station_m : ndarray (k, 3)
        The station at t - tau (uplink) or t + tau (downlink) [m], inertial.
    u : ndarray (k, 3)
        Unit vector station -> spacecraft.
    residual_s : float
        Largest | |r - R| / c - tau | after the last iteration [s].
    """

    tau_s: np.ndarray
    offset_s: np.ndarray
    station_m: np.ndarray
    u: np.ndarray
    residual_s: float


class DsnGeometry:
    """Stations on the rotating Earth relative to the body, inertial frame; light-time legs.

    Parameters
    ----------
    epoch_jd_tdb : float
        Julian date (TDB) of t = 0.
    ephemeris : SunEphemeris, optional
        The body's heliocentric Keplerian orbit (for Earth's position).
    earth_m : callable, optional
        Earth's centre relative to the body's, t_s (T,) -> (T, 3) [m], inertial, instead
        of ``ephemeris``.
    ut1_minus_tdb_s : float, default 0.0
        UT1 - TDB [s] for the rotation angle (about -69 s in 2023; 0: ignored).
    """

    def __init__(
        self,
        epoch_jd_tdb: float,
        ephemeris: SunEphemeris | None = None,
        earth_m: Callable[[np.ndarray], np.ndarray] | None = None,
        ut1_minus_tdb_s: float = 0.0,
    ):
        if (ephemeris is None) == (earth_m is None):
            raise ValueError("DsnGeometry: give exactly one of ephemeris, earth_m")
        if ephemeris is not None and ephemeris.fixed_m is not None:
            raise ValueError("DsnGeometry needs the body's heliocentric orbit, not a fixed Sun")
        self.epoch_jd_tdb = float(epoch_jd_tdb)
        self.ephemeris = ephemeris
        self._earth_fn = earth_m
        self.ut1_minus_tdb_s = float(ut1_minus_tdb_s)
        self._itrs = {}
        self._node_cache = {}

    def earth_m(self, t_s, dt_s=0.0) -> np.ndarray:
        """Earth's centre relative to the body's at t_s + dt_s (T,): (T, 3) [m], inertial.

        From the ephemeris: a cubic Hermite interpolant of epv00's position and velocity
        (minus the body's) on nodes every :data:`EARTH_NODE_S` from the epoch. epv00 read
        at an arbitrary date resolves ~1e-7 s (its centuries since J2000), a 3 mm jitter
        in Earth's position that would put ~7e-5 m/s of noise on a 60 s Doppler; the
        interpolant is smooth and within ~1 mm of epv00.

        Parameters
        ----------
        t_s : float or ndarray (T,)
            Times [s] from the epoch.
        dt_s : float or ndarray (T,), default 0.0
            Small offsets [s] added to t_s (kept apart for precision).

        Returns
        -------
        ndarray (T, 3)
            Position [m].
        """
        return self._earth(t_s, dt_s, derivative=False)

    def earth_velocity_m_s(self, t_s, dt_s=0.0) -> np.ndarray:
        """Earth's velocity relative to the body at t_s + dt_s (T, 3) [m/s], inertial.

        The interpolant's derivative (a central difference over +/- 10 s for ``earth_m``).

        Parameters
        ----------
        t_s : float or ndarray (T,)
            Times [s] from the epoch.
        dt_s : float or ndarray (T,), default 0.0
            Offsets [s] added to t_s.

        Returns
        -------
        ndarray (T, 3)
            Velocity [m/s].
        """
        return self._earth(t_s, dt_s, derivative=True)

    def _earth(self, t_s, dt_s, derivative):
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        dt = np.broadcast_to(np.asarray(dt_s, dtype=float), t.shape)
        if self._earth_fn is not None:
            fn = self._earth_fn
            if derivative:
                return (np.asarray(fn(t + (dt + 10.0))) - np.asarray(fn(t + (dt - 10.0)))) / 20.0
            return np.asarray(fn(t + dt), dtype=float).reshape(len(t), 3)
        h = EARTH_NODE_S
        k = np.floor((t + dt) / h)
        s = ((t - k * h) + dt) / h
        p0, v0 = self._nodes(k)
        p1, v1 = self._nodes(k + 1.0)
        s2, s3 = s * s, s * s * s
        if derivative:
            w = [(6 * s2 - 6 * s) / h, 3 * s2 - 4 * s + 1, (6 * s - 6 * s2) / h, 3 * s2 - 2 * s]
        else:
            w = [2 * s3 - 3 * s2 + 1, h * (s3 - 2 * s2 + s), 3 * s2 - 2 * s3, h * (s3 - s2)]
        return sum(wi[:, None] * q for wi, q in zip(w, (p0, v0, p1, v1), strict=True))

    def _nodes(self, k: np.ndarray):
        """Earth - body position (T, 3) [m] and velocity (T, 3) [m/s] at nodes k (T,)."""
        import erfa

        missing = sorted(set(k.tolist()) - set(self._node_cache))
        if missing:
            tn = np.asarray(missing) * EARTH_NODE_S
            pvh, _ = erfa.epv00(np.full(tn.shape, self.epoch_jd_tdb), tn / 86400.0)
            p = equatorial_to_ecliptic(np.asarray(pvh["p"]) * AU_M)
            v = equatorial_to_ecliptic(np.asarray(pvh["v"]) * (AU_M / 86400.0))
            p = p + self.ephemeris.position_m(tn)
            eph = self.ephemeris
            v = v + (eph.position_m(tn + 60.0) - eph.position_m(tn - 60.0)) / 120.0
            for j, key in enumerate(missing):
                self._node_cache[key] = (p[j], v[j])
        pos = np.array([self._node_cache[key][0] for key in k.tolist()])
        vel = np.array([self._node_cache[key][1] for key in k.tolist()])
        return pos, vel

    def _site_itrs(self, station: str):
        if station not in self._itrs:
            import erfa

            s = lookup(DSN_SITES, station, "DSN station")
            lat, lon = math.radians(s.lat_deg), math.radians(s.lon_deg)
            xyz = np.asarray(erfa.gd2gc(1, lon, lat, s.height_m), dtype=float)
            up = np.array(
                [math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)]
            )
            self._itrs[station] = (xyz, up)
        return self._itrs[station]

    def _turn(self, v_itrs: np.ndarray, t: np.ndarray, dt=0.0) -> np.ndarray:
        import erfa

        era = erfa.era00(self.epoch_jd_tdb, (t + self.ut1_minus_tdb_s) / 86400.0)
        era = era + ERA_RATE_RAD_S * np.asarray(dt)  # the angle is linear in UT1
        return equatorial_to_ecliptic(rotate_z(np.broadcast_to(v_itrs, t.shape + (3,)), era))

    def station_m(self, t_s, station: str, dt_s=0.0) -> np.ndarray:
        """The station relative to the body's centre at t_s + dt_s (T,): (T, 3) [m], inertial.

        Parameters
        ----------
        t_s : ndarray (T,)
            Times [s].
        station : str
            A key of :data:`DSN_SITES`.
        dt_s : float or ndarray (T,), default 0.0
            Offsets [s] added to t_s.

        Returns
        -------
        ndarray (T, 3)
            Position [m].
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        return self.earth_m(t, dt_s) + self._turn(self._site_itrs(station)[0], t, dt_s)

    def station_velocity_m_s(self, t_s, station: str, dt_s=0.0) -> np.ndarray:
        """The station's velocity relative to the body at t_s + dt_s (T, 3) [m/s], inertial.

        Parameters
        ----------
        t_s : ndarray (T,)
            Times [s].
        station : str
            A key of :data:`DSN_SITES`.
        dt_s : float or ndarray (T,), default 0.0
            Offsets [s] added to t_s.

        Returns
        -------
        ndarray (T, 3)
            Velocity [m/s].
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        xyz = self._site_itrs(station)[0]
        spin = ERA_RATE_RAD_S * np.array([-xyz[1], xyz[0], 0.0])  # w x r in ITRS
        return self.earth_velocity_m_s(t, dt_s) + self._turn(spin, t, dt_s)

    def elevation_rad(self, t_s, station: str, r_i: np.ndarray) -> np.ndarray:
        """Geometric elevation of spacecraft r_i (T, 3) seen from the station at t_s (T,).

        Parameters
        ----------
        t_s : ndarray (T,)
            Times [s].
        station : str
            A key of :data:`DSN_SITES`.
        r_i : ndarray (T, 3)
            Spacecraft positions [m], inertial.

        Returns
        -------
        ndarray (T,)
            Elevation above the geodetic horizon [rad].
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        d = np.atleast_2d(r_i) - self.station_m(t, station)
        up = self._turn(self._site_itrs(station)[1], t)
        return np.arcsin(np.sum(up * d, axis=1) / np.linalg.norm(d, axis=1))

    def leg(self, t_s: float, r_i: np.ndarray, station: str, direction: int, dt_s=0.0) -> Leg:
        """Solve |r(t) - R(t + direction tau)| = c tau for k spacecraft positions at t.

        The spacecraft epoch is t = t_s + dt_s (an offset kept apart for precision).

        Parameters
        ----------
        t_s : float
            The spacecraft epoch [s].
        r_i : ndarray (k, 3)
            Spacecraft positions [m], inertial.
        station : str
            A key of :data:`DSN_SITES`.
        direction : int
            -1 for the uplink (station transmits at t - tau), +1 for the downlink.
        dt_s : float, default 0.0
            Offset of the spacecraft epoch from t_s [s].

        Returns
        -------
        Leg
            Light times, station positions, lines of sight, residual.
        """
        r = np.atleast_2d(r_i)
        t = np.full(len(r), float(t_s))
        tau = np.linalg.norm(r - self.station_m(t, station, dt_s), axis=1) / C_M_S
        for _ in range(10):
            big_r = self.station_m(t, station, dt_s + direction * tau)
            new = np.linalg.norm(r - big_r, axis=1) / C_M_S
            step = float(np.max(np.abs(new - tau)))
            tau = new
            if step <= 1e-12:
                break
        big_r = self.station_m(t, station, dt_s + direction * tau)
        d = r - big_r
        dist = np.linalg.norm(d, axis=1)
        res = float(np.max(np.abs(dist / C_M_S - tau)))
        return Leg(tau, dt_s + direction * tau, big_r, d / dist[:, None], res)

    def leg_gradient(self, t_s: float, leg: Leg, station: str, direction: int) -> np.ndarray:
        """d(c tau)/dr (k, 3) of a solved leg, exact in the light time.

        For the uplink (direction -1) u / (1 - u.V/c); for the downlink u / (1 + u.V/c).

        Parameters
        ----------
        t_s : float
            The spacecraft epoch [s].
        leg : Leg
            The solved leg.
        station : str
            A key of :data:`DSN_SITES`.
        direction : int
            -1 uplink, +1 downlink.

        Returns
        -------
        ndarray (k, 3)
            The gradient [m/m].
        """
        big_v = self.station_velocity_m_s(
            np.full(len(leg.tau_s), float(t_s)), station, leg.offset_s
        )
        factor = 1.0 + direction * np.sum(leg.u * big_v, axis=1) / C_M_S
        return leg.u / factor[:, None]


__all__ = [
    "DSN_SITES",
    "EARTH_NODE_S",
    "ERA_RATE_RAD_S",
    "DsnGeometry",
    "DsnSite",
    "Leg",
]
