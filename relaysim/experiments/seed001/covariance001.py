"""Seed 001's linear covariance analysis and Cramér-Rao bounds along the reference.

:func:`mission_lincov` runs :func:`relaysim.estimation.lincov.linear_covariance` over an
arc: the filter with q_filter and the truth with q_truth (Fig. 10's mistuning), the
manoeuvres' 1 mm/s execution errors known to both; its partitions are those of the
true covariance (Figs. 5, 7, 10). The formal covariance's own partitions come from the
same run with the truth replaced by the filter's model (then true = formal).

:func:`information_bound` is the Cramér-Rao bound of the same data: the Fisher
information J = sum (H_k Phi(t_k, t0))^T R^-1 (H_k Phi(t_k, t0)) from the same partials
on the reference, mapped to t0, with and without the a priori
(:func:`relaysim.estimation.information.cramer_rao_bound`), then mapped to the epoch
asked. It has no process noise and no execution errors, both of which only add
uncertainty, so it bounds any filter from below; the Kalman filter tuned to the truth's
q (a LinCov run with q_filter = q_truth) is the tighter bound of the stochastic problem.
"""

from __future__ import annotations

import numpy as np

from ...estimation.information import cramer_rao_bound
from ...estimation.lincov import LinCovStep, linear_covariance, maneuver_covariance
from ...estimation.process_noise import WhiteNoiseAcceleration
from .reference import Reference
from .setup import STATE_NAMES, Seed001Setup
from .tracking import Tracking


def lincov_steps(setup: Seed001Setup, ref: Reference, tr: Tracking, q_truth, q_filter):
    """LinCov steps of an arc: Phi, Q(dt) of truth and filter, the data, the burns.

    Parameters
    ----------
    setup : Seed001Setup
        The DRM (execution error).
    ref : Reference
        The burns.
    tr : Tracking
        The arc.
    q_truth, q_filter : float
        White-noise acceleration PSDs [m^2/s^3].

    Returns
    -------
    list of LinCovStep
        One per epoch of the arc.
    """
    qt, qf = WhiteNoiseAcceleration(q_truth, 8), WhiteNoiseAcceleration(q_filter, 8)
    a = np.searchsorted(tr.t_s, tr.epochs, side="left")
    b = np.searchsorted(tr.t_s, tr.epochs, side="right")
    burns = {tb for _, tb, _ in ref.burns}
    m = maneuver_covariance(8, setup.maneuver_sigma_m_s)
    steps, prev = [], tr.t0_s
    for k, t in enumerate(tr.epochs):
        dt, prev = t - prev, t
        h = tr.h[a[k] : b[k]] if b[k] > a[k] else None
        r = np.diag(tr.sigma[a[k] : b[k]] ** 2) if h is not None else None
        steps.append(LinCovStep(float(t), tr.phi[k], qt(dt), qf(dt), h, r, None,
                                m if t in burns else None, None))  # fmt: skip
    return steps


def mission_lincov(setup, ref, tr, p0_truth, p0_filter=None, q_truth=None, q_filter=None):
    """Formal and true covariances with the true covariance's partitions along an arc.

    Parameters
    ----------
    setup : Seed001Setup
        The DRM.
    ref : Reference
        The burns.
    tr : Tracking
        The arc.
    p0_truth : ndarray (8, 8)
        The spread of the error at the arc's start.
    p0_filter : ndarray (8, 8), optional
        The filter's covariance there (default ``p0_truth``).
    q_truth, q_filter : float, optional
        PSDs [m^2/s^3] (default the set-up's).

    Returns
    -------
    LinCovResult
        Per epoch of the arc.
    """
    q_truth = setup.q_truth_m2_s3 if q_truth is None else q_truth
    q_filter = setup.q_filter_m2_s3 if q_filter is None else q_filter
    return linear_covariance(p0_truth, lincov_steps(setup, ref, tr, q_truth, q_filter), p0_filter)


def cumulative_phi(tr: Tracking) -> np.ndarray:
    """Phi(t_k, t0) (K, 8, 8) at every epoch of the arc.

    Parameters
    ----------
    tr : Tracking
        The arc.

    Returns
    -------
    ndarray (K, 8, 8)
        The products of the step matrices.
    """
    out = np.empty_like(tr.phi)
    acc = np.eye(8)
    for k in range(len(tr.epochs)):
        acc = tr.phi[k] @ acc
        out[k] = acc
    return out


def information_bound(tr: Tracking, p0: np.ndarray, cut_s, phi_cum=None) -> list[dict]:
    """Cramér-Rao bounds at several epochs from the data before each.

    Parameters
    ----------
    tr : Tracking
        The arc (data and Phi on the reference).
    p0 : ndarray (8, 8)
        The a priori at the arc's start.
    cut_s : sequence of float
        Epochs of the arc [s]; each bound uses the data at or before it.
    phi_cum : ndarray (K, 8, 8), optional
        :func:`cumulative_phi` (computed if not given).

    Returns
    -------
    list of dict
        Per cut: "t_s", "result" (CramerRaoResult at t0), "with_apriori" and "data_only"
        covariances mapped to the cut (8, 8) (the data-only one a pseudo-inverse when
        rank-deficient).
    """
    phi_cum = cumulative_phi(tr) if phi_cum is None else phi_cum
    k_of = np.searchsorted(tr.epochs, tr.t_s)
    w = (tr.h / tr.sigma[:, None])[:, None, :] @ phi_cum[k_of]  # (M, 1, 8) rows at t0
    rows = w[:, 0, :]
    out = []
    for t in cut_s:
        keep = tr.t_s <= t
        info = rows[keep].T @ rows[keep]
        res = cramer_rao_bound(info, p0, STATE_NAMES)
        k = int(np.searchsorted(tr.epochs, t))
        phi = phi_cum[k] if k < len(tr.epochs) and tr.epochs[k] == t else np.eye(8)
        out.append({
            "t_s": float(t),
            "result": res,
            "with_apriori": phi @ res.covariance_with_apriori @ phi.T,
            "data_only": phi @ res.covariance @ phi.T,
        })  # fmt: skip
    return out


def vnb_matrix(state: np.ndarray) -> np.ndarray:
    """Rows V, N, B (3, 3) of the velocity-normal-binormal frame of a state.

    Parameters
    ----------
    state : ndarray (>= 6,)
        [r, v, ...] [m, m/s].

    Returns
    -------
    ndarray (3, 3)
        V = v/|v|, N = r x v / |r x v|, B = V x N.
    """
    r, v = state[:3], state[3:6]
    big_v = v / np.linalg.norm(v)
    n = np.cross(r, v)
    n = n / np.linalg.norm(n)
    return np.vstack([big_v, n, np.cross(big_v, n)])


def vnb_sigma(states: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """Position sigmas along V, N, B (K, 3) [m] of covariances (K, 8, 8).

    Parameters
    ----------
    states : ndarray (K, 8)
        Reference states.
    cov : ndarray (K, 8, 8)
        Covariances.

    Returns
    -------
    ndarray (K, 3)
        sqrt of the diagonal of T C_rr T^T.
    """
    out = np.empty((len(states), 3))
    for k in range(len(states)):
        t = vnb_matrix(states[k])
        out[k] = np.sqrt(np.diag(t @ cov[k, :3, :3] @ t.T))
    return out


__all__ = [
    "cumulative_phi",
    "information_bound",
    "lincov_steps",
    "mission_lincov",
    "vnb_matrix",
    "vnb_sigma",
]
