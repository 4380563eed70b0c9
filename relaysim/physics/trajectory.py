"""Dense orbiter trajectories in the body (rotating) frame, with inertial views.

The inertial frame coincides with the body frame at t = 0 and the body spins about +z
at omega, so r_inertial(t) = Rz(omega t) r_body(t) and
v_inertial(t) = Rz(omega t) (v_body(t) + omega z_hat x r_body(t)).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np


def rotate_z(v: np.ndarray, angle_rad: np.ndarray | float) -> np.ndarray:
    """Rotate vectors v (N, 3) or (3,) about +z by angle_rad (N,) or scalar.

    Parameters
    ----------
    v : array_like (N, 3) or (3,)
        Vectors (any unit).
    angle_rad : float or ndarray (N,)
        Rotation angles [rad], counter-clockwise about +z; broadcast against v.

    Returns
    -------
    ndarray (N, 3) or (3,)
        Rz(angle) v, in the unit of v.
    """
    v = np.asarray(v, dtype=float)
    c = np.cos(angle_rad)
    s = np.sin(angle_rad)
    out = np.empty(np.broadcast(v[..., 0], c).shape + (3,))
    out[..., 0] = c * v[..., 0] - s * v[..., 1]
    out[..., 1] = s * v[..., 0] + c * v[..., 1]
    out[..., 2] = v[..., 2]
    return out


def body_to_inertial(state: np.ndarray, t_s: np.ndarray | float, omega_rad_s: float) -> np.ndarray:
    """Rotating-frame states (N, 6) or (6,) [m, m/s] at t_s -> inertial states, same shape.

    r_I = Rz(omega t) r_B, v_I = Rz(omega t) (v_B + omega z_hat x r_B).

    Parameters
    ----------
    state : array_like (N, 6) or (6,)
        Body-frame states, position [m] and velocity [m/s].
    t_s : float or ndarray (N,)
        Epochs [s] (the frames coincide at t = 0).
    omega_rad_s : float
        Spin rate of the body frame about +z [rad/s].

    Returns
    -------
    ndarray (N, 6) or (6,)
        Inertial states [m, m/s].
    """
    state = np.asarray(state, dtype=float)
    r = state[..., :3]
    v = state[..., 3:]
    w_cross_r = np.stack([-omega_rad_s * r[..., 1], omega_rad_s * r[..., 0], 0.0 * r[..., 2]], -1)
    ang = omega_rad_s * np.asarray(t_s, dtype=float)
    return np.concatenate([rotate_z(r, ang), rotate_z(v + w_cross_r, ang)], axis=-1)


def inertial_to_body(state: np.ndarray, t_s: np.ndarray | float, omega_rad_s: float) -> np.ndarray:
    """Inverse of :func:`body_to_inertial`.

    Parameters
    ----------
    state : array_like (N, 6) or (6,)
        Inertial states, position [m] and velocity [m/s].
    t_s : float or ndarray (N,)
        Epochs [s] (the frames coincide at t = 0).
    omega_rad_s : float
        Spin rate of the body frame about +z [rad/s].

    Returns
    -------
    ndarray (N, 6) or (6,)
        Body-frame (rotating) states [m, m/s].
    """
    state = np.asarray(state, dtype=float)
    ang = -omega_rad_s * np.asarray(t_s, dtype=float)
    r = rotate_z(state[..., :3], ang)
    v = rotate_z(state[..., 3:], ang)
    w_cross_r = np.stack([-omega_rad_s * r[..., 1], omega_rad_s * r[..., 0], 0.0 * r[..., 2]], -1)
    return np.concatenate([r, v - w_cross_r], axis=-1)


@dataclass
class Trajectory:
    """A propagated orbit: dense rotating-frame state on [t0_s, t_end_s].

    Parameters
    ----------
    name : str
        The orbiter's name.
    omega_rad_s : float
        Spin rate of the body (rotating) frame about +z [rad/s].
    t0_s : float
        Start time [s].
    t_end_s : float
        End time [s] (the event time after an impact or escape).
    status : str
        ``"ok"`` (ran the full duration), ``"impact"`` (met the surface at t_end_s) or
        ``"escape"`` (left the escape sphere at t_end_s); :func:`~relaysim.physics.
        propagate.propagate` also gives ``"failed"`` when the integrator fails.
    message : str
        Says more about the status.
    t_nodes_s : ndarray (N,)
        The integrator's step times [s].
    y_nodes : ndarray (N, 6)
        The states there, position [m] and velocity [m/s], body frame.
    interpolant : callable, optional
        Maps times (N,) [s] to rotating-frame states (N, 6) between the nodes (None for a
        trajectory of one instant, e.g. one that starts inside the body).
    nfev : int, default 0
        Right-hand-side evaluations of the propagation.
    """

    name: str
    omega_rad_s: float
    t0_s: float
    t_end_s: float
    status: str
    message: str
    t_nodes_s: np.ndarray
    y_nodes: np.ndarray
    interpolant: Callable[[np.ndarray], np.ndarray] | None = field(repr=False, default=None)
    nfev: int = 0

    def state(self, t_s: np.ndarray | float) -> np.ndarray:
        """Rotating-frame state at t_s: scalar -> (6,), (N,) -> (N, 6) [m, m/s].

        Parameters
        ----------
        t_s : float or ndarray (N,)
            Times [s] in [t0_s, t_end_s] (1e-9 s slack); any time for a trajectory of one
            instant, which returns its one state.

        Returns
        -------
        ndarray (6,) or (N, 6)
            Position [m] and velocity [m/s], body frame.

        Raises
        ------
        ValueError
            If a time is outside the trajectory.
        """
        return self._evaluate(t_s, self.interpolant, 6)

    def _evaluate(self, t_s, fn, width: int) -> np.ndarray:
        """fn (times (N,) -> (N, width)) at t_s checked against the span, t_s.shape + (width,)."""
        t = np.asarray(t_s, dtype=float)
        if self.interpolant is None:  # a trajectory of one instant (e.g. started inside)
            return np.broadcast_to(self.y_nodes[0, :width], t.shape + (width,)).copy()
        if np.any(t < self.t0_s - 1e-9) or np.any(t > self.t_end_s + 1e-9):
            raise ValueError(
                f"time outside the trajectory [{self.t0_s}, {self.t_end_s}] s of {self.name!r}"
            )
        return fn(t.ravel()).reshape(t.shape + (width,))

    def position(self, t_s: np.ndarray | float) -> np.ndarray:
        """Rotating-frame position at t_s: scalar -> (3,), (N,) -> (N, 3) [m].

        Bit for bit ``state(t_s)[..., :3]``, from the interpolant's ``position`` if it has one.

        Parameters
        ----------
        t_s : float or ndarray (N,)
            Times [s] in [t0_s, t_end_s].

        Returns
        -------
        ndarray (3,) or (N, 3)
            Position [m], body frame.

        Raises
        ------
        ValueError
            If a time is outside the trajectory.
        """
        fn = getattr(self.interpolant, "position", lambda t: self.interpolant(t)[:, :3])
        return self._evaluate(t_s, fn, 3)

    def state_inertial(self, t_s: np.ndarray | float) -> np.ndarray:
        """Inertial state at t_s (frame = body frame at t=0): (6,) or (N, 6) [m, m/s].

        Parameters
        ----------
        t_s : float or ndarray (N,)
            Times [s] in [t0_s, t_end_s].

        Returns
        -------
        ndarray (6,) or (N, 6)
            Position [m] and velocity [m/s], inertial.

        Raises
        ------
        ValueError
            If a time is outside the trajectory.
        """
        return body_to_inertial(self.state(t_s), t_s, self.omega_rad_s)

    def position_inertial(self, t_s: np.ndarray | float) -> np.ndarray:
        """Inertial position at t_s: (3,) or (N, 3) [m].

        Parameters
        ----------
        t_s : float or ndarray (N,)
            Times [s] in [t0_s, t_end_s].

        Returns
        -------
        ndarray (3,) or (N, 3)
            Position [m], inertial.

        Raises
        ------
        ValueError
            If a time is outside the trajectory.
        """
        return self.state_inertial(t_s)[..., :3]

    @property
    def duration_s(self) -> float:
        """Length t_end_s - t0_s of the trajectory [s]."""
        return self.t_end_s - self.t0_s

    def sample_times(self, step_s: float) -> np.ndarray:
        """Uniform times from t0_s to t_end_s inclusive, spacing <= step_s, (N,) [s].

        Parameters
        ----------
        step_s : float
            Largest spacing [s], > 0.

        Returns
        -------
        ndarray (N,)
            ceil(duration / step_s) + 1 times (at least 2) [s].
        """
        n = max(int(np.ceil(self.duration_s / step_s)), 1)
        return np.linspace(self.t0_s, self.t_end_s, n + 1)


class _Interpolant:
    """``_eval(t (B,), n_cols) -> (n_cols, B)`` (component-major) in blocks of ``block``."""

    block = 8192  # times evaluated at once (the temporaries stay in cache)

    def __call__(self, t_s: np.ndarray, n_cols: int = 6) -> np.ndarray:
        """States (N, 6) at times t_s (N,) [s] (their first n_cols columns)."""
        t = np.asarray(t_s, dtype=float).ravel()
        out = np.empty((t.size, n_cols))
        for k in range(0, t.size, self.block):
            out[k : k + self.block] = self._eval(t[k : k + self.block], n_cols).T
        return out

    def position(self, t_s: np.ndarray) -> np.ndarray:
        """Positions (N, 3) [m] at times t_s (N,) [s], bit for bit the states' first 3 columns."""
        return self(t_s, 3)


class QuinticHermite(_Interpolant):
    """Quintic Hermite interpolation of states from r, v and a at the nodes, vectorised.

    Between two nodes the position is the unique quintic matching r, v and a at both ends
    (error O(h^6)); the velocity is its derivative (O(h^5)). Used with integrators that
    give no dense output of their own. Calling it with times (M,) [s] gives states (M, 6)
    (``position``: positions (M, 3)); times outside the nodes are extrapolated from the
    first or last interval.

    Parameters
    ----------
    t : ndarray (N,)
        Increasing node times [s].
    y : ndarray (N, 6)
        States at the nodes, position [m] and velocity [m/s].
    acc : ndarray (N, 3)
        Accelerations at the nodes [m/s^2].
    """

    def __init__(self, t: np.ndarray, y: np.ndarray, acc: np.ndarray):
        self.t, self.y, self.acc = np.asarray(t), np.asarray(y), np.asarray(acc)

    @cached_property
    def _rows(self) -> np.ndarray:
        """p0 p1 v0 v1 a0 a1 of each node interval (of the one node): (18, max(N - 1, 1))."""
        i = np.arange(max(self.t.size - 1, 1))
        j = np.minimum(i + 1, self.t.size - 1)
        q = (self.y[:, :3], self.y[:, 3:], self.acc)
        return np.ascontiguousarray(np.vstack([x[k].T for x in q for k in (i, j)]))

    def _eval(self, t: np.ndarray, n_cols: int) -> np.ndarray:
        """The first n_cols (3 or 6) state columns at times t (B,) [s], (n_cols, B)."""
        i = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, max(self.t.size - 2, 0))
        t0 = self.t[i]
        h = self.t[np.minimum(i + 1, self.t.size - 1)] - t0
        hs = np.where(h > 0, h, 1.0)
        s = (t - t0) / hs
        p0, p1, v0, v1, a0, a1 = np.split(np.take(self._rows, i, axis=1), 6)
        s2, s3 = s * s, s * s * s
        s4, s5 = s3 * s, s3 * s2
        h00, h01 = 1 - 10 * s3 + 15 * s4 - 6 * s5, 10 * s3 - 15 * s4 + 6 * s5
        h10, h11 = s - 6 * s3 + 8 * s4 - 3 * s5, -4 * s3 + 7 * s4 - 3 * s5
        h20, h21 = 0.5 * (s2 - 3 * s3 + 3 * s4 - s5), 0.5 * (s3 - 2 * s4 + s5)
        pos = h00 * p0 + h01 * p1 + hs * (h10 * v0 + h11 * v1) + hs * hs * (h20 * a0 + h21 * a1)
        if n_cols == 3:
            return pos
        d00, d01 = -30 * s2 + 60 * s3 - 30 * s4, 30 * s2 - 60 * s3 + 30 * s4
        d10, d11 = 1 - 18 * s2 + 32 * s3 - 15 * s4, -12 * s2 + 28 * s3 - 15 * s4
        d20, d21 = 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4), 0.5 * (3 * s2 - 8 * s3 + 5 * s4)
        vel = (d00 * p0 + d01 * p1) / hs + d10 * v0 + d11 * v1 + hs * (d20 * a0 + d21 * a1)
        return np.concatenate([pos, vel])


class StackedDop853(_Interpolant):
    """All DOP853 dense-output polynomials stacked, evaluated in one vectorised call.

    scipy's OdeSolution loops in Python over the segments a call touches; stacking the
    coefficients once makes evaluation at 1e5-1e6 times a few numpy operations. The
    polynomial is scipy's own (``Dop853DenseOutput._call_impl``), evaluated identically.
    Calling it with times (M,) [s] gives states (M, 6) (``position``: positions (M, 3)).

    Parameters
    ----------
    t_old : ndarray (S,)
        Start time of each of the S segments, increasing [s].
    h : ndarray (S,)
        Step size of each segment [s].
    y_old : ndarray (S, 6)
        State at each segment's start [m, m/s].
    coef : ndarray (K, S, 6)
        The K dense-output coefficients of each segment (scipy's ``F``, reversed).
    """

    def __init__(self, t_old, h, y_old, coef):
        self.t_old, self.h, self.y_old, self.coef = t_old, h, y_old, coef

    @classmethod
    def build(cls, sol) -> StackedDop853 | None:
        """Stack the segments of a solve_ivp dense output, or None if it is not all DOP853.

        Parameters
        ----------
        sol : scipy.integrate.OdeSolution
            The ``sol`` of a ``solve_ivp(..., method="DOP853", dense_output=True)`` result.

        Returns
        -------
        StackedDop853 or None
            The stacked interpolant; None when ``sol`` has no interpolants or any of them
            is not a ``Dop853DenseOutput``.
        """
        interps = getattr(sol, "interpolants", None)
        if not interps or any(type(p).__name__ != "Dop853DenseOutput" for p in interps):
            return None
        t_old = np.array([p.t_old for p in interps])
        order = np.argsort(t_old)
        h = np.array([p.h for p in interps])[order]
        y_old = np.array([p.y_old for p in interps])[order]
        coef = np.array([p.F[::-1] for p in interps])[order]  # (n_seg, n_coef, 6), reversed
        return cls(t_old[order], h, y_old, np.ascontiguousarray(coef.transpose(1, 0, 2)))

    @cached_property
    def _columns(self) -> np.ndarray:
        """coef, then y_old, component-major: (K + 1, 6, S)."""
        return np.concatenate([self.coef, self.y_old[None]]).transpose(0, 2, 1).copy()

    def _eval(self, t: np.ndarray, n_cols: int) -> np.ndarray:
        """The first n_cols state columns at times t (B,) [s], (n_cols, B)."""
        seg = np.clip(np.searchsorted(self.t_old, t, side="right") - 1, 0, len(self.t_old) - 1)
        x = (t - np.take(self.t_old, seg)) / np.take(self.h, seg)
        x1 = 1.0 - x
        coef = self._columns
        y = np.take(coef[0, :n_cols], seg, axis=1)
        y *= x
        for i in range(1, coef.shape[0] - 1):
            y += np.take(coef[i, :n_cols], seg, axis=1)
            y *= x if i % 2 == 0 else x1
        y += np.take(coef[-1, :n_cols], seg, axis=1)
        return y


__all__ = [
    "Trajectory",
    "QuinticHermite",
    "StackedDop853",
    "rotate_z",
    "body_to_inertial",
    "inertial_to_body",
]
