"""DataFrames for the network outputs: rates.csv, buffers.csv, bit_balance.csv,
buffer_timeseries.csv, network.csv (column names fixed by design.md; units in the
names, SI).

"Delivered" has two scopes. Per hop: ``buffers.csv`` ``delivered_bits`` is what a node
passed on to its next hop (a probe's: to the orbiter), ``in_flight_bits`` the part of
it still on that node's outgoing links. End to end: ``buffers.csv``
``received_end_to_end_bits`` is what reached a node as its destination (Earth, or a
destination probe), and ``bit_balance.csv`` ``delivered_end_to_end_bits`` their sum.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from relaysim.network.records import NetworkResult, RelayMatrix

RATES_COLUMNS = ["probe", "visible_fraction", "alpha", "data_rate_bps", "send_rate_bps"]
BUFFERS_COLUMNS = [
    "node",
    "generated_bits",
    "delivered_bits",
    "dropped_bits",
    "final_bits",
    "peak_bits",
    "mean_bits",
]
BUFFERS_EXTRA_COLUMNS = [
    "kind",
    "in_flight_bits",
    "received_end_to_end_bits",
    "mean_delivery_age_s",
    "max_delivery_age_s",
    "final_oldest_age_s",
]
"""buffers.csv after the fixed columns: the per-hop in-flight bits, the end-to-end
received bits, and the delivery ages (see :class:`~relaysim.network.records.NodeStats`)."""
BIT_BALANCE_COLUMNS = [
    "generated_bits",
    "delivered_end_to_end_bits",
    "held_bits",
    "in_flight_bits",
    "dropped_bits",
    "residual_bits",
]
"""bit_balance.csv, one row: generated (at the probes) = delivered end to end (at the
destinations) + held (in every buffer at the end) + in flight (on every link) + dropped
+ residual (rounding, ~0)."""
LATENCY_COLUMNS = ["latency_n", "latency_mean_s", "latency_p50_s", "latency_p95_s", "latency_max_s"]
NETWORK_COLUMNS = [
    "src",
    "dst",
    "link_rate_bps",
    "delivered_bits",
    "effective_rate_bps",
    "approx_min_p_rate_bps",
]


def rates_table(result: NetworkResult) -> pd.DataFrame:
    """One row per probe: visible fraction, alpha, data and send rates [bit/s].

    Parameters
    ----------
    result : NetworkResult
        The network run.

    Returns
    -------
    pandas.DataFrame
        rates.csv, columns :data:`RATES_COLUMNS`.
    """
    rows = [[getattr(r, c) for c in RATES_COLUMNS] for r in result.rates]
    return pd.DataFrame(rows, columns=RATES_COLUMNS)


def buffers_table(result: NetworkResult) -> pd.DataFrame:
    """One row per node (probes, orbiters, earth) [bit], [s].

    Parameters
    ----------
    result : NetworkResult
        The network run.

    Returns
    -------
    pandas.DataFrame
        buffers.csv: :data:`BUFFERS_COLUMNS`, :data:`BUFFERS_EXTRA_COLUMNS` and, in bundle
        mode, :data:`LATENCY_COLUMNS` (end to end, per source probe; empty for a node
        without latencies).
    """
    bundle = result.fidelity == "bundle"
    rows = []
    for s in result.nodes.values():
        row = {c: getattr(s, c) for c in BUFFERS_COLUMNS + BUFFERS_EXTRA_COLUMNS}
        if bundle:
            lat = s.latency
            vals = [lat.n, lat.mean_s, lat.p50_s, lat.p95_s, lat.max_s] if lat else [None] * 5
            row.update(zip(LATENCY_COLUMNS, vals, strict=True))
        rows.append(row)
    cols = BUFFERS_COLUMNS + BUFFERS_EXTRA_COLUMNS + (LATENCY_COLUMNS if bundle else [])
    return pd.DataFrame(rows, columns=cols)


def bit_balance_table(result: NetworkResult) -> pd.DataFrame:
    """bit_balance.csv: the run's bit balance in one row [bit] (BIT_BALANCE_COLUMNS).

    Parameters
    ----------
    result : NetworkResult
        The network run.

    Returns
    -------
    pandas.DataFrame
        One row; ``residual_bits`` is the balance error (rounding, ~0).
    """
    row = [
        result.generated_bits,
        result.delivered_bits,
        result.held_bits,
        result.in_flight_bits,
        result.dropped_bits,
        result.balance_error_bits,
    ]
    return pd.DataFrame([row], columns=BIT_BALANCE_COLUMNS)


TIMESERIES_COLUMNS = ["t_s", "node", "bits", "rate_bps"]


def buffer_timeseries_table(result: NetworkResult) -> pd.DataFrame:
    """Long format (t_s, node, bits, rate_bps): the breakpoints of every node's level.

    A fluid level is piecewise linear, so its breakpoints are exact; a bundle level is a
    step function, two points at each jump. The size grows with each node's own changes
    (not with nodes x events).

    Parameters
    ----------
    result : NetworkResult
        The network run.

    Returns
    -------
    pandas.DataFrame
        buffer_timeseries.csv, node by node in time order: t_s [s], node, bits [bit] and
        rate_bps [bit/s], the slope of the segment that starts at the point (0 where
        none starts: the point before a jump, the last point).
    """
    frames = []
    for node, s in result.timeseries.items():
        t, b = s[:, 0], s[:, 1]
        dt, db = np.diff(t), np.diff(b)
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = np.where(dt > 0, db / np.where(dt > 0, dt, 1.0), 0.0)
        rate = np.concatenate([slope, [0.0]]) if len(t) else np.zeros(0)
        frames.append(pd.DataFrame({"t_s": t, "node": node, "bits": b, "rate_bps": rate}))
    if not frames:
        return pd.DataFrame(columns=TIMESERIES_COLUMNS)
    return pd.concat(frames, ignore_index=True)[TIMESERIES_COLUMNS]


def network_table(relay: RelayMatrix | NetworkResult) -> pd.DataFrame:
    """One row per ordered probe pair of the §4 relay experiment.

    Parameters
    ----------
    relay : RelayMatrix or NetworkResult
        The relay matrix, or a network run (its ``relay``, which may be None).

    Returns
    -------
    pandas.DataFrame
        network.csv, columns :data:`NETWORK_COLUMNS` [bit/s], [bit]; no rows without a
        matrix.
    """
    if isinstance(relay, NetworkResult):
        relay = relay.relay
    pairs = relay.pairs if relay is not None else ()
    return pd.DataFrame(
        [[getattr(p, c) for c in NETWORK_COLUMNS] for p in pairs], columns=NETWORK_COLUMNS
    )


def network_matrix(relay: RelayMatrix, unit_bps: float = 1e3) -> pd.DataFrame:
    """The effective rates as a src x dst matrix, laid out like seed 003 Tables 4-9.

    Parameters
    ----------
    relay : RelayMatrix
        The relay matrix.
    unit_bps : float, default 1e3
        The unit of the entries [bit/s] (default kbit/s).

    Returns
    -------
    pandas.DataFrame
        Index src, columns dst; NaN on the diagonal.
    """
    df = network_table(relay)
    return df.pivot(index="src", columns="dst", values="effective_rate_bps") / unit_bps
