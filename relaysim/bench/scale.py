"""Scale benchmark (issue 11): cost against the number of probes and orbiters.

Two measurements, numbers only (``relaysim bench`` formats them):

- :func:`engine_scaling`: the network engine alone on synthetic contact plans of P probes
  and M orbiters, the incremental engine beside the full recompute it replaced
  (:mod:`relaysim.bench.full_recompute`) on the sizes the latter finishes within its
  budget; events per second against the number of nodes, and the fitted exponent.
- :func:`run_scaling`: the whole ``relaysim run`` of Gaspra with P probes (a Fibonacci
  sphere) and M orbiters over 100 orbits, each in its own process: wall time, peak
  resident memory and the size of its output directory.
"""

from __future__ import annotations

import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..network.contacts import synthetic_contact_plan
from ..network.simulate import NetworkConfig, simulate_network
from .full_recompute import FullRecomputeEngine

_ORBITS = [
    (0.0, 1.25, 0.0, 2.95, 0.0, 1.65),  # seed 003's Gaspra orbit
    (1.6, 0.0, 0.0, 0.0, -3.2, 0.9),  # scenarios/gaspra-two-relays.toml's second
]


def constellation_plan(n_probes: int, n_orbiters: int, n_orbits: int = 30, seed: int = 0):
    """A synthetic contact plan of n_probes probes seen by n_orbiters orbiters.

    Parameters
    ----------
    n_probes, n_orbiters : int
        Sizes.
    n_orbits : int, default 30
        Orbits of the first orbiter (20,000 s each); the others have other periods.
    seed : int, default 0
        Seed of the first orbiter's plan (the others: seed + k).

    Returns
    -------
    windows : dict of tuple[str, str] to numpy.ndarray
        (orbiter, probe) -> (K, 2) windows [s].
    duration_s : float
        The run [s] (the shortest orbiter's plan).
    """
    plans = [
        synthetic_contact_plan(n_probes, n_orbits, 20_000.0 * (1 + 0.13 * k), seed + k, f"o{k + 1}")
        for k in range(n_orbiters)
    ]
    duration = min(d for _, d in plans)
    out = {}
    for w, _ in plans:
        for key, v in w.items():
            v = v[v[:, 0] < duration].copy()
            v[:, 1] = np.minimum(v[:, 1], duration)
            out[key] = v
    return out, duration


def growth_exponent(x, y) -> float:
    """Slope of log y against log x (least squares); NaN with fewer than two points.

    Parameters
    ----------
    x, y : sequence of float
        Positive values, paired.

    Returns
    -------
    float
        The fitted exponent of y ~ x^k.
    """
    if len(x) < 2:
        return math.nan
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def engine_scaling(
    probes=(6, 24, 96, 384), orbiters=(1, 2, 4, 8), baseline_budget_s: float = 20.0
) -> list[dict]:
    """The network engine's cost per event against the number of nodes.

    Parameters
    ----------
    probes : sequence of int, default (6, 24, 96, 384)
        Probe counts, with one orbiter.
    orbiters : sequence of int, default (1, 2, 4, 8)
        Orbiter counts, with 24 probes.
    baseline_budget_s : float, default 20.0
        The full recompute runs a size only if its estimated time (from the previous
        size's, times the growth in events x nodes) is within this [s].

    Returns
    -------
    list of dict
        Per size: probes, orbiters, nodes, events, wall_s, events_per_s (incremental),
        and baseline_wall_s, baseline_events_per_s (NaN where the baseline was not run).
    """
    sizes = [(p, 1) for p in probes] + [(24, m) for m in orbiters if m != 1]
    cfg = NetworkConfig(relay_pairs=False, event_log=False, data_rate_bps=5e3)
    rows, last_base = [], None
    for p, m in sizes:
        w, duration = constellation_plan(p, m)
        t0 = time.perf_counter()
        res = simulate_network(cfg, w, None, duration)
        wall = time.perf_counter() - t0
        row = {"probes": p, "orbiters": m, "nodes": p + m, "events": res.event_count,
               "wall_s": wall, "events_per_s": res.event_count / wall,
               "baseline_wall_s": math.nan, "baseline_events_per_s": math.nan}  # fmt: skip
        guess = 0.0
        if last_base is not None:  # cost ~ events x nodes for the full recompute
            guess = last_base[0] * res.event_count * (p + m) / last_base[1]
        if guess <= baseline_budget_s:
            t0 = time.perf_counter()
            base = simulate_network(cfg, w, None, duration, engine=FullRecomputeEngine)
            bw = time.perf_counter() - t0
            row.update(baseline_wall_s=bw, baseline_events_per_s=base.event_count / bw)
            last_base = (bw, res.event_count * (p + m))
        rows.append(row)
    return rows


def scaling_exponents(rows: list[dict]) -> dict[str, float]:
    """Fitted growth exponents of :func:`engine_scaling`'s rows (one orbiter series).

    Parameters
    ----------
    rows : list of dict
        :func:`engine_scaling`'s output.

    Returns
    -------
    dict of str to float
        events_per_s_vs_nodes (0: cost per event independent of the nodes),
        wall_vs_probes, and baseline_events_per_s_vs_nodes over the sizes it ran.
    """
    one = [r for r in rows if r["orbiters"] == 1]
    nodes = [r["nodes"] for r in one]
    base = [r for r in one if not math.isnan(r["baseline_wall_s"])]
    return {
        "events_per_s_vs_nodes": growth_exponent(nodes, [r["events_per_s"] for r in one]),
        "wall_vs_probes": growth_exponent([r["probes"] for r in one], [r["wall_s"] for r in one]),
        "baseline_events_per_s_vs_nodes": growth_exponent(
            [r["nodes"] for r in base], [r["baseline_events_per_s"] for r in base]
        ),
    }


def relay_scaling(
    sizes=((24, 2), (24, 4), (96, 2), (96, 4), (96, 8)), baseline_budget_s: float = 30.0
) -> list[dict]:
    """The CGR relay matrix against the number of pairs and orbiters, three walks.

    The compiled walk (numba, when installed) and the numpy lock-step, beside the scalar
    walk pair by pair (routing.cgr_delivered_bits, the naive baseline) on the sizes whose
    estimated time (the previous size's, scaled by pairs x orbiters x windows) is within
    ``baseline_budget_s``; the largest difference from the baseline is reported (0: bit
    for bit).

    Parameters
    ----------
    sizes : sequence of tuple[int, int]
        (probes, orbiters) of :func:`constellation_plan` (30 orbits).
    baseline_budget_s : float, default 30.0
        Budget of one baseline run [s].

    Returns
    -------
    list of dict
        Per size: probes, orbiters, pairs, windows, compiled_s (NaN without numba; the
        compilation, about a second, excluded and given once as compile_s), lock_step_s,
        baseline_s, baseline_over_compiled, baseline_over_lock_step, max_difference_bit.
    """
    from ..network.cgr_kernel import available
    from ..network.cgr_matrix import cgr_matrix
    from ..network.routing import cgr_delivered_bits

    rate = 1e4
    compile_s = math.nan
    if available():
        w, d = constellation_plan(2, 2, 1)
        t0 = time.perf_counter()
        cgr_matrix(w, ["p1", "p2"], ["o1", "o2"], rate, rate, d, use_numba=True)
        compile_s = time.perf_counter() - t0
    rows, last = [], None
    for p, m in sizes:
        w, d = constellation_plan(p, m)
        probes, orbs = sorted({q for _, q in w}), sorted({o for o, _ in w})
        n_win = sum(len(v) for v in w.values())
        row = {"probes": p, "orbiters": m, "pairs": p * (p - 1), "windows": n_win}
        got = {}
        for name, fast in (("compiled", True), ("lock_step", False)):
            if fast and not available():
                row[f"{name}_s"] = math.nan
                continue
            t0 = time.perf_counter()
            got[name] = cgr_matrix(w, probes, orbs, rate, rate, d, use_numba=fast)[0]
            row[f"{name}_s"] = time.perf_counter() - t0
        work = p * (p - 1) * m * n_win / p
        row["baseline_s"], diff = math.nan, math.nan
        if last is None or last[0] * work / last[1] <= baseline_budget_s:
            ref = np.full((p, p), np.nan)
            t0 = time.perf_counter()
            for a, i in enumerate(probes):
                up = {o: w[(o, i)] for o in orbs if (o, i) in w}
                for b, j in enumerate(probes):
                    if a != b:
                        down = {o: w[(o, j)] for o in orbs if (o, j) in w}
                        ref[a, b] = cgr_delivered_bits(up, down, rate, rate, d)[0]
            row["baseline_s"] = time.perf_counter() - t0
            last = (row["baseline_s"], work)
            diff = max(float(np.nanmax(np.abs(g - ref))) for g in got.values())
        row["baseline_over_compiled"] = row["baseline_s"] / row["compiled_s"]
        row["baseline_over_lock_step"] = row["baseline_s"] / row["lock_step_s"]
        row["max_difference_bit"] = diff
        row["compile_s"] = compile_s
        rows.append(row)
    return rows


def gaspra_scenario(path: Path, n_probes: int, n_orbiters: int, orbits: float = 100) -> Path:
    """Write Gaspra with n_probes probes (a Fibonacci sphere) and n_orbiters orbiters.

    The orbiters are seed 003's orbit, the second of gaspra-two-relays and their images
    under the symmetries of a spinning ellipsoid (r -> -r with v -> -v; z -> -z).

    Parameters
    ----------
    path : pathlib.Path
        The TOML file to write.
    n_probes, n_orbiters : int
        Sizes (n_orbiters <= 8).
    orbits : float, default 100
        duration_orbits.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    lines = [f'name = "gaspra-{n_probes}x{n_orbiters}"', "seed = 1",
             f"duration_orbits = {orbits!r}", "", "[body]", 'catalogue = "gaspra"',
             "semi_axes_km = [9.5, 6, 5.5]", "density_g_cm3 = 3.5", "spin_period_h = 7",
             'gravity = "c20c22"', ""]  # fmt: skip
    for k in range(n_orbiters):
        x, y, z, vx, vy, vz = _ORBITS[k % 2]
        s, f = (-1 if (k // 2) % 2 else 1), (-1 if (k // 4) % 2 else 1)
        st = [s * x, s * y, f * z, s * vx, s * vy, f * vz]
        lines += ["[[orbiters]]", f'name = "relay{k + 1}"', f"state_normalized = {st}", ""]
    gold = math.pi * (3.0 - math.sqrt(5.0))
    for k in range(n_probes):
        lat = math.degrees(math.asin(1.0 - 2.0 * (k + 0.5) / n_probes))
        lon = math.degrees((k * gold) % (2.0 * math.pi)) - 180.0
        lines += ["[[probes]]", f'name = "p{k + 1:04d}"', f"lat_deg = {lat!r}",
                  f"lon_deg = {lon!r}", ""]  # fmt: skip
    lines += ["[traffic]", "data_rate_kbps = 20.0", "", "[output]", "plots = false", ""]
    path.write_text("\n".join(lines))
    return path


_CHILD = """
import resource, sys
from relaysim.cli import main
rc = main(sys.argv[1:])
print(next(ln for ln in open("/proc/self/status") if ln.startswith("VmHWM:")).strip())
print("ChildrenMaxRSS:", resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, "kB")
sys.exit(rc)
"""
"""The child: ``relaysim`` itself, then its own peak resident set (VmHWM, this process's
high-water mark, which a fork's copy of the parent does not inflate as ru_maxrss does)
and the largest peak of its own workers (the relay matrix's)."""

PSS_SAMPLE_S = 0.1
"""Interval of the sampled memory of the run's process tree."""


def _tree_pss_kb(pid: int) -> float:
    """Proportional set size [kB] of pid and its children (shared pages counted once,
    split between the processes sharing them); 0 for a process that has gone."""
    total = 0.0
    try:
        kids = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
        for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
            if line.startswith("Pss:"):
                total += float(line.split()[1])
    except OSError:
        return total
    return total + sum(_tree_pss_kb(int(k)) for k in kids)


def _run_sampled(cmd: list[str]) -> tuple[subprocess.CompletedProcess, float, float]:
    """Run cmd; returns (the completed process, wall [s], the largest sampled PSS of its
    process tree [kB], NaN where /proc has no smaps_rollup)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    peak = 0.0 if Path(f"/proc/{proc.pid}/smaps_rollup").exists() else math.nan
    while proc.poll() is None:
        if peak == peak:
            peak = max(peak, _tree_pss_kb(proc.pid))
        time.sleep(PSS_SAMPLE_S)
    out, err = proc.communicate()
    wall = time.perf_counter() - t0
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err), wall, peak


def reference_loop_s(n: int = 5_000_000, repeat: int = 3) -> float:
    """Seconds of a fixed pure-Python loop (the best of ``repeat``): this machine's speed
    at this moment, beside the seconds measured with it (a shared machine's speed varies).

    Parameters
    ----------
    n : int, default 5,000,000
        Iterations.
    repeat : int, default 3
        Runs; the fastest counts.

    Returns
    -------
    float
        Wall time [s].
    """
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        x = 0
        for i in range(n):
            x += i
        best = min(best, time.perf_counter() - t0)
    return best


def run_scaling(
    sizes=((6, 1), (24, 1), (96, 1), (384, 1), (24, 2), (24, 4), (24, 8), (96, 4)),
) -> list[dict]:
    """The whole ``relaysim run`` (relay matrix included) at each size, in a subprocess.

    Parameters
    ----------
    sizes : sequence of tuple[int, int], default 6-384 probes x 1, 24 x 2, 4, 8, 96 x 4
        (probes, orbiters).

    Returns
    -------
    list of dict
        Per size: probes, orbiters, exit status, wall_s, peak_rss_mb (the run's process:
        its maximum resident set), worker_peak_rss_mb (its largest worker process, the
        relay matrix's, shared pages included; 0 without one), tree_pss_mb (the largest
        proportional set size of the run's processes together, sampled every
        PSS_SAMPLE_S: the memory they hold, shared pages once), output_mb (its output
        directory) and output_without_pairs_mb (without the pair table, network.*).
    """
    rows = []
    with tempfile.TemporaryDirectory(prefix="relaysim-scale-") as tmp:
        for p, m in sizes:
            src = gaspra_scenario(Path(tmp) / f"g{p}x{m}.toml", p, m)
            out = Path(tmp) / f"out{p}x{m}"
            cmd = [sys.executable, "-c", _CHILD, "run", str(src), "--out", str(out), "--quiet"]
            proc, wall, pss = _run_sampled(cmd)
            kb = {ln.split(":")[0]: float(ln.split()[1]) for ln in proc.stdout.splitlines()
                  if ln.startswith(("VmHWM:", "ChildrenMaxRSS:"))}  # fmt: skip
            files = [f for f in out.rglob("*") if f.is_file()]
            size = sum(f.stat().st_size for f in files)
            pairs = sum(f.stat().st_size for f in files if f.stem == "network")
            rows.append({"probes": p, "orbiters": m, "status": proc.returncode,
                         "wall_s": wall,
                         "peak_rss_mb": kb.get("VmHWM", math.nan) / 1024,
                         "worker_peak_rss_mb": kb.get("ChildrenMaxRSS", math.nan) / 1024,
                         "tree_pss_mb": pss / 1024,
                         "output_mb": size / 1e6,
                         "output_without_pairs_mb": (size - pairs) / 1e6})  # fmt: skip
    return rows


__all__ = ["constellation_plan", "engine_scaling", "gaspra_scenario", "growth_exponent",
           "reference_loop_s", "run_scaling", "scaling_exponents"]  # fmt: skip
