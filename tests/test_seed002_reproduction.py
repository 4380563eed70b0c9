"""Seed 002 reproduced end to end (quick mode): the files, the paper's direction-of-effect
claims, and the bounds beside the estimates.

One quick run of :func:`run_seed002` (about 45 s with the truth's derivation) feeds every
test. Claims checked (seed 002, sections IV.A-C): with the Sun unmodelled, mu's error
grows with the orbit radius past the sphere of influence; lower position noise gives lower
coefficient errors; 35 km beats 50 km; the UKF converges at least as fast as the EKF. The
bound checks: an error with every force modelled sits at the Cramér-Rao bound, a filter's
sigma is never below it, the linear bias predicts what an unmodelled Sun does, normal
points carry the 1-Hz information, and the stacked finite differences equal the
variational equations. The sweeps of the choices the paper leaves open: the a priori of the
coefficients (the data's bound is the prior's own, a prior can only tighten it, the
determined degrees ignore a loose prior, a tight one returns its own 0) and the truth (two
meshes' fields agree at low degree, and the filter recovers each to its bound).
"""

import math

import numpy as np
import pandas as pd
import pytest

from relaysim.experiments.seed002.arc_information import arc_information, predict
from relaysim.experiments.seed002.eros_case import (
    MU_M3_S2,
    TRUTH_DEGREE,
    circular_state,
    field_forces,
    mesh_truth_field,
    sun_numbers,
    truncated,
    truth_field,
)
from relaysim.experiments.seed002.filter_trade import eros_body
from relaysim.experiments.seed002.plan import ALT_TRUTH_MESH, COEF_BASE
from relaysim.experiments.seed002.reproduce002 import run_seed002
from relaysim.physics.dynamics import Dynamics
from relaysim.physics.fields import FieldSource, inspect_source, real_field
from relaysim.physics.real_bodies import bundled_file


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("seed002")
    return out, run_seed002(out, quick=True)


def test_every_table_and_figure_is_written_with_the_papers_values(quick):
    out, res = quick
    for name, df in res["tables"].items():
        path = out / f"seed002_{name}.csv"
        assert path.exists() and not df.empty, name
        assert len(pd.read_csv(path)) == len(df)
    for f in res["figures"]:
        assert (out / f).stat().st_size > 10_000, f
    head = res["tables"]["headlines"]
    assert head.verdict.str.len().min() > 10
    assert head.paper_value.notna().sum() >= 8
    for q in head.quantity:
        assert q in res["readme"]
    assert "paper_value" in res["tables"]["fig7_degrees"]
    assert res["timings"]["total_s"] < 90.0  # quick mode: well under a minute of runs


def test_an_unmodelled_sun_biases_mu_more_the_farther_past_the_sphere_of_influence(quick):
    mf = quick[1]["tables"]["fig3_fig4_mu_final"]
    fig3 = mf[mf.run.str.startswith("fig3")]
    un = fig3[fig3.filter_extras == ""].sort_values("radius_km")
    mo = fig3[fig3.filter_extras == "sun"].sort_values("radius_km")
    err = np.abs(un.mu_rel_error.to_numpy())
    assert np.all(np.diff(err) > 0)  # grows with radius
    soi_km = sun_numbers()["soi_m"] / 1e3
    outside = un.radius_km.to_numpy() > soi_km
    assert outside.any() and (~outside).any()
    # past the SOI the unmodelled Sun dominates: > 3 filter sigma and > 10x the modelled run
    assert np.all(err[outside] > 3 * un.mu_rel_sigma.to_numpy()[outside])
    assert np.all(err[outside] > 10 * np.abs(mo.mu_rel_error.to_numpy())[outside])
    assert err[-1] > 0.05  # 1500 km: tens of per cent (measured 19.6 %)
    assert err[0] < 1e-3  # inside the SOI the estimate stays good (0.012 %)


def test_with_every_force_modelled_mu_sits_at_its_bound_and_no_sigma_is_below_it(quick):
    mf = quick[1]["tables"]["fig3_fig4_mu_final"]
    mo = mf[mf.filter_extras != ""]
    assert np.all(np.abs(mo.mu_rel_error) < 4 * mo.crlb_apriori_rel)
    assert np.all(np.abs(mo.mu_rel_error) < 1e-3)  # seed 002 Fig. 4(b): well below 0.1 %
    assert np.all(mf.mu_rel_sigma >= 0.99 * mf.crlb_apriori_rel)
    coef = quick[1]["tables"]["fig6_coefficients"]
    assert np.all(coef.sigma >= 0.98 * coef.crlb_apriori)


def test_the_linear_bias_predicts_the_unmodelled_suns_error(quick):
    mf = quick[1]["tables"]["fig3_fig4_mu_final"]
    un = mf[(mf.filter_extras == "") & mf.outside_soi]
    np.testing.assert_allclose(un.bias_model_rel, un.mu_rel_error, rtol=0.1)


def test_lower_position_noise_gives_lower_coefficient_errors(quick):
    deg = quick[1]["tables"]["fig6_degrees"]
    by = {float(r.split("_")[-1][:-1]): g.set_index("n") for r, g in deg.groupby("run")}
    sig = sorted(by, reverse=True)  # 1000, 100, 10 m
    for hi, lo in zip(sig[:-1], sig[1:], strict=True):
        # the degrees the noisier data determine (bound < 30 %): ten times less noise,
        # at least three times smaller errors (the bound scales with sigma)
        det = by[hi].index[by[hi].rms_rel_crlb_apriori < 0.3]
        assert len(det), hi
        for n in det:
            assert by[lo].rms_rel_error[n] < by[hi].rms_rel_error[n] / 3, (hi, lo, n)
        # and no fewer degrees are determined with less noise
        assert (by[lo].rms_rel_crlb_apriori < 0.3).sum() >= len(det)


def test_35_km_beats_50_km_at_the_same_arc_and_with_its_longer_one(quick):
    d = quick[1]["tables"]["fig7_degrees"]
    a = d[d.run == "fig7a_50km"].set_index("n")
    b = d[d.run == "fig7b_35km"]
    same = b[b.at_s == a.at_s.iloc[0]].set_index("n")
    longer = b[b.at_s == b.at_s.max()].set_index("n")
    assert len(same) == len(a) and longer.at_s.iloc[0] > a.at_s.iloc[0]
    assert np.all(same.rms_rel_error < a.rms_rel_error)
    assert np.all(same.rms_rel_sigma < a.rms_rel_sigma)
    assert np.all(longer.rms_rel_sigma < same.rms_rel_sigma)


def test_the_ukf_converges_at_least_as_fast_as_the_ekf(quick):
    tr = quick[1]["tables"]["fig5_trade"].set_index("filter")
    assert (tr.status == "ok").all()
    # 0.1 % in mu from seed 002's initial errors (1 m/s per axis, 100 m, 0.31 % in mu);
    # 2000 s is the seed-to-seed scatter of the crossing on the same data
    assert tr.loc["ukf", "t_conv_0.001_s"] <= tr.loc["ekf", "t_conv_0.001_s"] + 2000.0
    assert tr.loc["ukf", "mu_rel_sigma"] <= 1.01 * tr.loc["ekf", "mu_rel_sigma"]
    for f in ("ekf", "ukf"):
        assert abs(tr.loc[f, "mu_rel_error"]) < 3 * tr.loc[f, "mu_rel_sigma"]
        assert tr.loc[f, "position_error_m"] < 5.0


def test_normal_points_carry_the_information_of_1_hz_data(quick):
    rc = quick[1]["tables"]["rate_check_bounds"]
    mu = rc[(rc.component == "mu")]
    assert len(mu) == 1 and abs(mu.ratio.iloc[0] - 1.0) < 0.02  # measured 0.4 %
    rf = quick[1]["tables"]["rate_check_filter"]
    assert np.ptp(rf.mu_rel_sigma) < 0.1 * rf.mu_rel_sigma.mean()
    assert np.all(np.abs(rf.mu_rel_error) < 3 * rf.mu_rel_sigma)


def test_stacked_differences_give_the_variational_information(quick):
    field = truncated(truth_field(), 4)
    dyn = Dynamics(field_forces(field, "rotating"), 3.3244e-4)
    names = ("mu", "C_2_0", "C_2_2", "S_3_3")
    y0 = circular_state(45e3, "polar")
    x0 = np.concatenate([y0, [MU_M3_S2, field.cbar[2, 0], field.cbar[2, 2], field.sbar[3, 3]]])
    epochs = np.arange(600.0, 6 * 3600.0 + 1.0, 600.0)
    got = {m: arc_information(dyn, x0, names, epochs, 0.4, method=m) for m in ("stm", "fd")}
    np.testing.assert_allclose(got["fd"].reference_m, got["stm"].reference_m, rtol=0, atol=1e-3)
    p0 = np.diag([1e4] * 3 + [1e-4] * 3 + [1e8, 1e-2, 1e-2, 1e-2])
    names6 = ("x", "y", "z", "vx", "vy", "vz") + names
    b = {m: predict(i, p0, np.zeros(10), names6) for m, i in got.items()}
    np.testing.assert_allclose(b["fd"].crlb_apriori, b["stm"].crlb_apriori, rtol=1e-3)
    assert b["stm"].crlb_apriori[6] < 0.01 * math.sqrt(p0[6, 6])  # the arc determines mu


def test_the_sweeps_of_the_a_priori_and_the_truth_are_written(quick):
    out, res = quick
    for name in ("sweep_apriori", "sweep_truth"):
        df = pd.read_csv(out / f"seed002_{name}.csv")
        assert len(df) and len(df) == len(res["tables"][name]), name
        assert f"seed002_{name}.csv" in res["readme"]
    ap = res["tables"]["sweep_apriori"]
    assert (ap.status == "ok").all() and ap.sigma_c0.nunique() >= 3
    # the sweep's Figs 6-8 point is Fig. 6's own run, not a second run of it
    assert list(ap[ap.sigma_c0 == COEF_BASE.sigma_c0].run.unique()) == ["fig6_sigma_10m"]
    assert ap.run.nunique() == ap.sigma_c0.nunique()


def test_the_data_bound_ignores_the_prior_and_the_prior_can_only_tighten_it(quick):
    ap = quick[1]["tables"]["sweep_apriori"]
    data = ap.pivot(index="n", columns="sigma_c0", values="rms_rel_crlb_data")
    assert np.all(data.max(axis=1) / data.min(axis=1) - 1 < 0.01)  # the data's information
    # (P0^-1 + J)^-1 <= P0 and <= J^-1 per coefficient, so also as RMS per degree
    # (0.1 % for the rounding of inverting a J conditioned like degree 6's)
    assert np.all(ap.rms_rel_crlb_apriori <= 1.001 * ap.rms_rel_prior)
    assert np.all(ap.rms_rel_crlb_apriori <= 1.001 * ap.rms_rel_crlb_data)


def test_where_the_data_determine_a_degree_a_loose_prior_does_not_move_its_error(quick):
    ap = quick[1]["tables"]["sweep_apriori"]
    ref = ap[ap.sigma_c0 == COEF_BASE.sigma_c0].set_index("n")
    det = ref.index[ref.rms_rel_crlb_data < 0.01]  # the data alone: better than 1 %
    assert len(det)
    for n in det:
        g = ap[ap.n == n]
        # the priors that neither inform (share < 10 %) nor pull (< 0.3 of the bound) this
        # degree: on the same noise the estimates differ only by those pulls
        free = g[g.carried_by == "data"]
        assert len(free) >= 3, n
        change = np.abs(free.rms_rel_error - ref.rms_rel_error[n])
        assert np.all(change < 0.5 * ref.rms_rel_crlb_data[n]), (n, change.max())


def test_a_prior_tighter_than_the_coefficients_returns_its_own_zero_unnoticed(quick):
    ap = quick[1]["tables"]["sweep_apriori"]
    # where the a priori's linear pull is 10x the bound, the error is that pull (the noise
    # adds at most ~1/10 of it); the filter's sigma (at the bound) does not see it
    tight = ap[ap.rms_rel_bias_prior > 10 * ap.rms_rel_crlb_apriori]
    assert len(tight) >= 3 and tight.sigma_c0.max() < COEF_BASE.sigma_c0
    np.testing.assert_allclose(tight.rms_rel_error, tight.rms_rel_bias_prior, rtol=0.2)
    assert np.all(tight.rms_rel_error > 10 * tight.rms_rel_sigma)


def test_the_two_meshes_truths_agree_and_the_filter_recovers_each_to_its_bound(quick):
    tt = quick[1]["tables"]["sweep_truth"]
    assert (tt.status == "ok").all() and set(tt.facets) == {7790, 1708}
    a = tt[tt.facets == 7790].set_index("n")
    b = tt[tt.facets == 1708].set_index("n")
    # the same body, constant density, at ~0.5 km and ~1 km resolution: its large-scale
    # shape (degrees 2-4) agrees to a few per cent; but the two truths are not the same
    low = a.index <= 4
    assert np.all(a.rms_rel_truth_difference[low] < 0.05)
    assert 0.001 < a.rms_rel_truth_difference[2] < 0.02
    for d in (a, b):  # degree 2 is determined on either truth
        assert d.rms_rel_error[2] < 4 * d.rms_rel_crlb_apriori[2]
    # same noise, same geometry: where the data determine a degree the error is the noise's,
    # whichever truth (the errors differ by < 0.1 of the bound), so the estimates carry
    # the truths' difference
    det = a.index[a.rms_rel_crlb_data < 0.3]
    assert len(det) >= 2
    assert np.all(a.rms_rel_error_difference[det] < 0.1 * a.rms_rel_crlb_apriori[det])
    np.testing.assert_allclose(a.rms_rel_estimate_difference[2], a.rms_rel_truth_difference[2],
                               rtol=0.1)  # fmt: skip


def test_the_second_truth_is_derived_as_the_first_only_at_the_first_ones_radius():
    src = FieldSource("harmonics", shape_file=bundled_file(ALT_TRUTH_MESH), degree=TRUTH_DEGREE)
    own = real_field(inspect_source(src), eros_body())  # truth_field's route, own radius
    same = mesh_truth_field(ALT_TRUTH_MESH, own.radius_m)
    np.testing.assert_allclose(same.cbar, own.cbar, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(same.sbar, own.sbar, rtol=1e-12, atol=1e-18)
    assert same.mu_m3_s2 == own.mu_m3_s2 == MU_M3_S2
    # at another reference radius the exterior coefficients scale as (R_own / R)^n
    at = mesh_truth_field(ALT_TRUTH_MESH, truth_field().radius_m)
    assert at.radius_m != own.radius_m
    scale = (own.radius_m / at.radius_m) ** np.arange(TRUTH_DEGREE + 1)[:, None]
    np.testing.assert_allclose(at.cbar, own.cbar * scale, rtol=1e-10, atol=1e-18)
    np.testing.assert_allclose(at.sbar, own.sbar * scale, rtol=1e-10, atol=1e-18)
