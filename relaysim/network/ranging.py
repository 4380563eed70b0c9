"""Two-way ranging exchanges and position fixes as SimPy processes.

Per orbiter, an interrogator process visits the ticks k * interval_s at which at least
one probe is in contact (``windows``), so the event loop has events only at exchanges.
At a tick the schedule (registry :data:`SCHEDULES`) picks the probes to range, the
light-time solver (:func:`relaysim.physics.lighttime.two_way_light_time`) gives the
epochs, the process yields a timeout to each reply's t_rx and appends a frozen
:class:`RangeRecord`; the round's records then go into a simpy.Store.

Estimators consume those records:

- orbiter fix: each round, the latest range of every probe whose tag is within
  ``fix_window_s`` of the round's; with >= ``min_anchors`` of them, a fix of the orbiter
  (anchors: the probes, body frame) by ``fix_method``, the previous fix as initial guess.
- probe fix: after each contact window (plus ``reply_guard_s``), the window's ranges of
  that probe with every ``probe_fix_downsample``-th sample kept, anchors at the known
  orbiter positions (body frame) at the tag epochs; Gauss-Newton to convergence.

Measured range = c (t_rx - t_tx - d_nominal)/2 + N(0, sigma^2): a processing-delay
jitter (unknown to the orbiter) enters as c * jitter / 2. Each fix is a
:class:`FixRecord` with its error against the truth and the CRLB at the truth.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import simpy

from relaysim.estimation.bounds import range_crlb
from relaysim.estimation.trilateration import FIX_METHODS, trilaterate
from relaysim.physics.constants import C_M_S
from relaysim.physics.lighttime import TIME_TAGS, two_way_light_time
from relaysim.physics.registry import lookup
from relaysim.physics.trajectory import Trajectory


def _round_robin(candidates: list[str], last: str | None, order: list[str]) -> list[str]:
    """The next probe in ``order`` after ``last`` that is among the candidates."""
    start = (order.index(last) + 1) if last in order else 0
    for k in range(len(order)):
        name = order[(start + k) % len(order)]
        if name in candidates:
            return [name]
    return []


def _simultaneous(candidates: list[str], last: str | None, order: list[str]) -> list[str]:
    """Every probe in contact."""
    return [p for p in order if p in candidates]


SCHEDULES: dict[str, Callable[[list[str], str | None, list[str]], list[str]]] = {
    "round-robin": _round_robin,
    "simultaneous": _simultaneous,
}
"""Ranging schedule -> rule (probes in contact, last ranged, all probes) -> probes to range."""


@dataclass(frozen=True)
class RangingConfig:
    """Ranging settings (SI). fix_window_s None: interval_s x number of probes for
    round-robin, interval_s / 2 for simultaneous. gn_iterations None: to convergence."""

    interval_s: float = 60.0
    processing_delay_s: float = 0.0
    processing_jitter_s: float = 0.0
    range_sigma_m: float = 0.316
    schedule: str = "round-robin"
    time_tag: str = "midpoint"
    fix_method: str = "gauss-newton"
    gn_iterations: int | None = None
    gn_tol_m: float = 1e-4
    gn_max_iterations: int = 50
    min_anchors: int = 3
    fix_window_s: float | None = None
    guess_max_age_s: float = 600.0
    orbiter_fixes: bool = True
    probe_fixes: bool = True
    probe_fix_downsample: int = 1
    min_pass_samples: int = 4
    reply_guard_s: float = 1.0

    def __post_init__(self) -> None:
        for key, reg in (
            ("schedule", SCHEDULES),
            ("time_tag", TIME_TAGS),
            ("fix_method", FIX_METHODS),
        ):
            lookup(reg, getattr(self, key), f"ranging.{key}")
        for key in ("interval_s", "range_sigma_m", "reply_guard_s"):
            if not getattr(self, key) > 0.0:
                raise ValueError(f"ranging.{key} must be > 0, got {getattr(self, key)!r}")
        for key in ("processing_delay_s", "processing_jitter_s"):
            if not getattr(self, key) >= 0.0:
                raise ValueError(f"ranging.{key} must be >= 0, got {getattr(self, key)!r}")
        if self.min_anchors < 3:
            raise ValueError(f"ranging.min_anchors must be >= 3, got {self.min_anchors}")
        if self.probe_fix_downsample < 1:
            raise ValueError(
                f"ranging.probe_fix_downsample must be >= 1, got {self.probe_fix_downsample}"
            )
        if self.min_pass_samples < 3:
            raise ValueError(f"ranging.min_pass_samples must be >= 3, got {self.min_pass_samples}")

    def window_s(self, n_probes: int) -> float:
        if self.fix_window_s is not None:
            return self.fix_window_s
        if self.schedule == "round-robin":
            return self.interval_s * max(n_probes, 1)
        return 0.5 * self.interval_s


@dataclass(frozen=True)
class RangeRecord:
    """One exchange. Times [s]; positions body frame (x, y, z) [m]; ranges [m]."""

    t_tx_s: float
    t_rx_s: float
    t_tag_s: float
    orbiter: str
    probe: str
    r_orbiter_tx_m: tuple[float, float, float]
    r_orbiter_rx_m: tuple[float, float, float]
    r_probe_m: tuple[float, float, float]
    delay_s: float
    true_range_m: float
    measured_range_m: float


@dataclass(frozen=True)
class FixRecord:
    """One fix of ``target`` (an orbiter or a probe) at t_s; error and CRLB [m]."""

    t_s: float
    target: str
    kind: str  # "orbiter" | "probe"
    method: str
    n_anchors: int
    error_m: float
    crlb_m: float
    pdop: float
    status: str
    iterations: int
    position_m: tuple[float, float, float]
    message: str = ""


@dataclass
class RangingResult:
    """Records of one run: ranges and fixes in time order; n_events = SimPy timeouts."""

    ranges: list[RangeRecord] = field(default_factory=list)
    fixes: list[FixRecord] = field(default_factory=list)
    n_events: int = 0
    status: str = "ok"
    message: str = ""


RESIDUAL_GATE_SIGMA = 4.0
"""A fix whose range residual RMS exceeds this many sigma (+ 1 mm) is flagged."""


MAX_EPOCH_SPREAD_S = 1.0
"""An orbiter fix from ranges tagged further apart than this is flagged "mixed-epochs"."""


def _vet(res, anchors: np.ndarray, sigma: float, outward: np.ndarray | None = None):
    """(status, message) of a fix after two sanity gates, so that a wrong answer is never
    reported "ok": the range residual RMS against the noise (catches divergence and ranges
    of different epochs combined), and, for an orbiter, the side of the probes it lies on
    (catches the mirror solution below the surface)."""
    if res.status != "ok":
        return res.status, res.message
    limit = RESIDUAL_GATE_SIGMA * sigma + 1e-3
    if not res.residual_rms_m <= limit:
        return "inconsistent", (
            f"range residual RMS {res.residual_rms_m:.4g} m > {limit:.4g} m "
            f"({RESIDUAL_GATE_SIGMA:g} sigma): diverged, or ranges of different epochs"
        )
    if outward is not None and float(np.dot(res.position_m - anchors.mean(axis=0), outward)) <= 0:
        return "implausible", "fix below the probes' plane (mirror solution inside the body)"
    return "ok", res.message


def _fix_record(t_s, target, kind, res, truth_m, anchors, sigma, status, message) -> FixRecord:
    """The record of one fix: its error against the truth and the CRLB of its geometry."""
    bound = range_crlb(truth_m, anchors, sigma)
    return FixRecord(
        t_s=float(t_s),
        target=target,
        kind=kind,
        method=res.method,
        n_anchors=len(anchors),
        error_m=float(np.linalg.norm(res.position_m - truth_m)),
        crlb_m=float(bound.crlb_m),
        pdop=float(bound.pdop),
        status=status,
        iterations=res.iterations,
        position_m=tuple(map(float, res.position_m)),
        message=message,
    )


def _tick_plan(windows_by_probe, order, t_stop_s, interval_s):
    """(ticks (K,) [s], in-contact (K, P) bool) for ticks with at least one probe in contact."""
    ticks = []
    for name in order:
        for start, end in np.asarray(windows_by_probe.get(name, np.zeros((0, 2)))).reshape(-1, 2):
            k0 = int(np.ceil(max(start, 0.0) / interval_s))
            k1 = int(np.ceil(min(end, t_stop_s) / interval_s))
            ticks.extend(range(k0, k1))
    kk = np.unique(np.array(ticks, dtype=np.int64))
    t = kk * interval_s
    inside = np.zeros((t.size, len(order)), dtype=bool)
    for j, name in enumerate(order):
        w = np.asarray(windows_by_probe.get(name, np.zeros((0, 2)))).reshape(-1, 2)
        if w.size:
            i = np.searchsorted(w[:, 0], t, side="right") - 1
            inside[:, j] = (i >= 0) & (t < w[np.maximum(i, 0), 1])
    return t, inside


def simulate_ranging(
    config: RangingConfig,
    traj_by_orbiter: dict[str, Trajectory],
    probe_r_m: dict[str, np.ndarray],
    windows: dict[tuple[str, str], np.ndarray],
    omega_rad_s: float,
    duration_s: float,
    rng: np.random.Generator,
    probe_prior_r_m: dict[str, np.ndarray] | None = None,
) -> RangingResult:
    """Run the ranging exchanges and estimators over [0, duration_s].

    traj_by_orbiter: orbiter name -> Trajectory (rotating frame). probe_r_m: probe name ->
    body-frame position (3,) [m] (the truth, and the anchors of orbiter fixes).
    windows: (orbiter, probe) -> (K, 2) contact windows [start_s, end_s], sorted.
    probe_prior_r_m: initial guess of each probe fix (default: the nominal sites,
    i.e. probe_r_m). rng: seeded numpy Generator for noise and jitter.
    """
    for name, tr in traj_by_orbiter.items():
        if abs(tr.omega_rad_s - omega_rad_s) > 1e-12 * abs(omega_rad_s):
            raise ValueError(f"trajectory {name!r} spins at {tr.omega_rad_s} != {omega_rad_s}")
    env = simpy.Environment()
    out = RangingResult()
    order = sorted(probe_r_m)
    r_probe = {k: np.asarray(v, dtype=float).reshape(3) for k, v in probe_r_m.items()}
    prior = probe_prior_r_m or r_probe
    sigma = config.range_sigma_m
    window_s = config.window_s(len(order))
    by_pair: dict[tuple[str, str], list[RangeRecord]] = {}

    def interrogator(orbiter: str, store: simpy.Store):
        tr = traj_by_orbiter[orbiter]
        t_stop = min(duration_s, tr.t_end_s - config.reply_guard_s)
        wins = {p: windows.get((orbiter, p), np.zeros((0, 2))) for p in order}
        ticks, inside = _tick_plan(wins, order, t_stop, config.interval_s)
        last = None
        for t_k, row in zip(ticks, inside, strict=True):
            chosen = SCHEDULES[config.schedule](
                [order[j] for j in np.flatnonzero(row)], last, order
            )
            if not chosen:
                continue
            last = chosen[-1]
            yield env.timeout(max(t_k - env.now, 0.0))
            out.n_events += 1
            n = len(chosen)
            delay = config.processing_delay_s + (
                rng.normal(0.0, config.processing_jitter_s, n)
                if config.processing_jitter_s > 0.0
                else np.zeros(n)
            )
            delay = np.maximum(delay, 0.0)
            rp = np.array([r_probe[p] for p in chosen])
            lt = two_way_light_time(tr, rp, np.full(n, t_k), delay, config.time_tag)
            noise = rng.normal(0.0, sigma, n)
            measured = lt.two_way_range_m + 0.5 * C_M_S * (delay - config.processing_delay_s)
            measured = measured + noise
            recs = []
            for i in np.argsort(lt.t_rx_s, kind="stable"):
                yield env.timeout(max(lt.t_rx_s[i] - env.now, 0.0))
                out.n_events += 1
                rec = RangeRecord(
                    t_tx_s=float(lt.t_tx_s[i]),
                    t_rx_s=float(lt.t_rx_s[i]),
                    t_tag_s=float(lt.t_tag_s[i]),
                    orbiter=orbiter,
                    probe=chosen[i],
                    r_orbiter_tx_m=tuple(map(float, lt.r_orbiter_tx_b_m[i])),
                    r_orbiter_rx_m=tuple(map(float, lt.r_orbiter_rx_b_m[i])),
                    r_probe_m=tuple(map(float, rp[i])),
                    delay_s=float(delay[i]),
                    true_range_m=float(lt.true_range_m[i]),
                    measured_range_m=float(measured[i]),
                )
                out.ranges.append(rec)
                by_pair.setdefault((orbiter, chosen[i]), []).append(rec)
                recs.append(rec)
            store.put(tuple(recs))

    def orbiter_estimator(orbiter: str, store: simpy.Store):
        tr = traj_by_orbiter[orbiter]
        latest: dict[str, RangeRecord] = {}
        prev: tuple[float, np.ndarray] | None = None
        while True:
            batch = yield store.get()
            for rec in batch:
                latest[rec.probe] = rec
            t_fix = max(rec.t_tag_s for rec in batch)
            fresh = [r for r in latest.values() if t_fix - r.t_tag_s <= window_s]
            if len(fresh) < config.min_anchors:
                continue
            anchors = np.array([r.r_probe_m for r in fresh])
            ranges = np.array([r.measured_range_m for r in fresh])
            kw = {"range_sigma_m": sigma}
            outward = anchors.mean(axis=0)
            kw["prior_normal"] = outward / max(np.linalg.norm(outward), 1e-300)
            if config.fix_method == "gauss-newton":
                kw.update(
                    iterations=config.gn_iterations,
                    tol_m=config.gn_tol_m,
                    max_iterations=config.gn_max_iterations,
                )
                if prev is not None and t_fix - prev[0] <= config.guess_max_age_s:
                    kw["x0_m"] = prev[1]
            res = trilaterate(anchors, ranges, config.fix_method, **kw)
            status, message = _vet(res, anchors, sigma, kw["prior_normal"])
            spread_s = t_fix - min(r.t_tag_s for r in fresh)
            if status == "ok" and spread_s > MAX_EPOCH_SPREAD_S:
                status = "mixed-epochs"
                message = (
                    f"ranges from epochs {spread_s:.4g} s apart: the orbiter's motion between "
                    "them is not modelled (use schedule = simultaneous)"
                )
            out.fixes.append(
                _fix_record(
                    t_fix,
                    orbiter,
                    "orbiter",
                    res,
                    tr.position(t_fix),
                    anchors,
                    sigma,
                    status,
                    message,
                )  # fmt: skip
            )
            if status == "ok":
                prev = (t_fix, res.position_m)

    def probe_estimator(orbiter: str):
        tr = traj_by_orbiter[orbiter]
        passes = sorted(
            (float(e), float(s), p)
            for p in order
            for s, e in np.asarray(windows.get((orbiter, p), np.zeros((0, 2)))).reshape(-1, 2)
            if s < duration_s
        )
        for end, start, probe in passes:
            yield env.timeout(max(min(end, duration_s) + config.reply_guard_s - env.now, 0.0))
            out.n_events += 1
            recs = [r for r in by_pair.get((orbiter, probe), []) if start <= r.t_tx_s < end]
            recs = recs[:: config.probe_fix_downsample]
            t_fix = min(end, duration_s)
            truth = r_probe[probe]
            if len(recs) < config.min_pass_samples:
                out.fixes.append(
                    FixRecord(
                        t_s=t_fix,
                        target=probe,
                        kind="probe",
                        method="gauss-newton",
                        n_anchors=len(recs),
                        error_m=np.inf,
                        crlb_m=np.inf,
                        pdop=np.inf,
                        status="too-few-anchors",
                        iterations=0,
                        position_m=tuple(map(float, prior[probe])),
                        message=f"{len(recs)} ranges in the pass < {config.min_pass_samples}",
                    )
                )
                continue
            anchors = np.atleast_2d(tr.position(np.array([r.t_tag_s for r in recs])))
            ranges = np.array([r.measured_range_m for r in recs])
            res = trilaterate(
                anchors,
                ranges,
                "gauss-newton",
                x0_m=prior[probe],
                tol_m=config.gn_tol_m,
                max_iterations=config.gn_max_iterations,
                range_sigma_m=sigma,
            )
            status, message = _vet(res, anchors, sigma)
            out.fixes.append(
                _fix_record(t_fix, probe, "probe", res, truth, anchors, sigma, status, message)
            )

    for orbiter in traj_by_orbiter:
        store = simpy.Store(env)
        env.process(interrogator(orbiter, store))
        if config.orbiter_fixes:
            env.process(orbiter_estimator(orbiter, store))
        if config.probe_fixes:
            env.process(probe_estimator(orbiter))
    env.run(until=duration_s + 2.0 * config.reply_guard_s)
    out.ranges.sort(key=lambda r: (r.t_rx_s, r.orbiter, r.probe))
    out.fixes.sort(key=lambda f: (f.t_s, f.kind, f.target))
    bad = sum(f.status != "ok" for f in out.fixes)
    out.message = f"{len(out.ranges)} exchanges, {len(out.fixes)} fixes ({bad} not ok)"
    return out


STATUS_CAUSES = {
    "mixed-epochs": (
        "ranges of different epochs combined while the orbiter moved: use "
        'ranging.schedule = "simultaneous" with fix_window_s = 0 (half an interval)'
    ),
    "inconsistent": (
        f"range residuals above {RESIDUAL_GATE_SIGMA:g} sigma: Gauss-Newton diverged, or "
        "range_sigma_m is below the actual noise (a processing jitter adds c * jitter / 2)"
    ),
    "implausible": (
        "the mirror solution below the probes' plane was found: the probes are nearly "
        "coplanar with the orbiter's track (spread them, or use more than 3)"
    ),
    "degenerate": (
        "anchor geometry too weak (probes close together or in a line, or 3 probes with "
        "two mirror solutions): spread the probes in latitude and longitude"
    ),
    "too-few-anchors": "fewer than min_anchors probes in contact at once",
    "not-converged": (
        "Gauss-Newton did not converge within its iterations (poor initial guess or weak "
        'geometry): set gn_iterations = 0 (to convergence) or fix_method = "lls"'
    ),
}
"""Fix status -> its likely cause and remedy, for the notes of :func:`ranging_notes`."""


def ranging_notes(
    config: RangingConfig,
    result: RangingResult | None,
    n_probes: int,
    body_speed_m_s: float | None = None,
) -> list[str]:
    """Plain-language notes on settings that cannot give usable orbiter fixes, and on a
    run whose orbiter fixes are all flagged (``result``; None: settings only).

    body_speed_m_s: the orbiter's mean speed in the body frame [m/s], to say how far it
    moves between the ranges of one round-robin fix (optional).
    """
    notes = []
    spread_s = (config.min_anchors - 1) * config.interval_s
    window_s = config.window_s(n_probes)
    round_robin = config.schedule == "round-robin" and spread_s > MAX_EPOCH_SPREAD_S
    stale = config.schedule == "simultaneous" and window_s >= config.interval_s
    if config.orbiter_fixes and round_robin:
        moved = f" (the orbiter moves ~{(body_speed_m_s or 0.0) * spread_s:.3g} m in that time)"
        notes.append(
            'ranging: schedule = "round-robin" ranges one probe per exchange, every '
            f"interval_s = {config.interval_s:g} s, so a snapshot orbiter fix combines "
            f"ranges at least (min_anchors - 1) x interval_s = {spread_s:g} s apart"
            f'{moved if body_speed_m_s else ""}: such fixes are flagged ("mixed-epochs" '
            f'beyond {MAX_EPOCH_SPREAD_S:g} s, or "inconsistent" when the residuals show '
            f"it), and with a fix_window_s below {spread_s:g} s none is made. For orbiter "
            'fixes set ranging.schedule = "simultaneous"; to keep round-robin for probe '
            "fixes only, set ranging.orbiter_fixes = false."
        )
    if config.orbiter_fixes and stale and window_s > MAX_EPOCH_SPREAD_S:
        notes.append(
            f"ranging: fix_window_s = {window_s:g} s >= interval_s = {config.interval_s:g} s "
            "lets a fix reuse the last range of a probe that left contact up to "
            f'{window_s:g} s earlier; such fixes are flagged "mixed-epochs". Set '
            "ranging.fix_window_s below interval_s (0: half an interval)."
        )
    if result is None or not config.orbiter_fixes:
        return notes
    fixes = [f for f in result.fixes if f.kind == "orbiter"]
    if not fixes and result.ranges:
        notes.append(
            f"ranging: no orbiter fix: never {config.min_anchors} (min_anchors) of the "
            f"{n_probes} probes ranged within fix_window_s = {window_s:g} s of each other."
        )
    elif fixes and not any(f.status == "ok" for f in fixes):
        counts: dict[str, int] = {}
        for f in fixes:
            counts[f.status] = counts.get(f.status, 0) + 1
        by_status = ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))
        worst = max(counts, key=counts.get)
        cause = "mixed-epochs" if round_robin or stale else worst
        notes.append(
            f"ranging: none of the {len(fixes)} orbiter fixes is ok ({by_status}); likely "
            f"cause: {STATUS_CAUSES.get(cause, fixes[0].message or cause)}."
        )
    return notes


__all__ = [
    "SCHEDULES",
    "STATUS_CAUSES",
    "ranging_notes",
    "RangingConfig",
    "RangeRecord",
    "FixRecord",
    "RangingResult",
    "simulate_ranging",
]
