"""Fix records and their quality figures, shared by every trilateration method.

A fix is never NaN: a method that cannot give a usable position returns a finite one
with a status other than "ok" (:data:`FIX_STATUSES`) and a message saying why. The
quality figures (PDOP, condition number of H^T H, the Cramér-Rao bound sigma x PDOP
when a range sigma is given, the residual RMS) are computed at the final estimate by
:func:`_finish`, the same for every method.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from .bounds import _inverse_trace_sym

FIX_STATUSES = ("ok", "degenerate", "not-converged", "too-few-anchors")


@dataclass(frozen=True)
class FixResult:
    """One position fix: the one record of a fix, from a solver or from a run.

    A solver fills the solution fields; the run's estimators (:mod:`relaysim.estimation.
    snapshot`) add when and whom the fix is of, and its error against the truth, and
    then give ``pdop`` and ``crlb_m`` at the truth (the Cramér-Rao bound is a property
    of the true geometry) instead of at the estimate.

    Parameters
    ----------
    position_m : ndarray (3,)
        The fix [m], the anchors' frame; finite even when the status is not "ok".
    status : str
        One of :data:`FIX_STATUSES`.
    message : str
        Why the status is not "ok" ("ok" otherwise).
    method : str
        The method that made the fix ("lls", "gauss-newton", "three-sphere",
        "least-squares").
    iterations : int
        Iterations (function evaluations for "least-squares"; 0 for direct methods).
    n_anchors : int
        Number of anchors (ranges) used.
    pdop : float
        PDOP at the fix [-]; inf where degenerate.
    crlb_m : float or None
        range sigma x PDOP [m], None when no range sigma was given.
    condition : float
        Condition number of H^T H at the fix [-].
    residual_rms_m : float
        RMS of the range residuals at the fix [m].
    t_s : float, default nan
        Epoch of the fix [s] (a run's fix; nan for a bare solve).
    target : str, default ""
        The node fixed (a run's fix).
    kind : str, default ""
        "orbiter" or "probe" (a run's fix).
    error_m : float, default nan
        Distance from the truth [m] (a run's fix; inf when no fix could be made).
    """

    position_m: np.ndarray
    status: str
    message: str
    method: str
    iterations: int
    n_anchors: int
    pdop: float
    crlb_m: float | None
    condition: float
    residual_rms_m: float
    t_s: float = math.nan
    target: str = ""
    kind: str = ""
    error_m: float = math.nan

    @property
    def ok(self) -> bool:
        """True when status == "ok"."""
        return self.status == "ok"


@dataclass(frozen=True)
class BatchFixResult:
    """B fixes of one method, the fields of :class:`FixResult` as arrays (B,).

    Parameters
    ----------
    position_m : ndarray (B, 3)
        The fixes [m].
    status : ndarray of str (B,)
        One of :data:`FIX_STATUSES` per fix.
    message : str
        One message for the batch: the first reason a fix is not "ok", else "ok".
    method : str
        The method that made the fixes.
    iterations : ndarray of int (B,)
        Iterations per fix.
    n_anchors : int
        Number of anchors per fix (M).
    pdop : ndarray (B,)
        PDOP [-].
    crlb_m : ndarray (B,) or None
        range sigma x PDOP [m], None when no range sigma was given.
    condition : ndarray (B,)
        Condition number of H^T H [-].
    residual_rms_m : ndarray (B,)
        RMS of the range residuals [m].
    """

    position_m: np.ndarray
    status: np.ndarray
    message: str
    method: str
    iterations: np.ndarray
    n_anchors: int
    pdop: np.ndarray
    crlb_m: np.ndarray | None
    condition: np.ndarray
    residual_rms_m: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        """(B,) bool, True where status == "ok"."""
        return self.status == "ok"

    def fix(self, i: int) -> FixResult:
        """The i-th fix as a :class:`FixResult`.

        Parameters
        ----------
        i : int
            Index of the fix, 0 <= i < B.

        Returns
        -------
        FixResult
            The fix (position copied); its message is the batch's unless it is "ok".
        """
        return FixResult(
            position_m=self.position_m[i].copy(),
            status=str(self.status[i]),
            message=self.message if self.status[i] != "ok" else "ok",
            method=self.method,
            iterations=int(self.iterations[i]),
            n_anchors=self.n_anchors,
            pdop=float(self.pdop[i]),
            crlb_m=None if self.crlb_m is None else float(self.crlb_m[i]),
            condition=float(self.condition[i]),
            residual_rms_m=float(self.residual_rms_m[i]),
        )


def _normal_matrix(u: np.ndarray) -> np.ndarray:
    """sum_m u u^T, (B, M, 3) -> (B, 3, 3)."""
    return np.einsum("bmi,bmj->bij", u, u)


def _finish(method, x, anchors, ranges, iters, status, msg, sigma, max_condition):
    """Quality figures at the final estimate and the batch result (x (B, 3) [m])."""
    bad = ~np.all(np.isfinite(x), axis=-1)
    x = np.where(bad[:, None], anchors.mean(axis=1), x)
    d = x[:, None, :] - anchors
    rho = np.linalg.norm(d, axis=-1)
    u = d / np.maximum(rho, 1e-300)[..., None]
    tr, cond, well = _inverse_trace_sym(_normal_matrix(u), max_condition)
    status = status.copy()
    status[(status == "ok") & (~well | bad)] = "degenerate"
    if np.any(status == "degenerate") and not msg:
        msg = f"geometry degenerate (condition number of H^T H above {max_condition:.3g})"
    resid = np.sqrt(np.mean((rho - ranges) ** 2, axis=-1))
    pd = np.sqrt(tr)
    crlb = None if sigma is None else float(sigma) * pd
    return BatchFixResult(
        position_m=x,
        status=status,
        message=msg or "ok",
        method=method,
        iterations=iters,
        n_anchors=anchors.shape[1],
        pdop=pd,
        crlb_m=crlb,
        condition=cond,
        residual_rms_m=resid,
    )


def _check(anchors_m, ranges_m):
    p = np.asarray(anchors_m, dtype=float)
    r = np.asarray(ranges_m, dtype=float)
    if p.ndim != 3 or p.shape[-1] != 3 or r.shape != p.shape[:2]:
        raise ValueError(
            f"anchors must be (B, M, 3) and ranges (B, M); got {p.shape} and {r.shape}"
        )
    return p, r


def _too_few(method, p, r, x0, sigma, need):
    b = p.shape[0]
    x = p.mean(axis=1) if x0 is None else np.asarray(x0, dtype=float).reshape(b, 3)
    return BatchFixResult(
        position_m=x.copy(),
        status=np.full(b, "too-few-anchors", dtype="<U16"),
        message=f"{method} needs at least {need} ranges, got {p.shape[1]}",
        method=method,
        iterations=np.zeros(b, dtype=int),
        n_anchors=p.shape[1],
        pdop=np.full(b, np.inf),
        crlb_m=None if sigma is None else np.full(b, np.inf),
        condition=np.full(b, np.inf),
        residual_rms_m=np.zeros(b),
    )


def _concat(parts: list[BatchFixResult]) -> BatchFixResult:
    msgs = [r.message for r in parts if r.message != "ok"]
    crlb = None if parts[0].crlb_m is None else np.concatenate([r.crlb_m for r in parts])
    return BatchFixResult(
        position_m=np.concatenate([r.position_m for r in parts]),
        status=np.concatenate([r.status for r in parts]),
        message=msgs[0] if msgs else "ok",
        method=parts[0].method,
        iterations=np.concatenate([r.iterations for r in parts]),
        n_anchors=parts[0].n_anchors,
        pdop=np.concatenate([r.pdop for r in parts]),
        crlb_m=crlb,
        condition=np.concatenate([r.condition for r in parts]),
        residual_rms_m=np.concatenate([r.residual_rms_m for r in parts]),
    )


CHUNK_FIXES = 4096
"""Fixes per chunk of the batch solvers: keeps the work arrays in cache (about 3x faster
than one pass over a large batch, whose fresh arrays cost page faults)."""


def _chunked(impl, anchors_m, ranges_m, per_fix: dict, kwargs: dict, workers: int):
    """Run impl on chunks of CHUNK_FIXES fixes (in `workers` threads) and concatenate.

    per_fix: keyword arrays with a leading batch axis (B, 3) to be split with the fixes.
    """
    p, r = _check(anchors_m, ranges_m)
    bsz = p.shape[0]
    per = {
        k: (None if v is None else np.broadcast_to(np.asarray(v, dtype=float), (bsz, 3)))
        for k, v in per_fix.items()
    }
    if bsz <= CHUNK_FIXES:
        return impl(p, r, **per, **kwargs)
    bounds = list(range(0, bsz, CHUNK_FIXES)) + [bsz]

    def run(i):
        lo, hi = bounds[i], bounds[i + 1]
        sub = {k: (None if v is None else v[lo:hi]) for k, v in per.items()}
        return impl(p[lo:hi], r[lo:hi], **sub, **kwargs)

    n = len(bounds) - 1
    if workers > 1:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            parts = list(pool.map(run, range(n)))
    else:
        parts = [run(i) for i in range(n)]
    return _concat(parts)


__all__ = ["FIX_STATUSES", "FixResult", "BatchFixResult"]
