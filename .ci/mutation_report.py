"""Write reports/mutation.md from mutmut's results kept in the work directory.

Called by `.ci/mutation`; not part of the package. Reads, per package, the work
directory's `results.txt` (`mutmut results --all true`), `timing.json` and the mutated
sources under `mutants/`; reads the reasons in `.ci/mutation-reasons/PACKAGE.toml`; appends one
row per package and commit to `reports/mutation-history.csv` (so the report can give the
first measured score beside the current one) and rewrites `reports/mutation.md`.

A survivor's reason is looked up by module, function and mutated line, never by mutant
number (numbers shift when a function changes). Kinds:

- `equivalent`: no test can tell the mutant from the original (same outputs for every
  input the function accepts, or a difference below the float rounding it already has);
  it leaves the denominator of the score.
- `test`: a missing test, named in the reason; it stays a survivor.

Score per package = (killed + timeout) / (mutants - equivalent). A `no tests` mutant (no
selected test reaches its function) counts against the score like a survivor.
"""

from __future__ import annotations

import argparse
import ast
import collections
import csv
import difflib
import json
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

PACKAGES = ("physics", "network", "estimation")
LINE = re.compile(r"^\s*(\S+?)__mutmut_(\d+): (.+)$")
KILLED = ("killed", "timeout")
TARGET = 85.0


@dataclass(frozen=True)
class Mutant:
    name: str  # relaysim.physics.visibility.x_elevation__mutmut_3
    status: str

    @property
    def module(self) -> str:
        parts = self.name.split("__mutmut_")[0].split(".")
        return "/".join(parts[:3]) + ".py"

    @property
    def mangled(self) -> str:  # x_elevation, xǁClassǁmethod
        return self.name.split("__mutmut_")[0].split(".")[-1]

    @property
    def function(self) -> str:  # elevation, Class.method
        m = self.mangled
        if m.startswith("xǁ"):
            return ".".join(m[2:].split("ǁ"))
        return m.removeprefix("x_")

    @property
    def short(self) -> str:
        return self.name.split(".", 3)[-1]


def parse_results(path: Path) -> list[Mutant]:
    out = []
    if path.exists():
        for line in path.read_text().splitlines():
            m = LINE.match(line)
            if m:
                out.append(Mutant(f"{m[1]}__mutmut_{m[2]}", m[3].strip()))
    return out


class MutatedSources:
    """The mutated line of each mutant, read from mutmut's generated sources."""

    def __init__(self, pkg_dir: Path):
        self.pkg_dir = pkg_dir
        self._funcs: dict[str, dict[str, list[str]]] = {}

    def _functions(self, module: str) -> dict[str, list[str]]:
        if module not in self._funcs:
            path = self.pkg_dir / "mutants" / module
            funcs: dict[str, list[str]] = {}
            if path.exists():
                text = path.read_text()
                lines = text.splitlines()
                for node in ast.walk(ast.parse(text)):
                    if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and (
                        "__mutmut_" in node.name
                    ):
                        body = lines[node.body[0].lineno - 1 : node.end_lineno]
                        funcs[node.name] = body
            self._funcs[module] = funcs
        return self._funcs[module]

    def changed_line(self, mutant: Mutant) -> str:
        funcs = self._functions(mutant.module)
        own = funcs.get(mutant.name.split(".")[-1])
        orig = funcs.get(mutant.mangled + "__mutmut_orig")
        if own is None or orig is None:
            return "?"
        plus = [
            ln[1:].strip()
            for ln in difflib.unified_diff(orig, own, lineterm="", n=0)
            if ln.startswith("+") and not ln.startswith("+++")
        ]
        return plus[0] if plus else "(deleted line)"


@dataclass
class Reason:
    module: str
    function: str | None
    line: str | None
    pattern: re.Pattern | None
    kind: str
    why: str
    used: int = 0

    def matches(self, module: str, function: str, line: str) -> bool:
        if module != self.module:
            return False
        if self.function is not None and function != self.function:
            return False
        if self.line is not None and line != self.line:
            return False
        if self.pattern is not None and not self.pattern.search(line):
            return False
        return True


def load_reasons(path: Path) -> list[Reason]:
    if not path.exists():
        return []
    data = tomllib.loads(path.read_text())
    out = []
    for i, r in enumerate(data.get("reason", [])):
        unknown = set(r) - {"module", "function", "line", "pattern", "kind", "why"}
        if unknown or r.get("kind") not in ("equivalent", "test") or not r.get("why"):
            raise SystemExit(f"{path}: reason #{i + 1} is malformed: {r}")
        out.append(
            Reason(
                module=r["module"],
                function=r.get("function"),
                line=r.get("line"),
                pattern=re.compile(r["pattern"]) if "pattern" in r else None,
                kind=r["kind"],
                why=r["why"],
            )
        )
    return out


def lookup(reasons: list[Reason], module: str, function: str, line: str) -> Reason | None:
    for r in reasons:
        if r.matches(module, function, line):
            r.used += 1
            return r
    return None


def all_reasons(root: Path) -> list[Reason]:
    files = sorted((root / ".ci" / "mutation-reasons").glob("*.toml"))
    return [r for f in files for r in load_reasons(f)]


def unresolved(work: Path, root: Path, pkg: str) -> list[str]:
    """Names of the package's unkilled mutants that no "equivalent" reason covers (a
    timeout counts as unkilled), for a rerun after new tests. A mutant of a def line
    (shown as "(deleted line)", which cannot tell one such mutant from another) is
    always included."""
    reasons = all_reasons(root)
    d = work / pkg
    src = MutatedSources(d)
    out = []
    for mu in parse_results(d / "results.txt"):
        if mu.status in ("killed", "not checked", "caught by type check"):
            continue
        line = src.changed_line(mu)
        r = lookup(reasons, mu.module, mu.function, line)
        if r is None or r.kind != "equivalent" or line == "(deleted line)":
            out.append(mu.name)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", type=Path, required=True)
    ap.add_argument("--root", type=Path, required=True)
    ap.add_argument("--commit", default="")
    ap.add_argument("--mutmut-version", default="")
    ap.add_argument("--unresolved", metavar="PACKAGE", help="print the mutants to rerun")
    a = ap.parse_args()
    if a.unresolved:
        print("\n".join(unresolved(a.work, a.root, a.unresolved)))
        return
    report = a.root / "reports" / "mutation.md"
    history_path = a.root / "reports" / "mutation-history.csv"
    reasons = all_reasons(a.root)

    per_module: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    per_pkg: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    survivors, untested, timings = [], collections.Counter(), []
    for pkg in PACKAGES:
        d = a.work / pkg
        res = parse_results(d / "results.txt")
        if not res:
            continue
        src = MutatedSources(d)
        timing = d / "timing.json"
        if timing.exists():
            t = json.loads(timing.read_text())
        else:  # the first run of the package has not finished
            commit_file = d / "commit"
            t = {
                "modules": (d / "selection").read_text().split("|")[0],
                "seconds": 0,
                "jobs": 0,
                "date": "running",
                "commit": commit_file.read_text().strip() if commit_file.exists() else "?",
            }
        rerun = d / "rerun-timing.json"
        if rerun.exists() and timing.exists() and rerun.stat().st_mtime > timing.stat().st_mtime:
            t = {
                **t,
                **{
                    k: v
                    for k, v in json.loads(rerun.read_text()).items()
                    if k in ("commit", "date")
                },
            }
        commit = t.get("commit", a.commit)
        timings.append((pkg, t["modules"], len(res), t["seconds"], t["jobs"], t["date"], commit))
        for mu in res:
            c, p = per_module[mu.module], per_pkg[pkg]
            c["mutants"] += 1
            status = mu.status
            if status == "not checked":  # a run still going, or stopped before it
                c[status] += 1
                p[status] += 1
                continue
            if status in KILLED:
                c[status] += 1
                p[status] += 1
                continue
            line = src.changed_line(mu)
            r = lookup(reasons, mu.module, mu.function, line)
            if r is not None and r.kind == "equivalent":
                c["equivalent"] += 1
                p["equivalent"] += 1
                kind = "equivalent"
            else:
                kind = status
                c[status] += 1
                p[status] += 1
                if status == "no tests":
                    untested[(mu.module, mu.function)] += 1
            survivors.append((mu.module, mu.short, status, kind, line, r.why if r else None))
        per_pkg[pkg]["mutants"] = len(res)

    def score(c: collections.Counter) -> float:
        denom = c["mutants"] - c["equivalent"] - c["not checked"]
        return 100.0 * (c["killed"] + c["timeout"]) / denom if denom else float("nan")

    # history: one row per (commit, package); the first row of a package is "before"
    fields = [
        "commit",
        "date",
        "package",
        "mutants",
        "killed",
        "timeout",
        "equivalent",
        "survived",
        "no_tests",
        "score_pct",
    ]
    history = []
    if history_path.exists():
        with history_path.open() as f:
            history = list(csv.DictReader(f))
    for pkg, _mods, n, _sec, _jobs, date, commit in timings:
        if date == "running":  # no history row for a run that has not finished
            continue
        c = per_pkg[pkg]
        row = {
            "commit": commit,
            "date": date,
            "package": pkg,
            "mutants": n,
            "killed": c["killed"],
            "timeout": c["timeout"],
            "equivalent": c["equivalent"],
            "survived": c["survived"],
            "no_tests": c["no tests"],
            "score_pct": f"{score(c):.1f}",
        }
        history = [h for h in history if (h["commit"], h["package"]) != (commit, pkg)]
        history.append({k: str(v) for k, v in row.items()})
    with history_path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, lineterminator="\n")
        w.writeheader()
        w.writerows(history)

    md = [
        "# Mutation testing",
        "",
        f"Generated by `.ci/mutation` (do not edit by hand): mutmut {a.mutmut_version}, "
        f"report written at {a.commit}. A mutant is *killed* when a selected test "
        "fails on it (a timeout counts as killed). Every unkilled mutant is listed below "
        "with its reason from `.ci/mutation-reasons/PACKAGE.toml`: *equivalent* (no test can tell "
        "it from the original; it leaves the denominator) or a missing test. "
        "Score = (killed + timeout) / (mutants - equivalent - not run); *not run*: mutants "
        "a run has not reached yet (a run still going or stopped; `.ci/mutation PACKAGE` "
        "resumes it). The target is "
        f"{TARGET:.0f} % per package.",
        "",
    ]
    md += [
        "## Per package",
        "",
        "| package | mutants | killed | timeout | equivalent | survived | no tests | not run "
        "| score % | first measured | first score % |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
    ]
    for pkg in PACKAGES:
        if pkg not in per_pkg:
            continue
        c = per_pkg[pkg]
        first = next((h for h in history if h["package"] == pkg), None)
        if first is None:
            first = {"commit": "-", "date": "running", "score_pct": "-"}
        md.append(
            f"| {pkg} | {c['mutants']} | {c['killed']} | {c['timeout']} | "
            f"{c['equivalent']} | {c['survived']} | {c['no tests']} | {c['not checked']} | "
            f"{score(c):.1f} | {first['commit']} ({first['date'][:10]}) | {first['score_pct']} |"
        )
    md += [
        "",
        "## Per module",
        "",
        "| module | mutants | killed | timeout | equivalent | survived | no tests | not run "
        "| score % |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for mod in sorted(per_module):
        c = per_module[mod]
        md.append(
            f"| {mod} | {c['mutants']} | {c['killed']} | {c['timeout']} | "
            f"{c['equivalent']} | {c['survived']} | {c['no tests']} | {c['not checked']} | "
            f"{score(c):.1f} |"
        )
    md += [
        "",
        "## Runs and cost",
        "",
        "| package | mutated | mutants | wall s | jobs | mutants/min | date |",
        "| --- | --- | ---: | ---: | ---: | ---: | --- |",
    ]
    for pkg, mods, n, sec, jobs, date, _ in timings:
        rate = n / (sec / 60) if sec else float("nan")  # nan: still running
        md.append(f"| {pkg} | `{mods}` | {n} | {sec} | {jobs} | {rate:.1f} | {date} |")
    md += [
        "",
        "Wall time is the last `mutmut run` of the package; a rerun of survivors only "
        "(`.ci/mutation rerun PACKAGE`) is shorter than a full run.",
        "",
    ]
    md += [
        "## History",
        "",
        "| commit | date | package | mutants | killed | equivalent | score % |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for h in history:
        md.append(
            f"| {h['commit']} | {h['date']} | {h['package']} | {h['mutants']} | "
            f"{int(h['killed']) + int(h['timeout'])} | {h['equivalent']} | "
            f"{h['score_pct']} |"
        )
    md += [
        "",
        "## Unkilled mutants",
        "",
        "| module | mutant | status | mutated line | reason |",
        "| --- | --- | --- | --- | --- |",
    ]
    todo = 0
    for mod, short, status, kind, line, why in survivors:
        line = line.replace("|", "\\|")
        if why is None:
            todo += 1
            text = "TODO"
        else:
            text = ("equivalent: " if kind == "equivalent" else "test: ") + why
        md.append(f"| {mod} | `{short}` | {status} | `{line}` | {text.replace('|', '/')} |")
    if not survivors:
        md.append("| - | - | - | - | none |")
    md += [
        "",
        "## Functions no selected test reaches",
        "",
        "| module | function | mutants |",
        "| --- | --- | ---: |",
    ]
    for (mod, fn), n in sorted(untested.items()):
        md.append(f"| {mod} | `{fn}` | {n} |")
    if not untested:
        md.append("| - | - | none |")
    unused = [r for r in reasons if r.used == 0]
    if unused:
        md += [
            "",
            "## Reasons that matched no mutant",
            "",
            "Stale entries of `.ci/mutation-reasons/PACKAGE.toml` (the code they described "
            "changed):",
            "",
        ]
        md += [f"- {r.module} `{r.function}` `{r.line or r.pattern.pattern}`" for r in unused]
    report.write_text("\n".join(md) + "\n")
    print(
        f"wrote {report}: {len(per_module)} modules, {len(survivors)} unkilled, "
        f"{todo} without a reason; "
        + ", ".join(f"{p} {score(per_pkg[p]):.1f} %" for p in PACKAGES if p in per_pkg)
    )


if __name__ == "__main__":
    main()
