"""output.format = "parquet" (issue 11): the same tables, columnar, for large runs."""

from pathlib import Path

import pandas as pd
import pytest

from relaysim.cli import main

ROOT = Path(__file__).resolve().parents[1]
GASPRA = ROOT / "scenarios" / "gaspra.toml"
SHORT = ["--set", "duration_orbits=3", "--set", "output.plots=false", "--quiet"]


def test_parquet_tables_equal_the_csv_ones(tmp_path):
    pytest.importorskip("pyarrow")
    csv_dir, pq_dir = tmp_path / "csv", tmp_path / "pq"
    assert main(["run", str(GASPRA), "--out", str(csv_dir), *SHORT]) == 0
    assert main(["run", str(GASPRA), "--out", str(pq_dir), *SHORT,
                 "--set", "output.format=parquet"]) == 0  # fmt: skip
    csvs = sorted(p.stem for p in csv_dir.glob("*.csv"))
    assert len(csvs) >= 8 and "buffer_timeseries" in csvs
    assert sorted(p.stem for p in pq_dir.glob("*.parquet")) == csvs
    assert not list(pq_dir.glob("*.csv"))
    for name in csvs:
        a = pd.read_csv(csv_dir / f"{name}.csv")
        b = pd.read_parquet(pq_dir / f"{name}.parquet")
        assert list(b.columns) == list(a.columns), name
        # the CSV writes every float exactly, so the numbers are the same bit for bit
        pd.testing.assert_frame_equal(b, a, check_dtype=False, check_exact=True)
    summary = (pq_dir / "summary.md").read_text()
    assert "## buffers.parquet" in summary and "## buffers.csv" not in summary


def test_parquet_without_pyarrow_is_a_clear_error(tmp_path, monkeypatch, capsys):
    import relaysim.scenario.load as load

    monkeypatch.setattr(load, "parquet_available", lambda: False)
    out = tmp_path / "out"
    rc = main(["run", str(GASPRA), "--out", str(out), *SHORT, "--set", "output.format=parquet"])
    err = capsys.readouterr().err
    assert rc == 2 and f"{GASPRA}: output.format: parquet needs pyarrow" in err, err
    assert not out.exists()
    rc = main(["run", str(GASPRA), "--out", str(out), *SHORT, "--set", "output.format=xlsx"])
    err = capsys.readouterr().err
    assert rc == 2 and "output.format" in err and "parquet" in err, err
