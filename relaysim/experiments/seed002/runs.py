"""One seed 002 filter run from a picklable spec: truth, normal points, filter, bounds.

:class:`RunSpec` says everything a run needs in plain values (so that it crosses to a
worker process); :func:`run_spec` builds the truth (the degree-16 field of the mesh with
the spec's Sun forces, in the body frame, by the run's propagator), the measurements
(normal points, :func:`.eros_case.normal_point_sigma_m`), the filter (an EKF in the
inertial frame or a UKF in the rotating one, both from the estimation package), runs
it, and computes beside it the arc's Cramér-Rao bounds and linear biases
(:mod:`.arc_information`). It returns a compact :class:`RunSummary` of arrays.

The filter's model: the truth's coefficients to ``known_degree`` (1 keeps the mesh's
degree-1 terms), the estimated coefficients from the state, everything else of the
truth unmodelled; mu from the state when estimated, else the truth's; and the spec's
filter Sun forces, exactly as in the truth. A priori: position and velocity off by
``dr0_m`` and ``dv0_m_s`` with sigmas ``sigma_r0_m`` and ``sigma_v0_m_s``, mu off by
``dmu0_m3_s2`` with sigma ``sigma_mu0``, coefficients at 0 with sigma ``sigma_c0``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ...estimation.dynamics_propagator import DynamicsPropagator
from ...estimation.ekf import ExtendedKalmanFilter
from ...estimation.observables import PositionObservable
from ...estimation.process_noise import WhiteNoiseAcceleration
from ...estimation.simulation import run_case, simulate_observations, simulate_truth
from ...estimation.state import Parameter, StateLayout
from ...estimation.ukf import UnscentedKalmanFilter
from ...physics.dynamics import Dynamics
from ...physics.harmonics import SphericalHarmonics
from ...physics.parameters import coefficient_term
from .arc_information import arc_information, predict
from .eros_case import (
    MU_M3_S2,
    OMEGA_RAD_S,
    circular_state,
    coefficient_values,
    field_forces,
    normal_point_sigma_m,
    sun_forces,
)
from .filter_trade import eros_body


@dataclass(frozen=True)
class RunSpec:
    """A seed 002 filter run, in plain values.

    Parameters
    ----------
    name : str
        The run's label.
    filter : str, default "ekf"
        "ekf" (inertial frame) or "ukf" (rotating frame).
    radius_m : float, default 100e3
        Circular orbit radius [m].
    plane : str, default "equatorial"
        "equatorial" or "polar".
    duration_s, dt_s : float
        Arc and normal-point interval [s].
    sigma_1hz_m : float, default 10
        Position noise of 1-Hz data [m] (the normal points' is sigma / sqrt(dt)).
    truth_extras, filter_extras : tuple of str
        Sun forces ("sun", "srp") in the truth and in the filter's model.
    estimate : tuple of str
        Estimated parameters ("mu", "C_n_m", "S_n_m").
    known_degree : int, default 4
        The filter knows the truth's coefficients to this degree (others: estimated or 0).
    dr0_m, dv0_m_s : tuple of float
        Initial position and velocity error of the filter [m, m/s].
    sigma_r0_m, sigma_v0_m_s : float
        Their a-priori sigmas [m, m/s].
    dmu0_m3_s2, sigma_mu0 : float
        mu's initial error and a-priori sigma [m^3/s^2].
    sigma_c0 : float, default 0.1
        A-priori sigma of every estimated coefficient (a priori value 0).
    q_m2_s3 : float, default 1e-14
        White-noise acceleration PSD of the filter [m^2/s^3].
    seed : int, default 2
        Measurement noise seed.
    information : str, default "auto"
        "stm", "fd", "none" or "auto" (stm up to 10 states, else fd).
    truth_degree : int, optional
        Cut the truth at this degree (default: the full degree 16), e.g. to measure a
        filter's truncation bias as the difference of two runs on the same noise.
    truth_mesh : str, optional
        Derive the truth from this bundled mesh instead (default: the 7,790-facet one's
        field, as given); :func:`run_spec_arrays` derives it at the given truth's
        reference radius (:func:`.eros_case.mesh_truth_field`).
    """

    name: str
    filter: str = "ekf"
    radius_m: float = 100e3
    plane: str = "equatorial"
    duration_s: float = 45_000.0
    dt_s: float = 60.0
    sigma_1hz_m: float = 10.0
    truth_extras: tuple = ()
    filter_extras: tuple = ()
    estimate: tuple = ("mu",)
    known_degree: int = 4
    dr0_m: tuple = (100.0, 0.1, -1.0)
    dv0_m_s: tuple = (0.01, 0.01, 0.01)
    sigma_r0_m: float = 100.0
    sigma_v0_m_s: float = 0.01
    dmu0_m3_s2: float = 1350.0
    sigma_mu0: float = 0.1 * MU_M3_S2
    sigma_c0: float = 0.1
    q_m2_s3: float = 1e-14
    seed: int = 2
    information: str = "auto"
    truth_degree: int | None = None
    truth_mesh: str | None = None

    @property
    def frame(self) -> str:
        """The filter's frame: "inertial" for the EKF, "rotating" for the UKF."""
        return "inertial" if self.filter == "ekf" else "rotating"


@dataclass(frozen=True)
class RunSummary:
    """A run's histories, final state and bounds (arrays only: cheap to pickle).

    Parameters
    ----------
    spec : RunSpec
        What was run.
    names : tuple of str
        State component names.
    truth : ndarray (P,)
        True parameter values.
    t_s : ndarray (T,)
        Record epochs [s].
    error, sigma : ndarray (T, n)
        Estimate − truth and the filter's 1 sigma, in the filter's frame.
    status, message : str
        The filter's status and message; "impact"/"escape" of the truth is a status too.
    n_recovered : int
        Steps whose covariance was mended.
    prediction : dict of str to ndarray (n,)
        The arc's crlb_data, crlb_apriori, bias_model, bias_model_data, bias_prior at
        the last epoch (:class:`.arc_information.ArcPrediction`), with status, rank.
    wall_s : dict of str to float
        Wall times of the truth, the filter and the bounds [s].
    """

    spec: RunSpec
    names: tuple
    truth: np.ndarray
    t_s: np.ndarray
    error: np.ndarray
    sigma: np.ndarray
    status: str
    message: str
    n_recovered: int
    prediction: dict = field(default_factory=dict)
    wall_s: dict = field(default_factory=dict)

    def final(self, name: str) -> tuple[float, float]:
        """(error, sigma) of one component at the last record.

        Parameters
        ----------
        name : str
            A state name.

        Returns
        -------
        tuple of float
            Error and 1 sigma [its unit].
        """
        k = self.names.index(name)
        return float(self.error[-1, k]), float(self.sigma[-1, k])


def _filter_field(truth: SphericalHarmonics, spec: RunSpec) -> SphericalHarmonics:
    """The filter's model field at the truth's values of its estimated coefficients."""
    terms = [coefficient_term(p) for p in spec.estimate if p != "mu"]
    degree = max([spec.known_degree] + [n for _, n, _ in terms])
    k = spec.known_degree + 1
    c, s = np.zeros((degree + 1, degree + 1)), np.zeros((degree + 1, degree + 1))
    c[:k, :k], s[:k, :k] = truth.cbar[:k, :k], truth.sbar[:k, :k]
    for kind, n, m in terms:
        (c if kind == "C" else s)[n, m] = (truth.cbar if kind == "C" else truth.sbar)[n, m]
    return SphericalHarmonics(truth.mu_m3_s2, truth.radius_m, c, s, degree, body=truth.body)


def _apriori(spec: RunSpec, truth_params: np.ndarray):
    """(x0 offsets on the parameters, their sigmas) of the filter's a priori."""
    off, sig = [], []
    for name, value in zip(spec.estimate, truth_params, strict=True):
        if name == "mu":
            off.append(spec.dmu0_m3_s2)
            sig.append(spec.sigma_mu0)
        else:
            off.append(-value)  # a priori 0
            sig.append(spec.sigma_c0)
    return np.array(off), np.array(sig)


def run_spec(spec: RunSpec, truth: SphericalHarmonics) -> RunSummary:
    """Run one spec on the truth field.

    Parameters
    ----------
    spec : RunSpec
        The run.
    truth : SphericalHarmonics
        The truth field (degree 16), body frame.

    Returns
    -------
    RunSummary
        Histories, status, bounds and wall times.
    """
    body = eros_body()
    w = OMEGA_RAD_S
    if spec.truth_degree is not None:
        truth = SphericalHarmonics(truth.mu_m3_s2, truth.radius_m, truth.cbar, truth.sbar,
                                   spec.truth_degree, body=truth.body)  # fmt: skip
    walls = {}
    t0 = time.perf_counter()
    names = tuple(spec.estimate)
    model = _filter_field(truth, spec)
    true_p = np.array([MU_M3_S2 if p == "mu" else 0.0 for p in names])
    coef = [k for k, p in enumerate(names) if p != "mu"]
    true_p[coef] = coefficient_values(truth, [names[k] for k in coef])
    off, sig_p = _apriori(spec, true_p)
    layout = StateLayout(spec.frame, tuple(
        Parameter(p, "m^3/s^2" if p == "mu" else "-", v + o, s)
        for p, v, o, s in zip(names, true_p, off, sig_p, strict=True)))  # fmt: skip
    truth_dyn = Dynamics(field_forces(truth, "rotating") + sun_forces(spec.truth_extras,
                                                                      "rotating"), w)  # fmt: skip
    state0 = circular_state(spec.radius_m, spec.plane)
    tr = simulate_truth(body, truth_dyn, state0, spec.duration_s, layout, true_p, rtol=1e-10)
    epochs = np.arange(spec.dt_s, spec.duration_s + 0.5 * spec.dt_s, spec.dt_s)
    epochs = epochs[epochs <= tr.trajectory.t_end_s]
    sigma = normal_point_sigma_m(spec.dt_s, spec.sigma_1hz_m)
    obs_model = PositionObservable(sigma, spec.frame, w)
    rng = np.random.default_rng(spec.seed)
    obs = simulate_observations(tr, [(t, obs_model) for t in epochs], rng)
    walls["truth"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    f_w = 0.0 if spec.frame == "inertial" else w
    dyn = Dynamics(field_forces(model, spec.frame) + sun_forces(spec.filter_extras, spec.frame),
                   f_w)  # fmt: skip
    prop = DynamicsPropagator(dyn, layout, rtol=1e-9)
    q = WhiteNoiseAcceleration(spec.q_m2_s3, layout.n)
    kind = ExtendedKalmanFilter if spec.filter == "ekf" else UnscentedKalmanFilter
    filt = kind(prop, q, gate_probability=None, store_covariance=False)
    x_true0 = tr.state(0.0)
    prior_error = np.concatenate([spec.dr0_m, spec.dv0_m_s, off])
    p0 = np.diag(np.concatenate([[spec.sigma_r0_m**2] * 3, [spec.sigma_v0_m_s**2] * 3,
                                 sig_p**2]))  # fmt: skip
    case = run_case(filt, tr, obs, x_true0 + prior_error, p0, layout)
    t, err = case.errors()
    sig = np.array([r.sigma for r in case.result.records])
    walls["filter"] = time.perf_counter() - t0

    status, message = case.result.status, case.result.message
    if tr.trajectory.status != "ok":
        status, message = tr.trajectory.status, f"truth: {tr.trajectory.status} at {t[-1]:.0f} s"
    pred = {}
    method = spec.information
    if method == "auto":
        method = "stm" if layout.n <= 10 else "fd"
    if method != "none" and len(epochs):
        t0 = time.perf_counter()
        info = arc_information(dyn, x_true0, names, epochs, sigma,
                               truth_m=tr.state(epochs)[:, :3], method=method)  # fmt: skip
        p = predict(info, p0, prior_error, layout.names)
        pred = {k: getattr(p, k) for k in ("crlb_data", "crlb_apriori", "bias_model",
                                           "bias_model_data", "bias_prior")}  # fmt: skip
        pred.update(status=p.status, rank=p.rank, condition=p.condition, method=method)
        walls["bounds"] = time.perf_counter() - t0
    return RunSummary(spec, layout.names, true_p, t, err, sig, status, message,
                      case.result.n_recovered, pred, walls)  # fmt: skip


def run_spec_arrays(spec: RunSpec, cbar: np.ndarray, sbar: np.ndarray, radius_m: float):
    """:func:`run_spec` on a truth given as arrays (a worker's entry point).

    A spec with ``truth_mesh`` runs instead on that mesh's field, derived here (once per
    process) at ``radius_m``.

    Parameters
    ----------
    spec : RunSpec
        The run.
    cbar, sbar : ndarray (17, 17)
        The truth's coefficients.
    radius_m : float
        Its reference radius [m].

    Returns
    -------
    RunSummary
        As :func:`run_spec`.
    """
    from .eros_case import field_from_arrays, mesh_truth_field

    if spec.truth_mesh is not None:
        return run_spec(spec, mesh_truth_field(spec.truth_mesh, radius_m))
    return run_spec(spec, field_from_arrays(cbar, sbar, radius_m, cbar.shape[0] - 1))


__all__ = ["RunSpec", "RunSummary", "run_spec", "run_spec_arrays"]
