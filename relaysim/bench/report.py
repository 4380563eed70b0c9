"""``relaysim bench``: each hot path against a naive baseline in the same run, as ratios.

Writes ``<out>/benchmarks.md``. Timings are measurements of this machine at this moment,
never assertions: the ratios (ours vs baseline, same inputs, same run) are the figures
to watch.
"""

from __future__ import annotations

import math
import os
import platform
import time
from pathlib import Path

import pandas as pd

from ..experiments.bundled import default_scenarios_dir
from ..experiments.reproduce import SEED_003_SCENARIOS
from ..output.tables import markdown
from ..physics.surface import site_from_latlon
from ..physics.windows import find_windows_many
from ..runner.run import propagate_all, run_scenario
from ..scenario.load import load_scenario_path
from .filters import filter_rates, navigation_cost, sigma_point_propagation, ukf_ten_days
from .forces import eros_orbit, harmonics_rates, polyhedron_rates
from .network import benchmark_network
from .propagation import benchmark_propagation
from .scale import (
    engine_scaling,
    growth_exponent,
    reference_loop_s,
    relay_scaling,
    run_scaling,
    scaling_exponents,
)
from .trilateration import benchmark_trilateration
from .windows import benchmark_windows


def _machine() -> str:
    import numpy
    import scipy
    import simpy

    try:
        import threadpoolctl

        blas = ", ".join(
            f"{i['internal_api']} {i.get('version')} ({i.get('architecture')}, "
            f"{i['num_threads']} threads)"
            for i in threadpoolctl.threadpool_info()
        )
    except ImportError:  # pragma: no cover - threadpoolctl is optional
        blas = "not reported (threadpoolctl not installed)"
    return (
        f"{platform.platform()}, {os.cpu_count()} logical cores, Python "
        f"{platform.python_version()}; numpy {numpy.__version__}, scipy {scipy.__version__}, "
        f"simpy {simpy.__version__}; BLAS: {blas}"
    )


SECTIONS = ("propagation", "windows", "network", "scale", "forces", "filters",
            "trilateration", "reproduce", "seeds")  # fmt: skip
"""The bench's sections in order; ``relaysim bench --only`` picks some ("reproduce": seeds
003 and 000, "seeds": the full seed 002 and 001 reproductions against their targets)."""

SEED_003_000_TARGET_S = 10.0
"""Issue 15's "about 10 s" for ``relaysim reproduce --only 003,000`` [s] (within: 1.5x)."""
SEED_TARGETS_S = {"002": 300.0, "001": 120.0}
"""Issue 15's wall-time targets of the full seed 002 and seed 001 reproductions [s]."""


def run_benchmarks(
    out_dir: Path,
    scenarios_dir: Path | None = None,
    full_reproduce: bool = True,
    progress=print,
    sections: tuple[str, ...] | None = None,
) -> Path:
    """Run the benchmarks; write ``out_dir/benchmarks.md`` (all) or a partial file.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output directory (created).
    scenarios_dir : pathlib.Path, optional
        Directory of the seed scenarios (default :func:`default_scenarios_dir`).
    full_reproduce : bool, default True
        Also time the reproductions (sections "reproduce" and "seeds").
    progress : callable, default print
        Called with one line of text as each benchmark starts.
    sections : tuple of str, optional
        Only these of :data:`SECTIONS` (None: all). The file is then
        ``benchmarks-<names joined by '-'>.md``, so a partial run never replaces the full
        ``benchmarks.md``.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    want = SECTIONS if sections is None else tuple(n for n in SECTIONS if n in sections)
    if not full_reproduce:
        want = tuple(n for n in want if n not in ("reproduce", "seeds"))
    sdir = Path(scenarios_dir) if scenarios_dir else default_scenarios_dir()
    speed_start = reference_loop_s()
    scen = {n: load_scenario_path(str(sdir / f"{n}.toml")) for n in SEED_003_SCENARIOS}
    parts: list[str] = []
    t_all = time.perf_counter()

    if "propagation" in want:
        parts += _propagation(scen, progress)
    trajs = None
    if "windows" in want:
        windows, trajs = _windows(scen, progress)
        parts += windows
    if "network" in want:
        if trajs is None:
            sc = scen["gaspra"]
            trajs = {"gaspra": (sc, propagate_all(sc)[0][sc.orbiters[0].name])}
        parts += _network(trajs, progress)
    for name, bench in (("scale", _scale), ("forces", _forces)):
        if name in want:
            parts += bench(progress)
    if "filters" in want:
        parts += _filters(sdir, progress)
    if "trilateration" in want:
        parts += _trilateration(progress)
    if "reproduce" in want:
        parts += _reproduce(sdir, progress)
    if "seeds" in want:
        parts += _seed_reproductions(sdir, progress)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    partial = want != SECTIONS
    text = "\n".join(
        [
            "# relaysim benchmarks",
            "",
            "Generated by `relaysim bench` (do not edit by hand). Each hot path runs beside a "
            "naive baseline in the same run; compare the ratios, not the seconds, across machines.",
            "",
            *(
                [
                    f"Partial run: sections {', '.join(want)} only (`--only`, or "
                    "`--no-reproduce`); `relaysim bench` writes all of them to benchmarks.md.",
                    "",
                ]
                if partial
                else []
            ),  # fmt: skip
            f"Machine: {_machine()}.",
            "",
            f"Its speed: a fixed pure-Python loop (bench.scale.reference_loop_s) took "
            f"{speed_start:.3f} s at the start and {reference_loop_s():.3f} s at the end "
            "(a shared machine's speed varies: seconds measured at different moments compare "
            "only through it).",
            "",
            f"Total benchmark wall time {time.perf_counter() - t_all:.1f} s.",
            "",
            *parts,
        ]
    )
    name = "benchmarks.md" if sections is None else f"benchmarks-{'-'.join(want)}.md"
    path = out_dir / name
    path.write_text(text)
    return path


def _propagation(scen: dict, progress) -> list[str]:
    out: list[str] = []
    rows = []
    progress("propagation ...")
    for name, sc in scen.items():
        grav = sc.gravity_field()
        b = benchmark_propagation(
            sc.body,
            grav,
            sc.orbiters[0].state0_array,
            n_orbits=100.0,
            baseline_orbits=2.0 if name == "tempel2" else 10.0,
        )
        rows.append({"scenario": name, **b})
    out.append(
        _section(
            "Propagation: 100 orbits, scipy.integrate.ode's DOP853 steps compiled (a lone "
            "c20c22 field, physics/degree2_kernel.trajectory) vs the same through scipy's ode "
            "with a scalar Python right-hand side (scipy_ode_s; same_nodes: bit for bit), "
            "vs scipy solve_ivp's DOP853 and vs RK45 with a numpy right-hand side (same "
            "tolerances; RK45 timed on 10 orbits, 2 for tempel2, and scaled; ratio = RK45 / "
            "ours; end_state_difference_m: ours vs RK45)",
            pd.DataFrame(rows),
        )
    )
    return out


def _windows(scen: dict, progress) -> tuple[list[str], dict]:
    out: list[str] = []
    progress("contact windows ...")
    rows, trajs = [], {}
    for name, sc in scen.items():
        tr, _ = propagate_all(sc)
        traj = tr[sc.orbiters[0].name]
        trajs[name] = (sc, traj)
        sites = [site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad) for p in sc.probes]
        b = benchmark_windows(
            traj,
            sites,
            sc.elevation_mask_rad,
            max_sample_duration_s=min(traj.duration_s, 40 * 86400.0) if name == "tempel2" else None,
        )
        rows.append({"scenario": name, "probes": len(sites), **b})
    out.append(
        _section(
            "Contact windows of 6 probes over 100 orbits: root finding vs a 1 s brute-force "
            "sampler on the same trajectory (tempel2's sampler timed on 40 days and scaled)",
            pd.DataFrame(rows),
        )
    )
    return out, trajs


def _network(trajs: dict, progress) -> list[str]:
    out: list[str] = []
    progress("network ...")
    sc, traj = trajs["gaspra"]
    sites = [site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad) for p in sc.probes]
    wins = find_windows_many(traj, sites, sc.elevation_mask_rad)
    plan = {(sc.orbiters[0].name, s.name): w for s, w in zip(sites, wins, strict=True)}
    b = benchmark_network(plan, traj.duration_s)
    out.append(
        _section(
            "Network, gaspra, 6 probes x 100 orbits: fluid (events only at contact edges and "
            "buffer empty/full) vs bundle mode at 1 kbit bundles (run on 0.2 % of the plan and "
            "extrapolated); the 30-pair relay matrix and the probe-buffer run",
            pd.DataFrame([{"quantity": k, "value": v} for k, v in b.items()]),
        )
    )
    t0 = time.perf_counter()
    run_scenario(sc, plots=False)
    out.append(
        f"Whole `relaysim run scenarios/gaspra.toml` (propagation, windows, buffers, "
        f"30-pair relay matrix, no plots): {time.perf_counter() - t0:.2f} s.\n"
    )
    return out


def _scale(progress) -> list[str]:
    progress("scale ...")
    rows = engine_scaling()
    exp = scaling_exponents(rows)
    out = [
        _section(
            "Scale, the network engine alone: synthetic plans of P probes x M orbiters "
            "(30 orbits of 20,000 s, fluid, 5 kbit/s per probe); the incremental engine beside "
            "the full recompute it replaced (bench/full_recompute.py: every buffer and link at "
            "every event), run while its estimated time is within 20 s",
            pd.DataFrame(rows),
        ),
        f"Fitted exponents over the one-orbiter sizes: events/s against nodes "
        f"{exp['events_per_s_vs_nodes']:+.3f} (0: the cost of an event does not grow with "
        f"the nodes; the full recompute {exp['baseline_events_per_s_vs_nodes']:+.3f}), wall "
        f"time against probes {exp['wall_vs_probes']:.3f}.\n",
    ]
    progress("scale: relay matrix ...")
    out.append(
        _section(
            "Scale, the CGR relay matrix alone: synthetic plans (30 orbits) of P probes x M "
            "orbiters, every ordered pair; the compiled walk (numba, the `fast` extra) and "
            "the numpy lock-step beside the scalar walk pair by pair (routing."
            "cgr_delivered_bits), run while its estimated time is within 30 s; "
            "max_difference_bit 0: bit for bit; compile_s, once per process, is not in "
            "compiled_s",
            pd.DataFrame(relay_scaling()),
        )
    )
    progress("scale: whole runs ...")
    out.append(
        _section(
            "Scale, the whole `relaysim run` at Gaspra over 100 orbits (propagation, windows, "
            "buffers, the relay matrix of P (P - 1) pairs with their first deliveries, every "
            "output file; no plots), each in its own process: wall time; peak memory as the "
            "run's own peak resident set, its relay-matrix worker's (a fork: shared pages "
            "included) and the sampled proportional set size of the run's processes together "
            "(shared pages once); output size (the pair table has P^2 rows; the rest grows "
            "with P). From 2 orbiters and 100 orbit periods the orbiters are propagated in "
            "worker processes, from 1000 pairs the matrix is computed in a worker while the "
            "engine runs; with several orbiters it is contact graph routing, compiled when "
            "numba is installed",
            df := pd.DataFrame(run_scaling()),
        )
    )
    one = df[df.orbiters == 1]
    slope = growth_exponent(list(one.probes), list(one.output_without_pairs_mb))
    top = one.sort_values("probes").tail(2)
    slope_top = growth_exponent(list(top.probes), list(top.output_without_pairs_mb))
    out.append(
        f"Fitted exponent of the output without the pair table against probes (one "
        f"orbiter): {slope:.3f} over every size, {slope_top:.3f} between the two largest "
        "(1: linear). Above it where the orbiter's queue starts to hold data (its level "
        "then changes slope at every probe's contact edge, and each change is a breakpoint "
        "of buffer_timeseries): more information, not more samples.\n"
    )
    return out


def _forces(progress) -> list[str]:
    progress("forces ...")
    orbit = eros_orbit()
    return [
        _section(
            "Spherical harmonics: accelerations per second at N = 20,000 points in one call "
            "(with and without the gradient), beside the same field one point per call "
            "(the numpy path: the naive baseline), the compiled one-point kernel the "
            "integrator calls, and pyshtools' MakeGravGridPoint per point (Fortran; NaN if "
            "not installed); max_relative_difference: one-point kernel vs batched",
            pd.DataFrame(harmonics_rates()),
        ),
        _section(
            "Polyhedron (Werner-Scheeres) accelerations per second, the two Eros meshes: "
            "256 points at 35 km in one call (batched), one point per call with the numpy "
            "path (the naive baseline) and with the compiled one-point kernel the "
            "integrator calls (numba; the numpy path without it)",
            pd.DataFrame(polyhedron_rates()),
        ),
        _section(
            "Eros, 10 orbits at 35 km (equatorial, rotating frame) in the degree-16 field "
            "derived from the 7,790-facet mesh: deriving the field (exact integration over "
            "the facet tetrahedra) and propagating it",
            pd.DataFrame([orbit]),
        ),
    ]


def _filters(sdir: Path, progress) -> list[str]:
    progress("filters ...")
    ten = ukf_ten_days()
    return [
        _section(
            "Sequential filters on the physics: EKF and UKF steps per second (one 60-s "
            "prediction and one position update each) at L = 7 (r, v, mu) and L = 83 (mu "
            "known, the 77 C̄/S̄ of degrees 2-8), a 35 km Eros orbit in a degree-8 field, "
            "rotating frame; the EKF integrates the variational equations (6 x L), the UKF "
            "its 2L + 1 sigma points in one vectorised ODE",
            pd.DataFrame(filter_rates()),
        ),
        _section(
            "UKF sigma points (L = 83: 167 points, each with its own coefficients) over one "
            "60-s step: one vectorised ODE against a loop of single-state propagations (the "
            "naive baseline); max_difference_m between the two",
            pd.DataFrame([sigma_point_propagation()]),
        ),
        _section(
            "The 10-day, 60-s-cadence UKF at L = 83: one day run, ten days by scaling "
            "(target: under 120 s on one core)",
            pd.DataFrame([ten]),
        ),
        _section(
            "Navigation in a run: scenarios/navigation-gaspra.toml over one day (ranges every "
            "60 s; its filter on the orbiter and the four probes' positions, the states "
            "column) beside the same run without its [navigation] table (issue 14's target: "
            "ratio under 2); the network's outputs are the same either way",
            pd.DataFrame([navigation_cost(str(sdir / "navigation-gaspra.toml"))]),
        ),
    ]


def _trilateration(progress) -> list[str]:
    out: list[str] = []
    progress("trilateration ...")
    b = benchmark_trilateration()
    out.append(
        _section(
            "Trilateration: batch Gauss-Newton (4 anchors, 4 iterations, vectorised numpy) vs "
            "scipy.optimize.least_squares per fix",
            pd.DataFrame([{"quantity": k, "value": v} for k, v in b.items()]),
        )
    )
    return out


def _reproduce(sdir: Path, progress) -> list[str]:
    out: list[str] = []
    progress("reproduce ...")
    import tempfile

    from ..experiments.reproduce import reproduce
    from ..experiments.seed003.site_fit_report import DEFAULTS as FIT_DEFAULTS

    with tempfile.TemporaryDirectory() as tmp:
        rep = reproduce(Path(tmp), sdir, seeds=("003", "000"))
    t = rep.timings_s
    wall = t["seed003_and_000_wall"]
    runs_s = sum(v for k, v in t.items() if k in SEED_003_SCENARIOS)
    out.append(
        "## `relaysim reproduce --only 003,000`\n\n"
        f"{wall:.1f} s wall (issue 15's target about {SEED_003_000_TARGET_S:g} s: "
        f"{'within' if wall <= 1.5 * SEED_003_000_TARGET_S else 'not within'} it) for the six "
        "seed 003 scenarios x 100 orbits (buffers, relay matrices), their site fits to "
        "Table 2, the fixed-site regression and the 20-member Tempel 2 ensemble on a process "
        "pool, and the seed 000 experiments (100 Monte Carlo runs each). Worker time: the "
        f"six scenario runs {runs_s:.1f} s (per scenario: "
        + ", ".join(f"{k} {v:.1f} s" for k, v in t.items() if k in SEED_003_SCENARIOS)
        + f"), the site fits {t['site_fit_workers']:.1f} s (differential evolution, "
        f"{FIT_DEFAULTS['n_seeds']} seeds of a population {FIT_DEFAULTS['popsize']} x 6 per "
        "scenario); the seed 000 experiments "
        f"{t.get('seed000_ranging', math.nan):.1f} s in the main process meanwhile.\n"
    )
    return out


def _seed_reproductions(sdir: Path, progress) -> list[str]:
    """The full seed 002 and seed 001 reproductions, each as ``reproduce --only``, timed."""
    import tempfile

    from ..experiments.reproduce import reproduce

    rows = []
    for seed, target in SEED_TARGETS_S.items():
        progress(f"reproduce --only {seed} ...")
        loop_s = reference_loop_s()
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            rep = reproduce(Path(tmp), sdir, seeds=(seed,))
            wall = time.perf_counter() - t0
        rows.append({"reproduction": f"seed {seed}", "wall_s": wall, "target_s": target,
                     "within_target": wall <= target,
                     "experiment_s": rep.timings_s[f"seed{seed}_wall"],
                     "tables": sum(k.startswith(f"seed{seed}_") for k in rep.tables),
                     "figures": len(rep.seed_figures.get(seed, [])),
                     "reference_loop_s_before": loop_s})  # fmt: skip
    return [
        _section(
            "Full seed 002 and seed 001 reproductions (`relaysim reproduce --only 002`, "
            "`--only 001`, full mode, into a temporary directory) against issue 15's "
            "targets on this machine: wall_s the whole call (index included), experiment_s "
            "the experiment itself; reference_loop_s_before the machine's speed just before",
            pd.DataFrame(rows),
        )
    ]


def _section(title: str, df: pd.DataFrame) -> str:
    return f"## {title}\n\n{markdown(df, '.4g')}\n"


__all__ = ["run_benchmarks", "SECTIONS", "SEED_TARGETS_S"]
