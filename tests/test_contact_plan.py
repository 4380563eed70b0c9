"""ION contact plans (ionrc 'a contact' / 'a range') and the visibility timeline plot."""

import io
import math
from pathlib import Path

import numpy as np
import pytest

from relaysim.output.contact_plan import (
    ion_node_numbers,
    read_ion_contact_plan,
    write_ion_contact_plan,
)
from relaysim.output.visibility_plot import plot_visibility_timeline

CONTACTS = [
    ("relay", "p1", 12.3, 600.0),
    ("relay", "p2", 100.0, 100.7),  # shorter than a whole second after rounding: left out
    ("relay2", "p1", 1000.5, 2000.2),
]


def test_node_numbers():
    nodes = ion_node_numbers(["relay", "relay2"], ["p1", "p2"])
    assert nodes == {"earth": 1, "relay": 10, "relay2": 11, "p1": 100, "p2": 101}
    with pytest.raises(ValueError, match="unique"):
        ion_node_numbers(["a"], ["a"])


def test_write_read_round_trip_with_ion_units_and_rounding():
    nodes = ion_node_numbers(["relay", "relay2"], ["p1", "p2"])
    rates = {("relay", "p1"): 100_000.0, ("relay", "p2"): 20_000.0, ("relay2", "p1"): 8_004.0}
    owlt = [0.0016, 0.0016, 1.2]
    fh = io.StringIO()
    n = write_ion_contact_plan(fh, CONTACTS, rates, owlt, nodes)
    assert n == 2
    text = fh.getvalue()
    # ION format: rate in bytes/s (100 kbit/s = 12500 B/s), times +ss, OWLT whole seconds
    assert "a contact +13 +600 10 100 12500\n" in text
    assert "a contact +13 +600 100 10 12500\n" in text
    assert "a range +13 +600 10 100 1\n" in text
    assert "a contact +1001 +2000 11 100 1000\n" in text  # floor(8004 / 8) = 1000
    assert "a range +1001 +2000 11 100 2\n" in text  # ceil(1.2 s)
    plan = read_ion_contact_plan(io.StringIO(text))
    assert len(plan.contacts) == 4 and len(plan.ranges) == 2 and plan.skipped == []
    back = {(c.from_node, c.to_node, c.start_s, c.stop_s, c.rate_bytes_s) for c in plan.contacts}
    for orb, probe, start, end in (CONTACTS[0], CONTACTS[2]):
        a, b = nodes[orb], nodes[probe]
        rate_b = math.floor(rates[(orb, probe)] / 8)
        s, e = math.ceil(start), math.floor(end)
        assert {(a, b, s, e, rate_b), (b, a, s, e, rate_b)} <= back
        assert start <= s < e <= end  # rounded inward: never longer than the window
    # writing the parsed plan's windows again reproduces the same text
    again = io.StringIO()
    pairs = {v: k for k, v in nodes.items()}
    forward = [c for c in plan.contacts if c.from_node < c.to_node]
    cts = [(pairs[c.from_node], pairs[c.to_node], c.start_s, c.stop_s) for c in forward]
    write_ion_contact_plan(
        again, cts, [8.0 * c.rate_bytes_s for c in forward], [r.owlt_s for r in plan.ranges], nodes
    )
    assert again.getvalue() == text


def test_reader_skips_other_commands_and_rejects_bad_lines():
    text = "# comment\n1 1 ionconfig\ns\na contact +0 +10 1 2 125000\n\nm horizon +0\n"
    plan = read_ion_contact_plan(io.StringIO(text))
    assert [c.rate_bytes_s for c in plan.contacts] == [125000]
    assert [line for _, line in plan.skipped] == ["1 1 ionconfig", "s", "m horizon +0"]
    with pytest.raises(ValueError, match="line 1"):
        read_ion_contact_plan(io.StringIO("a contact +0 +x 1 2 5\n"))
    with pytest.raises(ValueError, match="line 2"):
        read_ion_contact_plan(io.StringIO("#\na range +5 +5 1 2 1\n"))


def test_writer_errors_name_the_problem():
    nodes = ion_node_numbers(["relay"], ["p1"])
    with pytest.raises(KeyError, match="relay2"):
        write_ion_contact_plan(io.StringIO(), CONTACTS[2:], 1e5, 0.0, nodes)
    with pytest.raises(KeyError, match="rates_bps"):
        write_ion_contact_plan(io.StringIO(), CONTACTS[:1], {}, 0.0, nodes)
    with pytest.raises(ValueError, match="owlt_s"):
        write_ion_contact_plan(io.StringIO(), CONTACTS[:1], 1e5, [0.0, 1.0], nodes)


def test_visibility_timeline_draws_one_bar_per_window():
    windows = {
        ("relay", "p1"): np.array([[0.0, 3600.0], [7200.0, 9000.0]]),
        ("relay", "p2"): np.array([[1800.0, 2000.0]]),
        ("relay2", "p1"): np.empty((0, 2)),
    }
    ax = plot_visibility_timeline(windows, 4 * 3600.0)
    bars = [p for coll in ax.collections for p in coll.get_paths()]
    assert len(bars) == 3
    assert ax.get_xlim() == (0.0, 4.0)  # hours
    assert [t.get_text() for t in ax.get_yticklabels()] == ["p1", "p2"]
    assert len(ax.get_legend().get_texts()) == 2  # one entry per orbiter
    buf = io.BytesIO()
    ax.figure.savefig(buf, format="png")
    assert buf.getvalue()[:8] == b"\x89PNG\r\n\x1a\n"


def test_earth_links_are_orbiter_to_earth_with_a_stated_owlt_placeholder():
    """Earth is node 1: one orbiter -> Earth contact per orbiter over its trajectory (the
    model's downlink is always up and has no uplink), one range per orbiter, lower node
    first, and a comment that says the OWLT is a placeholder."""
    from relaysim.output.contact_plan import write_ion_earth_links

    nodes = ion_node_numbers(["relay", "relay2"], ["p1", "p2"])
    spans = {"relay": (0.0, 86400.4), "relay2": (0.0, 3600.0), "gone": (0.0, 0.3)}
    nodes["gone"] = 12  # an orbiter that impacted at once: no whole second, left out
    fh = io.StringIO()
    write_ion_contact_plan(fh, CONTACTS, 1e5, 0.0016, nodes)
    n = write_ion_earth_links(fh, spans, 1e6 + 7.0, 0.0, nodes)
    assert n == 2
    text = fh.getvalue()
    comment = [line for line in text.splitlines() if line.startswith("# earth")]
    assert len(comment) == 1 and "PLACEHOLDER" in comment[0] and "no uplink" in comment[0]
    plan = read_ion_contact_plan(io.StringIO(text))
    to_earth = [(c.from_node, c.start_s, c.stop_s, c.rate_bytes_s) for c in plan.contacts if
                c.to_node == 1]  # fmt: skip
    assert to_earth == [(10, 0, 86400, 125000), (11, 0, 3600, 125000)]  # floor(1000007 / 8)
    assert not [c for c in plan.contacts if c.from_node == 1]
    earth_ranges = [(r.from_node, r.to_node, r.stop_s, r.owlt_s) for r in plan.ranges if
                    1 in (r.from_node, r.to_node)]  # fmt: skip
    assert earth_ranges == [(1, 10, 86400, 0), (1, 11, 3600, 0)]
    assert len(plan.contacts) == 4 + 2 and len(plan.ranges) == 2 + 2
    with pytest.raises(ValueError, match="finite"):
        write_ion_earth_links(io.StringIO(), spans, math.inf, 0.0, nodes)


def test_run_export_plan_has_a_contact_to_earth_from_every_orbiter(tmp_path):
    """The plan written by ``relaysim run --export ion``: Earth (node 1) is reached."""
    from types import SimpleNamespace

    from relaysim.runner.result import RunState
    from relaysim.runner.run import write_exports
    from relaysim.scenario.load import load_scenario_path

    root = Path(__file__).resolve().parents[1]
    sc = load_scenario_path(str(root / "scenarios" / "gaspra-two-relays.toml"))
    ends = {"relay": 5000.5, "relay2": 7000.0}
    trajs = {n: SimpleNamespace(name=n, t_end_s=t, duration_s=t) for n, t in ends.items()}
    windows = {(o, p.name): np.array([[100.0, 900.0]]) for o in ends for p in sc.probes}
    result = RunState(sc, trajs, [], windows=windows).freeze()
    write_exports(result, tmp_path, ["ion"])
    with open(tmp_path / "contact_plan.ion") as fh:
        plan = read_ion_contact_plan(fh)
    nodes = ion_node_numbers([o.name for o in sc.orbiters], [p.name for p in sc.probes])
    to_earth = {c.from_node: c for c in plan.contacts if c.to_node == nodes["earth"]}
    assert set(to_earth) == {nodes[o] for o in ends}
    for o, t_end in ends.items():
        c = to_earth[nodes[o]]
        assert (c.start_s, c.stop_s) == (0, math.floor(t_end))
        assert c.rate_bytes_s == math.floor(sc.earth.link_rate_bps / 8)
    used = {c.from_node for c in plan.contacts} | {c.to_node for c in plan.contacts}
    assert used == set(nodes.values())  # every numbered node, Earth included, has a contact
