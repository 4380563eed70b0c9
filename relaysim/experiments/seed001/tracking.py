"""Seed 001's measurements along the reference: which station, when, and their partials.

The schedule is :func:`relaysim.estimation.schedules.seed001_schedule`'s. Each range or
Doppler epoch is taken by the station of the three DSN complexes with the highest
elevation above the mask (none above it: no datum); each weekly DDOR by the first
baseline whose two stations are both above the mask, searched every 600 s for a day
from its scheduled epoch. OpNav images are two line-of-sight angles to Nereus' centre
in a camera pointed at it (:class:`relaysim.estimation.observables.CameraAngles`, its
boresight the reference's line of sight), 25 urad each; ecliptic longitude and latitude
(:class:`~relaysim.estimation.observables.OpticalAngles`) would be singular where the
stable orbit crosses the ecliptic poles (its insertion point is one).

The DSN values and partials are those of :mod:`relaysim.estimation.dsn` (two-way range
c (tau_up + tau_down) / 2, Doppler as the mean two-way range rate over the count, DDOR
c (tau_a - tau_b), light time solved by :meth:`~relaysim.estimation.dsn_geometry.
DsnGeometry.leg`), evaluated for all epochs of a station at once (the models evaluate one
epoch per call, ~5-9 ms each; tests check the two agree). :class:`LinearisedMeasurement`
is the filter's DSN model about the reference trajectory, h(x) = h(x_ref) + H (x - x_ref):
from 2.5 AU the range's curvature over a deviation d is |d|^2 / (2 rho), 3e-3 m at 50 km,
and the Doppler's ~|d| |dv| / rho (tests bound both against the exact values).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...estimation.dsn_geometry import DsnGeometry
from ...estimation.models import MeasurementBase
from ...estimation.observables import CameraAngles
from ...estimation.schedules import DAY_S, TrackingSchedule, continuous, seed001_schedule
from ...physics.constants import C_M_S
from .reference import Reference, reference_grid
from .setup import Seed001Setup

STATIONS = ("goldstone", "canberra", "madrid")
"""The DSN complexes (DSS-14, DSS-43, DSS-63)."""

BASELINES = (("goldstone", "madrid"), ("goldstone", "canberra"), ("canberra", "madrid"))
"""DDOR baselines, in order of preference."""

KINDS = ("dsn_range", "dsn_doppler", "ddor", "optical")
"""Measurement types."""


def geometry(setup: Seed001Setup) -> DsnGeometry:
    """The DSN geometry of the set-up (Earth from epv00 and Nereus' orbit).

    Parameters
    ----------
    setup : Seed001Setup
        The DRM.

    Returns
    -------
    DsnGeometry
        Stations on the rotating Earth, relative to Nereus.
    """
    return DsnGeometry(setup.epoch_jd, ephemeris=setup.ephemeris())


def _two_way(g, r, t, station, gradient):
    up, down = g.leg(0.0, r, station, -1, t), g.leg(0.0, r, station, +1, t)
    rho = 0.5 * C_M_S * (up.tau_s + down.tau_s)
    if not gradient:
        return rho, None
    return rho, 0.5 * (
        g.leg_gradient(0.0, up, station, -1) + g.leg_gradient(0.0, down, station, +1)
    )


def dsn_values(g: DsnGeometry, kind, site, t_s, r_m, v_m_s, count_s=60.0, gradient=True):
    """One DSN observable of one station (or baseline) at K epochs at once.

    Parameters
    ----------
    g : DsnGeometry
        The geometry.
    kind : str
        "dsn_range", "dsn_doppler" or "ddor".
    site : str or tuple of str
        A station of :data:`STATIONS`, or a baseline (two of them) for "ddor".
    t_s : ndarray (K,)
        Epochs [s] (the spacecraft's).
    r_m, v_m_s : ndarray (K, 3)
        Spacecraft position [m] and velocity [m/s] relative to Nereus, inertial.
    count_s : float, default 60
        Doppler count time [s].
    gradient : bool, default True
        Also return the partials.

    Returns
    -------
    value : ndarray (K,)
        [m] or [m/s].
    h_r, h_v : ndarray (K, 3) or None
        d value / d r and d value / d v.
    """
    t = np.asarray(t_s, dtype=float)
    r, v = np.atleast_2d(r_m), np.atleast_2d(v_m_s)
    zeros = np.zeros_like(r)
    if kind == "dsn_range":
        rho, grad = _two_way(g, r, t, site, gradient)
        return rho, grad, (zeros if gradient else None)
    if kind == "dsn_doppler":
        h = 0.5 * count_s
        plus, g_plus = _two_way(g, r + h * v, t + h, site, gradient)
        minus, g_minus = _two_way(g, r - h * v, t - h, site, gradient)
        value = (plus - minus) / count_s
        if not gradient:
            return value, None, None
        return value, (g_plus - g_minus) / count_s, 0.5 * (g_plus + g_minus)
    if kind == "ddor":
        a, b = (g.leg(0.0, r, s, +1, t) for s in site)
        value = C_M_S * (a.tau_s - b.tau_s)
        if not gradient:
            return value, None, None
        grad = g.leg_gradient(0.0, a, site[0], +1) - g.leg_gradient(0.0, b, site[1], +1)
        return value, grad, zeros
    raise ValueError(f"unknown DSN observable {kind!r}; valid: dsn_range, dsn_doppler, ddor")


class LinearisedMeasurement(MeasurementBase):
    """A scalar DSN datum linearised about the reference: h(x) = z_ref + H (x - x_ref).

    Parameters
    ----------
    name : str
        The measurement's name ("dsn_range", ...).
    x_ref : ndarray (n,)
        The reference state at the epoch.
    z_ref : float
        The exact observable at the reference.
    h : ndarray (n,)
        Its partials at the reference.
    sigma : float
        Noise sigma (the measurement's unit).
    """

    dim = 1

    def __init__(self, name, x_ref, z_ref, h, sigma):
        self.name = name
        self.x_ref = np.asarray(x_ref, dtype=float)
        self.z_ref = float(z_ref)
        self.h = np.asarray(h, dtype=float).reshape(1, -1)
        self.r = np.array([[float(sigma) ** 2]])

    def predict(self, t_s, x):
        """h(x) (1,) or (k, 1).

        Parameters
        ----------
        t_s : float
            Epoch [s] (the reference's).
        x : ndarray (n,) or (k, n)
            State(s).

        Returns
        -------
        ndarray (1,) or (k, 1)
            z_ref + H (x - x_ref).
        """
        x = np.asarray(x, dtype=float)
        return self.z_ref + (x - self.x_ref) @ self.h.T

    def jacobian(self, t_s, x):
        """H (1, n), constant.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x : ndarray (n,)
            State (unused).

        Returns
        -------
        ndarray (1, n)
            The reference partials.
        """
        return self.h

    def noise_covariance(self):
        """R = sigma^2, (1, 1).

        Returns
        -------
        ndarray (1, 1)
            The noise variance.
        """
        return self.r


@dataclass(frozen=True)
class Tracking:
    """Every scalar datum of an arc, on the reference, and the arc's epochs.

    Parameters
    ----------
    t_s : ndarray (M,)
        Epoch of each datum [s] (time order; an image gives two rows).
    kind : ndarray (M,) of str
        "dsn_range", "dsn_doppler", "ddor" or "optical".
    site : ndarray (M,) of str
        Station, "a-b" baseline, or "" for the images.
    sigma : ndarray (M,)
        Noise sigma [m, m/s, m, rad].
    z_ref : ndarray (M,)
        The observable on the reference.
    h : ndarray (M, 8)
        Its partials on the reference.
    epochs : ndarray (K,)
        The arc's epochs: data, burns and the plotting grid (sorted, unique).
    states : ndarray (K, 8)
        The reference at the epochs (after a burn at its epoch).
    phi : ndarray (K, 8, 8)
        Phi(t_k, t_k-1) along the reference (t_-1 the arc's start).
    t0_s : float
        The arc's start [s].
    n_dropped : int
        Scheduled range/Doppler epochs no station saw above the mask.
    """

    t_s: np.ndarray
    kind: np.ndarray
    site: np.ndarray
    sigma: np.ndarray
    z_ref: np.ndarray
    h: np.ndarray
    epochs: np.ndarray
    states: np.ndarray
    phi: np.ndarray
    t0_s: float
    n_dropped: int

    def after(self, t_s: float) -> Tracking:
        """The arc after epoch t_s (itself an epoch of this arc, or its start).

        Parameters
        ----------
        t_s : float
            The new start [s].

        Returns
        -------
        Tracking
            Data and epochs in (t_s, end]; the first step's Phi is from t_s.
        """
        if t_s != self.t0_s and t_s not in set(self.epochs.tolist()):
            raise ValueError(f"Tracking.after: {t_s} s is not an epoch of the arc")
        keep_rows, keep_ep = self.t_s > t_s, self.epochs > t_s
        return Tracking(self.t_s[keep_rows], self.kind[keep_rows], self.site[keep_rows],
                        self.sigma[keep_rows], self.z_ref[keep_rows], self.h[keep_rows],
                        self.epochs[keep_ep], self.states[keep_ep], self.phi[keep_ep],
                        float(t_s), self.n_dropped)  # fmt: skip

    def state_at(self, t_s: float) -> np.ndarray:
        """The reference state (8,) at one of the arc's epochs.

        Parameters
        ----------
        t_s : float
            An epoch of the arc [s].

        Returns
        -------
        ndarray (8,)
            The state (after a burn at that epoch).
        """
        k = int(np.searchsorted(self.epochs, t_s))
        if k >= len(self.epochs) or self.epochs[k] != t_s:
            raise ValueError(f"Tracking.state_at: {t_s} s is not an epoch of the arc")
        return self.states[k]

    def counts(self) -> dict:
        """Data per kind (an image counts once).

        Returns
        -------
        dict of str to int
            Kind -> number of data.
        """
        out = {k: int(np.sum(self.kind == k)) for k in KINDS}
        out["optical"] //= 2
        return out


def schedule(setup: Seed001Setup, continuous_to_end: bool = False) -> TrackingSchedule:
    """Seed 001's schedule for the set-up (optionally continuous DSN after OIM + 3 d).

    Parameters
    ----------
    setup : Seed001Setup
        The DRM (sampling intervals, events).
    continuous_to_end : bool, default False
        Keep the continuous tracking to the end (the counterfactual of the reduced
        schedule after the third day in orbit).

    Returns
    -------
    TrackingSchedule
        The spans.
    """
    ev = {k: setup.events_days[k] for k in ("tcm1", "tcm2", "close_approach", "oim", "end")}
    iv = {"dsn_range": setup.range_interval_s, "dsn_doppler": setup.doppler_interval_s}
    s = seed001_schedule(ev, interval_s=iv, opnav_interval_s=setup.opnav_interval_s)
    if continuous_to_end:
        s = s + continuous(("dsn_range", "dsn_doppler"), (ev["oim"] + 3) * DAY_S,
                           ev["end"] * DAY_S, iv)  # fmt: skip
    return s


def build_tracking(
    setup: Seed001Setup,
    ref: Reference,
    t0_s: float = 0.0,
    t1_s: float | None = None,
    x0=None,
    grid_s: float = 3600.0,
    continuous_to_end: bool = False,
) -> Tracking:
    """All data of (t0, t1] on the reference, with the arc's epochs and step STMs.

    Parameters
    ----------
    setup : Seed001Setup
        The DRM.
    ref : Reference
        The nominal mission.
    t0_s : float, default 0
        Start of the arc [s] (its state ``x0``; default the acquisition state at 0).
    t1_s : float, optional
        End [s] (default: the end of the mission).
    x0 : ndarray (8,), optional
        The reference state at t0_s.
    grid_s : float, default 3600
        A plotting grid of epochs without data [s] (0: none).
    continuous_to_end : bool, default False
        See :func:`schedule`.

    Returns
    -------
    Tracking
        The data and epochs.
    """
    t1 = setup.event_s("end") if t1_s is None else float(t1_s)
    sched = schedule(setup, continuous_to_end)
    g = geometry(setup)
    # DDOR epochs: the first time a baseline sees the spacecraft, on a 600 s grid
    nominal = sched.times("ddor", t0_s, t1)
    cand = np.unique((nominal[:, None] + 600.0 * np.arange(144)[None, :]).ravel())
    cand = cand[(cand > t0_s) & (cand <= t1)]
    cand_states = reference_grid(setup, ref, cand, t0_s, x0)[0] if len(cand) else None
    mask = np.radians(setup.elevation_mask_deg)
    ddor_t, ddor_site = [], []
    for tn in nominal:
        for k in np.nonzero((cand >= tn) & (cand < tn + DAY_S))[0]:
            ok = [b for b in BASELINES if all(
                g.elevation_rad(cand[k : k + 1], s, cand_states[k : k + 1, :3])[0] >= mask
                for s in b)]  # fmt: skip
            if ok:
                ddor_t.append(cand[k])
                ddor_site.append(ok[0])
                break
    radio = {n: sched.times(n, t0_s, t1) for n in ("dsn_range", "dsn_doppler")}
    radio = {n: t[t > t0_s] for n, t in radio.items()}
    opt_t = sched.times("optical", t0_s, t1)
    opt_t = opt_t[opt_t > t0_s]
    burns = [tb for _, tb, _ in ref.burns if t0_s < tb <= t1]
    grid = np.empty(0)
    if grid_s > 0:  # multiples of grid_s, whatever the arc's start
        grid = grid_s * np.arange(np.floor(t0_s / grid_s) + 1, np.floor(t1 / grid_s) + 1)
    epochs = np.unique(np.concatenate([*radio.values(), opt_t, ddor_t, burns, grid, [t1]]))
    states, phi = reference_grid(setup, ref, epochs, t0_s, x0)
    at = {float(t): i for i, t in enumerate(epochs)}
    rows = []  # (t, kind, site, sigma, z, h(8))
    dropped = 0
    sig = {"dsn_range": setup.range_sigma_m, "dsn_doppler": setup.doppler_sigma_m_s}
    for name, times in radio.items():
        idx = np.array([at[float(t)] for t in times], dtype=int)
        if not len(idx):
            continue
        r = states[idx, :3]
        elev = np.array([g.elevation_rad(times, s, r) for s in STATIONS])
        best = np.argmax(elev, axis=0)
        seen = elev[best, np.arange(len(times))] >= mask
        dropped += int(np.sum(~seen))
        for j, st in enumerate(STATIONS):
            pick = seen & (best == j)
            if np.any(pick):
                z, hr, hv = dsn_values(g, name, st, times[pick], r[pick], states[idx[pick], 3:6],
                                       setup.doppler_count_s)  # fmt: skip
                for t, zz, a, b in zip(times[pick], z, hr, hv, strict=True):
                    rows.append((t, name, st, sig[name], zz, np.concatenate([a, b, [0, 0]])))
    for t, b in zip(ddor_t, ddor_site, strict=True):
        i = at[float(t)]
        z, hr, _ = dsn_values(g, "ddor", b, np.array([t]), states[i : i + 1, :3],
                              states[i : i + 1, 3:6])  # fmt: skip
        rows.append((t, "ddor", "-".join(b), setup.ddor_sigma_m, z[0],
                     np.concatenate([hr[0], np.zeros(5)])))  # fmt: skip
    for t in opt_t:
        x = states[at[float(t)]]
        optical = CameraAngles(-x[:3], setup.opnav_sigma_rad, name="optical")
        z, h = optical.predict(t, x), optical.jacobian(t, x)
        for c in range(2):
            rows.append((t, "optical", "", setup.opnav_sigma_rad, z[c], h[c]))
    rows.sort(key=lambda row: (row[0], KINDS.index(row[1])))
    return Tracking(
        t_s=np.array([row[0] for row in rows], dtype=float),
        kind=np.array([row[1] for row in rows]),
        site=np.array([row[2] for row in rows]),
        sigma=np.array([row[3] for row in rows], dtype=float),
        z_ref=np.array([row[4] for row in rows], dtype=float),
        h=np.array([row[5] for row in rows], dtype=float).reshape(-1, 8),
        epochs=epochs,
        states=states,
        phi=phi,
        t0_s=float(t0_s),
        n_dropped=dropped,
    )


__all__ = [
    "BASELINES",
    "KINDS",
    "STATIONS",
    "LinearisedMeasurement",
    "Tracking",
    "build_tracking",
    "dsn_values",
    "geometry",
    "schedule",
]
