"""The cost estimate bounds what a run really does, and refuses the unaffordable at once.

References: the integrator's own step count, the contact windows the root finder finds
and the events SimPy processes, on the bundled scenarios (short runs); the limits are
checked on the hostile inputs of issue 9, refused before any propagation starts.
"""

import dataclasses
import math
from pathlib import Path

import pytest

from relaysim.cli import main
from relaysim.runner.run import run_scenario
from relaysim.scenario import cost
from relaysim.scenario.load import ScenarioError, load_scenario_path

ROOT = Path(__file__).parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
GASPRA = ROOT / "scenarios" / "gaspra.toml"


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_estimate_bounds_the_real_run(path):
    """Upper estimates, but not absurd ones: steps within 1x-4x of the integrator's,
    windows and fluid events above what the run finds (5 orbits, no plots); a real-field
    run's what-if twin (run here on its own) is part of the estimate."""
    sc = load_scenario_path(str(path), ["duration_orbits=5", "output.plots=false"])
    res = run_scenario(sc, plots=False)
    twin = sc.compare_twin()
    runs = [res] + ([run_scenario(twin, plots=False)] if twin is not None else [])
    steps = sum(len(t.t_nodes_s) - 1 for r in runs for t in r.trajectories.values())
    est = sc.cost
    assert steps <= est.integrator_steps <= 4.0 * steps
    windows = sum(len(w) for r in runs for w in r.windows.values())
    assert windows <= est.contact_windows <= 20.0 * max(windows, 1)
    assert sum(r.network.event_count for r in runs) <= est.network_events
    samples = sum(s.n_samples for r in runs for s in r.orbit_stats)
    n_stats = sum(len(r.scenario.orbiters) for r in runs)
    assert samples <= est.statistics_samples <= samples + 2 * n_stats
    if sc.ranging is not None:
        assert len(res.tables["ranges"]) <= est.ranging_exchanges
    n = len(sc.probes)
    assert est.site_pairs == n * (n - 1)


def test_estimate_scales_with_rtol_like_dop853():
    """Steps of an 8th-order method scale as rtol^(-1/8): measured 2.4x from 1e-8 to 1e-11."""
    loose = load_scenario_path(str(GASPRA), ["propagation.rtol=1e-8"]).cost
    tight = load_scenario_path(str(GASPRA), ["propagation.rtol=1e-11"]).cost
    assert tight.integrator_steps / loose.integrator_steps == pytest.approx(1e3**0.125, rel=0.05)


def test_estimate_is_attached_frozen_and_listed():
    est = load_scenario_path(str(GASPRA)).cost
    assert isinstance(est, cost.CostEstimate)
    with pytest.raises(dataclasses.FrozenInstanceError):
        est.integrator_steps = 0.0  # type: ignore[misc]
    rows = est.rows()
    assert all(value <= limit for _, value, limit in rows)
    assert {q for q, _, _ in rows} >= {"integrator steps", "peak memory [B]", "network events"}


@pytest.mark.parametrize(
    ("duration", "sets", "key"),
    [
        ("duration_s = 1e9", [], "duration_s"),  # the issue: MemoryError after 96 s
        ("duration_orbits = 1e300", [], "duration_orbits"),
        ("duration_orbits = 100", ["propagation.sample_step_s=1e-6"], "propagation.sample_step_s"),
        ("duration_orbits = 100", ["propagation.sample_step_s=1e-3"], "propagation.sample_step_s"),
        ("duration_orbits = 100", ["ranging.interval_s=1e-6"], "ranging.interval_s"),
        ("duration_orbits = 100", ["ranging.interval_s=0.1"], "ranging.interval_s"),
        ("duration_orbits = 100", ['traffic.fidelity="bundle"', "traffic.bundle_kbit=1e-9"],
         "traffic.bundle_kbit"),
        ("duration_orbits = 100", ['traffic.fidelity="bundle"'], "traffic.bundle_kbit"),
    ],
)  # fmt: skip
def test_hostile_inputs_refused_before_any_work(duration, sets, key, tmp_path, capsys, monkeypatch):
    """Refused by arithmetic: `run` exits 2 naming the key without propagating anything."""
    import relaysim.runner.run as run_mod

    def no_work(*_a, **_k):
        raise AssertionError("the run started: the estimate should have refused it")

    monkeypatch.setattr(run_mod, "propagate", no_work)
    src = tmp_path / "g.toml"
    src.write_text(GASPRA.read_text().replace("duration_orbits = 100", duration))
    out = tmp_path / "out"
    argv = ["run", str(src), "--out", str(out), *[a for s in sets for a in ("--set", s)]]
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2 and f"{src}: {key}: " in err, err
    assert "Traceback" not in err and not out.exists()


def test_network_time_estimate_is_per_event(tmp_path):
    """The engine's cost is per event (it touches only what an event changes), so the
    estimate grows with the windows, that is linearly in probes, and names the duration
    when it passes the limit."""
    a = load_scenario_path(str(_many_probes(tmp_path, 100, matrix=False, orbits=10))).cost
    b = load_scenario_path(str(_many_probes(tmp_path, 400, matrix=False, orbits=10))).cost
    assert b.network_s == pytest.approx(4 * a.network_s, rel=1e-9)
    assert b.network_s == pytest.approx(b.network_events * cost.NETWORK_S_PER_EVENT)
    sc = load_scenario_path(str(_many_probes(tmp_path, 100, matrix=False, orbits=10)))
    events = cost.MAX_NETWORK_S / cost.NETWORK_S_PER_EVENT * 1.01
    est = dataclasses.replace(sc.cost, network_s=events * cost.NETWORK_S_PER_EVENT)
    problems = cost.cost_problems(sc, est)
    assert [k for k, _ in problems] == ["duration_orbits"], problems
    assert "s of network simulation" in problems[0][1]


def _many_probes(tmp_path: Path, n: int, matrix: bool, orbits: float = 10) -> Path:
    head = GASPRA.read_text().split("[[probes]]")[0]
    head = head.replace("duration_orbits = 100", f"duration_orbits = {orbits}")
    golden = math.pi * (3.0 - math.sqrt(5.0))  # a Fibonacci sphere: evenly spread sites
    probes = []
    for k in range(n):
        lat = math.degrees(math.asin(1.0 - 2.0 * (k + 0.5) / n))
        lon = math.degrees((k * golden) % (2.0 * math.pi)) - 180.0
        probes.append(f'[[probes]]\nname = "p{k + 1:04d}"\nlat_deg = {lat}\nlon_deg = {lon}\n')
    path = tmp_path / f"many{n}.toml"
    path.write_text(head + "\n".join(probes) + f"\n[relay]\nmatrix = {str(matrix).lower()}\n")
    return path


def test_the_relay_matrix_estimate_follows_its_method(tmp_path, monkeypatch):
    # one orbiter: every pair at once, a pass over the edges per source (1,000 probes
    # pass); several: CGR over each pair's windows with every orbiter, compiled (numba)
    # or the numpy lock-step, refused when its time passes the limit
    sc = load_scenario_path(str(_many_probes(tmp_path, 1000, matrix=True)))
    assert sc.cost.relay_pairs == 999000 and sc.cost.relay_s < 60.0
    off = load_scenario_path(str(_many_probes(tmp_path, 1000, matrix=False)))
    assert off.cost.relay_pairs == 0 and off.cost.relay_s == 0.0
    assert sc.cost.peak_memory_bytes - off.cost.peak_memory_bytes == pytest.approx(
        999000 * cost.BYTES_PER_PAIR
    )  # the pair table's memory
    path = _many_probes(tmp_path, 1000, matrix=True)
    text = path.read_text().replace(
        "[[probes]]", '[[orbiters]]\nname = "relay2"\n'
        "state_normalized = [1.6, 0.0, 0.0, 0.0, -3.2, 0.9]\n\n[[probes]]", 1,
    )  # fmt: skip
    path.write_text(text)
    est = {}
    for fast in (True, False):
        monkeypatch.setattr(cost.cgr_kernel, "available", lambda fast=fast: fast)
        est[fast] = load_scenario_path(str(path)).cost
    units = (est[False].relay_s) / cost.RELAY_S_PER_PAIR_WINDOW_NUMPY
    assert est[True].relay_s == pytest.approx(
        units * cost.RELAY_S_PER_PAIR_WINDOW + cost.RELAY_COMPILE_S, rel=1e-12
    )
    windows = est[False].contact_windows
    assert units == pytest.approx(999000 * 2.0 * windows / 1000 * 2, rel=1e-12)
    monkeypatch.setattr(cost, "MAX_RELAY_S", est[True].relay_s * 0.99)
    with pytest.raises(ScenarioError) as exc:
        load_scenario_path(str(path))
    (msg,) = exc.value.problems
    assert ": relay.matrix: estimated " in msg and "999000 probe pairs" in msg
    assert "relay.matrix = false" in msg


def test_site_pairs_limit_names_the_probes(tmp_path):
    n = math.ceil(math.sqrt(cost.MAX_SITE_PAIRS)) + 1
    with pytest.raises(ScenarioError) as exc:
        load_scenario_path(str(_many_probes(tmp_path, n, matrix=False, orbits=1)))
    assert any(": probes: estimated " in p and "site pairs" in p for p in exc.value.problems)
