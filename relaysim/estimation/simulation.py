"""A filter case end to end: the truth orbit, its observations, the filter on them.

The truth is propagated by the run's own propagator (:func:`~relaysim.physics.propagate.
propagate`, Hairer's DOP853 on the body-frame equations, impact and escape as results),
independent of the filter's (:class:`~relaysim.estimation.dynamics_propagator.
DynamicsPropagator`, scipy's DOP853 on the variational equations). Each measurement
model simulates its observable from the truth in the filter's frame
(:meth:`MeasurementModel.simulate`), with the truth's parameters appended to the state.
:func:`run_case` then runs a filter from an a-priori state and covariance and returns
the result with the truth for the error tables and the Monte Carlo.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..physics.body import Ellipsoid
from ..physics.propagate import PropagationSettings, propagate
from ..physics.trajectory import Trajectory, body_to_inertial
from .kalman import FilterResult, SequentialFilter
from .models import Observation
from .state import StateLayout


@dataclass(frozen=True)
class Truth:
    """The true orbit in a filter's frame, with the true parameter values.

    Parameters
    ----------
    trajectory : Trajectory
        The truth, body frame (its status says whether it impacted or escaped).
    frame : str
        The filter's frame ("inertial" or "rotating").
    parameters : ndarray (P,)
        The true values of the layout's parameters, in layout order.
    """

    trajectory: Trajectory
    frame: str
    parameters: np.ndarray

    def state(self, t_s) -> np.ndarray:
        """The true full state [r, v, p] at t_s (scalar -> (n,), array (T,) -> (T, n)).

        Parameters
        ----------
        t_s : float or ndarray (T,)
            Times within the trajectory [s].

        Returns
        -------
        ndarray (n,) or (T, n)
            In the filter's frame [m, m/s, parameter units].
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        y = self.trajectory.state(t)
        if self.frame == "inertial":
            y = body_to_inertial(y, t, self.trajectory.omega_rad_s)
        out = np.hstack([y, np.broadcast_to(self.parameters, (len(t), len(self.parameters)))])
        return out[0] if np.ndim(t_s) == 0 else out


def simulate_truth(
    body: Ellipsoid,
    dynamics,
    state0_body: np.ndarray,
    duration_s: float,
    layout: StateLayout,
    parameters: Sequence[float] = (),
    rtol: float = 1e-12,
) -> Truth:
    """Propagate the true orbit with the run's propagator.

    Parameters
    ----------
    body : Ellipsoid
        The body (impact surface, spin).
    dynamics : GravityModel or Dynamics
        The true equations of motion in the body frame (or inertial, omega 0).
    state0_body : ndarray (6,)
        Initial state, body (rotating) frame [m, m/s].
    duration_s : float
        Arc length [s].
    layout : StateLayout
        The filter's state (its frame and parameter count).
    parameters : sequence of float
        True values of the layout's parameters (layout order).
    rtol : float, default 1e-12
        Integrator tolerance.

    Returns
    -------
    Truth
        The truth; its trajectory may end early (status "impact" or "escape").

    Raises
    ------
    ValueError
        If the number of parameter values is not the layout's.
    """
    p = np.asarray(parameters, dtype=float)
    if len(p) != len(layout.parameters):
        raise ValueError(
            f"{len(p)} true parameter values for the layout's {len(layout.parameters)} "
            f"({', '.join(q.name for q in layout.parameters)})"
        )
    tr = propagate("truth", body, dynamics, state0_body, duration_s, PropagationSettings(rtol))
    return Truth(tr, layout.frame, p)


def simulate_observations(
    truth: Truth,
    schedule: Sequence[tuple[float, object]],
    rng: np.random.Generator,
) -> list[Observation]:
    """Observations of the truth at the scheduled (t_s, model) pairs, in time order.

    Parameters
    ----------
    truth : Truth
        The true orbit.
    schedule : sequence of (float, MeasurementModel)
        When and what to measure; epochs beyond the truth's end are left out.
    rng : numpy.random.Generator
        The noise.

    Returns
    -------
    list of Observation
        Sorted by epoch (stable for equal epochs).
    """
    end = truth.trajectory.t_end_s
    out = []
    for t, model in sorted(schedule, key=lambda item: item[0]):
        if t <= end:
            out.append(Observation(float(t), model.simulate(float(t), truth.state(t), rng), model))
    return out


@dataclass(frozen=True)
class CaseResult:
    """A filter run with its truth.

    Parameters
    ----------
    result : FilterResult
        The filter's records and final state.
    truth : Truth
        The truth it is compared with.
    layout : StateLayout
        The state's names and units.
    """

    result: FilterResult
    truth: Truth
    layout: StateLayout

    def errors(self) -> tuple[np.ndarray, np.ndarray]:
        """(t_s (T,), estimate − truth (T, n)) at the records' epochs.

        Returns
        -------
        tuple of ndarray
            Epochs [s] and errors [state units].
        """
        t = np.array([r.t_s for r in self.result.records])
        x = np.array([r.x for r in self.result.records])
        return t, x - self.truth.state(t)


def run_case(
    filt: SequentialFilter,
    truth: Truth,
    observations: Sequence[Observation],
    x0: np.ndarray,
    p0: np.ndarray,
    layout: StateLayout,
    t0_s: float = 0.0,
    on_result: Callable[[FilterResult], None] | None = None,
) -> CaseResult:
    """Run ``filt`` on ``observations`` from (x0, p0) at t0 and keep the truth with it.

    Parameters
    ----------
    filt : SequentialFilter
        An EKF or UKF with its propagator.
    truth : Truth
        The truth.
    observations : sequence of Observation
        Time-ordered.
    x0 : ndarray (n,)
        A-priori state at t0.
    p0 : ndarray (n, n)
        A-priori covariance.
    layout : StateLayout
        The state.
    t0_s : float, default 0
        The a priori's epoch [s].
    on_result : callable, optional
        Called with the FilterResult (e.g. to log it).

    Returns
    -------
    CaseResult
        The result and its truth.
    """
    result = filt.run(t0_s, np.asarray(x0, float), np.asarray(p0, float), observations)
    if on_result is not None:
        on_result(result)
    return CaseResult(result, truth, layout)


__all__ = ["CaseResult", "Truth", "run_case", "simulate_observations", "simulate_truth"]
