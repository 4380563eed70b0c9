"""Run one scenario end to end: propagate, find contacts, simulate the network, range.

The physics and network layers do the work; this module only sequences them and hands
the records to ``output`` for tables. Files are written into a staging directory that is
renamed into place at the end (:mod:`relaysim.runner.staging`), so a directory with a
``run.json`` is a complete run, and ``run.json`` says how it was made (provenance).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import shutil
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from ..output.summary import Summary
from ..output.tables import TABLE_FORMATS, markdown, orbit_frame
from ..physics.orbit_stats import OrbitStats, orbit_statistics
from ..physics.propagate import propagate
from ..physics.trajectory import Trajectory
from ..physics.workers import map_tasks
from ..scenario.model import Scenario
from .outdir import OutputWriteError, check_output_dir
from .result import RunResult, RunState
from .stages import SKIPPED, STAGES, field_notes, force_notes, per_orbiter_in_workers
from .staging import clean_stale, install, new_staging
from .whatif import whatif_table


def _propagate_one(scenario: Scenario, orbiter) -> tuple[Trajectory, OrbitStats]:
    """One orbiter's trajectory and its statistics (a task of :func:`propagate_all`)."""
    body = scenario.body
    grav = scenario.gravity_field()
    settings = scenario.propagation.settings()
    dyn = scenario.dynamics()  # the field, or the field and the Sun's forces
    tr = propagate(orbiter.name, body, dyn, orbiter.state0_array, scenario.duration_s, settings)
    period = scenario.period_s or scenario.duration_s
    stats = orbit_statistics(tr, body, grav, period, scenario.propagation.sample_step_s)
    if scenario.sun is not None and scenario.sun.forces(body):  # no Jacobi integral (notes)
        stats = dataclasses.replace(stats, jacobi_rel_drift=math.nan)
    return tr, stats


def propagate_all(
    scenario: Scenario, on_orbiter=None
) -> tuple[dict[str, Trajectory], list[OrbitStats]]:
    """Propagate every orbiter for the scenario's duration; statistics of each.

    The orbiters are independent: with :func:`per_orbiter_in_workers` they are
    propagated in worker processes, with the same results.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario (body, gravity model, orbiters, propagation settings).
    on_orbiter : callable, optional
        ``on_orbiter(name)`` is called before each orbiter is propagated (progress; with
        workers, for all of them as they start).

    Returns
    -------
    trajectories : dict of str to Trajectory
        Orbiter name -> trajectory (body frame, SI; may end early at an impact or escape).
    stats : list of OrbitStats
        Per orbiter, in scenario order, over the scenario's period (else its duration).
    """
    parallel = per_orbiter_in_workers(scenario)
    if scenario.field is not None:  # a real field is built once here (forked workers
        field = scenario.gravity_field()  # inherit it) and its kernel compiled
        field.acceleration_xyz(*scenario.orbiters[0].state0_array[:3])
    if parallel and on_orbiter is not None:
        for orb in scenario.orbiters:
            on_orbiter(orb.name)
    if parallel:
        done = map_tasks(_propagate_one, [(scenario, orb) for orb in scenario.orbiters])
    else:
        done = []
        for orb in scenario.orbiters:
            if on_orbiter is not None:
                on_orbiter(orb.name)
            done.append(_propagate_one(scenario, orb))
    trajs = {orb.name: tr for orb, (tr, _) in zip(scenario.orbiters, done, strict=True)}
    return trajs, [st for _, st in done]


def run_scenario(
    scenario: Scenario, plots: bool | None = None, progress: bool = False
) -> RunResult:
    """Run every stage the scenario asks for; returns the in-memory result.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario.
    plots : bool, optional
        Overrides the scenario's ``output.plots`` (sweeps run without figures).
    progress : bool, default False
        A tqdm bar on stderr, one step per orbiter propagated and per stage.

    Returns
    -------
    RunResult
        The frozen result; nothing is written (see :func:`write_result`).
    """
    from tqdm import tqdm

    n_steps = len(scenario.orbiters) + len(STAGES)
    bar = tqdm(total=n_steps, unit="step", file=sys.stderr, disable=not progress, leave=False)
    begun = False

    def start(label: str) -> None:  # the previous step is done, ``label`` begins
        nonlocal begun
        if begun:
            bar.update(1)
        begun = True
        bar.set_description_str(f"{scenario.name}: {label}")

    with bar:
        t0 = time.perf_counter()
        trajs, stats = propagate_all(scenario, on_orbiter=lambda n: start(f"propagate {n}"))
        state = RunState(scenario, trajs, stats, scenario.plots if plots is None else plots)
        state.notes.extend(field_notes(scenario, trajs))
        state.notes.extend(force_notes(scenario, trajs))
        state.timings_s["propagation"] = time.perf_counter() - t0
        result = run_stages(state, on_stage=start)
        bar.update(bar.total - bar.n)
    twin_sc = scenario.compare_twin()
    if twin_sc is not None:
        t1 = time.perf_counter()
        twin = run_scenario(twin_sc, plots=False)
        table, note = whatif_table(result, twin)
        result = result.replace(
            tables={**result.tables, "field_whatif": table},
            notes=(*result.notes, note),
            timings_s={**result.timings_s, "whatif": time.perf_counter() - t1},
        )
    return result


def run_stages(state: RunState, on_stage=None) -> RunResult:
    """The stages after propagation (:data:`~relaysim.runner.stages.STAGES`) on ``state``.

    Parameters
    ----------
    state : RunState
        Holds the scenario, trajectories and orbit statistics; the stages fill in the rest
        (the orbit table, a note per orbiter that did not end "ok", a timing per stage run).
    on_stage : callable, optional
        ``on_stage(name)`` is called before each stage (progress).

    Returns
    -------
    RunResult
        ``state`` frozen.
    """
    state.tables["orbit"] = orbit_frame(state.orbit_stats)
    for tr in state.trajectories.values():
        if tr.status != "ok":
            state.notes.append(f"orbiter {tr.name!r}: {tr.status} — {tr.message}")
    for stage in STAGES:
        name = stage.__name__.removeprefix("stage_")
        if on_stage is not None:
            on_stage(name)
        t1 = time.perf_counter()
        if stage(state) is not SKIPPED:
            state.timings_s[name] = time.perf_counter() - t1
    return state.freeze()


EXPORTS = ("ion", "oem", "tdm")
"""``relaysim run --export`` formats: ION contact plan, CCSDS OEM (orbits), CCSDS TDM (ranges)."""


def export_problems(sc: Scenario, exports: list[str]) -> list[str]:
    """Why the requested exports cannot be written for ``sc`` (checked before the work)."""
    problems = [
        f"--export: unknown format {e!r}; valid: {', '.join(EXPORTS)}"
        for e in exports
        if e not in EXPORTS
    ]
    if "ion" in exports:
        for key, rate in (
            ("relay.link_rate_kbps", sc.relay.link_rate_bps),
            ("earth.link_rate_kbps", sc.earth.link_rate_bps),
        ):
            if not (math.isfinite(rate) and rate >= 8.0):
                problems.append(
                    f"{sc.source}: {key}: --export ion needs a finite rate of at least "
                    f"0.008 kbit/s (ION counts whole bytes/s), got {rate / 1e3:g}"
                )
    return problems


def write_exports(result: RunResult, out: Path, exports: list[str]) -> list[str]:
    """Write the requested exports into directory ``out``; returns notes on what was skipped."""
    notes = []
    sc = result.scenario
    if "ion" in exports:
        from ..network.simulate import NetworkConfig
        from ..output.contact_plan import (
            ion_node_numbers,
            write_ion_contact_plan,
            write_ion_earth_links,
        )

        contacts = [
            (o, p, float(a), float(b)) for (o, p), w in result.windows.items() for a, b in w
        ]
        contacts.sort(key=lambda c: c[2])
        owlt = dict(result.light_time_s)  # the network's light times, the one definition
        nodes = ion_node_numbers([o.name for o in sc.orbiters], [p.name for p in sc.probes])
        # the network model's orbiter -> Earth link: always up over each trajectory, with
        # the light time the simulation gives it (0 s: Earth's distance is not an input)
        spans = {n: (0.0, float(t.t_end_s)) for n, t in result.trajectories.items()}
        with open(out / "contact_plan.ion", "w") as fh:
            write_ion_contact_plan(fh, contacts, sc.relay.link_rate_bps, owlt or 0.0, nodes)
            write_ion_earth_links(
                fh, spans, sc.earth.link_rate_bps, NetworkConfig.earth_owlt_s, nodes
            )
    if "oem" in exports:
        from ..output.ccsds_oem import write_oem  # ccsds-ndm: imported when asked (~0.9 s)

        trajs = [t for t in result.trajectories.values() if t.duration_s > 0]
        if trajs:
            step = (sc.period_s or sc.duration_s) / 100.0
            write_oem(out / "orbit.oem", trajs, step, center_name=sc.body.name.upper())
        else:
            notes.append("oem export skipped: no trajectory of positive duration")
    if "tdm" in exports:
        from ..output.ccsds_tdm import write_tdm

        if result.ranging is not None and result.ranging.ranges:
            write_tdm(out / "ranges.tdm", result.ranging.ranges)
        else:
            notes.append("tdm export skipped: the scenario has no [ranging] table (or no ranges)")
    return notes


def write_result(
    result: RunResult,
    out_dir: Path,
    exports: list[str] | None = None,
    provenance: dict | None = None,
    option: str = "out_dir",
) -> Path:
    """Write every table as CSV, the figures as PNG, the exports, summary.md and run.json
    into a staging directory, then put it in place of ``out_dir`` atomically.

    An existing ``out_dir`` is replaced only if relaysim wrote it (see
    :mod:`relaysim.runner.outdir`).

    Parameters
    ----------
    result : RunResult
        The run to write.
    out_dir : pathlib.Path
        The output directory.
    exports : list of str, optional
        Formats of ``EXPORTS`` to write as well: "ion", "oem", "tdm".
    provenance : dict, optional
        Extra ``run.json`` fields (``overrides``, ``command``, ...); they win.
    option : str, default "out_dir"
        The option or key that gave ``out_dir``, named in the messages.

    Returns
    -------
    pathlib.Path
        ``out_dir``.

    Raises
    ------
    OutputDirError
        If ``out_dir`` may not be replaced; nothing is touched.
    OutputWriteError
        If writing fails (disk full, permissions); the staging directory is removed and
        the previous output is untouched.
    """
    out = Path(os.path.abspath(out_dir))
    check_output_dir(out, option, replace=True, protect=_protected(result.scenario.source))
    stage = None
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        clean_stale(out.parent)
        stage = new_staging(out)
        _write_files(result, stage, exports or [], dict(provenance or {}))
        install(stage, out, option)
    except OSError as exc:
        name = getattr(exc, "filename", None)
        what = f" {Path(os.fsdecode(name)).name}" if isinstance(name, (str, bytes)) else ""
        raise OutputWriteError(
            [f"{option}: {out}: cannot write{what}: {exc.strerror or exc}; "
             "nothing was replaced (a previous output there is untouched)"]
        ) from None  # fmt: skip
    finally:
        if stage is not None and stage.exists():
            shutil.rmtree(stage, ignore_errors=True)
    return Path(out_dir)


def _protected(source: str) -> list[str]:
    return [source] if source and os.path.exists(source) else []


def _write_files(result: RunResult, stage: Path, exports: list[str], prov: dict) -> None:
    suffix, write = TABLE_FORMATS[result.scenario.table_format]
    for name, df in result.tables.items():
        write(df, stage / f"{name}{suffix}")
    for name, fig in result.figures.items():
        fig.savefig(stage / f"{name}.png", dpi=110, bbox_inches="tight")
    result = result.replace(notes=result.notes + tuple(write_exports(result, stage, exports)))
    (stage / "summary.md").write_text(render_summary(result, prov.get("overrides", ())))
    manifest = provenance_record(result.scenario, prov)
    manifest["files"] = sorted(p.name for p in stage.iterdir())
    (stage / "run.json").write_text(json.dumps(manifest, indent=1) + "\n")


def _version() -> str:
    import importlib.metadata as md

    try:
        return md.version("relaysim")
    except md.PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0+unknown"


def provenance_record(sc: Scenario, prov: dict) -> dict:
    """The ``run.json`` fields before ``files``: the relaysim marker, version, scenario
    file and its sha256, overrides, seed used, command line, UTC time; ``prov`` wins."""
    from .outdir import MARKER

    sha = None
    if sc.source and os.path.isfile(sc.source):
        sha = hashlib.sha256(Path(sc.source).read_bytes()).hexdigest()
    record = {
        MARKER: 1,
        "relaysim_version": _version(),
        "scenario": sc.name,
        "source": sc.source,
        "source_sha256": sha,
        "overrides": [],
        "seed": sc.seed,
        "command": None,
        "utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    record.update(prov)
    return record


def render_summary(result: RunResult, overrides=()) -> str:
    """summary.md: the scenario, the overrides applied, notes, tables, figures, timings."""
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
    if overrides:
        s.text("Overrides applied: " + ", ".join(f"`{o}`" for o in overrides) + ".")
    else:
        s.text("Overrides applied: none (the scenario file as written).")
    for n in result.notes:
        s.text(f"**Note:** {n}")
    suffix = TABLE_FORMATS[sc.table_format][0]
    for name, df in result.tables.items():
        if name in SUMMARY_SKIP:
            continue
        s.table(f"{name}{suffix}", df)
    for name in result.figures:
        s.image(name, f"{name}.png")
    timing = ", ".join(f"{k} {v:.3f} s" for k, v in result.timings_s.items())
    s.text(f"Wall time: {timing}.")
    return s.render()


SUMMARY_SKIP = {"contacts", "buffer_timeseries", "ranges", "fixes", "navigation"}
"""Tables too long for summary.md (they stay in their CSV files)."""

__all__ = ["RunResult", "markdown", "propagate_all", "run_scenario", "run_stages", "write_result"]
