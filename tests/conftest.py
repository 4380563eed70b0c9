"""Test configuration: CI runs hypothesis derandomized, so a landing never hinges on luck.

Locally hypothesis explores fresh examples (and keeps failures in .hypothesis/).
"""

import os
from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("fuzz", max_examples=3000)  # a long local run: HYPOTHESIS_PROFILE=fuzz
if os.environ.get("CI"):
    settings.load_profile("ci")
elif os.environ.get("HYPOTHESIS_PROFILE"):
    settings.load_profile(os.environ["HYPOTHESIS_PROFILE"])


@pytest.fixture(scope="session")
def paper(tmp_path_factory):
    """The output directory of one `relaysim reproduce` over the bundled scenarios."""
    from relaysim.cli import main

    out = tmp_path_factory.mktemp("paper")
    scenarios = Path(__file__).resolve().parents[1] / "scenarios"
    rc = main(["reproduce", "--out", str(out), "--scenarios", str(scenarios), "--quiet"])
    assert rc == 0
    return out


def pytest_collection_modifyitems(config, items):
    """In a mutation run (mutmut sets MUTANT_UNDER_TEST), run the fastest tests first.

    mutmut runs a mutant's tests with ``-x`` in the order it lists them; a mutant most
    tests kill then stops at the first quick failure instead of after a slow test. Only
    the order changes; outside mutation runs nothing does. Durations come from mutmut's
    own stats file (``mutmut-stats.json`` in the mutants tree).
    """
    if os.environ.get("MUTANT_UNDER_TEST", "") in ("", "stats", "fail", "list_all_tests"):
        return
    stats = Path("mutmut-stats.json")
    if not stats.exists():
        return
    import json

    duration = json.loads(stats.read_text()).get("duration_by_test", {})
    items.sort(key=lambda item: duration.get(item.nodeid, 0.0))
