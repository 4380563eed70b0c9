"""Dense orbiter trajectories in the body (rotating) frame, with inertial views.

The inertial frame coincides with the body frame at t = 0 and the body spins about +z
at omega, so r_inertial(t) = Rz(omega t) r_body(t) and
v_inertial(t) = Rz(omega t) (v_body(t) + omega z_hat x r_body(t)).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def rotate_z(v: np.ndarray, angle_rad: np.ndarray | float) -> np.ndarray:
    """Rotate vectors v (N, 3) or (3,) about +z by angle_rad (N,) or scalar."""
    v = np.asarray(v, dtype=float)
    c = np.cos(angle_rad)
    s = np.sin(angle_rad)
    out = np.empty(np.broadcast(v[..., 0], c).shape + (3,))
    out[..., 0] = c * v[..., 0] - s * v[..., 1]
    out[..., 1] = s * v[..., 0] + c * v[..., 1]
    out[..., 2] = v[..., 2]
    return out


def body_to_inertial(state: np.ndarray, t_s: np.ndarray | float, omega_rad_s: float) -> np.ndarray:
    """Rotating-frame states (N, 6) or (6,) [m, m/s] at t_s -> inertial states, same shape."""
    state = np.asarray(state, dtype=float)
    r = state[..., :3]
    v = state[..., 3:]
    w_cross_r = np.stack([-omega_rad_s * r[..., 1], omega_rad_s * r[..., 0], 0.0 * r[..., 2]], -1)
    ang = omega_rad_s * np.asarray(t_s, dtype=float)
    return np.concatenate([rotate_z(r, ang), rotate_z(v + w_cross_r, ang)], axis=-1)


def inertial_to_body(state: np.ndarray, t_s: np.ndarray | float, omega_rad_s: float) -> np.ndarray:
    """Inverse of :func:`body_to_inertial`."""
    state = np.asarray(state, dtype=float)
    ang = -omega_rad_s * np.asarray(t_s, dtype=float)
    r = rotate_z(state[..., :3], ang)
    v = rotate_z(state[..., 3:], ang)
    w_cross_r = np.stack([-omega_rad_s * r[..., 1], omega_rad_s * r[..., 0], 0.0 * r[..., 2]], -1)
    return np.concatenate([r, v - w_cross_r], axis=-1)


@dataclass
class Trajectory:
    """A propagated orbit: dense rotating-frame state on [t0_s, t_end_s].

    ``status`` is ``"ok"`` (ran the full duration), ``"impact"`` (met the surface at
    t_end_s) or ``"escape"`` (left the escape sphere at t_end_s); ``message`` says more.
    ``t_nodes_s`` are the integrator's step times (N,), ``y_nodes`` the states there (N, 6).
    """

    name: str
    omega_rad_s: float
    t0_s: float
    t_end_s: float
    status: str
    message: str
    t_nodes_s: np.ndarray
    y_nodes: np.ndarray
    _sol: object = field(repr=False, default=None)
    nfev: int = 0

    def state(self, t_s: np.ndarray | float) -> np.ndarray:
        """Rotating-frame state at t_s: scalar -> (6,), (N,) -> (N, 6) [m, m/s]."""
        t = np.asarray(t_s, dtype=float)
        if self._sol is None:  # a trajectory of one instant (e.g. started inside the body)
            y = np.broadcast_to(self.y_nodes[0], t.shape + (6,)).copy()
            return y
        if np.any(t < self.t0_s - 1e-9) or np.any(t > self.t_end_s + 1e-9):
            raise ValueError(
                f"time outside the trajectory [{self.t0_s}, {self.t_end_s}] s of {self.name!r}"
            )
        y = self._sol(t)
        return y.T if t.ndim else y

    def position(self, t_s: np.ndarray | float) -> np.ndarray:
        """Rotating-frame position at t_s: scalar -> (3,), (N,) -> (N, 3) [m]."""
        return self.state(t_s)[..., :3]

    def state_inertial(self, t_s: np.ndarray | float) -> np.ndarray:
        """Inertial state at t_s (frame = body frame at t=0): (6,) or (N, 6) [m, m/s]."""
        return body_to_inertial(self.state(t_s), t_s, self.omega_rad_s)

    def position_inertial(self, t_s: np.ndarray | float) -> np.ndarray:
        """Inertial position at t_s: (3,) or (N, 3) [m]."""
        return self.state_inertial(t_s)[..., :3]

    @property
    def duration_s(self) -> float:
        return self.t_end_s - self.t0_s

    def sample_times(self, step_s: float) -> np.ndarray:
        """Uniform times from t0_s to t_end_s inclusive, spacing <= step_s, (N,) [s]."""
        n = max(int(np.ceil(self.duration_s / step_s)), 1)
        return np.linspace(self.t0_s, self.t_end_s, n + 1)


__all__ = ["Trajectory", "rotate_z", "body_to_inertial", "inertial_to_body"]
