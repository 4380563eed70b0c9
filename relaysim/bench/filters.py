"""Benchmarks of the sequential filters on the physics (issue 13).

- :func:`filter_rates`: EKF and UKF steps per second at L = 7 (r, v, mu) and at
  L = 6 + 77 (mu known, the C̄/S̄ of degrees 2 to 8), 60-s steps of a 35 km Eros orbit
  with position measurements, in the rotating frame.
- :func:`sigma_point_propagation`: the UKF's 2L + 1 sigma points at L = 83 through one
  vectorised ODE against a loop of single-state propagations (the naive baseline).
- :func:`ukf_ten_days`: the 10-day, 60-s-cadence UKF at L = 83, timed on one day and
  scaled by ten (target: under 2 minutes on one core).
- :func:`navigation_cost`: a one-day navigation run at 60-s exchanges beside the same run
  without navigation (issue 14's target: under 2x).

The field is Eros' degree-8 ellipsoid field (closed form; the filter's cost depends on
the degree and the number of states, not on where the coefficients come from).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..estimation.dynamics_propagator import DynamicsPropagator
from ..estimation.ekf import ExtendedKalmanFilter
from ..estimation.observables import PositionObservable
from ..estimation.process_noise import WhiteNoiseAcceleration
from ..estimation.simulation import simulate_observations, simulate_truth
from ..estimation.state import Parameter, StateLayout
from ..estimation.ukf import UnscentedKalmanFilter
from ..physics.dynamics import Dynamics
from ..physics.forces import GravityForce
from ..physics.harmonics import SphericalHarmonics
from ..physics.harmonics_sources import ellipsoid_coefficients
from ..physics.parameters import coefficient_names
from ..physics.real_bodies import REAL_BODIES

STEP_S = 60.0
RADIUS_M = 35e3
FILTERS = {"ekf": ExtendedKalmanFilter, "ukf": UnscentedKalmanFilter}


def _case(n_states: int, duration_s: float = 2 * STEP_S):
    """(propagator, x0, P0, measurement model, truth over duration_s) at L = 7 or 83."""
    body = REAL_BODIES["eros-near"].body
    c, s = ellipsoid_coefficients(body.semi_axes_m, 8, body.a_m)
    field = SphericalHarmonics(body.mu_m3_s2, body.a_m, c, s, 8, body=body)
    dyn = Dynamics([GravityForce(field)], body.omega_rad_s)
    if n_states == 7:
        params = (Parameter("mu", "m^3/s^2", body.mu_m3_s2, 1e3),)
    else:
        params = tuple(Parameter(n, "-", 0.0, 1e-3) for n in coefficient_names(2, 8))
    layout = StateLayout("rotating", params)
    w, v = body.omega_rad_s, math.sqrt(body.mu_m3_s2 / RADIUS_M)
    values = dyn.parameter_values([p.name for p in params])
    x0 = np.concatenate([[RADIUS_M, 0.0, 0.0], [0.0, -w * RADIUS_M, v], values])
    p0 = np.diag([100.0**2] * 3 + [0.1**2] * 3 + [p.sigma**2 for p in params])
    model = PositionObservable(10.0, "rotating", w)
    truth = simulate_truth(body, dyn, x0[:6], duration_s + STEP_S, layout, values)
    return DynamicsPropagator(dyn, layout), x0, p0, model, truth


def _observations(truth, model, n_steps, seed=0):
    """Position measurements of the true orbit every STEP_S (sigma 10 m)."""
    times = STEP_S * np.arange(1, n_steps + 1)
    return simulate_observations(truth, [(t, model) for t in times], np.random.default_rng(seed))


def _steps_per_s(kind: str, n_states: int, n_steps: int) -> float:
    prop, x0, p0, model, truth = _case(n_states, STEP_S * max(n_steps, 2))
    filt = FILTERS[kind](prop, WhiteNoiseAcceleration(1e-12, len(x0)))
    filt.run(0.0, x0, p0, _observations(truth, model, 2))  # compile the kernels outside
    obs = _observations(truth, model, n_steps)
    t = time.perf_counter()
    res = filt.run(0.0, x0, p0, obs)
    dt = time.perf_counter() - t
    if res.status != "ok":
        raise RuntimeError(f"bench {kind} L={n_states}: {res.message}")
    return n_steps / dt


def filter_rates(n_steps: int = 60) -> list[dict]:
    """EKF and UKF steps per second (one 60-s prediction and one update each).

    Parameters
    ----------
    n_steps : int, default 60
        Steps timed per case.

    Returns
    -------
    list of dict
        Per filter and L: steps/s and ms per step.
    """
    rows = []
    for kind in FILTERS:
        for n_states in (7, 83):
            rate = _steps_per_s(kind, n_states, n_steps)
            rows.append({"filter": kind, "L": n_states, "steps_per_s": rate,
                         "ms_per_step": 1e3 / rate})  # fmt: skip
    return rows


def sigma_point_propagation(repeats: int = 3) -> dict:
    """2L + 1 = 167 sigma points over one 60-s step: one ODE against one per point.

    Parameters
    ----------
    repeats : int, default 3
        Timed repetitions (the best is kept).

    Returns
    -------
    dict
        Points, seconds of the vectorised call and of the loop, their ratio and the
        largest difference of the results [m].
    """
    prop, x0, p0, _, _ = _case(83)
    z = np.random.default_rng(3).standard_normal((83, 167))
    pts = (x0[:, None] + np.linalg.cholesky(p0) @ z).T
    prop.propagate_points(0.0, STEP_S, pts[:2])  # compile outside the timing
    best_v = best_l = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        one = prop.propagate_points(0.0, STEP_S, pts)
        best_v = min(best_v, time.perf_counter() - t)
        t = time.perf_counter()
        loop = np.vstack([prop.propagate_points(0.0, STEP_S, p[None]) for p in pts])
        best_l = min(best_l, time.perf_counter() - t)
    diff = float(np.abs(one[:, :3] - loop[:, :3]).max())
    return {"points": len(pts), "vectorised_s": best_v, "loop_s": best_l,
            "loop_over_vectorised": best_l / best_v, "max_difference_m": diff}  # fmt: skip


def ukf_ten_days(days_timed: float = 1.0) -> dict:
    """The UKF at L = 83, 60-s cadence: one day timed, ten days by scaling.

    Parameters
    ----------
    days_timed : float, default 1
        Days actually run.

    Returns
    -------
    dict
        Steps run, seconds, seconds per step and the 10-day estimate [s] (target 120).
    """
    n = int(days_timed * 86400.0 / STEP_S)
    rate = _steps_per_s("ukf", 83, n)
    return {"L": 83, "steps_timed": n, "timed_s": n / rate, "ms_per_step": 1e3 / rate,
            "ten_days_estimated_s": 14_400 / rate, "target_s": 120.0}  # fmt: skip


def navigation_cost(scenario_path: str, days: float = 1.0) -> dict:
    """A navigation run beside the same run without its [navigation] table.

    Parameters
    ----------
    scenario_path : str
        A scenario with [ranging] and [navigation] (``scenarios/navigation-gaspra.toml``).
    days : float, default 1
        Run length [days].

    Returns
    -------
    dict
        The filter and its number of states, ranges, the wall time of both runs [s],
        their ratio (issue 14's target: < 2) and the filter's time per range [ms].
    """
    import dataclasses

    from ..runner.run import run_scenario
    from ..scenario.load import load_scenario_path

    sc = load_scenario_path(scenario_path, [f"duration_days={days}"])
    run_scenario(dataclasses.replace(sc, navigation=None), plots=False)  # warm the caches
    t = time.perf_counter()
    plain = run_scenario(dataclasses.replace(sc, navigation=None), plots=False)
    t_plain = time.perf_counter() - t
    t = time.perf_counter()
    nav = run_scenario(sc, plots=False)
    t_nav = time.perf_counter() - t
    n = len(nav.tables["navigation"])
    states = 6 + sum(c.endswith("_sigma") for c in nav.tables["navigation"].columns)
    return {"filter": sc.navigation.filter, "states": states,
            "ranges": n, "without_navigation_s": t_plain, "with_navigation_s": t_nav,
            "ratio": t_nav / t_plain, "target_ratio": 2.0,
            "filter_ms_per_range": 1e3 * (t_nav - t_plain) / max(n, 1),
            "ranges_without": len(plain.tables["ranges"])}  # fmt: skip


__all__ = ["filter_rates", "navigation_cost", "sigma_point_propagation", "ukf_ten_days"]
