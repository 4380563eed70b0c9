"""The navigation filter that consumes a relay orbiter's two-way ranges as they complete.

A :class:`NavigationFilter` estimates one orbiter's state x = [r, v, p] in the
:class:`~relaysim.estimation.navigation_config.NavigationConfig`'s frame from the
ranges to the probes (:class:`~relaysim.estimation.measurements.RangeRecord`), with p
as chosen among

- "mu": the body's GM [m^3/s^2], a priori the dynamics' own value, sigma relative;
- "probe_positions": each probe's body-frame position, states "<probe>_x/_y/_z" [m];
- "transponder_delay": the probes' common delay offset d - d0 [s] (adds c d / 2);
- "range_bias": one range bias [m].

Each range is one :class:`~relaysim.estimation.observables.RelayRange` update at its
tag epoch t_tag: with the "midpoint" tag the instantaneous geometric range at t_tag
equals the light-time range c (t_rx - t_tx - d) / 2 to second order in the exchange
(tests/test_navigation_filter.py measures both sizes), so no light-time solve is made.

The a priori. The truth's kinematics (and mu, probes) plus one draw from the a-priori
covariance P0 (a Generator seeded with ``config.seed``): the draw models how wrong the a
priori is, so the initial error is a sample of N(0, P0) and NEES is meaningful. The
delay offset and the bias are different: their a-priori value is 0, the nominal the
orbiter assumes, and the truth (``true_delay_offset_s``, ``true_range_bias_m``) is
the world's one realisation; NEES stays meaningful while the truth is a plausible draw
of N(0, sigma^2) (a 1 us offset with the default 1 us sigma is 1 sigma).

The range noise is ``range_sigma_m``; a transponder jitter sigma_d unknown to the
orbiter adds c sigma_d / 2 in quadrature (:func:`effective_range_sigma_m`, for the
caller to fold in). The data's information mapped to t0 is accumulated alongside
(:mod:`.navigation_records`) and reported with the result.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..physics.constants import C_M_S
from ..physics.dynamics import Dynamics
from ..physics.parametric import nominal_value
from ..physics.trajectory import body_to_inertial
from . import make_filter
from .consistency import chi2_band, normalized_squared
from .covariance import CovarianceError
from .dsn import DsnDoppler, DsnRange
from .dynamics_propagator import DynamicsPropagator
from .measurements import RangeRecord
from .models import Observation
from .navigation_config import NavigationConfig
from .navigation_records import NavigationResult, NavRecord, observability_report
from .observables import CameraAngles, RelayRange
from .process_noise import WhiteNoiseAcceleration
from .state import Parameter, StateLayout


def effective_range_sigma_m(range_sigma_m: float, jitter_s: float = 0.0) -> float:
    """The range noise with the transponder jitter: sqrt(sigma^2 + (c sigma_d / 2)^2).

    Parameters
    ----------
    range_sigma_m : float
        The ranging noise [m].
    jitter_s : float, default 0.0
        Standard deviation of the delay's jitter, unknown to the orbiter [s].

    Returns
    -------
    float
        The one-way-equivalent range sigma [m].
    """
    return math.hypot(float(range_sigma_m), 0.5 * C_M_S * float(jitter_s))


def _dynamics_mu(dynamics: Dynamics) -> float:
    for force in dynamics.forces:
        if "mu" in force.parameters:
            return nominal_value(force, "mu")
    raise ValueError("navigation: estimate lists 'mu' but no force model of the dynamics has it")


DSN_STATIONS = ("goldstone", "canberra", "madrid")
"""The complexes a DSN point is taken from: the first that sees the orbiter above 10 deg."""

TRACKING_KINDS = ("dsn_range", "dsn_doppler", "camera")
"""Kinds of scheduled tracking beside the relay's ranges."""


@dataclass(frozen=True)
class TrackingItem:
    """One scheduled measurement of the orbiter beside the relay's ranges.

    Parameters
    ----------
    t_s : float
        Its epoch [s].
    kind : str
        One of :data:`TRACKING_KINDS`.
    """

    t_s: float
    kind: str

    def __post_init__(self) -> None:
        if self.kind not in TRACKING_KINDS:
            raise ValueError(f"tracking kind {self.kind!r}: valid {', '.join(TRACKING_KINDS)}")


EDITED_FRACTION_DOUBT = 0.05
"""A run whose gate edited more than this fraction of the ranges is flagged "doubtful":
a consistent filter's gate at probability P edits a fraction 1 - P of good ranges."""

NIS_WINDOW = 100
"""The last ranges whose mean NIS is tested against its chi-square band."""


def consistency_doubt(records, gate_probability: float | None) -> str:
    """Why a navigation run's own statistics doubt it ("" when they do not).

    What the filter can tell without the truth: the fraction of ranges its gate edited
    (above :data:`EDITED_FRACTION_DOUBT`: it has lost the orbit, the classic divergence
    in which every later range looks like an outlier), and the mean NIS of its last
    :data:`NIS_WINDOW` accepted ranges outside the two-sided 99.9 % band of a mean of
    chi-square(1) variables (its covariance disagrees with its residuals).

    Parameters
    ----------
    records : sequence of NavRecord
        The run's records.
    gate_probability : float or None
        The gate's probability (None: no gate).

    Returns
    -------
    str
        "" or the reasons.
    """
    n = len(records)
    if n == 0:
        return ""
    why = []
    edited = sum(r.edited for r in records)
    expected = 0.0 if gate_probability is None else 1.0 - gate_probability
    if edited > max(EDITED_FRACTION_DOUBT, expected) * n:
        why.append(f"the gate edited {edited} of {n} ranges ({100.0 * edited / n:.1f} %)")
    nis = [r.nis for r in records if not r.edited][-NIS_WINDOW:]
    if len(nis) >= 10:
        lo, hi = chi2_band(1, len(nis), 0.999)  # innovations are white: independent
        mean = float(np.mean(nis))
        if not lo <= mean <= hi:
            why.append(
                f"the mean NIS of the last {len(nis)} accepted ranges is {mean:.3g}, outside "
                f"its 99.9 % band [{lo:.3g}, {hi:.3g}]"
            )
    return "; ".join(why)


class NavigationFilter:
    """One orbiter's EKF or UKF on the relay's ranges, with its errors against the truth.

    Parameters
    ----------
    config : NavigationConfig
        Filter, frame, estimated parameters, a-priori sigmas, PSD, gate, seed.
    dynamics : Dynamics
        The equations of motion in ``config.frame`` (spinning at omega for "rotating",
        omega 0 with a body-fixed field for "inertial").
    omega_rad_s : float
        The body's spin rate [rad/s].
    orbiter : str
        The orbiter navigated; ranges of another are refused.
    truth_state_at : callable
        t_s -> the orbiter's true body-frame state (6,) [m, m/s].
    probes : dict of str to ndarray (3,)
        The probes' true body-frame positions [m].
    range_sigma_m : float
        The range noise of the filter's model [m], > 0.
    true_delay_offset_s : float, default 0.0
        The probes' true delay minus the nominal d0 the orbiter subtracts [s].
    true_range_bias_m : float, default 0.0
        The true range bias [m].
    t0_s : float, default 0.0
        Epoch of the a priori [s], not after the first range.
    tracking : sequence of TrackingItem, default ()
        Scheduled DSN points and images of the orbiter (``config``'s sigmas), made from
        the truth with their own noise and taken in time order between the ranges
        (:meth:`update` first takes those before the range, :meth:`finish` the rest).
    dsn_geometry : DsnGeometry, optional
        Stations and Earth; needed when ``tracking`` has DSN points.
    """

    def __init__(
        self,
        config: NavigationConfig,
        dynamics: Dynamics,
        omega_rad_s: float,
        orbiter: str,
        truth_state_at: Callable[[float], np.ndarray],
        probes: dict,
        range_sigma_m: float,
        true_delay_offset_s: float = 0.0,
        true_range_bias_m: float = 0.0,
        t0_s: float = 0.0,
        tracking: Sequence[TrackingItem] = (),
        dsn_geometry=None,
    ):
        if not probes:
            raise ValueError(f"navigation {orbiter!r}: no probes to range")
        if not range_sigma_m > 0.0:
            raise ValueError(f"navigation {orbiter!r}: range_sigma_m must be > 0")
        spin = omega_rad_s if config.frame == "rotating" else 0.0
        if dynamics.omega_rad_s != spin:
            raise ValueError(
                f"navigation {orbiter!r}: frame {config.frame!r} needs dynamics spinning at "
                f"{spin:g} rad/s, got {dynamics.omega_rad_s:g}"
            )
        self.config, self.orbiter, self.omega_rad_s = config, str(orbiter), float(omega_rad_s)
        self.truth_state_at = truth_state_at
        self.probes = {k: np.asarray(v, dtype=float).reshape(3) for k, v in probes.items()}
        params, truth = self._parameters(dynamics, true_delay_offset_s, true_range_bias_m)
        self.layout = StateLayout(config.frame, tuple(params))
        self._truth_parameters = np.array(truth, dtype=float)
        self.models = self._models(float(range_sigma_m))
        """The range model of each probe."""
        self._propagator = DynamicsPropagator(dynamics, self.layout)
        n = self.layout.n
        self.filter = make_filter(
            config.filter,
            self._propagator,
            process_noise=WhiteNoiseAcceleration(config.process_noise_psd_m2_s3, n),
            gate_probability=config.gate_probability,
            store_covariance=False,
            **(
                {"iterations": config.ekf_iterations, "second_order": config.ekf_second_order}
                if config.filter == "ekf"
                else {"alpha": config.ukf_alpha}
            ),
        )
        self.t0_s = float(t0_s)
        self.p0 = self.layout.a_priori_covariance(
            config.a_priori_position_sigma_m, config.a_priori_velocity_sigma_m_s
        )
        rng = np.random.default_rng(config.seed)
        x0 = self.true_state(self.t0_s) + np.sqrt(np.diag(self.p0)) * rng.standard_normal(n)
        for name in ("transponder_delay", "range_bias"):
            if name in self.layout.names:
                x0[self.layout.index(name)] = 0.0  # the nominal: the orbiter's assumption
        self.x0 = x0
        """The a-priori mean at t0."""
        with warnings.catch_warnings():  # W0 < 0 at ukf_alpha < 1 is chosen (the config
            warnings.simplefilter("ignore", RuntimeWarning)  # says why); any covariance
            self.filter.reset(self.t0_s, x0, self.p0)  # mended is counted in the result
        self._accepted: list[tuple[float, object]] = []
        self._tracking = sorted(tracking, key=lambda item: item.t_s)
        self._next_track = 0
        if any(i.kind != "camera" for i in self._tracking) and dsn_geometry is None:
            raise ValueError(f"navigation {orbiter!r}: DSN tracking needs a dsn_geometry")
        self._dsn_geometry = dsn_geometry
        self._dsn_models: dict[tuple[str, str], object] = {}
        self._track_rng = np.random.default_rng([int(config.seed), 1])
        self._information: tuple[int, np.ndarray] | None = None
        self._records: list[NavRecord] = []
        self._failure = ""

    def _parameters(self, dynamics, delay_s, bias_m):
        cfg, params, truth = self.config, [], []
        for item in cfg.estimate:
            if item == "mu":
                mu = _dynamics_mu(dynamics)
                params.append(Parameter("mu", "m^3/s^2", mu, cfg.a_priori_mu_sigma * mu))
                truth.append(mu)
            elif item == "probe_positions":
                for probe, p in self.probes.items():
                    for axis, value in zip("xyz", p, strict=True):
                        params.append(Parameter(f"{probe}_{axis}", "m", float(value),
                                                cfg.a_priori_probe_sigma_m))  # fmt: skip
                        truth.append(float(value))
            elif item == "transponder_delay":
                params.append(Parameter("transponder_delay", "s", 0.0, cfg.a_priori_delay_sigma_s))
                truth.append(float(delay_s))
            else:  # "range_bias" (the config validates the names)
                params.append(Parameter("range_bias", "m", 0.0, cfg.a_priori_bias_sigma_m))
                truth.append(float(bias_m))
        return params, truth

    def _models(self, sigma_m):
        names = self.layout.names
        estimated = "probe_positions" in self.config.estimate

        def index(name):
            return self.layout.index(name) if name in names else None

        return {
            probe: RelayRange(
                probe_b_m=None if estimated else p,
                probe_index=index(f"{probe}_x") if estimated else None,
                sigma_m=sigma_m,
                frame=self.config.frame,
                omega_rad_s=self.omega_rad_s,
                delay_index=index("transponder_delay"),
                bias_index=index("range_bias"),
                name=f"range_{probe}",
            )
            for probe, p in self.probes.items()
        }

    @property
    def names(self) -> tuple[str, ...]:
        """The state's component names.

        Returns
        -------
        tuple of str
            "x" ... "vz", then the parameters.
        """
        return self.layout.names

    def true_state(self, t_s: float) -> np.ndarray:
        """The true full state at t: the orbiter in the filter's frame, the true parameters.

        Parameters
        ----------
        t_s : float
            Epoch [s].

        Returns
        -------
        ndarray (n,)
            [r, v, p] [m, m/s, parameter units].
        """
        y = np.asarray(self.truth_state_at(float(t_s)), dtype=float).reshape(6)
        if self.config.frame == "inertial":
            y = body_to_inertial(y, float(t_s), self.omega_rad_s)
        return np.concatenate([y, self._truth_parameters])

    def update(self, record: RangeRecord) -> NavRecord:
        """Predict to the range's tag epoch, gate it, update, and record the errors.

        Parameters
        ----------
        record : RangeRecord
            One exchange of this orbiter, not before the previous one.

        Returns
        -------
        NavRecord
            The filter after this range.

        Raises
        ------
        ValueError
            For another orbiter's range, an unknown probe, or a range out of time order.
        CovarianceError
            When the covariance cannot be mended (the result then says so).
        """
        where = f"navigation {self.orbiter!r}: range to {record.probe!r} at t = {record.t_tag_s} s"
        if record.orbiter != self.orbiter:
            raise ValueError(f"{where} is of orbiter {record.orbiter!r}")
        if record.probe not in self.models:
            raise ValueError(f"{where}: unknown probe; known: {', '.join(self.models)}")
        if self._failure:
            raise ValueError(f"{where}: the filter stopped earlier ({self._failure})")
        t = float(record.t_tag_s)
        if t < self.filter.t_s:
            raise ValueError(
                f"{where} is before the filter's epoch {self.filter.t_s} s (ranges must come "
                "in time order)"
            )
        self._track_until(t, inclusive=False)
        model = self.models[record.probe]
        z = np.array([record.measured_range_m])
        return self._update(Observation(t, z, model), record.probe, "range")

    def _update(self, observation, probe: str, measurement: str) -> NavRecord:
        try:
            self.filter.predict(observation.t_s)
            out = self.filter.update(observation)
        except CovarianceError as exc:
            self._failure = str(exc)
            raise
        if not out.edited:
            self._accepted.append((out.t_s, observation.model))
        self._records.append(self._record(probe, measurement, out))
        return self._records[-1]

    def _track_until(self, t_s: float, inclusive: bool) -> None:
        """Take the scheduled tracking before t_s (or at it, if ``inclusive``)."""
        while self._next_track < len(self._tracking) and not self._failure:
            item = self._tracking[self._next_track]
            if item.t_s > t_s or (item.t_s == t_s and not inclusive):
                return
            self._next_track += 1
            if item.t_s >= self.filter.t_s:
                self._track(item)

    def _track(self, item: TrackingItem) -> None:
        """One scheduled measurement from the truth (skipped when no station sees it)."""
        t, cfg = item.t_s, self.config
        x_true = self.true_state(t)
        if item.kind == "camera":
            self.filter.predict(t)
            y = self.filter.x[:6]
            if cfg.frame == "rotating":
                y = body_to_inertial(y, t, self.omega_rad_s)
            model = CameraAngles(-y[:3], cfg.optical_sigma_rad, cfg.frame, self.omega_rad_s)
        else:
            model = next((m for m in (self._dsn(item.kind, st) for st in DSN_STATIONS)
                          if m.visible(t, x_true)), None)  # fmt: skip
            if model is None:
                return
        z = model.simulate(t, x_true, self._track_rng)
        self._update(Observation(t, z, model), "", model.name)

    def _dsn(self, kind: str, station: str):
        key = (kind, station)
        if key not in self._dsn_models:
            cfg, common = self.config, {"frame": self.config.frame, "omega_rad_s": self.omega_rad_s}
            self._dsn_models[key] = (
                DsnRange(self._dsn_geometry, station, cfg.dsn_range_sigma_m,
                         name=f"dsn_range_{station}", **common)
                if kind == "dsn_range"
                else DsnDoppler(self._dsn_geometry, station, 60.0, cfg.dsn_doppler_sigma_m_s,
                                name=f"dsn_doppler_{station}", **common)
            )  # fmt: skip
        return self._dsn_models[key]

    def finish(self, t_end_s: float) -> None:
        """Take the scheduled tracking up to the end of the run (after the last range).

        Parameters
        ----------
        t_end_s : float
            The run's end [s].
        """
        try:
            self._track_until(float(t_end_s), inclusive=True)
        except CovarianceError:
            pass  # the result says so

    def _record(self, probe: str, measurement: str, out) -> NavRecord:
        p, x = self.filter.P, self.filter.x
        e = x - self.true_state(out.t_s)
        names = self.layout.names
        return NavRecord(
            t_s=out.t_s,
            orbiter=self.orbiter,
            probe=probe,
            measurement=measurement,
            x=x.copy(),
            sigma=out.sigma,
            position_error_m=float(np.linalg.norm(e[:3])),
            position_sigma_m=float(np.sqrt(np.trace(p[:3, :3]))),
            velocity_error_m_s=float(np.linalg.norm(e[3:6])),
            velocity_sigma_m_s=float(np.sqrt(np.trace(p[3:6, 3:6]))),
            nees=float(normalized_squared(e, p)),
            nis=out.nis,
            innovation_m=float(out.innovation[0]),
            edited=out.edited,
            recovery=out.recovery,
            parameter_errors={nm: float(v) for nm, v in zip(names[6:], e[6:], strict=True)},
        )

    def information(self) -> np.ndarray:
        """The accepted ranges' information about the state at t0, J = sum (H Phi)^T R^-1 H Phi.

        Linearised along the current estimate's trajectory: the estimate is carried back
        to t0 and forward through every accepted range's epoch in one integration with
        its state-transition matrix (a filter's estimate at the end is its best
        trajectory; the legs it flew before converging are not). Cached per update.

        Returns
        -------
        ndarray (n, n)
            J at t0 (zeros without data, or when the estimate's trajectory cannot be
            integrated back: a diverged filter, flagged by its status).
        """
        n = self.layout.n
        if self._information is not None and self._information[0] == len(self._accepted):
            return self._information[1]
        j = np.zeros((n, n))
        if self._accepted:
            t = np.array([a[0] for a in self._accepted])
            epochs, where = np.unique(t, return_inverse=True)
            try:
                x0 = self._propagator.propagate_back(self.filter.t_s, self.t0_s, self.filter.x)
                xs, phis = self._propagator.transitions(self.t0_s, x0, epochs)
            except RuntimeError:
                xs = None
            if xs is not None:
                for (tk, model), k in zip(self._accepted, where, strict=True):
                    h = (model.jacobian(tk, xs[k]) @ phis[k]) / model.sigma[:, None]
                    j += h.T @ h
        self._information = (len(self._accepted), j)
        return j

    def run(self, records: Iterable[RangeRecord], end_s: float | None = None) -> NavigationResult:
        """Filter a run's ranges (this orbiter's; the others are skipped) and report.

        Parameters
        ----------
        records : iterable of RangeRecord
            In time order.
        end_s : float, optional
            The run's end, to take the tracking scheduled after the last range [s].

        Returns
        -------
        NavigationResult
            As :meth:`result`; a covariance that cannot be mended stops the run.
        """
        try:
            for rec in records:
                if rec.orbiter == self.orbiter:
                    self.update(rec)
        except CovarianceError:
            pass
        if end_s is not None:
            self.finish(end_s)
        return self.result()

    def result(self) -> NavigationResult:
        """The run so far: records, final state, observability, edits and recoveries.

        Returns
        -------
        NavigationResult
            Status "ok", "no-data", "not-positive-definite" or "doubtful" (its own
            statistics doubt it: :func:`consistency_doubt`; the records are kept).
        """
        status, message = "ok", "ok"
        if self._failure:
            status, message = "not-positive-definite", self._failure
        elif not self._records:
            status, message = "no-data", f"no range of orbiter {self.orbiter!r} was processed"
        else:
            doubt = consistency_doubt(self._records, self.config.gate_probability)
            if doubt:
                status, message = "doubtful", doubt
        return NavigationResult(
            status=status,
            message=message,
            orbiter=self.orbiter,
            filter=self.config.filter,
            frame=self.config.frame,
            records=tuple(self._records),
            t_s=self.filter.t_s,
            x=self.filter.x.copy(),
            covariance=self.filter.P.copy(),
            x_true=self.true_state(self.filter.t_s),
            names=self.layout.names,
            units=self.layout.units,
            observability=observability_report(self.information(), self.p0, self.layout.names),
            n_edited=sum(r.edited for r in self._records),
            n_recovered=sum(bool(r.recovery) for r in self._records),
        )


__all__ = ["DSN_STATIONS", "EDITED_FRACTION_DOUBT", "NIS_WINDOW", "TRACKING_KINDS",
           "NavigationFilter", "TrackingItem", "consistency_doubt",
           "effective_range_sigma_m"]  # fmt: skip
