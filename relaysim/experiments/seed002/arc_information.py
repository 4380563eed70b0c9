"""The information an arc of position measurements holds, and what it predicts.

For an arc of position measurements z_k = r(t_k) + noise (sigma per axis, isotropic, so
the frame of the positions does not matter) the Fisher information about the state at
t0, x0 = [r0, v0, p], is J = sum_k H_kᵀ H_k / sigma², H_k = d r(t_k) / d x0 (3, n),
taken along the reference: the filter's own model started from the truth at its true
parameter values. Two ways to get H_k:

- ``"stm"``: the variational equations, Phi and the parameter sensitivity
  (:func:`~relaysim.physics.dynamics.propagate_stm`, the EKF's partials);
- ``"fd"``: central differences of 2n + 1 trajectories integrated together in one ODE
  (:func:`~relaysim.physics.dynamics.propagate_points`, the UKF's machinery; all share
  the integrator's steps, so their differences are smooth), for the long states of the
  coefficient experiments where the variational equations cost 20x more.

Beside J the arc gives, linearly (the first Gauss-Newton step of a batch fit, which a
Kalman filter without process noise equals at the arc's end):

- the bias from a model error: Λ⁻¹ Σ H_kᵀ (r_truth(t_k) − r_ref(t_k)) / sigma², the
  noise-free residuals of the truth against the reference (an unmodelled Sun, a
  truncated field);
- the pull of the a priori: Λ⁻¹ P0⁻¹ (x̄0 − x0),

with Λ = P0⁻¹ + J (or J alone: the data without the a priori).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...estimation.information import cramer_rao_bound
from ...physics.dynamics import propagate_points, propagate_stm

FD_STEPS = {"position": 1.0, "velocity": 1e-4, "mu": 1.0, "coefficient": 1e-5}
"""Central-difference steps: m, m/s, m^3/s^2 and the coefficients' [-]."""


@dataclass(frozen=True)
class ArcInformation:
    """The information of an arc about x(t0), and the model error's normal vector.

    Parameters
    ----------
    information : ndarray (n, n)
        J = Σ HᵀH / sigma² about x(t0) [state units^-2].
    model_normal : ndarray (n,)
        Σ Hᵀ (r_truth − r_ref) / sigma² (zeros without truth positions).
    end_map : ndarray (6, n)
        d y(t_end) / d x(t0): maps x(t0)'s errors to the last epoch's r, v.
    reference_m : ndarray (T, 3)
        The reference positions at the epochs [m].
    method : str
        "stm" or "fd".
    """

    information: np.ndarray
    model_normal: np.ndarray
    end_map: np.ndarray
    reference_m: np.ndarray
    method: str


def _fd_steps(names) -> np.ndarray:
    h = [FD_STEPS["position"]] * 3 + [FD_STEPS["velocity"]] * 3
    h += [FD_STEPS["mu"] if p == "mu" else FD_STEPS["coefficient"] for p in names]
    return np.array(h)


def arc_information(
    dynamics,
    x_ref: np.ndarray,
    names,
    epochs_s: np.ndarray,
    sigma_m: float,
    truth_m: np.ndarray | None = None,
    method: str = "stm",
    rtol: float = 1e-9,
) -> ArcInformation:
    """J and the model-error normal vector of position measurements along a reference.

    Parameters
    ----------
    dynamics : Dynamics
        The filter's model in its frame, built with the true values of ``names`` as its
        nominal ones (the reference).
    x_ref : ndarray (n,)
        The true state at t = 0, [r, v, p] in the dynamics' frame.
    names : sequence of str
        The P estimated parameters (n = 6 + P), owned by the dynamics' forces.
    epochs_s : ndarray (T,)
        Measurement epochs [s], increasing, > 0.
    sigma_m : float
        Noise per axis [m].
    truth_m : ndarray (T, 3), optional
        The true positions at the epochs in the same frame [m] (for the model error).
    method : str, default "stm"
        "stm" (variational equations) or "fd" (stacked central differences).
    rtol : float, default 1e-9
        Integrator tolerance.

    Returns
    -------
    ArcInformation
        J, the normal vector, the end map and the reference positions.
    """
    names = tuple(names)
    n = 6 + len(names)
    epochs = np.asarray(epochs_s, dtype=float)
    if method == "stm":
        sol = propagate_stm(dynamics, x_ref[:6], epochs, names, rtol=rtol)
        h_all = np.concatenate([sol.phi, sol.sensitivity], axis=2)  # (T, 6, n)
        ref = sol.y[:, :3]
    elif method == "fd":
        h = _fd_steps(names)
        pts = np.vstack([x_ref + np.diag(h), x_ref - np.diag(h), x_ref[None]])
        h_all = np.empty((len(epochs), 6, n))
        ref = np.empty((len(epochs), 3))
        t_prev = 0.0
        for k, t in enumerate(epochs):
            pts[:, :6] = propagate_points(dynamics, t_prev, t, pts[:, :6], names,
                                          pts[:, 6:] if names else None, rtol=rtol,
                                          first_step_s=t - t_prev)  # fmt: skip
            h_all[k] = ((pts[:n, :6] - pts[n : 2 * n, :6]) / (2.0 * h)[:, None]).T
            ref[k] = pts[-1, :3]
            t_prev = t
    else:
        raise ValueError(f"unknown information method {method!r}; valid: stm, fd")
    hp = h_all[:, :3, :]
    info = np.einsum("kin,kim->nm", hp, hp) / sigma_m**2
    normal = np.zeros(n)
    if truth_m is not None:
        normal = np.einsum("kin,ki->n", hp, np.asarray(truth_m) - ref) / sigma_m**2
    return ArcInformation(0.5 * (info + info.T), normal, h_all[-1], ref, method)


@dataclass(frozen=True)
class ArcPrediction:
    """What the linearised arc predicts at its last epoch, per state component.

    Every array is (n,): position and velocity at the last epoch, parameters as they
    are (constants).

    Parameters
    ----------
    crlb_data : ndarray (n,)
        sqrt(diag J⁻¹): the bound from the data alone (inf where J is rank-deficient).
    crlb_apriori : ndarray (n,)
        sqrt(diag (P0⁻¹ + J)⁻¹): the bound with the a priori.
    bias_model : ndarray (n,)
        Λ⁻¹ (model normal) with the a priori: the error the model error alone causes.
    bias_model_data : ndarray (n,)
        J⁻¹ (model normal): the same without the a priori.
    bias_prior : ndarray (n,)
        Λ⁻¹ P0⁻¹ (x̄0 − x0): the a priori's pull.
    status : str
        The bound's status ("ok" or "rank-deficient").
    rank : int
        Rank of J.
    condition : float
        Condition number of J (unit diagonal).
    """

    crlb_data: np.ndarray
    crlb_apriori: np.ndarray
    bias_model: np.ndarray
    bias_model_data: np.ndarray
    bias_prior: np.ndarray
    status: str
    rank: int
    condition: float


def _to_end(vec_or_cov: np.ndarray, end_map: np.ndarray) -> np.ndarray:
    """Map a vector (n,) or a covariance (n, n) at t0 to the last epoch."""
    n = end_map.shape[1]
    m = np.eye(n)
    m[:6] = end_map
    if vec_or_cov.ndim == 1:
        return m @ vec_or_cov
    return m @ vec_or_cov @ m.T


def predict(info: ArcInformation, p0: np.ndarray, prior_error: np.ndarray, names) -> ArcPrediction:
    """Bounds and linear biases at the arc's last epoch.

    Parameters
    ----------
    info : ArcInformation
        The arc.
    p0 : ndarray (n, n)
        The filter's a-priori covariance.
    prior_error : ndarray (n,)
        x̄0 − x0, the a priori's error.
    names : sequence of str
        All n state names.

    Returns
    -------
    ArcPrediction
        The bounds and biases.
    """
    j = info.information
    crb = cramer_rao_bound(j, p0, names)
    lam_inv = crb.covariance_with_apriori
    sig_data = np.sqrt(np.abs(np.diag(_to_end(crb.covariance, info.end_map))))
    if crb.status != "ok":
        sig_data = np.where(np.isin(names, crb.unobservable), np.inf, sig_data)
    p0_inv = np.linalg.inv(p0)
    return ArcPrediction(
        crlb_data=sig_data,
        crlb_apriori=np.sqrt(np.diag(_to_end(lam_inv, info.end_map))),
        bias_model=_to_end(lam_inv @ info.model_normal, info.end_map),
        bias_model_data=_to_end(crb.covariance @ info.model_normal, info.end_map),
        bias_prior=_to_end(lam_inv @ (p0_inv @ prior_error), info.end_map),
        status=crb.status,
        rank=crb.rank,
        condition=crb.condition,
    )


__all__ = ["FD_STEPS", "ArcInformation", "ArcPrediction", "arc_information", "predict"]
