"""Tracking schedules (issue 13, item 2): counts, ordering, merging, seed 001, validation."""

import math

import numpy as np
import pytest

from relaysim.estimation.schedules import (
    DAY_S,
    SEED001_EVENTS_DAYS,
    Span,
    TrackingSchedule,
    continuous,
    daily_passes,
    seed001_schedule,
    weekly,
    weekly_passes,
)

H = 3600.0


def test_three_eight_hour_passes_a_week():
    s = weekly_passes(
        ("dsn_range", "dsn_doppler"), 0.0, 4 * 7 * DAY_S, {"dsn_range": 600.0, "dsn_doppler": 60.0}
    )
    assert len(s.times("dsn_doppler")) == 4 * 3 * 8 * H / 60.0  # 5760
    assert len(s.times("dsn_range")) == 4 * 3 * 8 * H / 600.0  # 576
    t = s.times("dsn_range", 0.0, 7 * DAY_S)
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    starts = t[np.concatenate([[True], np.diff(t) > 600.0])]
    np.testing.assert_allclose(starts, [0.0, 2 * DAY_S, 4 * DAY_S])


def test_daily_passes_are_clipped_at_the_end():
    s = daily_passes("dsn_range", 0.0, 2 * DAY_S + 4 * H, 60.0)
    assert len(s.times("dsn_range")) == (8 + 8 + 4) * 60


def test_continuous_images_every_seven_hours_and_weekly_ddor():
    img = continuous("optical", 0.0, 7 * DAY_S, 7 * H)
    assert len(img.times("optical")) == math.ceil(7 * 24 / 7)  # 24: 0 h, 7 h, ... 161 h
    ddor = weekly("ddor", 0.0, 21 * DAY_S, offset_s=4 * H)
    np.testing.assert_allclose(ddor.times("ddor"), np.array([0, 7, 14]) * DAY_S + 4 * H)


def test_overlapping_spans_are_not_sampled_twice():
    s = TrackingSchedule([Span(0.0, 100.0, "r", 10.0), Span(50.0, 150.0, "r", 10.0)])
    np.testing.assert_allclose(s.times("r"), np.arange(0.0, 150.0, 10.0))
    s2 = s + TrackingSchedule([Span(55.0, 75.0, "r", 10.0)])  # same interval: absorbed
    np.testing.assert_allclose(s2.times("r"), np.arange(0.0, 150.0, 10.0))
    s3 = s + TrackingSchedule([Span(55.0, 75.0, "r", 5.0)])  # another interval: union
    np.testing.assert_allclose(s3.times("r"), np.sort(np.r_[np.arange(0.0, 150.0, 10.0), 55, 65]))


def test_stream_is_time_ordered_and_windowed():
    s = continuous("a", 0.0, 100.0, 30.0) + continuous("b", 0.0, 100.0, 20.0)
    stream = s.stream()
    assert stream[:3] == [(0.0, "a"), (0.0, "b"), (20.0, "b")]
    assert [t for t, _ in stream] == sorted(t for t, _ in stream)
    assert len(stream) == 4 + 5
    assert s.stream(20.0, 60.0) == [(20.0, "b"), (30.0, "a"), (40.0, "b")]


def test_seed001_schedule():
    s = seed001_schedule()
    ev = {k: v * DAY_S for k, v in SEED001_EVENTS_DAYS.items()}
    assert s.names == ("ddor", "dsn_doppler", "dsn_range", "optical")
    # an image every 7 h over 52 days
    assert len(s.times("optical")) == math.ceil(52 * 24 / 7)
    # one DDOR a week
    assert len(s.times("ddor")) == 8
    # weeks 0-1 (before the daily passes start on day 14.58): three 8 h passes a week
    assert len(s.times("dsn_range", 0.0, 14 * DAY_S)) == 2 * 3 * 8 * 6
    # continuous from TCM 2 - 2 d to OIM + 3 d: 600 s range over 8.58 days
    a, b = ev["tcm2"] - 2 * DAY_S, ev["oim"] + 3 * DAY_S
    t = s.times("dsn_range", a, b)
    assert np.max(np.diff(t)) == 600.0 and len(t) == math.ceil((b - a) / 600.0)
    # the last four days: one pass a day again, 8 h of Doppler per day
    n = len(s.times("dsn_doppler", ev["end"] - 4 * DAY_S, ev["end"]))
    assert 3 * 480 <= n <= 4 * 480
    stream = s.stream()
    assert [t for t, _ in stream] == sorted(t for t, _ in stream)
    assert len(stream) == sum(len(s.times(n)) for n in s.names)
    with pytest.raises(ValueError, match="lacks close_approach, end, oim, tcm2"):
        seed001_schedule({"tcm1": 1.0})


def test_validation_messages():
    with pytest.raises(ValueError, match="interval_s must be > 0, got -60"):
        Span(0.0, 10.0, "dsn_range", -60.0)
    with pytest.raises(ValueError, match="end_s 5.0 is before start_s 10.0"):
        Span(10.0, 5.0, "dsn_range", 60.0)
    with pytest.raises(ValueError, match="non-empty string"):
        Span(0.0, 1.0, "", 1.0)
    s = continuous("dsn_range", 0.0, 100.0, 10.0)
    with pytest.raises(ValueError, match="unknown measurement name 'lidar'.*dsn_range"):
        s.times("lidar")
    with pytest.raises(ValueError, match="unknown measurement name 'lidar' in the schedule"):
        TrackingSchedule([Span(0.0, 1.0, "lidar", 1.0)], names=("dsn_range", "optical"))
    with pytest.raises(ValueError, match="no entry for dsn_doppler"):
        continuous(("dsn_range", "dsn_doppler"), 0.0, 10.0, {"dsn_range": 1.0})
    with pytest.raises(ValueError, match="days must be in 0..6"):
        weekly_passes("r", 0.0, 10.0, 1.0, days=(7,))
