"""DSN radiometric measurements: two-way range, two-way Doppler and DDOR.

Geometry, stations and light time are in :mod:`.dsn_geometry`. Measurements are tagged
at the spacecraft epoch t (the state's epoch): the uplink left the station at t - tau_up
and the downlink arrives at t + tau_down (a station-tagged datum maps to t = t_receive -
tau_down). Predict and simulate both solve the light time; the partials include its
terms exactly (:meth:`.DsnGeometry.leg_gradient`).

- :class:`DsnRange`: c (tau_up + tau_down) / 2 (+ a bias state) [m], 50 m (seed 001).
- :class:`DsnDoppler`: the mean two-way range rate over a count time Tc centred on t,
  (rho(t + Tc/2) - rho(t - Tc/2)) / Tc, the spacecraft on its straight line r +/- v Tc/2
  over the count (its acceleration cancels to first order; the jerk leaves ~1e-7 m/s
  at 100 km from Eros), 0.1 mm/s (seed 001).
- :class:`Ddor`: the difference of the one-way downlink ranges to the two stations of
  a baseline, c (tau_a - tau_b) [m]. Reading of seed 001's "DDOR 20 cm": the 1 sigma of
  that range difference after the quasar calibration (0.67 ns of differential delay,
  ~25 nrad across an 8,000 km baseline); clocks and media are not modelled.

Each model's :meth:`visible` applies an elevation mask (geometric, at t) at its stations.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics.constants import C_M_S
from ..physics.registry import lookup
from .dsn_geometry import DSN_SITES, DsnGeometry
from .observable_base import Observable, check_index, state_value


class _DsnObservable(Observable):
    """Common part: the geometry, the stations, the elevation mask and a bias state."""

    def __init__(self, sigma, geometry, stations, frame, omega_rad_s, name, mask_deg, bias_index):
        super().__init__(sigma, frame, omega_rad_s, name)
        if not isinstance(geometry, DsnGeometry):
            raise ValueError(f"{type(self).__name__}: geometry must be a DsnGeometry")
        for s in stations:
            lookup(DSN_SITES, s, "DSN station")
        self.geometry, self.stations = geometry, tuple(stations)
        self.elevation_mask_rad = math.radians(float(mask_deg))
        self.bias_index = check_index(bias_index, "bias_index")

    def visible(self, t_s: float, x: np.ndarray):
        """Whether every station of the measurement sees the spacecraft above the mask.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x : ndarray (n,) or (k, n)
            State(s) in the model's frame.

        Returns
        -------
        bool or ndarray (k,) of bool
            Geometric elevation >= the mask at every station.
        """
        X, single = self._batch(x)
        r_i, _ = self.frames.inertial(float(t_s), X)
        t = np.full(len(X), float(t_s))
        ok = np.ones(len(X), dtype=bool)
        for s in self.stations:
            ok &= self.geometry.elevation_rad(t, s, r_i) >= self.elevation_mask_rad
        return bool(ok[0]) if single else ok

    def _bias(self, X):
        b = state_value(X, self.bias_index)
        return 0.0 if b is None else b[:, 0]

    def _bias_column(self):
        return [] if self.bias_index is None else [(self.bias_index, np.ones((1, 1)))]

    def _two_way(self, t_s, r_i, gradient=False, dt_s=0.0):
        """Two-way range (k,) [m] at t_s + dt_s, and its d/dr (k, 3) when ``gradient``."""
        g, st = self.geometry, self.stations[0]
        up, down = g.leg(t_s, r_i, st, -1, dt_s), g.leg(t_s, r_i, st, +1, dt_s)
        rho = 0.5 * C_M_S * (up.tau_s + down.tau_s)
        if not gradient:
            return rho
        return rho, 0.5 * (g.leg_gradient(t_s, up, st, -1) + g.leg_gradient(t_s, down, st, +1))


class DsnRange(_DsnObservable):
    """Two-way range c (tau_up + tau_down) / 2 (+ bias) [m] from a station, tagged at t.

    Parameters
    ----------
    geometry : DsnGeometry
        Stations and Earth.
    station : str, default "goldstone"
        A key of :data:`DSN_SITES`.
    sigma_m : float, default 50.0
        Noise [m] (seed 001).
    frame : str, default "inertial"
        The state's frame.
    omega_rad_s : float, default 0.0
        The body's spin rate [rad/s].
    bias_index : int, optional
        Index of a range-bias state [m].
    elevation_mask_deg : float, default 10.0
        Elevation mask for :meth:`visible` [deg].
    name : str, default "dsn_range"
        Name in the records.
    """

    dim = 1

    def __init__(
        self,
        geometry,
        station="goldstone",
        sigma_m=50.0,
        frame="inertial",
        omega_rad_s=0.0,
        bias_index=None,
        elevation_mask_deg=10.0,
        name="dsn_range",
    ):
        super().__init__(
            [sigma_m],
            geometry,
            (station,),
            frame,
            omega_rad_s,
            name,
            elevation_mask_deg,
            bias_index,
        )

    def _h(self, t_s, r_i, v_i, X):
        return (self._two_way(t_s, r_i) + self._bias(X))[:, None]

    def _partials(self, t_s, r_i, v_i, x):
        _, grad = self._two_way(t_s, r_i[None, :], gradient=True)
        return grad, np.zeros((1, 3)), self._bias_column()


class DsnDoppler(_DsnObservable):
    """Two-way Doppler as the mean range rate over the count time centred on t [m/s].

    Parameters
    ----------
    geometry : DsnGeometry
        Stations and Earth.
    station : str, default "goldstone"
        A key of :data:`DSN_SITES`.
    count_time_s : float, default 60.0
        Count time Tc [s], > 0.
    sigma_m_s : float, default 1e-4
        Noise [m/s] (seed 001: 0.1 mm/s).
    frame : str, default "inertial"
        The state's frame.
    omega_rad_s : float, default 0.0
        The body's spin rate [rad/s].
    bias_index : int, optional
        Index of a range-rate bias state [m/s].
    elevation_mask_deg : float, default 10.0
        Elevation mask for :meth:`visible` [deg].
    name : str, default "dsn_doppler"
        Name in the records.
    """

    dim = 1

    def __init__(
        self,
        geometry,
        station="goldstone",
        count_time_s=60.0,
        sigma_m_s=1e-4,
        frame="inertial",
        omega_rad_s=0.0,
        bias_index=None,
        elevation_mask_deg=10.0,
        name="dsn_doppler",
    ):
        super().__init__(
            [sigma_m_s],
            geometry,
            (station,),
            frame,
            omega_rad_s,
            name,
            elevation_mask_deg,
            bias_index,
        )
        if not (np.isfinite(count_time_s) and count_time_s > 0.0):
            raise ValueError(f"DsnDoppler: count_time_s must be > 0, got {count_time_s!r}")
        self.count_time_s = float(count_time_s)

    def _h(self, t_s, r_i, v_i, X):
        h = 0.5 * self.count_time_s
        plus = self._two_way(t_s, r_i + h * v_i, dt_s=h)
        minus = self._two_way(t_s, r_i - h * v_i, dt_s=-h)
        return ((plus - minus) / self.count_time_s + self._bias(X))[:, None]

    def _partials(self, t_s, r_i, v_i, x):
        h = 0.5 * self.count_time_s
        _, g_plus = self._two_way(t_s, (r_i + h * v_i)[None, :], True, h)
        _, g_minus = self._two_way(t_s, (r_i - h * v_i)[None, :], True, -h)
        return (g_plus - g_minus) / self.count_time_s, 0.5 * (g_plus + g_minus), self._bias_column()


class Ddor(_DsnObservable):
    """Delta-differential one-way range c (tau_a - tau_b) of a baseline [m], downlinks at t.

    Parameters
    ----------
    geometry : DsnGeometry
        Stations and Earth.
    baseline : tuple of str, default ("goldstone", "madrid")
        The two stations (a, b), keys of :data:`DSN_SITES`.
    sigma_m : float, default 0.2
        Noise [m] (seed 001: 20 cm).
    frame : str, default "inertial"
        The state's frame.
    omega_rad_s : float, default 0.0
        The body's spin rate [rad/s].
    bias_index : int, optional
        Index of a DDOR bias state [m].
    elevation_mask_deg : float, default 10.0
        Elevation mask for :meth:`visible` (both stations) [deg].
    name : str, default "ddor"
        Name in the records.
    """

    dim = 1

    def __init__(
        self,
        geometry,
        baseline=("goldstone", "madrid"),
        sigma_m=0.2,
        frame="inertial",
        omega_rad_s=0.0,
        bias_index=None,
        elevation_mask_deg=10.0,
        name="ddor",
    ):
        if len(baseline) != 2 or baseline[0] == baseline[1]:
            raise ValueError(f"Ddor: baseline must be two different stations, got {baseline!r}")
        super().__init__(
            [sigma_m],
            geometry,
            tuple(baseline),
            frame,
            omega_rad_s,
            name,
            elevation_mask_deg,
            bias_index,
        )

    def _downs(self, t_s, r_i):
        return [self.geometry.leg(t_s, r_i, s, +1) for s in self.stations]

    def _h(self, t_s, r_i, v_i, X):
        a, b = self._downs(t_s, r_i)
        return (C_M_S * (a.tau_s - b.tau_s) + self._bias(X))[:, None]

    def _partials(self, t_s, r_i, v_i, x):
        g = self.geometry
        a, b = self._downs(t_s, r_i[None, :])
        grad = g.leg_gradient(t_s, a, self.stations[0], +1)
        grad = grad - g.leg_gradient(t_s, b, self.stations[1], +1)
        return grad, np.zeros((1, 3)), self._bias_column()


__all__ = ["Ddor", "DsnDoppler", "DsnRange"]
