"""Two-way light time against an independent scalar root-finder (brentq) at Vesta."""

import numpy as np
import pytest
from scipy.optimize import brentq

from relaysim.physics.body import CATALOGUE
from relaysim.physics.constants import C_M_S
from relaysim.physics.gravity import gravity_model
from relaysim.physics.lighttime import TIME_TAGS, two_way_light_time
from relaysim.physics.propagate import normalized_to_si, osculating_period_s, propagate
from relaysim.physics.trajectory import rotate_z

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


@pytest.mark.parametrize("delay_s", [0.0, 0.01])
def test_two_way_range_matches_brentq_to_1mm(vesta, delay_s):
    _, tr, t, probe = vesta
    res = two_way_light_time(tr, probe, t, delay_s)
    assert res.status == "ok"
    ref = np.array([_brentq_range(tr, probe[i], t[i], delay_s)[0] for i in range(t.size)])
    assert np.max(np.abs(res.two_way_range_m - ref)) < 1 * MM
    # epochs: t_rx - t_tx = dt_up + d + dt_down (to the resolution of absolute times)
    np.testing.assert_allclose(res.t_rx_s - res.t_tx_s - delay_s, 2 * ref / C_M_S, atol=1e-9)


def test_rotation_matters_at_vesta(vesta):
    """A probe frozen in inertial space during the exchange is off by >> 1 mm."""
    _, tr, t, probe = vesta
    w = tr.omega_rad_s
    ref = np.array([_brentq_range(tr, probe[i], t[i], 0.0)[0] for i in range(t.size)])
    no_rot = []
    for i in range(t.size):
        r_p = rotate_z(probe[i], w * t[i])  # inertial position frozen at t_tx
        r_o = tr.position_inertial(t[i])
        up = brentq(
            lambda s, r_o=r_o, r_p=r_p: np.linalg.norm(r_p - r_o) - C_M_S * s, 0, 0.1, xtol=1e-16
        )
        dn = brentq(
            lambda s, i=i, r_p=r_p, up=up: (
                np.linalg.norm(tr.position_inertial(t[i] + up + s) - r_p) - C_M_S * s
            ),
            0,
            0.1,
            xtol=1e-16,
        )
        no_rot.append(0.5 * C_M_S * (up + dn))
    err = np.abs(np.array(no_rot) - ref)
    assert np.max(err) > 10 * MM  # surface speed ~90 m/s x ~1.4 ms light time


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
