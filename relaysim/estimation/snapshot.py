"""Snapshot estimators of the ranging exchanges: one trilateration fix at a time.

- :class:`OrbiterSnapshot`: after each round of exchanges, the latest range of every
  probe whose tag lies within ``window_s`` of the round's; with >= ``min_anchors`` of
  them, a fix of the orbiter (anchors: the probes, body frame), the previous good fix as
  the initial guess while it is at most ``guess_max_age_s`` old.
- :func:`probe_pass_fix`: after a contact window, that pass's ranges of one probe, the
  anchors at the orbiter's positions at the tag epochs; Gauss-Newton to convergence.

Every fix passes the gates of :func:`vet_fix` (a wrong answer is never reported "ok"):
the range residual RMS against the noise, the side of the probes' plane an orbiter fix
lies on, and, for an orbiter, the spread of the ranges' epochs (a snapshot fix does not
model the motion between them). Each fix is a
:class:`~relaysim.estimation.fixes.FixResult` with its epoch, target, error
against the truth and the Cramér-Rao bound of its geometry at the truth.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from .bounds import range_crlb
from .fixes import FixResult
from .measurements import RangeRecord
from .trilateration import trilaterate

RESIDUAL_GATE_SIGMA = 4.0
"""A fix whose range residual RMS exceeds this many sigma (+ 1 mm) is flagged."""

MAX_EPOCH_SPREAD_S = 1.0
"""An orbiter fix from ranges tagged further apart than this is flagged "mixed-epochs"."""


def vet_fix(res, anchors_m: np.ndarray, sigma_m: float, outward: np.ndarray | None = None):
    """Status and message of a solver's fix after the residual and side gates.

    Parameters
    ----------
    res : FixResult
        The solver's fix.
    anchors_m : ndarray (M, 3)
        The anchors used [m].
    sigma_m : float
        Range noise standard deviation [m].
    outward : ndarray (3,), optional
        For an orbiter fix, the outward direction at the probes: a fix on the other side
        of their centroid is the mirror solution inside the body.

    Returns
    -------
    tuple of (str, str)
        (status, message): the solver's own when it is not "ok"; "inconsistent" when
        the residual RMS exceeds :data:`RESIDUAL_GATE_SIGMA` sigma + 1 mm;
        "implausible" for a fix below the probes' plane; else ("ok", its message).
    """
    if res.status != "ok":
        return res.status, res.message
    limit = RESIDUAL_GATE_SIGMA * sigma_m + 1e-3
    if not res.residual_rms_m <= limit:
        return "inconsistent", (
            f"range residual RMS {res.residual_rms_m:.4g} m > {limit:.4g} m "
            f"({RESIDUAL_GATE_SIGMA:g} sigma): diverged, or ranges of different epochs"
        )
    if outward is not None and float(np.dot(res.position_m - anchors_m.mean(axis=0), outward)) <= 0:
        return "implausible", "fix below the probes' plane (mirror solution inside the body)"
    return "ok", res.message


def fix_record(t_s, target, kind, res, truth_m, anchors_m, sigma_m, status, message) -> FixResult:
    """The run's record of one fix: its epoch and target, its error against the truth and
    the CRLB of its geometry at the truth.

    Parameters
    ----------
    t_s : float
        Epoch [s].
    target : str
        The node fixed.
    kind : str
        "orbiter" or "probe".
    res : FixResult
        The solver's fix.
    truth_m : ndarray (3,)
        True position at t_s [m].
    anchors_m : ndarray (M, 3)
        Anchors used [m].
    sigma_m : float
        Range noise standard deviation [m].
    status, message : str
        From :func:`vet_fix` (and the epoch gate).

    Returns
    -------
    FixResult
        ``res`` with t_s, target, kind, error_m, status and message set, and pdop and
        crlb_m at the truth.
    """
    bound = range_crlb(truth_m, anchors_m, sigma_m)
    return replace(
        res,
        t_s=float(t_s),
        target=target,
        kind=kind,
        n_anchors=len(anchors_m),
        error_m=float(np.linalg.norm(res.position_m - truth_m)),
        crlb_m=float(bound.crlb_m),
        pdop=float(bound.pdop),
        status=status,
        message=message,
    )


class OrbiterSnapshot:
    """Orbiter fixes from the latest range of each probe, one per round of exchanges.

    Parameters
    ----------
    orbiter : str
        The orbiter's name.
    truth : callable
        t [s] -> the orbiter's true body-frame position (3,) [m], for the error.
    sigma_m : float
        Range noise standard deviation [m].
    method : str
        Trilateration method (``FIX_METHODS``).
    window_s : float
        A probe's latest range joins a fix when tagged at most this long before it [s].
    min_anchors : int
        Fewest ranges for a fix.
    guess_max_age_s : float
        The previous good fix is the initial guess while at most this old [s].
    gn_options : dict
        ``iterations``, ``tol_m`` and ``max_iterations`` for Gauss-Newton.
    """

    def __init__(self, orbiter: str, truth: Callable, sigma_m: float, method: str,
                 window_s: float, min_anchors: int, guess_max_age_s: float,
                 gn_options: dict):  # fmt: skip
        self.orbiter, self.truth, self.sigma_m, self.method = orbiter, truth, sigma_m, method
        self.window_s, self.min_anchors = window_s, min_anchors
        self.guess_max_age_s, self.gn_options = guess_max_age_s, dict(gn_options)
        self.latest: dict[str, RangeRecord] = {}
        self.previous: tuple[float, np.ndarray] | None = None

    def update(self, batch: Sequence[RangeRecord]) -> FixResult | None:
        """Take one round's records; the fix they allow, or None (too few fresh ranges).

        Parameters
        ----------
        batch : sequence of RangeRecord
            The round's exchanges, at least one.

        Returns
        -------
        FixResult or None
        """
        for rec in batch:
            self.latest[rec.probe] = rec
        t_fix = max(rec.t_tag_s for rec in batch)
        fresh = [r for r in self.latest.values() if t_fix - r.t_tag_s <= self.window_s]
        if len(fresh) < self.min_anchors:
            return None
        anchors = np.array([r.r_probe_m for r in fresh])
        ranges = np.array([r.measured_range_m for r in fresh])
        outward = anchors.mean(axis=0)
        kw = {"range_sigma_m": self.sigma_m,
              "prior_normal": outward / max(np.linalg.norm(outward), 1e-300)}  # fmt: skip
        if self.method == "gauss-newton":
            kw.update(self.gn_options)
            prev = self.previous
            if prev is not None and t_fix - prev[0] <= self.guess_max_age_s:
                kw["x0_m"] = prev[1]
        res = trilaterate(anchors, ranges, self.method, **kw)
        status, message = vet_fix(res, anchors, self.sigma_m, kw["prior_normal"])
        spread_s = t_fix - min(r.t_tag_s for r in fresh)
        if status == "ok" and spread_s > MAX_EPOCH_SPREAD_S:
            status = "mixed-epochs"
            message = (
                f"ranges from epochs {spread_s:.4g} s apart: the orbiter's motion between "
                "them is not modelled (use schedule = simultaneous)"
            )
        if status == "ok":
            self.previous = (t_fix, res.position_m)
        return fix_record(t_fix, self.orbiter, "orbiter", res, self.truth(t_fix), anchors,
                          self.sigma_m, status, message)  # fmt: skip


def probe_pass_fix(
    t_s: float,
    probe: str,
    records: Sequence[RangeRecord],
    anchors_m: np.ndarray,
    prior_m: np.ndarray,
    truth_m: np.ndarray,
    sigma_m: float,
    min_samples: int,
    gn_options: dict,
) -> FixResult:
    """The fix of one probe from one pass's ranges, anchored at the orbiter's positions.

    Parameters
    ----------
    t_s : float
        Epoch of the fix (the end of the pass) [s].
    probe : str
        The probe's name.
    records : sequence of RangeRecord
        The pass's ranges (already downsampled).
    anchors_m : ndarray (M, 3)
        The orbiter's body-frame positions at the records' tag epochs [m].
    prior_m : ndarray (3,)
        Initial guess (the nominal site) [m].
    truth_m : ndarray (3,)
        The probe's true position [m].
    sigma_m : float
        Range noise standard deviation [m].
    min_samples : int
        Fewest ranges for a fix; fewer give status "too-few-anchors".
    gn_options : dict
        ``tol_m`` and ``max_iterations`` of the Gauss-Newton solve (run to convergence).

    Returns
    -------
    FixResult
    """
    if len(records) < min_samples:
        return FixResult(
            position_m=np.asarray(prior_m, dtype=float).copy(), status="too-few-anchors",
            message=f"{len(records)} ranges in the pass < {min_samples}",
            method="gauss-newton", iterations=0, n_anchors=len(records), pdop=np.inf,
            crlb_m=np.inf, condition=np.inf, residual_rms_m=np.nan, t_s=t_s, target=probe,
            kind="probe", error_m=np.inf,
        )  # fmt: skip
    ranges = np.array([r.measured_range_m for r in records])
    res = trilaterate(anchors_m, ranges, "gauss-newton", x0_m=prior_m, range_sigma_m=sigma_m,
                      **gn_options)  # fmt: skip
    status, message = vet_fix(res, anchors_m, sigma_m)
    return fix_record(t_s, probe, "probe", res, truth_m, anchors_m, sigma_m, status, message)


__all__ = [
    "RESIDUAL_GATE_SIGMA",
    "MAX_EPOCH_SPREAD_S",
    "vet_fix",
    "fix_record",
    "OrbiterSnapshot",
    "probe_pass_fix",
]
