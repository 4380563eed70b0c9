"""What-if sweeps: spec parsing, grid order and ids, CSV journal, resume, executors."""

from __future__ import annotations

import csv
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import sweep_workers

from relaysim.scenario.sweep import (
    FIXED_COLUMNS,
    SweepError,
    SweepSpecError,
    grid_points,
    parse_vary,
    point_id,
    read_sweep_csv,
    run_sweep,
)

TESTS_DIR = Path(__file__).parent
VARY = ["x=0,1,2,3,4", "mode=a,b"]


def _points(samples=None, base_seed=None):
    return grid_points(parse_vary(VARY), samples=samples, base_seed=base_seed)


def _rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def reference_csv(tmp_path_factory):
    """The uninterrupted in-process sweep every other run must reproduce byte for byte."""
    path = tmp_path_factory.mktemp("ref") / "ref.csv"
    result = run_sweep(_points(2, 7), sweep_workers.figures, path, workers=0, progress=False)
    assert result.status == "partial"
    return path


# ----------------------------------------------------------------------- parsing


def test_parse_vary_values():
    vary = parse_vary(
        [
            "traffic.data_rate_kbps=10,20.5,1e3",
            "traffic.buffer_capacity_kbit=inf,100",
            "body.gravity=c20c22,point",
            'traffic.drop_policy="drop-tail",drop-head',
            "ranging.enabled=true,false",
            "orbiters.0.state_normalized=[0, 1.25, 0, 2.95, 0, 1.65],[0, 1.5, 0, 3, 0, 1.35]",
            "body.density_g_cm3=2:3:5",
        ]
    )
    assert vary["traffic.data_rate_kbps"] == [10, 20.5, 1000.0]
    assert type(vary["traffic.data_rate_kbps"][0]) is int
    assert vary["traffic.buffer_capacity_kbit"][0] == math.inf
    assert vary["body.gravity"] == ["c20c22", "point"]
    assert vary["traffic.drop_policy"] == ["drop-tail", "drop-head"]
    assert vary["ranging.enabled"] == [True, False]
    assert vary["orbiters.0.state_normalized"][1] == [0, 1.5, 0, 3, 0, 1.35]
    assert vary["body.density_g_cm3"] == pytest.approx([2.0, 2.25, 2.5, 2.75, 3.0], abs=1e-15)
    assert list(vary) == [
        "traffic.data_rate_kbps",
        "traffic.buffer_capacity_kbit",
        "body.gravity",
        "traffic.drop_policy",
        "ranging.enabled",
        "orbiters.0.state_normalized",
        "body.density_g_cm3",
    ]


@pytest.mark.parametrize(
    "specs, key, words",
    [
        (["traffic.alpha"], "traffic.alpha", "no '='"),
        (["traffic.alpha="], "traffic.alpha", "empty value list"),
        (["traffic.alpha=0.1,,0.2"], "traffic.alpha", "empty value"),
        (["traffic.alpha=0.1", "traffic.alpha=0.2"], "traffic.alpha", "twice"),
        (["traffic.alpha=0.1,0.2,0.1"], "traffic.alpha", "duplicate value 0.1"),
        (["traffic.alpha=1,1.0"], "traffic.alpha", "duplicate value"),
        (["traffic..alpha=1"], "traffic..alpha", "malformed"),
        (["body.density_g_cm3=1:2:0"], "body.density_g_cm3", "num >= 1"),
    ],
)
def test_parse_vary_errors_name_the_key(specs, key, words):
    with pytest.raises(SweepSpecError) as info:
        parse_vary(specs)
    assert info.value.key == key
    assert key in str(info.value) and words in str(info.value)
    assert isinstance(info.value, SweepError) and len(info.value.errors) == 1


# -------------------------------------------------------------------------- grid


def test_grid_order_and_ids():
    points = _points(samples=2, base_seed=7)
    assert len(points) == 5 * 2 * 2
    # first key outermost, seeds innermost
    assert [(p.overrides["x"], p.overrides["mode"], p.seed) for p in points[:5]] == [
        (0, "a", 7),
        (0, "a", 8),
        (0, "b", 7),
        (0, "b", 8),
        (1, "a", 7),
    ]
    assert [p.index for p in points] == list(range(20))
    ids = [p.point_id for p in points]
    assert len(set(ids)) == len(ids)
    assert ids == [p.point_id for p in _points(samples=2, base_seed=7)]
    # an id depends on the values, not on the order the keys were given in
    assert point_id({"x": 1, "mode": "a"}, 3) == point_id({"mode": "a", "x": 1}, 3)
    assert point_id({"x": 1}, 3) != point_id({"x": 1}, 4)
    assert point_id({"x": 1}, None) != point_id({"x": 2}, None)
    # frozen literal: ids must not change between releases, or resume breaks
    assert point_id({"x": 1, "mode": "a"}, None) == "538e607a5aeb"
    # no --samples: one point per combination, with the given seed (None: scenario's)
    assert [p.seed for p in _points()] == [None] * 10
    with pytest.raises(SweepSpecError, match="--samples"):
        grid_points({"x": [1]}, samples=0)


# ------------------------------------------------------------------------- runs


def test_sweep_records_failures_and_goes_on(reference_csv):
    rows = _rows(reference_csv)
    assert list(rows[0]) == [*FIXED_COLUMNS, "x", "mode", "y", "sqrt_x", "label", "only_b"]
    points = _points(2, 7)
    assert [r["point_id"] for r in rows] == [p.point_id for p in points]
    for p, r in zip(points, rows, strict=True):
        x = p.overrides["x"]
        if x == 3:
            assert r["status"] == "error" and r["y"] == ""
            assert r["error"].startswith("ValueError: x = 3.0 is not allowed | second")
        else:
            assert r["status"] == "ok" and r["error"] == ""
            assert float(r["y"]) == x * x + p.seed
            assert (r["only_b"] != "") == (p.overrides["mode"] == "b")
    df = read_sweep_csv(reference_csv)
    assert (df["status"] == "error").sum() == 4 and len(df) == 20


def test_process_pool_gives_the_same_csv(tmp_path, reference_csv):
    out = tmp_path / "pool.csv"
    res = run_sweep(_points(2, 7), sweep_workers.figures, out, workers=2, progress=False)
    assert (res.n_ok, res.n_error, res.n_run) == (16, 4, 20)
    assert out.read_bytes() == reference_csv.read_bytes()


def test_torn_last_row_is_rerun_and_resume_matches(tmp_path, reference_csv):
    """Simulated kill: the CSV ends after k rows, the last one cut mid-way."""
    lines = reference_csv.read_text().splitlines(keepends=True)
    partial = tmp_path / "partial.csv"
    # rows out of grid order, as a pool would finish them, then a row torn inside its
    # last field (x=0, mode b: only_b = 0.333...), which has the right field count
    assert lines[3].split(",")[5] == "b" and len(lines[3].split(",")[-1]) > 5
    partial.write_text(lines[0] + lines[5] + lines[2] + lines[9] + lines[3][:-5])
    res = run_sweep(
        _points(2, 7), sweep_workers.figures, partial, workers=0, resume=True, progress=False
    )
    assert res.n_skipped == 3 and res.n_run == 17
    assert partial.read_bytes() == reference_csv.read_bytes()


def test_killed_subprocess_then_resume(tmp_path, reference_csv):
    out = tmp_path / "killed.csv"
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]);"
        "import sweep_workers; from test_sweep import _points;"
        "from relaysim.scenario.sweep import run_sweep;"
        "run_sweep(_points(2, 7), sweep_workers.slow_figures, sys.argv[2], workers=2,"
        " progress=False)"
    )
    env = dict(os.environ, SWEEP_TEST_SLEEP_S="0.2")
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(TESTS_DIR), str(out)], env=env, start_new_session=True
    )
    try:
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and proc.poll() is None:
            if out.exists() and len(out.read_text().splitlines()) >= 1 + 4:
                break
            time.sleep(0.02)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # the subprocess and its pool workers
        proc.wait(timeout=10)
    n_done = len(_rows(out))
    assert 4 <= n_done < 20, "the sweep was not killed mid-way"
    res = run_sweep(
        _points(2, 7), sweep_workers.figures, out, workers=0, resume=True, progress=False
    )
    assert res.n_skipped == n_done and res.n_run == 20 - n_done
    assert out.read_bytes() == reference_csv.read_bytes()


def test_dask_local_cluster_gives_the_same_csv(tmp_path, reference_csv):
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "dask.csv"
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=None,
    ) as cluster:
        res = run_sweep(
            _points(2, 7),
            sweep_workers.figures,
            out,
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    assert (res.n_ok, res.n_error) == (16, 4)
    assert out.read_bytes() == reference_csv.read_bytes()


def test_validation_fails_before_any_work(tmp_path):
    out = tmp_path / "never.csv"

    def validate(overrides):
        return [f"mode: unknown value {overrides['mode']!r}"] if overrides["mode"] == "b" else []

    with pytest.raises(SweepError) as info:
        run_sweep(
            _points(2, 7),
            sweep_workers.figures,
            out,
            workers=0,
            validate_point=validate,
            progress=False,
        )
    assert info.value.errors == ["mode: unknown value 'b'"]  # reported once, not 10 times
    assert not out.exists()


def test_unpicklable_worker_fails_fast(tmp_path):
    out = tmp_path / "lambda.csv"
    with pytest.raises(SweepError, match="cannot be sent"):
        run_sweep(_points(), lambda o, s: {}, out, workers=2, progress=False)
    assert not out.exists()
    res = run_sweep(_points(), lambda o, s: {"one": 1}, out, workers=0, progress=False)
    assert res.status == "ok" and [r["one"] for r in _rows(out)] == ["1"] * 10


def test_resume_refuses_a_foreign_csv(tmp_path, reference_csv):
    out = tmp_path / "other.csv"
    out.write_bytes(reference_csv.read_bytes())
    other = grid_points(parse_vary(["x=10,11"]))
    with pytest.raises(SweepError, match="not points of this sweep"):
        run_sweep(other, sweep_workers.figures, out, workers=0, resume=True, progress=False)
    assert out.read_bytes() == reference_csv.read_bytes()


def test_bad_worker_results_and_dead_workers_are_recorded(tmp_path):
    out = tmp_path / "bad.csv"
    res = run_sweep(_points(), sweep_workers.not_a_dict, out, workers=0, progress=False)
    assert res.status == "partial" and res.n_error == 10
    assert "not a dict" in _rows(out)[0]["error"]

    out = tmp_path / "crash.csv"
    points = grid_points(parse_vary(["x=0,1,2"]))
    res = run_sweep(points, sweep_workers.crash, out, workers=1, progress=False)
    assert res.n_points == 3 and res.n_ok + res.n_error == 3
    crashed = [r for r in _rows(out) if r["x"] == "2"]
    assert crashed[0]["status"] == "error" and "worker process failed" in crashed[0]["error"]
    # errors are kept on resume unless asked to retry them
    res = run_sweep(points, sweep_workers.figures, out, workers=0, resume=True, progress=False)
    assert res.n_run == 0
    res = run_sweep(
        points,
        sweep_workers.figures,
        out,
        workers=0,
        resume=True,
        retry_errors=True,
        progress=False,
    )
    assert res.status == "ok" and res.n_ok == 3


def test_sweep_curves_average_over_seeds(reference_csv):
    from relaysim.output.sweep_plot import plot_sweep, sweep_curves

    df = read_sweep_csv(reference_csv)
    curves = sweep_curves(df, "x", "y", group_by="mode")
    assert list(curves) == ["mode=a", "mode=b"]
    c = curves["mode=a"]
    assert list(c["x"]) == [0.0, 1.0, 2.0, 4.0]  # x = 3 failed and is left out
    # seeds 7 and 8: mean x^2 + 7.5, sample std 1/sqrt(2)
    assert list(c["mean"]) == [x * x + 7.5 for x in c["x"]]
    assert c["std"].to_numpy() == pytest.approx(math.sqrt(0.5), abs=1e-12)
    import matplotlib

    matplotlib.use("Agg")
    ax = plot_sweep(df, "x", "y", group_by="mode")
    assert len(ax.lines) >= 2
    with pytest.raises(KeyError, match="nope"):
        sweep_curves(df, "nope", "y")
