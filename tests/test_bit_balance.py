"""The bit balance closes from the written files alone: bit_balance.csv and buffers.csv
(generated = delivered end to end + held + in flight + dropped)."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.network import NetworkConfig, simulate_network
from relaysim.output import network_tables
from relaysim.output.tables import write_csv
from relaysim.runner.run import run_scenario, write_result
from relaysim.scenario.load import load_scenario_path

SCENARIOS = Path(__file__).parents[1] / "scenarios"
WITH_TRAFFIC = sorted(
    p.name for p in SCENARIOS.glob("*.toml") if "traffic" in tomllib.loads(p.read_text())
)
SHORT = ["duration_orbits=2", "output.plots=false", "relay.matrix=false"]
# a finite store so that bits are dropped, in both policies
LOSSY = ["traffic.buffer_capacity_kbit=2000", "earth.orbiter_buffer_capacity_kbit=4000"]
REL = 1e-9


def _close_from_files(out: Path) -> dict[str, float]:
    """Close the balance twice from the CSVs: the bit_balance.csv row, and buffers.csv
    summed over its rows; both must agree. Returns the bit_balance row."""
    bal = pd.read_csv(out / "bit_balance.csv")
    assert len(bal) == 1
    row = bal.iloc[0].to_dict()
    gen = row["generated_bits"]
    assert gen > 0
    parts = ("delivered_end_to_end_bits", "held_bits", "in_flight_bits", "dropped_bits")
    assert abs(gen - sum(row[k] for k in parts)) <= REL * gen
    assert abs(row["residual_bits"]) <= REL * gen

    buf = pd.read_csv(out / "buffers.csv")
    probes, orbs = buf[buf.kind == "probe"], buf[buf.kind == "orbiter"]
    stores = buf[buf.kind != "sink"]
    from_buffers = {
        "generated_bits": probes.generated_bits.sum(),
        "delivered_end_to_end_bits": buf.received_end_to_end_bits.sum(),
        "held_bits": stores.final_bits.sum(),
        "in_flight_bits": stores.in_flight_bits.sum(),
        "dropped_bits": stores.dropped_bits.sum(),
    }
    for k, v in from_buffers.items():
        assert v == pytest.approx(row[k], abs=REL * gen), k
    # per hop: what the probes passed on, less what is still on the uplinks, reached the
    # orbiters; what the orbiters passed on, less what is on the downlinks, reached the
    # destinations
    up = (probes.delivered_bits - probes.in_flight_bits).sum()
    assert up == pytest.approx(orbs.generated_bits.sum(), abs=REL * gen)
    down = (orbs.delivered_bits - orbs.in_flight_bits).sum()
    assert down == pytest.approx(buf.received_end_to_end_bits.sum(), abs=REL * gen)
    return row


@pytest.mark.parametrize("name", WITH_TRAFFIC)
def test_every_shipped_traffic_scenario_closes_from_its_files(name, tmp_path):
    assert len(WITH_TRAFFIC) >= 7
    sets = [*SHORT, *LOSSY, 'traffic.drop_policy="drop-oldest"']
    result = run_scenario(load_scenario_path(str(SCENARIOS / name), sets))
    out = write_result(result, tmp_path / "out")
    row = _close_from_files(Path(out))
    assert row["dropped_bits"] > 0
    assert "bit_balance.csv" in (Path(out) / "summary.md").read_text()


@pytest.mark.parametrize("name", WITH_TRAFFIC)
def test_bundle_runs_close_from_their_files(name, tmp_path):
    # large bundles keep it quick; the stores hold five of them
    sets = [
        *SHORT, 'traffic.fidelity="bundle"', "traffic.bundle_kbit=4000",
        "traffic.buffer_capacity_kbit=20000", "earth.orbiter_buffer_capacity_kbit=40000",
    ]  # fmt: skip
    result = run_scenario(load_scenario_path(str(SCENARIOS / name), sets))
    out = write_result(result, tmp_path / "out")
    assert _close_from_files(Path(out))["dropped_bits"] > 0


@pytest.mark.parametrize("fidelity", ["fluid", "bundle"])
def test_in_flight_bits_are_in_the_files(fidelity, tmp_path):
    # a contact lasting to the end of the run with a 2 s light time: the last 2 s of the
    # uplink (10 bit/s) are on the link, 20 bit in flight (bundles of 1 bit: each leaves
    # when its last bit is sent), and the balance needs them to close
    w = {("relay", "p1"): np.array([[0.0, 100.0]])}
    cfg = NetworkConfig(
        fidelity=fidelity, data_rate_bps=10.0, send_rate_bps=20.0, bundle_bits=1.0,
        relay_pairs=False,
    )  # fmt: skip
    res = simulate_network(cfg, w, {("relay", "p1"): 2.0}, 100.0)
    write_csv(network_tables.buffers_table(res), tmp_path / "buffers.csv")
    write_csv(network_tables.bit_balance_table(res), tmp_path / "bit_balance.csv")
    row = _close_from_files(tmp_path)
    assert row["in_flight_bits"] == pytest.approx(20.0, abs=1.0 if fidelity == "bundle" else 1e-9)
    assert row["delivered_end_to_end_bits"] == pytest.approx(
        980.0, abs=1.0 if fidelity == "bundle" else 1e-9
    )
    buf = pd.read_csv(tmp_path / "buffers.csv").set_index("node")
    assert buf.loc["p1", "in_flight_bits"] == pytest.approx(row["in_flight_bits"])
    assert buf.loc["p1", "received_end_to_end_bits"] == 0.0  # a probe row: per hop only


def test_a_remainder_snapped_out_of_a_buffer_is_not_lost():
    # p1's only window opens 0.5 us into the run, and the orbiter->p1 downlink (p0 sends
    # to p1) opens with it: at that second edge p1's 0.5 ubit backlog is within the 1 us
    # snap of empty and leaves at once; it must still reach Earth (it used to vanish: a
    # balance error of 5e-7 bit, 2.5e-9 of the 200 bit generated; found by hypothesis)
    plan = {("o1", "p0"): np.zeros((0, 2)), ("o1", "p1"): np.array([[5e-7, 1.0]])}
    cfg = NetworkConfig(
        data_rate_bps=1.0, send_rate_bps=3.0, relay_pairs=False, destinations={"p0": "p1"}
    )
    res = simulate_network(cfg, plan, None, 100.0)
    assert res.balance_error_bits == pytest.approx(0.0, abs=1e-12)
    assert res.delivered_by_dest["earth"] == pytest.approx(1.0, abs=1e-12)


def test_links_and_buffers_check_their_arguments():
    from relaysim.network.buffers import Buffer
    from relaysim.network.fluid_link import FluidLink
    from relaysim.network.links import Link

    for rate in (-1.0, math.inf, math.nan):
        with pytest.raises(ValueError) as e:
            Link("a", "b", rate)
        assert str(e.value) == f"rate_bps must be finite and >= 0 (got {rate}) on a->b"
    for owlt in (-0.5, math.inf, math.nan):
        with pytest.raises(ValueError) as e:
            Link("a", "b", 1.0, owlt)
        assert str(e.value) == f"owlt_s must be finite and >= 0 (got {owlt}) on a->b"
    for cap in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError) as e:
            Buffer("q1", "a", "earth", cap)
        assert str(e.value) == f"capacity_bits must be > 0 (got {cap}) for q1"
    link = Link("a", "b", 0.0)  # a zero rate and no light time are fine
    assert (link.rate_bps, link.owlt_s, link.up, link.windows) == (0.0, 0.0, True, None)
    buf = Buffer("q1", "a", "earth")
    assert (buf.capacity_bits, buf.level_bits, buf.service_bps, buf.saturated) == (
        math.inf, 0.0, 0.0, False
    )  # fmt: skip
    assert math.isnan(buf.mean_age_s) and math.isnan(buf.max_age_s)
    # a fluid link: a rate change reaches the far end one light time later
    fl = FluidLink("a", "b", 10.0, 0.5)
    fl.advance_to(1.0)  # the engine brings a link to now before changing its rate
    fl.set_departure(3.0, 1.0)
    assert fl.next_arrival_s() == 1.5 and fl.arr_bps == 0.0
    fl.advance_to(1.5)
    assert fl.settle(1.5) == [] and fl.arr_bps == 3.0 and fl.next_arrival_s() == math.inf
    fl.send(0.25, 1.5)  # a remainder crosses at once: due now, it arrives whole
    assert fl.next_arrival_s() == 1.5 and fl.settle(1.5) == [0.25] and fl.settle(1.6) == []
    assert fl.in_flight_bits == pytest.approx(1.5) and fl.t_ref_s == 1.6  # 0.5 s at 3 bit/s
    fl.advance_to(2.0)
    assert (fl.departed_bits, fl.arrived_bits, fl.in_flight_bits) == (3.25, 1.75, 1.5)
    now = FluidLink("a", "b", 10.0)  # no light time: at once
    now.set_departure(1.0, 1.0)
    assert now.arr_bps == 1.0 and now.next_arrival_s() == math.inf
    now.set_departure(3.0, 1.0)
    assert now.arr_bps == 3.0 and now.next_arrival_s() == math.inf
    one = FluidLink("a", "b", 10.0, 1.0)  # 1 s of light time
    one.set_departure(2.0, 4.0)
    assert one.arr_bps == 0.0 and one.next_arrival_s() == 5.0


def test_delivery_age_tally():
    from relaysim.network.buffers import Buffer

    buf = Buffer("q1", "a", "earth")
    buf.tally_delivery_age(0.0, 5.0, 9.0)  # nothing sent: nothing counted
    assert buf.aged_bits == 0.0 and math.isnan(buf.max_age_s)
    buf.tally_delivery_age(2.0, 3.0, 4.0)
    buf.tally_delivery_age(6.0, 1.0, 2.0)
    assert (buf.aged_bits, buf.age_bit_s, buf.max_age_s) == (8.0, 12.0, 4.0)
    assert buf.mean_age_s == pytest.approx(1.5)
    buf.tally_delivery_age(1.0, 7.0, 9.5)
    assert buf.max_age_s == 9.5 and buf.mean_age_s == pytest.approx(19.0 / 9.0)


def test_a_snapped_remainder_balances_at_every_node():
    # the plan of test_a_remainder_snapped_out_of_a_buffer_is_not_lost: the 0.5 ubit
    # remainder that crosses p1's uplink at once is received by the orbiter, so each
    # node's own balance (generated = delivered + dropped + final) and each hop's
    # (what the probes passed on, less what is in flight, reached the orbiters) close
    plan = {("o1", "p0"): np.zeros((0, 2)), ("o1", "p1"): np.array([[5e-7, 1.0]])}
    cfg = NetworkConfig(
        data_rate_bps=1.0, send_rate_bps=3.0, relay_pairs=False, destinations={"p0": "p1"}
    )
    res = simulate_network(cfg, plan, None, 100.0)
    for n in res.nodes.values():
        if n.kind != "sink":
            local = n.generated_bits - n.delivered_bits - n.dropped_bits - n.final_bits
            assert local == pytest.approx(0.0, abs=1e-12), n.node
    probes = [n for n in res.nodes.values() if n.kind == "probe"]
    up = sum(n.delivered_bits - n.in_flight_bits for n in probes)
    assert up == pytest.approx(res.nodes["o1"].generated_bits, abs=1e-12)


def test_a_fluid_link_counts_from_the_start_of_the_run():
    from relaysim.network.fluid_link import FluidLink

    # 8 bit/s from t = 0 over a 0.25 s light time: by 0.5 s, 4 bit left, 2 bit arrived
    link = FluidLink("p1", "relay", 10.0, 0.25)
    assert (link.src, link.dst, link.name) == ("p1", "relay", "p1->relay")
    link.set_departure(8.0, 0.0)
    link.advance_to(0.25)
    assert link.settle(0.25) == [] and link.arr_bps == 8.0
    link.advance_to(0.5)
    assert (link.departed_bits, link.arrived_bits, link.in_flight_bits) == (4.0, 2.0, 2.0)
