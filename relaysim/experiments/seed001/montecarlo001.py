"""Seed 001's Monte Carlo members: the EKF on a perturbed truth, survey and stable orbit.

A member starts at an epoch t0 of the arc (just before FBM 1) where the linear covariance
analysis has the true covariance P_t and the filter's P_f. The truth is the reference
there and then gets the truth's process noise (a draw from Q_truth(dt) after every step,
the discrete white-noise acceleration the LinCov adds) and every burn's execution error
(N(0, (1 mm/s)^2) per axis on top of the nominal delta-v); it is propagated by the
same kernel as the filter (:class:`~.kernel.NereusPropagator`). The filter's a priori
is the reference plus a draw from P_t (the error of a filter that has flown the approach)
with covariance P_f. This is the paper's "perturbations introduced by sampling the
a-priori covariance and the addition of process noise", the draw put on the filter's
side so that the truth stays on the designed orbit.

The iterated EKF (:class:`relaysim.estimation.ekf.ExtendedKalmanFilter`, q_filter, no
gate, :data:`ITERATIONS`) takes every datum in time order: DSN data simulated exactly
from the truth (light time, :func:`~.tracking.dsn_values`) and predicted by
:class:`~.tracking.LinearisedMeasurement`; an image is two angles in a camera pointed at
Nereus from the filter's own prediction (:func:`camera_image`,
:class:`relaysim.estimation.observables.CameraAngles` with its boresight along the
predicted line of sight, angles wrapped), simulated from the truth in that frame. A burn
is :meth:`~relaysim.estimation.kalman.SequentialFilter.maneuver` (nominal delta-v,
execution covariance added).

The camera is not pointed along the reference's line of sight (as the LinCov's partials
are, on the reference): every member's truth drifts along the 500 m orbit away from the
reference, by up to 180 deg of phase within the week (a 1 mm/s execution error at OIM
changes the 0.06 m/s orbit's period by ~5 %, ~11 revolutions), and with Nereus more than
90 deg off such a boresight one angle crosses atan2's cut at +-pi (a 2 pi residual taken
for information threw seed 1 26 km off) and the other measures the line of sight on a
lever shorter than the range (36 m instead of 573 m for seed 1 at day 46.67, 92 deg off:
16 times the information of a camera).

The member reports its error and covariance at the arc's report epochs (the hourly grid,
the images and the burns) as a :class:`~relaysim.estimation.ensemble.CaseRun`, and the
NIS of every datum by kind.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...estimation.ekf import ExtendedKalmanFilter
from ...estimation.ensemble import CaseRun
from ...estimation.lincov import maneuver_covariance
from ...estimation.models import Observation
from ...estimation.observables import CameraAngles
from ...estimation.process_noise import WhiteNoiseAcceleration
from .reference import Reference, propagator
from .setup import STATE_NAMES, Seed001Setup
from .tracking import LinearisedMeasurement, Tracking, dsn_values, geometry

ITERATIONS = 5
"""Linearisations per update (the iterated EKF): at 500 m a prior 20-50 m off bends the
OpNav angle by ~|d|^2 / r ~ 1 m, 80 times its 1.25 cm noise; the DSN data are linear
(their iterations stop at once)."""


DIVERGED_SIGMAS = 20.0
"""A member whose position error exceeds this many of its filter's sigmas has diverged."""


@dataclass(frozen=True)
class MemberInput:
    """What every member shares (picklable).

    Parameters
    ----------
    setup : Seed001Setup
        The DRM.
    ref : Reference
        The burns.
    tracking : Tracking
        The arc from t0 (its data on the reference).
    p_true : ndarray (8, 8)
        The spread of the filter's error at t0.
    p_formal : ndarray (8, 8)
        The filter's covariance at t0.
    report_s : ndarray (R,)
        Epochs of the arc at which the member reports.
    x_start : ndarray (8,)
        The reference state at t0 (after any burn at t0).
    """

    setup: Seed001Setup
    ref: Reference
    tracking: Tracking
    p_true: np.ndarray
    p_formal: np.ndarray
    report_s: np.ndarray
    x_start: np.ndarray


def _truth(inp: MemberInput, rng) -> np.ndarray:
    """The true states (K, 8) at the arc's epochs."""
    tr, setup = inp.tracking, inp.setup
    prop = propagator(setup)
    q = WhiteNoiseAcceleration(setup.q_truth_m2_s3, 6)
    burns = {tb: dv for _, tb, dv in inp.ref.burns}
    x, t = inp.x_start.copy(), tr.t0_s
    out = np.empty((len(tr.epochs), 8))
    for k, t_k in enumerate(tr.epochs):
        x = prop.states(t, x, [t_k])[0]
        chol = np.linalg.cholesky(q(t_k - t) + 1e-30 * np.eye(6))
        x[:6] += chol @ rng.standard_normal(6)
        if t_k in burns:
            x[3:6] += burns[t_k] + setup.maneuver_sigma_m_s * rng.standard_normal(3)
        out[k], t = x, t_k
    return out


@dataclass(frozen=True)
class _Image:
    """An image to be taken at t_s: its noise drawn in advance (the camera's pointing
    depends on the filter, so its angles are formed when the filter reaches t_s)."""

    t_s: float
    noise: np.ndarray


def camera_image(t_s, r_pointing_m, x_true, sigma_rad, noise) -> Observation:
    """An OpNav image of Nereus' centre by a camera pointed at the predicted position.

    Parameters
    ----------
    t_s : float
        Epoch [s].
    r_pointing_m : ndarray (3,)
        The position the camera is pointed from (the filter's prediction) [m]: the
        boresight is the predicted line of sight -r / |r|.
    x_true : ndarray (>= 6,)
        The true state.
    sigma_rad : float
        Noise per angle [rad].
    noise : ndarray (2,)
        Standard normal draws, scaled by ``sigma_rad``.

    Returns
    -------
    Observation
        The two angles of the true line of sight in that camera, with the model
        (name "optical") the filter predicts them by.
    """
    model = CameraAngles(-np.asarray(r_pointing_m, dtype=float)[:3], sigma_rad, name="optical")
    z = model.predict(t_s, x_true) + model.sigma * np.asarray(noise, dtype=float)
    return Observation(t_s, z, model)


def _observations(inp: MemberInput, truth: np.ndarray, rng):
    """Per epoch index, the DSN observations simulated from the truth and the images."""
    tr, setup = inp.tracking, inp.setup
    g = geometry(setup)
    k_of = np.searchsorted(tr.epochs, tr.t_s)
    z = np.full(len(tr.t_s), np.nan)
    for kind in ("dsn_range", "dsn_doppler", "ddor"):
        for site in np.unique(tr.site[tr.kind == kind]):
            rows = np.nonzero((tr.kind == kind) & (tr.site == site))[0]
            key = tuple(site.split("-")) if kind == "ddor" else site
            x = truth[k_of[rows]]
            z[rows] = dsn_values(g, kind, key, tr.t_s[rows], x[:, :3], x[:, 3:6],
                                 setup.doppler_count_s, gradient=False)[0]  # fmt: skip
    z = z + tr.sigma * rng.standard_normal(len(z))
    per_epoch: dict[int, list] = {}
    j = 0
    while j < len(tr.t_s):
        k, kind = int(k_of[j]), tr.kind[j]
        if kind == "optical":
            per_epoch.setdefault(k, []).append(_Image(tr.t_s[j], rng.standard_normal(2)))
            j += 2
            continue
        model = LinearisedMeasurement(kind, tr.states[k], tr.z_ref[j], tr.h[j], tr.sigma[j])
        per_epoch.setdefault(k, []).append(Observation(tr.t_s[j], np.array([z[j]]), model))
        j += 1
    return per_epoch


def run_member(inp: MemberInput, seed: int) -> tuple[CaseRun, dict]:
    """One member: truth, data, the EKF, its errors at the report epochs.

    Parameters
    ----------
    inp : MemberInput
        The shared input.
    seed : int
        The member's seed.

    Returns
    -------
    run : CaseRun
        Errors and covariances at ``inp.report_s`` (NIS not per report epoch: NaN; the
        true states in ``message``-free form are returned beside).
    nis : dict
        Per measurement kind, (sum of NIS, number of data); and "truth": the true
        states (R, 8) at the report epochs.
    """
    rng = np.random.default_rng(seed)
    tr, setup = inp.tracking, inp.setup
    truth = _truth(inp, rng)
    obs = _observations(inp, truth, rng)
    x0 = inp.x_start + np.linalg.cholesky(inp.p_true) @ rng.standard_normal(8)
    filt = ExtendedKalmanFilter(propagator(setup),
                                WhiteNoiseAcceleration(setup.q_filter_m2_s3, 8),
                                gate_probability=None, store_covariance=False,
                                iterations=ITERATIONS)  # fmt: skip
    filt.reset(tr.t0_s, x0, inp.p_formal)
    burns = {tb: dv for _, tb, dv in inp.ref.burns}
    m = maneuver_covariance(8, setup.maneuver_sigma_m_s)
    report = set(np.asarray(inp.report_s).tolist())
    t_out, err, cov, true_out = [], [], [], []
    nis: dict[str, list] = {}
    for k, t_k in enumerate(tr.epochs):
        if t_k in burns:
            filt.maneuver(t_k, burns[t_k], m)
        for o in obs.get(k, []):
            if isinstance(o, _Image):
                filt.predict(o.t_s)
                o = camera_image(o.t_s, filt.x, truth[k], setup.opnav_sigma_rad, o.noise)
            rec = filt.update(o)
            s = nis.setdefault(o.model.name, [0.0, 0])
            s[0] += rec.nis
            s[1] += 1
        if t_k in report:
            filt.predict(t_k)
            t_out.append(t_k)
            err.append(filt.x - truth[k])
            cov.append(filt.P.copy())
            true_out.append(truth[k])
    n = len(t_out)
    err_a, cov_a = np.array(err).reshape(n, 8), np.array(cov).reshape(n, 8, 8)
    status, message = "ok", "ok"
    pos = np.linalg.norm(err_a[:, :3], axis=1)
    lost = np.nonzero(
        pos > DIVERGED_SIGMAS * np.sqrt(np.trace(cov_a[:, :3, :3], axis1=1, axis2=2))
    )[0]
    if len(lost):  # kept out of the ensemble statistics, listed with its epoch
        status = "diverged"
        message = (
            f"position error {pos[lost[0]]:.3g} m > {DIVERGED_SIGMAS:g} sigma at day "
            f"{t_out[lost[0]] / 86400:.3f}"
        )
    run = CaseRun(np.array(t_out), STATE_NAMES, err_a, cov_a, np.full(n, np.nan), np.ones(n),
                  np.zeros(n, dtype=bool), status, message, seed)  # fmt: skip
    nis_out = {k: (v[0], v[1]) for k, v in nis.items()}
    nis_out["truth"] = np.array(true_out)
    return run, nis_out


__all__ = ["MemberInput", "camera_image", "run_member"]
