"""Seed 001's design reference mission as data: Nereus, the spacecraft, the filter's set-up.

Everything the paper gives (Tables 1-5, the text) is a field with its value; everything
it leaves open is a field too, with our choice, and :data:`CHOICES` says why (the README
prints it). Times are seconds since optical acquisition, placed at 2023-03-09 00:00 TDB
(:data:`~relaysim.estimation.schedules.SEED001_ACQUISITION_JD`, the schedules' reading);
the state is x = [r, v, GM, Cr] relative to Nereus in J2000 ecliptic axes.

Nereus is a sphere of the paper's mean radius 165 m and GM (a point mass outside it):
the filter estimates GM alone, as in the paper, so the truth has no field the filter
lacks and the spin and orientation do not enter. The heliocentric orbit has the paper's
a, e, i; the node and perihelion (314.4 deg, 158.1 deg) are assumed, near the published
elements of 4660 Nereus; the mean anomaly at acquisition (230.556 deg) is fitted so that
Nereus passes Earth on 2021-12-11 (our elements give 0.024 AU; it passed at 0.026 AU),
which puts Nereus 1.78 AU from the Sun and 2.46 AU from Earth at the survey, with the
Sun-Nereus-Earth angle at 20 deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ...estimation.schedules import DAY_S, SEED001_ACQUISITION_JD, SEED001_EVENTS_DAYS
from ...physics.sun import AU_M, SunEphemeris

EVENTS_DAYS = {**SEED001_EVENTS_DAYS, "fbm1": SEED001_EVENTS_DAYS["close_approach"],
               "fbm2": 44.0 + 22.0 / 24.0}  # fmt: skip
"""Table 3's dates in days since acquisition (FBM 2 on 2023-04-22 22:00)."""

STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "gm", "cr")
"""The filter's state components."""


@dataclass(frozen=True)
class Seed001Setup:
    """The DRM, the measurements and the filter (SI units; see :data:`CHOICES`).

    Parameters
    ----------
    gm_m3_s2 : float
        Nereus' GM (Table 1: 1.78e-9 km^3/s^2).
    radius_m : float
        Mean radius (Table 1), the sphere's radius.
    a_au, e, i_deg : float
        Heliocentric semi-major axis, eccentricity, inclination (Table 1).
    raan_deg, argp_deg, m0_deg : float
        Assumed node, perihelion argument and mean anomaly at acquisition.
    mass_kg, area_m2, cr : float
        Spacecraft (Table 2).
    sigma_r0_m, sigma_v0_m_s, sigma_gm_fraction, sigma_cr_fraction : float
        A priori (Table 4: 50 km, 30 m/s, 200 %, 10 %).
    range_sigma_m, doppler_sigma_m_s, ddor_sigma_m, opnav_sigma_rad : float
        Measurement weights (Table 5).
    range_interval_s, doppler_interval_s, doppler_count_s : float
        Sampling within a pass and the Doppler count time (not in the paper).
    opnav_interval_s : float
        OpNav cadence (7 h).
    elevation_mask_deg : float
        Station elevation mask (not in the paper).
    q_truth_m2_s3 : float
        The truth's white-noise acceleration PSD (not in the paper).
    q_filter_factor : float
        The filter's PSD over the truth's ("tuned larger", Fig. 10).
    maneuver_sigma_m_s : float
        Execution error per axis (1 mm/s).
    approach_speed_m_s, fbm1_dv_m_s, flyby_distance_m, flyby_speed_m_s : float
        The approach and survey design (560 m/s, Table 3's 517 m/s, 10 km, 1 m/s).
    orbit_radius_m : float
        The stable orbit's radius (500 m).
    epoch_jd : float
        Julian date (TDB) of t = 0.
    events_days : dict
        Manoeuvre and phase epochs in days since acquisition.
    """

    gm_m3_s2: float = 1.78
    radius_m: float = 165.0
    a_au: float = 1.489
    e: float = 0.360
    i_deg: float = 1.432
    raan_deg: float = 314.4
    argp_deg: float = 158.1
    m0_deg: float = 230.556
    mass_kg: float = 1005.0
    area_m2: float = 13.0
    cr: float = 1.5
    sigma_r0_m: float = 50e3
    sigma_v0_m_s: float = 30.0
    sigma_gm_fraction: float = 2.0
    sigma_cr_fraction: float = 0.1
    range_sigma_m: float = 50.0
    doppler_sigma_m_s: float = 1e-4
    ddor_sigma_m: float = 0.2
    opnav_sigma_rad: float = 25e-6
    range_interval_s: float = 600.0
    doppler_interval_s: float = 60.0
    doppler_count_s: float = 60.0
    opnav_interval_s: float = 7 * 3600.0
    elevation_mask_deg: float = 10.0
    q_truth_m2_s3: float = 1e-14
    q_filter_factor: float = 10.0
    maneuver_sigma_m_s: float = 1e-3
    approach_speed_m_s: float = 560.0
    fbm1_dv_m_s: float = 517.0
    flyby_distance_m: float = 10e3
    flyby_speed_m_s: float = 1.0
    orbit_radius_m: float = 500.0
    epoch_jd: float = SEED001_ACQUISITION_JD
    events_days: dict = field(default_factory=lambda: dict(EVENTS_DAYS))

    def event_s(self, name: str) -> float:
        """An event's epoch [s since acquisition].

        Parameters
        ----------
        name : str
            A key of ``events_days`` ("tcm1", "tcm2", "fbm1", "fbm2", "oim", "end").

        Returns
        -------
        float
            Seconds since acquisition.
        """
        return float(self.events_days[name]) * DAY_S

    def ephemeris(self) -> SunEphemeris:
        """Nereus' heliocentric Keplerian orbit (J2000 ecliptic).

        Returns
        -------
        SunEphemeris
            The Sun relative to Nereus.
        """
        rad = math.radians
        return SunEphemeris(self.a_au * AU_M, self.e, rad(self.i_deg), rad(self.raan_deg),
                            rad(self.argp_deg), rad(self.m0_deg))  # fmt: skip

    def p0(self) -> np.ndarray:
        """Table 4's a-priori covariance, (8, 8) diagonal.

        Returns
        -------
        ndarray (8, 8)
            [m^2, m^2/s^2, (m^3/s^2)^2, -].
        """
        sig = [self.sigma_r0_m] * 3 + [self.sigma_v0_m_s] * 3
        sig += [self.sigma_gm_fraction * self.gm_m3_s2, self.sigma_cr_fraction * self.cr]
        return np.diag(np.square(sig))

    @property
    def q_filter_m2_s3(self) -> float:
        """The filter's PSD [m^2/s^3]."""
        return self.q_truth_m2_s3 * self.q_filter_factor

    def with_changes(self, **changes) -> Seed001Setup:
        """A copy with some fields replaced (a sweep point, the quick mode).

        Parameters
        ----------
        **changes
            Field name -> value.

        Returns
        -------
        Seed001Setup
            The new set-up.
        """
        return replace(self, **changes)


CHOICES = (
    (
        "Nereus' shape",
        "a sphere of radius 165 m (a point mass outside it); the filter "
        "estimates GM only, as the paper's, so the truth has no field the filter lacks",
    ),
    (
        "Nereus' orientation and spin",
        "irrelevant for a sphere (not modelled); no OpNav "
        "landmarks, the optical data are line-of-sight angles to the centre (Table 5)",
    ),
    (
        "Heliocentric elements beyond a, e, i",
        "node 314.4 deg, perihelion 158.1 deg (near "
        "the published elements); mean anomaly 230.556 deg at acquisition, fitted to Nereus' "
        "2021-12-11 Earth flyby (0.024 AU with these elements; the real one 0.026 AU)",
    ),
    (
        "Acquisition epoch",
        "2023-03-09 00:00 TDB, so that Table 3's dates fall on the "
        "schedule of Fig. 3 (TCM 1 on day 28.8, FBM 1 on day 44.6)",
    ),
    (
        "Approach geometry",
        "incoming in the ecliptic from the sunward side; the direction "
        "solved so that the speed is 560 m/s at acquisition when the pre-FBM 1 velocity "
        "makes Table 3's 517 m/s braking leave 1 m/s",
    ),
    (
        "Survey geometry",
        "closest approach 10 km from the centre towards the Sun (projected "
        "on the ecliptic) at 18:00, midway between FBM 1 (14:00) and FBM 2 (22:00), 1 m/s "
        "along the ecliptic; FBM 2 aims at the insertion point for OIM at 00:00",
    ),
    (
        "Stable orbit",
        "insertion 500 m south of the ecliptic in the terminator plane, the "
        "two-body circular speed (0.0597 m/s), orbit normal along the Sun line",
    ),
    (
        "DSN stations",
        "DSS-14, DSS-43, DSS-63; each range/Doppler epoch from the station "
        "with the highest elevation above a 10 deg mask (none above: no datum); DDOR from "
        "the first baseline with both stations above the mask after each weekly epoch",
    ),
    (
        "Sampling",
        "range every 600 s, Doppler every 60 s (60 s count) within the passes; "
        "passes start at 00:00 UTC; DDOR read as a 20 cm differential range",
    ),
    (
        "Process noise",
        "white acceleration, truth q = 1e-14 m^2/s^3 (a 1e-9 m/s^2 "
        "unmodelled acceleration correlated over ~3 h); the filter 10x larger (Fig. 10)",
    ),
    (
        "Manoeuvres",
        "TCMs statistical: zero on the reference, 1 mm/s per axis execution "
        "error at every burn (TCM 1-2, FBM 1-2, OIM), known to the filter",
    ),
    (
        "Monte Carlo",
        "phase by phase: the survey and stable-orbit members start from the "
        "LinCov covariance at FBM 1 (the truth is the reference, the filter's a priori "
        "drawn about it), with process noise and execution errors in the truth; each "
        "image from a camera pointed at Nereus from the filter's prediction (the truths "
        "drift up to 180 deg along the stable orbit from the reference)",
    ),
)
"""(choice, what we took and why) for everything the paper leaves open."""


__all__ = ["CHOICES", "EVENTS_DAYS", "STATE_NAMES", "Seed001Setup"]
