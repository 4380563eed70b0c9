"""Does replacing 1-Hz positions by normal points change the information? A number.

Seed 002 measures positions at 1 Hz with sigma = 10 m; the experiments here take one
normal point every dt seconds with sigma / sqrt(dt). The two carry the same Fisher
information when the sensitivities d r(t) / d x0 hardly change within dt. This module
computes both: J at 1 Hz by the variational equations in chunks (the state-transition
matrix chained across them, so memory stays at one chunk of 1-s epochs), and J of the
normal points at the same reference, and compares the Cramér-Rao bounds component by
component.
"""

from __future__ import annotations

import numpy as np

from ...physics.dynamics import Dynamics, propagate_stm
from .eros_case import (
    OMEGA_RAD_S,
    SIGMA_1HZ_M,
    circular_state,
    coefficient_values,
    field_forces,
    normal_point_sigma_m,
    sun_forces,
)
from .runs import RunSpec, _filter_field


def chunked_information(dynamics, y0, names, epochs_s, sigma_m, chunk_s=10_800.0):
    """J (n, n) of position measurements at ``epochs_s`` about x(0), chunk by chunk.

    Parameters
    ----------
    dynamics : Dynamics
        The model (nominal parameter values = the reference's).
    y0 : ndarray (6,)
        Reference state at t = 0 [m, m/s].
    names : sequence of str
        Parameters with sensitivities.
    epochs_s : ndarray (T,)
        Measurement epochs [s], increasing, > 0.
    sigma_m : float
        Noise per axis [m].
    chunk_s : float, default 10,800
        Length of one integration [s].

    Returns
    -------
    info : ndarray (n, n)
        The information about x(0).
    end_map : ndarray (6, n)
        d y(t_last) / d x(0).
    """
    names = tuple(names)
    n = 6 + len(names)
    m_a = np.zeros((6, n))
    m_a[:, :6] = np.eye(6)
    y, ta = np.asarray(y0, float), 0.0
    info = np.zeros((n, n))
    epochs = np.asarray(epochs_s, float)
    while ta < epochs[-1]:
        tb = min(ta + chunk_s, epochs[-1])
        sel = epochs[(epochs > ta) & (epochs <= tb)]
        sol = propagate_stm(dynamics, y, sel, names, rtol=1e-10, t0_s=ta)
        h = np.einsum("kij,jn->kin", sol.phi, m_a)
        h[:, :, 6:] += sol.sensitivity
        info += np.einsum("kin,kim->nm", h[:, :3], h[:, :3])
        m_a, y, ta = h[-1], sol.y[-1], float(sol.t_s[-1])
    return info / sigma_m**2, m_a


def rate_check(spec: RunSpec, truth, arc_s: float) -> list[dict]:
    """CRLB with the spec's a priori from 1-Hz data and from its normal points.

    Position and velocity are compared at the arc's last epoch, the parameters as they
    are (with the a priori, the bound exists on any arc).

    Parameters
    ----------
    spec : RunSpec
        The run whose model and orbit are used (its dt_s gives the normal points).
    truth : SphericalHarmonics
        The truth field (the reference takes the filter's model at the true values).
    arc_s : float
        Arc [s] (1-Hz epochs: arc_s of them).

    Returns
    -------
    list of dict
        One row per state component: run, arc_s, dt_s, component, true_value, crlb_1hz,
        crlb_normal_points, ratio.
    """
    w = 0.0 if spec.frame == "inertial" else OMEGA_RAD_S
    model = _filter_field(truth, spec)
    dyn = Dynamics(field_forces(model, spec.frame) + sun_forces(spec.filter_extras, spec.frame),
                   w)  # fmt: skip
    y0 = circular_state(spec.radius_m, spec.plane)
    if spec.frame == "inertial":
        y0 = y0 + np.concatenate([[0.0, 0.0, 0.0], np.cross([0.0, 0.0, OMEGA_RAD_S], y0[:3])])
    names = tuple(spec.estimate)
    np_epochs = np.arange(spec.dt_s, arc_s + 0.5 * spec.dt_s, spec.dt_s)
    p0_inv = np.diag(1.0 / np.square(_apriori_sigmas(spec)))
    bounds = []
    for epochs, sigma in ((np.arange(1.0, np_epochs[-1] + 0.5), SIGMA_1HZ_M),
                          (np_epochs, normal_point_sigma_m(spec.dt_s))):  # fmt: skip
        j, end = chunked_information(dyn, y0, names, epochs, sigma)
        m = np.eye(len(p0_inv))
        m[:6] = end
        bounds.append(np.sqrt(np.diag(m @ np.linalg.inv(p0_inv + j) @ m.T)))
    s1, sn = bounds
    comps = ("x", "y", "z", "vx", "vy", "vz") + names
    truth_p = [np.nan] * 6 + [
        model.mu_m3_s2 if p == "mu" else coefficient_values(model, [p])[0] for p in names
    ]
    return [
        {"run": spec.name, "arc_s": arc_s, "dt_s": spec.dt_s, "component": c,
         "true_value": v, "crlb_1hz": a, "crlb_normal_points": b, "ratio": b / a}
        for c, v, a, b in zip(comps, truth_p, s1, sn, strict=True)
    ]  # fmt: skip


def _apriori_sigmas(spec: RunSpec) -> np.ndarray:
    """The spec's a-priori sigmas (n,) in state order."""
    par = [spec.sigma_mu0 if p == "mu" else spec.sigma_c0 for p in spec.estimate]
    return np.array([spec.sigma_r0_m] * 3 + [spec.sigma_v0_m_s] * 3 + par)


__all__ = ["chunked_information", "rate_check"]
