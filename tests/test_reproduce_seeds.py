"""`relaysim reproduce --only`: the seed selection, the wiring of seeds 002 and 001, and
the index's honesty about the seeds a run did not cover.

The heavy experiments are replaced in-process by stand-ins that write one CSV and one
figure into the directory they are given (their content is tested in
test_seed002_reproduction.py and test_seed001_reproduction.py); each test takes well
under a second.
"""

import json

import pandas as pd
import pytest

from relaysim.cli import main
from relaysim.experiments import index
from relaysim.experiments.reproduce import SEEDS, parse_seeds
from relaysim.experiments.seed001 import reproduce001
from relaysim.experiments.seed002 import reproduce002


@pytest.fixture
def fake_seeds(monkeypatch):
    """Stand-ins for run_seed002 / run_seed001; the list of their calls."""
    calls = []

    def fake(seed, table_prefix):
        def run(out_dir, quick=False, executor=None):
            calls.append((seed, out_dir, quick, executor))
            df = pd.DataFrame({"quantity": ["x"], "value": [float(len(calls))]})
            df.to_csv(out_dir / f"seed{seed}_headlines.csv", index=False)
            (out_dir / f"seed{seed}_fig.png").write_bytes(b"png")
            return {
                "tables": {f"{table_prefix}headlines": df},
                "figures": [f"seed{seed}_fig.png"],
                "readme": f"## Seed {seed}: stand-in\n\nrun {len(calls)}\n",
                "timings" if seed == "002" else "timings_s": {"total_s": 0.0},
            }

        return run

    monkeypatch.setattr(reproduce002, "run_seed002", fake("002", ""))
    monkeypatch.setattr(reproduce001, "run_seed001", fake("001", "seed001_"))
    return calls


def _errors(capsys):
    return [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("error:")]


def test_parse_seeds_takes_repeats_and_comma_lists_in_index_order():
    assert parse_seeds(None) == (SEEDS, [])
    assert parse_seeds(["001", "003,000"]) == (("003", "000", "001"), [])
    seeds, problems = parse_seeds(["003", "4,seed002"])
    assert seeds == ("003",) and len(problems) == 2
    assert problems[0].startswith("--only: '4' is not a seed; valid: 003, 000, 002, 001")


@pytest.mark.parametrize("bad", ["004", "3", "002,x", ""])
def test_a_bad_seed_is_exit_2_before_any_work(tmp_path, capsys, fake_seeds, bad):
    out = tmp_path / "paper"
    assert main(["reproduce", "--out", str(out), "--only", "002", "--only", bad, "--quiet"]) == 2
    lines = _errors(capsys)
    assert len(lines) == 1 and lines[0].startswith("error: --only: "), lines
    assert not out.exists() and fake_seeds == []


def test_only_002_and_001_run_the_experiments_into_the_out_dir(tmp_path, fake_seeds):
    out = tmp_path / "paper"
    assert main(["reproduce", "--out", str(out), "--only", "002,001", "--quiet"]) == 0
    assert [c[0] for c in fake_seeds] == ["002", "001"]
    for _, got_dir, quick, _ in fake_seeds:
        assert got_dir == out and quick is False
    assert hasattr(fake_seeds[0][3], "submit")  # seed 002 on a process pool
    readme = (out / "README.md").read_text()
    for seed in SEEDS:  # every seed has its section, covered or not
        assert readme.count(f"\n## Seed {seed}: ") == 1, seed
    assert "## Seed 002: stand-in\n\nrun 1" in readme and "## Seed 001: stand-in" in readme
    assert "This run covered seeds 002, 001." in readme
    assert readme.count("*Not covered by this index:*") == 2  # 003 and 000
    assert "`relaysim reproduce --only 003` makes this section" in readme
    rec = json.loads((out / index.RECORD).read_text())
    assert set(rec["seeds"]) == {"002", "001"}
    assert set(rec["seeds"]["002"]["files"]) == {"seed002_headlines.csv", "seed002_fig.png"}
    assert rec["seeds"]["001"]["command"][:2] == ["relaysim", "reproduce"]


def test_a_seed_not_run_keeps_its_section_only_while_its_files_are_unchanged(tmp_path, fake_seeds):
    out = tmp_path / "paper"
    assert main(["reproduce", "--out", str(out), "--only", "002,001", "--quiet"]) == 0
    assert main(["reproduce", "--out", str(out), "--only", "002", "--quiet"]) == 0
    readme = (out / "README.md").read_text()
    assert "## Seed 002: stand-in\n\nrun 3" in readme  # this run's
    assert "## Seed 001: stand-in\n\nrun 2" in readme  # kept, its files unchanged
    assert "*Seed 001 was not run by this run: its section below is kept" in readme
    assert "Kept: 001; not covered: 003, 000." in readme
    (out / "seed001_headlines.csv").write_text("quantity,value\nx,99\n")  # a changed file
    assert main(["reproduce", "--out", str(out), "--only", "002", "--quiet"]) == 0
    readme = (out / "README.md").read_text()
    assert "## Seed 001: stand-in" not in readme
    assert "missing or changed: `seed001_headlines.csv`" in readme
    assert set(json.loads((out / index.RECORD).read_text())["seeds"]) == {"002"}
    assert (out / "seed001_headlines.csv").read_text() == "quantity,value\nx,99\n"  # kept
    assert (out / "seed001_fig.png").exists()  # nothing deleted


def test_an_index_or_record_relaysim_did_not_write_is_not_replaced(tmp_path, capsys, fake_seeds):
    for name, text in (("README.md", "# my notes\n"), (index.RECORD, '{"mine": 1}\n')):
        out = tmp_path / name.replace(".", "_")
        out.mkdir()
        (out / name).write_text(text)
        assert main(["reproduce", "--out", str(out), "--only", "002", "--quiet"]) == 2
        (line,) = _errors(capsys)
        assert "not written by relaysim reproduce; not replacing it" in line
        assert (out / name).read_text() == text and sorted(p.name for p in out.iterdir()) == [name]
    assert fake_seeds == []


def test_bench_only_seeds_times_each_reproduction_alone(tmp_path, capsys, fake_seeds):
    """`relaysim bench --only seeds`: one `reproduce --only` per seed against its target,
    written beside (never over) benchmarks.md; a bad section is exit 2."""
    assert main(["bench", "--out", str(tmp_path), "--only", "seeds,nope", "--quiet"]) == 2
    (line,) = _errors(capsys)
    assert line.startswith("error: --only: 'nope' is not a section; valid: propagation")
    assert main(["bench", "--out", str(tmp_path), "--only", "seeds", "--quiet"]) == 0
    assert [c[0] for c in fake_seeds] == ["002", "001"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["benchmarks-seeds.md"]
    text = (tmp_path / "benchmarks-seeds.md").read_text()
    assert "Partial run: sections seeds only" in text
    assert "## Full seed 002 and seed 001 reproductions" in text
    rows = [ln for ln in text.splitlines() if ln.startswith("| seed 00")]
    assert [r.split("|")[1].strip() for r in rows] == ["seed 002", "seed 001"]
    assert "300" in rows[0] and "120" in rows[1]
