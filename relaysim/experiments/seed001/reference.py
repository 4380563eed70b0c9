"""Seed 001's nominal trajectory: approach, survey flyby, insertion, the stable orbit.

Built backwards from the survey (:data:`~.setup.CHOICES` states every choice):

- the flyby: 1 m/s along the ecliptic, closest approach 10 km from Nereus towards the Sun
  (its direction projected on the ecliptic) midway between FBM 1 and FBM 2;
- the approach: the pre-FBM 1 velocity is the flyby's minus 517 m/s (Table 3's FBM 1)
  along a direction in the ecliptic at an angle theta from the anti-Sun line, and theta
  is solved so that the speed at acquisition, propagated back, is 560 m/s;
- FBM 2: the velocity that reaches the insertion point (500 m south of the ecliptic in
  the terminator plane) at OIM, by Newton on the state-transition matrix;
- OIM: the two-body circular velocity there, normal to the Sun line.

:func:`reference_grid` then gives the reference state at any epochs and the step
state-transition matrices between them, burn epochs included (states after the burn).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .kernel import NereusPropagator
from .setup import Seed001Setup

BURNS = ("tcm1", "tcm2", "fbm1", "fbm2", "oim")
"""The five manoeuvres in time order (Table 3)."""


@dataclass(frozen=True)
class Reference:
    """The nominal mission.

    Parameters
    ----------
    x0 : ndarray (8,)
        The state at acquisition (t = 0).
    burns : tuple of (str, float, ndarray (3,))
        Name, epoch [s] and nominal delta-v [m/s] (zero for the statistical TCMs).
    theta_deg : float
        Solved approach angle from the anti-Sun line.
    acquisition_range_m : float
        |r| at acquisition.
    acquisition_speed_m_s : float
        |v| at acquisition.
    flyby_min_range_m : float
        Closest approach of the survey arc.
    """

    x0: np.ndarray
    burns: tuple
    theta_deg: float
    acquisition_range_m: float
    acquisition_speed_m_s: float
    flyby_min_range_m: float

    def burn_dv(self) -> dict:
        """Burn name -> |delta-v| [m/s].

        Returns
        -------
        dict of str to float
            Magnitudes.
        """
        return {name: float(np.linalg.norm(dv)) for name, _, dv in self.burns}


def propagator(setup: Seed001Setup) -> NereusPropagator:
    """The seed 001 propagator for a set-up.

    Parameters
    ----------
    setup : Seed001Setup
        The DRM.

    Returns
    -------
    NereusPropagator
        Point-mass Nereus, the Sun's tide, SRP.
    """
    return NereusPropagator(setup.ephemeris(), setup.area_m2, setup.mass_kg, setup.gm_m3_s2)


def _unit(v):
    return v / np.linalg.norm(v)


def design_reference(setup: Seed001Setup) -> Reference:
    """Design the nominal trajectory (see the module docstring).

    Parameters
    ----------
    setup : Seed001Setup
        The DRM.

    Returns
    -------
    Reference
        The state at acquisition and the burns.
    """
    prop = propagator(setup)
    eph = setup.ephemeris()
    t1, t2, t3 = setup.event_s("fbm1"), setup.event_s("fbm2"), setup.event_s("oim")
    sun = eph.position_m(0.5 * (t1 + t2))
    s_e = _unit(np.array([sun[0], sun[1], 0.0]))
    z = np.array([0.0, 0.0, 1.0])
    u = np.cross(z, s_e)
    t_ca = 0.5 * (t1 + t2)
    r1 = setup.flyby_distance_m * s_e - u * setup.flyby_speed_m_s * (t_ca - t1)
    v1 = setup.flyby_speed_m_s * u
    params = [setup.gm_m3_s2, setup.cr]

    def acquisition(theta):
        d = -math.cos(theta) * s_e + math.sin(theta) * u
        v_pre = v1 - setup.fbm1_dv_m_s * (-d)
        x = np.concatenate([r1, v_pre, params])
        return prop.states(t1, x, [0.0])[0]

    def speed_gap(theta):
        return float(np.linalg.norm(acquisition(theta)[3:6])) - setup.approach_speed_m_s

    grid = np.radians(np.linspace(-85.0, 85.0, 35))
    gaps = np.array([speed_gap(th) for th in grid])
    roots = [k for k in range(len(grid) - 1) if gaps[k] * gaps[k + 1] < 0.0]
    if roots:  # the root nearest the Sun line
        k = min(roots, key=lambda j: abs(grid[j]))
        theta = brentq(speed_gap, grid[k], grid[k + 1], xtol=1e-10)
    else:
        theta = float(grid[np.argmin(np.abs(gaps))])
    x0 = acquisition(theta)
    d = -math.cos(theta) * s_e + math.sin(theta) * u
    dv1 = -setup.fbm1_dv_m_s * d
    # FBM 2: aim at the insertion point (Newton on the STM's r-v block)
    s_oim = _unit(eph.position_m(t3))
    south = -(z - (z @ s_oim) * s_oim)
    p_oim = setup.orbit_radius_m * _unit(south)
    x2 = prop.states(t1, np.concatenate([r1, v1, params]), [t2])[0]
    v_arc = (p_oim - x2[:3]) / (t3 - t2)
    for _ in range(6):
        trial = np.concatenate([x2[:3], v_arc, params])
        end, phi = prop.propagate(t2, t3, trial)
        miss = end[:3] - p_oim
        v_arc = v_arc - np.linalg.solve(phi[:3, 3:6], miss)
        if np.linalg.norm(miss) < 1e-6:
            break
    dv2 = v_arc - x2[3:6]
    arrive = prop.states(t2, np.concatenate([x2[:3], v_arc, params]), [t3])[0]
    along = _unit(np.cross(s_oim, p_oim))
    along = along if along @ arrive[3:6] >= 0.0 else -along  # the cheaper sense
    v_orbit = math.sqrt(setup.gm_m3_s2 / setup.orbit_radius_m) * along
    dv3 = v_orbit - arrive[3:6]
    burns = (
        ("tcm1", setup.event_s("tcm1"), np.zeros(3)),
        ("tcm2", setup.event_s("tcm2"), np.zeros(3)),
        ("fbm1", t1, dv1),
        ("fbm2", t2, dv2),
        ("oim", t3, dv3),
    )
    flyby = prop.states(t1, np.concatenate([r1, v1, params]), np.linspace(t1, t2, 481))
    return Reference(x0, burns, math.degrees(theta), float(np.linalg.norm(x0[:3])),
                     float(np.linalg.norm(x0[3:6])),
                     float(np.min(np.linalg.norm(flyby[:, :3], axis=1))))  # fmt: skip


def reference_grid(setup: Seed001Setup, ref: Reference, epochs, t0_s=0.0, x0=None):
    """Reference states at epochs and the step STMs between them, burns applied.

    Parameters
    ----------
    setup : Seed001Setup
        The DRM.
    ref : Reference
        The nominal mission.
    epochs : array_like (K,)
        Increasing epochs > t0_s [s]; a burn epoch gives the state after the burn.
    t0_s : float, default 0
        Start [s]; the state there is ``x0`` (default: ``ref.x0`` at t = 0).
    x0 : ndarray (8,), optional
        The state at t0_s (after any burn at t0_s).

    Returns
    -------
    states : ndarray (K, 8)
        Reference states.
    phi : ndarray (K, 8, 8)
        Phi(t_k, t_k-1), t_-1 = t0_s (impulsive burns leave it unchanged).
    """
    prop = propagator(setup)
    epochs = np.asarray(epochs, dtype=float)
    if len(epochs) == 0:
        return np.empty((0, 8)), np.empty((0, 8, 8))
    if epochs[0] <= t0_s or np.any(np.diff(epochs) <= 0.0):
        raise ValueError("reference_grid: epochs must increase from after t0_s")
    x = ref.x0.copy() if x0 is None else np.asarray(x0, dtype=float).copy()
    t = float(t0_s)
    burns = {tb: dv for _, tb, dv in ref.burns if t0_s < tb <= epochs[-1]}
    grid = np.union1d(epochs, list(burns))
    states = np.empty((len(grid), 8))
    phis = np.empty((len(grid), 8, 8))
    start = 0
    for tb in sorted(burns) + [np.inf]:
        stop = int(np.searchsorted(grid, tb, side="right"))
        if stop > start:
            states[start:stop], phis[start:stop] = prop.propagate_grid(
                t, x, grid[start:stop], steps=True
            )
        if np.isfinite(tb):
            states[stop - 1, 3:6] += burns[tb]
            t, x = tb, states[stop - 1]
        start = stop
    keep = np.isin(grid, epochs)
    out_phi = np.empty((len(epochs), 8, 8))
    acc, k = np.eye(8), 0
    for g in range(len(grid)):  # chain the steps over burn epochs that are not asked for
        acc = phis[g] @ acc
        if keep[g]:
            out_phi[k], acc, k = acc, np.eye(8), k + 1
    return states[keep], out_phi


__all__ = ["BURNS", "Reference", "design_reference", "propagator", "reference_grid"]
