"""Every deliberately broken scenario exits 2 with a one-line message naming its key."""

import subprocess
import sys
from pathlib import Path

import pytest

from relaysim.cli import main

BAD = sorted((Path(__file__).parent / "bad_scenarios").glob("*.toml"))


def _expected(path: Path) -> str:
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: ")
    return first.removeprefix("# expect: ")


def test_enough_kinds_of_mistake():
    assert len(BAD) >= 15


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_scenario_exit_2_names_key_and_file(path, capsys, tmp_path):
    out = tmp_path / "out"
    rc = main(["run", str(path), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines, "no message"
    assert all(ln.startswith(f"error: {path}: ") for ln in lines), err
    assert _expected(path) in err
    assert "Traceback" not in err
    assert not out.exists(), "nothing may be written for bad input"


def test_validate_subprocess_has_no_traceback():
    path = next(p for p in BAD if p.stem == "latitude_95")
    proc = subprocess.run(
        [sys.executable, "-m", "relaysim", "validate", str(path)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "probes.0.lat_deg" in proc.stderr and "Traceback" not in proc.stderr


def test_bad_override_names_key(capsys):
    good = Path(__file__).parent.parent / "scenarios" / "gaspra.toml"
    rc = main(["validate", str(good), "--set", "traffic.alpha=-1", "--set", "relay.link_rate=3"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "traffic.alpha" in err and "relay.link_rate" in err and "link_rate_kbps" in err


def test_missing_file_is_bad_input(capsys):
    assert main(["validate", "no/such/file.toml"]) == 2
    assert "no/such/file.toml" in capsys.readouterr().err
