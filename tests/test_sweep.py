"""What-if sweeps: spec parsing, grid order and ids, CSV journal, resume, executors."""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import sweep_workers

from relaysim.batch.sweep import (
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
        (["seed=1,2"], "seed", "--samples"),  # would be a second "seed" column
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
    with pytest.raises(SweepError, match="^--samples: must be >= 1"):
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
        "from relaysim.batch.sweep import run_sweep;"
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


# ------------------------------------------------- headline figures (issue 9, item 5)

ROOT = TESTS_DIR.parent
GASPRA = ROOT / "scenarios" / "gaspra.toml"
DATA_RATE_BPS, SEND_RATE_BPS = 20e3, 100e3  # gaspra's data rate; a fixed send rate


def _buffer_reference(windows, g_bps, s_bps, cap_bits, t_end_s):
    """One probe's fluid buffer from its contact windows, by hand: it fills at g outside
    contacts (drop-tail above cap) and drains at s - g inside them while it holds data.
    Returns (sent, final, dropped) [bit]."""
    level = sent = dropped = t = 0.0
    for a, b in [*np.asarray(windows).reshape(-1, 2), (t_end_s, t_end_s)]:
        x = level + g_bps * (a - t)
        dropped += max(0.0, x - cap_bits)
        level = min(x, cap_bits)
        drain_s = level / (s_bps - g_bps)
        if drain_s >= b - a:
            sent, level = sent + s_bps * (b - a), level - (s_bps - g_bps) * (b - a)
        else:
            sent, level = sent + s_bps * drain_s + g_bps * (b - a - drain_s), 0.0
        t = b
    return sent, level, dropped


def _run(sets):
    from relaysim.runner.run import run_scenario
    from relaysim.scenario.load import load_scenario_path

    return run_scenario(load_scenario_path(str(GASPRA), sets), plots=False)


@pytest.mark.parametrize("cap_kbit", ["inf", "1e5"])
def test_headline_bits_match_a_count_by_hand(cap_kbit):
    """Everything a probe sends reaches Earth (the orbiter's 1 Mbit/s downlink outruns six
    100 kbit/s uplinks), so delivered to Earth = sum over probes of the bits sent, counted
    from the contact windows alone; never the old 3x (probe + orbiter + Earth rows)."""
    from relaysim.runner.headline import HEADLINE_COLUMNS, headline

    sets = ["duration_orbits=3", "traffic.send_rate_kbps=100", "relay.matrix=false",
            f"traffic.buffer_capacity_kbit={cap_kbit}"]  # fmt: skip
    result = _run(sets)
    h = headline(result)
    assert list(h) == list(HEADLINE_COLUMNS)
    t_end_s = result.scenario.duration_s
    assert result.trajectories["relay"].t_end_s == t_end_s  # the orbit ran to the end
    ref = np.zeros(3)
    for w in result.windows.values():
        ref += _buffer_reference(w, DATA_RATE_BPS, SEND_RATE_BPS, float(cap_kbit) * 1e3, t_end_s)
    sent, final, dropped = ref
    n_probes = len(result.sites)
    assert h["generated_bits"] == pytest.approx(n_probes * DATA_RATE_BPS * t_end_s, abs=1.0)
    # in flight: at most every uplink full over its light time (ranges < 100 km)
    assert 0.0 <= h["in_flight_bits"] <= n_probes * SEND_RATE_BPS * 100e3 / 299792458.0
    assert h["delivered_to_earth_bits"] + h["in_flight_bits"] == pytest.approx(sent, abs=1.0)
    assert h["held_bits"] == pytest.approx(final, abs=1.0)
    assert h["dropped_bits"] == pytest.approx(dropped, abs=1.0)
    assert (dropped > 1e8) == (cap_kbit != "inf")  # the finite buffer does overflow
    assert h["delivered_to_earth_bits"] <= h["generated_bits"]
    assert h["delivered_end_to_end_bits"] == h["delivered_to_earth_bits"]  # all go to Earth


def test_headline_balance_closes_with_drops_at_probes_and_orbiter():
    """Finite probe buffers and a 50 kbit/s Earth link behind a small orbiter store: bits
    drop at both hops, each once, so generated = delivered + held + in flight + dropped."""
    from relaysim.runner.headline import headline

    earth_bps = 50e3
    sets = ["duration_orbits=3", "relay.matrix=false", "traffic.buffer_capacity_kbit=1e5",
            "earth.link_rate_kbps=50", "earth.orbiter_buffer_capacity_kbit=1e4"]  # fmt: skip
    result = _run(sets)
    h = headline(result)
    buf = result.tables["buffers"].set_index("node")
    assert buf.loc["relay", "dropped_bits"] > 1e8 and buf.loc["p1", "dropped_bits"] > 1e8
    accounted = (
        h["delivered_end_to_end_bits"] + h["held_bits"] + h["in_flight_bits"] + h["dropped_bits"]
    )
    assert accounted == pytest.approx(h["generated_bits"], abs=1.0)
    assert h["delivered_to_earth_bits"] <= earth_bps * result.scenario.duration_s
    assert h["orbiters_peak_buffer_max_bits"] == pytest.approx(1e7, rel=1e-9)
    assert h["probes_peak_buffer_max_bits"] == pytest.approx(1e8, rel=1e-9)


# ----------------------------------------- resume refuses other settings (item 5)

SMALL = ["--set", "duration_orbits=1", "--set", "relay.matrix=false"]
MASKS = ["--vary", "visibility.elevation_mask_deg=0,10"]


def _cli(args):
    from relaysim.cli import main

    return main(["sweep", "--workers", "0", "--quiet", *args])  # a later option wins


@pytest.fixture(scope="module")
def base_sweep(tmp_path_factory):
    """A finished two-point sweep of a copy of gaspra.toml (so a test may edit it)."""
    root = tmp_path_factory.mktemp("base")
    scen = root / "gaspra.toml"
    shutil.copyfile(GASPRA, scen)
    assert _cli([str(scen), *MASKS, *SMALL, "--out", str(root / "s")]) == 0
    return scen, root / "s"


def _copy_sweep(base_sweep, tmp_path):
    scen, out = base_sweep
    shutil.copyfile(scen, tmp_path / "gaspra.toml")
    shutil.copytree(out, tmp_path / "s")
    return tmp_path / "gaspra.toml", tmp_path / "s"


def _files(out):
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}


def _error_lines(capsys):
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert lines and all(line.startswith("error: ") for line in lines), err
    return lines


def test_the_sidecar_records_the_settings_and_a_matching_resume_goes_on(base_sweep, tmp_path):
    scen, out = _copy_sweep(base_sweep, tmp_path)
    side = json.loads((out / "sweep.json").read_text())
    assert side["fingerprint"] == {
        "scenario_sha256": hashlib.sha256(scen.read_bytes()).hexdigest(),
        "sets": ["duration_orbits=1", "relay.matrix=false"],
        "seed": None,
        "samples": None,
        "vary_keys": ["visibility.elevation_mask_deg"],
    }
    before = _files(out)
    assert _cli([str(scen), *MASKS, *SMALL, "--out", str(out), "--resume"]) == 0
    assert _files(out) == before  # nothing ran again, nothing changed
    # more values of the same key: the old rows are kept, one new point runs
    wider = ["--vary", "visibility.elevation_mask_deg=0,10,20"]
    assert _cli([str(scen), *wider, *SMALL, "--out", str(out), "--resume"]) == 0
    rows = _rows(out / "sweep.csv")
    old = before["sweep.csv"].decode().splitlines()
    assert [r["visibility.elevation_mask_deg"] for r in rows] == ["0", "10", "20"]
    assert (out / "sweep.csv").read_text().splitlines()[:3] == old


@pytest.mark.parametrize(
    "change, label",
    [
        (["--set", "traffic.alpha=0.2"], "--set"),
        (["--seed", "5"], "--seed"),
        (["--samples", "2"], "--samples"),
        (["--vary", "traffic.alpha=0.1"], "--vary keys"),
        ("scenario", "scenario file"),
    ],
)
def test_resume_with_other_settings_is_refused(base_sweep, tmp_path, capsys, change, label):
    scen, out = _copy_sweep(base_sweep, tmp_path)
    before = _files(out)
    if change == "scenario":  # one byte more: a comment, same physics, another file
        scen.write_bytes(scen.read_bytes() + b"#\n")
        change = []
    rc = _cli([str(scen), *MASKS, *SMALL, *change, "--out", str(out), "--resume"])
    assert rc == 2
    lines = _error_lines(capsys)
    assert len(lines) == 1 and label in lines[0] and "differs" in lines[0], lines
    assert "sweep.json" in lines[0] and "--out" in lines[0] and "--resume" in lines[0]
    assert _files(out) == before


def test_resume_of_a_journal_without_sidecar_is_refused(base_sweep, tmp_path, capsys):
    scen, out = _copy_sweep(base_sweep, tmp_path)
    (out / "sweep.json").unlink()
    before = _files(out)
    assert _cli([str(scen), *MASKS, *SMALL, "--out", str(out), "--resume"]) == 2
    (line,) = _error_lines(capsys)
    assert "no settings record" in line and "--resume" in line
    assert _files(out) == before


def test_the_sidecar_is_written_before_the_first_row(tmp_path):
    from relaysim.batch.sidecar import sweep_fingerprint

    out = tmp_path / "sweep.csv"
    seen = []

    def worker(overrides, seed):
        seen.append(((tmp_path / "sweep.json").exists(), len(_rows(out))))
        return sweep_workers.figures(overrides, seed)

    fp = sweep_fingerprint(b"x", ["a=1"], None, None, ["x", "mode"])
    res = run_sweep(_points(), worker, out, workers=0, progress=False, fingerprint=fp)
    assert res.n_run == 10 and seen[0] == (True, 0)
    fp2 = sweep_fingerprint(b"x", ["a=2"], None, None, ["x", "mode"])
    with pytest.raises(SweepError, match="--set differs"):
        run_sweep(_points(), worker, out, workers=0, resume=True, progress=False, fingerprint=fp2)


# ------------------------------------------------ early, clean errors (item 4)


def _free_port():
    """A loopback port nothing listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(
    "extra, option",
    [
        (["--workers", "-1"], "--workers"),
        (["--workers", "-7"], "--workers"),
        (["--samples", "0"], "--samples"),
        (["--samples", "-2"], "--samples"),
        (["--plot", "nosuchcol"], "--plot"),
        (["--plot", "orbiters_status"], "--plot"),  # a text column: nothing to plot
        (["--scheduler", "tcp://127.0.0.1:{port}"], "--scheduler"),
        (["--scheduler", "tcp://127.0.0.1:notaport"], "--scheduler"),
        (["--scheduler", "http://127.0.0.1:8786"], "--scheduler"),
        (["--out", "{file}"], "--out"),
        (["--out", "{file}/sub"], "--out"),
    ],
)
def test_bad_sweep_options_exit_2_before_any_point(tmp_path, capsys, extra, option):
    a_file = tmp_path / "a_file"
    a_file.write_text("mine\n")
    extra = [e.format(port=_free_port(), file=a_file) for e in extra]
    out = tmp_path / "s"
    args = [str(GASPRA), *MASKS, *SMALL, "--out", str(out), *extra]
    t0 = time.perf_counter()
    rc = _cli(args)
    elapsed_s = time.perf_counter() - t0
    assert rc == 2
    lines = _error_lines(capsys)
    assert lines[0].startswith(f"error: {option}"), lines
    assert not out.exists() and a_file.read_text() == "mine\n"
    assert not list(tmp_path.glob("**/sweep.csv"))
    assert elapsed_s < 20.0  # a refused scheduler is not waited for


def test_reproduce_refuses_a_bad_worker_count(tmp_path, capsys):
    from relaysim.cli import main

    for n in ("-1", "0"):
        out = tmp_path / f"paper{n}"
        assert main(["reproduce", "--out", str(out), "--workers", n, "--quiet"]) == 2
        (line,) = _error_lines(capsys)
        assert line.startswith("error: --workers: must be >= 1")
        assert not out.exists()


@pytest.mark.parametrize(
    "address, normal",
    [
        ("127.0.0.1:8786", "tcp://127.0.0.1:8786"),
        ("tcp://sched.example:9000", "tcp://sched.example:9000"),
        ("tls://sched.example", "tls://sched.example:8786"),
        ("tcp://[::1]:8786", "tcp://[::1]:8786"),
        ("", None),
        ("tcp://", None),
        ("tcp://h:99999", None),
        ("udp://h:1", None),
        ("tcp://h:1/path", None),
    ],
)
def test_scheduler_addresses(address, normal):
    from relaysim.batch.sweep import scheduler_address

    if normal is None:
        with pytest.raises(SweepError, match="^--scheduler: cannot parse"):
            scheduler_address(address)
    else:
        assert scheduler_address(address) == normal


def test_run_sweep_refuses_a_negative_worker_count(tmp_path):
    out = tmp_path / "never.csv"
    with pytest.raises(SweepError, match="--workers"):
        run_sweep(_points(), sweep_workers.figures, out, workers=-1, progress=False)
    assert not out.exists()


def test_a_port_that_is_not_a_dask_scheduler_is_refused_within_the_timeout(tmp_path):
    """Something listens but never answers (a stuck or foreign service)."""
    pytest.importorskip("distributed")
    out = tmp_path / "never.csv"
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(4)
        address = f"tcp://127.0.0.1:{silent.getsockname()[1]}"
        t0 = time.perf_counter()
        with pytest.raises(SweepError, match="^--scheduler .*: no Dask scheduler answered"):
            run_sweep(_points(), sweep_workers.figures, out, scheduler=address,
                      connect_timeout_s=1.0, progress=False)  # fmt: skip
        assert time.perf_counter() - t0 < 10.0
    assert not out.exists()
