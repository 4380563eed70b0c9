"""`relaysim reproduce` end to end: every experiment's table exists, names its scenario and
carries the paper's numbers beside ours; the paper's own arithmetic checks out."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.cli import main

ROOT = Path(__file__).resolve().parents[1]
TABLES = {  # file -> a column of ours that must exist
    "orbit_statistics.csv": "mean_speed_rotating_m_s",
    "visibility_probability.csv": "visible_fraction",
    "send_rates.csv": "send_rate_bps",
    "networking_rates.csv": "effective_rate_bps",
    "delay_analysis.csv": "value",
    "orbiter_fix_error.csv": "rms_error_m",
    "surface_fix_error.csv": "rms_error_m",
}


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    rc = main(["reproduce", "--out", str(out), "--scenarios", str(ROOT / "scenarios"),
               "--quiet"])  # fmt: skip
    assert rc == 0
    return out


def test_every_table_names_its_scenario_and_has_paper_values(paper):
    assert (paper / "README.md").exists()
    for name, col in TABLES.items():
        df = pd.read_csv(paper / name)
        assert "scenario" in df.columns and col in df.columns, name
    for name in ("orbit_statistics.csv", "visibility_probability.csv", "send_rates.csv",
                 "networking_rates.csv", "delay_analysis.csv"):  # fmt: skip
        df = pd.read_csv(paper / name)
        assert df["paper_value"].notna().any(), name
    assert len(pd.read_csv(paper / "networking_rates.csv")) == 6 * 30


def test_seed003_claims(paper):
    """Table 3 is eq. (7) of the paper's own Table 2 (alpha 0.1-0.2, rounded to 2 kbit/s)
    except Vesta #2 probe 1 (90 kbit/s needs alpha ~ 0.31); effective rates sit just below
    link rate x min(p_i, p_j), ours and the paper's."""
    sr = pd.read_csv(paper / "send_rates.csv")
    lo, hi = sr["paper_p_eq7_alpha_0.1_bps"], sr["paper_p_eq7_alpha_0.2_bps"]
    fits = (sr.paper_value >= lo - 2e3) & (sr.paper_value <= hi + 2e3)
    assert list(zip(sr.scenario[~fits], sr.probe[~fits], strict=True)) == [("vesta2", "p1")]
    net = pd.read_csv(paper / "networking_rates.csv")
    ours = net.effective_rate_bps / net.approx_min_p_rate_bps
    theirs = net.paper_value / net.paper_link_x_min_p_bps
    assert ours.max() <= 1.0 + 1e-9 and ours.mean() > 0.95
    assert theirs.mean() == pytest.approx(ours.mean(), abs=0.05)


def test_seed000_orbiter_fixes_reach_the_bound(paper):
    fx = pd.read_csv(paper / "orbiter_fix_error.csv")
    gn = fx[fx.method == "gauss-newton"]
    np.testing.assert_allclose(gn.rms_error_m, gn.rms_crlb_m, rtol=0.10)
    lls = fx[fx.method == "lls"]
    assert (lls.rms_error_m > 2 * lls.rms_crlb_m).all()  # the linear method's excess
