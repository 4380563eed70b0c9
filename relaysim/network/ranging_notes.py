"""Plain-language notes on ranging settings and runs that cannot give usable orbiter
fixes: what the user sees in the run's summary, with the cause and the remedy of each
fix status."""

from __future__ import annotations

from ..estimation.snapshot import MAX_EPOCH_SPREAD_S, RESIDUAL_GATE_SIGMA
from .ranging import RangingConfig, RangingResult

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
    """Plain-language notes on ranging settings and runs without usable orbiter fixes.

    Notes on settings that cannot give usable orbiter fixes, and on a run whose orbiter
    fixes are all flagged (``result``; None: settings only).

    Parameters
    ----------
    config : RangingConfig
        The ranging settings.
    result : RangingResult or None
        The run's records; None: settings only.
    n_probes : int
        Number of probes (for the fix window and the notes' counts).
    body_speed_m_s : float, optional
        The orbiter's mean speed in the body frame [m/s], to say how far it moves between
        the ranges of one round-robin fix.

    Returns
    -------
    list of str
        The notes, each starting "ranging: "; empty when there is nothing to say.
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


__all__ = ["STATUS_CAUSES", "ranging_notes"]
