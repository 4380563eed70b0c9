"""The result of a run is frozen and typed; each link has one light time, used by the
network and the ION export alike."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from relaysim.physics.constants import C_M_S
from relaysim.runner.run import run_scenario, write_exports
from relaysim.scenario.load import load_scenario_path

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def gaspra_short():
    sc = load_scenario_path(str(ROOT / "scenarios" / "gaspra.toml"), ["duration_orbits=3"])
    return run_scenario(sc, plots=False)


def test_the_result_cannot_be_changed(gaspra_short):
    r = gaspra_short
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.notes = ()
    with pytest.raises(TypeError):
        r.tables["orbit"] = None
    with pytest.raises(TypeError):
        r.light_time_s[("relay", "p1")] = 0.0
    assert isinstance(r.notes, tuple) and isinstance(r.sites, tuple)
    changed = r.replace(notes=r.notes + ("extra",))
    assert changed.notes[-1] == "extra" and "extra" not in r.notes
    with pytest.raises(TypeError):
        changed.tables["orbit"] = None  # replace() freezes again


def test_link_light_time_is_the_mean_range_while_visible_over_c(gaspra_short):
    """Against a brute-force mean of |r_orbiter(t) - r_probe| / c over 2 s samples inside
    each link's contact windows (a second method; agreement to 1e-4 relative)."""
    r = gaspra_short
    sites = {s.name: s.r_m for s in r.sites}
    assert set(r.light_time_s) == {k for k, w in r.windows.items() if len(w)}
    for (orb, probe), lt in r.light_time_s.items():
        traj, w = r.trajectories[orb], r.windows[(orb, probe)]
        # midpoints of ~2 s steps in every window, each weighted by its step: a time average
        n = [max(int(math.ceil((b - a) / 2.0)), 1) for a, b in w]
        t = np.concatenate(
            [a + (np.arange(k) + 0.5) * (b - a) / k for (a, b), k in zip(w, n, strict=True)]
        )
        dt = np.concatenate([np.full(k, (b - a) / k) for (a, b), k in zip(w, n, strict=True)])
        d = np.linalg.norm(traj.position(t) - sites[probe], axis=1)
        mean_d = float(np.sum(d * dt) / np.sum(dt))
        assert lt == pytest.approx(mean_d / C_M_S, rel=1e-4), (orb, probe)


def test_the_ion_export_uses_the_same_light_time(gaspra_short, tmp_path):
    from relaysim.output.contact_plan import ion_node_numbers, read_ion_contact_plan

    r = gaspra_short
    # stretch every light time to whole seconds (ION writes integer seconds), 1..N s
    lts = {k: float(i + 1) - 0.5 for i, k in enumerate(sorted(r.light_time_s))}
    write_exports(r.replace(light_time_s=lts), tmp_path, ["ion"])
    with open(tmp_path / "contact_plan.ion") as fh:
        plan = read_ion_contact_plan(fh)
    nodes = ion_node_numbers([o.name for o in r.scenario.orbiters],
                             [p.name for p in r.scenario.probes])  # fmt: skip
    by_pair = {}
    for rg in plan.ranges:
        by_pair.setdefault(frozenset((rg.from_node, rg.to_node)), set()).add(rg.owlt_s)
    for (orb, probe), lt in lts.items():
        assert by_pair[frozenset((nodes[orb], nodes[probe]))] == {math.ceil(lt)}
