"""Run one scenario end to end: propagate, find contacts, simulate the network, range.

The physics and network layers do the work; this module only sequences them and hands
the records to ``output`` for tables. Files are written into a staging directory that is
renamed into place at the end, so a directory with ``summary.md`` is a complete run.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..output.summary import Summary
from ..output.tables import markdown, orbit_frame, write_csv
from ..physics.gravity import gravity_model
from ..physics.orbit_stats import OrbitStats, orbit_statistics
from ..physics.propagate import PropagationSettings, propagate
from ..physics.trajectory import Trajectory
from .model import Scenario
from .stages import SKIPPED, STAGES


@dataclass
class RunResult:
    """Everything a run produced: trajectories, tables (DataFrames) and timings [s]."""

    scenario: Scenario
    trajectories: dict[str, Trajectory]
    orbit_stats: list[OrbitStats]
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    figures: dict[str, object] = field(default_factory=dict)
    timings_s: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    sites: list = field(default_factory=list)
    windows: dict = field(default_factory=dict)
    ranging: object = None
    network: object = None
    make_plots: bool = True


def propagate_all(scenario: Scenario) -> tuple[dict[str, Trajectory], list[OrbitStats]]:
    """Propagate every orbiter for the scenario's duration; statistics of each."""
    body = scenario.body
    grav = gravity_model(scenario.gravity, body)
    settings = PropagationSettings(
        rtol=scenario.propagation.rtol,
        escape_radius_factor=scenario.propagation.escape_radius_a,
        method=scenario.propagation.method,
    )
    trajs, stats = {}, []
    for orb in scenario.orbiters:
        tr = propagate(orb.name, body, grav, orb.state0_array, scenario.duration_s, settings)
        trajs[orb.name] = tr
        period = scenario.period_s or scenario.duration_s
        stats.append(orbit_statistics(tr, body, grav, period, scenario.propagation.sample_step_s))
    return trajs, stats


def run_scenario(scenario: Scenario, plots: bool | None = None) -> RunResult:
    """Run every stage the scenario asks for; returns the in-memory result.

    ``plots`` overrides the scenario's ``output.plots`` (sweeps run without figures).
    """
    t0 = time.perf_counter()
    trajs, stats = propagate_all(scenario)
    result = RunResult(scenario, trajs, stats)
    result.make_plots = scenario.plots if plots is None else plots
    result.timings_s["propagation"] = time.perf_counter() - t0
    result.tables["orbit"] = orbit_frame(stats)
    for tr in trajs.values():
        if tr.status != "ok":
            result.notes.append(f"orbiter {tr.name!r}: {tr.status} — {tr.message}")
    for stage in STAGES:
        t1 = time.perf_counter()
        if stage(result) is not SKIPPED:
            result.timings_s[stage.__name__.removeprefix("stage_")] = time.perf_counter() - t1
    return result


EXPORTS = ("ion", "oem", "tdm")
"""``relaysim run --export`` formats: ION contact plan, CCSDS OEM (orbits), CCSDS TDM (ranges)."""


def write_exports(result: RunResult, out: Path, exports: list[str]) -> list[str]:
    """Write the requested exports into directory ``out``; returns notes on what was skipped."""
    from ..output.ccsds import write_oem, write_tdm
    from ..output.contact_plan import ion_node_numbers, write_ion_contact_plan
    from ..physics.constants import C_M_S

    notes = []
    sc = result.scenario
    if "ion" in exports:
        contacts = [
            (o, p, float(a), float(b)) for (o, p), w in result.windows.items() for a, b in w
        ]
        contacts.sort(key=lambda c: c[2])
        vis = result.tables.get("visibility")
        owlt = {}
        if vis is not None:
            for row in vis.itertuples():
                owlt[(row.orbiter, row.probe)] = float(row.max_range_visible_m) / C_M_S
        nodes = ion_node_numbers([o.name for o in sc.orbiters], [p.name for p in sc.probes])
        with open(out / "contact_plan.ion", "w") as fh:
            write_ion_contact_plan(fh, contacts, sc.relay.link_rate_bps, owlt or 0.0, nodes)
    if "oem" in exports:
        trajs = [t for t in result.trajectories.values() if t.duration_s > 0]
        if trajs:
            step = (sc.period_s or sc.duration_s) / 100.0
            write_oem(out / "orbit.oem", trajs, step, center_name=sc.body.name.upper())
        else:
            notes.append("oem export skipped: no trajectory of positive duration")
    if "tdm" in exports:
        if result.ranging is not None and result.ranging.ranges:
            write_tdm(out / "ranges.tdm", result.ranging.ranges)
        else:
            notes.append("tdm export skipped: the scenario has no [ranging] table (or no ranges)")
    return notes


def write_result(result: RunResult, out_dir: Path, exports: list[str] | None = None) -> Path:
    """Write every table as CSV, the figures as PNG, the exports and summary.md, atomically
    into out_dir."""
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.partial-", dir=out_dir.parent))
    try:
        for name, df in result.tables.items():
            write_csv(df, stage / f"{name}.csv")
        for name, fig in result.figures.items():
            fig.savefig(stage / f"{name}.png", dpi=110, bbox_inches="tight")
        result.notes += write_exports(result, stage, exports or [])
        (stage / "summary.md").write_text(render_summary(result))
        manifest = {
            "scenario": result.scenario.name,
            "source": result.scenario.source,
            "files": sorted(p.name for p in stage.iterdir()),
        }
        (stage / "run.json").write_text(json.dumps(manifest, indent=1) + "\n")
        if out_dir.exists():
            if not (out_dir / "run.json").exists() and any(out_dir.iterdir()):
                raise FileExistsError(
                    f"{out_dir} exists and is not a relaysim output directory; not replacing it"
                )
            shutil.rmtree(out_dir)
        os.replace(stage, out_dir)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)
    return out_dir


def render_summary(result: RunResult) -> str:
    sc = result.scenario
    s = Summary(f"relaysim run: {sc.name}")
    b = sc.body
    if sc.description:
        s.text(sc.description)
    s.text(
        f"Scenario `{sc.source}`, seed {sc.seed}; body a, b, c = {b.a_m / 1e3:g}, "
        f"{b.b_m / 1e3:g}, {b.c_m / 1e3:g} km, density {b.density_kg_m3 / 1e3:g} g/cm^3, "
        f"spin period {b.spin_period_s / 3600:g} h, gravity `{sc.gravity}`, "
        f"mu = {b.mu_m3_s2:.6g} m^3/s^2; duration {sc.duration_value:g} "
        f"{sc.duration_key.removeprefix('duration_')} = {sc.duration_s:.6g} s.",
    )
    for n in result.notes:
        s.text(f"**Note:** {n}")
    for name, df in result.tables.items():
        if name in SUMMARY_SKIP:
            continue
        s.table(f"{name}.csv", df)
    for name in result.figures:
        s.image(name, f"{name}.png")
    timing = ", ".join(f"{k} {v:.3f} s" for k, v in result.timings_s.items())
    s.text(f"Wall time: {timing}.")
    return s.render()


SUMMARY_SKIP = {"contacts", "buffer_timeseries", "ranges", "fixes"}
"""Tables too long for summary.md (they stay in their CSV files)."""

__all__ = ["RunResult", "run_scenario", "write_result", "propagate_all", "markdown"]
