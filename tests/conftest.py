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
