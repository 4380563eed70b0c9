"""Contact plans: validated window arrays and the interval arithmetic on them.

A contact plan for one (orbiter, probe) pair is a (K, 2) float array of
[start_s, end_s] windows, sorted, disjoint, inside [0, duration_s]. Everything here is
pure numpy: no SimPy.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

Windows = np.ndarray  # (K, 2) [s]


def validate_windows(windows: object, duration_s: float, name: str = "windows") -> np.ndarray:
    """Return ``windows`` as a (K, 2) float array [s]; raise ValueError naming ``name``.

    Windows must be finite, start <= end, sorted, disjoint (touching allowed) and inside
    [0, duration_s]. Zero-length windows are removed.

    Parameters
    ----------
    windows : array_like
        (K, 2) [start_s, end_s] windows [s]; an empty input is an empty plan.
    duration_s : float
        Run length [s]; edges outside [0, duration_s] by at most 1e-9 max(1, duration_s)
        [s] are clipped to it, further out they are an error.
    name : str, default "windows"
        The name the error messages give the array.

    Returns
    -------
    numpy.ndarray
        (K', 2) float windows [s], the zero-length ones removed.

    Raises
    ------
    ValueError
        If the array is not (K, 2), not finite, has a window ending before it starts, is
        not sorted and disjoint, or lies outside [0, duration_s].
    """
    w = np.asarray(windows, dtype=float)
    if w.size == 0:
        return np.zeros((0, 2))
    if w.ndim != 2 or w.shape[1] != 2:
        raise ValueError(f"{name}: expected a (K, 2) array of [start_s, end_s], got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError(f"{name}: windows must be finite")
    if np.any(w[:, 1] < w[:, 0]):
        raise ValueError(f"{name}: a window ends before it starts")
    if np.any(w[1:, 0] < w[:-1, 1]):
        raise ValueError(f"{name}: windows must be sorted and disjoint")
    tol = 1e-9 * max(1.0, duration_s)
    if w[0, 0] < -tol or w[-1, 1] > duration_s + tol:
        raise ValueError(f"{name}: windows must lie inside [0, {duration_s}] s")
    w = np.clip(w, 0.0, duration_s)
    return w[w[:, 1] > w[:, 0]]


def contact_time_s(windows: np.ndarray, t_s: np.ndarray | float) -> np.ndarray:
    """Cumulative time in contact on [0, t_s] for windows (K, 2) [s]; t_s scalar or (N,).

    Parameters
    ----------
    windows : numpy.ndarray
        (K, 2) [start_s, end_s] windows [s], sorted and disjoint.
    t_s : numpy.ndarray or float
        (N,) or scalar end time(s) [s].

    Returns
    -------
    numpy.ndarray
        Contact time [s] on [0, t_s], of the shape of ``t_s`` (0-d for a scalar).
    """
    t = np.asarray(t_s, dtype=float)
    if len(windows) == 0:
        return np.zeros_like(t)
    start, end = windows[:, 0], windows[:, 1]
    cum = np.concatenate([[0.0], np.cumsum(end - start)])
    k = np.searchsorted(start, t, side="right")  # number of windows started by t
    km = np.maximum(k - 1, 0)
    partial = np.clip(np.minimum(t, end[km]) - start[km], 0.0, None)
    return np.where(k > 0, cum[km] + partial, 0.0)


def visible_fraction(windows: np.ndarray, duration_s: float) -> float:
    """Total window time / duration_s (seed 003's "probability of communication access").

    Parameters
    ----------
    windows : numpy.ndarray
        (K, 2) [start_s, end_s] windows [s], disjoint.
    duration_s : float
        Run length [s].

    Returns
    -------
    float
        The visible fraction; 0 for no window or duration_s <= 0.
    """
    if duration_s <= 0:
        return 0.0
    return float(np.sum(windows[:, 1] - windows[:, 0]) / duration_s) if len(windows) else 0.0


def union_windows(plans: Iterable[np.ndarray]) -> np.ndarray:
    """Union of several window arrays (each (K, 2) [s]) as one sorted disjoint (M, 2) array.

    Parameters
    ----------
    plans : iterable of numpy.ndarray
        Window arrays, each (K, 2) [start_s, end_s] [s], in any order, overlapping or not.

    Returns
    -------
    numpy.ndarray
        (M, 2) windows [s], sorted; overlapping or touching windows merged.
    """
    w = [np.asarray(p, dtype=float).reshape(-1, 2) for p in plans]
    w = np.concatenate(w) if w else np.zeros((0, 2))
    if len(w) == 0:
        return np.zeros((0, 2))
    w = w[np.argsort(w[:, 0], kind="stable")]
    run_end = np.maximum.accumulate(w[:, 1])
    new = np.concatenate([[True], w[1:, 0] > run_end[:-1]])
    idx = np.flatnonzero(new)
    starts = w[idx, 0]
    ends = np.maximum.reduceat(w[:, 1], idx)
    return np.column_stack([starts, ends])


def is_visible(windows: np.ndarray, t_s: float) -> bool:
    """True when t_s lies in a window [start, end) of windows (K, 2) [s].

    Parameters
    ----------
    windows : numpy.ndarray
        (K, 2) [start_s, end_s] windows [s], sorted and disjoint.
    t_s : float
        Time [s].

    Returns
    -------
    bool
        Whether some window has start <= t_s < end.
    """
    k = int(np.searchsorted(windows[:, 0], t_s, side="right")) - 1
    return k >= 0 and t_s < windows[k, 1]


def probe_windows(
    windows: Mapping[tuple[str, str], np.ndarray], probe: str
) -> dict[str, np.ndarray]:
    """The windows of one probe, keyed by orbiter name.

    Parameters
    ----------
    windows : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) windows [s].
    probe : str
        The probe's name.

    Returns
    -------
    dict of str to numpy.ndarray
        Orbiter -> that orbiter's (K, 2) windows [s] with ``probe`` (the same arrays).
    """
    return {o: w for (o, p), w in windows.items() if p == probe}


def synthetic_contact_plan(
    n_probes: int = 6,
    n_orbits: int = 100,
    period_s: float = 20_000.0,
    seed: int = 0,
    orbiter: str = "relay",
    mean_fraction: float = 0.3,
    modulation: float = 0.5,
) -> tuple[dict[tuple[str, str], np.ndarray], float]:
    """A random orbit-like contact plan: (windows keyed by (orbiter, "p1".."pN"), duration_s).

    Each probe gets about one pass per orbit, of random phase and a length drawn around
    mean_fraction * period_s, with a slow modulation over the run (as seed 003's orbits
    favour some probes for a while) of relative amplitude ``modulation``. Only for tests
    and benchmarks.

    Parameters
    ----------
    n_probes : int, default 6
        Number of probes, named "p1".."pN".
    n_orbits : int, default 100
        Number of orbits; the run lasts n_orbits * period_s.
    period_s : float, default 20_000.0
        Orbital period [s].
    seed : int, default 0
        Seed of the random generator.
    orbiter : str, default "relay"
        The orbiter's name.
    mean_fraction : float, default 0.3
        Mean pass length as a fraction of period_s.
    modulation : float, default 0.5
        Relative amplitude of the slow modulation of the pass lengths.

    Returns
    -------
    windows : dict of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) windows [s], sorted and disjoint, inside [0, duration_s].
    duration_s : float
        Run length n_orbits * period_s [s].
    """
    rng = np.random.default_rng(seed)
    duration_s = n_orbits * period_s
    plan = {}
    for i in range(n_probes):
        phase = rng.uniform(0, period_s)
        k = np.arange(n_orbits)
        centre = k * period_s + phase + rng.normal(0, 0.05 * period_s, n_orbits)
        mod = 1 + modulation * np.sin(
            2 * np.pi * k / n_orbits * rng.uniform(0.5, 2) + rng.uniform(0, 6)
        )
        half = 0.5 * mean_fraction * period_s * mod * rng.uniform(0.6, 1.4, n_orbits)
        w = np.column_stack([centre - half, centre + half])
        w = np.clip(w, 0, duration_s)
        plan[(orbiter, f"p{i + 1}")] = union_windows([w[w[:, 1] > w[:, 0]]])
    return plan, duration_s


def acquire_windows(windows: np.ndarray, acquisition_s: float) -> np.ndarray:
    """Windows (K, 2) [s] each usable only ``acquisition_s`` [s] after it opens.

    A link acquisition time: each window becomes [start + acquisition_s, end]; windows no
    longer than that are removed.

    Parameters
    ----------
    windows : numpy.ndarray
        (K, 2) [start_s, end_s] windows [s].
    acquisition_s : float
        Link acquisition time [s], >= 0.

    Returns
    -------
    numpy.ndarray
        (K', 2) windows [s], shortened at the start.

    Raises
    ------
    ValueError
        If acquisition_s is not >= 0.
    """
    if not acquisition_s >= 0.0:
        raise ValueError(f"acquisition_s must be >= 0, got {acquisition_s}")
    w = np.asarray(windows, dtype=float).reshape(-1, 2)
    w = np.column_stack([w[:, 0] + acquisition_s, w[:, 1]])
    return w[w[:, 1] > w[:, 0]]


def clip_windows(windows: np.ndarray, t_end_s: float) -> np.ndarray:
    """Windows (K, 2) [s] cut to [0, t_end_s] (empty ones removed).

    Parameters
    ----------
    windows : numpy.ndarray
        (K, 2) [start_s, end_s] windows [s], inside [0, inf).
    t_end_s : float
        End of the kept span [s]; both edges are cut to at most t_end_s.

    Returns
    -------
    numpy.ndarray
        (K', 2) windows [s] ending by t_end_s, the empty ones removed.
    """
    w = np.minimum(np.asarray(windows, dtype=float).reshape(-1, 2), t_end_s)
    return w[w[:, 1] > w[:, 0]]
