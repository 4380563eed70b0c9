"""Every deliberately broken scenario exits 2 with a one-line message naming its key."""

import subprocess
import sys
from pathlib import Path

import pytest

from relaysim.cli import main

BAD = sorted((Path(__file__).parent / "bad_scenarios").glob("*.toml"))


def _expected(path: Path) -> str:
    first = path.read_bytes().split(b"\n", 1)[0].decode("utf-8")  # some files are not UTF-8
    assert first.startswith("# expect: ")
    return first.removeprefix("# expect: ")


def test_enough_kinds_of_mistake():
    assert len(BAD) >= 60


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


def test_default_name_from_a_hidden_file_names_the_key(tmp_path, capsys):
    """The file stem is the default name, and obeys the same rule (no hidden directory)."""
    src = next(p for p in BAD if p.stem == "too_few_anchors").read_text()
    path = tmp_path / ".hidden.toml"
    path.write_text(src.replace('name = "bad"\n', "").replace("min_anchors = 2", "min_anchors = 3"))
    rc = main(["validate", str(path), "--set", "ranging.orbiter_fixes=false"])
    err = capsys.readouterr().err
    assert rc == 2
    assert f"{path}: name: the default name from the file name, '.hidden', starts with a dot" in err
    assert "set name = " in err


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"", "the file is empty"),
        (b"  \n\n\t\n", "the file is empty"),
        (b"# only a comment\n", "the file has no keys"),
        ('name = "x"\n'.encode("utf-16"), "not UTF-8 (byte 0xff at offset 0)"),
    ],
    ids=["empty", "blank", "comments", "utf16"],
)
def test_unreadable_files_are_bad_input(content, expected, tmp_path, capsys):
    """(A directory was already a clean "cannot read the scenario file".)"""
    path = tmp_path / "s.toml"
    path.write_bytes(content)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: {expected}"), err


def test_non_utf8_subprocess_has_no_traceback():
    path = next(p for p in BAD if p.stem == "not_utf8_comment")
    proc = subprocess.run(
        [sys.executable, "-m", "relaysim", "validate", str(path)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert f"{path}: not UTF-8 (byte 0xff at offset" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_deeply_nested_override_is_bad_input(capsys):
    good = Path(__file__).parent.parent / "scenarios" / "gaspra.toml"
    rc = main(["validate", str(good), "--set", "traffic.alpha=" + "[" * 3000 + "]" * 3000])
    err = capsys.readouterr().err
    assert rc == 2 and "nested too deeply" in err and "Traceback" not in err
