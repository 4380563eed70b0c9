"""``relaysim reproduce``: every experiment of seeds 003, 000, 002 and 001 beside the papers'.

Seed 003: the six Table 1 scenarios are run in full (each into ``<out>/<scenario>/``, as
``relaysim run`` would), then their tables are gathered with the paper's values. Seed 000:
the ranging experiments of :mod:`relaysim.experiments.seed000.ranging`. Seed 002:
:func:`~relaysim.experiments.seed002.reproduce002.run_seed002` (gravity-field estimation
at Eros); seed 001: :func:`~relaysim.experiments.seed001.reproduce001.run_seed001` (the
Nereus navigation strategy). ``seeds`` selects some of them (``--only``). The index
``<out>/README.md`` and its record ``<out>/reproduce.json`` are written last
(:mod:`relaysim.experiments.index`).
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from ..output.ranging_plots import save_ranging_figures
from ..output.tables import markdown, write_csv
from ..runner.outdir import OutputDirError
from ..runner.run import run_scenario, write_result
from ..scenario.load import load_scenario_path
from . import paper_data
from .bundled import default_scenarios_dir
from .index import (
    SEEDS,
    check_index_files,
    load_record,
    seed000_section,
    seed003_section,
    seed_files,
    write_index,
)
from .seed000.delay import delay_experiment, range_visible_summary
from .seed000.ranging import run_ranging_experiments
from .seed003.ensemble import ensemble_tables, submit_ensemble
from .seed003.regression import submit_regression
from .seed003.relay_whatif import relay_loss_whatif
from .seed003.site_fit_report import fit_scenario, site_fit_tables

SEED_003_SCENARIOS = ("vesta1", "vesta2", "eros", "gaspra", "tempel2", "ida")
BULKY_TABLES = ("contacts", "buffer_timeseries")


@dataclass
class Reproduction:
    """What :func:`reproduce` made.

    Parameters
    ----------
    out_dir : pathlib.Path
        The output directory.
    tables : dict of str to pandas.DataFrame
        Table name (the CSV's stem in ``out_dir``) -> table.
    timings_s : dict of str to float
        Scenario or experiment -> wall time [s].
    figures : list of str
        File names of seed 000's figures in ``out_dir``.
    seeds : tuple of str
        The seeds this run covered, in :data:`SEEDS` order.
    sections : dict of str to str
        Seed -> its README section (Markdown) from this run.
    seed_figures : dict of str to list of str
        Seed 002 / 001 -> the file names of its figures.
    files : dict of str to list of str
        Seed -> the files it wrote, relative to ``out_dir``.
    """

    out_dir: Path
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    timings_s: dict[str, float] = field(default_factory=dict)
    figures: list[str] = field(default_factory=list)
    seeds: tuple[str, ...] = ()
    sections: dict[str, str] = field(default_factory=dict)
    seed_figures: dict[str, list[str]] = field(default_factory=dict)
    files: dict[str, list[str]] = field(default_factory=dict)


def _run_one(path: str, out_dir: str) -> tuple[str, dict[str, pd.DataFrame], dict[str, float]]:
    """Worker: run one scenario, write its directory, return its tables and timings."""
    t0 = time.perf_counter()
    sc = load_scenario_path(path)
    res = run_scenario(sc)
    kept = {k: v for k, v in res.tables.items() if k not in BULKY_TABLES}
    note = (  # `relaysim run` regenerates the bulky tables; keep reports/ small
        "written by `relaysim reproduce`, without the bulky tables "
        f"({', '.join(BULKY_TABLES)}): `relaysim run {path}` writes them"
    )
    write_result(res.replace(tables=kept, notes=res.notes + (note,)), Path(out_dir) / sc.name)
    timings = {**res.timings_s, "total": time.perf_counter() - t0}
    return sc.name, dict(res.tables), timings


def _with_paper(
    ours: pd.DataFrame,
    paper: pd.DataFrame,
    on: list[str],
    col: str,
    paper_col: str,
    scale: float = 1.0,
) -> pd.DataFrame:
    p = paper[on + [paper_col]].rename(columns={paper_col: "paper_value"})
    p["paper_value"] = p["paper_value"] * scale
    df = ours.merge(p, on=on, how="left")
    df["difference"] = df[col] - df["paper_value"]
    df["relative_difference"] = df["difference"] / df["paper_value"]
    return df


def seed003_tables(runs: dict[str, dict[str, pd.DataFrame]]) -> dict[str, pd.DataFrame]:
    """orbit_statistics, visibility_probability, send_rates, networking_rates, buffer_peaks.

    Each of our seed 003 tables, all scenarios stacked, beside the paper's value, the
    difference and the relative difference.

    Parameters
    ----------
    runs : dict of str to dict of str to pandas.DataFrame
        Scenario name -> its run's tables ("orbit", "visibility", "rates", "network",
        "buffers").

    Returns
    -------
    dict of str to pandas.DataFrame
        Table name -> table; a table whose runs have no input table is left out (but
        "orbit_statistics" and "visibility_probability" are always there).
    """

    def cat(name):
        parts = [t[name].assign(scenario=s) for s, t in runs.items() if name in t]
        if not parts:
            return pd.DataFrame()
        df = pd.concat(parts, ignore_index=True)
        return df[["scenario"] + [c for c in df.columns if c != "scenario"]]

    out = {}
    orbit = cat("orbit")
    vis = cat("visibility")
    if not vis.empty:
        orbit = orbit.merge(range_visible_summary(vis), on="scenario", how="left")
    delay = paper_data.load("seed000_tables1to2_delay.csv")
    speed = delay[delay.quantity == "Average Velocity"].set_index("body")["value"]
    orbit["paper_value"] = orbit["scenario"].map(
        {"vesta2": speed["vesta"], "gaspra": speed["gaspra"]}
    )
    orbit["paper_quantity"] = np.where(
        orbit["paper_value"].notna(), "seed 000 Table 1 'Average Velocity' [m/s]", ""
    )
    orbit["difference"] = orbit["mean_speed_rotating_m_s"] - orbit["paper_value"]
    out["orbit_statistics"] = orbit
    table2 = paper_data.load("seed003_table2_visibility.csv")
    out["visibility_probability"] = _with_paper(
        vis, table2, ["scenario", "probe"], "visible_fraction", "visible_fraction"
    )
    rates = cat("rates")
    if not rates.empty:
        table3 = paper_data.load("seed003_table3_send_rates.csv")
        out["send_rates"] = _with_paper(
            rates, table3, ["scenario", "probe"], "send_rate_bps", "send_rate_kbps", 1e3
        )
        # eq. (7) applied to the paper's own Table 2 fractions, alpha 0.1 and 0.2: does the
        # paper's Table 3 follow from its Table 2?
        t23 = table2.merge(table3, on=["scenario", "probe"])
        for a in (0.1, 0.2):
            t23[f"eq7_alpha_{a}_bps"] = (1 / t23.visible_fraction + a) * 20e3
        # the alpha that eq. (7) needs for each printed rate: send / data - 1 / p
        t23["paper_implied_alpha"] = t23.send_rate_kbps / 20.0 - 1 / t23.visible_fraction
        out["send_rates"] = (
            out["send_rates"]
            .merge(
                t23[
                    ["scenario", "probe", "eq7_alpha_0.1_bps", "eq7_alpha_0.2_bps"]
                    + ["paper_implied_alpha"]
                ],
                on=["scenario", "probe"],
                how="left",
            )
            .rename(
                columns={
                    "eq7_alpha_0.1_bps": "paper_p_eq7_alpha_0.1_bps",
                    "eq7_alpha_0.2_bps": "paper_p_eq7_alpha_0.2_bps",
                }
            )
        )
    net = cat("network")
    if not net.empty:
        tables49 = paper_data.load("seed003_tables4to9_networking.csv")
        nr = _with_paper(
            net,
            tables49,
            ["scenario", "src", "dst"],
            "effective_rate_bps",
            "effective_rate_kbps",
            1e3,
        )
        # the paper's own claim on its own numbers: rate ~ link x min(p_i, p_j) of Table 2
        p = table2.set_index(["scenario", "probe"])["visible_fraction"]
        p_src = p.reindex(pd.MultiIndex.from_frame(nr[["scenario", "src"]])).to_numpy()
        p_dst = p.reindex(pd.MultiIndex.from_frame(nr[["scenario", "dst"]])).to_numpy()
        nr["paper_link_x_min_p_bps"] = nr["link_rate_bps"] * np.minimum(p_src, p_dst)
        out["networking_rates"] = nr
    buf = cat("buffers")
    if not buf.empty:
        out["buffer_peaks"] = buf
    return out


def parse_seeds(values) -> tuple[tuple[str, ...], list[str]]:
    """The seeds of ``--only`` (repeatable, each a comma list), in :data:`SEEDS` order.

    Parameters
    ----------
    values : list of str or None
        The ``--only`` strings; None or empty selects every seed.

    Returns
    -------
    seeds : tuple of str
        The selected seeds (all of :data:`SEEDS` when none is given).
    problems : list of str
        One message per value that is not a seed ([] if every value is).
    """
    given = [v.strip() for item in (values or []) for v in item.split(",")]
    bad = [v for v in given if v not in SEEDS]
    problems = [
        f"--only: {v!r} is not a seed; valid: {', '.join(SEEDS)} (repeat --only or "
        "separate by commas)"
        for v in bad
    ]
    seeds = tuple(s for s in SEEDS if s in given) if given else SEEDS
    return seeds, problems


def reproduce(
    out_dir: Path,
    scenarios_dir: Path | None = None,
    workers: int | None = None,
    n_runs: int = 100,
    progress: bool = False,
    ensemble_members: int = 20,
    seeds: tuple[str, ...] = SEEDS,
    command: list[str] | None = None,
) -> Reproduction:
    """Run the seeds' experiments; write CSVs, figures, the index and its record.

    Seeds 003 and 000 share one process pool (the six scenarios, regression, ensemble and
    site fits on it, the ranging experiments meanwhile); seed 002 then runs its filter
    runs on a pool, seed 001 its Monte Carlo members. The index ``README.md`` gets a
    section per seed: this run's, or, for a seed not selected, the section recorded in
    ``reproduce.json`` by the run that made it if every file that section describes is
    still there unchanged (SHA-256), else a line that says the seed is not covered
    (:func:`~relaysim.experiments.index.index_markdown`). Nothing is deleted.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output directory (created); each seed 003 scenario's run goes into a subdirectory.
    scenarios_dir : pathlib.Path, optional
        Directory of the seed scenarios (default :func:`default_scenarios_dir`).
    workers : int, optional
        Processes of the pools (None: the cores; seed 001's Monte Carlo at most 2).
    n_runs : int, default 100
        Monte Carlo runs of each ranging experiment.
    progress : bool, default False
        A tqdm bar for seeds 003 and 000, one line per seed 002 / 001 on stderr.
    ensemble_members : int, default 20
        Members of the Tempel 2 ensemble.
    seeds : tuple of str, default :data:`SEEDS`
        The seeds to run (a subset of :data:`SEEDS`).
    command : list of str, optional
        The command line, kept in ``reproduce.json``.

    Returns
    -------
    Reproduction
        The tables, timings and figures written.

    Raises
    ------
    OutputDirError
        Before any work, when ``README.md`` or ``reproduce.json`` in ``out_dir`` exists and
        was not written by ``relaysim reproduce``, or a seed is unknown.
    """
    bad = [s for s in seeds if s not in SEEDS]
    if bad:
        raise OutputDirError([f"unknown seed(s) {', '.join(bad)}; valid: {', '.join(SEEDS)}"])
    out_dir = Path(out_dir)
    check_index_files(out_dir)
    old = load_record(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rep = Reproduction(out_dir, seeds=tuple(s for s in SEEDS if s in seeds))
    t_all = time.perf_counter()
    runs: dict[str, dict[str, pd.DataFrame]] = {}
    if "003" in seeds or "000" in seeds:
        runs = _seeds_003_000(rep, scenarios_dir, workers, n_runs, progress, ensemble_members)
    for seed, run in (("002", _seed002), ("001", _seed001)):
        if seed in seeds:
            if progress:
                print(f"reproduce: seed {seed} ...", file=sys.stderr)
            run(rep, workers)
    rep.timings_s["total_wall"] = time.perf_counter() - t_all
    if "003" in seeds:
        rep.sections["003"] = seed003_section(rep, runs)
    if "000" in seeds:
        rep.sections["000"] = seed000_section(rep)
    rep.files = seed_files(rep, runs)
    write_index(rep, old, command)
    return rep


def _seeds_003_000(rep, scenarios_dir, workers, n_runs, progress, ensemble_members) -> dict:
    """Seeds 003 and/or 000 (as ``rep.seeds`` says): run, fill ``rep``, write the CSVs."""
    out_dir = rep.out_dir
    do003, do000 = "003" in rep.seeds, "000" in rep.seeds
    sdir = Path(scenarios_dir) if scenarios_dir else default_scenarios_dir()
    paths = [str(sdir / f"{n}.toml") for n in SEED_003_SCENARIOS] if do003 else []
    t0 = time.perf_counter()
    runs: dict[str, dict[str, pd.DataFrame]] = {}
    ranging = None
    with ProcessPoolExecutor(max_workers=workers) as pool:
        # the longest tasks first (3-6 s each), so that no worker idles at the end
        site_fits = [pool.submit(fit_scenario, p) for p in paths]  # sites fitted to Table 2
        futures = [pool.submit(_run_one, p, str(out_dir)) for p in paths]
        regression = submit_regression(pool, paths) if do003 else []  # fixed sites, 100 orbits
        ensemble = (
            submit_ensemble(pool, str(sdir / "tempel2.toml"), ensemble_members) if do003 else []
        )
        n_bar = len(paths) + int(do000)
        with tqdm(total=n_bar, desc="reproduce", unit="exp", disable=not progress) as bar:
            if do000:
                t_ranging = time.perf_counter()
                ranging = run_ranging_experiments(
                    n_runs=n_runs, delay=False, scenarios_dir=sdir
                )  # meanwhile
                rep.timings_s["seed000_ranging"] = time.perf_counter() - t_ranging
                bar.update()
            for f in futures:
                name, tables, timings = f.result()
                runs[name] = tables
                rep.timings_s[name] = timings["total"]
                bar.update()
            regression_rows = [r for f in regression for r in f.result()]
            ensemble_rows = [r for f in ensemble for r in f.result()]
            fits = [f.result() for f in site_fits]
    tables: dict[str, pd.DataFrame] = {}
    if do003:
        tables.update(seed003_tables(runs))
        tables.update(site_fit_tables(fits, tables))
        rep.timings_s["site_fit_workers"] = sum(f["wall_s"] for f in fits)
        tables["visibility_regression"] = pd.DataFrame(regression_rows)
        members, summary = ensemble_tables(ensemble_rows)
        tables["tempel2_ensemble_members"] = members
        tables["tempel2_ensemble"] = summary
        if "networking_rates" in tables:
            tables["relay_loss_whatif"] = relay_loss_whatif(runs, tables["networking_rates"])
    if do000:
        # on this run's seed 003 orbit table; alone, on the scenarios' own runs (the same
        # functions)
        ranging["delay"] = delay_experiment(
            orbit_statistics=tables.get("orbit_statistics"), scenarios_dir=sdir
        )
        tables["orbiter_fix_error"] = ranging["orbiter_pass_summary"]
        tables["orbiter_fix_error_by_sample"] = ranging["orbiter_pass"]
        tables["noise_level_fix_error"] = ranging["noise_levels_summary"]
        tables["surface_fix_error"] = ranging["probe_pass"]
        tables["delay_analysis"] = ranging["delay"]
    for name, df in tables.items():
        write_csv(df, out_dir / f"{name}.csv")
    rep.tables.update(tables)
    if do000:
        rep.figures = [Path(p).name for p in save_ranging_figures(ranging, out_dir)]
    rep.timings_s["seed003_and_000_wall"] = time.perf_counter() - t0  # with tables, figures
    return runs


def _seed002(rep: Reproduction, workers: int | None) -> None:
    """Seed 002 on a process pool; its tables (as ``seed002_<name>``), figures, section."""
    from .seed002.reproduce002 import run_seed002

    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        res = run_seed002(rep.out_dir, executor=pool)
    rep.timings_s["seed002_wall"] = time.perf_counter() - t0
    rep.tables.update({f"seed002_{k}": v for k, v in res["tables"].items()})
    rep.seed_figures["002"] = list(res["figures"])
    rep.sections["002"] = res["readme"]


def _seed001(rep: Reproduction, workers: int | None) -> None:
    """Seed 001, its Monte Carlo on (at most) 2 processes; tables, figures, section."""
    from .seed001.reproduce001 import run_seed001

    t0 = time.perf_counter()
    res = run_seed001(rep.out_dir, executor=min(workers, 2) if workers else None)
    rep.timings_s["seed001_wall"] = time.perf_counter() - t0
    rep.tables.update(res["tables"])  # already named seed001_<name>
    rep.seed_figures["001"] = list(res["figures"])
    rep.sections["001"] = res["readme"]


__all__ = [
    "reproduce",
    "parse_seeds",
    "seed003_tables",
    "SEEDS",
    "SEED_003_SCENARIOS",
    "Reproduction",
    "markdown",
]
