"""Fig. 5, the filter trade, on the degree-16 truth: :func:`.filter_trade.filter_trade`
with normal points, the filters' field cut at degree 6 (the rest is 6e-7 of the pull at
100 km), convergence times and the arc's bound on mu.

A filter has converged to a level when its mu error stays below it from then on
(:func:`.tables.convergence_time_s`); seed 002 says the UKF converges quicker than the
EKF, with a tighter covariance and a smaller final error after 45,000 s.
"""

from __future__ import annotations

import numpy as np

from ...physics.dynamics import Dynamics
from ...physics.trajectory import body_to_inertial
from .arc_information import arc_information, predict
from .eros_case import (
    MU_M3_S2,
    OMEGA_RAD_S,
    field_forces,
    field_from_arrays,
    normal_point_sigma_m,
    truncated,
)
from .filter_trade import DMU0_M3_S2, DR0_M, DV0_M_S, eros_body, filter_trade, mu_history
from .tables import convergence_time_s

FILTER_DEGREE = 6
"""Degree of the filters' field in the trade."""
LEVELS = (1e-2, 1e-3, 1e-4)
"""Relative mu errors whose convergence times are reported."""


def run_trade(quick: bool, cbar, sbar, radius_m, seed: int = 2) -> dict:
    """Both filters on one truth; histories, convergence times and mu's bound.

    Parameters
    ----------
    quick : bool
        12,000 s instead of seed 002's 45,000 s.
    cbar, sbar : ndarray (17, 17)
        The truth's coefficients.
    radius_m : float
        Their reference radius [m].
    seed : int, default 2
        Measurement noise seed.

    Returns
    -------
    dict
        "history" (list of row dicts: filter, t_s, mu_rel_error, mu_rel_sigma,
        position_error_m, velocity_error_m_s), "final" (one row per filter with the
        convergence times ``t_conv_<level>_s``), "crlb" (mu's bound, relative, with
        and without the a priori), "duration_s", "step_s".
    """
    duration, step = (12_000.0, 60.0) if quick else (45_000.0, 60.0)
    truth = field_from_arrays(cbar, sbar, radius_m, cbar.shape[0] - 1)
    model = truncated(truth, FILTER_DEGREE)
    sigma = normal_point_sigma_m(step)
    res = filter_trade(truth, eros_body(), 100e3, duration, step, sigma, seed, filter_field=model)
    history, final = [], []
    for name, case in (("ekf", res.ekf), ("ukf", res.ukf)):
        t, err, sig = mu_history(case)
        _, e = case.errors()
        pos = np.linalg.norm(e[:, :3], axis=1)
        vel = np.linalg.norm(e[:, 3:6], axis=1)
        history += [{"filter": name, "t_s": t[i], "mu_rel_error": err[i], "mu_rel_sigma": sig[i],
                     "position_error_m": pos[i], "velocity_error_m_s": vel[i]}
                    for i in range(len(t))]  # fmt: skip
        row = {"filter": name, "frame": case.layout.frame, "status": case.result.status,
               "n_edited": case.result.n_edited, "mu_rel_error": err[-1],
               "mu_rel_sigma": sig[-1], "position_error_m": pos[-1],
               "velocity_error_m_s": vel[-1]}  # fmt: skip
        for lev in LEVELS:
            row[f"t_conv_{lev:g}_s"] = convergence_time_s(t, err, lev)
        final.append(row)
    # the arc's bound on mu: the EKF's model and frame, from the true start
    w = OMEGA_RAD_S
    r0 = np.array([100e3, 0.0, 0.0])
    v_in = np.array([0.0, np.sqrt(MU_M3_S2 / 100e3), 0.0])
    y_rot = np.concatenate([r0, v_in - np.cross([0.0, 0.0, w], r0)])
    x_ref = np.concatenate([body_to_inertial(y_rot, 0.0, w), [MU_M3_S2]])
    epochs = np.arange(step, duration + 0.5 * step, step)
    dyn = Dynamics(field_forces(model, "inertial"), 0.0)
    info = arc_information(dyn, x_ref, ("mu",), epochs, sigma)
    p0 = np.diag([100.0**2] * 3 + [1.0] * 3 + [DMU0_M3_S2**2])
    prior_err = np.concatenate([DR0_M, DV0_M_S, [DMU0_M3_S2]])
    names = ("x", "y", "z", "vx", "vy", "vz", "mu")
    pred = predict(info, p0, prior_err, names)
    crlb = {"crlb_data_rel": pred.crlb_data[6] / MU_M3_S2,
            "crlb_apriori_rel": pred.crlb_apriori[6] / MU_M3_S2,
            "bias_prior_rel": pred.bias_prior[6] / MU_M3_S2}  # fmt: skip
    for row in final:
        row.update(crlb)
    return {"history": history, "final": final, "crlb": crlb, "duration_s": duration,
            "step_s": step}  # fmt: skip


__all__ = ["FILTER_DEGREE", "LEVELS", "run_trade"]
