"""Precision and provenance (issue 9): CSV floats read back bit for bit; run.json says how
a result was made (version, scenario file and hash, overrides, seed, command, time, files);
a run with overrides gets its own default directory; progress only on a terminal."""

import csv
import hashlib
import importlib.metadata as md
import io
import json
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
import pandas as pd

import relaysim.runner.run as run_mod
from relaysim.cli import main
from relaysim.output.tables import write_csv
from relaysim.runner.result import RunState
from relaysim.runner.run import run_scenario, write_result
from relaysim.scenario.load import load_scenario_path

ROOT = Path(__file__).resolve().parents[1]
GASPRA = ROOT / "scenarios" / "gaspra.toml"


def _fake_run(monkeypatch):
    def fake(sc, *a, **k):
        return RunState(sc, {}, [], tables={"orbit": pd.DataFrame({"seed": [sc.seed]})}).freeze()

    monkeypatch.setattr(run_mod, "run_scenario", fake)


# --- precision ------------------------------------------------------------------------


def test_csv_floats_round_trip_exactly(tmp_path):
    rng = np.random.default_rng(9)
    x = rng.standard_normal(2000) * 10.0 ** rng.integers(-30, 30, 2000)
    x[:4] = [0.1 + 0.2, 1e4 + 1e-12, np.nextafter(1.0, 2.0), 5e-324]
    write_csv(pd.DataFrame({"x": x, "t_s": 86400.0 * 30 + x}), tmp_path / "t.csv")
    with open(tmp_path / "t.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["x"]) for r in rows] == list(x)  # bit for bit, by Python's float()
    assert [float(r["t_s"]) for r in rows] == list(86400.0 * 30 + x)


def test_ranging_light_time_survives_ranges_csv(tmp_path):
    """t_rx_s - t_tx_s read back from ranges.csv equals the in-memory one to < 1 ns
    (the two-way light time at Eros is ~100 us; 10 significant digits of t ~ 1e4 s kept
    only ~1 us of it)."""
    sc = load_scenario_path(str(ROOT / "scenarios" / "ranging-orbiter.toml"), ["duration_orbits=1"])
    res = run_scenario(sc, plots=False)
    mem = res.tables["ranges"]
    assert len(mem) > 100
    write_result(res, tmp_path / "out")
    back = pd.read_csv(tmp_path / "out" / "ranges.csv")
    assert len(back) == len(mem)
    dt_mem = (mem.t_rx_s - mem.t_tx_s).to_numpy()
    dt_csv = (back.t_rx_s - back.t_tx_s).to_numpy()
    assert np.max(np.abs(dt_csv - dt_mem)) < 1e-9  # s
    assert 50e-6 < np.median(dt_mem) < 1e-3  # the quantity is a light time, not noise


# --- provenance -------------------------------------------------------------------------


def test_run_json_records_overrides_seed_and_source(tmp_path, monkeypatch, capsys):
    scen = tmp_path / "g.toml"
    scen.write_bytes(GASPRA.read_bytes())
    monkeypatch.chdir(tmp_path)
    _fake_run(monkeypatch)
    argv = ["run", "g.toml", "--set", "traffic.alpha=0.2", "--seed", "5"]
    t0 = datetime.now(UTC) - timedelta(seconds=2)
    assert main(argv) == 0
    dirs = [p for p in (tmp_path / "reports").iterdir() if not p.name.startswith(".")]
    assert len(dirs) == 1 and dirs[0].name.startswith("gaspra-") and len(dirs[0].name) == 15
    out = dirs[0]
    assert str(Path("reports") / out.name) in capsys.readouterr().out  # the dir is printed
    run = json.loads((out / "run.json").read_text())
    assert run["relaysim_output"] == 1
    assert run["relaysim_version"] == md.version("relaysim")
    assert run["source"] == "g.toml"
    assert run["source_sha256"] == hashlib.sha256(scen.read_bytes()).hexdigest()
    assert run["overrides"] == ["traffic.alpha=0.2", "seed=5"]
    assert run["seed"] == 5 and pd.read_csv(out / "orbit.csv").seed.item() == 5
    assert run["command"][1:] == argv
    assert t0 <= datetime.fromisoformat(run["utc"]) <= datetime.now(UTC)
    assert run["files"] == sorted(p.name for p in out.iterdir() if p.name != "run.json")
    summary = (out / "summary.md").read_text()
    assert "traffic.alpha=0.2" in summary and "seed=5" in summary


def test_overrides_get_their_own_default_directory(tmp_path, monkeypatch, capsys):
    (tmp_path / "g.toml").write_bytes(GASPRA.read_bytes())
    monkeypatch.chdir(tmp_path)
    _fake_run(monkeypatch)
    assert main(["run", "g.toml", "--quiet"]) == 0
    plain = tmp_path / "reports" / "gaspra"
    plain_files = {p.name: p.read_bytes() for p in plain.iterdir()}
    assert json.loads((plain / "run.json").read_text())["overrides"] == []

    def run_with(*extra):
        assert main(["run", "g.toml", *extra]) == 0
        line = capsys.readouterr().out.splitlines()[0]
        return Path(line.split()[1].rstrip("/"))

    a = run_with("--set", "traffic.alpha=0.2")
    b = run_with("--seed", "3")
    again = run_with("--set", "traffic.alpha=0.2")
    assert len({a, b, Path("reports/gaspra")}) == 3 and again == a
    assert {p.name: p.read_bytes() for p in plain.iterdir()} == plain_files  # untouched
    assert json.loads((tmp_path / b / "run.json").read_text())["seed"] == 3


# --- progress ---------------------------------------------------------------------------


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_on_a_terminal_only(tmp_path, monkeypatch, capsys):
    args = ["run", str(GASPRA), "--set", "duration_orbits=0.5", "--set", "relay.matrix=false"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert capsys.readouterr().err == ""  # not a terminal (tests, CI): no progress output
    tty = _Tty()
    monkeypatch.setattr("sys.stderr", tty)
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    text = tty.getvalue()
    assert "propagate relay" in text and "network" in text  # one step per orbiter and stage
    tty2 = _Tty()
    monkeypatch.setattr("sys.stderr", tty2)
    assert main([*args, "--out", str(tmp_path / "c"), "--quiet"]) == 0
    assert tty2.getvalue() == ""  # --quiet: none either
