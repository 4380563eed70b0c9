"""Acquisition-time what-if: acquire_windows and the fitted t_acq on windows whose answer
is known in closed form."""

import numpy as np
import pandas as pd
import pytest

from relaysim.experiments.seed003.relay_whatif import relay_loss_whatif
from relaysim.network.contacts import acquire_windows


def test_acquire_windows_shortens_each_window_and_drops_short_ones():
    w = np.array([[0.0, 10.0], [20.0, 23.0], [30.0, 40.0]])
    np.testing.assert_array_equal(acquire_windows(w, 4.0), [[4.0, 10.0], [34.0, 40.0]])
    np.testing.assert_array_equal(acquire_windows(w, 0.0), w)
    with pytest.raises(ValueError, match="acquisition_s"):
        acquire_windows(w, -1.0)


def _run_tables(period_s, length_s, n, offset_s=0.0):
    starts = np.arange(n) * period_s
    contacts = pd.DataFrame(
        {
            "orbiter": "relay",
            "probe": np.repeat(["a", "b"], n),
            "start_s": np.concatenate([starts, starts + offset_s]),
            "end_s": np.concatenate([starts + length_s, starts + offset_s + length_s]),
        }
    )
    contacts["duration_s"] = contacts.end_s - contacts.start_s
    vis = pd.DataFrame({"probe": ["a", "b"], "mean_range_visible_m": [0.0, 0.0]})
    orbit = pd.DataFrame({"end_s": [n * period_s]})
    return {"contacts": contacts, "visibility": vis, "orbit": orbit}


def test_fitted_acquisition_time_matches_the_closed_form():
    """Two probes with the same windows of length L: both hops open together, so after
    t_acq the relay carries rate x (L - t_acq) per window and the ratio is 1 - t_acq / L;
    a paper ratio r needs t_acq = (1 - r) L, an overhead eta = 1 - r."""
    period, length, n, link = 1000.0, 400.0, 50, 1e5
    tables = _run_tables(period, length, n)
    p = length / period
    r_paper = 0.97
    net = pd.DataFrame(
        {
            "scenario": "s",
            "src": ["a", "b"],
            "dst": ["b", "a"],
            "link_rate_bps": link,
            "approx_min_p_rate_bps": link * p,
            "paper_value": r_paper * link * p,
            "paper_link_x_min_p_bps": link * p,
        }
    )
    out = relay_loss_whatif({"s": tables}, net, xtol_s=1e-3).iloc[0]
    assert out.ours_ratio == pytest.approx(1.0, abs=1e-12)
    assert out.t_acq_fit_s == pytest.approx((1 - r_paper) * length, abs=2e-3)
    assert out.overhead_fit == pytest.approx(1 - r_paper, rel=1e-12)
    assert out.ratio_at_common_overhead == pytest.approx(r_paper, rel=1e-12)
    assert out.ratio_at_common_t_acq == pytest.approx(r_paper, abs=1e-5)


def test_acquire_windows_edge_cases():
    # a window exactly as long as the acquisition time leaves nothing usable; integer
    # input gives the (K, 2) float windows of a contact plan; a flat list is (K, 2)
    w = np.array([[0, 10], [20, 24], [30, 40]])
    got = acquire_windows(w, 4)
    assert got.dtype == float
    np.testing.assert_array_equal(got, [[4.0, 10.0], [34.0, 40.0]])
    np.testing.assert_array_equal(acquire_windows([0.0, 10.0, 20.0, 30.0], 1.5),
                                  [[1.5, 10.0], [21.5, 30.0]])  # fmt: skip
    assert acquire_windows(np.zeros((0, 2)), 3.0).shape == (0, 2)
    with pytest.raises(ValueError, match="acquisition_s"):
        acquire_windows(w, float("nan"))


def test_clip_windows_cuts_at_the_end_and_drops_what_is_left_empty():
    from relaysim.network.contacts import clip_windows

    w = np.array([[0, 10], [20, 30], [40, 50]])
    got = clip_windows(w, 25)
    assert got.dtype == float
    np.testing.assert_array_equal(got, [[0.0, 10.0], [20.0, 25.0]])  # [25, 25] is gone
    np.testing.assert_array_equal(clip_windows(w, 40.0), [[0, 10], [20, 30]])
    np.testing.assert_array_equal(clip_windows([0.0, 10.0, 20.0, 30.0], 100.0),
                                  [[0, 10], [20, 30]])  # fmt: skip
    assert clip_windows(np.zeros((0, 2)), 5.0).shape == (0, 2)
