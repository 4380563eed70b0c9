"""Test configuration: CI runs hypothesis derandomized, so a landing never hinges on luck.

Locally hypothesis explores fresh examples (and keeps failures in .hypothesis/).
"""

import math
import os
from pathlib import Path

import numpy as np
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
    """The output directory of one `relaysim reproduce --only 003,000` over the bundled
    scenarios (seeds 002 and 001 have their own reduced tests; their full runs take
    minutes)."""
    from relaysim.cli import main

    out = tmp_path_factory.mktemp("paper")
    scenarios = Path(__file__).resolve().parents[1] / "scenarios"
    rc = main(["reproduce", "--out", str(out), "--scenarios", str(scenarios), "--quiet",
               "--only", "003,000"])  # fmt: skip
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


@pytest.fixture(scope="session")
def ellipsoid_mesh():
    """``f(axes_m, n_lat, n_lon) -> (vertices (V, 3) [m], facets (F, 3))``: a closed
    latitude-longitude mesh of an ellipsoid, outward facets, 0-based indices."""
    return _ellipsoid_mesh


def _ellipsoid_mesh(axes_m, n_lat, n_lon):
    """A closed latitude-longitude mesh of an ellipsoid (outward facets, 0-based)."""
    lat = np.linspace(-math.pi / 2, math.pi / 2, n_lat + 1)[1:-1]
    lon = np.linspace(0.0, 2 * math.pi, n_lon, endpoint=False)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    ring = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], -1)
    v = np.vstack([[0, 0, -1.0], ring.reshape(-1, 3), [0, 0, 1.0]]) * np.asarray(axes_m)
    idx = 1 + np.arange((n_lat - 1) * n_lon).reshape(n_lat - 1, n_lon)
    nxt = np.roll(idx, -1, axis=1)
    f = [np.stack([idx[:-1], nxt[:-1], nxt[1:]], -1), np.stack([idx[:-1], nxt[1:], idx[1:]], -1)]
    f = [x.reshape(-1, 3) for x in f]
    south = np.stack([np.zeros(n_lon, int), nxt[0], idx[0]], -1)
    top = len(v) - 1
    north = np.stack([np.full(n_lon, top), idx[-1], nxt[-1]], -1)
    return v, np.vstack([*f, south, north])
