"""CCSDS OEM/TDM exports: round trips through ccsds-ndm and an analytic trajectory."""

from __future__ import annotations

import io
from types import SimpleNamespace

import numpy as np
import pytest

from relaysim.output.ccsds import DEFAULT_EPOCH, epoch_strings, seconds_since
from relaysim.output.ccsds_oem import read_oem, write_oem
from relaysim.output.ccsds_tdm import read_tdm, write_tdm
from relaysim.physics.body import CATALOGUE
from relaysim.physics.gravity import gravity_model
from relaysim.physics.propagate import normalized_to_si, osculating_period_s, propagate
from relaysim.physics.trajectory import Trajectory, inertial_to_body

MM = 1e-3  # m
MICROSECOND = 1e-6  # s


def _circle(radius_m=20e3, omega_orbit=1.3e-4, omega_body=2.5e-4, t_end_s=5.0e4):
    """An inclined circular orbit known in closed form in the inertial frame, wrapped as
    a Trajectory through the rotating frame (so write_oem must undo the rotation)."""

    def inertial(t):
        t = np.asarray(t, dtype=float)
        c, s = np.cos(omega_orbit * t), np.sin(omega_orbit * t)
        ci, si = np.cos(0.4), np.sin(0.4)
        r = radius_m * np.stack([c, s * ci, s * si], -1)
        v = radius_m * omega_orbit * np.stack([-s, c * ci, c * si], -1)
        return np.concatenate([r, v], -1)

    def sol(t):
        return inertial_to_body(inertial(t), t, omega_body).T

    tr = Trajectory(
        "relay",
        omega_body,
        0.0,
        t_end_s,
        "ok",
        "",
        np.array([0.0, t_end_s]),
        np.zeros((2, 6)),
        interpolant=lambda t: inertial_to_body(inertial(t), t, omega_body),
    )
    return tr, inertial


@pytest.fixture(scope="module")
def gaspra_orbit():
    body = CATALOGUE["gaspra"]
    y0 = normalized_to_si([0, 1.25, 0, 2.95, 0, 1.65], body)
    return propagate(
        "relay", body, gravity_model("c20c22", body), y0, 2 * osculating_period_s(y0, body)
    )


@pytest.mark.parametrize("fmt", ["kvn", "xml"])
def test_oem_round_trip_matches_the_analytic_inertial_orbit(fmt):
    tr, inertial = _circle()
    buf = io.StringIO()
    n = write_oem(buf, tr, 600.0, "gaspra", fmt=fmt)
    text = buf.getvalue()
    assert text.lstrip().startswith("CCSDS_OEM_VERS" if fmt == "kvn" else "<?xml")
    (seg,) = read_oem(io.StringIO(text))
    t = tr.sample_times(600.0)
    assert n == len(t) == len(seg.t_s)
    assert np.abs(seg.t_s - t).max() < MICROSECOND
    assert seg.t_s[0] == 0.0 and seg.t_s[-1] == pytest.approx(5.0e4, abs=MICROSECOND)
    ref = inertial(t)
    assert np.abs(seg.state_m[:, :3] - ref[:, :3]).max() < MM
    assert np.abs(seg.state_m[:, 3:] - ref[:, 3:]).max() < 1e-9  # m/s
    assert (seg.object_name, seg.center_name, seg.ref_frame, seg.time_system) == (
        "relay",
        "gaspra",
        "ICRF",
        "TDB",
    )
    assert any("NOT tied to ICRF" in c for c in seg.comments)


def test_oem_of_a_propagated_orbit_to_a_path_with_epoch(tmp_path, gaspra_orbit):
    path = tmp_path / "relay.oem"
    epoch = "2026-03-01T12:00:00"
    write_oem(path, [gaspra_orbit], 120.0, "gaspra", epoch=epoch, time_system="UTC")
    (seg,) = read_oem(path, epoch=epoch)
    t = gaspra_orbit.sample_times(120.0)
    assert np.abs(seg.t_s - t).max() < MICROSECOND
    assert np.abs(seg.state_m - gaspra_orbit.state_inertial(t)).max() < MM
    assert seg.time_system == "UTC"
    # read against the default epoch: shifted by 59 days + 12 h (2026 is not a leap year)
    (seg0,) = read_oem(path)
    assert seg0.t_s[0] == pytest.approx((59 * 86400 + 12 * 3600), abs=MICROSECOND)
    assert "START_TIME               = 2026-03-01T12:00:00.000000000" in path.read_text()


def test_oem_flags_an_early_end():
    tr, _ = _circle(t_end_s=1000.0)
    tr.status, tr.message = "impact", "met the surface at t = 1000 s"
    buf = io.StringIO()
    write_oem(buf, tr, 100.0, "eros")
    (seg,) = read_oem(io.StringIO(buf.getvalue()))
    assert any("impact" in c for c in seg.comments)


def _records():
    rng = np.random.default_rng(4)
    recs = []
    for k in range(40):
        t_tx = 37.0 * k + rng.uniform(0, 1)
        rng_m = rng.uniform(1e3, 5e4)
        recs.append(
            SimpleNamespace(
                t_tx_s=t_tx,
                t_rx_s=t_tx + 2 * rng_m / 299792458.0,
                orbiter="relay",
                probe=f"p{k % 3}",
                measured_range_m=rng_m,
            )
        )
    return recs[::-1]  # unsorted input


@pytest.mark.parametrize("fmt", ["kvn", "xml"])
def test_tdm_round_trip(fmt, tmp_path):
    recs = _records()
    path = tmp_path / f"ranges.tdm.{fmt}"
    with open(path, "w", encoding="utf-8") as f:
        assert write_tdm(f, recs, fmt=fmt) == len(recs)
    tracks = read_tdm(path)
    assert [(tk.orbiter, tk.probe) for tk in tracks] == [
        ("relay", "p0"),
        ("relay", "p2"),
        ("relay", "p1"),
    ]
    for tk in tracks:
        mine = sorted((r for r in recs if r.probe == tk.probe), key=lambda r: r.t_rx_s)
        assert (tk.mode, tk.path, tk.time_system) == ("SEQUENTIAL", "1,2,1", "TDB")
        assert np.abs(tk.t_rx_s - [r.t_rx_s for r in mine]).max() < MICROSECOND
        assert np.abs(tk.range_m - [r.measured_range_m for r in mine]).max() < MM
    text = path.read_text()
    assert "km" in text and ("RANGE_UNITS" in text)


def test_epoch_strings_and_errors():
    t = np.array([0.0, 1.5e-9, 86400.0 * 365 + 0.125])  # exact in float64
    s = epoch_strings(t)
    assert s[0] == "2026-01-01T00:00:00.000000000"
    assert s[1] == "2026-01-01T00:00:00.000000002"  # rounded to the ns
    assert s[2] == "2027-01-01T00:00:00.125000000"
    assert np.abs(seconds_since(s) - t).max() <= 0.5e-9 * (1 + 1e-9)
    assert seconds_since(["2026-032T00:00:00"])[0] == 31 * 86400.0  # day-of-year form
    assert seconds_since(["2026-01-01T00:00:01Z"], DEFAULT_EPOCH)[0] == 1.0
    tr, _ = _circle()
    with pytest.raises(ValueError, match="valid: kvn, xml"):
        write_oem(io.StringIO(), tr, 60.0, "gaspra", fmt="json")
    with pytest.raises(ValueError, match="TDB"):
        write_oem(io.StringIO(), tr, 60.0, "gaspra", time_system="GMT")
    with pytest.raises(ValueError, match="step_s"):
        write_oem(io.StringIO(), tr, 0.0, "gaspra")
    with pytest.raises(ValueError, match="at least one segment"):
        write_tdm(io.StringIO(), [])
    with pytest.raises(ValueError, match="not an ISO"):
        epoch_strings([0.0], "yesterday")
