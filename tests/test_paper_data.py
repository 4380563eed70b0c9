"""The bundled paper tables are exactly what the seed texts print."""

from pathlib import Path

import pandas as pd
import pytest

from relaysim.experiments import paper_data

SEEDS = Path(__file__).resolve().parents[2] / "shared" / "seeds"


@pytest.mark.skipif(
    not (SEEDS / paper_data.SEED_003).exists(), reason="seed texts not beside the checkout"
)
def test_bundled_tables_rebuild_from_seeds():
    fresh = paper_data.rebuild(SEEDS)
    for name in paper_data.FILES:
        pd.testing.assert_frame_equal(paper_data.load(name), fresh[name], check_dtype=False)


def test_table_shapes_and_spot_values():
    vis = paper_data.load("seed003_table2_visibility.csv")
    assert len(vis) == 36 and set(vis.scenario) == {
        "eros",
        "gaspra",
        "tempel2",
        "vesta1",
        "vesta2",
        "ida",
    }
    assert vis.query("scenario == 'ida' and probe == 'p2'").visible_fraction.item() == 0.3322
    net = paper_data.load("seed003_tables4to9_networking.csv")
    assert len(net) == 6 * 30
    assert (
        net.query("scenario == 'gaspra' and src == 'p3' and dst == 'p1'").effective_rate_kbps.item()
        == 22.6064
    )
    delay = paper_data.load("seed000_tables1to2_delay.csv")
    assert delay.query("body == 'vesta' and quantity == 'Average Velocity'").value.item() == 329.99
