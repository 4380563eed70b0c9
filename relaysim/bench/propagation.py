"""Propagation benchmark: the production path against naive baselines, in one run.

Returns numbers only; ``relaysim bench`` formats them. Never used in tests as timings.
"""

from __future__ import annotations

import copy
import time

import numpy as np
from scipy.integrate import solve_ivp

from ..physics.body import Ellipsoid
from ..physics.gravity import GravityModel
from ..physics.propagate import PropagationSettings, osculating_period_s, propagate


def _naive_numpy_rk45(
    body: Ellipsoid, gravity: GravityModel, y0: np.ndarray, t_end: float, rtol: float
) -> tuple[float, int, np.ndarray]:
    """Baseline: RK45 with a right-hand side built from (1, 3) numpy array operations."""
    w = body.omega_rad_s
    coriolis = np.array([[0.0, 2 * w, 0.0], [-2 * w, 0.0, 0.0], [0.0, 0.0, 0.0]])
    centrifugal = np.diag([w * w, w * w, 0.0])

    def rhs(_t, y):
        r, v = y[:3], y[3:]
        return np.concatenate(
            [v, gravity.acceleration(r[None, :])[0] + coriolis @ v + centrifugal @ r]
        )

    atol = 1e-12 * np.array([body.a_m] * 3 + [body.a_m * w] * 3)
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, t_end), y0, method="RK45", rtol=rtol, atol=atol)
    return time.perf_counter() - t0, sol.nfev, sol.y[:, -1]


def benchmark_propagation(
    body: Ellipsoid,
    gravity: GravityModel,
    y0: np.ndarray,
    n_orbits: float = 100.0,
    baseline_orbits: float = 10.0,
    rtol: float = 1e-11,
) -> dict[str, float]:
    """Wall time and RHS evaluations per orbit: the default integrator (scipy's DOP853
    steps, compiled for a lone degree-2 field) vs the same steps through
    ``scipy.integrate.ode`` with a Python right-hand side, vs scipy solve_ivp's DOP853 and
    vs RK45 with a numpy RHS.

    The baseline runs ``baseline_orbits`` and is scaled to ``n_orbits`` (cost is linear in
    time for a bounded orbit); both use the same tolerances. Also reports the two end
    states' difference after ``baseline_orbits`` as an accuracy check [m].

    Parameters
    ----------
    body : Ellipsoid
        The body.
    gravity : GravityModel
        Its gravity model.
    y0 : numpy.ndarray
        (6,) initial rotating-frame state [m, m/s] of a bound orbit.
    n_orbits : float, default 100.0
        Osculating periods propagated by the production paths.
    baseline_orbits : float, default 10.0
        Periods propagated by the RK45 baseline.
    rtol : float, default 1e-11
        Relative tolerance of every integrator.

    Returns
    -------
    dict of str to float
        orbits, ours_s, ours_nfev_per_orbit, scipy_ode_s (the same steps, Python
        right-hand side), same_nodes (bool: its nodes equal ours bit for bit),
        solve_ivp_dop853_s, solve_ivp_nfev_per_orbit,
        baseline_s (scaled to ``n_orbits``), baseline_nfev_per_orbit, ratio (baseline /
        ours), end_state_difference_m, status (of our trajectory, a str).
    """
    period = osculating_period_s(y0, body)
    # warm-up: numba's import and the compiled kernel's load are once per process, not
    # per propagation
    propagate("warm-up", body, gravity, y0, 0.01 * period, PropagationSettings(rtol=rtol))
    t0 = time.perf_counter()
    tr = propagate("bench", body, gravity, y0, n_orbits * period, PropagationSettings(rtol=rtol))
    ours_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    # the same steps through scipy.integrate.ode with a Python right-hand side: a subclass
    # of the field is not the compiled path's exact type
    twin = copy.copy(gravity)
    twin.__class__ = type("Uncompiled" + type(gravity).__name__, (type(gravity),), {})
    t0 = time.perf_counter()
    slow = propagate("bench", body, twin, y0, n_orbits * period, PropagationSettings(rtol=rtol))
    callback_s = time.perf_counter() - t0
    same = bool(
        np.array_equal(slow.t_nodes_s, tr.t_nodes_s) and np.array_equal(slow.y_nodes, tr.y_nodes)
    )
    t0 = time.perf_counter()
    dense = propagate("bench", body, gravity, y0, n_orbits * period,
                      PropagationSettings(rtol=rtol, method="dop853-dense"))  # fmt: skip
    dense_s = time.perf_counter() - t0
    base_s, base_nfev, base_end = _naive_numpy_rk45(
        body, gravity, y0, baseline_orbits * period, rtol
    )
    scale = n_orbits / baseline_orbits
    diff_m = float(np.linalg.norm(tr.position(baseline_orbits * period) - base_end[:3]))
    return {
        "orbits": n_orbits,
        "ours_s": ours_s,
        "ours_nfev_per_orbit": tr.nfev / n_orbits,
        "scipy_ode_s": callback_s,
        "same_nodes": same,
        "solve_ivp_dop853_s": dense_s,
        "solve_ivp_nfev_per_orbit": dense.nfev / n_orbits,
        "baseline_s": base_s * scale,
        "baseline_nfev_per_orbit": base_nfev / baseline_orbits,
        "ratio": base_s * scale / ours_s,
        "end_state_difference_m": diff_m,
        "status": tr.status,
    }


__all__ = ["benchmark_propagation"]
