"""The ``relaysim`` command line: run, validate, reproduce, sweep, bench, info.

Bad input of any kind exits with status 2 and one message per problem on stderr,
naming the key and the file; no traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .scenario.load import ScenarioError, load_scenario_path

EXIT_BAD_INPUT = 2
EXIT_WRITE_FAILED = 1
"""The outputs could not be written after the work (disk full, permissions changed)."""


def _overrides(args) -> list[str]:
    """The ``--set`` strings in order, then ``seed=N`` for ``--seed N``."""
    sets = list(getattr(args, "set", None) or [])
    if getattr(args, "seed", None) is not None:
        sets.append(f"seed={args.seed}")
    return sets


def _load(args) -> object:
    return load_scenario_path(args.scenario, _overrides(args))


def cmd_run(args) -> int:
    import hashlib

    from .runner import run as run_mod
    from .runner.outdir import check_output_dir, default_out_dir

    sc = _load(args)
    sets = _overrides(args)
    exports = [e.strip() for item in (args.export or []) for e in item.split(",") if e.strip()]
    problems = run_mod.export_problems(sc, exports)
    if problems:
        raise _BadInput(problems)
    out = Path(args.out) if args.out else default_out_dir(sc.name, sets, source=sc.source)
    check_output_dir(out, "--out", replace=True, protect=[args.scenario])
    provenance = {
        "overrides": sets,
        "seed_option": args.seed,
        "source_sha256": hashlib.sha256(Path(args.scenario).read_bytes()).hexdigest(),
        "command": ["relaysim", *(sys.argv[1:] if args.argv is None else args.argv)],
    }
    result = run_mod.run_scenario(sc, progress=not args.quiet and sys.stderr.isatty())
    run_mod.write_result(result, out, exports, provenance, option="--out")
    if not args.quiet:
        print(f"wrote {out}/ ({', '.join(sorted(result.tables))})")
        for n in result.notes:
            print(f"note: {n}")
    return 0


def cmd_validate(args) -> int:
    sc = _load(args)
    print(
        f"{args.scenario}: ok ({sc.name}: {len(sc.orbiters)} orbiter(s), "
        f"{len(sc.probes)} probe(s), {sc.duration_s:.6g} s)"
    )
    if sc.cost is not None:
        print("estimated cost (limit):")
        for what, value, limit in sc.cost.rows():
            print(f"  {what}: {value:.3g} ({limit:.3g})")
    return 0


def cmd_info(_args) -> int:
    import importlib.metadata as md
    import platform

    print(f"relaysim {md.version('relaysim')} on Python {platform.python_version()}")
    for dep in ("numpy", "scipy", "simpy", "pandas", "networkx", "matplotlib", "tabulate"):
        try:
            print(f"  {dep} {md.version(dep)}")
        except md.PackageNotFoundError:
            print(f"  {dep} (not installed)")
    return 0


def _sweep_problems(args, vary: dict | None) -> list[str]:
    """Problems of the sweep options that need no scenario: --workers, --samples,
    --scheduler (its syntax; it is reached later, before any point runs), --plot, --out."""
    from .batch.sweep import SweepError, scheduler_address
    from .runner.headline import HEADLINE_COLUMNS, HEADLINE_TEXT_COLUMNS
    from .runner.outdir import OutputDirError, check_output_dir

    problems = []
    if args.workers is not None and args.workers < 0:
        problems.append(f"--workers: must be >= 0 (0 runs the points inline), got {args.workers}")
    if args.samples is not None and args.samples < 1:
        problems.append(f"--samples: must be >= 1, got {args.samples}")
    if args.scheduler is not None:
        try:
            scheduler_address(args.scheduler)
        except SweepError as exc:
            problems += exc.errors
    if args.plot is not None and vary is not None:
        numeric = [c for c in HEADLINE_COLUMNS if c not in HEADLINE_TEXT_COLUMNS]
        if not vary:
            problems.append(f"--plot {args.plot}: needs a --vary key (the x axis)")
        elif args.plot not in [*numeric, *vary, "seed"]:
            problems.append(
                f"--plot: {args.plot!r} is not a numeric column of this sweep; valid: "
                + ", ".join([*numeric, *vary, "seed"])
            )
    if args.out is not None:
        try:
            check_output_dir(args.out, "--out")
        except OutputDirError as exc:
            problems += exc.problems
    return problems


def cmd_sweep(args) -> int:
    import functools

    from .batch.sidecar import sweep_fingerprint
    from .batch.sweep import SweepError, grid_points, parse_vary, read_sweep_csv, run_sweep
    from .runner.headline import point_problems, sweep_point
    from .runner.outdir import check_output_dir

    try:
        vary, spec_errors = parse_vary(args.vary or []), []
    except SweepError as exc:
        vary, spec_errors = None, exc.errors
    problems = spec_errors + _sweep_problems(args, vary)
    if vary == {} and args.samples is None:
        problems.append("sweep: give at least one --vary key.path=v1,v2,... or --samples N")
    if problems:
        raise _BadInput(problems)
    sc = _load(args)  # the base scenario must be valid before any point runs
    text = Path(args.scenario).read_bytes()
    sets = list(args.set or [])
    points = grid_points(vary, samples=args.samples, base_seed=args.seed)
    out = Path(args.out) if args.out else Path("reports") / f"{sc.name}-sweep"
    if args.out is None:
        check_output_dir(out, "--out")
    series = out / "navigation" if sc.navigation is not None else None  # a Monte Carlo
    res = run_sweep(
        points,
        functools.partial(
            sweep_point,
            text,
            str(args.scenario),
            sets,
            series_dir=None if series is None else str(series),
        ),  # fmt: skip
        out / "sweep.csv",
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=not args.quiet,
        validate_point=functools.partial(point_problems, text, str(args.scenario), sets),
        fingerprint=sweep_fingerprint(text, sets, args.seed, args.samples, list(vary)),
    )
    df = read_sweep_csv(res.csv_path)
    if series is not None:
        _navigation_ensemble(df, series, list(vary), out, args.quiet)
    y = args.plot or "orbiter_probe_visible_fraction_mean"
    if vary and y in df.columns:
        from matplotlib.figure import Figure

        from .output.sweep_plot import plot_sweep, sweep_curves

        if any(len(c) for c in sweep_curves(df, next(iter(vary)), y).values()):
            fig = Figure(figsize=(7, 4))
            plot_sweep(df, next(iter(vary)), y, ax=fig.add_subplot(1, 1, 1))
            fig.savefig(out / "sweep.png", dpi=110, bbox_inches="tight")
        elif not args.quiet:
            print(f"note: --plot {y}: no ok row has a number there; no sweep.png", file=sys.stderr)
    if not args.quiet:
        print(
            f"{res.status}: {res.n_ok} ok, {res.n_error} failed, {res.n_skipped} resumed "
            f"of {res.n_points} points in {res.elapsed_s:.1f} s -> {res.csv_path}"
        )
        for pid, msg in res.failures:
            print(f"  point {pid} failed: {msg}")
    return 0 if res.status == "ok" else 1


def _navigation_ensemble(df, series: Path, vary: list[str], out: Path, quiet: bool) -> None:
    """navigation_ensemble.csv and .png of a sweep of a navigation scenario."""
    from .batch.nav_ensemble import navigation_ensemble
    from .output.navigation_tables import plot_nees_band
    from .output.tables import write_csv

    ens, notes = navigation_ensemble(df, series, vary)
    if not ens.empty:
        write_csv(ens, out / "navigation_ensemble.csv")
        fig = plot_nees_band(ens)
        fig.savefig(out / "navigation_ensemble.png", dpi=110, bbox_inches="tight")
    if not quiet:
        for note in notes:
            print(note)


def cmd_reproduce(args) -> int:
    from .experiments.index import check_index_files
    from .experiments.reproduce import parse_seeds, reproduce
    from .runner.outdir import OutputDirError, check_output_dir

    seeds, problems = parse_seeds(args.only)
    if args.workers is not None and args.workers < 1:
        problems.append(f"--workers: must be >= 1 (processes), got {args.workers}")
    try:
        check_output_dir(args.out, "--out")
        check_index_files(Path(args.out))
    except OutputDirError as exc:
        problems += exc.problems
    if problems:
        raise _BadInput(problems)
    rep = reproduce(
        Path(args.out),
        Path(args.scenarios) if args.scenarios else None,
        workers=args.workers,
        progress=not args.quiet,
        seeds=seeds,
        command=["relaysim", *(sys.argv[1:] if args.argv is None else args.argv)],
    )
    if not args.quiet:
        print(
            f"wrote {rep.out_dir}/README.md and {len(rep.tables)} tables of seed(s) "
            f"{', '.join(rep.seeds)} in {rep.timings_s['total_wall']:.1f} s"
        )
    return 0


def cmd_bench(args) -> int:
    from .bench.report import SECTIONS, run_benchmarks
    from .runner.outdir import OutputDirError, check_output_dir

    only = [v.strip() for item in (args.only or []) for v in item.split(",")]
    problems = [
        f"--only: {v!r} is not a section; valid: {', '.join(SECTIONS)}"
        for v in only
        if v not in SECTIONS
    ]
    try:
        check_output_dir(args.out, "--out")
    except OutputDirError as exc:
        problems += exc.problems
    if problems:
        raise _BadInput(problems)
    say = (lambda *_: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
    path = run_benchmarks(
        Path(args.out),
        Path(args.scenarios) if args.scenarios else None,
        full_reproduce=not args.no_reproduce,
        progress=say,
        sections=tuple(only) if only else None,
    )
    if not args.quiet:
        print(f"wrote {path}")
    return 0


def cmd_keys(_args) -> int:
    from .scenario.keys_doc import keys_markdown

    print(keys_markdown(), end="")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``relaysim``, one subcommand each with its handler as ``func``.

    Returns
    -------
    argparse.ArgumentParser
        Subcommands run, validate, info, keys, sweep, reproduce and bench.
    """
    p = argparse.ArgumentParser(prog="relaysim", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one scenario and write its tables")
    r.add_argument("scenario", help="scenario TOML file")
    r.add_argument(
        "--out",
        help="output directory (default reports/<name>/; with --set or --seed "
        "reports/<name>-<8 hex of the overrides>/); replaced only if relaysim wrote it",
    )
    r.add_argument("--seed", type=int, help="override the scenario seed")
    r.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a key")
    r.add_argument(
        "--export",
        action="append",
        metavar="FORMAT[,FORMAT]",
        help="also write ion (contact plan), oem (CCSDS orbit), tdm (CCSDS ranges)",
    )
    r.add_argument(
        "--quiet", action="store_true", help="no progress bar (shown on a terminal) or summary"
    )
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="check a scenario file (exit 0, or 2 with the errors)")
    v.add_argument("scenario")
    v.add_argument("--set", action="append", metavar="KEY.PATH=VALUE")
    v.set_defaults(func=cmd_validate)

    i = sub.add_parser("info", help="versions")
    i.set_defaults(func=cmd_info)
    k = sub.add_parser("keys", help="print every scenario key as a Markdown table")
    k.set_defaults(func=cmd_keys)
    w = sub.add_parser("sweep", help="a what-if grid (or Monte Carlo seeds) of one scenario")
    w.add_argument("scenario")
    w.add_argument(
        "--vary",
        action="append",
        metavar="KEY.PATH=V1,V2,...",
        help="a key and its values (start:stop:num for a linspace); repeatable",
    )
    w.add_argument("--samples", type=int, help="Monte Carlo: N seeds per grid point")
    w.add_argument("--seed", type=int, help="base seed (default: the scenario's)")
    w.add_argument("--set", action="append", metavar="KEY.PATH=VALUE")
    w.add_argument("--workers", type=int, help="local processes (default: all cores; 0: inline)")
    w.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask scheduler, tcp://host:port (checked first)"
    )
    w.add_argument("--out", help="output directory (default reports/<name>-sweep/)")
    w.add_argument(
        "--resume",
        action="store_true",
        help="skip the points already in sweep.csv (refused if made with other settings)",
    )
    w.add_argument(
        "--plot",
        metavar="COLUMN",
        help="headline figure to plot against the first key "
        "(default orbiter_probe_visible_fraction_mean)",
    )
    w.add_argument("--quiet", action="store_true")
    w.set_defaults(func=cmd_sweep)

    rp = sub.add_parser("reproduce", help="every experiment of the seed papers, beside theirs")
    rp.add_argument("--out", default="reports/paper", help="output directory (reports/paper/)")
    rp.add_argument("--scenarios", help="directory of the seed scenarios (default scenarios/)")
    rp.add_argument("--workers", type=int, help="processes for the scenarios (>= 1; default cores)")
    rp.add_argument(
        "--only",
        action="append",
        metavar="SEED[,SEED]",
        help="run only these seeds (003, 000, 002, 001; repeatable); the index keeps the "
        "others' sections only if their files are unchanged since the run that wrote them",
    )
    rp.add_argument("--quiet", action="store_true")
    rp.set_defaults(func=cmd_reproduce)

    bn = sub.add_parser("bench", help="benchmarks against naive baselines -> benchmarks.md")
    bn.add_argument("--out", default="reports", help="output directory (default reports/)")
    bn.add_argument("--scenarios", help="directory of the seed scenarios (default scenarios/)")
    bn.add_argument(
        "--no-reproduce",
        action="store_true",
        help="skip the reproductions (sections reproduce and seeds)",
    )
    bn.add_argument(
        "--only",
        action="append",
        metavar="SECTION[,SECTION]",
        help="run only these sections (propagation, windows, network, scale, forces, "
        "filters, trilateration, reproduce, seeds; repeatable); writes "
        "benchmarks-<sections>.md, never benchmarks.md",
    )
    bn.add_argument("--quiet", action="store_true")
    bn.set_defaults(func=cmd_bench)
    return p


class _BadInput(Exception):
    def __init__(self, problems: list[str]):
        self.problems = problems


def main(argv: list[str] | None = None) -> int:
    """Run the ``relaysim`` command line.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name; None reads ``sys.argv``.

    Returns
    -------
    int
        Exit status: 0, 2 (``EXIT_BAD_INPUT``: bad arguments, scenario, output directory or
        sweep, one ``error:`` line per problem on stderr) or 1 (``EXIT_WRITE_FAILED``: the
        outputs could not be written after the work). ``--help`` returns 0.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its usage message
        return int(exc.code or 0) and EXIT_BAD_INPUT
    args.argv = argv
    from .runner.outdir import OutputDirError, OutputWriteError

    try:
        return args.func(args)
    except OutputWriteError as exc:  # after the work: not bad input, but no traceback
        for line in exc.problems:
            print(f"error: {line}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    except (ScenarioError, _BadInput, OutputDirError) as exc:
        for line in exc.problems:
            print(f"error: {line}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as exc:
        from .batch.sweep import SweepError

        if not isinstance(exc, SweepError):
            raise
        for line in exc.errors:
            print(f"error: {line}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except FileExistsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


__all__ = ["main", "build_parser"]
