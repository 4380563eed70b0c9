"""Two-way light time against an independent scalar root-finder (brentq) per leg at Vesta,
and against the closed form of uniform straight-line motion."""

import numpy as np
import pytest
from scipy.optimize import brentq

from relaysim.physics.body import CATALOGUE
from relaysim.physics.constants import C_M_S
from relaysim.physics.gravity import gravity_model
from relaysim.physics.lighttime import TIME_TAGS, time_tag_offset_s, two_way_light_time
from relaysim.physics.propagate import normalized_to_si, osculating_period_s, propagate
from relaysim.physics.trajectory import Trajectory, rotate_z

MM = 1e-3


@pytest.fixture(scope="module")
def vesta():
    body = CATALOGUE["vesta"]
    y0 = normalized_to_si([0, 1.8, 1.2, 3.5, 0, -0.85], body)  # seed 003 Vesta (2)
    tr = propagate("o", body, gravity_model("c20c22", body), y0, osculating_period_s(y0, body))
    t = np.linspace(100.0, tr.t_end_s - 100.0, 12)
    r = rotate_z(tr.position(t), 0.4)  # 23 deg east of the sub-orbiter point: the line of
    probe = r / np.sqrt(body.shape_function(r) + 1.0)[:, None]  # sight has a share of v_probe
    return body, tr, t, probe


def _brentq_range(tr, r_probe_b, t_tx, d):
    """Independent two-way range: one scalar brentq per leg, unknowns as offsets."""
    w = tr.omega_rad_s
    r_o = tr.position_inertial(t_tx)

    def up(tau):
        return np.linalg.norm(rotate_z(r_probe_b, w * (t_tx + tau)) - r_o) - C_M_S * tau

    tau_up = brentq(up, 0.0, 0.1, xtol=1e-16, rtol=1e-15)
    r_p2 = rotate_z(r_probe_b, w * (t_tx + tau_up + d))

    def down(tau):
        return np.linalg.norm(tr.position_inertial(t_tx + tau_up + d + tau) - r_p2) - C_M_S * tau

    tau_dn = brentq(down, 0.0, 0.1, xtol=1e-16, rtol=1e-15)
    return 0.5 * C_M_S * (tau_up + tau_dn), tau_up, tau_dn


BRENTQ_S = 1e-16 + 1e-15 * 3e-3  # brentq's xtol + rtol x (light time <= 3 ms) [s]


@pytest.mark.parametrize("delay_s", [0.0, 0.01])
def test_each_leg_matches_brentq(vesta, delay_s):
    """Uplink and downlink offsets each against their own brentq root, to brentq's
    tolerance (+ 1e-16 s of round-off): 0.1 um of light travel per leg."""
    _, tr, t, probe = vesta
    res = two_way_light_time(tr, probe, t, delay_s)
    assert res.status == "ok" and res.max_residual_s < 1e-15
    ref = np.array([_brentq_range(tr, probe[i], t[i], delay_s) for i in range(t.size)])
    tol_s = BRENTQ_S + 1e-16
    np.testing.assert_allclose(res.dt_up_s, ref[:, 1], rtol=0, atol=tol_s)
    np.testing.assert_allclose(res.dt_down_s, ref[:, 2], rtol=0, atol=tol_s)
    np.testing.assert_allclose(res.two_way_range_m, ref[:, 0], rtol=0, atol=C_M_S * tol_s)
    # epochs: t1 = t_tx + dt_up, t_rx = t_tx + dt_up + d + dt_down (absolute times near
    # 2e4 s resolve ~4e-12 s); the probe's inertial position is its body site rotated to t1
    np.testing.assert_allclose(res.t1_s - res.t_tx_s, ref[:, 1], rtol=0, atol=1e-11)
    np.testing.assert_allclose(
        res.t_rx_s - res.t_tx_s, ref[:, 1] + delay_s + ref[:, 2], rtol=0, atol=1e-11
    )
    np.testing.assert_allclose(
        res.r_probe_i_m, rotate_z(probe, tr.omega_rad_s * (t + ref[:, 1])), rtol=0, atol=1e-6
    )
    np.testing.assert_allclose(res.r_orbiter_tx_i_m, tr.position_inertial(t), rtol=0, atol=1e-6)


def test_rotation_matters_at_vesta(vesta):
    """The solver follows the spinning probe: it agrees with the rotating reference and
    not with a probe frozen in inertial space at t_tx, which is off by >> 1 mm (surface
    speed ~90 m/s x ~2-4 ms of light time, projected on the line of sight)."""
    _, tr, t, probe = vesta
    w = tr.omega_rad_s
    got = two_way_light_time(tr, probe, t).two_way_range_m
    no_rot = []
    for i in range(t.size):
        r_p = rotate_z(probe[i], w * t[i])  # inertial position frozen at t_tx
        r_o = tr.position_inertial(t[i])
        up = np.linalg.norm(r_p - r_o) / C_M_S  # exact for a frozen probe
        dn = brentq(
            lambda s, i=i, r_p=r_p, up=up: (
                np.linalg.norm(tr.position_inertial(t[i] + up + s) - r_p) - C_M_S * s
            ),
            0,
            0.1,
            xtol=1e-16,
        )
        no_rot.append(0.5 * C_M_S * (up + dn))
    assert np.max(np.abs(got - np.array(no_rot))) > 10 * MM


def _uniform(r0_m, v_m_s, t_end_s=100.0):
    """An orbiter in uniform straight-line motion, body = inertial frame (omega = 0)."""
    r0, v = np.asarray(r0_m, float), np.asarray(v_m_s, float)

    def interp(t):
        t = np.asarray(t, float).reshape(-1, 1)
        return np.hstack([r0 + v * t, np.broadcast_to(v, (t.shape[0], 3))])

    t = np.array([0.0, t_end_s])
    return Trajectory("o", 0.0, 0.0, t_end_s, "ok", "", t, interp(t), interp)


def test_closed_form_uniform_motion():
    """omega = 0 and r_o = r0 + v t: the uplink is |p - r_o(t_tx)| / c, the downlink the
    positive root of (c^2 - v^2) tau^2 - 2 (q.v) tau - q^2 = 0, q = r_o(t2) - p. A fast
    orbiter (3 km/s, 600 km away) makes the downlink longer than the uplink by ~2 m."""
    r0, v = np.array([4e5, -3e5, 3e5]), np.array([-2000.0, 1500.0, 1500.0])
    p = np.array([[1000.0, 2000.0, -500.0], [-3000.0, 0.0, 2000.0]])
    t_tx, d = np.array([3.0, 40.0]), np.array([0.0, 0.05])
    res = two_way_light_time(_uniform(r0, v), p, t_tx, d)
    up = np.linalg.norm(r0 + v * t_tx[:, None] - p, axis=1) / C_M_S
    q = r0 + v * (t_tx + up + d)[:, None] - p
    qv, qq, vv, cc = q @ v, np.sum(q * q, axis=1), v @ v, C_M_S**2
    dn = (qv + np.sqrt(qv**2 + (cc - vv) * qq)) / (cc - vv)
    assert res.status == "ok"
    np.testing.assert_allclose(res.dt_up_s, up, rtol=1e-14)
    np.testing.assert_allclose(res.dt_down_s, dn, rtol=1e-13)
    assert np.all(np.abs(res.dt_down_s - res.dt_up_s) * C_M_S > 1.0)  # the motion shows
    # the midpoint tag: (t_tx + t_rx) / 2, and the truth is the distance at that epoch
    t_mid = t_tx + 0.5 * (up + d + dn)
    np.testing.assert_allclose(res.t_tag_s, t_mid, rtol=0, atol=1e-13)
    np.testing.assert_allclose(
        res.true_range_m, np.linalg.norm(r0 + v * t_mid[:, None] - p, axis=1), rtol=1e-14
    )


def test_midpoint_tag_beats_transmit_tag(vesta):
    _, tr, t, probe = vesta
    res = {tag: two_way_light_time(tr, probe, t, 0.01, tag) for tag in TIME_TAGS}
    mid = np.max(np.abs(res["midpoint"].tag_error_m))
    tx = np.max(np.abs(res["transmit"].tag_error_m))
    assert mid < 0.1 * MM
    assert tx > 10 * MM
    # transmit and receive tags err by the same amount, opposite sign (first order)
    np.testing.assert_allclose(
        res["transmit"].tag_error_m, -res["receive"].tag_error_m, atol=0.05 * tx
    )


def test_unknown_time_tag_lists_valid(vesta):
    _, tr, t, probe = vesta
    with pytest.raises(ValueError, match="midpoint"):
        two_way_light_time(tr, probe, t, 0.0, "bogus")


def test_zero_iterations_is_refused_not_a_crash():
    """iterations = 0 raised UnboundLocalError (found by the issue-17 audit)."""
    with pytest.raises(ValueError, match="iterations must be >= 1"):
        two_way_light_time(None, np.zeros(3), 10.0, iterations=0)


# --- issue 17: one iteration, convergence status, defaults, fields, dtypes --------------


def test_one_iteration_already_meets_brentq_and_reports_its_residual(vesta):
    """From its initial guess (the probe / orbiter frozen at the first epoch of the leg),
    one fixed-point update lands within |v|/c x (the update) ~ 1e-15 s of the root; the
    residual reported is that last update (~1e-9 s here), above the default 1e-15 s
    tolerance: not-converged, the message giving both. A tolerance equal to the residual
    is met ("unless it exceeds the tolerance")."""
    _, tr, t, probe = vesta
    res = two_way_light_time(tr, probe, t, 0.01, iterations=1)
    ref = np.array([_brentq_range(tr, probe[i], t[i], 0.01) for i in range(t.size)])
    np.testing.assert_allclose(res.dt_up_s, ref[:, 1], rtol=0, atol=5e-15)
    np.testing.assert_allclose(res.dt_down_s, ref[:, 2], rtol=0, atol=5e-15)
    assert res.iterations == 1 and 1e-12 < res.max_residual_s < 1e-7
    assert res.status == "not-converged"
    assert res.message == f"light-time residual {res.max_residual_s:.3g} s exceeds 1e-15 s"
    again = two_way_light_time(tr, probe, t, 0.01, iterations=1, tol_s=res.max_residual_s)
    assert again.status == "ok" and again.message == "light-time equations solved"
    assert again.max_residual_s == res.max_residual_s


def test_defaults_and_the_fields_of_the_result(vesta):
    """Default: no processing delay, three iterations, the midpoint tag; every field is
    the quantity its docstring names."""
    _, tr, t, probe = vesta
    w = tr.omega_rad_s
    res = two_way_light_time(tr, probe, t)
    assert (res.time_tag, res.iterations, res.status) == ("midpoint", 3, "ok")
    assert res.message == "light-time equations solved" and res.max_residual_s <= 1e-15
    assert res.delay_s.tolist() == [0.0] * t.size
    np.testing.assert_allclose(res.t_rx_s - res.t_tx_s, res.dt_up_s + res.dt_down_s, atol=1e-11)
    np.testing.assert_allclose(res.r_probe_b_m, probe, rtol=0, atol=0)
    np.testing.assert_allclose(res.r_orbiter_rx_i_m, tr.position_inertial(res.t_rx_s), atol=1e-6)
    np.testing.assert_allclose(res.r_orbiter_tx_b_m, tr.position(t), rtol=0, atol=1e-6)
    np.testing.assert_allclose(res.r_orbiter_rx_b_m, tr.position(res.t_rx_s), atol=1e-6)
    np.testing.assert_allclose(res.r_orbiter_tag_b_m, tr.position(res.t_tag_s), atol=1e-6)
    np.testing.assert_allclose(res.t_tag_s, 0.5 * (res.t_tx_s + res.t_rx_s), atol=1e-11)
    np.testing.assert_allclose(
        res.true_range_m, np.linalg.norm(tr.position(res.t_tag_s) - probe, axis=1), atol=1e-6
    )
    np.testing.assert_allclose(
        res.two_way_range_m, 0.5 * C_M_S * (res.dt_up_s + res.dt_down_s), rtol=1e-15
    )
    np.testing.assert_allclose(res.r_probe_i_m, rotate_z(probe, w * res.t1_s), atol=1e-6)


def test_each_time_tag_is_its_epoch(vesta):
    _, tr, t, probe = vesta
    d = np.linspace(0.0, 0.05, t.size)
    for tag, epoch in [
        ("transmit", lambda r: r.t_tx_s),
        ("receive", lambda r: r.t_rx_s),
        ("midpoint", lambda r: 0.5 * (r.t_tx_s + r.t_rx_s)),
    ]:
        res = two_way_light_time(tr, probe, t, d, tag)
        assert res.time_tag == tag and res.t_tag_s.dtype == np.float64
        np.testing.assert_allclose(res.t_tag_s, epoch(res), rtol=0, atol=1e-11)
        np.testing.assert_allclose(res.r_orbiter_tag_b_m, tr.position(epoch(res)), atol=1e-6)
        np.testing.assert_allclose(res.delay_s, d, rtol=0, atol=0)
        np.testing.assert_allclose(
            res.t_rx_s - res.t_tx_s, res.dt_up_s + d + res.dt_down_s, rtol=0, atol=1e-11
        )
        off = time_tag_offset_s(tag, res.dt_up_s, d, res.dt_down_s)
        np.testing.assert_allclose(off, epoch(res) - res.t_tx_s, rtol=0, atol=1e-11)
    with pytest.raises(ValueError) as err:
        time_tag_offset_s("bogus", 0.0, 0.0, 0.0)
    assert str(err.value) == "unknown time tag 'bogus'; valid: midpoint, receive, transmit"


def test_an_unknown_tag_is_refused_before_the_trajectory_is_evaluated(vesta):
    _, tr, _, probe = vesta
    with pytest.raises(ValueError, match=r"^unknown time tag 'bogus'; valid: midpoint, "):
        two_way_light_time(tr, probe[0], np.array([-1e9]), 0.0, "bogus")  # outside the orbit


def test_integer_inputs_act_as_their_float_values(vesta):
    body, tr, t, probe = vesta
    ti = np.round(t).astype(np.int64)
    pi = np.round(probe).astype(np.int32)  # ~250 km: squares above 2^31
    ref = two_way_light_time(tr, pi.astype(float), ti.astype(float), 0.0, "receive")
    res = two_way_light_time(tr, pi, ti, 0, "receive")
    for name in ("t_tx_s", "delay_s", "r_probe_b_m", "dt_up_s", "dt_down_s", "t_tag_s"):
        got, want = getattr(res, name), getattr(ref, name)
        assert got.dtype == np.float64, name
        np.testing.assert_array_equal(got, want)
    assert res.status == "ok"


def test_no_epochs_give_empty_results(vesta):
    _, tr, _, probe = vesta
    res = two_way_light_time(tr, probe[0], np.array([]))
    assert res.status == "ok" and res.max_residual_s == 0.0
    assert res.dt_up_s.shape == (0,) and res.r_orbiter_rx_i_m.shape == (0, 3)
