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


def _load(args) -> object:
    sets = list(getattr(args, "set", None) or [])
    if getattr(args, "seed", None) is not None:
        sets.append(f"seed={args.seed}")
    return load_scenario_path(args.scenario, sets)


def cmd_run(args) -> int:
    from .scenario.run import EXPORTS, run_scenario, write_result

    sc = _load(args)
    out = Path(args.out) if args.out else Path("reports") / sc.name
    exports = [e.strip() for item in (args.export or []) for e in item.split(",") if e.strip()]
    bad = [e for e in exports if e not in EXPORTS]
    if bad:
        raise _BadInput(
            [f"--export: unknown format {b!r}; valid: {', '.join(EXPORTS)}" for b in bad]
        )
    result = run_scenario(sc)
    write_result(result, out, exports)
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


def cmd_sweep(args) -> int:
    import functools

    from .scenario.headline import point_problems, sweep_point
    from .scenario.sweep import grid_points, parse_vary, read_sweep_csv, run_sweep

    sc = _load(args)  # the base scenario must be valid before any point runs
    text = Path(args.scenario).read_bytes()
    vary = parse_vary(args.vary or [])
    if not vary and not args.samples:
        raise _BadInput(["sweep: give at least one --vary key.path=v1,v2,... or --samples N"])
    points = grid_points(vary, samples=args.samples, base_seed=args.seed)
    out = Path(args.out) if args.out else Path("reports") / f"{sc.name}-sweep"
    out.mkdir(parents=True, exist_ok=True)
    res = run_sweep(
        points,
        functools.partial(sweep_point, text, str(args.scenario), list(args.set or [])),
        out / "sweep.csv",
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=not args.quiet,
        validate_point=functools.partial(
            point_problems, text, str(args.scenario), list(args.set or [])
        ),
    )
    df = read_sweep_csv(res.csv_path)
    y = args.plot or "visible_fraction_mean"
    if vary and y in df.columns:
        from matplotlib.figure import Figure

        from .output.sweep_plot import plot_sweep

        fig = Figure(figsize=(7, 4))
        plot_sweep(df, next(iter(vary)), y, ax=fig.add_subplot(1, 1, 1))
        fig.savefig(out / "sweep.png", dpi=110, bbox_inches="tight")
    if not args.quiet:
        print(
            f"{res.status}: {res.n_ok} ok, {res.n_error} failed, {res.n_skipped} resumed "
            f"of {res.n_points} points in {res.elapsed_s:.1f} s -> {res.csv_path}"
        )
        for pid, msg in res.failures:
            print(f"  point {pid} failed: {msg}")
    return 0 if res.status == "ok" else 1


def cmd_reproduce(args) -> int:
    from .scenario.reproduce import reproduce

    rep = reproduce(
        Path(args.out),
        Path(args.scenarios) if args.scenarios else None,
        workers=args.workers,
        progress=not args.quiet,
    )
    if not args.quiet:
        print(
            f"wrote {rep.out_dir}/README.md and {len(rep.tables)} tables in "
            f"{rep.timings_s['seed003_and_000_wall']:.1f} s"
        )
    return 0


def cmd_bench(args) -> int:
    from .scenario.bench import run_benchmarks

    say = (lambda *_: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
    path = run_benchmarks(
        Path(args.out),
        Path(args.scenarios) if args.scenarios else None,
        full_reproduce=not args.no_reproduce,
        progress=say,
    )
    if not args.quiet:
        print(f"wrote {path}")
    return 0


def cmd_keys(_args) -> int:
    from .scenario.keys import keys_markdown

    print(keys_markdown(), end="")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="relaysim", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one scenario and write its tables")
    r.add_argument("scenario", help="scenario TOML file")
    r.add_argument("--out", help="output directory (default reports/<scenario name>/)")
    r.add_argument("--seed", type=int, help="override the scenario seed")
    r.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a key")
    r.add_argument(
        "--export",
        action="append",
        metavar="FORMAT[,FORMAT]",
        help="also write ion (contact plan), oem (CCSDS orbit), tdm (CCSDS ranges)",
    )
    r.add_argument("--quiet", action="store_true")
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
    w.add_argument("--scheduler", help="address of a Dask distributed scheduler")
    w.add_argument("--out", help="output directory (default reports/<name>-sweep/)")
    w.add_argument("--resume", action="store_true", help="skip the points already in sweep.csv")
    w.add_argument("--plot", metavar="COLUMN", help="figure to plot against the first key")
    w.add_argument("--quiet", action="store_true")
    w.set_defaults(func=cmd_sweep)

    rp = sub.add_parser("reproduce", help="every experiment of the seed papers, beside theirs")
    rp.add_argument("--out", default="reports/paper", help="output directory (reports/paper/)")
    rp.add_argument("--scenarios", help="directory of the seed scenarios (default scenarios/)")
    rp.add_argument("--workers", type=int, help="processes for the scenarios (default: cores)")
    rp.add_argument("--quiet", action="store_true")
    rp.set_defaults(func=cmd_reproduce)

    bn = sub.add_parser("bench", help="benchmarks against naive baselines -> benchmarks.md")
    bn.add_argument("--out", default="reports", help="output directory (default reports/)")
    bn.add_argument("--scenarios", help="directory of the seed scenarios (default scenarios/)")
    bn.add_argument("--no-reproduce", action="store_true", help="skip the full reproduce")
    bn.add_argument("--quiet", action="store_true")
    bn.set_defaults(func=cmd_bench)
    return p


class _BadInput(Exception):
    def __init__(self, problems: list[str]):
        self.problems = problems


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its usage message
        return int(exc.code or 0) and EXIT_BAD_INPUT
    try:
        return args.func(args)
    except (ScenarioError, _BadInput) as exc:
        for line in exc.problems:
            print(f"error: {line}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as exc:
        from .scenario.sweep import SweepError

        if not isinstance(exc, SweepError):
            raise
        for line in exc.errors:
            print(f"error: {line}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except FileExistsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


__all__ = ["main", "build_parser"]
