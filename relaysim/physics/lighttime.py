"""Two-way light time between an orbiting relay and a probe fixed on a spinning body.

The exchange, solved in the inertial frame (= body frame at t = 0; the body spins about +z
at omega, so a probe fixed at r_p in the body frame is at Rz(omega t) r_p):

    uplink    |r_p,I(t1) - r_o,I(t_tx)| = c (t1 - t_tx)
    reply     t2 = t1 + d                       (probe processing delay d)
    downlink  |r_o,I(t_rx) - r_p,I(t2)| = c (t_rx - t2)
    two-way range = c (t_rx - t_tx - d) / 2

The unknowns are solved as the small offsets dt_up = t1 - t_tx and dt_down = t_rx - t2
(not as absolute epochs): at t ~ 1e6 s a double resolves only ~1e-10 s (3 cm of light
travel), whereas the offsets keep sub-micrometre resolution. Each leg is a fixed-point
iteration whose contraction factor is |v|/c (~1e-6), so three iterations reach round-off.

Time tags (registry :data:`TIME_TAGS`): the epoch a two-way range is attributed to, and so
the epoch whose geometric orbiter-probe distance a fix should be compared with.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .constants import C_M_S
from .registry import lookup
from .trajectory import Trajectory, rotate_z


def _tag_transmit(dt_up_s, delay_s, dt_down_s):
    return np.zeros_like(dt_up_s)


def _tag_midpoint(dt_up_s, delay_s, dt_down_s):
    return 0.5 * (dt_up_s + delay_s + dt_down_s)


def _tag_receive(dt_up_s, delay_s, dt_down_s):
    return dt_up_s + delay_s + dt_down_s


TIME_TAGS: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]] = {
    "transmit": _tag_transmit,
    "midpoint": _tag_midpoint,
    "receive": _tag_receive,
}
"""Time-tag rule -> offset of the tag epoch from t_tx [s], given (dt_up, d, dt_down) (N,).

``midpoint`` is the natural tag of a two-way range: the range equals the geometric range
at (t_tx + t_rx)/2 to first order in v/c and in the exchange duration; ``transmit`` and
``receive`` are off by about range_rate x (t_rx - t_tx)/2.
"""


def time_tag_offset_s(
    time_tag: str, dt_up_s: np.ndarray, delay_s: np.ndarray, dt_down_s: np.ndarray
) -> np.ndarray:
    """Offset of the tag epoch from t_tx [s] (N,); an unknown tag lists the valid ones.

    Parameters
    ----------
    time_tag : str
        A key of :data:`TIME_TAGS` ("transmit", "midpoint", "receive").
    dt_up_s : ndarray (N,)
        Uplink light time t1 - t_tx [s].
    delay_s : ndarray (N,)
        Probe processing delay d [s].
    dt_down_s : ndarray (N,)
        Downlink light time t_rx - t2 [s].

    Returns
    -------
    ndarray (N,)
        Tag epoch minus t_tx [s]: 0, (dt_up + d + dt_down)/2 or dt_up + d + dt_down.

    Raises
    ------
    UnknownNameError
        If ``time_tag`` is not a time tag; the message lists the valid names.
    """
    rule = lookup(TIME_TAGS, time_tag, "time tag")
    return rule(np.asarray(dt_up_s), np.asarray(delay_s), np.asarray(dt_down_s))


@dataclass(frozen=True)
class LightTimeResult:
    """N two-way exchanges. Times (N,) [s]; positions (N, 3) [m]; ``_i`` inertial, ``_b`` body.

    t_tag_s is the epoch chosen by ``time_tag``; true_range_m is the geometric orbiter-probe
    distance at t_tag_s; two_way_range_m = c (dt_up + dt_down)/2 is the noise-free measured
    range (processing delay removed). ``max_residual_s`` is the largest light-time equation
    residual after the last iteration; status is "ok" unless it exceeds the tolerance.

    Parameters
    ----------
    time_tag : str
        The time-tag rule used (a key of :data:`TIME_TAGS`).
    t_tx_s : ndarray (N,)
        Orbiter transmit epochs [s].
    t1_s : ndarray (N,)
        Probe receive epochs t_tx + dt_up [s].
    t_rx_s : ndarray (N,)
        Orbiter receive epochs t1 + d + dt_down [s].
    delay_s : ndarray (N,)
        Probe processing delays d [s].
    dt_up_s : ndarray (N,)
        Uplink light times t1 - t_tx [s].
    dt_down_s : ndarray (N,)
        Downlink light times t_rx - t2 [s], t2 = t1 + d.
    r_orbiter_tx_i_m : ndarray (N, 3)
        Orbiter at t_tx [m], inertial.
    r_orbiter_rx_i_m : ndarray (N, 3)
        Orbiter at t_rx [m], inertial.
    r_orbiter_tx_b_m : ndarray (N, 3)
        Orbiter at t_tx [m], body frame.
    r_orbiter_rx_b_m : ndarray (N, 3)
        Orbiter at t_rx [m], body frame.
    r_probe_i_m : ndarray (N, 3)
        Probe at t1 (uplink reception) [m], inertial.
    r_probe_b_m : ndarray (N, 3)
        Probe [m], body frame (fixed).
    t_tag_s : ndarray (N,)
        Tag epochs [s].
    r_orbiter_tag_b_m : ndarray (N, 3)
        Orbiter at t_tag [m], body frame.
    true_range_m : ndarray (N,)
        Geometric orbiter-probe distance at t_tag [m].
    two_way_range_m : ndarray (N,)
        Noise-free measured range c (dt_up + dt_down)/2 [m].
    iterations : int
        Fixed-point iterations per leg.
    max_residual_s : float
        Largest light-time equation residual after the last iteration [s].
    status : str
        "ok", or "not-converged" if ``max_residual_s`` exceeds the tolerance.
    message : str
        Human-readable status.
    """

    time_tag: str
    t_tx_s: np.ndarray
    t1_s: np.ndarray
    t_rx_s: np.ndarray
    delay_s: np.ndarray
    dt_up_s: np.ndarray
    dt_down_s: np.ndarray
    r_orbiter_tx_i_m: np.ndarray
    r_orbiter_rx_i_m: np.ndarray
    r_orbiter_tx_b_m: np.ndarray
    r_orbiter_rx_b_m: np.ndarray
    r_probe_i_m: np.ndarray
    r_probe_b_m: np.ndarray
    t_tag_s: np.ndarray
    r_orbiter_tag_b_m: np.ndarray
    true_range_m: np.ndarray
    two_way_range_m: np.ndarray
    iterations: int
    max_residual_s: float
    status: str
    message: str

    @property
    def tag_error_m(self) -> np.ndarray:
        """two_way_range_m - true_range_m (N,) [m]: the error the time tag leaves."""
        return self.two_way_range_m - self.true_range_m


def _uplink(r_pb, r_o_tx, t_tx, w, iterations):
    """Uplink light time dt_up (N,) [s] by fixed point (the probe moves with the body at
    |omega x r_p|) and its last residual (N,) [s]."""
    dt_up = np.linalg.norm(rotate_z(r_pb, w * t_tx) - r_o_tx, axis=-1) / C_M_S
    for _ in range(iterations):
        dt_up = np.linalg.norm(rotate_z(r_pb, w * (t_tx + dt_up)) - r_o_tx, axis=-1) / C_M_S
    r_p_i = rotate_z(r_pb, w * (t_tx + dt_up))
    return dt_up, np.abs(np.linalg.norm(r_p_i - r_o_tx, axis=-1) / C_M_S - dt_up)


def _downlink(traj, r_p_reply, r_o_tx, t_tx, dt_up, d, iterations):
    """Downlink light time dt_down (N,) [s] by fixed point (the orbiter moves at
    |v_inertial|), the orbiter's inertial position at reception (N, 3) [m] and the last
    update's size (N,) [s], which bounds the remaining error (contraction |v|/c)."""
    dt_down = np.linalg.norm(r_p_reply - r_o_tx, axis=-1) / C_M_S
    res_down = np.zeros(len(t_tx))
    for _ in range(iterations):
        r_o_rx = np.atleast_2d(traj.position_inertial(t_tx + (dt_up + d + dt_down)))
        new = np.linalg.norm(r_o_rx - r_p_reply, axis=-1) / C_M_S
        res_down = np.abs(new - dt_down)
        dt_down = new
    return dt_down, r_o_rx, res_down


def two_way_light_time(
    traj: Trajectory,
    r_probe_b_m: np.ndarray,
    t_tx_s: np.ndarray | float,
    delay_s: np.ndarray | float = 0.0,
    time_tag: str = "midpoint",
    iterations: int = 3,
    tol_s: float = 1e-15,
) -> LightTimeResult:
    """Solve N two-way exchanges orbiter -> probe -> orbiter.

    Vectorised: one trajectory evaluation per leg per iteration.

    Parameters
    ----------
    traj : Trajectory
        The orbiter's trajectory (rotating frame; inertial views used here).
    r_probe_b_m : ndarray (3,) or (N, 3)
        Probe position [m], body frame.
    t_tx_s : float or ndarray (N,)
        Orbiter transmit epochs [s].
    delay_s : float or ndarray (N,), default 0.0
        Probe processing delay [s].
    time_tag : str, default "midpoint"
        The epoch the range is attributed to, a key of :data:`TIME_TAGS`.
    iterations : int, default 3
        Fixed-point iterations per leg (>= 1).
    tol_s : float, default 1e-15
        Residual tolerance [s] (at least 1e-15) for status "ok".

    Returns
    -------
    LightTimeResult
        The N exchanges (epochs, offsets, positions, ranges, convergence).

    Raises
    ------
    ValueError
        If ``iterations`` < 1.
    UnknownNameError
        If ``time_tag`` is not a time tag.
    """
    if not iterations >= 1:
        raise ValueError(f"iterations must be >= 1, got {iterations!r}")
    t_tx = np.atleast_1d(np.asarray(t_tx_s, dtype=float))
    n = t_tx.shape[0]
    r_pb = np.broadcast_to(np.asarray(r_probe_b_m, dtype=float), (n, 3)).copy()
    d = np.broadcast_to(np.asarray(delay_s, dtype=float), (n,)).copy()
    w = traj.omega_rad_s
    if time_tag not in TIME_TAGS:
        time_tag_offset_s(time_tag, t_tx, d, t_tx)  # raises with the valid names

    r_o_tx = traj.position_inertial(t_tx)
    if r_o_tx.ndim == 1:
        r_o_tx = r_o_tx[None, :]

    dt_up, res_up = _uplink(r_pb, r_o_tx, t_tx, w, iterations)
    t1 = t_tx + dt_up
    r_p_i = rotate_z(r_pb, w * (t_tx + dt_up))
    r_p_i2 = rotate_z(r_pb, w * (t_tx + dt_up + d))  # probe at reply
    t2 = t_tx + dt_up + d
    dt_down, r_o_rx, res_down = _downlink(traj, r_p_i2, r_o_tx, t_tx, dt_up, d, iterations)
    t_rx = t2 + dt_down
    tag_off = time_tag_offset_s(time_tag, dt_up, d, dt_down)
    t_tag = t_tx + tag_off
    r_o_tx_b = rotate_z(r_o_tx, -w * t_tx)
    r_o_rx_b = rotate_z(r_o_rx, -w * (t_tx + (dt_up + d + dt_down)))
    if time_tag == "transmit":
        r_o_tag_b = r_o_tx_b
    elif time_tag == "receive":
        r_o_tag_b = r_o_rx_b
    else:
        r_o_tag_b = np.atleast_2d(traj.position(t_tag))
    true_range = np.linalg.norm(r_o_tag_b - r_pb, axis=-1)
    two_way = 0.5 * C_M_S * (dt_up + dt_down)
    max_res = float(max(res_up.max(initial=0.0), res_down.max(initial=0.0)))
    ok = max_res <= max(tol_s, 1e-15)
    return LightTimeResult(
        time_tag=time_tag,
        t_tx_s=t_tx,
        t1_s=t1,
        t_rx_s=t_rx,
        delay_s=d,
        dt_up_s=dt_up,
        dt_down_s=dt_down,
        r_orbiter_tx_i_m=r_o_tx,
        r_orbiter_rx_i_m=r_o_rx,
        r_orbiter_tx_b_m=r_o_tx_b,
        r_orbiter_rx_b_m=r_o_rx_b,
        r_probe_i_m=r_p_i,
        r_probe_b_m=r_pb,
        t_tag_s=t_tag,
        r_orbiter_tag_b_m=r_o_tag_b,
        true_range_m=true_range,
        two_way_range_m=two_way,
        iterations=iterations,
        max_residual_s=max_res,
        status="ok" if ok else "not-converged",
        message=(
            "light-time equations solved"
            if ok
            else f"light-time residual {max_res:.3g} s exceeds {tol_s:.3g} s"
        ),
    )


__all__ = ["TIME_TAGS", "LightTimeResult", "two_way_light_time", "time_tag_offset_s"]
