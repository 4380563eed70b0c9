"""Every fix status the code can produce, each from a constructed case, asserted.

Statuses (grep ``status`` in relaysim/estimation and relaysim/network/ranging.py):
the estimators give "ok", "degenerate", "not-converged", "too-few-anchors"; the ranging
gates add "inconsistent" (residual RMS > 4 sigma + 1 mm), "implausible" (orbiter fix below
the probes' plane) and "mixed-epochs" (ranges tagged > 1 s apart). The light-time solver
has its own "ok" / "not-converged".

The end-to-end cases run :func:`simulate_ranging` on an analytic straight-line orbiter
(body frame, omega = 0) over four probes that always see it, so each status follows from
the geometry written here, not from a propagated orbit.
"""

import numpy as np
import pytest

from relaysim.estimation.bounds import range_crlb
from relaysim.estimation.fixes import FIX_STATUSES
from relaysim.estimation.snapshot import vet_fix as _vet
from relaysim.estimation.trilateration import (
    gauss_newton_batch,
    lls_batch,
    three_sphere_batch,
    trilaterate,
)
from relaysim.network.ranging import RangingConfig, simulate_ranging
from relaysim.network.ranging_notes import STATUS_CAUSES
from relaysim.physics.constants import C_M_S
from relaysim.physics.lighttime import two_way_light_time
from relaysim.physics.trajectory import Trajectory

SIGMA = 0.316  # m, seed 000's sigma^2 = 0.1 m^2
GATE_SIGMA = 4.0  # the documented residual gate (README, STATUS_CAUSES): 4 sigma + 1 mm
PROBES = {  # not coplanar, spread ~3 km, outward (mean direction) ~ +z
    "p1": np.array([0.0, 0.0, 1000.0]),
    "p2": np.array([3000.0, 0.0, 800.0]),
    "p3": np.array([-1500.0, 2600.0, 700.0]),
    "p4": np.array([-1500.0, -2600.0, 900.0]),
}
DURATION_S = 600.0


def _line(r0_m, v_m_s, t_end_s=DURATION_S + 60.0) -> Trajectory:
    """An orbiter moving uniformly in the body frame (omega = 0): r = r0 + v t."""
    r0, v = np.asarray(r0_m, float), np.asarray(v_m_s, float)

    def interp(t):
        t = np.asarray(t, float).reshape(-1, 1)
        return np.hstack([r0 + v * t, np.broadcast_to(v, (t.shape[0], 3))])

    t = np.array([0.0, t_end_s])
    return Trajectory("relay", 0.0, 0.0, t_end_s, "ok", "", t, interp(t), interp)


def _run(traj, probes=PROBES, windows=None, seed=0, **kw):
    kw.setdefault("schedule", "simultaneous")
    kw.setdefault("probe_fixes", False)
    kw.setdefault("range_sigma_m", SIGMA)
    win = windows or {("relay", p): np.array([[0.0, DURATION_S]]) for p in probes}
    return simulate_ranging(
        RangingConfig(**kw),
        {"relay": traj},
        probes,
        win,
        0.0,
        DURATION_S,
        np.random.default_rng(seed),
    )


def _orbiter_fixes(res):
    fixes = [f for f in res.fixes if f.kind == "orbiter"]
    assert len(fixes) == 10  # ticks 0, 60, ..., 540 s with all four probes in view
    assert all(np.isfinite(f.position_m).all() for f in fixes)
    return fixes


def test_ok_fixes_are_right_within_their_bound():
    res = _run(_line([500.0, 300.0, 15000.0], [5.0, 0.0, 0.0]))
    fixes = _orbiter_fixes(res)
    assert {f.status for f in fixes} == {"ok"}
    # 3-d Gaussian error with covariance <= CRLB^2 in trace: P(|e| > 5 CRLB) < 1e-4 per fix
    assert all(0.0 < f.error_m < 5.0 * f.crlb_m for f in fixes)
    rms = np.sqrt(np.mean([f.error_m**2 for f in fixes]))
    crlb = np.sqrt(np.mean([f.crlb_m**2 for f in fixes]))
    assert 0.3 * crlb < rms < 2.0 * crlb  # 10 fixes: the RMS/CRLB ratio spans ~0.6-1.4


def test_inconsistent_when_jitter_exceeds_the_stated_sigma():
    """sigma_d = 211 ns: c sigma_d / 2 = 100 sigma of extra noise the gate does not know
    of. Six probes leave 3 redundant ranges, residual RMS^2 = sigma_eff^2 chi2_3 / 6, below
    the 4 sigma gate with probability ~2.5e-4 per fix; a 4000 sigma gate (1264 m) passes
    every fix (residuals ~30 m)."""
    probes = dict(PROBES)
    probes["p5"] = np.array([1500.0, 2600.0, 600.0])
    probes["p6"] = np.array([1500.0, -2600.0, 1100.0])
    jitter_s = 2.0 * 100.0 * SIGMA / C_M_S
    res = _run(
        _line([500.0, 300.0, 15000.0], [5.0, 0.0, 0.0]),
        probes,
        processing_delay_s=1e-3,  # >> jitter: the delay is never clipped at 0
        processing_jitter_s=jitter_s,
    )
    fixes = _orbiter_fixes(res)
    assert {f.status for f in fixes} == {"inconsistent"}
    assert all("residual RMS" in f.message and "4 sigma" in f.message for f in fixes)
    # the same run without the jitter: every fix ok
    clean = _orbiter_fixes(_run(_line([500.0, 300.0, 15000.0], [5.0, 0.0, 0.0]), probes))
    assert {f.status for f in clean} == {"ok"}


def _null_direction(anchors, x):
    """Unit vector n (M,) with H^T n = 0 (H rows: unit vectors anchor -> x): a range
    perturbation a n leaves the least-squares fix at x (to first order) and a residual
    vector a n, so the residual RMS is a / sqrt(M)."""
    u = x - anchors
    h = u / np.linalg.norm(u, axis=1)[:, None]
    _, _, vt = np.linalg.svd(h.T)
    return vt[-1]


@pytest.mark.parametrize("factor, status", [(0.95, "ok"), (1.05, "inconsistent")])
def test_residual_gate_sits_at_four_sigma(factor, status):
    """Ranges off the model by a known residual RMS of 0.95 and 1.05 x (4 sigma + 1 mm),
    fixed by Gauss-Newton (the range least-squares fix, whose residual the gate reads).
    Second-order fix shift ~a^2/range ~ 1e-4 m, a 1e-4 share of the residual: far inside
    the +-5 % margins."""
    p = np.array(list(PROBES.values()))
    x = np.array([500.0, 300.0, 15000.0])
    limit = GATE_SIGMA * SIGMA + 1e-3
    a = factor * limit * np.sqrt(len(p))
    r = np.linalg.norm(x - p, axis=1) + a * _null_direction(p, x)
    res = trilaterate(p, r, "gauss-newton", x0_m=x + 10.0, range_sigma_m=SIGMA)
    assert res.status == "ok"
    assert res.residual_rms_m == pytest.approx(factor * limit, rel=1e-3)
    assert np.linalg.norm(res.position_m - x) < 1e-2  # the perturbation moved no fix
    got, message = _vet(res, p, SIGMA, np.array([0.0, 0.0, 1.0]))
    assert got == status, message


def test_implausible_when_the_fix_is_below_the_probes():
    """The orbiter on the inward side of four well-spread, non-coplanar probes (z = -8 km,
    outward = their mean direction ~ +z): Gauss-Newton converges to the one solution, the
    truth, at the noise (residuals pass), and the side gate flags it."""
    probes = {
        "p1": np.array([0.0, 0.0, 3000.0]),
        "p2": np.array([3000.0, 0.0, 0.0]),
        "p3": np.array([-1500.0, 2600.0, 0.0]),
        "p4": np.array([-1500.0, -2600.0, 0.0]),
    }
    res = _run(_line([500.0, 300.0, -8000.0], [5.0, 0.0, 0.0]), probes)
    fixes = _orbiter_fixes(res)
    assert {f.status for f in fixes} == {"implausible"}
    assert all("below the probes' plane" in f.message for f in fixes)
    assert all(f.error_m < 5.0 * f.crlb_m for f in fixes)  # the truth, flagged


def test_mixed_epochs_with_round_robin_on_a_still_orbiter():
    """Round-robin over 4 probes every 60 s: a fix combines ranges 120 s (3 probes) to
    180 s (4) apart. A still
    orbiter keeps the residuals at the noise (RMS ~ sigma/2 < 4 sigma), so the epoch gate,
    not the residual gate, flags them; the same ranges simultaneous are ok."""
    still = _line([500.0, 300.0, 15000.0], [0.0, 0.0, 0.0])
    res = _run(still, schedule="round-robin")
    fixes = [f for f in res.fixes if f.kind == "orbiter"]
    assert len(fixes) == 8  # from the 3rd exchange (t = 120 s, min_anchors = 3) to 540 s
    assert {f.status for f in fixes} == {"mixed-epochs"}
    assert [f.n_anchors for f in fixes] == [3] + [4] * 7
    assert "120 s apart" in fixes[0].message
    assert all("180 s apart" in f.message for f in fixes[1:])
    assert all(f.error_m < 5.0 * f.crlb_m for f in fixes)  # right, and still flagged
    assert {f.status for f in _orbiter_fixes(_run(still))} == {"ok"}


def test_degenerate_geometry():
    """End to end: four coplanar probes make A^T A of LLS singular; a probe fixed from a
    straight track (anchors on a line) could be anywhere on a circle about it. Alone: a
    target in the plane of three anchors, three collinear anchors and a 3-probe fix
    without a prior."""
    flat = {k: v * [1.0, 1.0, 0.0] + [0.0, 0.0, 1000.0] for k, v in PROBES.items()}
    res = _run(
        _line([500.0, 300.0, 15000.0], [5.0, 0.0, 0.0]), flat, fix_method="lls", probe_fixes=True
    )
    fixes = _orbiter_fixes(res)
    assert {f.status for f in fixes} == {"degenerate"}
    probe_fixes = [f for f in res.fixes if f.kind == "probe"]
    assert len(probe_fixes) == 4 and {f.status for f in probe_fixes} == {"degenerate"}
    assert all(np.isinf(f.crlb_m) and np.isfinite(f.position_m).all() for f in probe_fixes)
    p = np.array(list(flat.values()))
    x = np.array([500.0, 300.0, 15000.0])
    r = np.linalg.norm(x - p, axis=1)
    assert lls_batch(p[None], r[None]).status[0] == "degenerate"
    xin = np.array([4000.0, 3500.0, 1000.0])  # in the probes' plane
    gn = trilaterate(p[:3], np.linalg.norm(xin - p[:3], axis=1), x0_m=xin + [5, 5, 0])
    assert gn.status == "degenerate"
    assert range_crlb(xin, p[:3], SIGMA).status == "degenerate"
    line = np.array([[0.0, 0, 0], [1000, 0, 0], [2000, 0, 0]])
    ts = three_sphere_batch(line[None], np.linalg.norm(x - line, axis=1)[None], prior_r_m=x)
    assert ts.status[0] == "degenerate" and "collinear" in ts.message
    amb = three_sphere_batch(p[None, :3], r[None, :3])  # no prior: two mirror solutions
    assert amb.status[0] == "degenerate" and "mirror" in amb.message


def test_too_few_anchors():
    """A pass [10, 110] s with 60 s ticks gives 1 range (t = 60 s) < min_pass_samples = 4:
    the probe fix is too-few-anchors, infinite error and bound, position at the prior; the
    estimator alone with 2 ranges says the same."""
    win = {("relay", p): np.array([[0.0, DURATION_S]]) for p in PROBES}
    win[("relay", "p4")] = np.array([[10.0, 110.0]])
    res = _run(
        _line([500.0, 300.0, 15000.0], [5.0, 0.0, 0.0]),
        windows=win,
        probe_fixes=True,
        orbiter_fixes=False,
    )
    (p4,) = [f for f in res.fixes if f.target == "p4"]
    assert p4.status == "too-few-anchors" and p4.n_anchors == 1
    assert np.isinf(p4.error_m) and np.isinf(p4.crlb_m)
    np.testing.assert_array_equal(p4.position_m, PROBES["p4"])
    others = [f for f in res.fixes if f.target != "p4"]
    # the other passes have their 10 ranges (their status: the degenerate case below)
    assert [f.n_anchors for f in others] == [10, 10, 10]
    p = np.array(list(PROBES.values()))[:2]
    two = trilaterate(p, np.array([15000.0, 15100.0]), "lls")
    assert two.status == "too-few-anchors" and np.isfinite(two.position_m).all()


def test_not_converged_and_its_fallback():
    """Gauss-Newton limited to 2 iterations from 3 km off does not reach a 1 um step:
    not-converged (without fallback); with the fallback, Levenberg-Marquardt from the same
    start lands on the truth and says so. The light-time solver stopped after one iteration leaves a
    residual of ~|v|/c x light time >> 1e-15 s."""
    p = np.array(list(PROBES.values()))
    x = np.array([500.0, 300.0, 15000.0])
    r = np.linalg.norm(x - p, axis=1)
    x0 = x + [3000.0, -2000.0, 1000.0]
    kw = {"x0_m": x0, "max_iterations": 2, "tol_m": 1e-6}
    res = trilaterate(p, r, "gauss-newton", fallback=False, **kw)
    assert res.status == "not-converged" and "after 2 iterations" in res.message
    batch = gauss_newton_batch(p[None], r[None], **kw)
    assert batch.status[0] == "not-converged"
    lm = trilaterate(p, r, "gauss-newton", **kw)
    assert lm.status == "ok" and lm.message.startswith("LM fallback")
    assert np.linalg.norm(lm.position_m - x) < 1e-6
    lt = two_way_light_time(_line(x, [5.0, 0.0, 0.0]), p[0], 10.0, iterations=1)
    assert lt.status == "not-converged"
    assert two_way_light_time(_line(x, [5.0, 0.0, 0.0]), p[0], 10.0).status == "ok"


def test_every_status_is_covered_here():
    """The statuses asserted above are all the code knows: the estimators' FIX_STATUSES
    and the ranging gates' (the keys of STATUS_CAUSES, plus ok)."""
    asserted = {
        "ok",
        "inconsistent",
        "implausible",
        "mixed-epochs",
        "degenerate",
        "too-few-anchors",
        "not-converged",
    }
    assert set(FIX_STATUSES) | set(STATUS_CAUSES) | {"ok"} == asserted
