"""What a scenario will cost, estimated before any work, and the limits validation enforces.

:func:`estimate_cost` turns a validated :class:`~relaysim.scenario.model.Scenario` into a
:class:`CostEstimate` by arithmetic alone (well under a millisecond): integrator steps
and the memory of the dense trajectories, statistics samples, the visibility grid,
contact windows, network events and time, relay-matrix time, ranging exchanges and site pairs.
:func:`cost_problems` compares it with the module's limits; the loader refuses a
scenario beyond any of them with the estimate, the limit and the key to change.

Calibration (this repository's bundled scenarios, rtol 1e-11, Hairer DOP853):

- Steps per orbit were 46-95 for orbits of 0.6-1.7 spin periods (gaspra, eros, vesta1,
  vesta2, ida) and 722 for tempel2 (24 spin periods per orbit, e = 0.87). On Gaspra
  orbits from 1.2 a to 50 a (e 0 to 0.9) the rotating frame costs 25.5 steps per spin
  period once the orbit is slower than the spin, and steps scale as rtol^(-1/8)
  (10.7 per spin at 1e-8, 44.5 at 1e-13). The model, per orbiter over a duration D,
  ``(STEPS_PER_ORBIT f(e) D/P + STEPS_PER_SPIN D/T_spin) (1e-11/rtol)^(1/8)`` with
  f(e) = (1 - e)^(-1/2), is above every measurement (by 1.2x to 2x).
- Memory: 360 B per step at peak for ``dop853`` (nodes, states, accelerations, Python
  lists while stepping), 1,620 B for ``dop853-dense`` (scipy's interpolant objects plus
  the stacked copy); 470 B per statistics sample (the Hermite evaluation's temporaries);
  the visibility bracketing grid has 5-8 points per integrator step and costs 36 B per
  (point, probe) in chunks of probes; the window statistics 28 kB per window (1,000
  probes at Gaspra). Contact windows were 0.6-1.04 per probe per (orbit + spin period).
- Network: fluid runs need up to 7 events per window (tempel2: contact edges, buffers
  emptying, the downlink; gaspra's 30-pair relay matrix: 2e4 events for 811 windows);
  bundle runs about one event per generated bundle and hop
  (``reports/benchmarks.md``: 2.2e8 events for 2.6e8 bundles).
- Network time: the engine touches only what an event changes, so its cost is per event,
  not per (event, node): 26 µs per SimPy event at Gaspra with 96 probes x 4 orbiters
  (2.8e5 events, 7.2 s), 27 µs with 24 x 4. The level recorders keep only slope changes,
  so their memory follows the windows.
- Relay matrix: with one orbiter, every pair at once (``network.min_plus``): about
  20 ns per (source, window edge of any probe); with several, contact graph routing pair
  by pair, about 2 µs per (pair, window of the two probes, orbiter): 552 pairs at Gaspra
  with 4 orbiters took 7.5 s for about 3.6e6 of them. Each source's first deliveries are
  one Dijkstra on the contact graph.
- Time: a ``c20c22`` step costs about 20 µs (13 evaluations of ~1 µs plus overhead;
  1 µs compiled, :data:`COMPILED_STEP_S`),
  an ``ellipsoid`` step about 1.3 ms (Carlson integrals, ~95 µs per evaluation); a
  ranging exchange with its fixes about 0.4 ms.

The constants below are these measurements rounded up. The limits are what a laptop
does in minutes with 4 GB to spare; change them here (one place) if that changes.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..network import cgr_kernel
from ..physics import windows as _windows
from ..physics.jit import numba_available
from ..physics.trajectory import body_to_inertial
from .model import Scenario

RTOL_REF = 1e-11
"""Relative tolerance of the calibration."""
STEPS_PER_ORBIT = 100.0
"""Integrator steps per osculating orbit at RTOL_REF for a circular orbit."""
STEPS_PER_SPIN = 30.0
"""Integrator steps per spin period (the rotating frame) at RTOL_REF."""
ECCENTRICITY_CAP = 0.99
"""Eccentricity used in f(e) for more eccentric or unbound orbits (one passage)."""
FEV_PER_STEP = {"dop853": 13.0, "dop853-dense": 16.5}
"""Right-hand-side evaluations per step, by integrator."""
STEP_OVERHEAD_S = {"dop853": 10e-6, "dop853-dense": 90e-6}
"""Integrator bookkeeping per step [s], by integrator."""
COMPILED_STEP_S = 3e-6
"""A ``dop853`` step of a lone ``point`` or ``c20c22`` field in the rotating frame with
numba, whole (the compiled DOP853 of physics/degree2_kernel.py, the nodes' accelerations
and interpolant after it): measured 1.0 us at Tempel 2 (71,779 steps in 75 ms)."""
FEV_COST_S = {"point": 0.5e-6, "c20c22": 1.2e-6, "ellipsoid": 120e-6}
"""One gravity evaluation [s], by gravity model (unknown models: the slowest)."""
HARMONICS_FEV_S_PER_TERM = (2e-8, 3e-6)
"""One harmonics evaluation per (degree + 2)^2 [s]: the compiled kernel, the numpy path."""
SUN_FORCE_FEV_S = 8e-6
"""One evaluation of one of the Sun's forces with the sum of forces around it [s]
(measured ~6 us: the scalar path and the per-force call)."""
POLYHEDRON_FEV_S_PER_FACET = 5e-7
"""One polyhedron evaluation per facet [s] (vectorised over edges and faces)."""
HARMONICS_DERIVATION_S_PER_NODE = 1.5e-6
"""Deriving harmonics from a mesh, per node of the tetrahedron rule [s] (degree 16:
(16 // 2 + 1)^3 = 729 nodes per facet; measured 0.9 us per node)."""
BYTES_PER_STEP = {"dop853": 400.0, "dop853-dense": 1800.0}
"""Peak memory per integrator step of a stored trajectory [B], by integrator."""
BYTES_PER_SAMPLE = 500.0
"""Memory per statistics sample while sampling one orbiter [B]."""
GRID_POINTS_PER_STEP = 8.0
"""Visibility bracketing grid points per integrator step."""
BYTES_PER_GRID_POINT = 100.0
"""Memory per grid point shared by all probes (times, positions) [B]."""
BYTES_PER_GRID_POINT_PROBE = 40.0
"""Memory per (grid point, probe) of a chunk of probes while finding windows [B]."""
GRID_CHUNK_ELEMENTS = getattr(_windows, "GRID_CHUNK_ELEMENTS", math.inf)
"""(grid point, probe) elements the window finder holds at once (inf: all)."""
WINDOWS_PER_REVOLUTION = 1.5
"""Contact windows per (probe, orbiter) per orbit and per spin period."""
BYTES_PER_WINDOW = 30000.0
"""Memory per contact window while computing window statistics (65 samples each) [B]."""
FLUID_EVENTS_PER_WINDOW = 8.0
"""Fluid network events per contact window (edges, buffer empty and full)."""
BUNDLE_EVENTS_PER_BUNDLE = 3.0
"""Bundle network events per generated bundle (creation, a hop to the orbiter, to Earth)."""
BYTES_PER_PAIR = 600.0
"""Memory per ordered probe pair of the relay matrix [B]: its record (210 B measured at
96 probes), its table row and the Markdown rendering."""
BYTES_PER_BUNDLE = 200.0
"""Memory per queued bundle [B] (bundle fidelity, worst case: all queued at once)."""

MAX_INTEGRATOR_STEPS = 2e7
MAX_PROPAGATION_S = 3600.0
NETWORK_S_PER_EVENT = 4e-5
"""Engine time per network event [s], rounded up from the measurements above."""
RELAY_S_PER_EDGE = 2e-8
"""One-orbiter relay matrix: time per (source, window edge of any probe) [s]."""
RELAY_S_PER_PAIR_WINDOW = 4e-8
"""Several orbiters, CGR compiled (numba): time per (pair, window of its probes, orbiter)
[s]; 96 probes x 4 orbiters x 100 Gaspra orbits measured 1.9e-8 (0.8 s)."""
RELAY_COMPILE_S = 2.0
"""Importing numba and compiling the CGR walk, once per run [s] (measured 1.5 s)."""
RELAY_S_PER_PAIR_WINDOW_NUMPY = 5e-7
"""The same without numba (the numpy lock-step walk) [s]; measured 2.8e-7."""
MAX_RELAY_S = 600.0
"""Estimated relay-matrix time beyond which a run is refused [s]."""
MAX_NETWORK_S = 3600.0
MAX_NAVIGATION_S = 3600.0
NAVIGATION_S_PER_UPDATE_STATE = 6e-4
"""A navigation filter's cost per range update and per state [s]: an upper estimate,
linear in the states, from the numpy path (8.3 ms for an EKF of 18 states at Gaspra,
9.5 ms for the UKF; navigation-gaspra, 1,161 updates). A point-mass or c20c22 field takes
the compiled kernels (physics/degree2_kernel.py): 1.4 ms for the UKF there."""

DSN_S_PER_POINT = 0.033
"""A DSN point's cost in a navigation filter [s]: the stations' visibility, the light-time
solutions of the truth's and the filter's values, and the partials (measured at Gaspra:
290 points of range and Doppler in a day added 9.6 s)."""
"""Estimated network-simulation time beyond which a run is refused [s]."""
BASE_MEMORY_BYTES = 4e8
"""The interpreter, numpy/scipy/pandas/SimPy and the run's tables [B]: 1,000 probes x 10
orbits at Gaspra peaked at 1.21 GB resident against 0.87 GB estimated without it."""
MAX_MEMORY_BYTES = 4e9
MAX_STATISTICS_SAMPLES = 2e7
MAX_CONTACT_WINDOWS = 1e7
MAX_NETWORK_EVENTS = 2e7
MAX_RANGING_EXCHANGES = 1e6
MAX_SITE_PAIRS = 1e7
"""Site pairs N (N - 1) of the line-of-sight table (N about 3,000 probes)."""


@dataclass(frozen=True)
class CostEstimate:
    """The estimated cost of one run (all orbiters), upper estimates.

    Counts are floats (they may be large); memory in bytes, time in seconds.

    Parameters
    ----------
    integrator_steps : float
        Integrator steps, all orbiters.
    propagation_s : float
        Propagation time [s].
    trajectory_bytes : float
        Memory of the stored trajectories [B].
    peak_memory_bytes : float
        Peak memory of the run, :data:`BASE_MEMORY_BYTES` included [B].
    statistics_samples : float
        Orbit statistics samples, all orbiters.
    visibility_grid_points : float
        Points of the window finder's bracketing grid, all orbiters.
    contact_windows : float
        Contact windows, all (orbiter, probe) pairs.
    network_events : float
        Network simulation events.
    network_s : float
        Network simulation time [s].
    relay_pairs : int
        Ordered probe pairs of the relay matrix (0 without it).
    relay_s : float
        Relay-matrix computation time [s].
    navigation_s : float
        Navigation filters' time [s] (0 without a [navigation] table).
    ranging_exchanges : float
        Ranging exchanges (0 without a [ranging] table).
    site_pairs : int
        Site pairs N (N - 1) of the line-of-sight table.
    """

    integrator_steps: float
    propagation_s: float
    trajectory_bytes: float
    peak_memory_bytes: float
    statistics_samples: float
    visibility_grid_points: float
    contact_windows: float
    network_events: float
    network_s: float
    relay_pairs: int
    relay_s: float
    ranging_exchanges: float
    navigation_s: float
    site_pairs: int

    def rows(self) -> list[tuple[str, float, float]]:
        """(quantity, estimate, limit) for each limited quantity, in pipeline order.

        Returns
        -------
        list of tuple[str, float, float]
            Quantity with its unit ("peak memory [B]"), estimate, limit.
        """
        return [
            ("integrator steps", self.integrator_steps, MAX_INTEGRATOR_STEPS),
            ("propagation time [s]", self.propagation_s, MAX_PROPAGATION_S),
            ("peak memory [B]", self.peak_memory_bytes, MAX_MEMORY_BYTES),
            ("statistics samples", self.statistics_samples, MAX_STATISTICS_SAMPLES),
            ("contact windows", self.contact_windows, MAX_CONTACT_WINDOWS),
            ("network events", self.network_events, MAX_NETWORK_EVENTS),
            ("network time [s]", self.network_s, MAX_NETWORK_S),
            ("relay-matrix time [s]", self.relay_s, MAX_RELAY_S),
            ("ranging exchanges", self.ranging_exchanges, MAX_RANGING_EXCHANGES),
            ("navigation time [s]", self.navigation_s, MAX_NAVIGATION_S),
            ("site pairs", float(self.site_pairs), MAX_SITE_PAIRS),
        ]


def orbit_shape(state0: np.ndarray, body) -> tuple[float | None, float]:
    """Osculating period and eccentricity of a rotating-frame state.

    Parameters
    ----------
    state0 : numpy.ndarray
        (6,) rotating-frame state [m, m/s] at t = 0.
    body : Ellipsoid
        The body (its mu and spin).

    Returns
    -------
    period_s : float or None
        Two-body period [s], None if unbound.
    eccentricity : float
        Osculating eccentricity.
    """
    si = body_to_inertial(np.asarray(state0, dtype=float), 0.0, body.omega_rad_s)
    r, v = si[:3], si[3:]
    mu = body.mu_m3_s2
    energy = 0.5 * float(v @ v) - mu / float(np.linalg.norm(r))
    h = np.cross(r, v)
    ecc = math.sqrt(max(0.0, 1.0 + 2.0 * energy * float(h @ h) / mu**2))
    if not energy < 0.0:
        return None, ecc
    sma = -mu / (2.0 * energy)
    return 2.0 * math.pi * math.sqrt(sma**3 / mu), ecc


def _steps(duration_s: float, period_s: float | None, ecc: float, spin_s: float, rtol: float):
    """Integrator steps of one orbiter (the module docstring's model)."""
    f_e = (1.0 - min(ecc, ECCENTRICITY_CAP)) ** -0.5
    passages = duration_s / period_s if period_s else 1.0
    steps = STEPS_PER_ORBIT * f_e * passages + STEPS_PER_SPIN * duration_s / spin_s
    return max(steps * (RTOL_REF / rtol) ** 0.125, 10.0)


def _grid_bytes(points: float, n_probes: int) -> float:
    """Memory of the window finder on a grid of ``points`` for ``n_probes`` [B]."""
    elements = min(points * n_probes, max(GRID_CHUNK_ELEMENTS, points))
    return points * BYTES_PER_GRID_POINT + elements * BYTES_PER_GRID_POINT_PROBE


def statistics_samples(sc: Scenario) -> float:
    """Samples of one orbiter's statistics: the step is ``propagation.sample_step_s``, or
    the first orbiter's period / 2000 (the whole run / 2000 if unbound), as in a run."""
    d = sc.duration_s
    step = sc.propagation.sample_step_s or (sc.period_s or d) / 2000.0
    return math.ceil(d / step) + 2.0  # both ends, and one for the rounding of ceil


def fev_cost_s(sc) -> float:
    """Seconds of one gravity evaluation of the scenario's field (an upper estimate).

    Parameters
    ----------
    sc : Scenario
        A validated scenario.

    Returns
    -------
    float
        By model: the ellipsoid models' constants, harmonics by (degree + 2)^2 (compiled
        with numba, else numpy), the polyhedron by its facets; plus each of the Sun's
        forces.
    """
    sun = SUN_FORCE_FEV_S * len(sc.sun.forces(sc.body)) if sc.sun is not None else 0.0
    f = sc.field
    if f is None:
        return FEV_COST_S.get(sc.gravity, max(FEV_COST_S.values())) + sun
    if f.model == "polyhedron":
        return POLYHEDRON_FEV_S_PER_FACET * f.facets + sun
    compiled, numpy = HARMONICS_FEV_S_PER_TERM
    return (compiled if numba_available() else numpy) * (f.field_degree + 2) ** 2 + sun


def field_setup_s(sc) -> float:
    """Seconds to build the scenario's field before propagating (harmonics from a mesh).

    Parameters
    ----------
    sc : Scenario
        A validated scenario.

    Returns
    -------
    float
        0 unless harmonics are derived from a mesh.
    """
    f = sc.field
    if f is None or f.model != "harmonics" or f.harmonics_file or not f.shape_file:
        return 0.0
    nodes = f.facets * (f.field_degree // 2 + 1) ** 3
    return HARMONICS_DERIVATION_S_PER_NODE * nodes


def estimate_cost(sc: Scenario) -> CostEstimate:
    """The cost of running ``sc`` (see the module docstring for the model).

    Parameters
    ----------
    sc : Scenario
        A validated scenario (its ``cost`` is not read).

    Returns
    -------
    CostEstimate
        Upper estimates, by arithmetic alone; with a what-if twin
        (:meth:`~relaysim.scenario.model.Scenario.compare_twin`) its cost is added (it
        runs after the main run, whose result it holds in memory).
    """
    est = _estimate_one(sc)
    twin = sc.compare_twin()
    if twin is None:
        return est
    more = _estimate_one(twin)
    same = ("relay_pairs", "site_pairs")  # the same pairs, computed twice: times add up
    return CostEstimate(**{
        f.name: getattr(est, f.name) + (0 if f.name in same else getattr(more, f.name))
        for f in dataclasses.fields(est)
    })  # fmt: skip


def _compiled_steps(sc: Scenario) -> bool:
    """Whether ``propagate`` takes the compiled DOP853 (a lone point-mass or c20c22 field in
    the rotating frame, ``dop853``, numba installed)."""
    lone = sc.field is None and sc.gravity in ("point", "c20c22")
    no_sun = sc.sun is None or not sc.sun.forces(sc.body)
    rotating = sc.propagation.method == "dop853" and sc.propagation.frame == "rotating"
    return lone and no_sun and rotating and numba_available()


def _estimate_one(sc: Scenario) -> CostEstimate:
    d, spin = sc.duration_s, sc.body.spin_period_s
    method, n_probes = sc.propagation.method, len(sc.probes)
    step_cost = STEP_OVERHEAD_S.get(method, max(STEP_OVERHEAD_S.values()))
    step_cost += FEV_PER_STEP.get(method, 20.0) * fev_cost_s(sc)
    if _compiled_steps(sc):
        step_cost = COMPILED_STEP_S
    samples = statistics_samples(sc)
    steps = windows = 0.0
    transient = 0.0  # the largest memory used by one orbiter's sampling or windows
    for orb in sc.orbiters:
        period, ecc = orbit_shape(orb.state0_array, sc.body)
        n = _steps(d, period, ecc, spin, sc.propagation.rtol)
        revs = d / spin + 1.0 + (d / period if period else 0.0)
        w = n_probes * WINDOWS_PER_REVOLUTION * revs
        steps, windows = steps + n, windows + w
        grid_bytes = _grid_bytes(GRID_POINTS_PER_STEP * n, n_probes)
        sample_bytes = samples * BYTES_PER_SAMPLE
        transient = max(transient, grid_bytes, sample_bytes, w * BYTES_PER_WINDOW)
    tr = sc.traffic
    bundles = 0.0
    events = FLUID_EVENTS_PER_WINDOW * windows
    if tr.fidelity == "bundle":
        bundles = n_probes * tr.data_rate_bps * d / tr.bundle_bits
        events += BUNDLE_EVENTS_PER_BUNDLE * bundles
    pairs = n_probes * (n_probes - 1) if sc.relay.matrix else 0
    n_orb = len(sc.orbiters)
    if n_orb == 1:  # every pair at once: a pass over all edges per source
        relay = pairs / max(n_probes - 1, 1) * 2.0 * windows * RELAY_S_PER_EDGE
    elif pairs:  # CGR, each pair over its two probes' windows with every orbiter
        per = RELAY_S_PER_PAIR_WINDOW if cgr_kernel.available() else RELAY_S_PER_PAIR_WINDOW_NUMPY
        relay = pairs * 2.0 * windows / max(n_probes, 1) * n_orb * per
        relay += RELAY_COMPILE_S if cgr_kernel.available() else 0.0
    else:
        relay = 0.0
    rg = sc.ranging
    exchanges = 0.0
    if rg is not None:
        per_tick = n_probes if rg.schedule == "simultaneous" else 1
        exchanges = len(sc.orbiters) * (d / rg.interval_s + 1.0) * per_tick
    traj_bytes = steps * BYTES_PER_STEP.get(method, max(BYTES_PER_STEP.values()))
    return CostEstimate(
        integrator_steps=steps,
        propagation_s=steps * step_cost + field_setup_s(sc),
        trajectory_bytes=traj_bytes,
        peak_memory_bytes=BASE_MEMORY_BYTES
        + traj_bytes
        + max(transient, bundles * BYTES_PER_BUNDLE)
        + pairs * BYTES_PER_PAIR,
        statistics_samples=len(sc.orbiters) * samples,
        visibility_grid_points=GRID_POINTS_PER_STEP * steps,
        contact_windows=windows,
        network_events=events,
        network_s=events * NETWORK_S_PER_EVENT,
        relay_pairs=pairs,
        relay_s=relay,
        ranging_exchanges=exchanges,
        navigation_s=_navigation_s(sc, exchanges),
        site_pairs=n_probes * (n_probes - 1),
    )


def _navigation_s(sc: Scenario, exchanges: float) -> float:
    """The navigation filters' time: the ranges' and images' updates and the DSN points."""
    return sum(_navigation_parts(sc, exchanges))


def _navigation_parts(sc: Scenario, exchanges: float) -> tuple[float, float]:
    """(the ranges' and images' updates, linear in the states; the DSN points) [s]."""
    nav = sc.navigation
    if nav is None:
        return 0.0, 0.0
    extra = {"mu": 1, "probe_positions": 3 * len(sc.probes), "transponder_delay": 1,
             "range_bias": 1}  # fmt: skip
    states = 6 + sum(extra[e] for e in nav.estimate)
    days = sc.duration_s / 86400.0
    dsn_points = (nav.dsn_range_sigma_m > 0) + (nav.dsn_doppler_sigma_m_s > 0)
    dsn = dsn_points * days * nav.dsn_pass_h * 3600.0 / nav.dsn_interval_s
    images = sc.duration_s / nav.optical_interval_s if nav.optical_sigma_rad > 0 else 0.0
    return (exchanges + images) * states * NAVIGATION_S_PER_UPDATE_STATE, dsn * DSN_S_PER_POINT


def _bytes(n: float) -> str:
    return f"{n / 1e9:.2g} GB" if n >= 1e8 else f"{n / 1e6:.2g} MB"


def _memory_culprit(sc: Scenario, est: CostEstimate) -> tuple[str, str]:
    """(key, what to change) for the largest part of the peak memory."""
    dur = sc.duration_key
    parts = {
        "trajectory": est.trajectory_bytes,
        "samples": statistics_samples(sc) * BYTES_PER_SAMPLE,
        "grid": _grid_bytes(est.visibility_grid_points, len(sc.probes)),
        "windows": est.contact_windows * BYTES_PER_WINDOW,
        "bundles": est.network_events / BUNDLE_EVENTS_PER_BUNDLE * BYTES_PER_BUNDLE
        if sc.traffic.fidelity == "bundle"
        else 0.0,
        "pairs": est.relay_pairs * BYTES_PER_PAIR,
    }
    part = max(parts, key=parts.get)
    if part == "samples" and sc.propagation.sample_step_s:
        return "propagation.sample_step_s", "raise propagation.sample_step_s"
    return {
        "trajectory": (dur, f"shorten {dur}"),
        "samples": (dur, f"shorten {dur} or set a larger propagation.sample_step_s"),
        "grid": (dur, f"shorten {dur} or use fewer probes"),
        "windows": (dur, f"shorten {dur} or use fewer probes"),
        "bundles": ("traffic.bundle_kbit", 'raise traffic.bundle_kbit or use fidelity "fluid"'),
        "pairs": ("relay.matrix", "set relay.matrix = false or use fewer probes"),
    }[part]


def cost_problems(sc: Scenario, est: CostEstimate | None = None) -> list[tuple[str, str]]:
    """(key, message) for every estimate beyond its limit; empty when the run is affordable.

    Each message gives the estimate, the limit and what to change, e.g. ``duration_s``:
    "estimated 6.2 GB of memory (limit 4 GB); shorten duration_s".

    Parameters
    ----------
    sc : Scenario
        The scenario.
    est : CostEstimate, optional
        Its estimate (default :func:`estimate_cost` of ``sc``).

    Returns
    -------
    list of tuple[str, str]
        (key to change, message), in the order of :meth:`CostEstimate.rows`.
    """
    est = est or estimate_cost(sc)
    dur = sc.duration_key
    bundle = sc.traffic.fidelity == "bundle"
    rtol_hint = " or loosen propagation.rtol" if sc.propagation.rtol < RTOL_REF else ""
    grav_hint = ' or use gravity = "c20c22"' if sc.gravity == "ellipsoid" else ""
    mem_key, mem_hint = _memory_culprit(sc, est)
    step_key = "propagation.sample_step_s" if sc.propagation.sample_step_s else dur
    fluid = 'use fidelity "fluid"'
    updates_s, dsn_s = _navigation_parts(sc, est.ranging_exchanges)
    nav_culprit = (
        ("navigation.dsn_interval_s", f"raise navigation.dsn_interval_s or shorten {dur}")
        if dsn_s > updates_s
        else ("ranging.interval_s", f"raise ranging.interval_s, estimate fewer states or "
              f"shorten {dur}")
    )  # fmt: skip
    checks = [  # (estimate, limit, unit, key, what to change)
        (est.integrator_steps, MAX_INTEGRATOR_STEPS, "integrator steps", dur,
         f"shorten {dur}{rtol_hint}"),
        (est.propagation_s, MAX_PROPAGATION_S, "s of propagation", dur,
         f"shorten {dur}{grav_hint}"),
        (est.peak_memory_bytes, MAX_MEMORY_BYTES, "memory", mem_key, mem_hint),
        (est.statistics_samples, MAX_STATISTICS_SAMPLES, "statistics samples", step_key,
         f"raise propagation.sample_step_s or shorten {dur}"),
        (est.contact_windows, MAX_CONTACT_WINDOWS, "contact windows", dur,
         f"shorten {dur} or use fewer probes"),
        (est.network_events, MAX_NETWORK_EVENTS, "network events",
         "traffic.bundle_kbit" if bundle else dur,
         f"raise traffic.bundle_kbit, lower traffic.data_rate_kbps or {fluid}"
         if bundle else f"shorten {dur}"),
        (est.network_s, MAX_NETWORK_S, "s of network simulation", dur,
         f"shorten {dur} or use fewer probes"),
        (est.relay_s, MAX_RELAY_S,
         f"s of relay matrix for {est.relay_pairs} probe pairs", "relay.matrix",
         f"set relay.matrix = false, use fewer probes or shorten {dur}"),
        (est.ranging_exchanges, MAX_RANGING_EXCHANGES, "ranging exchanges",
         "ranging.interval_s", f"raise ranging.interval_s or shorten {dur}"),
        (est.navigation_s, MAX_NAVIGATION_S, "s of navigation filtering", *nav_culprit),
        (float(est.site_pairs), MAX_SITE_PAIRS, "site pairs", "probes", "use fewer probes"),
    ]  # fmt: skip
    out = []
    for value, limit, unit, key, hint in checks:
        if value > limit:
            if unit == "memory":
                text = f"{_bytes(value)} of memory (limit {_bytes(limit)})"
            else:
                text = f"{value:.3g} {unit} (limit {limit:.3g})"
            out.append((key, f"estimated {text}; {hint}"))
    return out


__all__ = ["CostEstimate", "estimate_cost", "cost_problems", "orbit_shape"]
