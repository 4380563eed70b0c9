"""Output safety (issue 9): a run never deletes what it did not write, replaces its own
output atomically, cleans up after killed runs, and refuses a bad ``--out`` before any
computation (exit 2, naming ``--out``); a write failure after the work loses nothing."""

import dataclasses
import errno
import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import relaysim.runner.run as run_mod
from relaysim.cli import main
from relaysim.runner.outdir import OutputDirError
from relaysim.runner.result import RunResult, RunState
from relaysim.runner.run import write_result
from relaysim.scenario.load import load_scenario_path

ROOT = Path(__file__).resolve().parents[1]
GASPRA = ROOT / "scenarios" / "gaspra.toml"


def _result(value: float, sc=None) -> RunResult:
    """A small in-memory result (no simulation): one table whose value tells runs apart."""
    sc = sc or load_scenario_path(str(GASPRA))
    return RunState(sc, {}, [], tables={"orbit": pd.DataFrame({"value": [value]})}).freeze()


def _value(out: Path) -> float:
    return float(pd.read_csv(out / "orbit.csv")["value"].item())


def _snapshot(root: Path) -> dict[str, bytes | None]:
    """Every path under root -> its bytes (None for a directory)."""
    return {
        str(p.relative_to(root)): (None if p.is_dir() else p.read_bytes())
        for p in sorted(root.rglob("*"))
    }


def _user_dir(path: Path, manifest: dict | None) -> Path:
    """A directory that looks like a run plus a user's own files."""
    path.mkdir(parents=True)
    (path / "orbit.csv").write_text("value\n1.0\n")
    if manifest is not None:
        (path / "run.json").write_text(json.dumps(manifest))
    (path / "thesis.tex").write_text("\\chapter{Results}\n")
    (path / "sub").mkdir()
    (path / "sub" / "data.bin").write_bytes(os.urandom(64))
    return path


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def _fake_run(monkeypatch, value: float = 1.0):
    monkeypatch.setattr(run_mod, "run_scenario", lambda sc, *a, **k: _result(value, sc))


def _no_run(monkeypatch):
    def refuse(*_a, **_k):
        raise AssertionError("the simulation started before --out was checked")

    monkeypatch.setattr(run_mod, "run_scenario", refuse)


# --- a scenario name is a name, not a path --------------------------------------------


@pytest.mark.parametrize("name", ["../../escaped", "sub/dir", "..", ".hidden", "ABSOLUTE"])
def test_scenario_name_cannot_escape_reports(tmp_path, monkeypatch, capsys, name):
    work = tmp_path / "a" / "b" / "work"
    work.mkdir(parents=True)
    if name == "ABSOLUTE":
        name = str(tmp_path / "absolute-target")
    text = GASPRA.read_text().replace('name = "gaspra"', f"name = {json.dumps(name)}")
    assert json.dumps(name) in text
    (work / "s.toml").write_text(text)
    before = _snapshot(tmp_path)
    monkeypatch.chdir(work)
    _fake_run(monkeypatch)
    rc = main(["run", "s.toml", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and "name" in err and "Traceback" not in err, err
    assert _snapshot(tmp_path) == before  # nothing written anywhere


def test_default_dir_refuses_path_like_names():
    from relaysim.runner.outdir import default_out_dir

    assert default_out_dir("gaspra") == Path("reports") / "gaspra"
    for bad in ("../x", "a/b", "a\\b", "..", ".", ".x", "", "/abs"):
        with pytest.raises(OutputDirError, match="name"):
            default_out_dir(bad)


# --- replace only a relaysim output, never a user's files -----------------------------

LEGACY = {"scenario": "gaspra", "source": "scenarios/gaspra.toml", "files": ["orbit.csv"]}
MARKED = {"relaysim_output": 1, "files": ["orbit.csv", "summary.md"]}


@pytest.mark.parametrize(
    "manifest, lists_foreign",
    [
        (LEGACY, True),
        (MARKED, True),
        ({"files": ["orbit.csv", "thesis.tex", "sub"]}, False),  # not relaysim's run.json
        (None, False),
    ],
    ids=["legacy-run-json", "marked-run-json", "foreign-run-json", "no-run-json"],
)
def test_write_result_never_deletes_foreign_files(tmp_path, manifest, lists_foreign):
    _user_dir(tmp_path / "victim", manifest)
    before = _snapshot(tmp_path)
    hostile = tmp_path / "reports" / ".." / "victim"  # a name used as a path
    with pytest.raises(OutputDirError) as exc:
        write_result(_result(2.0), hostile)
    msg = str(exc.value)
    assert "victim" in msg and "not replacing it" in msg
    if lists_foreign:  # says what is foreign
        assert "thesis.tex" in msg and "sub/" in msg
    assert _snapshot(tmp_path) == before


def _relaysim_output(path: Path, extra_files=()) -> Path:
    """A directory that is exactly a relaysim output (manifest lists everything)."""
    path.mkdir(parents=True, exist_ok=True)
    (path / "orbit.csv").write_text("value\n1.0\n")
    for f in extra_files:
        (path / f).write_text("x = 1\n")
    files = ["orbit.csv", *extra_files]
    (path / "run.json").write_text(json.dumps({"relaysim_output": 1, "files": files}))
    return path


def test_home_cwd_and_the_scenario_directory_are_never_replaced(tmp_path, monkeypatch):
    home = _relaysim_output(tmp_path / "home")
    monkeypatch.setenv("HOME", str(home))
    cwd = _relaysim_output(tmp_path / "cwd")
    monkeypatch.chdir(cwd)
    holder = _relaysim_output(tmp_path / "holder", ["s.toml"])  # the scenario lives here
    sc = load_scenario_path(str(GASPRA))
    sc_here = dataclasses.replace(sc, source=str(holder / "s.toml"))
    before = _snapshot(tmp_path)
    for out, res in ((home, _result(2.0)), (cwd, _result(2.0)), (holder, _result(2.0, sc_here))):
        with pytest.raises(OutputDirError):
            write_result(res, out)
    with pytest.raises(OutputDirError):
        write_result(_result(2.0), Path("."))
    assert _snapshot(tmp_path) == before


# --- atomic replacement: a failure or a kill at any step keeps a complete result ---------


def _replace_failing_from(monkeypatch, call: int, exc: BaseException):
    real = os.replace
    calls = []

    def replace(src, dst):
        calls.append((src, dst))
        if len(calls) >= call:
            raise exc
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    return calls


def test_second_rename_failing_keeps_the_old_result(tmp_path, monkeypatch):
    out = tmp_path / "r"
    write_result(_result(1.0), out)
    real = os.replace
    calls = []

    def replace(src, dst):  # fails once, on the second call (new -> out)
        calls.append((src, dst))
        if len(calls) == 2:
            raise OSError(errno.EIO, "Input/output error")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OutputDirError, match="Input/output error"):
        write_result(_result(2.0), out)
    assert _value(out) == 1.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


class Killed(BaseException):
    """Stands for SIGKILL: nothing after it runs (every later rename fails too)."""


def test_kill_between_renames_is_recovered_by_the_next_write(tmp_path, monkeypatch):
    out = tmp_path / "r"
    write_result(_result(1.0), out)
    _replace_failing_from(monkeypatch, 2, Killed())
    with pytest.raises(Killed):
        write_result(_result(2.0), out)
    monkeypatch.undo()
    # the old result is complete, renamed aside; the new one never got in
    aside = [p for p in tmp_path.iterdir() if p.name.startswith(".r.old-")]
    assert len(aside) == 1 and not out.exists()
    assert _value(aside[0]) == 1.0 and (aside[0] / "run.json").exists()
    # as left by a process that died: put its pid in the name
    dead = aside[0].with_name(f".r.old-{_dead_pid()}-deadbeef")
    aside[0].rename(dead)
    from relaysim.runner.staging import clean_stale

    clean_stale(tmp_path)
    assert _value(out) == 1.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_stale_staging_of_dead_processes_is_removed(tmp_path):
    dead = _dead_pid()
    stale = tmp_path / f".r.partial-{dead}-a1b2c3d4"
    stale.mkdir()
    (stale / "orbit.csv").write_text("half")
    alive = tmp_path / f".r.partial-{os.getppid()}-a1b2c3d4"  # a live writer's: kept
    alive.mkdir()
    keep = [tmp_path / ".r.partial-notes", tmp_path / f"r.partial-{dead}-x", alive]
    for k in keep[:2]:
        k.mkdir()
    write_result(_result(1.0), tmp_path / "r")
    assert not stale.exists()
    assert all(k.exists() for k in keep)
    write_result(_result(2.0), tmp_path / "r")  # our own output is replaced, nothing left
    assert _value(tmp_path / "r") == 2.0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["r", *(k.name for k in keep)])


# --- a bad --out is refused before any computation ---------------------------------------


def _bad_out(kind: str, tmp_path: Path, monkeypatch) -> str:
    if kind == "file":
        (tmp_path / "f.txt").write_text("mine")
        return str(tmp_path / "f.txt")
    if kind == "file-in-chain":
        (tmp_path / "f.txt").write_text("mine")
        return str(tmp_path / "f.txt" / "sub")
    if kind == "proc":
        return "/proc/relaysim-test-out"
    if kind == "sys":
        return "/sys/relaysim-test-out"
    if kind == "foreign-files":
        return str(_user_dir(tmp_path / "mine", LEGACY))
    if kind == "cwd":
        monkeypatch.chdir(_relaysim_output(tmp_path / "cwd"))
        return "."
    if kind == "scenario-dir":
        return str(tmp_path / "scen")
    raise AssertionError(kind)


@pytest.mark.parametrize(
    "kind", ["file", "file-in-chain", "proc", "sys", "foreign-files", "cwd", "scenario-dir"]
)
def test_bad_out_exits_2_before_any_propagation(kind, tmp_path, monkeypatch, capsys):
    scen = _relaysim_output(tmp_path / "scen", ["s.toml"]) / "s.toml"
    scen.write_text(GASPRA.read_text())
    out = _bad_out(kind, tmp_path, monkeypatch)
    before = _snapshot(tmp_path)
    _no_run(monkeypatch)
    rc = main(["run", str(scen), "--out", out, "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith("error: --out: ") and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1
    assert _snapshot(tmp_path) == before


# --- a write failure after the work: clear error, nothing lost, nothing left -------------


@pytest.mark.parametrize(
    "err", [(errno.ENOSPC, "No space left on device"), (errno.EACCES, "Permission denied")]
)
def test_write_failure_after_the_work_keeps_the_old_output(err, tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    _fake_run(monkeypatch, 1.0)
    assert main(["run", str(GASPRA), "--out", str(out), "--quiet"]) == 0
    before = _snapshot(tmp_path)
    _fake_run(monkeypatch, 2.0)

    def full(df, path):
        raise OSError(err[0], err[1], str(path))

    monkeypatch.setitem(run_mod.TABLE_FORMATS, "csv", (".csv", full))
    rc = main(["run", str(GASPRA), "--out", str(out), "--quiet"])
    msg = capsys.readouterr().err
    assert rc != 0
    assert msg.startswith(f"error: --out: {out}") and err[1] in msg and "orbit.csv" in msg
    assert "Traceback" not in msg
    assert _snapshot(tmp_path) == before  # old output intact, staging removed
