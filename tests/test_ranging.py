"""SimPy ranging exchanges and estimators on the Eros pass geometry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from relaysim.experiments.seed000.passes import pass_geometry
from relaysim.network.ranging import RangingConfig, simulate_ranging
from relaysim.physics.constants import C_M_S
from relaysim.physics.visibility import elevation_many_rad

MM = 1e-3


@pytest.fixture(scope="module")
def setup():
    g = pass_geometry()
    t = np.arange(0.0, g.traj.t_end_s - 5.0, 5.0)
    el = elevation_many_rad(g.probes_m, g.normals, g.traj.position(t))
    windows = {}
    for k in range(4):
        vis = np.concatenate([[False], el[k] > 0, [False]]).astype(int)
        edges = np.flatnonzero(np.diff(vis))
        windows[("relay", f"p{k + 1}")] = t[np.minimum(edges.reshape(-1, 2), t.size - 1)]
    probes = {f"p{k + 1}": g.probes_m[k] for k in range(4)}
    return g, probes, windows


def _run(setup, seed=0, **kw):
    g, probes, windows = setup
    cfg = RangingConfig(**kw)
    return simulate_ranging(
        cfg,
        {"relay": g.traj},
        probes,
        windows,
        g.body.omega_rad_s,
        g.traj.t_end_s - 10.0,
        np.random.default_rng(seed),
    ), windows


def _inside(t, w):
    return np.any((t >= w[:, 0]) & (t < w[:, 1]))


def test_noise_free_ranges_and_epochs(setup):
    res, windows = _run(
        setup,
        range_sigma_m=1e-12,
        processing_delay_s=0.01,
        schedule="simultaneous",
        probe_fixes=False,
    )
    assert len(res.ranges) > 100
    for r in res.ranges:
        assert abs(r.measured_range_m - r.true_range_m) < 1 * MM  # midpoint tag, delay removed
        assert _inside(r.t_tx_s, windows[(r.orbiter, r.probe)])
        assert r.t_rx_s - r.t_tx_s == pytest.approx(
            0.01 + 2 * r.true_range_m / 299792458.0, abs=1e-9
        )
    t_rx = [r.t_rx_s for r in res.ranges]
    assert t_rx == sorted(t_rx)
    assert res.fixes and all(f.status == "ok" for f in res.fixes)
    # The probes' midpoint tags differ by up to |delta range|/c ~ 3e-5 s, so each fix mixes
    # epochs: range inconsistency <= 12 m/s x 3e-5 s ~ 4e-4 m, amplified by the PDOP.
    assert all(f.error_m < 4e-4 * f.pdop for f in res.fixes)
    assert max(f.error_m for f in res.fixes if f.pdop < 10.0) < 1 * MM


def test_simultaneous_fixes_reach_crlb(setup):
    res, _ = _run(setup, seed=1, schedule="simultaneous", probe_fixes=False, interval_s=20.0)
    fx = [f for f in res.fixes if f.n_anchors == 4 and f.status == "ok"]
    assert len(fx) > 100
    err = np.sqrt(np.mean([f.error_m**2 for f in fx]))
    crlb = np.sqrt(np.mean([f.crlb_m**2 for f in fx]))
    assert 0.8 < err / crlb < 1.2  # ~250 fixes: RMS known to ~5%


def test_jitter_adds_c_sigma_d_over_2_in_quadrature(setup):
    """Processing jitter sigma_d (unknown to the orbiter) enters the measured range as
    c * jitter / 2, independent of the range noise: std(measured - true) must equal
    sqrt(sigma^2 + (c sigma_d / 2)^2), within 4 standard errors of a sample std
    (sigma / sqrt(2 (N - 1))). With sigma_d = 3 ns the jitter term is 0.45 m against
    sigma = 0.316 m: 0.550 m in all; the jitter doubled would give 0.953 m, dropped 0.316 m.
    The midpoint tag's own error (< 0.1 mm) is far below the tolerance."""
    sigma, sigma_d, d_nom = 0.316, 3e-9, 0.01
    res, _ = _run(
        setup,
        seed=4,
        schedule="simultaneous",
        interval_s=20.0,
        range_sigma_m=sigma,
        processing_delay_s=d_nom,  # 3e6 sigma_d: never clipped at 0
        processing_jitter_s=sigma_d,
        orbiter_fixes=False,
        probe_fixes=False,
    )
    err = np.array([r.measured_range_m - r.true_range_m for r in res.ranges])
    jitter = np.array([r.delay_s - d_nom for r in res.ranges])
    n = err.size
    assert n > 800

    def within(sample, expected):
        se = expected / np.sqrt(2.0 * (n - 1))
        assert abs(np.std(sample, ddof=1) - expected) < 4.0 * se, (np.std(sample), expected)

    within(err, np.hypot(sigma, 0.5 * C_M_S * sigma_d))
    within(jitter, sigma_d)  # the delay the probe really took
    # what is left after the jitter's share c * jitter / 2 is the range noise alone
    within(err - 0.5 * C_M_S * jitter, sigma)
    assert abs(np.mean(err)) < 4.0 * np.std(err) / np.sqrt(n)  # unbiased
    assert abs(np.corrcoef(err, jitter)[0, 1] - 0.45 / 0.550) < 0.05  # share of the variance


def test_round_robin_one_probe_per_tick_and_event_count(setup):
    res, windows = _run(setup, orbiter_fixes=True, probe_fixes=True, interval_s=60.0)
    t_tx = np.array([r.t_tx_s for r in res.ranges])
    assert np.unique(t_tx).size == t_tx.size  # one exchange per tick
    n_pass = sum(w.shape[0] for w in windows.values())
    # one timeout to the tick, one to the reply, one per pass-end estimator
    assert res.n_events == 2 * len(res.ranges) + n_pass
    orb = [f for f in res.fixes if f.kind == "orbiter"]
    assert orb and all(f.n_anchors >= 3 for f in orb)


def test_probe_fix_after_each_pass_with_downsampling(setup):
    res1, windows = _run(setup, seed=2, schedule="simultaneous", orbiter_fixes=False)
    res2, _ = _run(
        setup, seed=2, schedule="simultaneous", orbiter_fixes=False, probe_fix_downsample=2
    )
    p1 = [f for f in res1.fixes if f.kind == "probe" and f.target == "p4"]
    p2 = [f for f in res2.fixes if f.kind == "probe" and f.target == "p4"]
    assert len(p1) == windows[("relay", "p4")].shape[0] == len(p2)
    for a, b in zip(p1, p2, strict=True):
        assert b.n_anchors == (a.n_anchors + 1) // 2
    good = [f for f in p1 if f.status == "ok" and f.n_anchors >= 30]
    assert good and all(f.error_m < 6 * f.crlb_m for f in good)
    assert all(np.isfinite(f.position_m).all() for f in res1.fixes)


def test_config_validation_lists_valid_names():
    with pytest.raises(ValueError, match="round-robin"):
        RangingConfig(schedule="bogus")
    with pytest.raises(ValueError, match="midpoint"):
        RangingConfig(time_tag="bogus")
    with pytest.raises(ValueError, match="interval_s"):
        RangingConfig(interval_s=0.0)


# --- schedules, the fix gates and the notes, against hand cases (issue 17) ---------------


def test_round_robin_takes_the_next_candidate_in_cyclic_order():
    from relaysim.network.ranging import SCHEDULES

    rr, sim = SCHEDULES["round-robin"], SCHEDULES["simultaneous"]
    order = ["a", "b", "c", "d"]
    cases = [  # (candidates, last, expected): the first candidate after last, cyclically
        (["a", "c"], None, ["a"]),  # nothing ranged yet: from the start of the order
        (["c", "a"], "zz", ["a"]),  # last unknown: from the start too
        (["a", "c"], "b", ["c"]),
        (["a", "d"], "b", ["d"]),
        (["c", "d"], "a", ["c"]),
        (["a", "b"], "c", ["a"]),  # wraps round
        (["b"], "b", ["b"]),  # the only one in contact again
        ([], "a", []),
    ]
    for cand, last, want in cases:
        assert rr(cand, last, order) == want, (cand, last)
    # a full cycle when every probe is always in contact
    last, seen = None, []
    for _ in range(6):
        (last,) = rr(order, last, order)
        seen.append(last)
    assert seen == ["a", "b", "c", "d", "a", "b"]
    assert sim(["d", "b"], "b", order) == ["b", "d"]  # every probe in contact, in order


def _fake_fix(status="ok", rms=0.0, position=(0.0, 0.0, 0.0), message="solver says"):
    from types import SimpleNamespace

    return SimpleNamespace(
        status=status, message=message, residual_rms_m=rms, position_m=np.array(position)
    )


def test_vet_gates_residuals_and_the_side_of_the_probes():
    from relaysim.estimation.snapshot import vet_fix as _vet

    anchors = np.array([[0.0, 0.0, 1000.0], [30.0, 0.0, 1000.0], [0.0, 30.0, 1000.0]])
    up = np.array([0.0, 0.0, 1.0])
    sigma = 0.5  # limit 4 sigma + 1 mm = 2.001 m
    above = (10.0, 10.0, 1500.0)
    # a solver failure passes through as it is
    assert _vet(_fake_fix("degenerate", 0.0, above, "weak"), anchors, sigma, up) == (
        "degenerate",
        "weak",
    )
    assert _vet(_fake_fix("ok", 2.0, above), anchors, sigma, up) == ("ok", "solver says")
    assert _vet(_fake_fix("ok", 4 * sigma + 1e-3, above), anchors, sigma, up)[0] == "ok"
    for rms in (2.0011, 2.5, 3.0, 9.0, float("nan")):
        status, msg = _vet(_fake_fix("ok", rms, above), anchors, sigma, up)
        assert status == "inconsistent", rms
        assert msg == (
            f"range residual RMS {rms:.4g} m > 2.001 m (4 sigma): diverged, or ranges of "
            "different epochs"
        )
    # the side of the probes' plane (their mean at z = 1000 m): 0.5 m above is fine, on
    # the plane or below it is the mirror solution
    below_msg = "fix below the probes' plane (mirror solution inside the body)"
    assert _vet(_fake_fix("ok", 0.0, (10.0, 10.0, 1000.5)), anchors, sigma, up)[0] == "ok"
    for z in (1000.0, 999.0, 500.0, -1500.0):
        got = _vet(_fake_fix("ok", 0.0, (10.0, 10.0, z)), anchors, sigma, up)
        assert got == ("implausible", below_msg), z
    # no outward direction (a probe fix): no side test
    assert _vet(_fake_fix("ok", 0.0, (10.0, 10.0, 500.0)), anchors, sigma)[0] == "ok"


def _fix(status, kind="orbiter", message=""):
    from relaysim.estimation.fixes import FixResult

    return FixResult(np.zeros(3), status, message, "gauss-newton", 1, 3, 1.0, 1.0, 1.0, 0.0,
                     t_s=0.0, target="relay", kind=kind, error_m=1.0)  # fmt: skip


ROUND_ROBIN_NOTE = (
    'ranging: schedule = "round-robin" ranges one probe per exchange, every interval_s = '
    "60 s, so a snapshot orbiter fix combines ranges at least (min_anchors - 1) x "
    'interval_s = 120 s apart{moved}: such fixes are flagged ("mixed-epochs" beyond 1 s, '
    'or "inconsistent" when the residuals show it), and with a fix_window_s below 120 s '
    'none is made. For orbiter fixes set ranging.schedule = "simultaneous"; to keep '
    "round-robin for probe fixes only, set ranging.orbiter_fixes = false."
)


def test_ranging_notes_on_settings_alone():
    from relaysim.network.ranging import RangingResult
    from relaysim.network.ranging_notes import ranging_notes

    # round-robin, interval 60 s, 3 anchors: ranges 2 x 60 = 120 s apart
    rr = RangingConfig()
    assert ranging_notes(rr, None, 4) == [ROUND_ROBIN_NOTE.format(moved="")]
    # at 2 m/s the orbiter moves 240 m in 120 s
    moved = " (the orbiter moves ~240 m in that time)"
    assert ranging_notes(rr, None, 4, 2.0) == [ROUND_ROBIN_NOTE.format(moved=moved)]
    assert ranging_notes(rr, None, 4, 0.0) == [ROUND_ROBIN_NOTE.format(moved="")]
    # 4 anchors, 10 s: 30 s apart
    (note,) = ranging_notes(RangingConfig(interval_s=10.0, min_anchors=4), None, 4)
    assert "interval_s = 30 s apart" in note and "below 30 s none" in note
    # ranges 2 x 0.5 = 1 s apart: within MAX_EPOCH_SPREAD_S, no note; 2 x 0.6 beyond it
    assert ranging_notes(RangingConfig(interval_s=0.5), None, 4) == []
    assert len(ranging_notes(RangingConfig(interval_s=0.6), None, 4)) == 1
    # no orbiter fixes asked: nothing to say, whatever the run gave
    off = RangingConfig(orbiter_fixes=False)
    assert ranging_notes(off, None, 4) == []
    assert ranging_notes(off, RangingResult(fixes=[_fix("mixed-epochs")]), 4) == []
    # simultaneous: the default window (half an interval) is fine
    assert ranging_notes(RangingConfig(schedule="simultaneous"), None, 4) == []
    stale = (
        "ranging: fix_window_s = {w} s >= interval_s = {i} s lets a fix reuse the last "
        "range of a probe that left contact up to {w} s earlier; such fixes are flagged "
        '"mixed-epochs". Set ranging.fix_window_s below interval_s (0: half an interval).'
    )
    for win, interval in ((60.0, 60.0), (90.0, 60.0), (1.5, 1.5)):
        cfg = RangingConfig(schedule="simultaneous", fix_window_s=win, interval_s=interval)
        assert ranging_notes(cfg, None, 4) == [stale.format(w=f"{win:g}", i=f"{interval:g}")]
    for win, interval in ((59.0, 60.0), (1.0, 1.0), (0.5, 0.5)):
        cfg = RangingConfig(schedule="simultaneous", fix_window_s=win, interval_s=interval)
        assert ranging_notes(cfg, None, 4) == [], (win, interval)
    off = RangingConfig(schedule="simultaneous", fix_window_s=90.0, orbiter_fixes=False)
    assert ranging_notes(off, None, 4) == []


def test_ranging_notes_on_a_run():
    from relaysim.estimation.measurements import RangeRecord
    from relaysim.network.ranging import RangingResult
    from relaysim.network.ranging_notes import STATUS_CAUSES, ranging_notes

    rec = RangeRecord(0.0, 1.0, 0.5, "relay", "p1", (0, 0, 0), (0, 0, 0), (0, 0, 0), 0.0, 1, 1)
    sim = RangingConfig(schedule="simultaneous", interval_s=20.0)
    # ranges but no orbiter fix (probe fixes do not count)
    res = RangingResult(ranges=[rec], fixes=[_fix("ok", kind="probe")])
    assert ranging_notes(sim, res, 5) == [
        "ranging: no orbiter fix: never 3 (min_anchors) of the 5 probes ranged within "
        "fix_window_s = 10 s of each other."
    ]
    assert ranging_notes(sim, RangingResult(), 5) == []  # no range at all: nothing to say
    # one orbiter fix ok: no note
    res = RangingResult(ranges=[rec], fixes=[_fix("inconsistent"), _fix("ok")])
    assert ranging_notes(sim, res, 5) == []
    # all flagged: counts by decreasing count, the cause of the commonest status
    fixes = [_fix("degenerate"), *[_fix("inconsistent")] * 3, _fix("degenerate", "probe")]
    fixes += [_fix("not-converged")] * 2
    (note,) = ranging_notes(sim, RangingResult(ranges=[rec], fixes=fixes), 5)
    assert note == (
        "ranging: none of the 6 orbiter fixes is ok (inconsistent 3, not-converged 2, "
        f"degenerate 1); likely cause: {STATUS_CAUSES['inconsistent']}."
    )
    # ties keep the first status met
    fixes = [_fix("degenerate"), _fix("implausible"), _fix("implausible"), _fix("degenerate")]
    (note,) = ranging_notes(sim, RangingResult(ranges=[rec], fixes=fixes), 5)
    assert note == (
        "ranging: none of the 4 orbiter fixes is ok (degenerate 2, implausible 2); likely "
        f"cause: {STATUS_CAUSES['degenerate']}."
    )
    # round-robin settings explain any flagged run as mixed epochs
    fixes = [_fix("inconsistent")] * 2
    notes = ranging_notes(RangingConfig(), RangingResult(ranges=[rec], fixes=fixes), 5)
    assert notes[1] == (
        "ranging: none of the 2 orbiter fixes is ok (inconsistent 2); likely cause: "
        f"{STATUS_CAUSES['mixed-epochs']}."
    )
    stale = RangingConfig(schedule="simultaneous", fix_window_s=40.0, interval_s=20.0)
    notes = ranging_notes(stale, RangingResult(ranges=[rec], fixes=fixes), 5)
    assert notes[1].endswith(f"likely cause: {STATUS_CAUSES['mixed-epochs']}.")
    # a status without a known cause: the first fix's message, else the status itself
    fixes = [_fix("odd", message="solver said so"), _fix("odd")]
    (note,) = ranging_notes(sim, RangingResult(ranges=[rec], fixes=fixes), 5)
    assert note.endswith("(odd 2); likely cause: solver said so.")
    (note,) = ranging_notes(sim, RangingResult(ranges=[rec], fixes=[_fix("odd")]), 5)
    assert note.endswith("(odd 1); likely cause: odd.")


@pytest.mark.parametrize("method", ["lls", "gauss-newton"])
def test_fix_records_carry_their_epoch_and_method(setup, method):
    # an orbiter fix is at the latest tag of its round (simultaneous: the round's tags),
    # a probe fix at the end of its pass; the orbiter fixes by the configured method, the
    # probe fixes by Gauss-Newton; the error is against the truth at that epoch
    g, probes, _ = setup
    res, windows = _run(setup, seed=3, schedule="simultaneous", fix_method=method,
                        interval_s=30.0)  # fmt: skip
    tags = {r.t_tag_s for r in res.ranges}
    orb = [f for f in res.fixes if f.kind == "orbiter"]
    prb = [f for f in res.fixes if f.kind == "probe"]
    assert orb and prb
    for f in orb:
        assert isinstance(f.t_s, float) and f.t_s in tags
        assert f.method == method
        err = np.linalg.norm(np.array(f.position_m) - g.traj.position(f.t_s))
        assert f.error_m == pytest.approx(err, rel=1e-12, abs=1e-12)
    for f in prb:
        assert f.t_s in set(windows[("relay", f.target)][:, 1])
        assert f.method == "gauss-newton"
        if f.status == "ok":
            err = np.linalg.norm(np.array(f.position_m) - probes[f.target])
            assert f.error_m == pytest.approx(err, rel=1e-12, abs=1e-12)
    assert [f.t_s for f in res.fixes] == sorted(f.t_s for f in res.fixes)


def test_fix_window_defaults():
    # round-robin: one interval per probe (at least one); simultaneous: half an interval
    rr = RangingConfig(interval_s=60.0)
    assert [rr.window_s(n) for n in (0, 1, 2, 4)] == [60.0, 60.0, 120.0, 240.0]
    assert RangingConfig(schedule="simultaneous", interval_s=60.0).window_s(4) == 30.0
    assert RangingConfig(schedule="simultaneous", interval_s=8.0).window_s(1) == 4.0
    assert RangingConfig(fix_window_s=7.0).window_s(4) == 7.0
    assert RangingConfig(fix_window_s=0.0, schedule="simultaneous").window_s(4) == 0.0


def test_mixed_epoch_fixes_say_how_far_apart(setup):
    # round-robin: a fix combines ranges tagged (at least) two intervals apart; the fix
    # says so and how far, and its Gauss-Newton iterations are counted
    res, _ = _run(setup, interval_s=30.0, probe_fixes=False)
    orb = [f for f in res.fixes if f.kind == "orbiter"]
    assert orb
    for f in orb:
        assert isinstance(f.iterations, int) and f.iterations >= 1
        if f.status == "mixed-epochs":
            spread = float(f.message.split("ranges from epochs ")[1].split(" s apart")[0])
            assert spread >= 2 * 30.0 - 1.0
            assert f.message.endswith(
                "the orbiter's motion between them is not modelled (use schedule = simultaneous)"
            )
    assert any(f.status == "mixed-epochs" for f in orb)
    sim, _ = _run(setup, seed=3, schedule="simultaneous", interval_s=30.0)
    ok = [f for f in sim.fixes if f.status == "ok"]
    assert ok and all(f.message == "ok" for f in ok)  # the solver's message, passed on


# --- a kinematic orbiter over a non-rotating body: exchanges by hand (issue 17) -----------
# The orbiter flies a circle of radius 5 km, 20 km above four probes near the origin
# (period 2000 s, 16 m/s); omega = 0, so the body frame is inertial and a probe is fixed.
# Reference light time: the uplink leaves r(t_tx) and reaches the probe p after
# |r(t_tx) - p| / c; the reply leaves at t2 = t_tx + dt_up + d and meets the orbiter
# after the root x of |r(t2 + x) - p| = c x (scipy brentq).

SITES = {
    "p1": np.array([3000.0, 0.0, 50.0]),
    "p2": np.array([-1500.0, 2600.0, -80.0]),
    "p3": np.array([-1500.0, -2600.0, 30.0]),
    "p4": np.array([0.0, 0.0, 120.0]),
}


def _circle_traj(t_end_s, radius_m=5000.0, height_m=20000.0, period_s=2000.0):
    from relaysim.physics.trajectory import Trajectory

    n = 2 * np.pi / period_s

    def states(t):
        t = np.asarray(t, dtype=float)
        c, s = np.cos(n * t), np.sin(n * t)
        z = np.zeros_like(t)
        return np.column_stack(
            [radius_m * c, radius_m * s, z + height_m, -radius_m * n * s, radius_m * n * c, z]
        )

    nodes = np.array([0.0, t_end_s])
    return Trajectory("relay", 0.0, 0.0, t_end_s, "ok", "", nodes, states(nodes), states)


def _exchange_ref(traj, p, t_tx, d):
    from scipy.optimize import brentq

    r = lambda t: traj.position(np.array([t]))[0]  # noqa: E731
    dt_up = np.linalg.norm(r(t_tx) - p) / C_M_S
    t2 = t_tx + dt_up + d
    dt_down = brentq(lambda x: np.linalg.norm(r(t2 + x) - p) - C_M_S * x, 0.0, 1e-3, xtol=1e-16)
    return dt_up, dt_down


def _ticks_ref(windows, interval_s, t_stop_s):
    """{(tick, probe)}: ticks k * interval_s < t_stop_s inside a window [start, end)."""
    out = set()
    for (_o, p), w in windows.items():
        for a, b in w:
            k = np.arange(0, int(t_stop_s / interval_s) + 2)
            t = k * interval_s
            out |= {(float(x), p) for x in t[(t >= a) & (t < b) & (t < t_stop_s)]}
    return out


def _kin_run(windows, t_end_s=100.0, duration_s=None, seed=0, prior=None, sites=SITES, **kw):
    kw.setdefault("range_sigma_m", 1e-6)
    cfg = RangingConfig(**kw)
    traj = _circle_traj(t_end_s)
    res = simulate_ranging(cfg, {"relay": traj}, sites, windows, 0.0,
                           t_end_s if duration_s is None else duration_s,
                           np.random.default_rng(seed), prior)  # fmt: skip
    return res, traj, cfg


@pytest.mark.parametrize("tag", ["midpoint", "transmit", "receive"])
def test_kinematic_exchanges_against_the_light_time_equation(tag):
    # p4 has no window (no key at all); p2's window starts between ticks, p3's ends on one
    windows = {
        ("relay", "p1"): np.array([[0.0, 100.0]]),
        ("relay", "p2"): np.array([[15.0, 60.5]]),
        ("relay", "p3"): np.array([[30.0, 90.0]]),
    }
    d = 0.01
    res, traj, cfg = _kin_run(windows, schedule="simultaneous", interval_s=10.0,
                              processing_delay_s=d, time_tag=tag)  # fmt: skip
    # exchanges stop reply_guard_s (1 s) before the trajectory ends: ticks < 99 s
    want = _ticks_ref(windows, 10.0, 99.0)
    assert {(r.t_tx_s, r.probe) for r in res.ranges} == want
    assert len(res.ranges) == len(want)
    for r in res.ranges:
        p = SITES[r.probe]
        dt_up, dt_down = _exchange_ref(traj, p, r.t_tx_s, d)
        t_rx = r.t_tx_s + dt_up + d + dt_down
        assert r.t_rx_s == pytest.approx(t_rx, abs=1e-12)
        t_tag = {"midpoint": 0.5 * (r.t_tx_s + t_rx), "transmit": r.t_tx_s, "receive": t_rx}[tag]
        assert r.t_tag_s == pytest.approx(t_tag, abs=1e-12)
        assert r.orbiter == "relay" and r.delay_s == d
        np.testing.assert_allclose(r.r_orbiter_tx_m, traj.position(r.t_tx_s), atol=1e-6)
        np.testing.assert_allclose(r.r_orbiter_rx_m, traj.position(t_rx), atol=1e-6)
        np.testing.assert_array_equal(r.r_probe_m, p)
        assert r.true_range_m == pytest.approx(np.linalg.norm(traj.position(t_tag) - p), abs=1e-6)
        # the nominal delay is removed; the noise is 1 um
        assert r.measured_range_m == pytest.approx(0.5 * C_M_S * (dt_up + dt_down), abs=1e-5)
    assert [r.t_rx_s for r in res.ranges] == sorted(r.t_rx_s for r in res.ranges)
    # events: a timeout to each tick with a probe in contact, one per reply, one per pass
    n_ticks = len({t for t, _ in want})
    assert res.n_events == n_ticks + len(res.ranges) + len(windows)
    n_fix = len(res.fixes)
    assert res.message == f"{len(res.ranges)} exchanges, {n_fix} fixes " + (
        f"({sum(f.status != 'ok' for f in res.fixes)} not ok)"
    )


def test_kinematic_fixes_recover_the_truth():
    # all four probes in view throughout: each simultaneous round fixes the orbiter (4
    # anchors) at the round's latest tag, to the truth there within 5 CRLB (+ 0.1 mm for
    # the probes' tags, up to 1e-5 s apart at 16 m/s); each pass fixes its probe from a
    # prior 50 m off, within 5 CRLB too; CRLB = sigma x PDOP
    sigma = 1e-4
    windows = {("relay", p): np.array([[0.0, 400.0]]) for p in SITES}
    prior = {p: r + np.array([30.0, -40.0, 0.0]) for p, r in SITES.items()}
    res, traj, cfg = _kin_run(windows, t_end_s=400.0, schedule="simultaneous",
                              interval_s=20.0, range_sigma_m=sigma, prior=prior)  # fmt: skip
    orb = [f for f in res.fixes if f.kind == "orbiter"]
    by_tick: dict[float, list] = {}
    for r in res.ranges:
        by_tick.setdefault(r.t_tx_s, []).append(r)
    assert len(orb) == len(by_tick) == 20  # ticks 0, 20, ..., 380 (< 399)
    for f, recs in zip(orb, (by_tick[t] for t in sorted(by_tick)), strict=True):
        assert f.t_s == max(r.t_tag_s for r in recs)
        assert (f.target, f.status, f.n_anchors, f.method) == ("relay", "ok", 4, "gauss-newton")
        truth = traj.position(f.t_s)
        assert np.linalg.norm(np.array(f.position_m) - truth) < 5 * f.crlb_m + 1e-4
        assert f.error_m == pytest.approx(np.linalg.norm(np.array(f.position_m) - truth))
        assert f.crlb_m == pytest.approx(sigma * f.pdop, rel=1e-9) and 1.0 < f.pdop < 1e4
    prb = [f for f in res.fixes if f.kind == "probe"]
    assert sorted(f.target for f in prb) == sorted(SITES)
    for f in prb:
        assert (f.t_s, f.status, f.n_anchors) == (400.0, "ok", 20)
        assert f.crlb_m == pytest.approx(sigma * f.pdop, rel=1e-9)
        assert f.error_m == pytest.approx(np.linalg.norm(np.array(f.position_m) - SITES[f.target]))
        assert f.error_m < 5 * f.crlb_m + 1e-4
    # one probe fewer than min_anchors: no orbiter fix at all
    res5, _, _ = _kin_run(windows, t_end_s=400.0, schedule="simultaneous", interval_s=20.0,
                          min_anchors=5, probe_fixes=False)  # fmt: skip
    assert res5.fixes == [] and len(res5.ranges) == 80


def test_a_pass_with_too_few_ranges_gets_a_flagged_fix():
    # p1: 3 ticks in its pass [0, 25) at 10 s, below min_pass_samples = 4; with
    # downsampling by 2, p2's 6 ticks give 3 ranges: flagged too; p3's 10 give 5: fixed
    windows = {
        ("relay", "p1"): np.array([[0.0, 25.0]]),
        ("relay", "p2"): np.array([[0.0, 55.0]]),
        ("relay", "p3"): np.array([[0.0, 95.0]]),
        ("relay", "p4"): np.array([[0.0, 95.0]]),
    }
    prior = {p: r + 10.0 for p, r in SITES.items()}
    res, _, _ = _kin_run(windows, schedule="simultaneous", interval_s=10.0, prior=prior,
                         probe_fix_downsample=2, orbiter_fixes=False)  # fmt: skip
    fx = {f.target: f for f in res.fixes}
    assert set(fx) == set(SITES) and all(f.kind == "probe" for f in fx.values())
    for p, n, t in (("p1", 2, 25.0), ("p2", 3, 55.0)):
        f = fx[p]
        assert (f.t_s, f.status, f.n_anchors, f.iterations) == (t, "too-few-anchors", n, 0)
        assert f.message == f"{n} ranges in the pass < 4"
        assert (f.error_m, f.crlb_m, f.pdop) == (np.inf, np.inf, np.inf)
        np.testing.assert_array_equal(f.position_m, prior[p])
        assert f.method == "gauss-newton"
    assert (fx["p3"].status, fx["p3"].n_anchors, fx["p3"].t_s) == ("ok", 5, 95.0)


def test_exchanges_keep_up_with_short_intervals():
    # half-second ticks, three probes each: every exchange of every tick is made (the
    # interrogator never waits longer than the replies take)
    windows = {("relay", p): np.array([[0.0, 30.0]]) for p in ("p1", "p2", "p3")}
    res, _, _ = _kin_run(windows, t_end_s=40.0, schedule="simultaneous", interval_s=0.5,
                         probe_fixes=False)  # fmt: skip
    assert {(r.t_tx_s, r.probe) for r in res.ranges} == _ticks_ref(windows, 0.5, 39.0)
    assert len(res.ranges) == 3 * 60


def test_exchanges_stop_a_reply_guard_before_the_trajectory_ends():
    windows = {("relay", "p1"): np.array([[0.0, 200.0]])}
    for guard, last in ((1.0, 90.0), (15.0, 80.0)):
        res, _, _ = _kin_run(windows, duration_s=100.0, reply_guard_s=guard, interval_s=10.0,
                             probe_fixes=False, orbiter_fixes=False)  # fmt: skip
        assert max(r.t_tx_s for r in res.ranges) == last, guard
    # the run ends before the trajectory does: ticks < duration_s
    res, _, _ = _kin_run(windows, duration_s=45.0, interval_s=10.0, probe_fixes=False)
    assert [r.t_tx_s for r in res.ranges] == [0.0, 10.0, 20.0, 30.0, 40.0]


def test_trajectories_must_spin_with_the_body():
    windows = {("relay", "p1"): np.array([[0.0, 50.0]])}
    traj = _circle_traj(100.0)
    cfg = RangingConfig()
    for omega in (1e-3, 3.3e-4 * (1 + 1e-10)):
        traj.omega_rad_s = 3.3e-4
        with pytest.raises(ValueError, match=r"trajectory 'relay' spins at 0.00033 != "):
            simulate_ranging(cfg, {"relay": traj}, SITES, windows, omega, 100.0,
                             np.random.default_rng(0))  # fmt: skip


def test_probe_positions_of_any_three_element_shape():
    # a site given as a (1, 3) row or a list acts as its (3,) position
    windows = {("relay", p): np.array([[0.0, 60.0]]) for p in SITES}
    sites = {p: (r[None, :] if p in ("p1", "p3") else list(r)) for p, r in SITES.items()}
    res, _, _ = _kin_run(windows, sites=sites, schedule="simultaneous", interval_s=20.0)
    ref, _, _ = _kin_run(windows, schedule="simultaneous", interval_s=20.0)
    assert [r.measured_range_m for r in res.ranges] == [r.measured_range_m for r in ref.ranges]
    assert [tuple(f.position_m) for f in res.fixes] == [tuple(f.position_m) for f in ref.fixes]


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.lists(st.integers(-3, 40), max_size=6, unique=True), min_size=1, max_size=3),
    st.sampled_from([1.0, 2.0, 2.5]),
    st.integers(5, 45),
)
def test_tick_plan_against_a_scan(edge_lists, interval_s, t_stop):
    # ticks k * interval_s (k >= 0) before t_stop at which some probe is in a window
    # [start, end), and which probes are (edges on the tick grid hit it exactly)
    from relaysim.network.ranging import _tick_plan

    order = [f"p{j}" for j in range(len(edge_lists))]
    wins = {}
    for name, e in zip(order, edge_lists, strict=True):
        e = np.sort(np.array(e, dtype=float))
        wins[name] = e[: len(e) // 2 * 2].reshape(-1, 2) * interval_s / 2
    t, inside = _tick_plan(wins, order, float(t_stop), interval_s)
    grid = np.arange(0, int(t_stop / interval_s) + 2) * interval_s
    grid = grid[grid < t_stop]
    ref = np.array([[any(a <= x < b for a, b in wins[n]) for n in order] for x in grid])
    ref = ref.reshape(len(grid), len(order))
    keep = ref.any(axis=1)
    np.testing.assert_array_equal(t, grid[keep])
    assert inside.dtype == bool and inside.shape == (keep.sum(), len(order))
    np.testing.assert_array_equal(inside, ref[keep])


def test_orbiter_fixes_use_the_gauss_newton_settings_and_the_previous_fix():
    # 20 s between rounds: the orbiter moves 320 m, so a fix started from the previous one
    # needs more than one step (after one, ~320^2 / 20 km = 5 m is left, above the 0.1 mm
    # tolerance), while one started from the three-sphere solution of noise-free ranges
    # is done in one. guess_max_age_s decides which.
    windows = {("relay", p): np.array([[0.0, 400.0]]) for p in SITES}
    kw = dict(t_end_s=400.0, schedule="simultaneous", interval_s=20.0, probe_fixes=False)

    def orbiter_fixes(**more):
        res, _, _ = _kin_run(windows, **kw, **more)
        fx = [f for f in res.fixes if f.kind == "orbiter"]
        assert len(fx) == 20
        return fx

    warm = orbiter_fixes()
    assert all(f.status == "ok" for f in warm)
    assert warm[0].iterations == 1 and all(f.iterations > 1 for f in warm[1:])
    cold = orbiter_fixes(guess_max_age_s=10.0)  # the previous fix is always too old
    assert all(f.status == "ok" and f.iterations == 1 for f in cold)
    # a fixed count of steps: exactly one; from a warm start the ~5 m left after it
    # fails the residual gate
    one = orbiter_fixes(gn_iterations=1)
    assert all(f.iterations == 1 for f in one)
    assert one[0].status == "ok" and all(f.status == "inconsistent" for f in one[1:])
    # a 100 m tolerance: the first step (~320 m) goes on, the second (~5 m) stops
    loose = orbiter_fixes(gn_tol_m=100.0)
    assert all(f.status == "ok" and f.iterations == 2 for f in loose[1:])
    # at most one step: a warm start cannot converge in it, and trilaterate redoes the
    # fix by Levenberg-Marquardt (fallback)
    capped = orbiter_fixes(gn_max_iterations=1)
    assert capped[0].message == "ok"
    assert all(f.status == "ok" and f.message.startswith("LM fallback") for f in capped[1:])
    # LLS: no Gauss-Newton settings apply
    lls = orbiter_fixes(fix_method="lls", gn_max_iterations=1)
    assert all(f.status == "ok" and f.method == "lls" for f in lls)


def test_a_pass_owns_the_ranges_sent_within_it():
    # p1's two passes touch at 30 s: the tick at 30 belongs to the second. Pass 1 has
    # ticks 0, 10, 20 (3 < min_pass_samples = 4: flagged), pass 2 30, 40, 50, 60 (4:
    # fixed); p2's pass [1, 5] holds no tick at all
    windows = {("relay", "p1"): np.array([[0.0, 30.0], [30.0, 70.0]]),
               ("relay", "p2"): np.array([[1.0, 5.0]])}  # fmt: skip
    res, _, _ = _kin_run(windows, schedule="simultaneous", interval_s=10.0,
                         orbiter_fixes=False)  # fmt: skip
    fx = [(f.target, f.t_s, f.status, f.n_anchors) for f in res.fixes]
    assert fx == [("p2", 5.0, "too-few-anchors", 0), ("p1", 30.0, "too-few-anchors", 3),
                  ("p1", 70.0, "ok", 4)]  # fmt: skip
    assert res.fixes[0].message == "0 ranges in the pass < 4"


def test_probe_fixes_use_the_gauss_newton_settings():
    # the prior is 50 m off: a 100 m tolerance stops after the first step; a cap of one
    # step cannot converge to 1e-4 m, so trilaterate redoes the fix by Levenberg-Marquardt
    windows = {("relay", p): np.array([[0.0, 400.0]]) for p in SITES}
    prior = {p: r + np.array([30.0, -40.0, 0.0]) for p, r in SITES.items()}
    kw = dict(t_end_s=400.0, schedule="simultaneous", interval_s=20.0, prior=prior,
              orbiter_fixes=False)  # fmt: skip
    for more, check in (
        ({}, lambda f: f.iterations > 1 and f.message == "ok"),
        ({"gn_tol_m": 100.0}, lambda f: f.iterations == 1),
        ({"gn_max_iterations": 1}, lambda f: f.message.startswith("LM fallback")),
    ):
        res, _, _ = _kin_run(windows, **kw, **more)
        assert len(res.fixes) == 4 and all(check(f) for f in res.fixes), more


def test_replies_after_the_run_are_not_recorded():
    # the run lasts duration_s + 2 reply_guard_s = 104 s; with a 5 s tick and a long
    # processing delay, the last reply (tick 95 s) lands inside it for d = 7.5 s
    # (102.5 s) and after it for d = 9.5 s (104.5 s)
    windows = {("relay", "p1"): np.array([[0.0, 200.0]])}
    for d, last in ((7.5, 95.0), (9.5, 90.0)):
        res, _, _ = _kin_run(windows, t_end_s=200.0, duration_s=100.0, interval_s=5.0,
                             processing_delay_s=d, reply_guard_s=2.0, probe_fixes=False,
                             orbiter_fixes=False)  # fmt: skip
        assert max(r.t_tx_s for r in res.ranges) == last, d
        assert len(res.ranges) == last / 5.0 + 1


def test_config_errors_name_the_key_and_the_value():
    cases = [
        ({"fix_method": "x"}, "unknown ranging.fix_method 'x'; valid: gauss-newton, lls"),
        ({"time_tag": "x"}, "valid: midpoint, receive, transmit"),
        ({"range_sigma_m": -1.0}, "ranging.range_sigma_m must be > 0, got -1.0"),
        ({"reply_guard_s": 0.0}, "ranging.reply_guard_s must be > 0, got 0.0"),
        ({"processing_delay_s": -0.5}, "ranging.processing_delay_s must be >= 0, got -0.5"),
        ({"processing_jitter_s": -2.0}, "ranging.processing_jitter_s must be >= 0, got -2.0"),
        ({"min_anchors": 2}, "ranging.min_anchors must be >= 3, got 2"),
        ({"probe_fix_downsample": 0}, "ranging.probe_fix_downsample must be >= 1, got 0"),
        ({"min_pass_samples": 2}, "ranging.min_pass_samples must be >= 3, got 2"),
    ]
    for kw, msg in cases:
        with pytest.raises(ValueError) as e:
            RangingConfig(**kw)
        assert msg in str(e.value), kw
    # the smallest values allowed
    RangingConfig(processing_delay_s=0.0, processing_jitter_s=0.0, min_anchors=3,
                  probe_fix_downsample=1, min_pass_samples=3)  # fmt: skip


# --- the generator's draws, the inclusive cut-offs and the gates in a run (issue 17) -------
# LIFTED: the sites 10 km up the z axis (the body's centre stays at the origin), so that
# any three of them have their mean, the outward direction of the side gate, along +z
# (p1, p2 and p3 of SITES average to the origin itself); the orbiter is 10 km above them.

LIFTED = {p: r + np.array([0.0, 0.0, 10000.0]) for p, r in SITES.items()}


def test_a_seed_replays_the_jitter_and_the_range_noise():
    # One probe, one exchange per round: a run is reproducible from its seed, each round
    # drawing the processing jitter (only when it is on) and then the range noise, one
    # value per probe. Measured = c (t_rx - t_tx - d_nominal) / 2 + noise (module
    # docstring), so the noise is read back from the record's epochs (rounding ~1e-5 m).
    windows = {("relay", "p1"): np.array([[0.0, 100.0]])}
    d, sigma, sigma_d = 0.01, 1.0, 3e-9
    for jitter in (0.0, sigma_d):
        res, _, _ = _kin_run(windows, seed=7, interval_s=10.0, processing_delay_s=d,
                             processing_jitter_s=jitter, range_sigma_m=sigma,
                             orbiter_fixes=False, probe_fixes=False)  # fmt: skip
        assert len(res.ranges) == 10  # ticks 0 .. 90
        ref = np.random.default_rng(7)
        for r in res.ranges:
            j = ref.normal(0.0, jitter) if jitter > 0.0 else 0.0
            noise = ref.normal(0.0, sigma)
            assert r.delay_s == pytest.approx(d + j, abs=1e-15), jitter
            got = r.measured_range_m - 0.5 * C_M_S * (r.t_rx_s - r.t_tx_s - d)
            assert got == pytest.approx(noise, abs=1e-4), (jitter, r.t_tx_s)


def test_the_fix_window_and_min_anchors_are_inclusive():
    # Transmit tags: every tag is its tick, so the ages are exact. p4 is in view for the
    # ticks 0 and 10 only; with fix_window_s = 10 s its range of 10 s is still within the
    # window at 20 s (age 10 s, the "fix_window_s >= interval_s" reuse the notes warn
    # of), not at 30 s; three fresh probes are min_anchors = 3: a fix every round
    windows = {("relay", p): np.array([[0.0, 100.0]]) for p in ("p1", "p2", "p3")}
    windows[("relay", "p4")] = np.array([[0.0, 15.0]])
    kw = dict(schedule="simultaneous", interval_s=10.0, fix_window_s=10.0, time_tag="transmit",
              probe_fixes=False)  # fmt: skip
    res, _, _ = _kin_run(windows, sites=LIFTED, **kw)
    got = [(f.t_s, f.n_anchors) for f in res.fixes]
    assert got == [(0.0, 4), (10.0, 4), (20.0, 4)] + [(10.0 * k, 3) for k in range(3, 10)]
    assert res.fixes[2].status == "mixed-epochs" and "epochs 10 s apart" in res.fixes[2].message
    assert all(f.status == "ok" for f in res.fixes[3:])
    # four anchors asked: fixes while p4's range is fresh, none after
    res4, _, _ = _kin_run(windows, sites=LIFTED, min_anchors=4, **kw)
    assert [(f.t_s, f.n_anchors) for f in res4.fixes] == [(0.0, 4), (10.0, 4), (20.0, 4)]


def test_the_previous_fix_is_the_guess_up_to_guess_max_age_s_inclusive():
    # transmit tags 20 s apart exactly: guess_max_age_s = 20 s still starts each fix from
    # the previous one (320 m off: several steps), just below it from the three-sphere
    # solution of the noise-free ranges (one step)
    windows = {("relay", p): np.array([[0.0, 200.0]]) for p in SITES}
    kw = dict(t_end_s=200.0, schedule="simultaneous", interval_s=20.0, time_tag="transmit",
              probe_fixes=False)  # fmt: skip
    warm, _, _ = _kin_run(windows, guess_max_age_s=20.0, **kw)
    cold, _, _ = _kin_run(windows, guess_max_age_s=19.99, **kw)
    for fx in (warm, cold):
        assert len(fx.fixes) == 10 and all(f.status == "ok" for f in fx.fixes)
        assert fx.fixes[0].iterations == 1
    assert all(f.iterations > 1 for f in warm.fixes[1:])
    assert all(f.iterations == 1 for f in cold.fixes[1:])


def test_round_robin_fixes_are_flagged_beyond_one_second_of_spread():
    # An orbiter that hardly moves (3e-5 m/s), so that ranges of different epochs agree;
    # round-robin over three probes, transmit tags: a fix combines ranges tagged 2
    # intervals apart. 2 x 0.5 s = 1 s is within MAX_EPOCH_SPREAD_S (ok), 2 x 0.6 s not.
    from relaysim.estimation.snapshot import MAX_EPOCH_SPREAD_S

    assert MAX_EPOCH_SPREAD_S == 1.0
    sites = {p: LIFTED[p] for p in ("p1", "p2", "p3")}
    windows = {("relay", p): np.array([[0.0, 10.0]]) for p in sites}
    cfg_kw = dict(time_tag="transmit", range_sigma_m=1e-6, probe_fixes=False)
    traj = _circle_traj(20.0, period_s=1e9)
    for interval, status in ((0.5, "ok"), (0.6, "mixed-epochs")):
        cfg = RangingConfig(interval_s=interval, **cfg_kw)
        res = simulate_ranging(cfg, {"relay": traj}, sites, windows, 0.0, 12.0,
                               np.random.default_rng(0))  # fmt: skip
        ticks = [r.t_tx_s for r in res.ranges]
        assert [f.t_s for f in res.fixes] == ticks[2:]  # from the third range on
        assert all(f.n_anchors == 3 and f.error_m < 1e-3 for f in res.fixes)
        assert {f.status for f in res.fixes} == {status}, interval
        if status != "ok":
            assert all(f.message.startswith("ranges from epochs 1.2 s apart: ") for f in res.fixes)


def test_an_orbiter_fix_below_the_probes_plane_is_implausible():
    # the orbiter flies 20 km *below* the probes (their mean points along +z): the LLS
    # fix of four anchors is the truth, and lies on the wrong side of the probes' plane;
    # Gauss-Newton, started on the outward side, finds the mirror, which the 4th range
    # rejects
    windows = {("relay", p): np.array([[0.0, 100.0]]) for p in SITES}
    traj = _circle_traj(100.0, height_m=-20000.0)
    for method, status in (("lls", "implausible"), ("gauss-newton", "inconsistent")):
        cfg = RangingConfig(schedule="simultaneous", interval_s=20.0, range_sigma_m=1e-6,
                            fix_method=method, probe_fixes=False)  # fmt: skip
        res = simulate_ranging(cfg, {"relay": traj}, SITES, windows, 0.0, 100.0,
                               np.random.default_rng(0))  # fmt: skip
        assert len(res.fixes) == 5 and {f.status for f in res.fixes} == {status}, method
        if method == "lls":
            assert all(f.error_m < 1e-3 for f in res.fixes)
            below = "fix below the probes' plane (mirror solution inside the body)"
            assert {f.message for f in res.fixes} == {below}
        else:
            assert all(f.error_m > 3.9e4 for f in res.fixes)  # the mirror, 2 x 20 km off


def test_a_probe_fix_waits_for_the_last_reply_of_its_pass():
    # p1's pass ends at 30.2 s; the tick at 30 s is in it and its reply (0.5 s delay)
    # lands at ~30.5 s: the fix, made reply_guard_s (1 s) after the pass ends, has all
    # four ranges. p2's pass starts when the run (40 s) ends: not in the run, no fix.
    windows = {("relay", "p1"): np.array([[0.0, 30.2]]),
               ("relay", "p2"): np.array([[40.0, 90.0]])}  # fmt: skip
    res, _, _ = _kin_run(windows, duration_s=40.0, schedule="simultaneous", interval_s=10.0,
                         processing_delay_s=0.5, orbiter_fixes=False)  # fmt: skip
    assert [r.t_tx_s for r in res.ranges] == [0.0, 10.0, 20.0, 30.0]
    assert res.ranges[-1].t_rx_s > 30.5
    assert [(f.target, f.t_s, f.status, f.n_anchors) for f in res.fixes] == [("p1", 30.2, "ok", 4)]
