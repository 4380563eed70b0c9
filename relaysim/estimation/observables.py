"""Measurement models near the body: position, relay range to a surface probe, OpNav angles.

Each model follows the filters' protocol (``name``, ``dim``, ``predict``, ``jacobian``,
``noise_covariance``, ``residual``, ``simulate``; :mod:`.observable_base`), is told
the state's frame ("inertial": J2000 ecliptic axes, body-centred; "rotating": body-fixed)
and takes the index in x of any parameter it needs, so it depends on no state layout.

- :class:`PositionObservable`: z = r in a chosen frame (sigma_m per axis).
- :class:`RelayRange`: the one-way-equivalent two-way range orbiter <-> a probe fixed on
  the body, |r_B - p_B| + c d / 2 + b, with the probe p_B known or three states, an
  optional transponder-delay state d [s] and range-bias state b [m]. ``predict`` is the
  instantaneous geometric range; ``light_time=True`` (and always :meth:`simulate`) solves
  the exchange with :func:`relaysim.physics.lighttime.two_way_light_time`, the orbiter
  on its straight line r + v (t' - t) over the exchange (microseconds: the curvature
  is ~1e-14 m), tagged at the midpoint t. The two agree to ~1e-9 m at 100 km.
- :class:`OpticalAngles`: the line of sight -r_I from the spacecraft to the body's
  centre as ecliptic longitude and latitude [rad] (J2000 ecliptic axes), 25 urad (seed
  001). Light time (~1e-6 s) and aberration are neglected.

:data:`OBSERVABLES` is the registry of the measurement types by the names users type;
the DSN types are in :mod:`.dsn`.
"""

from __future__ import annotations

import numpy as np

from ..physics.constants import C_M_S
from ..physics.lighttime import two_way_light_time
from ..physics.registry import lookup
from ..physics.trajectory import Trajectory, inertial_to_body, rotate_z
from .dsn import Ddor, DsnDoppler, DsnRange
from .observable_base import FRAMES, Observable, check_index, rotation_z, state_value


class PositionObservable(Observable):
    """z = r in ``measurement_frame`` (the state's frame by default), sigma_m per axis.

    Parameters
    ----------
    sigma_m : float, default 10.0
        Noise per axis [m] (seed 002: 10 m).
    frame : str, default "inertial"
        The state's frame.
    omega_rad_s : float, default 0.0
        The body's spin rate [rad/s].
    measurement_frame : str, optional
        Frame of the measured position ("inertial" or "rotating"; default ``frame``).
    name : str, default "position"
        Name in the records.
    """

    dim = 3

    def __init__(
        self,
        sigma_m=10.0,
        frame="inertial",
        omega_rad_s=0.0,
        measurement_frame=None,
        name="position",
    ):
        super().__init__(np.full(3, float(sigma_m)), frame, omega_rad_s, name)
        self.measurement_frame = frame if measurement_frame is None else measurement_frame
        if self.measurement_frame not in FRAMES:
            raise ValueError(f"measurement_frame {measurement_frame!r}: valid {FRAMES}")

    def _to_measured(self, t_s):
        if self.measurement_frame == "inertial":
            return np.eye(3)
        return rotation_z(-self.frames.omega_rad_s * t_s)

    def _h(self, t_s, r_i, v_i, X):
        return r_i @ self._to_measured(t_s).T

    def _partials(self, t_s, r_i, v_i, x):
        return self._to_measured(t_s), np.zeros((3, 3)), []


class RelayRange(Observable):
    """Two-way range orbiter <-> surface probe, one-way equivalent [m].

    z = |r_B - p_B| + c d / 2 + b, p_B the probe in the body frame.

    Parameters
    ----------
    probe_b_m : array_like (3,), optional
        The probe's known body-frame position [m]; give this or ``probe_index``.
    probe_index : int, optional
        Index in x of the probe's three body-frame coordinates [m].
    sigma_m : float, default 1.0
        Range noise [m].
    frame : str, default "inertial"
        The state's frame.
    omega_rad_s : float, default 0.0
        The body's spin rate [rad/s] (the probe turns with the body).
    delay_index : int, optional
        Index of a transponder-delay state d [s] (adds c d / 2).
    bias_index : int, optional
        Index of a range-bias state b [m].
    light_time : bool, default False
        Predict with the light-time solution too (slower: one solve per state).
    name : str, default "relay_range"
        Name in the records.
    """

    dim = 1

    def __init__(
        self,
        probe_b_m=None,
        probe_index=None,
        sigma_m=1.0,
        frame="inertial",
        omega_rad_s=0.0,
        delay_index=None,
        bias_index=None,
        light_time=False,
        name="relay_range",
    ):
        super().__init__([sigma_m], frame, omega_rad_s, name)
        if (probe_b_m is None) == (probe_index is None):
            raise ValueError("RelayRange: give exactly one of probe_b_m, probe_index")
        self.probe_b_m = None if probe_b_m is None else np.asarray(probe_b_m, float).reshape(3)
        self.probe_index = check_index(probe_index, "probe_index")
        self.delay_index = check_index(delay_index, "delay_index")
        self.bias_index = check_index(bias_index, "bias_index")
        self.light_time = bool(light_time)

    def _probe_and_extra(self, X):
        p = state_value(X, self.probe_index, 3)
        p = np.broadcast_to(self.probe_b_m, (len(X), 3)) if p is None else p
        extra = np.zeros(len(X))
        d = state_value(X, self.delay_index)
        if d is not None:
            extra = extra + 0.5 * C_M_S * d[:, 0]
        b = state_value(X, self.bias_index)
        if b is not None:
            extra = extra + b[:, 0]
        return p, extra, (np.zeros(len(X)) if d is None else d[:, 0])

    def _h(self, t_s, r_i, v_i, X):
        if self.light_time:
            return np.array(
                [
                    self._truth(t_s, r_i[j : j + 1], v_i[j : j + 1], X[j : j + 1])
                    for j in range(len(X))
                ]
            )
        p, extra, _ = self._probe_and_extra(X)
        r_b = rotate_z(r_i, -self.frames.omega_rad_s * t_s)
        return (np.linalg.norm(r_b - p, axis=1) + extra)[:, None]

    def _truth(self, t_s, r_i, v_i, X):
        """Midpoint-tagged light-time solution, the orbiter on its straight line."""
        p, extra, delay = self._probe_and_extra(X)
        w, r0, v0 = self.frames.omega_rad_s, r_i[0], v_i[0]

        def line(t):  # rotating-frame states (N, 6) along the straight inertial line
            dt = (np.asarray(t) - t_s)[:, None]
            return inertial_to_body(
                np.hstack([r0 + v0 * dt, np.broadcast_to(v0, dt.shape[:1] + (3,))]), t, w
            )

        traj = Trajectory(
            self.name,
            w,
            t_s - 1.0,
            t_s + 1.0,
            "ok",
            "straight line",
            np.array([t_s - 1.0, t_s + 1.0]),
            line(np.array([t_s - 1.0, t_s + 1.0])),
            line,
        )
        t_tx = t_s
        for _ in range(2):  # centre the exchange's midpoint on t_s
            sol = two_way_light_time(traj, p[0], t_tx, delay[0], "midpoint")
            t_tx = t_tx - (sol.t_tag_s[0] - t_s)
        return np.array([sol.two_way_range_m[0] + extra[0]])

    def _partials(self, t_s, r_i, v_i, x):
        X = x[None, :]
        p, _, _ = self._probe_and_extra(X)
        rot = rotation_z(self.frames.omega_rad_s * t_s)
        d_b = r_i @ rot - p[0]  # r_B - p_B
        u_b = d_b / np.linalg.norm(d_b)
        params = []
        if self.probe_index is not None:
            params.append((self.probe_index, -u_b[None, :]))
        if self.delay_index is not None:
            params.append((self.delay_index, np.array([[0.5 * C_M_S]])))
        if self.bias_index is not None:
            params.append((self.bias_index, np.ones((1, 1))))
        return (u_b @ rot.T)[None, :], np.zeros((1, 3)), params

    def hessian(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """d^2 h / dx^2 (1, n, n) at one state: the range's curvature (the second-order EKF).

        With d = R^T r - p (R the body's rotation for an inertial state, I for a rotating
        one), u = d / |d| and M = (I - u u^T) / |d|: the (r, r) block is R M R^T, the
        (p, p) block M and the (r, p) blocks -R M when the probe is estimated. Velocity,
        delay and bias enter linearly (zero blocks); the light-time terms are neglected.

        Parameters
        ----------
        t_s : float
            Epoch [s].
        x : ndarray (n,)
            The state.

        Returns
        -------
        ndarray (1, n, n)
            The Hessian [1/m].
        """
        x = np.asarray(x, dtype=float)
        k = self.probe_index
        p = self.probe_b_m if k is None else x[k : k + 3]
        rot = (
            rotation_z(self.frames.omega_rad_s * t_s)
            if self.frames.frame == "inertial"
            else np.eye(3)
        )
        d = x[:3] @ rot - p
        rho = float(np.linalg.norm(d))
        u = d / rho
        m = (np.eye(3) - np.outer(u, u)) / rho
        out = np.zeros((1, x.shape[0], x.shape[0]))
        rm = rot @ m
        out[0, :3, :3] = rm @ rot.T
        if k is not None:
            out[0, k : k + 3, k : k + 3] = m
            out[0, :3, k : k + 3] = -rm
            out[0, k : k + 3, :3] = -rm.T
        return out


class OpticalAngles(Observable):
    """Line of sight from the spacecraft to the body's centre: ecliptic (lon, lat) [rad].

    The direction -r_I in J2000 ecliptic axes: lon = atan2(-y, -x), lat = asin(-z / |r|).

    Parameters
    ----------
    sigma_rad : float, default 25e-6
        Noise per angle [rad] (seed 001: 25 urad).
    frame : str, default "inertial"
        The state's frame.
    omega_rad_s : float, default 0.0
        The body's spin rate [rad/s].
    name : str, default "optical"
        Name in the records.
    """

    dim = 2
    angle_components = (0, 1)

    def __init__(self, sigma_rad=25e-6, frame="inertial", omega_rad_s=0.0, name="optical"):
        super().__init__(np.full(2, float(sigma_rad)), frame, omega_rad_s, name)

    def _h(self, t_s, r_i, v_i, X):
        u = -r_i
        return np.column_stack(
            [np.arctan2(u[:, 1], u[:, 0]), np.arctan2(u[:, 2], np.hypot(u[:, 0], u[:, 1]))]
        )

    def _partials(self, t_s, r_i, v_i, x):
        ux, uy, uz = -r_i
        rho2 = ux * ux + uy * uy
        rho, n2 = np.sqrt(rho2), rho2 + uz * uz
        d_lon = np.array([-uy, ux, 0.0]) / rho2
        d_lat = np.array([-ux * uz, -uy * uz, rho2]) / (n2 * rho)
        return -np.vstack([d_lon, d_lat]), np.zeros((2, 3)), []  # d/dr = -d/du


class CameraAngles(Observable):
    """Line of sight to the body's centre as two angles in an inertially pointed camera.

    The camera's boresight e3 is a given inertial direction (where the spacecraft points
    it: at the body, from its own estimate), e1 and e2 complete a right-handed frame, and
    z = (atan2(u . e1, u . e3), atan2(u . e2, u . e3)) with u = -r_I, the direction to the
    body's centre. The same datum as :class:`OpticalAngles`, without its ecliptic
    longitude, which is singular where the line of sight passes the frame's poles (a
    polar orbit does twice a revolution).

    Parameters
    ----------
    boresight_i : array_like (3,)
        The camera's boresight, inertial (normalised here; any length > 0).
    sigma_rad : float, default 25e-6
        Noise per angle [rad] (seed 001: 25 urad).
    frame : str, default "inertial"
        The state's frame.
    omega_rad_s : float, default 0.0
        The body's spin rate [rad/s].
    name : str, default "camera"
        Name in the records.
    """

    dim = 2
    angle_components = (0, 1)

    def __init__(self, boresight_i, sigma_rad=25e-6, frame="inertial", omega_rad_s=0.0,
                 name="camera"):  # fmt: skip
        super().__init__(np.full(2, float(sigma_rad)), frame, omega_rad_s, name)
        e3 = np.asarray(boresight_i, dtype=float).reshape(3)
        norm = float(np.linalg.norm(e3))
        if not norm > 0.0:
            raise ValueError("CameraAngles: the boresight must not be zero")
        e3 = e3 / norm
        helper = np.array([0.0, 0.0, 1.0]) if abs(e3[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        e1 = np.cross(helper, e3)
        e1 /= np.linalg.norm(e1)
        self.axes = np.vstack([e1, np.cross(e3, e1), e3])
        """Rows e1, e2, e3 (inertial)."""

    def _h(self, t_s, r_i, v_i, X):
        c = -r_i @ self.axes.T
        return np.column_stack([np.arctan2(c[:, 0], c[:, 2]), np.arctan2(c[:, 1], c[:, 2])])

    def _partials(self, t_s, r_i, v_i, x):
        e1, e2, e3 = self.axes
        c = -np.asarray(r_i, dtype=float).reshape(3) @ self.axes.T  # r_i of one state (3,)
        rows = []
        for e, p in ((e1, c[0]), (e2, c[1])):
            q = c[2]
            rows.append(-(q * e - p * e3) / (p * p + q * q))  # d/dr = -d/du
        return np.vstack(rows), np.zeros((2, 3)), []


OBSERVABLES: dict[str, type[Observable]] = {
    "position": PositionObservable,
    "relay_range": RelayRange,
    "dsn_range": DsnRange,
    "dsn_doppler": DsnDoppler,
    "ddor": Ddor,
    "optical": OpticalAngles,
    "camera": CameraAngles,
}
"""Measurement type -> model class, by the names users type."""


def make_observable(kind: str, **kwargs) -> Observable:
    """A measurement model by type name; an unknown name lists the valid ones.

    Parameters
    ----------
    kind : str
        A key of :data:`OBSERVABLES`.
    **kwargs
        The model's constructor arguments.

    Returns
    -------
    Observable
        The model.
    """
    return lookup(OBSERVABLES, kind, "measurement type")(**kwargs)


__all__ = [
    "OBSERVABLES",
    "CameraAngles",
    "OpticalAngles",
    "PositionObservable",
    "RelayRange",
    "make_observable",
]
