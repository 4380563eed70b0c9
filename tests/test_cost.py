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
    windows and fluid events above what the run finds (5 orbits, no plots)."""
    sc = load_scenario_path(str(path), ["duration_orbits=5", "output.plots=false"])
    res = run_scenario(sc, plots=False)
    steps = sum(len(t.t_nodes_s) - 1 for t in res.trajectories.values())
    est = sc.cost
    assert steps <= est.integrator_steps <= 4.0 * steps
    windows = sum(len(w) for w in res.windows.values())
    assert windows <= est.contact_windows <= 20.0 * max(windows, 1)
    assert res.network.event_count <= est.network_events
    samples = sum(s.n_samples for s in res.orbit_stats)
    assert samples <= est.statistics_samples <= samples + 2 * len(sc.orbiters)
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


def test_network_time_estimate_refuses_long_many_probe_runs(tmp_path):
    """1,000 probes: 10 orbits pass (about 500 s measured), 30 are refused by the fluid
    engine's estimated time (events x nodes), naming the duration."""
    sc = load_scenario_path(str(_many_probes(tmp_path, 1000, matrix=False, orbits=10)))
    assert sc.cost.network_s < cost.MAX_NETWORK_S
    with pytest.raises(ScenarioError) as exc:
        load_scenario_path(str(_many_probes(tmp_path, 1000, matrix=False, orbits=30)))
    assert any(": duration_orbits: " in p and "network simulation" in p for p in exc.value.problems)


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


def test_thousand_probes_pass_without_the_matrix_and_are_refused_with_it(tmp_path):
    sc = load_scenario_path(str(_many_probes(tmp_path, 1000, matrix=False)))
    assert len(sc.probes) == 1000 and sc.cost.relay_pairs == 0
    with pytest.raises(ScenarioError) as exc:
        load_scenario_path(str(_many_probes(tmp_path, 1000, matrix=True)))
    (msg,) = exc.value.problems
    assert ": relay.matrix: estimated " in msg and "999000 probe pairs" in msg
    assert "relay.matrix = false" in msg


def test_site_pairs_limit_names_the_probes(tmp_path):
    n = math.ceil(math.sqrt(cost.MAX_SITE_PAIRS)) + 1
    with pytest.raises(ScenarioError) as exc:
        load_scenario_path(str(_many_probes(tmp_path, n, matrix=False, orbits=1)))
    assert any(": probes: estimated " in p and "site pairs" in p for p in exc.value.problems)
