"""The common part of the measurement models: state frames, the chain rule, noise, wrapping.

A state x = [r (3) m, v (3) m/s, parameters...] is relative to the body's centre, in
the frame "inertial" (J2000 ecliptic axes) or "rotating" (body-fixed, spinning at
omega about +z, coinciding with the inertial frame at t = 0):

    r_I = Rz(omega t) r_B,    v_I = Rz(omega t) (v_B + w x r_B),    w = omega z_hat.

:class:`FrameConversion` turns a state into the inertial r_I, v_I and carries a model's
partials dh/dr_I, dh/dv_I back to the state's own r, v (dh/dr_B = h_r R + h_v R W,
dh/dv_B = h_v R, W the cross-product matrix of w). A model (:class:`Observable`)
implements the rule in the inertial frame only:

- ``_h(t_s, r_i, v_i, X)``: the predicted measurement (k, m) of k states at once;
- ``_partials(t_s, r_i, v_i, x)``: (h_r (m, 3), h_v (m, 3), [(index, block (m, p))]),
  the parameter columns given by their first index in x;
- optionally ``_truth(t_s, r_i, v_i, x)``: the noise-free simulated observable (m,)
  when it differs from ``_h`` (light time).

The base class keeps the bookkeeping: shapes, the Jacobian's assembly, R = diag(sigma^2),
residuals with angles wrapped to (-pi, pi], and noisy simulation.
"""

from __future__ import annotations

import numpy as np

FRAMES = ("inertial", "rotating")
"""Frames a state may be expressed in."""


def rotation_z(angle_rad: float) -> np.ndarray:
    """Rz(angle) (3, 3): a counter-clockwise rotation about +z.

    Parameters
    ----------
    angle_rad : float
        Angle [rad].

    Returns
    -------
    ndarray (3, 3)
        The rotation matrix.
    """
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi] [rad].

    Parameters
    ----------
    a : ndarray
        Angles [rad].

    Returns
    -------
    ndarray
        The same angles in (-pi, pi].
    """
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


class FrameConversion:
    """The state's frame -> inertial r, v, and the chain rule back.

    Parameters
    ----------
    frame : str
        "inertial" or "rotating" (:data:`FRAMES`).
    omega_rad_s : float
        The body's spin rate about +z [rad/s].
    """

    def __init__(self, frame: str, omega_rad_s: float):
        if frame not in FRAMES:
            raise ValueError(f"frame {frame!r}: valid frames are {', '.join(FRAMES)}")
        self.frame = frame
        self.omega_rad_s = float(omega_rad_s)
        w = self.omega_rad_s
        self._w = np.array([[0.0, -w, 0.0], [w, 0.0, 0.0], [0.0, 0.0, 0.0]])

    def inertial(self, t_s: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inertial position and velocity of states x (k, n).

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x : ndarray (k, n)
            States in this frame.

        Returns
        -------
        r_i : ndarray (k, 3)
            Position [m], inertial.
        v_i : ndarray (k, 3)
            Velocity [m/s], inertial.
        """
        r, v = x[:, 0:3], x[:, 3:6]
        if self.frame == "inertial":
            return r, v
        rot = rotation_z(self.omega_rad_s * t_s)
        return r @ rot.T, (v + r @ self._w.T) @ rot.T

    def chain(self, t_s: float, h_r: np.ndarray, h_v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Partials with respect to the inertial r, v -> with respect to the state's r, v.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        h_r : ndarray (m, 3)
            dh/dr_I.
        h_v : ndarray (m, 3)
            dh/dv_I.

        Returns
        -------
        dh_dr : ndarray (m, 3)
            dh/dr in this frame.
        dh_dv : ndarray (m, 3)
            dh/dv in this frame.
        """
        if self.frame == "inertial":
            return h_r, h_v
        rot = rotation_z(self.omega_rad_s * t_s)
        return h_r @ rot + h_v @ rot @ self._w, h_v @ rot


class Observable:
    """Base of the measurement models: the bookkeeping of the filters' protocol.

    Parameters
    ----------
    sigma : array_like (m,)
        Noise standard deviation per component, in the measurement's unit.
    frame : str
        The state's frame, "inertial" or "rotating".
    omega_rad_s : float
        The body's spin rate about +z [rad/s].
    name : str
        Name in the filter's records and the schedules.
    """

    dim = 0
    angle_components: tuple[int, ...] = ()

    def __init__(self, sigma, frame: str, omega_rad_s: float, name: str):
        sig = np.atleast_1d(np.asarray(sigma, dtype=float))
        if sig.shape != (self.dim,) or not np.all(np.isfinite(sig) & (sig > 0.0)):
            raise ValueError(f"{type(self).__name__}: sigma must be {self.dim} values > 0")
        self.sigma = sig
        self.frames = FrameConversion(frame, omega_rad_s)
        self.name = str(name)

    @property
    def frame(self) -> str:
        """The state's frame, "inertial" or "rotating"."""
        return self.frames.frame

    def _batch(self, x):
        arr = np.asarray(x, dtype=float)
        if arr.ndim not in (1, 2) or arr.shape[-1] < 6:
            raise ValueError(f"{self.name}: state must be (n,) or (k, n) with n >= 6")
        return np.atleast_2d(arr), arr.ndim == 1

    def predict(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """Predicted measurement h(t, x) of one state or k states at once.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x : ndarray (n,) or (k, n)
            State(s) in the model's frame.

        Returns
        -------
        ndarray (m,) or (k, m)
            h(t, x), in the measurement's unit.
        """
        X, single = self._batch(x)
        r_i, v_i = self.frames.inertial(float(t_s), X)
        z = self._h(float(t_s), r_i, v_i, X)
        return z[0] if single else z

    def jacobian(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """H = dh/dx (analytic, including the frame conversion) at one state.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x : ndarray (n,)
            State in the model's frame.

        Returns
        -------
        ndarray (m, n)
            The Jacobian.
        """
        X, _ = self._batch(x)
        r_i, v_i = self.frames.inertial(float(t_s), X[:1])
        h_r, h_v, params = self._partials(float(t_s), r_i[0], v_i[0], X[0])
        jac = np.zeros((self.dim, X.shape[1]))
        jac[:, 0:3], jac[:, 3:6] = self.frames.chain(float(t_s), h_r, h_v)
        for index, block in params:
            block = np.asarray(block, dtype=float).reshape(self.dim, -1)
            jac[:, index : index + block.shape[1]] += block
        return jac

    def noise_covariance(self) -> np.ndarray:
        """R = diag(sigma^2).

        Returns
        -------
        ndarray (m, m)
            The noise covariance, in the measurement's unit squared.
        """
        return np.diag(self.sigma**2)

    def residual(self, z: np.ndarray, zhat: np.ndarray) -> np.ndarray:
        """z - zhat, angle components wrapped to (-pi, pi].

        Parameters
        ----------
        z : ndarray (m,) or (k, m)
            Measured value(s).
        zhat : ndarray (m,) or (k, m)
            Predicted value(s).

        Returns
        -------
        ndarray (m,) or (k, m)
            The residual.
        """
        d = np.asarray(z, dtype=float) - np.asarray(zhat, dtype=float)
        if self.angle_components:
            d = np.array(d, copy=True)
            idx = list(self.angle_components)
            d[..., idx] = wrap_angle(d[..., idx])
        return d

    def simulate(
        self, t_s: float, x_true: np.ndarray, rng: np.random.Generator | None
    ) -> np.ndarray:
        """The observable made from the truth (light time where the model has it) plus noise.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x_true : ndarray (n,)
            The true state in the model's frame.
        rng : numpy.random.Generator or None
            Source of the Gaussian noise N(0, sigma^2); None for the noise-free value.

        Returns
        -------
        ndarray (m,)
            The simulated measurement.
        """
        X, _ = self._batch(x_true)
        r_i, v_i = self.frames.inertial(float(t_s), X[:1])
        z = np.asarray(self._truth(float(t_s), r_i, v_i, X[:1]), dtype=float).reshape(-1)
        if rng is not None:
            z = z + self.sigma * rng.standard_normal(self.dim)
        return z

    def _truth(self, t_s, r_i, v_i, X):
        return self._h(t_s, r_i, v_i, X)[0]

    def _h(self, t_s, r_i, v_i, X):  # pragma: no cover - the rule of a subclass
        raise NotImplementedError

    def _partials(self, t_s, r_i, v_i, x):  # pragma: no cover - the rule of a subclass
        raise NotImplementedError


def check_index(index: int | None, what: str) -> int | None:
    """A parameter's index in the state: None, or an int >= 6 (after r and v).

    Parameters
    ----------
    index : int or None
        The index given.
    what : str
        Its argument's name (for the message).

    Returns
    -------
    int or None
        The index.
    """
    if index is None:
        return None
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 6:
        raise ValueError(f"{what} must be an int >= 6 (after r, v) or None, got {index!r}")
    return int(index)


def state_value(X: np.ndarray, index: int | None, width: int = 1) -> np.ndarray | None:
    """The parameter columns X[:, index:index + width] (k, width), or None without an index.

    Parameters
    ----------
    X : ndarray (k, n)
        States.
    index : int or None
        First index of the parameter in the state.
    width : int, default 1
        Number of components.

    Returns
    -------
    ndarray (k, width) or None
        The parameter per state.
    """
    if index is None:
        return None
    if not 6 <= index <= X.shape[1] - width:
        raise ValueError(
            f"parameter index {index} outside the state's parameters (n = {X.shape[1]})"
        )
    return X[:, index : index + width]


__all__ = [
    "FRAMES",
    "FrameConversion",
    "Observable",
    "check_index",
    "rotation_z",
    "state_value",
    "wrap_angle",
]
