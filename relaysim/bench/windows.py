"""Contact-window benchmark: root finding against the 1 s brute-force sampler, in one run.

Returns numbers only; ``relaysim bench`` formats them. Never used in tests as timings.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

from ..physics.surface import Site
from ..physics.window_grid import sample_windows_many
from ..physics.windows import find_windows_many


def benchmark_windows(
    traj,
    sites: Sequence[Site],
    mask_rad: float = 0.0,
    sample_step_s: float = 1.0,
    max_sample_duration_s: float | None = None,
    repeats: int = 3,
) -> dict:
    """Wall time of :func:`find_windows_many` vs the 1 s sampler on the same trajectory.

    The sampler runs over at most ``max_sample_duration_s`` and its time is scaled
    linearly to the full duration (``sample_extrapolated`` says so).

    Parameters
    ----------
    traj : Trajectory
        The orbiter's trajectory.
    sites : sequence of Site
        The probes.
    mask_rad : float, default 0.0
        Elevation mask [rad].
    sample_step_s : float, default 1.0
        Step of the brute-force sampler [s].
    max_sample_duration_s : float, optional
        Longest span the sampler runs over [s] (default: the whole trajectory).
    repeats : int, default 3
        Runs of the root finder (the best counts; at least 1).

    Returns
    -------
    dict
        find_s (best of ``repeats``), sample_s (full-duration estimate),
        sample_measured_s, sample_fraction, sample_extrapolated, ratio = sample_s /
        find_s, n_windows (all sites).
    """
    best = math.inf
    for _ in range(max(repeats, 1)):
        tic = time.perf_counter()
        found = find_windows_many(traj, sites, mask_rad)
        best = min(best, time.perf_counter() - tic)
    duration = float(traj.t_end_s - traj.t0_s)
    span = duration if max_sample_duration_s is None else min(duration, max_sample_duration_s)
    tic = time.perf_counter()
    sample_windows_many(traj, sites, mask_rad, sample_step_s, t_stop_s=traj.t0_s + span)
    measured = time.perf_counter() - tic
    fraction = span / duration if duration > 0 else 1.0
    sample_s = measured / fraction
    return {
        "find_s": best,
        "sample_s": sample_s,
        "sample_measured_s": measured,
        "sample_fraction": fraction,
        "sample_extrapolated": fraction < 1.0,
        "ratio": sample_s / best if best > 0 else math.inf,
        "n_windows": int(sum(len(w) for w in found)),
    }


__all__ = ["benchmark_windows"]
