"""Network benchmark: the fluid engine and the pure min-plus relay matrix against bundle mode.

Returns numbers only; ``relaysim bench`` formats them. Never used in tests as timings.
"""

from __future__ import annotations

import time
from collections.abc import Mapping

import numpy as np

from ..network.contacts import clip_windows, validate_windows
from ..network.relay import RelayMatrix, relay_matrix
from ..network.simulate import NetworkConfig, simulate_network


def time_relay_matrix(
    windows, link_rate_bps, duration_s, method, **kw
) -> tuple[RelayMatrix, float]:
    """relay_matrix and its wall time [s] (for the benchmark).

    Parameters
    ----------
    windows : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> contact windows, (K, 2) [s].
    link_rate_bps : float
        Probe<->orbiter link rate [bit/s].
    duration_s : float
        Length of the run [s].
    method : str
        The relay method ("auto", "fluid", "bundle", ...; see ``RELAY_METHODS``).
    **kw
        Passed on to :func:`~relaysim.network.relay.relay_matrix` (``bundle_bits``, ...).

    Returns
    -------
    matrix : RelayMatrix
        The relay matrix.
    wall_s : float
        Its wall time [s].
    """
    t0 = time.perf_counter()
    out = relay_matrix(windows, link_rate_bps, duration_s, method=method, **kw)
    return out, time.perf_counter() - t0


def benchmark_network(
    windows: Mapping[tuple[str, str], np.ndarray],
    duration_s: float,
    link_rate_bps: float = 100e3,
    bundle_bits: float = 1000.0,
    bundle_duration_s: float | None = None,
) -> dict[str, float]:
    """Cost of the 30-pair relay matrix and of the buffer run, fluid vs bundle.

    Fluid (SimPy) and the pure min-plus/CGR computation run on the whole plan; bundle mode
    on its first bundle_duration_s (default 0.2 % of the run: ~1e7 events) and is
    extrapolated linearly to duration_s.

    Parameters
    ----------
    windows : mapping of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> contact windows, (K, 2) [s].
    duration_s : float
        Length of the run [s].
    link_rate_bps : float, default 100e3
        Probe<->orbiter link rate of the relay matrix [bit/s].
    bundle_bits : float, default 1000.0
        Bundle size in bundle mode [bit].
    bundle_duration_s : float, optional
        How much of the run bundle mode simulates [s] (default 0.2 % of it).

    Returns
    -------
    dict of str to float
        Wall times [s], SimPy event counts, their extrapolations to ``duration_s``, the
        largest fluid-vs-pure difference of delivered bits [bit] and the ratios.
    """
    w = {k: validate_windows(v, duration_s) for k, v in windows.items()}
    tb = bundle_duration_s or 0.002 * duration_s
    wb = {k: clip_windows(v, tb) for k, v in w.items()}
    scale = duration_s / tb
    out: dict[str, float] = {"duration_s": duration_s, "bundle_duration_s": tb}
    m_pure, t_pure = time_relay_matrix(w, link_rate_bps, duration_s, "auto")
    m_fluid, t_fluid = time_relay_matrix(w, link_rate_bps, duration_s, "fluid")
    m_bundle, t_bundle = time_relay_matrix(wb, link_rate_bps, tb, "bundle", bundle_bits=bundle_bits)
    out.update(
        n_pairs=len(m_fluid.pairs),
        relay_pure_wall_s=t_pure,
        relay_fluid_wall_s=t_fluid,
        relay_fluid_events=m_fluid.event_count,
        relay_bundle_wall_s=t_bundle,
        relay_bundle_events=m_bundle.event_count,
        relay_bundle_wall_extrapolated_s=t_bundle * scale,
        relay_bundle_events_extrapolated=m_bundle.event_count * scale,
        relay_max_abs_diff_fluid_vs_pure_bits=max(
            abs(a.delivered_bits - b.delivered_bits)
            for a, b in zip(m_fluid.pairs, m_pure.pairs, strict=True)
        ),
    )
    out["relay_events_ratio"] = out["relay_bundle_events_extrapolated"] / max(
        m_fluid.event_count, 1
    )
    out["relay_wall_ratio"] = out["relay_bundle_wall_extrapolated_s"] / max(t_fluid, 1e-12)
    quiet = NetworkConfig(relay_pairs=False, event_log=False)
    for name, cfg, plan, dur in (
        ("buffers_fluid", quiet, w, duration_s),
        (
            "buffers_bundle",
            NetworkConfig(
                fidelity="bundle", relay_pairs=False, event_log=False, bundle_bits=bundle_bits
            ),
            wb,
            tb,
        ),
    ):
        t0 = time.perf_counter()
        res = simulate_network(cfg, plan, None, dur)
        out[f"{name}_wall_s"] = time.perf_counter() - t0
        out[f"{name}_events"] = res.event_count
    out["buffers_bundle_events_extrapolated"] = out["buffers_bundle_events"] * scale
    out["buffers_bundle_wall_extrapolated_s"] = out["buffers_bundle_wall_s"] * scale
    out["buffers_events_ratio"] = out["buffers_bundle_events_extrapolated"] / max(
        out["buffers_fluid_events"], 1
    )
    return out


__all__ = ["benchmark_network", "time_relay_matrix"]
