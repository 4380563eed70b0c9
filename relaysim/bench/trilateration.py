"""Trilateration benchmark: batch Gauss-Newton against scipy least_squares per fix.

Returns numbers only; ``relaysim bench`` formats them. Never used in tests as timings.
"""

from __future__ import annotations

import time

import numpy as np

from ..estimation.least_squares import least_squares_batch
from ..estimation.trilateration import gauss_newton_batch
from ..experiments.seed000.ranging import PAPER_SIGMA_M


def benchmark_trilateration(
    n_fixes: int = 200_000, n_scipy: int = 300, seed: int = 0, workers: int = 2
) -> dict:
    """Batch Gauss-Newton (4 anchors, 4 iterations) vs scipy least_squares per fix.

    Random geometry: anchors and targets uniform in a 10 km cube (targets 20 km above),
    range noise of seed 000's sigma, initial guesses off by N(0, 30 m) per axis.

    Parameters
    ----------
    n_fixes : int, default 200000
        Fixes of the batch solver.
    n_scipy : int, default 300
        Fixes of scipy's least_squares (the first of the same problems).
    seed : int, default 0
        Seed of the geometry and the noise.
    workers : int, default 2
        Threads of the second batch run (the first uses 1).

    Returns
    -------
    dict
        n_fixes, n_anchors, iterations, batch_fixes_per_s_<w>_threads, scipy_fixes_per_s,
        speedup (the best batch / scipy) and max_diff_vs_scipy_m, the largest position
        difference between the two on the scipy subset [m].
    """
    rng = np.random.default_rng(seed)
    p = rng.uniform(-5e3, 5e3, (n_fixes, 4, 3))
    x = rng.uniform(-5e3, 5e3, (n_fixes, 3)) + np.array([0.0, 0.0, 2e4])
    r = np.linalg.norm(x[:, None] - p, axis=-1) + rng.normal(0.0, PAPER_SIGMA_M, (n_fixes, 4))
    x0 = x + rng.normal(0.0, 30.0, x.shape)
    out = {"n_fixes": n_fixes, "n_anchors": 4, "iterations": 4}
    for w in sorted({1, workers}):
        t0 = time.perf_counter()
        res = gauss_newton_batch(p, r, x0_m=x0, iterations=4, workers=w)
        out[f"batch_fixes_per_s_{w}_threads"] = n_fixes / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    ref = least_squares_batch(p[:n_scipy], r[:n_scipy], x0[:n_scipy])
    out["scipy_fixes_per_s"] = n_scipy / (time.perf_counter() - t0)
    best = max(v for k, v in out.items() if k.startswith("batch_fixes"))
    out["speedup"] = best / out["scipy_fixes_per_s"]
    out["max_diff_vs_scipy_m"] = float(
        max(np.abs(ref[i].position_m - res.position_m[i]).max() for i in range(n_scipy))
    )
    return out


__all__ = ["benchmark_trilateration"]
