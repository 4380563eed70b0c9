"""SimPy network: buffers, send rates, store-and-forward relay, bit accounting.

Entry points: :func:`simulate_network` (buffers of every probe and orbiter, fluid or
bundle fidelity, every bit accounted), :func:`relay_matrix` (seed 003 §4 effective
probe-to-probe rates), :func:`fluid_peak_closed_form` (independent reference). The cost
benchmark (fluid vs bundle) lives in :mod:`relaysim.bench.network`.
"""

from relaysim.network.cgr_matrix import cgr_matrix
from relaysim.network.contacts import (
    synthetic_contact_plan,
    union_windows,
    validate_windows,
    visible_fraction,
)
from relaysim.network.fluid import fluid_peak_closed_form
from relaysim.network.policies import (
    DROP_POLICIES,
    SCHEDULING_POLICIES,
    VISIBILITY_BASES,
    send_rate_eq7_bps,
)
from relaysim.network.records import (
    EventRecord,
    LatencyStats,
    NetworkResult,
    NodeStats,
    PairRate,
    ProbeRate,
    RelayMatrix,
)
from relaysim.network.relay import RELAY_METHODS, min_plus_delivered_bits, relay_matrix
from relaysim.network.routing import ROUTE_CHOICES, cgr_delivered_bits
from relaysim.network.simulate import (
    NetworkConfig,
    probe_rates,
    simulate_network,
)

__all__ = [
    "DROP_POLICIES",
    "RELAY_METHODS",
    "ROUTE_CHOICES",
    "SCHEDULING_POLICIES",
    "VISIBILITY_BASES",
    "EventRecord",
    "LatencyStats",
    "NetworkConfig",
    "NetworkResult",
    "NodeStats",
    "PairRate",
    "ProbeRate",
    "RelayMatrix",
    "cgr_delivered_bits",
    "cgr_matrix",
    "fluid_peak_closed_form",
    "min_plus_delivered_bits",
    "probe_rates",
    "relay_matrix",
    "send_rate_eq7_bps",
    "simulate_network",
    "synthetic_contact_plan",
    "union_windows",
    "validate_windows",
    "visible_fraction",
]
