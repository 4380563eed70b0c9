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

:func:`expected_nis` is the LinCov prediction of the Monte Carlo's NIS: a datum's
innovation has the filter's covariance S_f = H P_f H^T + R_f and the true covariance
S_t = H P_t H^T + R_t (P_f, P_t the formal and true covariances before it), so
E[NIS] = E[y^T S_f^-1 y] = tr(S_f^-1 S_t), its dimension m when the filter's model is
the truth's and below m for a filter with more process noise than the truth (it weights
the data more than it should, so its innovations are smaller than it thinks). It also
gives the variance of a kind's NIS sum, the innovations' correlation in time included
(a mistuned filter's innovations are not white), for the band of the members' mean.
"""

from __future__ import annotations

import numpy as np

from ...estimation.covariance import joseph_update, symmetrize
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
    return linear_covariance(p0_truth, _arc_steps(setup, ref, tr, q_truth, q_filter), p0_filter)


def _arc_steps(setup, ref, tr, q_truth, q_filter) -> list[LinCovStep]:
    """:func:`lincov_steps` with the set-up's PSDs where q_truth or q_filter is None."""
    q_truth = setup.q_truth_m2_s3 if q_truth is None else q_truth
    q_filter = setup.q_filter_m2_s3 if q_filter is None else q_filter
    return lincov_steps(setup, ref, tr, q_truth, q_filter)


def data_blocks(tr: Tracking) -> list[list[tuple[str, slice]]]:
    """The data of each epoch of an arc as the members process them, in their order.

    Parameters
    ----------
    tr : Tracking
        The arc.

    Returns
    -------
    list of list of (str, slice)
        Per epoch, (kind, rows of that epoch's H) per datum: a DSN datum one row, an
        image its two rows (as :func:`~.montecarlo001.run_member` updates on them).
    """
    a = np.searchsorted(tr.t_s, tr.epochs, side="left")
    b = np.searchsorted(tr.t_s, tr.epochs, side="right")
    out = []
    for k in range(len(tr.epochs)):
        blocks, j = [], 0
        while j < b[k] - a[k]:
            kind = str(tr.kind[a[k] + j])
            m = 2 if kind == "optical" else 1
            blocks.append((kind, slice(j, j + m)))
            j += m
        out.append(blocks)
    return out


def expected_nis(p0_truth, steps, blocks, p0_filter=None) -> dict[str, dict]:
    """LinCov expectation and variance of the NIS of the data, summed by kind.

    The recursion of :func:`relaysim.estimation.lincov.linear_covariance` (the filter's
    gain from its formal covariance, the true covariance updated with that gain), with
    the data of an epoch taken one at a time, in the members' order. For datum i, before
    its update, S_f = H P_f H^T + R_f, S_t = H P_t H^T + R_t, A = S_f^-1 and

        E[NIS_i] = tr(A_i S_t),   Var[NIS_i] = 2 tr((A_i S_t)^2)

    (y ~ N(0, S_t): y^T A y has that mean and variance). The innovations of a filter whose
    model is not the truth's are correlated in time, so the variance of a kind's NIS sum
    also has Cov(NIS_i, NIS_j) = 2 tr(A_j C_ji A_i C_ij), C_ji = Cov(y_j, y_i) = -H_j G_i,
    where G_i = Cov(e, y_i) of the error e = x_hat - x is -(I - K H) P_t H^T + K R_t just
    after datum i and then goes through Phi and every later (I - K H). The sum over the
    earlier data i is tr(A_j H_j W H_j^T) with W = sum_i G_i A_i G_i^T, one (n, n) matrix
    per kind carried like a covariance (no noise added). For the filter with the truth's
    model G_i = 0 (white innovations): mean m and variance 2 m per datum of dimension m.

    Parameters
    ----------
    p0_truth : array_like (n, n)
        The spread of the filter's error at the start.
    steps : sequence of LinCovStep
        The epochs (:func:`lincov_steps`).
    blocks : sequence of list of (str, slice)
        Per step, (kind, rows of its ``h``) of each datum (:func:`data_blocks`).
    p0_filter : array_like (n, n), optional
        The filter's covariance there (default ``p0_truth``).

    Returns
    -------
    dict of str to dict
        Per kind: "n" (data), "dim" (of one datum), "sum" (of E[NIS]), "var" (the
        variance of the NIS sum, the innovations' correlation included) and "var_white"
        (its diagonal part, the variance were the innovations independent).
    """
    p_t = symmetrize(np.array(p0_truth, dtype=float))
    p_f = p_t.copy() if p0_filter is None else symmetrize(np.array(p0_filter, dtype=float))
    eye = np.eye(p_t.shape[0])
    out: dict[str, dict] = {}
    w: dict[str, np.ndarray] = {}  # per kind: sum_i G_i A_i G_i^T
    for step, blk in zip(steps, blocks, strict=True):
        phi = np.asarray(step.phi, dtype=float)
        p_t, p_f = phi @ p_t @ phi.T, phi @ p_f @ phi.T
        w = {kind: phi @ v @ phi.T for kind, v in w.items()}
        for truth, filt in ((step.q_truth, step.q_filter),
                            (step.maneuver_truth, step.maneuver_filter)):  # fmt: skip
            if truth is not None:
                p_t = p_t + truth
            filt = truth if filt is None else filt
            if filt is not None:
                p_f = p_f + filt
        if not blk:
            continue
        h_all = np.asarray(step.h, dtype=float)
        r_t_all = np.asarray(step.r_truth, dtype=float)
        r_f_all = r_t_all if step.r_filter is None else np.asarray(step.r_filter, dtype=float)
        for kind, rows in blk:
            h = h_all[rows]
            r_t, r_f = r_t_all[rows, rows], r_f_all[rows, rows]
            a_f = np.linalg.inv(h @ p_f @ h.T + r_f)
            m = a_f @ (h @ p_t @ h.T + r_t)  # S_f^-1 S_t
            acc = out.setdefault(kind, {"n": 0, "dim": h.shape[0], "sum": 0.0, "var": 0.0,
                                        "var_white": 0.0})  # fmt: skip
            white = 2.0 * float(np.trace(m @ m))
            cross = 0.0
            if kind in w:
                cross = 4.0 * float(np.trace(a_f @ h @ w[kind] @ h.T))  # 2 x (i < j pairs)
            acc["n"] += 1
            acc["sum"] += float(np.trace(m))
            acc["var_white"] += white
            acc["var"] += white + cross
            k = p_f @ h.T @ a_f
            i_kh = eye - k @ h
            g = -i_kh @ p_t @ h.T + k @ r_t  # Cov(e after the update, y)
            w = {kd: i_kh @ v @ i_kh.T for kd, v in w.items()}
            w[kind] = w.get(kind, 0.0) + g @ a_f @ g.T
            p_f, p_t = joseph_update(p_f, k, h, r_f), joseph_update(p_t, k, h, r_t)
    return out


def mean_nis_band(expected: dict, n_runs: int, probability: float = 0.95):
    """Band of the mean NIS of one kind over ``n_runs`` independent members.

    The members' NIS sum has mean n_runs * sum and variance n_runs * var
    (:func:`expected_nis`); it is matched to a scaled chi-square of dof = 2 mean^2 /
    variance degrees of freedom (Satterthwaite): n_data * m for the filter with the truth's
    model, whose NIS sum is chi2 of that many. Divided by the number of data, the band of
    the mean.

    Parameters
    ----------
    expected : dict
        One kind of :func:`expected_nis` ("n", "sum", "var").
    n_runs : int
        Members.
    probability : float, default 0.95
        Central probability of the band.

    Returns
    -------
    mean, lo, hi, dof : float
        The expected mean NIS, the band, its degrees of freedom.
    """
    from scipy.stats import chi2

    mean = expected["sum"] / expected["n"]
    dof = 2.0 * n_runs * expected["sum"] ** 2 / expected["var"]
    lo = chi2.ppf(0.5 * (1 - probability), dof) / dof * mean
    hi = chi2.ppf(0.5 * (1 + probability), dof) / dof * mean
    return float(mean), float(lo), float(hi), float(dof)


def rms_ratio_band(cov, n_runs: int, probability: float = 0.95):
    """Band of RMS / sigma for ``n_runs`` errors e ~ N(0, C): one component or an RSS.

    RMS = sqrt(mean |e|^2) over the members, sigma = sqrt(tr C). For one component
    (C 1 x 1) n_runs (RMS / sigma)^2 ~ chi2(n_runs); for an RSS, sum |e|^2 is matched to a
    scaled chi-square of dof = n_runs (tr C)^2 / tr C^2 (Satterthwaite; 3 n_runs for an
    isotropic C, n_runs when one axis dominates).

    Parameters
    ----------
    cov : array_like (d, d) or float
        The covariance of one member's error (a variance for one component).
    n_runs : int
        Members.
    probability : float, default 0.95
        Central probability of the band.

    Returns
    -------
    lo, hi, dof : float
        The band of the ratio and its degrees of freedom.
    """
    from scipy.stats import chi2

    c = np.atleast_2d(np.asarray(cov, dtype=float))
    dof = n_runs * np.trace(c) ** 2 / np.trace(c @ c)
    lo = np.sqrt(chi2.ppf(0.5 * (1 - probability), dof) / dof)
    hi = np.sqrt(chi2.ppf(0.5 * (1 + probability), dof) / dof)
    return float(lo), float(hi), float(dof)


def mission_expected_nis(setup, ref, tr, p0_truth, p0_filter=None, q_truth=None,
                         q_filter=None) -> dict[str, dict]:  # fmt: skip
    """:func:`expected_nis` along an arc, with :func:`mission_lincov`'s arguments.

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
    dict of str to dict
        Per kind, as :func:`expected_nis`.
    """
    steps = _arc_steps(setup, ref, tr, q_truth, q_filter)
    return expected_nis(p0_truth, steps, data_blocks(tr), p0_filter)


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
    "data_blocks",
    "expected_nis",
    "information_bound",
    "lincov_steps",
    "mean_nis_band",
    "mission_expected_nis",
    "mission_lincov",
    "rms_ratio_band",
    "vnb_matrix",
    "vnb_sigma",
]
