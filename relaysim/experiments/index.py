"""The Markdown index of ``relaysim reproduce``: each experiment beside the paper's numbers."""

from __future__ import annotations

import datetime
import hashlib
import json
import platform
from pathlib import Path

import pandas as pd

from ..output.network_tables import BUFFERS_COLUMNS
from ..output.ranging_tables import delay_tables
from ..output.tables import markdown
from ..runner.outdir import OutputDirError, read_manifest
from .sections import (
    delay_claim,
    ensemble_section,
    precision_note,
    regression_section,
    relay_claims,
    send_rate_claim,
)
from .seed000.delay import PAPER_TABLE1

SEEDS = ("003", "000", "002", "001")
"""The seeds of the index, in its order (as :data:`relaysim.experiments.reproduce.SEEDS`)."""

SEED_TITLES = {
    "003": "communication rates",
    "000": "position determination from ranging",
    "002": "gravity-field estimation at Eros (Mooij, Root & Bourgeaux)",
    "001": "the Nereus navigation strategy (Getzandanner)",
}
"""Seed -> the title of its section (the heading of a "not covered" note)."""

SEED_TABLES_000 = ("orbiter_fix_error", "orbiter_fix_error_by_sample", "noise_level_fix_error",
                   "surface_fix_error", "delay_analysis")  # fmt: skip
"""The CSV stems of seed 000 (every other table of the 003/000 pass is seed 003's)."""

_T1_SPEED = PAPER_TABLE1[("speed_rotating_m_s", "mean")]


def _cols(df: pd.DataFrame, cols: list[str]) -> pd.DataFrame:
    return df[[c for c in cols if c in df.columns]]


def _networking_summary(net: pd.DataFrame) -> pd.DataFrame:
    g = net.groupby("scenario", sort=False)
    out = pd.DataFrame(
        {
            "pairs": g.size(),
            "mean_effective_rate_kbps": g.effective_rate_bps.mean() / 1e3,
            "paper_mean_kbps": g.paper_value.mean() / 1e3,
            "mean_abs_difference_kbps": g.difference.apply(lambda d: d.abs().mean()) / 1e3,
        }
    )
    if "approx_min_p_rate_bps" in net:
        ratio = net.effective_rate_bps / net.approx_min_p_rate_bps
        out["ours_rate_over_link_x_min_p"] = ratio.groupby(net.scenario).mean()
    if "paper_link_x_min_p_bps" in net:
        ratio = net.paper_value / net.paper_link_x_min_p_bps
        out["paper_rate_over_link_x_min_paper_p"] = ratio.groupby(net.scenario).mean()
        asym = net.merge(
            net, left_on=["scenario", "src", "dst"], right_on=["scenario", "dst", "src"]
        )
        out["ours_mean_abs_asymmetry_kbps"] = (
            asym.effective_rate_bps_x - asym.effective_rate_bps_y
        ).abs().groupby(asym.scenario).mean() / 1e3
        out["paper_mean_abs_asymmetry_kbps"] = (
            asym.paper_value_x - asym.paper_value_y
        ).abs().groupby(asym.scenario).mean() / 1e3
    return out.reset_index()


def seed003_section(rep, runs: dict) -> str:
    """The "Seed 003" section of the index, from this run's tables.

    Parameters
    ----------
    rep : Reproduction
        The reproduction's tables and timings [s].
    runs : dict
        Seed 003 scenario name -> its run's tables (the keys name the per-scenario timings).

    Returns
    -------
    str
        Markdown, ending in a newline.
    """
    L = _seed003_orbits_and_visibility(rep.tables, rep, runs)
    L += _seed003_rates_and_relay(rep, runs)
    return "\n".join(L) + "\n"


def seed000_section(rep) -> str:
    """The "Seed 000" section of the index, from this run's tables.

    Parameters
    ----------
    rep : Reproduction
        The reproduction's tables (with orbit_statistics when seed 003 ran too) and figures.

    Returns
    -------
    str
        Markdown, ending in a newline.
    """
    return "\n".join(_seed000(rep)) + "\n"


def index_markdown(rep, sections: dict[str, str], kept: dict, missing: dict) -> str:
    """The README.md of ``reports/paper/``: one section per seed, in :data:`SEEDS` order.

    Parameters
    ----------
    rep : Reproduction
        This run (its seeds, timings [s]).
    sections : dict of str to str
        Seed -> its section: this run's, or one kept from the record.
    kept : dict of str to dict
        Seed -> the record entry of an earlier run whose section is kept (files verified).
    missing : dict of str to list of str
        Seed -> why no section is shown (not run here, no verified earlier run).

    Returns
    -------
    str
        Markdown, ending in a newline.
    """
    L = _header(rep, kept, missing)
    for seed in SEEDS:
        if seed in kept:
            e = kept[seed]
            L += [
                f"<!-- seed {seed}: kept from an earlier run -->",
                "",
                f"*Seed {seed} was not run by this run: its section below is kept from the run "
                f"of {e['written_utc']} (`{' '.join(e['command'])}`, {e['wall_s']:.0f} s), "
                f"whose {len(e['files'])} files are all here unchanged (SHA-256 in "
                "`reproduce.json`).*",
                "",
            ]
        if seed in sections:
            L += [sections[seed].rstrip("\n"), ""]
        else:
            L += [
                f"## Seed {seed}: {SEED_TITLES[seed]}",
                "",
                f"*Not covered by this index:* {'; '.join(missing[seed])}. "
                f"`relaysim reproduce --only {seed}` makes this section.",
                "",
            ]
    return "\n".join(L).rstrip("\n") + "\n"


def _header(rep, kept: dict, missing: dict) -> list[str]:
    t = rep.timings_s
    parts = []
    if "seed003_and_000_wall" in t:
        both = " and ".join(s for s in ("003", "000") if s in rep.seeds)
        parts.append(f"seed{'s' if '003' in rep.seeds and '000' in rep.seeds else ''} "
                     f"{both} {t['seed003_and_000_wall']:.1f} s")  # fmt: skip
    parts += [f"seed {s} {t[f'seed{s}_wall']:.1f} s" for s in ("002", "001")
              if f"seed{s}_wall" in t]  # fmt: skip
    covered = ", ".join(rep.seeds)
    L = [
        "# Reproduction of the seed papers",
        "",
        "Generated by `relaysim reproduce` (do not edit by hand). Every CSV named here is in "
        "this directory; each seed 003 scenario's full `relaysim run` output is in its own "
        "subdirectory (`vesta1/`, ..., with `summary.md`, buffer and contact plots).",
        "",
        f"This run covered seed{'s' if len(rep.seeds) > 1 else ''} {covered}"
        + (" (all four)" if len(rep.seeds) == len(SEEDS) else "")
        + f". Machine: Python {platform.python_version()} on {platform.machine()}; wall time "
        f"{t.get('total_wall', float('nan')):.1f} s ({', '.join(parts)}).",
        "",
    ]
    if kept or missing:
        L += [
            "With `--only`, a seed not run keeps its section only if `reproduce.json` records "
            "the run of `relaysim reproduce` that wrote it and every file that run wrote for "
            "it (and, for seed 000, the seed 003 orbit table it read) is here with the "
            "recorded SHA-256; otherwise its section says it is not covered. Kept: "
            + (", ".join(kept) or "none")
            + "; not covered: "
            + (", ".join(missing) or "none")
            + ".",
            "",
        ]
    L += [precision_note(), ""]
    return L


def _seed003_orbits_and_visibility(t, rep, runs: dict) -> list[str]:
    shared = "the ranging experiments of seed 000 meanwhile" if "000" in rep.seeds else "alone"
    return [
        "## Seed 003: communication rates",
        "",
        f"Wall time {rep.timings_s['seed003_and_000_wall']:.1f} s (six scenarios, the site "
        f"fits, the fixed-site regression and the Tempel 2 ensemble on a process pool, {shared}"
        "); per scenario: "
        + ", ".join(f"{k} {v:.1f} s" for k, v in rep.timings_s.items() if k in runs)
        + ".",
        "",
        "The paper's probe sites are not given; ours follow its placement rule (three latitudes, "
        "longitude pairs θ, θ + 180° split across latitudes), so the tables below compare "
        "per-probe numbers in range, not one for one. The section 'Probe sites fitted to "
        "Table 2' fits the rule's free latitudes and longitudes to the paper's Table 2 and "
        "compares Tables 3-9 one for one on those sites.",
        "",
        "### Orbits (`orbit_statistics.csv`)",
        "",
        "Seed 000 Table 1's 'average velocity' (Vesta "
        f"{_T1_SPEED['vesta']:g} m/s, Gaspra {_T1_SPEED['gaspra']:g} m/s) is the "
        "mean *rotating-frame* speed; for Vesta it is Table 1's orbit (2). Its 'distance to "
        "surface' is compared with the orbiter-probe range while visible (min over probes of "
        "the minimum, max of the maximum) and with the radial altitude; the delay analysis "
        "below uses the same range numbers.",
        "",
        markdown(
            _cols(
                t["orbit_statistics"],
                [
                    "scenario",
                    "status",
                    "end_s",
                    "mean_speed_rotating_m_s",
                    "paper_value",
                    "mean_speed_inertial_m_s",
                    "mean_altitude_m",
                    "min_altitude_m",
                    "max_altitude_m",
                    "mean_range_visible_m",
                    "min_range_visible_m",
                    "max_range_visible_m",
                    "jacobi_rel_drift",
                ],
            ),
            ".6g",
        ),
        "",
        "### Visibility probability, Table 2 (`visibility_probability.csv`)",
        "",
        markdown(
            _cols(
                t["visibility_probability"],
                [
                    "scenario",
                    "probe",
                    "lat_deg",
                    "lon_deg",
                    "visible_fraction",
                    "paper_value",
                    "difference",
                    "n_windows",
                    "mean_window_s",
                    "max_gap_s",
                ],
            ),
            ".4g",
        ),
        "",
    ]


def _seed003_rates_and_relay(rep, runs: dict) -> list[str]:
    t = rep.tables
    L: list[str] = []
    if "send_rates" in t:
        L += [
            "### Send rates, eq. (7) and Table 3 (`send_rates.csv`)",
            "",
            *send_rate_claim(t["send_rates"]),
            markdown(
                _cols(
                    t["send_rates"],
                    [
                        "scenario",
                        "probe",
                        "visible_fraction",
                        "alpha",
                        "send_rate_bps",
                        "paper_value",
                        "paper_p_eq7_alpha_0.1_bps",
                        "paper_p_eq7_alpha_0.2_bps",
                        "paper_implied_alpha",
                    ],
                ),
                ".5g",
            ),
            "",
        ]
    if "buffer_peaks" in t:
        L += [
            "### Buffers over 100 orbits, Figs 3-8 (`buffer_peaks.csv`)",
            "",
            markdown(
                _cols(t["buffer_peaks"], ["scenario", *BUFFERS_COLUMNS]),
                ".5g",
            ),
            "",
        ]
        for s in runs:
            L += [f"![{s} buffers]({s}/buffers.png)", ""]
    if "networking_rates" in t:
        L += [
            "### Effective probe-to-probe rates through the relay, Tables 4-9 "
            "(`networking_rates.csv`)",
            "",
            "Link rate 100 kbit/s both hops; a saturated source. The paper's claim: effective "
            "rate ≈ link rate × the smaller of the two visible fractions.",
            "",
            markdown(_networking_summary(t["networking_rates"]), ".4g"),
            "",
            *relay_claims(t["networking_rates"], t.get("relay_loss_whatif")),
        ]
    if "tempel2_ensemble" in t:
        L += ensemble_section(t["tempel2_ensemble"], t["visibility_probability"])
    if "visibility_regression" in t:
        L += regression_section(t["visibility_regression"], t["visibility_probability"])
    if "site_fit_summary" in t:  # the probe sites fitted to Table 2 (site_fit_report)
        from .seed003.site_fit_report import site_fit_markdown

        L += site_fit_markdown(t, rep.timings_s.get("site_fit_workers"))
    return L


def _seed000(rep) -> list[str]:
    t = rep.tables
    L: list[str] = []
    L += [
        "## Seed 000: position determination from ranging",
        "",
        "σ² = 0.1 m² (the paper's 'variance of 0.1 m'), 100 Monte Carlo runs; the paper does "
        "not name the body of its pass experiments: Eros with seed 003's Eros orbit here.",
        "",
        "### Orbiter fixes over one pass, Figs 2-5 (`orbiter_fix_error.csv`, "
        "`noise_level_fix_error.csv`)",
        "",
        markdown(t["orbiter_fix_error"], ".4g"),
        "",
        markdown(t["noise_level_fix_error"], ".4g"),
        "",
    ]
    L += [f"![{f}]({f})" for f in rep.figures if f.startswith(("fig2", "fig3", "fig4", "fig5"))]
    sf = t["surface_fix_error"]
    sel = sf[
        sf["n_samples"].isin([5, 14, 30, 51])
        | (sf.groupby("rate")["n_samples"].transform("max") == sf["n_samples"])
    ]
    L += [
        "",
        "### Probe fix from ranges along a pass, Figs 6-7 (`surface_fix_error.csv`)",
        "",
        markdown(sel, ".4g"),
        "",
    ]
    L += [f"![{f}]({f})" for f in rep.figures if f.startswith(("fig6", "fig7"))]
    L += [
        "",
        "### Delay analysis, Tables 1-2 (`delay_analysis.csv`)",
        "",
        *delay_claim(t["delay_analysis"], t.get("orbit_statistics")),
        markdown(delay_tables(t["delay_analysis"]), ".5g"),
        "",
    ]
    return L


RECORD = "reproduce.json"
"""The record of the runs behind the index: per seed its section and files' SHA-256."""

RECORD_MARKER = "relaysim_reproduce"
"""The key that says ``relaysim reproduce`` wrote :data:`RECORD` (value: format version)."""

INDEX_MARK = "Generated by `relaysim reproduce`"
"""Text of every index this module writes: a ``README.md`` without it is not replaced."""


def check_index_files(out_dir: Path) -> None:
    """Refuse, before any work, to overwrite an index or record relaysim did not write.

    Parameters
    ----------
    out_dir : pathlib.Path
        The output directory (need not exist).

    Raises
    ------
    OutputDirError
        When ``README.md`` exists without :data:`INDEX_MARK`, or :data:`RECORD` exists
        and is not a record of ``relaysim reproduce``.
    """
    problems = []
    readme = Path(out_dir) / "README.md"
    if readme.exists() and (not readme.is_file() or INDEX_MARK not in _text(readme)):
        problems.append(f"--out: {readme}: not written by relaysim reproduce; not replacing it")
    rec = Path(out_dir) / RECORD
    if rec.exists() and _read_record(rec) is None:
        problems.append(f"--out: {rec}: not written by relaysim reproduce; not replacing it")
    if problems:
        raise OutputDirError(problems)


def _text(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


def _read_record(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    ok = isinstance(data, dict) and data.get(RECORD_MARKER) == 1
    return data if ok and isinstance(data.get("seeds"), dict) else None


def load_record(out_dir: Path) -> dict:
    """Seed -> its entry in ``out_dir``'s :data:`RECORD` ({} if there is none).

    Parameters
    ----------
    out_dir : pathlib.Path
        The output directory.

    Returns
    -------
    dict of str to dict
        Seed -> {"section", "files" (path -> SHA-256), "inputs" (path -> SHA-256),
        "command", "written_utc", "wall_s"}.
    """
    data = _read_record(Path(out_dir) / RECORD)
    return dict(data["seeds"]) if data else {}


def seed_files(rep, runs: dict) -> dict[str, list[str]]:
    """Seed -> the files this run wrote for it, relative to ``rep.out_dir``.

    Parameters
    ----------
    rep : Reproduction
        This run (tables, figures, seed_figures, seeds).
    runs : dict
        Seed 003 scenario name -> its run's tables (each run wrote ``<name>/`` and its
        ``run.json`` lists the files there).

    Returns
    -------
    dict of str to list of str
        Only the seeds of this run.
    """

    def csvs(pred):
        return [f"{n}.csv" for n in rep.tables if pred(n)]

    def is003(n):
        return n not in SEED_TABLES_000 and not n.startswith(("seed002_", "seed001_"))

    out: dict[str, list[str]] = {}
    if "003" in rep.seeds:
        files = csvs(is003)
        for name in runs:
            man = read_manifest(rep.out_dir / name) or {"files": []}
            files += [f"{name}/{f}" for f in [*man["files"], "run.json"]]
        out["003"] = files
    if "000" in rep.seeds:
        out["000"] = csvs(lambda n: n in SEED_TABLES_000) + list(rep.figures)
    for seed in ("002", "001"):
        if seed in rep.seeds:
            own = csvs(lambda n, s=seed: n.startswith(f"seed{s}_"))
            out[seed] = own + list(rep.seed_figures.get(seed, []))
    return out


def _sha256(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def _changed(out_dir: Path, hashes: dict) -> list[str]:
    """The files of ``hashes`` (path -> SHA-256) that are missing or differ."""
    return [f for f, h in hashes.items() if _sha256(out_dir / f) != h]


def write_index(rep, old: dict, command: list[str] | None) -> None:
    """Write ``README.md`` and :data:`RECORD`: this run's sections, verified old ones kept.

    A seed of this run gets its new section and record entry. A seed not run keeps its
    old entry and section only when every file the entry lists (and every input, for
    seed 000 the seed 003 orbit table it read) is there with the recorded SHA-256;
    otherwise the entry is dropped and the index says that the seed is not covered.

    Parameters
    ----------
    rep : Reproduction
        This run, with ``sections`` and ``files``.
    old : dict
        The record before this run (:func:`load_record`).
    command : list of str, optional
        This run's command line.
    """
    out = rep.out_dir
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    wall = {"003": "seed003_and_000_wall", "000": "seed003_and_000_wall",
            "002": "seed002_wall", "001": "seed001_wall"}  # fmt: skip
    record, kept, missing = {}, {}, {}
    for seed in rep.seeds:
        inputs = ["orbit_statistics.csv"] if seed == "000" and "003" in rep.seeds else []
        record[seed] = {
            "section": rep.sections[seed],
            "files": {f: _sha256(out / f) for f in rep.files[seed]},
            "inputs": {f: _sha256(out / f) for f in inputs},
            "command": list(command or ["relaysim", "reproduce"]),
            "written_utc": now,
            "wall_s": rep.timings_s.get(wall[seed], float("nan")),
        }
    sections = dict(rep.sections)
    only = ",".join(rep.seeds)
    for seed in SEEDS:
        if seed in rep.seeds:
            continue
        e = old.get(seed)
        if e is None:
            missing[seed] = [f"this run (`--only {only}`) did not run it and `{RECORD}` "
                             "records no earlier run of it here"]  # fmt: skip
            continue
        bad = _changed(out, {**e.get("files", {}), **e.get("inputs", {})})
        if bad:
            shown = ", ".join(f"`{b}`" for b in bad[:5]) + (
                f" and {len(bad) - 5} more" if len(bad) > 5 else ""
            )
            missing[seed] = [f"this run (`--only {only}`) did not run it, and files of its "
                             f"earlier run ({e['written_utc']}) are missing or changed: "
                             f"{shown}"]  # fmt: skip
            continue
        record[seed], kept[seed], sections[seed] = e, e, e["section"]
    (out / "README.md").write_text(index_markdown(rep, sections, kept, missing))
    data = {RECORD_MARKER: 1, "seeds": {s: record[s] for s in SEEDS if s in record}}
    (out / RECORD).write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


__all__ = [
    "index_markdown",
    "seed003_section",
    "seed000_section",
    "check_index_files",
    "load_record",
    "seed_files",
    "write_index",
    "SEEDS",
    "RECORD",
]
