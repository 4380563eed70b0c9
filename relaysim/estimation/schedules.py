"""Tracking schedules as data: spans of one measurement at a fixed interval.

A :class:`Span` (start_s, end_s, name, interval_s) samples t = start + k interval on
[start, end) (a span with end == start is one instant). A :class:`TrackingSchedule` is a
set of spans; :meth:`~TrackingSchedule.times` gives one measurement's epochs (spans of
the same name and interval are merged first, so overlapping passes are not sampled
twice) and :meth:`~TrackingSchedule.stream` the time-ordered (t_s, name) pairs a filter
consumes. Builders: :func:`weekly_passes` ("three 8 h passes a week"),
:func:`daily_passes`, :func:`continuous` (also "an image every N hours"), :func:`weekly`
("DDOR once a week") and :func:`seed001_schedule`.

Seed 001 (Getzandanner et al., Nereus DRM), read as: from optical acquisition (t = 0)
three 8 h DSN passes a week and one DDOR a week; one 8 h pass a day from a month before
close approach; continuous tracking from 2 d before to 1 d after TCM 1 and from 2 d
before TCM 2 to 3 d after OIM; an OpNav image every 7 h throughout. Its dates (TCM 1
2023-04-06 20:00, TCM 2 04-17 10:00, FBM 1 04-22 14:00, OIM 04-23 00:00, then a week
in orbit) are days since acquisition once acquisition is placed: the paper gives no
date; we take 2023-03-09 00:00 (:data:`SEED001_ACQUISITION_JD`), which puts the survey
phase on days 44.6-45 ("an OpNav measurement on the 44th day" of the survey phase) and
is within 2 d of 2e6 km / 560 m/s = 41 d before FBM 1. "Close approach" is read as
FBM 1 (the end of the approach phase).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

DAY_S = 86400.0
"""One day [s]."""

SEED001_ACQUISITION_JD = 2460012.5
"""Our reading of seed 001's optical acquisition: 2023-03-09 00:00 (JD, UTC ~ TDB)."""

SEED001_EVENTS_DAYS = {
    "tcm1": 28.0 + 20.0 / 24.0,
    "tcm2": 39.0 + 10.0 / 24.0,
    "close_approach": 44.0 + 14.0 / 24.0,
    "oim": 45.0,
    "end": 52.0,
}
"""Seed 001's events in days since acquisition (Table 3's dates from 2023-03-09 00:00)."""


@dataclass(frozen=True)
class Span:
    """One measurement sampled every interval_s on [start_s, end_s) (one instant if equal).

    Parameters
    ----------
    start_s : float
        Start [s].
    end_s : float
        End [s], >= start_s (excluded unless equal to start_s).
    name : str
        The measurement's name (a model's ``name``).
    interval_s : float
        Sampling interval [s], > 0.
    """

    start_s: float
    end_s: float
    name: str
    interval_s: float

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"span name must be a non-empty string, got {self.name!r}")
        if not (math.isfinite(self.start_s) and math.isfinite(self.end_s)):
            raise ValueError(f"span {self.name!r}: start_s and end_s must be finite")
        if self.end_s < self.start_s:
            raise ValueError(
                f"span {self.name!r}: end_s {self.end_s} is before start_s {self.start_s}"
            )
        if not (math.isfinite(self.interval_s) and self.interval_s > 0.0):
            raise ValueError(f"span {self.name!r}: interval_s must be > 0, got {self.interval_s}")

    def times(self) -> np.ndarray:
        """The span's epochs (N,) [s].

        Returns
        -------
        ndarray (N,)
            start + k interval < end, k = 0, 1, ... (just start for an instant).
        """
        if self.end_s == self.start_s:
            return np.array([self.start_s])
        n = math.ceil((self.end_s - self.start_s) / self.interval_s)
        t = self.start_s + self.interval_s * np.arange(n)
        return t[t < self.end_s]


def _merge(spans: list[Span]) -> list[Span]:
    """Spans of one name and interval with overlapping ranges joined."""
    out: list[Span] = []
    for s in sorted(spans, key=lambda s: (s.start_s, s.end_s)):
        if out and s.start_s < out[-1].end_s and s.end_s > out[-1].start_s:
            last = out[-1]
            out[-1] = Span(last.start_s, max(last.end_s, s.end_s), s.name, s.interval_s)
        else:
            out.append(s)
    return out


class TrackingSchedule:
    """A set of measurement spans; epochs per measurement and one merged stream.

    Parameters
    ----------
    spans : iterable of Span
        The spans.
    names : iterable of str, optional
        The known measurement names; a span with another name is refused.
    """

    def __init__(self, spans: Iterable[Span], names: Iterable[str] | None = None):
        self.spans = tuple(sorted(spans, key=lambda s: (s.start_s, s.name)))
        for s in self.spans:
            if not isinstance(s, Span):
                raise ValueError(f"TrackingSchedule takes Span objects, got {s!r}")
        if names is not None:
            known = set(names)
            for s in self.spans:
                if s.name not in known:
                    raise ValueError(
                        f"unknown measurement name {s.name!r} in the schedule; "
                        f"valid: {', '.join(sorted(known))}"
                    )

    @property
    def names(self) -> tuple[str, ...]:
        """The measurement names in the schedule, sorted."""
        return tuple(sorted({s.name for s in self.spans}))

    def __add__(self, other: TrackingSchedule) -> TrackingSchedule:
        """The union of two schedules' spans.

        Parameters
        ----------
        other : TrackingSchedule
            The other schedule.

        Returns
        -------
        TrackingSchedule
            Both sets of spans.
        """
        return TrackingSchedule(self.spans + other.spans)

    def times(self, name: str, t0_s: float = -math.inf, t1_s: float = math.inf) -> np.ndarray:
        """The sorted epochs (N,) [s] of one measurement in [t0_s, t1_s).

        Parameters
        ----------
        name : str
            A measurement name of the schedule.
        t0_s : float, default -inf
            Start of the window [s].
        t1_s : float, default inf
            End of the window [s] (excluded).

        Returns
        -------
        ndarray (N,)
            Epochs [s], without duplicates.
        """
        if name not in self.names:
            raise ValueError(
                f"unknown measurement name {name!r}; the schedule has {', '.join(self.names)}"
            )
        if t1_s < t0_s:
            raise ValueError(f"times({name!r}): t1_s {t1_s} is before t0_s {t0_s}")
        groups: dict[float, list[Span]] = {}
        for s in self.spans:
            if s.name == name:
                groups.setdefault(s.interval_s, []).append(s)
        parts = [m.times() for g in groups.values() for m in _merge(g)]
        t = np.unique(np.concatenate(parts))
        return t[(t >= t0_s) & (t < t1_s)]

    def stream(self, t0_s: float = -math.inf, t1_s: float = math.inf) -> list[tuple[float, str]]:
        """Every measurement epoch in [t0_s, t1_s) as time-ordered (t_s, name) pairs.

        Parameters
        ----------
        t0_s : float, default -inf
            Start of the window [s].
        t1_s : float, default inf
            End of the window [s] (excluded).

        Returns
        -------
        list of (float, str)
            Sorted by time, then by name.
        """
        pairs = [(float(t), n) for n in self.names for t in self.times(n, t0_s, t1_s)]
        return sorted(pairs)


def _names(names) -> tuple[str, ...]:
    return (names,) if isinstance(names, str) else tuple(names)


def _pass_spans(starts, duration_s, end_s, names, intervals):
    return [
        Span(t, min(t + duration_s, end_s), n, intervals[n])
        for t in starts
        if t < end_s
        for n in names
    ]


def _intervals(names, interval_s) -> dict[str, float]:
    if isinstance(interval_s, dict):
        missing = set(names) - set(interval_s)
        if missing:
            raise ValueError(f"interval_s has no entry for {', '.join(sorted(missing))}")
        return {n: float(interval_s[n]) for n in names}
    return {n: float(interval_s) for n in names}


def weekly_passes(
    names,
    start_s: float,
    end_s: float,
    interval_s,
    days=(0, 2, 4),
    duration_s=8 * 3600.0,
    offset_s=0.0,
) -> TrackingSchedule:
    """Passes on given days of each week from start_s ("three 8 h passes a week").

    Parameters
    ----------
    names : str or iterable of str
        The measurements taken in each pass ("dsn_range", "dsn_doppler").
    start_s : float
        Start of the first week [s].
    end_s : float
        End of the schedule [s] (the last pass is clipped).
    interval_s : float or dict of str to float
        Sampling interval [s], one for all or per name.
    days : tuple of int, default (0, 2, 4)
        Days of the week (0-6) with a pass.
    duration_s : float, default 28800
        Pass length [s].
    offset_s : float, default 0.0
        Start of a pass after the day's start [s].

    Returns
    -------
    TrackingSchedule
        The passes.
    """
    names = _names(names)
    if not all(0 <= d <= 6 for d in days):
        raise ValueError(f"weekly_passes: days must be in 0..6, got {days!r}")
    weeks = np.arange(start_s, end_s, 7 * DAY_S)
    starts = sorted(w + d * DAY_S + offset_s for w in weeks for d in days)
    return TrackingSchedule(
        _pass_spans(starts, duration_s, end_s, names, _intervals(names, interval_s))
    )


def daily_passes(
    names, start_s: float, end_s: float, interval_s, duration_s=8 * 3600.0, offset_s=0.0
) -> TrackingSchedule:
    """One pass a day from start_s.

    Parameters
    ----------
    names : str or iterable of str
        The measurements taken in each pass.
    start_s : float
        Start of the first day [s].
    end_s : float
        End [s] (the last pass is clipped).
    interval_s : float or dict of str to float
        Sampling interval [s], one for all or per name.
    duration_s : float, default 28800
        Pass length [s].
    offset_s : float, default 0.0
        Start of a pass after the day's start [s].

    Returns
    -------
    TrackingSchedule
        The passes.
    """
    names = _names(names)
    starts = np.arange(start_s, end_s, DAY_S) + offset_s
    return TrackingSchedule(
        _pass_spans(starts, duration_s, end_s, names, _intervals(names, interval_s))
    )


def continuous(names, start_s: float, end_s: float, interval_s) -> TrackingSchedule:
    """Measurements without gaps on [start_s, end_s) ("an image every 7 h" too).

    Parameters
    ----------
    names : str or iterable of str
        The measurements.
    start_s : float
        Start [s].
    end_s : float
        End [s].
    interval_s : float or dict of str to float
        Sampling interval [s], one for all or per name.

    Returns
    -------
    TrackingSchedule
        One span per name.
    """
    names = _names(names)
    iv = _intervals(names, interval_s)
    return TrackingSchedule([Span(start_s, end_s, n, iv[n]) for n in names])


def weekly(name: str, start_s: float, end_s: float, offset_s: float = 0.0) -> TrackingSchedule:
    """One instant a week ("one DDOR baseline per week").

    Parameters
    ----------
    name : str
        The measurement.
    start_s : float
        Start of the first week [s].
    end_s : float
        End [s] (excluded).
    offset_s : float, default 0.0
        Epoch after each week's start [s].

    Returns
    -------
    TrackingSchedule
        One instant per week.
    """
    t = np.arange(start_s, end_s, 7 * DAY_S) + offset_s
    return TrackingSchedule([Span(float(x), float(x), name, 1.0) for x in t if x < end_s])


def _subtract(schedule: TrackingSchedule, windows) -> list[Span]:
    """The schedule's spans with the windows [a, b) cut out."""
    spans = list(schedule.spans)
    for a, b in windows:
        cut = []
        for s in spans:
            if s.end_s <= a or s.start_s >= b:
                cut.append(s)
                continue
            if s.start_s < a:
                cut.append(Span(s.start_s, a, s.name, s.interval_s))
            if s.end_s > b:
                cut.append(Span(b, s.end_s, s.name, s.interval_s))
        spans = cut
    return spans


def seed001_schedule(
    events_days: dict[str, float] | None = None,
    radiometric=("dsn_range", "dsn_doppler"),
    interval_s=None,
    ddor: str = "ddor",
    optical: str = "optical",
    opnav_interval_s: float = 7 * 3600.0,
    pass_offset_s: float = 0.0,
) -> TrackingSchedule:
    """Seed 001's measurement schedule, t in seconds since optical acquisition.

    Parameters
    ----------
    events_days : dict of str to float, optional
        "tcm1", "tcm2", "close_approach", "oim", "end" in days since acquisition
        (default :data:`SEED001_EVENTS_DAYS`).
    radiometric : tuple of str, default ("dsn_range", "dsn_doppler")
        The measurements of a DSN pass.
    interval_s : float or dict of str to float, optional
        Their sampling intervals [s] (not in the paper; default range 600 s, Doppler 60 s).
    ddor : str, default "ddor"
        The DDOR measurement's name (one a week, 4 h into each week's first pass).
    optical : str, default "optical"
        The OpNav measurement's name.
    opnav_interval_s : float, default 25200
        OpNav cadence [s] (7 h).
    pass_offset_s : float, default 0.0
        Start of a pass after its day's start [s].

    Returns
    -------
    TrackingSchedule
        Weekly then daily passes (continuous spans cut out of them), the continuous
        spans, the DDORs and the images.
    """
    ev = {k: v * DAY_S for k, v in (events_days or SEED001_EVENTS_DAYS).items()}
    missing = set(SEED001_EVENTS_DAYS) - set(ev)
    if missing:
        raise ValueError(f"seed001_schedule: events_days lacks {', '.join(sorted(missing))}")
    names = _names(radiometric)
    iv = interval_s if interval_s is not None else {"dsn_range": 600.0, "dsn_doppler": 60.0}
    daily_start = ev["close_approach"] - 30 * DAY_S
    windows = [
        (ev["tcm1"] - 2 * DAY_S, ev["tcm1"] + DAY_S),
        (ev["tcm2"] - 2 * DAY_S, ev["oim"] + 3 * DAY_S),
    ]
    passes = weekly_passes(names, 0.0, daily_start, iv, offset_s=pass_offset_s)
    passes = passes + daily_passes(names, daily_start, ev["end"], iv, offset_s=pass_offset_s)
    spans = _subtract(passes, windows)
    for a, b in windows:
        spans += continuous(names, a, min(b, ev["end"]), iv).spans
    spans += weekly(ddor, 0.0, ev["end"], pass_offset_s + 4 * 3600.0).spans
    spans += continuous(optical, 0.0, ev["end"], opnav_interval_s).spans
    return TrackingSchedule(spans)


__all__ = [
    "DAY_S",
    "SEED001_ACQUISITION_JD",
    "SEED001_EVENTS_DAYS",
    "Span",
    "TrackingSchedule",
    "continuous",
    "daily_passes",
    "seed001_schedule",
    "weekly",
    "weekly_passes",
]
