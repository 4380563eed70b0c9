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

from relaysim.estimation.consistency import chi2_band
from relaysim.estimation.navigation import NavigationFilter, effective_range_sigma_m
from relaysim.estimation.navigation_config import NavigationConfig
from relaysim.estimation.observables import RelayRange
from relaysim.physics.constants import C_M_S
from relaysim.physics.trajectory import inertial_to_body
from relaysim.runner.run import run_scenario
from relaysim.scenario.load import load_scenario_path

GASPRA_RANGING = """
name = "ranging-gaspra"
description = "ranging-orbiter.toml's probes at Gaspra, one day, round-robin."
seed = 7
duration_days = 1

[body]
catalogue = "gaspra"

[[orbiters]]
name = "relay"
state_normalized = [0.0, 1.25, 0.0, 2.95, 0.0, 1.65]   # gaspra.toml's relay orbit

[[probes]]
name = "p1"
lat_deg = -4.03
lon_deg = -65.38

[[probes]]
name = "p2"
lat_deg = -25.30
lon_deg = -102.31

[[probes]]
name = "p3"
lat_deg = 17.24
lon_deg = -102.31

[[probes]]
name = "p4"
lat_deg = -4.03
lon_deg = -90.0

[ranging]
interval_s = 60.0
range_sigma_m = 0.316
schedule = "round-robin"
time_tag = "midpoint"

[relay]
matrix = false
"""

DELAY_OFFSET_S = 1e-6
"""The probes' true delay minus the d0 the orbiter assumes: ranges read c d / 2 = 150 m long."""


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("nav") / "ranging-gaspra.toml"
    path.write_text(GASPRA_RANGING)
    return load_scenario_path(str(path))


def _run(sc):
    res = run_scenario(sc, plots=False)
    assert res.trajectories["relay"].status == "ok"
    return res


@pytest.fixture(scope="module")
def round_robin(scenario):
    res = _run(scenario)
    assert scenario.ranging.schedule == "round-robin"
    return res


@pytest.fixture(scope="module")
def offset_run(scenario):
    rg = dataclasses.replace(scenario.ranging, processing_delay_offset_s=DELAY_OFFSET_S)
    return _run(dataclasses.replace(scenario, ranging=rg))


def _ranges(res):
    return [r for r in res.ranging.ranges if r.orbiter == "relay"]


def _filter(sc, res, t0_s=None, probes=None, delay_s=0.0, bias_m=0.0, **options):
    traj = res.trajectories["relay"]
    ranges = _ranges(res)
    sites = {s.name: s.r_m for s in res.sites}
    cfg = NavigationConfig(**options)
    return NavigationFilter(
        cfg,
        sc.dynamics(cfg.frame),
        sc.body.omega_rad_s,
        "relay",
        lambda t: traj.state(np.array([t]))[0],
        sites if probes is None else {p: sites[p] for p in probes},
        effective_range_sigma_m(sc.ranging.range_sigma_m, sc.ranging.processing_jitter_s),
        true_delay_offset_s=delay_s,
        true_range_bias_m=bias_m,
        t0_s=ranges[0].t_tag_s - 60.0 if t0_s is None else t0_s,
    )


def _column(out, name):
    return np.array([getattr(r, name) for r in out.records])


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
    err, sig = _column(out, "position_error_m"), _column(out, "position_sigma_m")
    k = _first_pass_end(_ranges(round_robin))
    # Measured: 484 ok Gauss-Newton fixes of RMS 4.63 m (simultaneous schedule, 2004
    # ranges, same geometry); the EKF (rotating) on the 620 round-robin ranges 3.68 m RMS
    # over every epoch of the day, the first minutes from the a-priori 100 m per axis
    # included (errors 53, 45, 42, 19, 6 m after the first five ranges) - a margin that
    # depends on that draw (inertial frame: 4.70 m, see below); after the first pass
    # (80 ranges, 1.3 h) 0.52 m RMS, 1.24 m at most, final 0.85 m. |error| within
    # 3 sqrt(trace P_rr) at 100 % of epochs; NEES (6 states) in its band at 94.5 %.
    assert out.status == "ok" and len(out.records) == 620 and out.n_edited == 0
    assert len(fixes) > 400 and _rms(err) < gn_rms
    assert _rms(err[k:]) < gn_rms / 5.0
    assert np.mean(err <= 3.0 * sig) >= 0.95
    assert out.observability.status == "ok" and out.observability.rank == 6


@pytest.fixture(scope="module")
def joint(scenario, round_robin):
    opts = dict(estimate=("probe_positions",), a_priori_probe_sigma_m=100.0)
    return {
        f: _filter(scenario, round_robin, filter=f, **opts).run(_ranges(round_robin))
        for f in ("ekf", "ukf")
    }


def _probe_errors(rec):
    e = rec.parameter_errors
    return np.array(
        [np.linalg.norm([e[f"{p}_{a}"] for a in "xyz"]) for p in ("p1", "p2", "p3", "p4")]
    )


def test_joint_orbiter_and_probes_converge(joint):
    # The curve: probe position errors p1..p4 [m] at hours after t0 (3D, a priori
    # 100 m per axis, 173 m 3D):
    #   UKF   1 h: 51 71 66 55;  4 h: 39 39 44 40;  10.2 h: 1.4 1.1 1.3 1.3;
    #        11 h: 5.7 4.7 5.2 5.3;  14 h: 0.37 0.20 0.27 0.27;  17.9 h: 1.06 0.85 0.97 0.95;
    #        20 h: 0.93 0.76 0.85 0.82;  21.4 h (the last range): 0.14 0.18 0.06 0.14.
    #        All four first below 1 m at 7.7 h, but not monotone: its sigma is large (p1_x
    #        12 m at 10.2 h, 3D 1.4-1.6 m at the end) and the estimate wanders inside it.
    #   EKF   1 h: 24 44 24 31;  4 h: 43 38 40 41;  10.2 h: 9.3 7.5 7.9 8.5;
    #        14 h: 4.6 3.8 3.9 4.2;  17.9 h: 2.4 2.0 2.0 2.2;  21.4 h: 1.32 1.09 1.09 1.26,
    #        all along -x: a common translation of probes and orbiter, which the ranges
    #        see only through the c20c22 field. It linearises about probes 100 m off at
    #        ~12 km, so the range's curvature |dp|^2 / 2 rho ~ 1 m > sigma is taken as
    #        information: overconfident (NEES above the band for the first ~12 h), it does
    #        not reach 1 m in the day. The data's bound with the a priori at t0 is
    #        0.05-0.09 m per probe axis: the information is there, the filters lose it.
    for f, out in joint.items():
        assert out.status == "ok" and len(out.names) == 18 and out.n_edited == 0, f
        assert np.all(_probe_errors(out.records[10]) > 10.0), f  # from the a priori
        assert np.all(out.observability.bound_sigma[6:] < 0.2), f
    ukf = joint["ukf"].records[-1]
    assert np.all(_probe_errors(ukf) < 1.0)
    assert np.all(_probe_errors(joint["ekf"].records[-1]) < 2.0)
    assert (ukf.t_s - joint["ukf"].records[0].t_s) / 3600.0 < 24.0


def test_the_iterated_ekf_brings_the_probes_below_a_metre(scenario, round_robin):
    # The same joint case with the iterated EKF (3 linearisations per range): measured
    # final probe errors 0.62 0.52 0.48 0.62 m (the plain EKF: 1.36 1.12 1.12 1.29 m);
    # NEES in band at 54 % of epochs (43 %), still above it early: not yet consistent.
    opts = dict(estimate=("probe_positions",), a_priori_probe_sigma_m=100.0, ekf_iterations=3)
    out = _filter(scenario, round_robin, filter="ekf", **opts).run(_ranges(round_robin))
    assert out.status == "ok" and out.n_edited == 0
    assert np.all(_probe_errors(out.records[-1]) < 1.0)


def test_joint_nees_the_ukf_is_never_overconfident(joint):
    lo, hi = chi2_band(18)  # one run, 95 %: [8.23, 31.5]
    nees = _column(joint["ukf"], "nees")
    # Measured: in band at 59 % of epochs, above at 0 %, below at 41 % (conservative:
    # its sigma points spread sqrt(18) sigma = 420 m, where the range's curvature inflates
    # S). The EKF: in band at 43 %, above at 57 % (the first ~12 h), below at 0 %.
    assert np.mean(nees > hi) <= 0.01
    assert np.mean((nees >= lo) & (nees <= hi)) > 0.5


@pytest.mark.xfail(strict=True, reason="measured: NEES in band at 59 % (UKF, conservative) "
                   "and 43 % (EKF, overconfident) of epochs, not 90 %")  # fmt: skip
def test_joint_nees_in_band_90_percent(joint):
    lo, hi = chi2_band(18)
    for out in joint.values():
        nees = _column(out, "nees")
        assert np.mean((nees >= lo) & (nees <= hi)) >= 0.9


def test_transponder_delay_estimated_and_unmodelled(scenario, offset_run):
    ranges = _ranges(offset_run)
    # As a state (a priori 0 +- 1 us, truth 1 us): measured error 0.16 ns, sigma 0.27 ns;
    # orbiter RMS 11.0 m over the day (the first pass cannot yet split delay and range).
    nf = _filter(scenario, offset_run, delay_s=DELAY_OFFSET_S, estimate=("transponder_delay",))
    out = nf.run(ranges)
    err = out.records[-1].parameter_errors["transponder_delay"]
    assert abs(err) <= 0.1e-6 and abs(err) < 3.0 * out.records[-1].sigma[6]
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
    # states are unobservable (rank 15 of 18); with the a priori every state is bounded.
    ranges = [r for r in _ranges(round_robin) if r.t_tag_s < _ranges(round_robin)[0].t_tag_s + 1740]
    assert "p2" not in {r.probe for r in ranges}
    out = _filter(scenario, round_robin, estimate=("probe_positions",)).run(ranges)
    obs = out.observability
    assert obs.status == "rank-deficient" and obs.rank == 15
    assert obs.unobservable == ("p2_x", "p2_y", "p2_z")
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
