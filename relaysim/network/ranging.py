"""Two-way ranging exchanges and position fixes as SimPy processes.

Per orbiter, an interrogator visits the ticks k * interval_s at which a probe is in
contact (``windows``): events only at exchanges. At a tick the schedule (:data:`SCHEDULES`)
picks the probes, the light-time solver (``physics.lighttime.two_way_light_time``) gives
the epochs, the process yields to each reply's t_rx and appends a frozen
:class:`RangeRecord`; the round's records go into a simpy.Store. Estimators consume them
(:mod:`relaysim.estimation.snapshot` owns the fixes and their gates):

- orbiter fix: each round, the latest range of every probe whose tag is within
  ``fix_window_s`` of the round's; with >= ``min_anchors`` of them, a fix of the orbiter
  (anchors: the probes, body frame) by ``fix_method``, the previous fix as initial guess.
- probe fix: after each contact window (plus ``reply_guard_s``), every
  ``probe_fix_downsample``-th range of the pass, anchors at the known orbiter positions
  (body frame) at the tags; Gauss-Newton to convergence.

The range and its noise are :mod:`relaysim.estimation.measurements`' (a delay jitter
unknown to the orbiter enters as c * jitter / 2); a fix is a
:class:`~relaysim.estimation.fixes.FixResult` with its error and the CRLB at the truth.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import simpy

from relaysim.estimation.fixes import FixResult
from relaysim.estimation.measurements import RangeRecord, measured_ranges, processing_delays
from relaysim.estimation.snapshot import (
    OrbiterSnapshot,
    probe_pass_fix,
)
from relaysim.estimation.trilateration import FIX_METHODS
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
    """Ranging settings (SI).

    fix_window_s None: interval_s x number of probes for round-robin, interval_s / 2 for
    simultaneous (:meth:`window_s`). gn_iterations None: to convergence.

    Parameters
    ----------
    interval_s : float, default 60.0
        Time between ranging exchanges [s]: the ticks k * interval_s; > 0.
    processing_delay_s : float, default 0.0
        The probes' nominal processing delay d0 [s], known to the orbiter; >= 0.
    processing_jitter_s : float, default 0.0
        Standard deviation of the delay's jitter, unknown to the orbiter [s]; >= 0.
    processing_delay_offset_s : float, default 0.0
        The probes' true delay minus the nominal d0 the orbiter assumes [s] (an
        unmodelled transponder delay: the ranges read c offset / 2 long; a navigation
        filter may estimate it); d0 + offset >= 0.
    range_sigma_m : float, default 0.316
        Standard deviation of the range noise [m], also the estimators' sigma; > 0.
    schedule : str, default "round-robin"
        A key of :data:`SCHEDULES`.
    time_tag : str, default "midpoint"
        A key of :data:`relaysim.physics.lighttime.TIME_TAGS`: the epoch a range is
        tagged with.
    fix_method : str, default "gauss-newton"
        A key of :data:`relaysim.estimation.trilateration.FIX_METHODS`, for orbiter fixes.
    gn_iterations : int, optional
        Gauss-Newton iterations of an orbiter fix; None: to convergence.
    gn_tol_m : float, default 1e-4
        Step size at which Gauss-Newton has converged [m].
    gn_max_iterations : int, default 50
        Iterations after which a fix still moving is "not-converged".
    min_anchors : int, default 3
        Fewest probes ranged within the fix window for an orbiter fix; >= 3.
    fix_window_s : float, optional
        A probe's latest range joins an orbiter fix when tagged at most this long before
        it [s]; None: the schedule's default (above).
    guess_max_age_s : float, default 600.0
        The previous good orbiter fix is the initial guess while at most this old [s].
    orbiter_fixes : bool, default True
        Whether to make orbiter fixes.
    probe_fixes : bool, default True
        Whether to make a probe fix after each contact window.
    probe_fix_downsample : int, default 1
        Every k-th range of a pass is used for its probe fix; >= 1.
    min_pass_samples : int, default 4
        Fewest ranges of a pass for a probe fix; >= 3.
    reply_guard_s : float, default 1.0
        Margin [s]: a probe fix is made this long after its window ends, and exchanges
        stop this long before the trajectory does; > 0.

    Raises
    ------
    UnknownNameError
        For an unknown ``schedule``, ``time_tag`` or ``fix_method``.
    ValueError
        For a value outside the ranges above.
    """

    interval_s: float = 60.0
    processing_delay_s: float = 0.0
    processing_jitter_s: float = 0.0
    processing_delay_offset_s: float = 0.0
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
        if not self.processing_delay_s + self.processing_delay_offset_s >= 0.0:
            raise ValueError(
                "ranging.processing_delay_offset_s: the true delay d0 + offset must be >= 0, "
                f"got {self.processing_delay_s + self.processing_delay_offset_s!r}"
            )
        if self.min_anchors < 3:
            raise ValueError(f"ranging.min_anchors must be >= 3, got {self.min_anchors}")
        if self.probe_fix_downsample < 1:
            raise ValueError(
                f"ranging.probe_fix_downsample must be >= 1, got {self.probe_fix_downsample}"
            )
        if self.min_pass_samples < 3:
            raise ValueError(f"ranging.min_pass_samples must be >= 3, got {self.min_pass_samples}")

    def window_s(self, n_probes: int) -> float:
        """The fix window [s]: fix_window_s, or the schedule's default when it is None.

        Parameters
        ----------
        n_probes : int
            Number of probes (the round-robin default is interval_s x max(n_probes, 1)).

        Returns
        -------
        float
            The fix window [s].
        """
        if self.fix_window_s is not None:
            return self.fix_window_s
        if self.schedule == "round-robin":
            return self.interval_s * max(n_probes, 1)
        return 0.5 * self.interval_s


@dataclass
class RangingResult:
    """Records of one run: ranges and fixes in time order; n_events = SimPy timeouts.

    Parameters
    ----------
    ranges : list of RangeRecord, default []
        The exchanges, sorted by (t_rx_s, orbiter, probe).
    fixes : list of FixResult, default []
        Orbiter and probe fixes, sorted by (t_s, kind, target).
    n_events : int, default 0
        SimPy timeouts of the ranging processes.
    status : str, default "ok"
        The run's status.
    message : str, default ""
        Summary: exchanges, fixes and how many are not ok.
    """

    ranges: list[RangeRecord] = field(default_factory=list)
    fixes: list[FixResult] = field(default_factory=list)
    n_events: int = 0
    status: str = "ok"
    message: str = ""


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
    navigators: dict | None = None,
) -> RangingResult:
    """Run the ranging exchanges and estimators over [0, duration_s].

    Parameters
    ----------
    config : RangingConfig
        The settings.
    traj_by_orbiter : dict of str to Trajectory
        Orbiter name -> trajectory (rotating frame).
    probe_r_m : dict of str to ndarray (3,)
        Probe name -> body-frame position [m] (the truth, and the anchors of orbiter
        fixes).
    windows : dict of (str, str) to ndarray (K, 2)
        (orbiter, probe) -> contact windows [start_s, end_s], sorted.
    omega_rad_s : float
        The body's spin rate [rad/s]; every trajectory must spin with it.
    duration_s : float
        Run length [s].
    rng : numpy.random.Generator
        Seeded generator for the noise and the jitter.
    probe_prior_r_m : dict of str to ndarray (3,), optional
        Initial guess of each probe fix (default: the nominal sites, probe_r_m).
    navigators : dict of str to object, optional
        Orbiter name -> its navigation filter (anything with ``update(record)``, e.g.
        :class:`relaysim.estimation.navigation.NavigationFilter`): a process hands it
        each round's records as the round completes, in time order. The filter owns
        its gating and its records; the ranges and fixes are the same with or without.

    Returns
    -------
    RangingResult
        Ranges and fixes in time order.

    Raises
    ------
    ValueError
        If a trajectory does not spin at omega_rad_s.
    """
    for name, tr in traj_by_orbiter.items():
        if abs(tr.omega_rad_s - omega_rad_s) > 1e-12 * abs(omega_rad_s):
            raise ValueError(f"trajectory {name!r} spins at {tr.omega_rad_s} != {omega_rad_s}")
    run = _Run(config, traj_by_orbiter, probe_r_m, windows, duration_s, rng, probe_prior_r_m)
    for orbiter in traj_by_orbiter:
        store = simpy.Store(run.env)
        stores = [store]
        if navigators and orbiter in navigators:
            stores.append(simpy.Store(run.env))
            run.env.process(_navigator(stores[-1], navigators[orbiter]))
        run.env.process(run.interrogator(orbiter, stores))
        if config.orbiter_fixes:
            run.env.process(run.orbiter_estimator(orbiter, store))
        if config.probe_fixes:
            run.env.process(run.probe_estimator(orbiter))
    run.env.run(until=duration_s + 2.0 * config.reply_guard_s)
    for nav in (navigators or {}).values():
        finish = getattr(nav, "finish", None)
        if finish is not None:  # the scheduled tracking after the last range
            finish(duration_s)
    out = run.out
    out.ranges.sort(key=lambda r: (r.t_rx_s, r.orbiter, r.probe))
    out.fixes.sort(key=lambda f: (f.t_s, f.kind, f.target))
    bad = sum(f.status != "ok" for f in out.fixes)
    out.message = f"{len(out.ranges)} exchanges, {len(out.fixes)} fixes ({bad} not ok)"
    return out


def _navigator(store: simpy.Store, nav):
    """A navigation filter's process: each completed round's records, in time order."""
    while True:
        for rec in sorted((yield store.get()), key=lambda r: r.t_tag_s):
            nav.update(rec)


class _Run:
    """The SimPy processes of one ranging run: they schedule the exchanges and record
    them; the fixes and their gates are the estimators' (:mod:`relaysim.estimation.snapshot`)."""

    def __init__(self, config, traj_by_orbiter, probe_r_m, windows, duration_s, rng, prior):
        self.config, self.trajs, self.windows = config, traj_by_orbiter, windows
        self.duration_s, self.rng = duration_s, rng
        self.env = simpy.Environment()
        self.out = RangingResult()
        self.order = sorted(probe_r_m)
        self.r_probe = {k: np.asarray(v, dtype=float).reshape(3) for k, v in probe_r_m.items()}
        self.prior = prior or self.r_probe
        self.by_pair: dict[tuple[str, str], list[RangeRecord]] = {}

    def interrogator(self, orbiter: str, stores: list):
        """Exchanges at the ticks with a probe in contact; each round's records to the
        stores (the orbiter fixes', and a navigation filter's)."""
        cfg, env, order = self.config, self.env, self.order
        tr = self.trajs[orbiter]
        t_stop = min(self.duration_s, tr.t_end_s - cfg.reply_guard_s)
        wins = {p: self.windows.get((orbiter, p), np.zeros((0, 2))) for p in order}
        ticks, inside = _tick_plan(wins, order, t_stop, cfg.interval_s)
        last = None
        for t_k, row in zip(ticks, inside, strict=True):
            chosen = SCHEDULES[cfg.schedule]([order[j] for j in np.flatnonzero(row)], last, order)
            if not chosen:
                continue
            last = chosen[-1]
            yield env.timeout(max(t_k - env.now, 0.0))
            self.out.n_events += 1
            n = len(chosen)
            d_true = cfg.processing_delay_s + cfg.processing_delay_offset_s
            delay = processing_delays(d_true, cfg.processing_jitter_s, n, self.rng)
            rp = np.array([self.r_probe[p] for p in chosen])
            lt = two_way_light_time(tr, rp, np.full(n, t_k), delay, cfg.time_tag)
            measured = measured_ranges(
                lt.two_way_range_m, delay, cfg.processing_delay_s, cfg.range_sigma_m, self.rng
            )
            recs = []
            for i in np.argsort(lt.t_rx_s, kind="stable"):
                yield env.timeout(max(lt.t_rx_s[i] - env.now, 0.0))
                self.out.n_events += 1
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
                self.out.ranges.append(rec)
                self.by_pair.setdefault((orbiter, chosen[i]), []).append(rec)
                recs.append(rec)
            for store in stores:
                store.put(tuple(recs))

    def orbiter_estimator(self, orbiter: str, store: simpy.Store):
        """Feed each round's records to the orbiter's snapshot estimator; record its fixes."""
        cfg = self.config
        est = OrbiterSnapshot(
            orbiter, self.trajs[orbiter].position, cfg.range_sigma_m, cfg.fix_method,
            cfg.window_s(len(self.order)), cfg.min_anchors, cfg.guess_max_age_s,
            {"iterations": cfg.gn_iterations, "tol_m": cfg.gn_tol_m,
             "max_iterations": cfg.gn_max_iterations},
        )  # fmt: skip
        while True:
            fix = est.update((yield store.get()))
            if fix is not None:
                self.out.fixes.append(fix)

    def probe_estimator(self, orbiter: str):
        """After each pass (plus the reply guard), a fix of the probe from its ranges."""
        cfg, env, duration_s = self.config, self.env, self.duration_s
        tr = self.trajs[orbiter]
        passes = sorted(
            (float(e), float(s), p)
            for p in self.order
            for s, e in np.asarray(self.windows.get((orbiter, p), np.zeros((0, 2)))).reshape(-1, 2)
            if s < duration_s
        )
        gn = {"tol_m": cfg.gn_tol_m, "max_iterations": cfg.gn_max_iterations}
        for end, start, probe in passes:
            yield env.timeout(max(min(end, duration_s) + cfg.reply_guard_s - env.now, 0.0))
            self.out.n_events += 1
            recs = [r for r in self.by_pair.get((orbiter, probe), []) if start <= r.t_tx_s < end]
            recs = recs[:: cfg.probe_fix_downsample]
            anchors = (
                np.atleast_2d(tr.position(np.array([r.t_tag_s for r in recs])))
                if len(recs) >= cfg.min_pass_samples
                else np.zeros((0, 3))
            )
            self.out.fixes.append(
                probe_pass_fix(
                    min(end, duration_s),
                    probe,
                    recs,
                    anchors,
                    self.prior[probe],
                    self.r_probe[probe],
                    cfg.range_sigma_m,
                    cfg.min_pass_samples,
                    gn,
                )  # fmt: skip
            )


__all__ = ["SCHEDULES", "RangingConfig", "RangingResult", "simulate_ranging"]
