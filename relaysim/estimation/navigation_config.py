"""What a run's navigation filter estimates and how: the validated ``[navigation]`` table.

The scenario loader builds a :class:`NavigationConfig` (SI units); the network's
navigation process hands it, with the truth, to
:class:`relaysim.estimation.navigation.NavigationFilter`, which consumes the relay's
ranges as they complete. The table's presence turns navigation on.
"""

from __future__ import annotations

from dataclasses import dataclass

ESTIMABLE = ("mu", "probe_positions", "transponder_delay", "range_bias")
"""Names ``estimate`` may list (beside the orbiter's position and velocity, always
estimated): the body's GM; each probe's body-frame position (3 states per probe); one
transponder delay offset common to the probes [s] (the true delay minus the nominal one
the orbiter assumes); one range bias [m]."""

FILTER_NAMES = ("ekf", "ukf")
"""Values of ``filter``."""

NAV_FRAMES = ("rotating", "inertial")
"""Values of ``frame``: the filter's state frame (the body-fixed or the inertial one)."""


@dataclass(frozen=True)
class NavigationConfig:
    """A navigation filter's settings (SI).

    Parameters
    ----------
    filter : str, default "ekf"
        "ekf" or "ukf".
    frame : str, default "rotating"
        The state's frame, "rotating" (body-fixed) or "inertial".
    estimate : tuple of str, default ()
        Extra states, names of :data:`ESTIMABLE`.
    process_noise_psd_m2_s3 : float, default 0.0
        White-noise acceleration PSD q of the filter [m^2/s^3], >= 0. The filter flies
        the run's own dynamics, which is the truth's, so none is needed; any q inflates
        P in the best-determined directions and the filter turns conservative (1e-15
        took the ensemble's NEES from 6 to 3.3; tests/test_navigation_ensemble.py).
    a_priori_position_sigma_m : float, default 100.0
        A-priori sigma of the orbiter's position per axis [m], > 0.
    a_priori_velocity_sigma_m_s : float, default 0.1
        A-priori sigma of its velocity per axis [m/s], > 0.
    a_priori_probe_sigma_m : float, default 100.0
        A-priori sigma of each probe's position per axis [m] (with "probe_positions").
    a_priori_mu_sigma : float, default 0.01
        A-priori sigma of mu, relative to mu [-] (with "mu").
    a_priori_delay_sigma_s : float, default 1e-6
        A-priori sigma of the transponder delay offset [s].
    a_priori_bias_sigma_m : float, default 1.0
        A-priori sigma of the range bias [m].
    gate_probability : float or None, default 0.9999
        Chi-square probability of the innovation gate; None: no gate.
    ekf_iterations : int, default 1
        Linearisations per EKF update (more than 1: the iterated EKF); the UKF ignores it.
    ekf_second_order : bool, default True
        The EKF takes the range's curvature to second order
        (:class:`~relaysim.estimation.ekf.ExtendedKalmanFilter`); the UKF ignores it.
    ukf_alpha : float, default 0.5
        The UKF's sigma-point spread alpha (beta 2, kappa 0): the points lie at
        alpha sqrt(L) sigma. 1 spreads them over 4.2 sigma at L = 18 and the range's
        curvature there makes the filter conservative; 0.5 (W0 < 0) kept the ensemble's
        NEES in its band (measured in tests/test_navigation_ensemble.py).
    dsn_range_sigma_m : float, default 0.0
        DSN two-way range of the orbiter [m] (0: none).
    dsn_doppler_sigma_m_s : float, default 0.0
        DSN two-way Doppler, 60-s count [m/s] (0: none).
    dsn_interval_s : float, default 600.0
        One DSN point (range and/or Doppler) per interval while tracked [s].
    dsn_pass_h : float, default 8.0
        Hours of DSN tracking a day, from the start of each day (24: continuous); each
        point from the first of Goldstone, Canberra, Madrid that sees the orbiter above
        10 deg.
    epoch_jd_tdb : float, default 2460000.5
        Julian date (TDB) of t = 0, for Earth's position and rotation (DSN).
    optical_sigma_rad : float, default 0.0
        Optical line-of-sight angles to the body's centre, per angle [rad] (0: none); the
        camera is pointed along the filter's own estimate.
    optical_interval_s : float, default 25200.0
        Time between images [s] (seed 001: 7 h).
    seed : int, default 0
        Seed of the a-priori draw (the filter starts at the truth plus a draw from its
        a-priori covariance) and of the tracking's noise.
    """

    filter: str = "ekf"
    frame: str = "rotating"
    estimate: tuple[str, ...] = ()
    process_noise_psd_m2_s3: float = 0.0
    a_priori_position_sigma_m: float = 100.0
    a_priori_velocity_sigma_m_s: float = 0.1
    a_priori_probe_sigma_m: float = 100.0
    a_priori_mu_sigma: float = 0.01
    a_priori_delay_sigma_s: float = 1e-6
    a_priori_bias_sigma_m: float = 1.0
    gate_probability: float | None = 0.9999
    ekf_iterations: int = 1
    ekf_second_order: bool = True
    ukf_alpha: float = 0.5
    dsn_range_sigma_m: float = 0.0
    dsn_doppler_sigma_m_s: float = 0.0
    dsn_interval_s: float = 600.0
    dsn_pass_h: float = 8.0
    epoch_jd_tdb: float = 2460000.5
    optical_sigma_rad: float = 0.0
    optical_interval_s: float = 25200.0
    seed: int = 0

    @property
    def dsn(self) -> bool:
        """Whether the filter takes DSN tracking.

        Returns
        -------
        bool
            A DSN range or Doppler sigma is > 0.
        """
        return self.dsn_range_sigma_m > 0.0 or self.dsn_doppler_sigma_m_s > 0.0

    def __post_init__(self) -> None:
        if self.filter not in FILTER_NAMES:
            raise ValueError(f"filter {self.filter!r}: valid {', '.join(FILTER_NAMES)}")
        if self.frame not in NAV_FRAMES:
            raise ValueError(f"frame {self.frame!r}: valid {', '.join(NAV_FRAMES)}")
        bad = [e for e in self.estimate if e not in ESTIMABLE]
        if bad:
            raise ValueError(f"estimate: unknown {bad}; valid {', '.join(ESTIMABLE)}")
        if len(set(self.estimate)) != len(self.estimate):
            raise ValueError(f"estimate lists a name twice: {list(self.estimate)}")
        if not self.process_noise_psd_m2_s3 >= 0:
            raise ValueError("process_noise_psd_m2_s3 must be >= 0")
        for name in ("a_priori_position_sigma_m", "a_priori_velocity_sigma_m_s",
                     "a_priori_probe_sigma_m", "a_priori_mu_sigma", "a_priori_delay_sigma_s",
                     "a_priori_bias_sigma_m"):  # fmt: skip
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0 (got {getattr(self, name)})")
        if not 1 <= self.ekf_iterations <= 20:
            raise ValueError(f"ekf_iterations must be in 1..20 (got {self.ekf_iterations})")
        for name in ("dsn_range_sigma_m", "dsn_doppler_sigma_m_s", "optical_sigma_rad"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0, 0 for none (got {getattr(self, name)})")
        if not (self.dsn_interval_s > 0.0 and self.optical_interval_s > 0.0):
            raise ValueError("dsn_interval_s and optical_interval_s must be > 0")
        if not 0.0 < self.dsn_pass_h <= 24.0:
            raise ValueError(f"dsn_pass_h must be in (0, 24] (got {self.dsn_pass_h})")
        if not 1e-3 <= self.ukf_alpha <= 1.0:
            raise ValueError(f"ukf_alpha must be in [1e-3, 1] (got {self.ukf_alpha})")
        p = self.gate_probability
        if p is not None and not 0.0 < p < 1.0:
            raise ValueError(f"gate_probability must be in (0, 1) (got {p})")


__all__ = ["ESTIMABLE", "FILTER_NAMES", "NAV_FRAMES", "NavigationConfig"]
