"""summary.md stays readable at any size: long tables are cut, with their row count."""

import pandas as pd

from relaysim.output.summary import MAX_ROWS, Summary


def test_long_table_is_cut_and_says_so():
    s = Summary("t")
    s.table("sites.csv", pd.DataFrame({"probe": [f"q{i}" for i in range(1000)], "x": range(1000)}))
    text = s.render()
    assert f"The first {MAX_ROWS} of 1000 rows" in text and "`sites.csv`" in text
    assert f"| q{MAX_ROWS - 1} " in text and f"| q{MAX_ROWS} " not in text


def test_short_table_is_whole():
    s = Summary("t")
    s.table("rates.csv", pd.DataFrame({"probe": ["a", "b"], "x": [1.0, 2.0]}))
    text = s.render()
    assert "rows;" not in text and "| a " in text and "| b " in text
