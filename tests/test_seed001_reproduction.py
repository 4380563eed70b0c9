"""Seed 001 reproduction (issue 15), reduced: the direction-of-effect claims that hold.

The kernel is cross-checked against the existing Dynamics (an independent integrator),
the epoch-vectorised DSN values against the per-epoch models, and the DSN linearisation
about the reference against the exact values. Then one quick run of
:func:`run_seed001` (Doppler every 600 s, 4 members) checks the paper's claims in
physical units: GM below 0.2 % after the week in orbit; the reduced DSN schedule raises
the position uncertainty; a filter with 10x the truth's process noise carries more
process noise in its formal than in its true variance; the Monte Carlo NEES follows the
LinCov expectation tr(P_f^-1 P_t); no sigma below the Cramér-Rao bound.

The LinCov expectation of the NIS, tr(S_f^-1 S_t), and the variance of its sum are checked
on small linear systems (the dimension when the filter's model is the truth's; a Monte
Carlo of a mistuned one), then against the EKF members: the quick run's DSN data, and
every kind on a truth without execution errors (which stays on the reference's phase of
the orbit, as LinCov's partials are). The bounds' RMS / sigma band is checked by
sampling, and the quick run's like-for-like rows (position RSS, VNB) lie in it.
"""

import math
from concurrent.futures import ProcessPoolExecutor
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.stats import chi2

from relaysim.estimation.dsn import DsnDoppler, DsnRange
from relaysim.estimation.dynamics_propagator import DynamicsPropagator
from relaysim.estimation.lincov import LinCovStep
from relaysim.estimation.observables import CameraAngles
from relaysim.estimation.state import Parameter, StateLayout
from relaysim.experiments.seed001.covariance001 import (
    data_blocks,
    expected_nis,
    mean_nis_band,
    mission_expected_nis,
    mission_lincov,
    rms_ratio_band,
)
from relaysim.experiments.seed001.montecarlo001 import MemberInput, camera_image, run_member
from relaysim.experiments.seed001.reference import design_reference, reference_grid
from relaysim.experiments.seed001.reproduce001 import run_seed001
from relaysim.experiments.seed001.setup import Seed001Setup
from relaysim.experiments.seed001.tracking import build_tracking, dsn_values, geometry
from relaysim.physics.body import Ellipsoid
from relaysim.physics.dynamics import Dynamics
from relaysim.physics.forces import GravityForce
from relaysim.physics.gravity import PointMass
from relaysim.physics.sun import SolarRadiationPressure, SunThirdBody

SETUP = Seed001Setup(doppler_interval_s=600.0)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("seed001")
    return out, run_seed001(out, quick=True, executor=2)


@pytest.fixture(scope="module")
def reference():
    return design_reference(SETUP)


def test_kernel_matches_dynamics_over_a_day_in_orbit(reference):
    """The compiled kernel against Dynamics + DynamicsPropagator (scipy DOP853, 1e-12)."""
    eph = SETUP.ephemeris()
    rho = SETUP.gm_m3_s2 / (6.6743e-11 * 4 / 3 * math.pi * SETUP.radius_m**3)
    body = Ellipsoid("nereus", 165.0, 165.0, 165.0, rho, 1e5)
    srp = SolarRadiationPressure(eph, SETUP.area_m2, SETUP.mass_kg, SETUP.cr)
    dyn = Dynamics([GravityForce(PointMass(body)), SunThirdBody(eph), srp])
    layout = StateLayout("inertial", (Parameter("mu", "m^3/s^2", 1.78, 1.0),
                                      Parameter("srp_scale", "-", 1.5, 0.1)))  # fmt: skip
    t0 = SETUP.event_s("oim")
    x0 = reference_grid(SETUP, reference, [t0])[0][0]
    x_ref, phi_ref = DynamicsPropagator(dyn, layout, rtol=1e-12).propagate(t0, t0 + 86400, x0)
    from relaysim.experiments.seed001.reference import propagator

    x_k, phi_k = propagator(SETUP).propagate(t0, t0 + 86400, x0)
    assert np.linalg.norm(x_k[:3] - x_ref[:3]) < 1e-3  # m, over 1.6 orbits of 500 m
    assert np.linalg.norm(x_k[3:6] - x_ref[3:6]) < 1e-7  # m/s
    assert np.max(np.abs(phi_k - phi_ref)) < 1e-5 * np.max(np.abs(phi_ref))


def test_reference_design(reference):
    """560 m/s at acquisition and Table 3's FBM 1 by construction; ~2e6 km; 10 km flyby."""
    assert abs(reference.acquisition_speed_m_s - 560.0) < 1e-3
    assert abs(reference.burn_dv()["fbm1"] - 517.0) < 1e-9
    assert 1.9e9 < reference.acquisition_range_m < 2.2e9
    assert abs(reference.flyby_min_range_m - 10e3) < 50.0
    t = np.linspace(SETUP.event_s("oim") + 600, SETUP.event_s("end"), 200)
    r = np.linalg.norm(reference_grid(SETUP, reference, t)[0][:, :3], axis=1)
    assert np.all(np.abs(r - 500.0) < 10.0)  # the terminator orbit stays within 10 m


def test_dsn_vectorised_equals_the_models(reference):
    """dsn_values over epochs = DsnRange / DsnDoppler one epoch at a time."""
    g = geometry(SETUP)
    t = np.array([SETUP.event_s("oim") + 3600.0, SETUP.event_s("oim") + 7200.0])
    x = reference_grid(SETUP, reference, t)[0]
    for kind, model in (("dsn_range", DsnRange(g, "canberra")),
                        ("dsn_doppler", DsnDoppler(g, "canberra"))):  # fmt: skip
        z, hr, hv = dsn_values(g, kind, "canberra", t, x[:, :3], x[:, 3:6])
        for k in range(2):
            # range to 1 mm (one ulp of 3.7e11 m is 6e-5 m); Doppler to 2 % of its sigma
            # (the rounding of t split into a base and an offset)
            tol = 1e-3 if kind == "dsn_range" else 2e-2 * SETUP.doppler_sigma_m_s
            assert abs(model.predict(t[k], x[k])[0] - z[k]) < tol
            jac = model.jacobian(t[k], x[k])[0]
            assert np.max(np.abs(jac[:6] - np.concatenate([hr[k], hv[k]]))) < 1e-9


def test_linearisation_error_is_far_below_the_noise(reference):
    """h(x_ref + d) - [h(x_ref) + H d] for d = 1 km and 10 mm/s: below 1 % of sigma."""
    g = geometry(SETUP)
    t = np.array([SETUP.event_s("fbm1") - 3600.0])
    x = reference_grid(SETUP, reference, t)[0]
    d = np.array([[700.0, -500.0, 500.0, 0.006, -0.006, 0.005]])
    for kind, sigma in (("dsn_range", SETUP.range_sigma_m),
                        ("dsn_doppler", SETUP.doppler_sigma_m_s)):  # fmt: skip
        z0, hr, hv = dsn_values(g, kind, "canberra", t, x[:, :3], x[:, 3:6])
        z1 = dsn_values(g, kind, "canberra", t, x[:, :3] + d[:, :3], x[:, 3:6] + d[:, 3:],
                        gradient=False)[0]  # fmt: skip
        lin = z0 + hr @ d[0, :3] + hv @ d[0, 3:]
        assert abs(z1[0] - lin[0]) < 0.01 * sigma


def test_camera_angles_jacobian_is_the_finite_difference():
    cam = CameraAngles(-np.array([300.0, -200.0, -350.0]))  # pointed from the reference
    x = np.array([310.0, -190.0, -340.0, 0.01, 0.02, 0.0, 1.78, 1.5])
    jac = cam.jacobian(0.0, x)
    fd = np.column_stack([(cam.predict(0.0, x + e) - cam.predict(0.0, x - e)) / 2e-3
                          for e in 1e-3 * np.eye(8)])  # fmt: skip
    assert jac.shape == (2, 8)
    assert np.max(np.abs(jac - fd)) < 1e-9  # rad/m


def test_camera_angles_are_the_rotations_off_the_boresight():
    """The images' angles, as seed 001 forms them: a line of sight turned by a about e2
    (towards e1) reads (a, 0); turned by b about e1 (towards e2), (0, b)."""
    r_ref = np.array([300.0, -200.0, -350.0])
    cam = CameraAngles(-r_ref, 25e-6, name="optical")
    e1, e2, e3 = cam.axes
    assert np.allclose(e3, -r_ref / np.linalg.norm(r_ref), atol=1e-15)
    assert np.allclose(cam.axes @ cam.axes.T, np.eye(3), atol=1e-15)
    assert np.allclose(np.cross(e1, e2), e3, atol=1e-15)  # right-handed
    rho = 500.0
    for a in (1e-4, 0.3, -1.2):
        for u, want in ((np.cos(a) * e3 + np.sin(a) * e1, (a, 0.0)),
                        (np.cos(a) * e3 + np.sin(a) * e2, (0.0, a))):  # fmt: skip
            x = np.concatenate([-rho * u, np.zeros(3), [1.78, 1.5]])
            assert np.allclose(cam.predict(0.0, x), want, atol=1e-14)
    assert np.allclose(cam.noise_covariance(), np.diag([25e-6**2] * 2), rtol=1e-15)


def test_member_camera_reads_the_estimate_error_wherever_the_truth_drifted():
    """An image in the Monte Carlo with the truth on the far side of the reference orbit
    (seed 1 at day 47.25: the true line of sight 115 deg from the reference's): the
    camera is pointed from the filter's prediction, so the innovation is the angle
    between the predicted and the true lines of sight, and the datum measures the
    position across the line of sight with a lever of the range, as a camera does.
    (Pointed along the reference's line of sight the first angle read +pi against the
    prediction's -pi: a 2 pi residual that threw the member 26 km off.)"""
    r_ref = np.array([0.0, 0.0, 570.0])
    turn = np.radians(115.0)
    r_true = np.array([570.0 * np.sin(turn), 0.2, 570.0 * np.cos(turn)])
    x_true = np.concatenate([r_true, [0.0, 0.06, 0.0], [1.78, 1.5]])
    x_filter = x_true + np.array([0.3, -0.8, 0.5, 0, 0, 0, 0, 0])  # ~1 m off, y across 0
    cos_ref = r_ref @ r_true / np.linalg.norm(r_ref) / np.linalg.norm(r_true)
    assert np.degrees(np.arccos(cos_ref)) > 90.0
    obs = camera_image(0.0, x_filter[:3], x_true, 25e-6, np.zeros(2))
    y = obs.model.residual(obs.z, obs.model.predict(0.0, x_filter))
    u_t, u_f = -x_true[:3], -x_filter[:3]
    between = np.arccos(u_t @ u_f / np.linalg.norm(u_t) / np.linalg.norm(u_f))
    assert abs(np.linalg.norm(y) - between) < 1e-3 * between  # rad, ~1.5 mrad
    sv = np.linalg.svd(obs.model.jacobian(0.0, x_filter)[:, :3], compute_uv=False)
    rng = np.linalg.norm(x_filter[:3])
    assert np.allclose(sv, 1.0 / rng, rtol=1e-5)  # rad/m: both angles on the range's lever


def _headline(res, text):
    h = res["tables"]["seed001_headlines"]
    row = h[h.quantity.str.contains(text, regex=False)]
    assert len(row) == 1, text
    return row.iloc[0]


def test_gm_below_two_tenths_of_a_percent_after_the_stable_orbit(quick):
    _, res = quick
    assert _headline(res, "GM 1 sigma after 7 days").value < 0.2  # %
    survey = _headline(res, "GM 1 sigma at OIM").value
    assert survey < 25.0  # % (the paper's flyby claim)
    assert _headline(res, "GM 1 sigma after 7 days").value < survey / 10


def test_reduced_schedule_raises_the_position_uncertainty(quick):
    _, res = quick
    sweep = res["tables"]["seed001_sweep"]
    sched = sweep[sweep.sweep == "DSN schedule"].set_index("schedule")
    reduced, cont = sched.mean_position_rss_days4to7_m
    assert reduced > cont + 0.05  # m


def test_larger_filter_process_noise_shows_in_the_formal_variance(quick):
    _, res = quick
    assert _headline(res, "process-noise variance along V").value > 2.0
    hist = res["tables"]["seed001_lincov"]
    orbit = hist[hist.t_days > 46.0]
    assert np.all(orbit.position_rss_formal_m >= orbit.position_rss_true_m - 1e-9)


def test_monte_carlo_nees_follows_lincov(quick):
    _, res = quick
    mc = res["tables"]["seed001_montecarlo"]
    orbit = mc[mc.phase == "orbit"]
    ratio = orbit.mc_mean_nees.mean() / orbit.lincov_expected_nees.mean()
    assert 0.6 < ratio < 1.6
    assert orbit.lincov_expected_nees.mean() < 8.0  # the filter is conservative
    assert "left out (diverged): 0 of" in res["readme"]  # no member beyond 20 sigma
    nis = res["tables"]["seed001_nis"].set_index("measurement")
    assert abs(nis.mean_nis["dsn_doppler"] - 1.0) < 0.15
    assert abs(nis.mean_nis["dsn_range"] - 1.0) < 0.15


def test_no_sigma_below_the_bound(quick):
    _, res = quick
    b = res["tables"]["seed001_bounds"]
    assert np.all(b.lincov_true_sigma >= b.crlb_with_apriori * (1 - 1e-6))
    assert np.all(b.lincov_formal_sigma >= b.crlb_with_apriori * (1 - 1e-6))


def test_outputs_written(quick):
    out, res = quick
    for name in res["tables"]:
        assert (out / f"{name}.csv").stat().st_size > 0
    for f in res["figures"]:
        assert (out / f).stat().st_size > 1000
    assert "paper_value" in res["tables"]["seed001_headlines"]
    assert "verdict" in res["tables"]["seed001_maneuvers"]
    assert "Choices the paper leaves open" in res["readme"]
    assert res["timings_s"]["total"] < 60.0  # s, the quick budget


def _small_system(q_filter_factor, p0_filter_factor):
    """Position, velocity and a bias; every third epoch a 2-d datum, else a 1-d one
    (epoch 30 both, the 2-d one first). Returns p0_truth, steps, blocks, p0_filter."""
    dt = 10.0
    phi = np.array([[1.0, dt, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    q = 1e-3 * np.array([[dt**3 / 3, dt**2 / 2, 0], [dt**2 / 2, dt, 0], [0, 0, 0]])
    h2 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    h1, r1 = np.array([[1.0, 0.0, 1.0]]), np.array([[0.3]])
    t_s, kind, epochs = [], [], []
    steps = []
    for k in range(40):
        t = k * dt
        epochs.append(t)
        if k == 30:  # an image's two rows and a DSN datum at one epoch
            h, r = np.vstack([h2, h1]), np.diag([1.0, 0.5, 0.3])
            t_s += [t, t, t]
            kind += ["optical", "optical", "dsn_range"]
        elif k % 3 == 0:
            h, r = h2, np.diag([1.0, 0.5])
            t_s += [t, t]
            kind += ["optical", "optical"]
        else:
            h, r = h1, r1
            t_s.append(t)
            kind.append("dsn_range")
        m = np.diag([0.0, 1e-2, 0.0]) if k == 20 else None  # a burn
        steps.append(LinCovStep(t, phi if k else np.eye(3), q, q_filter_factor * q, h, r, None,
                                m, None))  # fmt: skip
    tr = SimpleNamespace(t_s=np.array(t_s), kind=np.array(kind), epochs=np.array(epochs))
    p0 = np.diag([4.0, 0.1, 1.0])
    return p0, steps, data_blocks(tr), p0_filter_factor * p0


def test_lincov_nis_expectation_is_the_dimension_when_formal_is_true():
    """The filter's model the truth's: E[NIS] = m per datum, Var = 2 m (white innovations,
    the cross-covariance G_i = -(I - K H) P H^T + K R = 0 exactly)."""
    p0, steps, blocks, _ = _small_system(1.0, 1.0)
    assert blocks[30] == [("optical", slice(0, 2)), ("dsn_range", slice(2, 3))]
    assert blocks[0] == [("optical", slice(0, 2))]
    assert blocks[1] == [("dsn_range", slice(0, 1))]
    e = expected_nis(p0, steps, blocks)
    assert e["optical"]["n"] == 14 and e["optical"]["dim"] == 2
    assert e["dsn_range"]["n"] == 27 and e["dsn_range"]["dim"] == 1
    for kind in ("optical", "dsn_range"):
        n, m = e[kind]["n"], e[kind]["dim"]
        assert e[kind]["sum"] == pytest.approx(n * m, rel=1e-12)
        assert e[kind]["var"] == pytest.approx(2 * n * m, rel=1e-10)
        assert e[kind]["var_white"] == pytest.approx(2 * n * m, rel=1e-12)
    # a filter with 10x the process noise and twice the a priori expects more than it sees
    p0, steps, blocks, p0f = _small_system(10.0, 2.0)
    e = expected_nis(p0, steps, blocks, p0f)
    assert e["optical"]["sum"] < 2 * e["optical"]["n"]
    assert e["dsn_range"]["sum"] < e["dsn_range"]["n"]


def test_lincov_nis_mean_and_variance_are_the_monte_carlo_ones():
    """A mistuned filter (10x q, 2x the a priori): 40,000 runs of the linear system give
    the NIS sums' mean and variance LinCov predicts, the innovations' correlation in time
    included (the white part alone misses the 1-d data's variance by ~15 %)."""
    p0, steps, blocks, p0f = _small_system(10.0, 2.0)
    e = expected_nis(p0, steps, blocks, p0f)
    rng = np.random.default_rng(7)
    n_runs = 40_000
    err = rng.multivariate_normal(np.zeros(3), p0, n_runs)  # x_hat - x
    pf = p0f.copy()
    tot = {"optical": np.zeros(n_runs), "dsn_range": np.zeros(n_runs)}
    for st, blk in zip(steps, blocks, strict=True):
        err = err @ st.phi.T - rng.multivariate_normal(np.zeros(3), st.q_truth, n_runs,
                                                       method="eigh")  # fmt: skip
        pf = st.phi @ pf @ st.phi.T + st.q_filter
        if st.maneuver_truth is not None:
            err = err - rng.multivariate_normal(np.zeros(3), st.maneuver_truth, n_runs,
                                                method="eigh")  # fmt: skip
            pf = pf + st.maneuver_truth
        for kind, rows in blk:
            h, r = st.h[rows], st.r_truth[rows, rows]
            y = -err @ h.T + rng.multivariate_normal(np.zeros(len(r)), r, n_runs)
            a = np.linalg.inv(h @ pf @ h.T + r)
            tot[kind] += np.einsum("ni,ij,nj->n", y, a, y)
            k = pf @ h.T @ a
            err = err + y @ k.T
            i_kh = np.eye(3) - k @ h
            pf = i_kh @ pf @ i_kh.T + k @ r @ k.T
    for kind in tot:
        mean, var = tot[kind].mean(), tot[kind].var()
        assert abs(mean - e[kind]["sum"]) < 4 * math.sqrt(var / n_runs)
        assert var == pytest.approx(e[kind]["var"], rel=0.04)  # ~1 % sampling error
    white = e["dsn_range"]["var_white"]
    assert white < 0.9 * tot["dsn_range"].var()  # the correlation matters here


def _nis_band(row, probability):
    """A row of seed001_nis.csv: its LinCov band at another probability (same dof)."""
    dof = row.band_dof
    return (chi2.ppf(0.5 * (1 - probability), dof) / dof * row.lincov_expected_nis,
            chi2.ppf(0.5 * (1 + probability), dof) / dof * row.lincov_expected_nis)  # fmt: skip


def test_quick_run_dsn_nis_follows_lincov(quick):
    """The members' mean NIS of each DSN kind within the 99 % band of LinCov's expectation
    for that many data (a scaled chi-square of n_data m degrees of freedom for white
    innovations; ~2700 range and Doppler data: +-7 %, 4 DDOR: 0.05-3.7). The DSN partials
    are the reference's in the filter too, so LinCov's expectation is like for like. The
    images' is not: each member images Nereus from where its truth is, at another phase of
    the orbit than the reference's (the next test removes the drift)."""
    _, res = quick
    nis = res["tables"]["seed001_nis"].set_index("measurement")
    for kind in ("dsn_range", "dsn_doppler", "ddor"):
        row = nis.loc[kind]
        lo, hi = _nis_band(row, 0.99)
        assert lo <= row.mean_nis <= hi, kind
        assert row.band_lo <= row.mean_nis <= row.band_hi, kind  # and the table's 95 % one
    assert nis.loc["optical"].lincov_expected_nis < 1.0  # the mistuned filter: below m = 2
    assert nis.loc["optical"].mean_nis < 2.0


def test_members_nis_follows_lincov_on_the_reference_phase():
    """Four quick-mode members whose truth stays on the reference's phase (execution errors
    1e-6 m/s instead of 1e-3): every kind's mean NIS lies in the 99 % band of LinCov's
    expectation for the number of data (104 images: dof ~130, 0.71-1.34 of it). The
    members' optical NIS with the 1 mm/s errors is ~1.2x LinCov's (0.96 against 0.80 over
    24 members): the difference is the truth's drift along the orbit, not the filter."""
    setup = Seed001Setup(doppler_interval_s=600.0, maneuver_sigma_m_s=1e-6)
    ref = design_reference(setup)
    tr = build_tracking(setup, ref)
    lc = mission_lincov(setup, ref, tr, setup.p0())
    k0 = int(np.searchsorted(tr.epochs, setup.event_s("fbm1"), side="left")) - 1
    arc = tr.after(tr.epochs[k0])
    inp = MemberInput(setup, ref, arc, lc.true[k0], lc.formal[k0], arc.epochs, tr.states[k0])
    with ProcessPoolExecutor(2) as ex:
        members = list(ex.map(run_member, [inp] * 4, [1, 2, 3, 4]))
    expect = mission_expected_nis(setup, ref, arc, lc.true[k0], lc.formal[k0])
    assert all(run.status == "ok" for run, _ in members)
    for kind, e in expect.items():
        s = sum(nis[kind][0] for _, nis in members)
        n = sum(nis[kind][1] for _, nis in members)
        assert n == 4 * e["n"]
        _, lo, hi, _ = mean_nis_band(e, 4, 0.99)
        assert lo <= s / n <= hi, kind


def test_rms_ratio_band_covers_ten_members():
    """The band of RMS / sigma for 10 members from N(0, C) covers 95 % of draws, for one
    component (chi2(10)) and for the RSS of an anisotropic C (the stable orbit's VNB
    sigmas 1.05, 0.17, 0.74 m: Satterthwaite's dof ~17)."""
    rng = np.random.default_rng(11)
    c = np.diag([1.05, 0.17, 0.74]) ** 2
    e = rng.multivariate_normal(np.zeros(3), c, (20_000, 10))
    lo, hi, dof = rms_ratio_band(c, 10)
    assert 15 < dof < 20
    ratio = np.sqrt(np.mean(np.sum(e**2, axis=2), axis=1) / np.trace(c))
    assert abs(np.mean((lo <= ratio) & (ratio <= hi)) - 0.95) < 0.01
    lo1, hi1, dof1 = rms_ratio_band(c[0, 0], 10)
    assert dof1 == pytest.approx(10.0)
    ratio1 = np.sqrt(np.mean(e[:, :, 0] ** 2, axis=1) / c[0, 0])
    assert abs(np.mean((lo1 <= ratio1) & (ratio1 <= hi1)) - 0.95) < 0.01


def test_bounds_compare_members_like_for_like(quick):
    """End of the stable orbit: no member RMS in the inertial axes (the members at other
    phases of the orbit); the position RSS and the VNB rows within the members' 95 %
    band of LinCov's true sigma."""
    _, res = quick
    b = res["tables"]["seed001_bounds"]
    end = b[b.epoch == "end of stable orbit"].set_index("state")
    assert end.loc[["x", "y", "z", "vx", "vy", "vz"], "mc_rms_error"].isna().all()
    for state in ("position_rss", "position_v", "position_n", "position_b"):
        row = end.loc[state]
        assert row.mc_band_lo <= row.mc_over_lincov_true <= row.mc_band_hi, state
    n_runs = 4
    lo, hi, _ = rms_ratio_band(end.loc["position_v", "lincov_true_sigma"] ** 2, n_runs)
    assert end.loc["position_v", ["mc_band_lo", "mc_band_hi"]].tolist() == pytest.approx([lo, hi])
    rss = end.loc["position_rss"]
    assert rss.lincov_true_sigma**2 == pytest.approx(
        end.loc[["x", "y", "z"], "lincov_true_sigma"].pow(2).sum(), rel=1e-12
    )
    assert rss.lincov_true_sigma**2 == pytest.approx(
        end.loc[["position_v", "position_n", "position_b"], "lincov_true_sigma"].pow(2).sum(),
        rel=1e-9,
    )
