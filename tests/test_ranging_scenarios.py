"""The ranging scenarios end to end: a fix reported "ok" is never a wrong answer.

"Wrong" is measured against the Cramér-Rao bound of the same geometry: an ok fix more than
6 CRLB (+ 1 m) off would be a silent failure (mirror solution, divergence, ranges of
different epochs combined); flagged fixes may be anything, but never NaN.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.cli import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "name, extra",
    [
        ("ranging-orbiter", []),
        ("ranging-surface", []),
        ("ranging-surface", ["--set", "ranging.orbiter_fixes=true"]),  # round-robin orbiter fixes
    ],
)
def test_ok_fixes_are_within_their_bound(name, extra, tmp_path):
    out = tmp_path / "out"
    args = ["run", str(ROOT / "scenarios" / f"{name}.toml"), "--out", str(out), "--quiet"]
    assert main(args + ["--set", "duration_orbits=2", *extra]) == 0
    fixes = pd.read_csv(out / "fixes.csv")
    assert len(fixes) > 0
    assert np.isfinite(fixes[["x_m", "y_m", "z_m"]].to_numpy()).all()
    ok = fixes[fixes.status == "ok"]
    assert len(ok) > 0
    assert (ok.error_m <= 6.0 * ok.crlb_m + 1.0).all(), ok.sort_values("error_m").tail()
    ranges = pd.read_csv(out / "ranges.csv")
    noise = (ranges.measured_range_m - ranges.true_range_m).to_numpy()
    # sigma 0.316 m and no jitter in both files: the sample standard deviation within 4
    # of its standard errors (sigma / sqrt(2 (N - 1))), the mean within 4 of sigma/sqrt(N)
    n = noise.size
    assert n > 100
    assert abs(noise.std(ddof=1) - 0.316) < 4.0 * 0.316 / np.sqrt(2.0 * (n - 1))
    assert abs(noise.mean()) < 4.0 * 0.316 / np.sqrt(n)
