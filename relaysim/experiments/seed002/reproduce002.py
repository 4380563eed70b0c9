"""Seed 002 reproduced: every experiment, its tables beside the paper's, figures, README.

:func:`run_seed002` builds the degree-16 truth once, runs every experiment's filter runs
(:mod:`.plan`) inline or on a given executor (``concurrent.futures``: each task gets the
truth's coefficients, not the field), then writes the tables as CSV, the figures as PNG
and returns the README section (:mod:`.readme`).
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import pandas as pd

from ...output.tables import write_csv
from . import tables as tb
from .blas_threads import single_blas_thread
from .eros_case import field_from_arrays, sun_numbers, truth_field
from .plan import coefficient_specs, mu_specs, sweep_specs
from .rate_check import rate_check
from .runs import run_spec_arrays
from .trade import run_trade


def _task(kind: str, payload, cbar, sbar, radius_m):
    """One unit of work (a worker's entry point), with one BLAS thread."""
    with single_blas_thread():
        t0 = time.perf_counter()
        if kind == "run":
            out = run_spec_arrays(payload, cbar, sbar, radius_m)
        elif kind == "trade":
            out = run_trade(payload, cbar, sbar, radius_m)
        else:  # "rate": (spec, arc_s)
            spec, arc_s = payload
            truth = field_from_arrays(cbar, sbar, radius_m, cbar.shape[0] - 1)
            out = rate_check(spec, truth, arc_s)
        return out, time.perf_counter() - t0


def _tasks(quick: bool) -> list[tuple[str, str, object]]:
    """(group, kind, payload) of every task, each group's in plan order."""
    mu, coef, sweep = mu_specs(quick), coefficient_specs(quick), sweep_specs(quick)
    out = [("trade", "trade", quick)]
    for group in ("fig6", "fig7", "fig7_cut", "c20"):
        out += [(group, "run", s) for s in coef[group]]
    for group in ("apriori", "truth"):
        out += [(f"sweep_{group}", "run", s) for s in sweep[group]]
    for group in ("fig3", "fig4", "q_sweep", "rate_filter"):
        out += [(group, "run", s) for s in mu[group]]
    rate_coef = replace(coef["fig6"][-1], name="rate_fig6_sigma_10m")
    rate_mu = replace(mu["fig3"][1], name="rate_fig3_sun_modelled_150km")
    out += [("rate", "rate", (rate_coef, 0.25 * 86400 if quick else 0.5 * 86400))]
    out += [("rate", "rate", (rate_mu, 86400.0))]
    return out


def _cost(task) -> float:
    """A rough cost of a task (arc x states), to hand the longest out first."""
    _, kind, payload = task
    if kind == "trade":
        return 45_000.0 * 14
    spec, arc = (payload, payload.duration_s) if kind == "run" else payload
    cost = arc * (7 + len(spec.estimate)) * (2 if kind == "rate" else 1)
    if kind == "run" and spec.truth_mesh is not None:  # its truth is derived in the task
        cost *= 1.2
    return cost


def run_all(quick: bool = False, executor=None) -> tuple[dict, dict]:
    """Run every task; (results by group, wall times) without writing anything.

    Parameters
    ----------
    quick : bool, default False
        The reduced set.
    executor : concurrent.futures.Executor, optional
        Where to run the tasks (None: inline, in order).

    Returns
    -------
    results : dict of str to list
        Group -> the tasks' outputs in plan order (RunSummary, trade dict, rate rows).
    timings : dict of str to float
        "truth_field_s", "tasks_cpu_s" (sum over tasks), per-task times under "task:<name>".
    """
    t0 = time.perf_counter()
    with single_blas_thread():
        truth = truth_field()
    timings = {"truth_field_s": time.perf_counter() - t0}
    args = (truth.cbar, truth.sbar, truth.radius_m)
    plan = _tasks(quick)
    if executor is None:
        done = [_task(kind, payload, *args) for _, kind, payload in plan]
    else:
        order = sorted(range(len(plan)), key=lambda i: -_cost(plan[i]))
        futures = {i: executor.submit(_task, plan[i][1], plan[i][2], *args) for i in order}
        done = [futures[i].result() for i in range(len(plan))]
    results: dict[str, list] = {}
    for (group, kind, payload), (out, wall) in zip(plan, done, strict=True):
        results.setdefault(group, []).append(out)
        label = payload.name if kind == "run" else (kind if kind == "trade" else payload[0].name)
        timings[f"task:{label}"] = wall
    timings["tasks_cpu_s"] = sum(v for k, v in timings.items() if k.startswith("task:"))
    return results, timings


def build_tables(results: dict) -> dict[str, pd.DataFrame]:
    """Every seed 002 table from the runs (before the paper's columns are added).

    Parameters
    ----------
    results : dict
        From :func:`run_all`.

    Returns
    -------
    dict of str to pandas.DataFrame
        Table name -> table.
    """
    out = {}
    out["fig3_mu_history"] = tb.mu_history(results["fig3"])
    out["fig4_mu_history"] = tb.mu_history(results["fig4"])
    out["fig3_fig4_mu_final"] = tb.mu_final(results["fig3"] + results["fig4"])
    out["sweep_process_noise"] = tb.mu_final(results["q_sweep"])
    out["rate_check_filter"] = tb.mu_final(results["rate_filter"])
    out["rate_check_bounds"] = pd.DataFrame([r for rows in results["rate"] for r in rows])
    trade = results["trade"][0]
    out["fig5_trade_history"] = pd.DataFrame(trade["history"])
    out["fig5_trade"] = pd.DataFrame(trade["final"])
    c20 = pd.concat([tb.coefficient_rows(s) for s in results["c20"]], ignore_index=True)
    c20["status"] = [s.status for s in results["c20"]]
    out["c20_vs_radius"] = c20
    for fig in ("fig6", "fig7"):
        coef = pd.concat([tb.coefficient_rows(s) for s in results[fig]], ignore_index=True)
        out[f"{fig}_coefficients"] = coef
        out[f"{fig}_degrees"] = tb.degree_rows(coef)
    long, short = results["fig7"][1], results["fig7"][0]
    if long.t_s[-1] > short.t_s[-1]:  # 35 km at the 50 km run's arc: the altitude alone
        same = tb.coefficient_rows(long, at_s=short.t_s[-1])
        out["fig7_degrees"] = pd.concat([out["fig7_degrees"], tb.degree_rows(same)],
                                        ignore_index=True)  # fmt: skip
    out["truncation_bias"] = tb.truncation_rows(results["fig7"], results["fig7_cut"])
    out["truncation_degrees"] = tb.degree_rows(out["truncation_bias"])
    out["fig8_state_errors"] = tb.state_history(long)
    out["fig8_state_final"] = pd.DataFrame([tb.state_final(s) for s in results["fig7"]])
    fig6_ref = next(s for s in results["fig6"] if s.spec.sigma_1hz_m == 10.0)
    out["sweep_apriori"] = tb.apriori_rows(results["sweep_apriori"] + [fig6_ref])
    out["sweep_truth"] = tb.truth_rows(fig6_ref, results["sweep_truth"][0])
    out["sun_numbers"] = pd.DataFrame([sun_numbers()])
    return out


def run_seed002(out_dir: Path, quick: bool = False, executor=None) -> dict:
    """Run seed 002's experiments and write their tables, figures and README section.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output directory (created); CSVs and PNGs are written into it.
    quick : bool, default False
        A reduced version (shorter arcs, fewer radii, degrees 2-6) for tests.
    executor : concurrent.futures.Executor, optional
        Runs the tasks (e.g. a ProcessPoolExecutor); None runs them inline.

    Returns
    -------
    dict
        "tables" (name -> DataFrame, each written as ``<name>.csv``), "figures" (PNG
        file names), "readme" (the Markdown of the "Seed 002" section), "timings"
        (wall times [s]: "total_s", "truth_field_s", "tasks_cpu_s", per task).
    """
    from .figures import save_figures
    from .readme import headline_table, readme_section, with_paper_values

    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    results, timings = run_all(quick, executor)
    tables = with_paper_values(build_tables(results))
    tables["headlines"] = headline_table(tables)
    for name, df in tables.items():
        write_csv(df, out_dir / f"seed002_{name}.csv")
    figures = save_figures(tables, out_dir)
    timings["total_s"] = time.perf_counter() - t0
    readme = readme_section(tables, figures, timings, quick)
    return {"tables": tables, "figures": figures, "readme": readme, "timings": timings}


__all__ = ["build_tables", "run_all", "run_seed002"]
