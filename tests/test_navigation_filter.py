"""The navigation filter on a real run's relay ranges (issue 14, items 1-2, estimation side).

One day at Gaspra (seed 003's Table 1 body, c20c22 field, and its relay orbit) with
ranging-orbiter.toml's four probes (a triangle with one at the centre, on the -y face),
ranged round-robin every 60 s (620 ranges in the day, in six passes with gaps of
1.5-2.3 h), sigma 0.316 m. The scenario's runs are made once per module; the filters
consume ``result.ranging.ranges`` offline. Every number quoted below was measured with
this module's settings (scenario seed 7, filter seed 0).
"""

import dataclasses

import numpy as np
import pytest
from navigation_cases import GASPRA_RANGING, column, make_filter, probe_errors, ranges_of, run

from relaysim.estimation.observables import RelayRange
from relaysim.output.navigation_tables import filter_vs_fixes, navigation_frame
from relaysim.physics.constants import C_M_S
from relaysim.physics.trajectory import inertial_to_body
from relaysim.scenario.load import load_scenario_path

_run, _ranges, _filter, _column, _probe_errors = run, ranges_of, make_filter, column, probe_errors

DELAY_OFFSET_S = 1e-6
"""The probes' true delay minus the d0 the orbiter assumes: ranges read c d / 2 = 150 m long."""


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("nav") / "ranging-gaspra.toml"
    path.write_text(GASPRA_RANGING)
    return load_scenario_path(str(path))


@pytest.fixture(scope="module")
def round_robin(scenario):
    res = _run(scenario)
    assert scenario.ranging.schedule == "round-robin"
    return res


@pytest.fixture(scope="module")
def offset_run(scenario):
    rg = dataclasses.replace(scenario.ranging, processing_delay_offset_s=DELAY_OFFSET_S)
    return _run(dataclasses.replace(scenario, ranging=rg))


def _rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


@pytest.fixture(scope="module")
def orbiter_only(scenario, round_robin):
    return _filter(scenario, round_robin).run(_ranges(round_robin))


def test_midpoint_tag_geometric_range_equals_light_time(scenario, round_robin):
    ranges = _ranges(round_robin)
    assert len(ranges) == 620
    # The records: c (t_rx - t_tx - d) / 2 against the geometric range at the tag. Measured
    # 2.1 mm at most (mean 4e-5 m): the resolution of the absolute time tags (eps(8e4 s)
    # = 1.5e-11 s is 2 mm of range), 1 % of sigma.
    lt = np.array([C_M_S * (r.t_rx_s - r.t_tx_s - r.delay_s) / 2 - r.true_range_m for r in ranges])
    assert np.max(np.abs(lt)) < 0.01
    # The model: the light-time solution at the true state against the instantaneous
    # geometric range (the filter's prediction): measured 1.1e-11 m at most.
    nf = _filter(scenario, round_robin)
    p = nf.probes["p4"]
    geo = RelayRange(p, frame="rotating", omega_rad_s=scenario.body.omega_rad_s)
    light = RelayRange(p, frame="rotating", omega_rad_s=scenario.body.omega_rad_s, light_time=True)
    for r in ranges[::60]:
        x = nf.true_state(r.t_tag_s)
        assert abs(light.predict(r.t_tag_s, x)[0] - geo.predict(r.t_tag_s, x)[0]) < 1e-8


def _first_pass_end(ranges):
    """Index of the first range after the first gap of more than an hour (80 here)."""
    return int(np.argmax(np.diff([r.t_tag_s for r in ranges]) > 3600.0)) + 1


def test_orbiter_filter_beats_simultaneous_fixes(scenario, round_robin, orbiter_only):
    sim = _run(dataclasses.replace(scenario, ranging=dataclasses.replace(
        scenario.ranging, schedule="simultaneous")))  # fmt: skip
    fixes = sim.tables["fixes"]
    fixes = fixes[(fixes["target"] == "relay") & (fixes["status"] == "ok")]
    gn_rms = _rms(fixes["error_m"])
    out = orbiter_only
    nav = navigation_frame({"relay": out})
    vs = filter_vs_fixes(nav, None).iloc[0]
    err, sig = _column(out, "position_error_m"), _column(out, "position_sigma_m")
    k = _first_pass_end(_ranges(round_robin))
    # Measured (EKF with the range's curvature, q = 0, rotating frame): 484 ok Gauss-Newton
    # fixes of RMS 4.63 m (simultaneous schedule, same geometry); the EKF on the 620
    # round-robin ranges 3.73 m RMS over every update, the first from the a priori (52.8
    # m after the first range) included - a figure of the a-priori draw, so the
    # comparison is from where the filter has settled (position sigma below a tenth of
    # the first update's, as a fix is counted once it passed its checks): 600 s in,
    # 0.72 m RMS from there; 0.39 m after the first pass (80 ranges, 1.3 h), final 0.18 m.
    # |error| within 3 sqrt(trace P_rr) at 100 % of updates. Over 12 draws of noise and
    # a priori (tests/test_navigation_ensemble.py) the all-update RMS is 3.8-27.6 m.
    assert out.status == "ok" and len(out.records) == 620 and out.n_edited == 0
    assert len(fixes) > 400 and vs.filter_rms_settled_m < gn_rms
    assert vs.filter_settled_from_s - out.records[0].t_s < 1800.0
    assert _rms(err[k:]) < gn_rms / 5.0
    assert np.mean(err <= 3.0 * sig) >= 0.95
    assert out.observability.status == "ok" and out.observability.rank == 6


@pytest.fixture(scope="module")
def joint(scenario, round_robin):
    opts = dict(filter="ukf", estimate=("probe_positions",), a_priori_probe_sigma_m=100.0)
    return _filter(scenario, round_robin, **opts).run(_ranges(round_robin))


def test_joint_orbiter_and_probes_converge(joint):
    # The curve (UKF, alpha 0.5; this draw): probe position errors p1..p4 [m] at hours
    # after t0 (3D; a priori 100 m per axis, 173 m 3D):
    #   1 h: 49 66 66 54;  4 h: 35 31 33 34;  10 h: 1.18 0.94 1.16 1.08;
    #   14 h: 0.25 0.25 0.21 0.13;  18 h: 0.39 0.40 0.35 0.43;  21.4 h: 0.45 0.41 0.39 0.48.
    # Its consistency over
    # an ensemble of draws: tests/test_navigation_ensemble.py.
    out = joint
    assert out.status == "ok" and len(out.names) == 18 and out.n_edited == 0
    assert np.all(_probe_errors(out.records[10]) > 10.0)  # from the a priori
    assert np.all(out.observability.bound_sigma[6:] < 0.2)
    assert np.all(_probe_errors(out.records[-1]) < 1.0)
    assert (out.records[-1].t_s - out.records[0].t_s) / 3600.0 < 24.0


def test_transponder_delay_estimated_and_unmodelled(scenario, offset_run):
    ranges = _ranges(offset_run)
    # As a state (a priori 0 +- 1 us, truth 1 us): measured error 0.33 ns, sigma 0.097 ns
    # (3.4 sigma: the first pass, 150 m of range unexplained, is taken by the linearised
    # update; with q = 1e-12 the sigma was 0.27 ns and the error 0.16 ns), 0.05 m of
    # range, 300 times inside the 0.1 us asked for.
    nf = _filter(scenario, offset_run, delay_s=DELAY_OFFSET_S, estimate=("transponder_delay",))
    out = nf.run(ranges)
    err = out.records[-1].parameter_errors["transponder_delay"]
    assert abs(err) <= 0.1e-6 and abs(err) < 5.0 * out.records[-1].sigma[6]

    modelled_rms = _rms(_column(out, "position_error_m"))
    # Left unmodelled: the ranges against the filter's model at the true state read
    # c d / 2 = 149.896 m long (measured mean 149.853 m, the noise's mean -0.044 m in this
    # draw); the filter, taking them as they are, edits 580 of 620 and its RMS position
    # error is 9.6 km.
    nf = _filter(scenario, offset_run)
    resid = [r.measured_range_m - nf.models[r.probe].predict(r.t_tag_s, nf.true_state(r.t_tag_s))[0]
             for r in ranges]  # fmt: skip
    sigma_mean = scenario.ranging.range_sigma_m / np.sqrt(len(ranges))
    assert abs(np.mean(resid) - C_M_S * DELAY_OFFSET_S / 2) < 4.0 * sigma_mean
    unmodelled = nf.run(ranges)
    assert unmodelled.n_edited > len(ranges) // 2
    assert _rms(_column(unmodelled, "position_error_m")) > 10.0 * modelled_rms


def test_observability_names_the_unseen_states(scenario, round_robin, offset_run):
    # Probe positions estimated over the first 30 min: p2 is not ranged yet, so its three
    # states are unobservable; with the a priori every state is bounded. Measured: rank 13
    # of 18, unobservable z, p2_x, p2_y, p2_z - beside p2, the common translation of the
    # orbiter and the probes, which the ranges do not see and the field's gradient has
    # not shown in 30 min. (Linearised at each range's own estimate, as the filter flew
    # it, the rank came out 15: relinearising adds information the data do not have.)
    ranges = [r for r in _ranges(round_robin) if r.t_tag_s < _ranges(round_robin)[0].t_tag_s + 1740]
    assert "p2" not in {r.probe for r in ranges}
    out = _filter(scenario, round_robin, estimate=("probe_positions",)).run(ranges)
    obs = out.observability
    assert obs.status == "rank-deficient" and obs.rank <= 15
    assert {"p2_x", "p2_y", "p2_z"} <= set(obs.unobservable)
    assert obs.rank_with_apriori == 18 and np.isfinite(obs.condition_with_apriori)
    assert np.allclose(obs.bound_sigma[9:12], 100.0)  # p2: the a priori alone
    # Delay and bias both states: c d / 2 + b, one direction the data cannot split
    # (rank 7 of 8); the weakest direction is -0.71 transponder_delay + 0.71 range_bias.
    early = [r for r in _ranges(offset_run) if r.t_tag_s < _ranges(offset_run)[0].t_tag_s + 7200]
    nf = _filter(scenario, offset_run, delay_s=DELAY_OFFSET_S,
                 estimate=("transponder_delay", "range_bias"))  # fmt: skip
    obs = nf.run(early).observability
    assert obs.status == "rank-deficient" and obs.rank == 7
    assert set(obs.weakest) == {"transponder_delay", "range_bias"}
    assert obs.weakest["transponder_delay"] * obs.weakest["range_bias"] < 0.0


def _body_positions(out, omega_rad_s):
    x = np.array([r.x[:6] for r in out.records])
    if out.frame == "inertial":
        x = inertial_to_body(x, _column(out, "t_s"), omega_rad_s)
    return x[:, :3]


def test_filters_and_frames_agree(scenario, round_robin, orbiter_only):
    ranges = _ranges(round_robin)
    omega = scenario.body.omega_rad_s
    ref = orbiter_only
    k = _first_pass_end(ranges)
    ref_r, ref_sig = _body_positions(ref, omega), _column(ref, "position_sigma_m")
    ref_rms = _rms(_column(ref, "position_error_m")[k:])
    for f, frame in (("ukf", "rotating"), ("ekf", "inertial"), ("ukf", "inertial")):
        out = _filter(scenario, round_robin, filter=f, frame=frame).run(ranges)
        assert out.status == "ok" and len(out.records) == len(ranges), (f, frame)
        # Measured against the rotating EKF, every epoch, |dr| over both position sigmas
        # in quadrature: at most 0.65 (UKF rotating), 0.25 (EKF inertial), 0.65 (UKF
        # inertial); the final states per axis within 0.02, 0.10, 0.11 of the EKF's sigma.
        # RMS errors over the day 3.79, 4.70, 5.05 m (the
        # inertial a-priori draw starts 62 m off, not 53); after the first pass 0.50,
        # 0.52, 0.51 m (rotating EKF 0.52 m).
        dr = np.linalg.norm(_body_positions(out, omega) - ref_r, axis=1)
        both = np.hypot(ref_sig, _column(out, "position_sigma_m"))
        assert np.all(dr < both), (f, frame)
        err = _column(out, "position_error_m")
        assert abs(_rms(err[k:]) - ref_rms) < 0.1 * ref_rms, (f, frame)


def test_time_order_and_orbiter_checked(scenario, round_robin):
    ranges = _ranges(round_robin)
    nf = _filter(scenario, round_robin)
    rec = nf.update(ranges[5])
    assert rec.probe == ranges[5].probe and rec.t_s == ranges[5].t_tag_s
    with pytest.raises(ValueError, match=r"range to 'p\d' at t = .* before the filter's epoch"):
        nf.update(ranges[4])
    with pytest.raises(ValueError, match="of orbiter 'other'"):
        nf.update(dataclasses.replace(ranges[6], orbiter="other"))
    with pytest.raises(ValueError, match="unknown probe"):
        nf.update(dataclasses.replace(ranges[6], probe="p9"))


def test_a_priori_draw_and_nominal_delay(scenario, round_robin):
    nf = _filter(scenario, round_robin, delay_s=DELAY_OFFSET_S, seed=3,
                 estimate=("mu", "transponder_delay"))  # fmt: skip
    assert nf.names[6:] == ("mu", "transponder_delay")
    truth = nf.true_state(nf.t0_s)
    sigma = np.sqrt(np.diag(nf.p0))
    z = (nf.x0 - truth) / sigma
    expected = np.random.default_rng(3).standard_normal(8)
    assert np.allclose(z[:7], expected[:7], atol=1e-9)
    assert nf.x0[7] == 0.0 and truth[7] == DELAY_OFFSET_S  # a priori: the nominal d0
    assert sigma[6] == pytest.approx(0.01 * truth[6])
