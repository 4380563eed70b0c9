"""Two-way range measurements: the record of one exchange and its noise model.

A relay orbiter interrogates a probe; the probe replies after its processing delay d
(nominal d0, plus a jitter unknown to the orbiter); the orbiter measures the round trip
t_rx - t_tx and reports the one-way-equivalent range

    measured = c (t_rx - t_tx - d0) / 2 + N(0, sigma^2)
             = true two-way range / 2 + c (d - d0) / 2 + noise,

so a jitter of standard deviation sigma_d adds c sigma_d / 2 in quadrature. The light
time itself comes from :func:`relaysim.physics.lighttime.two_way_light_time`; the
network's ranging processes schedule the exchanges and build the records.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.constants import C_M_S


@dataclass(frozen=True)
class RangeRecord:
    """One two-way ranging exchange, as the estimators and the CCSDS TDM writer see it.

    Parameters
    ----------
    t_tx_s, t_rx_s : float
        Transmit and receive times at the orbiter [s].
    t_tag_s : float
        The time the range is tagged with (the ranging ``time_tag`` convention) [s].
    orbiter, probe : str
        The two ends.
    r_orbiter_tx_m, r_orbiter_rx_m : tuple of 3 float
        The orbiter's body-frame position at t_tx and t_rx [m].
    r_probe_m : tuple of 3 float
        The probe's body-frame position [m] (the truth).
    delay_s : float
        The probe's actual processing delay d [s].
    true_range_m : float
        The geometric range at the tag epoch [m].
    measured_range_m : float
        c (t_rx - t_tx - d0) / 2 plus the range noise [m].
    """

    t_tx_s: float
    t_rx_s: float
    t_tag_s: float
    orbiter: str
    probe: str
    r_orbiter_tx_m: tuple[float, float, float]
    r_orbiter_rx_m: tuple[float, float, float]
    r_probe_m: tuple[float, float, float]
    delay_s: float
    true_range_m: float
    measured_range_m: float


def processing_delays(
    nominal_s: float, jitter_s: float, n: int, rng: np.random.Generator
) -> np.ndarray:
    """The probes' actual processing delays d = max(d0 + N(0, jitter^2), 0) for n replies.

    Parameters
    ----------
    nominal_s : float
        Nominal delay d0 [s], known to the orbiter.
    jitter_s : float
        Standard deviation of the jitter [s]; 0 draws nothing from ``rng``.
    n : int
        Number of replies.
    rng : numpy.random.Generator
        The run's generator.

    Returns
    -------
    ndarray (n,)
        Delays [s], never negative.
    """
    jitter = rng.normal(0.0, jitter_s, n) if jitter_s > 0.0 else np.zeros(n)
    return np.maximum(nominal_s + jitter, 0.0)


def measured_ranges(
    two_way_range_m: np.ndarray,
    delay_s: np.ndarray,
    nominal_delay_s: float,
    sigma_m: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """One-way-equivalent ranges the orbiter reports: c (t_rx - t_tx - d0) / 2 + noise.

    Parameters
    ----------
    two_way_range_m : ndarray (n,)
        c (t_rx - t_tx - d) / 2 of each exchange, the actual delay d removed [m].
    delay_s : ndarray (n,)
        Actual processing delays d [s].
    nominal_delay_s : float
        The delay d0 the orbiter subtracts [s].
    sigma_m : float
        Standard deviation of the range noise [m].
    rng : numpy.random.Generator
        The run's generator (one normal draw per exchange).

    Returns
    -------
    ndarray (n,)
        Measured ranges [m].
    """
    noise = rng.normal(0.0, sigma_m, len(delay_s))
    measured = np.asarray(two_way_range_m) + 0.5 * C_M_S * (delay_s - nominal_delay_s)
    return measured + noise


__all__ = ["RangeRecord", "processing_delays", "measured_ranges"]
