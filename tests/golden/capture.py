"""Capture the golden snapshot that tests/test_golden.py compares against (issue 10).

    python tests/golden/capture.py            # every bundled scenario and `reproduce`

Runs `relaysim run` on every ``scenarios/*.toml`` (without plots) and `relaysim reproduce`,
and keeps their summary tables under ``tests/golden/``: per scenario the orbit, visibility,
rates, buffers, network, bit-balance, sites and fix-summary CSVs, and every CSV of
`reproduce`. Raw per-sample files (ranges, fixes, contacts, buffer time series) are left
out: the summaries are computed from them, and the run's own tests check them.

Capture only from a commit whose results are right (the snapshot guards a restructure
against changing results; it is not a reference for correctness), and say in the commit
message why the snapshot changed. ``golden.json`` records the commit it came from.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent
TABLES = ("orbit", "visibility", "rates", "buffers", "network", "bit_balance", "sites",
          "fix_summary")  # fmt: skip


def relaysim(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "relaysim", *args, "--quiet"], check=True, cwd=ROOT)


def main() -> None:
    scenarios = sorted((ROOT / "scenarios").glob("*.toml"))
    with tempfile.TemporaryDirectory() as tmp:
        for path in scenarios:
            out = Path(tmp) / path.stem
            relaysim("run", str(path), "--out", str(out), "--set", "output.plots=false")
            dest = GOLDEN / "scenarios" / path.stem
            shutil.rmtree(dest, ignore_errors=True)
            dest.mkdir(parents=True)
            for name in TABLES:
                if (out / f"{name}.csv").exists():
                    shutil.copy2(out / f"{name}.csv", dest / f"{name}.csv")
        paper = Path(tmp) / "paper"
        relaysim("reproduce", "--out", str(paper), "--scenarios", str(ROOT / "scenarios"))
        dest = GOLDEN / "paper"
        shutil.rmtree(dest, ignore_errors=True)
        dest.mkdir()
        for csv in sorted(paper.rglob("*.csv")):
            target = dest / csv.relative_to(paper)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(csv, target)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()  # fmt: skip
    dirty = subprocess.run(["git", "status", "--porcelain", "--", "relaysim", "scenarios"],
                           cwd=ROOT, capture_output=True, text=True).stdout.strip()  # fmt: skip
    meta = {"commit": commit + ("-dirty" if dirty else ""),
            "scenarios": [p.stem for p in scenarios], "tables": list(TABLES)}  # fmt: skip
    (GOLDEN / "golden.json").write_text(json.dumps(meta, indent=2) + "\n")
    print(f"golden snapshot of {len(scenarios)} scenarios and reproduce at {meta['commit']}")


if __name__ == "__main__":
    main()
