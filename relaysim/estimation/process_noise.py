"""Process noise from a continuous white-noise acceleration, discretised over each step.

The unmodelled acceleration is white noise w(t) of power spectral density q [m^2/s^3]
per axis, entering the velocity: d/dt [r, v] = [v, a(r, v)] + G w with G = [0; I]. Over
a step of dt seconds the discrete covariance it adds is the integral of
Φ(s) G q Gᵀ Φ(s)ᵀ over s in [0, dt] with the double integrator's Φ(s) = [[I, s I], [0, I]]:

    Q(dt) = q [[dt^3/3 I, dt^2/2 I],
               [dt^2/2 I, dt     I]]

on the (r, v) block. Parameters are constant (zeros) unless a per-parameter random-walk
PSD q_p [unit^2/s] is given, which adds q_p dt on their diagonal. Q is always computed
from the step's dt, never a fixed matrix per step: a filter's prediction over dt calls
``process_noise(dt_s)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


def white_noise_acceleration(dt_s: float, q_m2_s3: float, n: int = 6) -> np.ndarray:
    """Discrete covariance of a white-noise acceleration of PSD q over dt, (n, n).

    Parameters
    ----------
    dt_s : float
        Step length [s]; its absolute value is used (a backward step adds the same noise).
    q_m2_s3 : float
        PSD of the acceleration noise per axis [m^2/s^3], >= 0.
    n : int, default 6
        State length (>= 6); components beyond the sixth get zeros.

    Returns
    -------
    ndarray (n, n)
        Q(dt) [m^2, m^2/s, m^2/s^2 on the (r, v) block; 0 elsewhere].
    """
    if not (math.isfinite(q_m2_s3) and q_m2_s3 >= 0.0):
        raise ValueError(f"white_noise_acceleration: q_m2_s3 must be finite and >= 0: {q_m2_s3}")
    if n < 6:
        raise ValueError(f"white_noise_acceleration: n must be >= 6, got {n}")
    dt = abs(float(dt_s))
    i3 = np.eye(3)
    q = np.zeros((n, n))
    q[:3, :3] = dt**3 / 3.0 * i3
    q[:3, 3:6] = q[3:6, :3] = dt**2 / 2.0 * i3
    q[3:6, 3:6] = dt * i3
    return q_m2_s3 * q


@dataclass(frozen=True)
class WhiteNoiseAcceleration:
    """Process-noise model: white acceleration noise plus optional parameter random walks.

    Call it with a step length to get that step's Q; filters and linear covariance
    analysis take it as the ``process_noise`` callable.

    Parameters
    ----------
    q_m2_s3 : float
        PSD of the acceleration noise per axis [m^2/s^3], >= 0.
    n : int, default 6
        State length (6 + number of parameters).
    parameter_psd : sequence of float, default ()
        Random-walk PSD of each parameter [unit^2/s], in state order after the sixth
        component; empty means every parameter is constant. Length 0 or n - 6.
    """

    q_m2_s3: float
    n: int = 6
    parameter_psd: Sequence[float] = ()

    def __post_init__(self):
        psd = tuple(float(p) for p in self.parameter_psd)
        if psd and len(psd) != self.n - 6:
            raise ValueError(
                f"WhiteNoiseAcceleration: parameter_psd has {len(psd)} entries, the state "
                f"has {self.n - 6} parameters"
            )
        if any(not (math.isfinite(p) and p >= 0.0) for p in psd):
            raise ValueError(f"WhiteNoiseAcceleration: parameter_psd must be >= 0: {psd}")
        object.__setattr__(self, "parameter_psd", psd)
        white_noise_acceleration(0.0, self.q_m2_s3, self.n)  # validates q and n

    def __call__(self, dt_s: float) -> np.ndarray:
        """Q(dt) for a step of dt seconds.

        Parameters
        ----------
        dt_s : float
            Step length [s].

        Returns
        -------
        ndarray (n, n)
            The step's process-noise covariance.
        """
        q = white_noise_acceleration(dt_s, self.q_m2_s3, self.n)
        if self.parameter_psd:
            idx = np.arange(6, self.n)
            q[idx, idx] = np.asarray(self.parameter_psd) * abs(float(dt_s))
        return q

    def scaled(self, factor: float) -> WhiteNoiseAcceleration:
        """The same model with every PSD multiplied by a factor (a mistuned filter).

        Parameters
        ----------
        factor : float
            Multiplier, >= 0.

        Returns
        -------
        WhiteNoiseAcceleration
            The scaled model.
        """
        return WhiteNoiseAcceleration(
            self.q_m2_s3 * factor, self.n, tuple(p * factor for p in self.parameter_psd)
        )


def zero_process_noise(n: int):
    """A process-noise callable that adds nothing (a deterministic model).

    Parameters
    ----------
    n : int
        State length.

    Returns
    -------
    callable
        dt_s -> zeros (n, n).
    """

    def _zero(dt_s: float) -> np.ndarray:
        return np.zeros((n, n))

    return _zero
