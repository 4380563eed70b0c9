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
    from .scenario.run import run_scenario, write_result

    sc = _load(args)
    out = Path(args.out) if args.out else Path("reports") / sc.name
    result = run_scenario(sc)
    write_result(result, out)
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
    for extra in EXTRA_COMMANDS:
        extra(sub)
    return p


EXTRA_COMMANDS: list = []
"""Functions adding further subcommands (reproduce, sweep, bench) to the parser."""


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its usage message
        return int(exc.code or 0) and EXIT_BAD_INPUT
    try:
        return args.func(args)
    except ScenarioError as exc:
        for line in exc.problems:
            print(f"error: {line}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except FileExistsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


__all__ = ["main", "build_parser"]
