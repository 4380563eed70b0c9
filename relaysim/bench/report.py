"""``relaysim bench``: each hot path against a naive baseline in the same run, as ratios.

Writes ``<out>/benchmarks.md``. Timings are measurements of this machine at this moment,
never assertions: the ratios (ours vs baseline, same inputs, same run) are the figures
to watch.
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

import pandas as pd

from ..experiments.bundled import default_scenarios_dir
from ..experiments.reproduce import SEED_003_SCENARIOS
from ..output.tables import markdown
from ..physics.gravity import gravity_model
from ..physics.surface import site_from_latlon
from ..physics.windows import find_windows_many
from ..runner.run import propagate_all, run_scenario
from ..scenario.load import load_scenario_path
from .network import benchmark_network
from .propagation import benchmark_propagation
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


def run_benchmarks(
    out_dir: Path, scenarios_dir: Path | None = None, full_reproduce: bool = True, progress=print
) -> Path:
    """Run every benchmark; write ``out_dir/benchmarks.md``; return its path."""
    sdir = Path(scenarios_dir) if scenarios_dir else default_scenarios_dir()
    sections: list[str] = []
    t_all = time.perf_counter()

    progress("propagation ...")
    rows = []
    scen = {n: load_scenario_path(str(sdir / f"{n}.toml")) for n in SEED_003_SCENARIOS}
    for name, sc in scen.items():
        grav = gravity_model(sc.gravity, sc.body)
        b = benchmark_propagation(
            sc.body,
            grav,
            sc.orbiters[0].state0_array,
            n_orbits=100.0,
            baseline_orbits=2.0 if name == "tempel2" else 10.0,
        )
        rows.append({"scenario": name, **b})
    sections.append(
        _section(
            "Propagation: 100 orbits, Hairer's DOP853 (Fortran, via scipy.integrate.ode) with a "
            "scalar right-hand side vs scipy solve_ivp's DOP853 and vs RK45 with a numpy "
            "right-hand side (same tolerances; RK45 timed on 10 orbits, 2 for tempel2, and "
            "scaled; ratio = RK45 / ours; end_state_difference_m: ours vs RK45)",
            pd.DataFrame(rows),
        )
    )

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
    sections.append(
        _section(
            "Contact windows of 6 probes over 100 orbits: root finding vs a 1 s brute-force "
            "sampler on the same trajectory (tempel2's sampler timed on 40 days and scaled)",
            pd.DataFrame(rows),
        )
    )

    progress("network ...")
    sc, traj = trajs["gaspra"]
    sites = [site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad) for p in sc.probes]
    wins = find_windows_many(traj, sites, sc.elevation_mask_rad)
    plan = {(sc.orbiters[0].name, s.name): w for s, w in zip(sites, wins, strict=True)}
    b = benchmark_network(plan, traj.duration_s)
    sections.append(
        _section(
            "Network, gaspra, 6 probes x 100 orbits: fluid (events only at contact edges and "
            "buffer empty/full) vs bundle mode at 1 kbit bundles (run on 0.2 % of the plan and "
            "extrapolated); the 30-pair relay matrix and the probe-buffer run",
            pd.DataFrame([{"quantity": k, "value": v} for k, v in b.items()]),
        )
    )
    t0 = time.perf_counter()
    run_scenario(sc, plots=False)
    sections.append(
        f"Whole `relaysim run scenarios/gaspra.toml` (propagation, windows, buffers, "
        f"30-pair relay matrix, no plots): {time.perf_counter() - t0:.2f} s.\n"
    )

    progress("trilateration ...")
    b = benchmark_trilateration()
    sections.append(
        _section(
            "Trilateration: batch Gauss-Newton (4 anchors, 4 iterations, vectorised numpy) vs "
            "scipy.optimize.least_squares per fix",
            pd.DataFrame([{"quantity": k, "value": v} for k, v in b.items()]),
        )
    )

    if full_reproduce:
        progress("reproduce ...")
        import tempfile

        from ..experiments.reproduce import reproduce

        with tempfile.TemporaryDirectory() as tmp:
            rep = reproduce(Path(tmp), sdir)
        sections.append(
            "## Full `relaysim reproduce`\n\n"
            f"{rep.timings_s['seed003_and_000_wall']:.1f} s wall for the six seed 003 "
            "scenarios x 100 orbits (buffers, relay matrices), their site fits to Table 2, "
            "the fixed-site regression and the 20-member Tempel 2 ensemble on a process pool, "
            "and the seed 000 experiments (100 Monte Carlo runs each); per scenario: "
            + ", ".join(
                f"{k} {v:.1f} s" for k, v in rep.timings_s.items() if k in SEED_003_SCENARIOS
            )
            + ".\n"
        )

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    text = "\n".join(
        [
            "# relaysim benchmarks",
            "",
            "Generated by `relaysim bench` (do not edit by hand). Each hot path runs beside a "
            "naive baseline in the same run; compare the ratios, not the seconds, across machines.",
            "",
            f"Machine: {_machine()}.",
            "",
            f"Total benchmark wall time {time.perf_counter() - t_all:.1f} s.",
            "",
            *sections,
        ]
    )
    path = out_dir / "benchmarks.md"
    path.write_text(text)
    return path


def _section(title: str, df: pd.DataFrame) -> str:
    return f"## {title}\n\n{markdown(df, '.4g')}\n"


__all__ = ["run_benchmarks"]
