"""Ranging defaults that give usable orbiter fixes, and notes that say why when they cannot.

Issue 9 item 7: a [ranging] table on its defaults (round-robin) gave 0 usable orbiter
fixes of about 1,000, all flagged, with no hint why. Round-robin ranges one probe per
exchange, so a snapshot fix mixes epochs (min_anchors - 1) x interval_s apart while the
orbiter moves; the run must say so (result.notes, printed and in summary.md).
"""

import re
from pathlib import Path

import pytest

from relaysim.estimation.snapshot import MAX_EPOCH_SPREAD_S
from relaysim.network.ranging import RangingConfig
from relaysim.network.ranging_notes import ranging_notes
from relaysim.runner.run import render_summary, run_scenario
from relaysim.scenario.load import load_scenario

ROOT = Path(__file__).resolve().parents[1]
ORBITER = ROOT / "scenarios" / "ranging-orbiter.toml"


def _run(path: Path, sets: list[str]):
    with open(path, "rb") as fh:
        sc = load_scenario(fh, str(path), sets=["duration_orbits=1", *sets])
    return run_scenario(sc, plots=False)


def _orbiter_fixes(result):
    return result.tables["fixes"].query("target == 'relay'")


def test_round_robin_orbiter_fixes_get_a_note_and_the_flagged_counts():
    result = _run(ORBITER, ["ranging.schedule=round-robin"])
    fixes = _orbiter_fixes(result)
    assert len(fixes) > 10 and not (fixes["status"] == "ok").any()
    notes = [n for n in result.notes if n.startswith("ranging:")]
    why = [n for n in notes if "round-robin" in n]
    assert why, result.notes
    assert 'schedule = "simultaneous"' in why[0] and "120 s apart" in why[0]  # 2 x 60 s
    # the all-flagged note gives the count of each status, as fixes.csv has them
    (flagged,) = [n for n in notes if "none of the" in n]
    assert f"none of the {len(fixes)} orbiter fixes is ok" in flagged
    for status, count in fixes["status"].value_counts().items():
        assert f"{status} {count}" in flagged
    assert "likely cause" in flagged and "epochs" in flagged
    summary = render_summary(result)
    assert "round-robin" in summary and "none of the" in summary


def test_round_robin_with_a_short_fix_window_says_why_there_is_no_fix():
    result = _run(ORBITER, ["ranging.schedule=round-robin", "ranging.fix_window_s=30"])
    assert _orbiter_fixes(result).empty
    assert any("no orbiter fix" in n and "min_anchors" in n for n in result.notes)


def test_a_fix_window_reaching_back_a_whole_interval_gets_a_note():
    sets = ["ranging.schedule=simultaneous", "ranging.fix_window_s=60"]
    notes = _run(ORBITER, sets).notes
    assert any("fix_window_s = 60 s" in n and "interval_s" in n for n in notes)


@pytest.mark.parametrize(
    "config, expect",
    [
        (RangingConfig(schedule="round-robin"), ["round-robin"]),
        (RangingConfig(schedule="round-robin", orbiter_fixes=False), []),
        # ranges one probe every 0.4 s: two anchors 0.4 s apart are a snapshot (< 1 s)
        (RangingConfig(schedule="round-robin", interval_s=0.4), []),
        (RangingConfig(schedule="simultaneous"), []),
        (RangingConfig(schedule="simultaneous", fix_window_s=90.0), ["fix_window_s = 90 s"]),
    ],
)
def test_settings_notes(config, expect):
    notes = ranging_notes(config, None, 4)
    assert len(notes) == len(expect)
    for note, text in zip(notes, expect, strict=True):
        assert text in note
    assert MAX_EPOCH_SPREAD_S < 2 * 60.0  # the premise of the round-robin note


def test_ranging_table_on_its_defaults_gives_ok_orbiter_fixes(tmp_path):
    # ranging-orbiter.toml with its [ranging] table replaced by one left on its defaults
    # (the default schedule is "simultaneous" since issue 9; it was "round-robin")
    text = ORBITER.read_text()
    text = re.sub(r"(?ms)^\[ranging\]\n.*?(?=^\[relay\])", "[ranging]\n", text)
    assert "interval_s" not in text and "schedule" not in text
    path = tmp_path / "defaults.toml"
    path.write_text(text)
    result = _run(path, [])
    fixes = _orbiter_fixes(result)
    assert (fixes["status"] == "ok").sum() >= 1
    assert not [n for n in result.notes if n.startswith("ranging:")]
