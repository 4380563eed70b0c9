"""The seed papers' own numbers, for tables printed beside ours.

Provenance: transcribed by :func:`rebuild` from the seed texts in ``shared/seeds/``
(seed 003: Nelson et al., "Analysis of communication rates in the proximity of near-Earth
asteroids", Tables 2-9; seed 000: Nelson et al., "Determination of position around
near-Earth asteroids using communication relays", Tables 1-2) into ``relaysim/data/*.csv``.
A test re-parses the seeds (when they are present) and compares with the bundled files.
Values are as printed (kbit/s, km, ms, m/s), with their unit in the column name.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

import pandas as pd

SEED_003 = "003_6d5c4fe1083df1d6.txt"
SEED_000 = "000_b3868576bc22119b.txt"

SCENARIO_OF = {
    "Eros": "eros",
    "Gaspra": "gaspra",
    "Tempel2": "tempel2",
    "Vesta #1": "vesta1",
    "Vesta #2": "vesta2",
    "Ida": "ida",
    "Vesta orbit 1": "vesta1",
    "Vesta orbit 2": "vesta2",
}
"""Seed 003's names for its cases -> our scenario names."""

FILES = (
    "seed003_table2_visibility.csv",
    "seed003_table3_send_rates.csv",
    "seed003_tables4to9_networking.csv",
    "seed000_tables1to2_delay.csv",
)


def _probe_table(text: str, heading: str, column: str) -> pd.DataFrame:
    block = text.split(heading, 1)[1].split("\n\n", 2)[1]
    rows = []
    for line in block.splitlines():
        parts = line.split("\t")
        if parts[0] in SCENARIO_OF and len(parts) == 7:
            for k, v in enumerate(parts[1:], start=1):
                rows.append({"scenario": SCENARIO_OF[parts[0]], "probe": f"p{k}", column: float(v)})
    return pd.DataFrame(rows)


def _networking(text: str) -> pd.DataFrame:
    rows = []
    for m in re.finditer(r"Table [4-9]: (.+?) effective networking rates", text):
        scenario = SCENARIO_OF[m.group(1)]
        body = text[m.end() :]
        n = 0
        for line in body.splitlines()[1:]:
            parts = line.split("\t")
            if len(parts) == 7 and parts[0] in "123456" and parts[0]:
                i = int(parts[0])
                for j, v in enumerate(parts[1:], start=1):
                    if j != i:
                        rows.append(
                            {
                                "scenario": scenario,
                                "src": f"p{i}",
                                "dst": f"p{j}",
                                "effective_rate_kbps": float(v),
                            }
                        )
                n += 1
                if n == 6:
                    break
    return pd.DataFrame(rows)


_UNIT = {"m/s": "m_s", "km": "km", "ms": "ms", "m": "m"}


def _delay(text: str) -> pd.DataFrame:
    rows = []
    for line in text.splitlines():
        parts = line.split("\t")
        if len(parts) != 3 or not re.match(r"(Average|Minimum|Maximum) ", parts[0]):
            continue
        for body, cell in zip(("vesta", "gaspra"), parts[1:], strict=True):
            m = re.match(r"([0-9.]+)\s*(m/s|km|ms|m)$", cell.strip())
            if m:
                rows.append(
                    {
                        "body": body,
                        "quantity": parts[0].strip(),
                        "value": float(m.group(1)),
                        "unit": m.group(2),
                    }
                )
    return pd.DataFrame(rows)


def rebuild(seeds_dir: Path, out_dir: Path | None = None) -> dict[str, pd.DataFrame]:
    """Parse the seed texts in ``seeds_dir``; write the CSVs into ``out_dir`` if given.

    Parameters
    ----------
    seeds_dir : pathlib.Path
        Directory with the seed texts :data:`SEED_003` and :data:`SEED_000`.
    out_dir : pathlib.Path, optional
        Where to write the CSVs (``relaysim/data/`` to update the bundled ones).

    Returns
    -------
    dict of str to pandas.DataFrame
        File name of :data:`FILES` -> table, values as printed (kbit/s, km, ms, m/s).
    """
    t003 = (Path(seeds_dir) / SEED_003).read_text()
    t000 = (Path(seeds_dir) / SEED_000).read_text()
    frames = dict(
        zip(
            FILES,
            (
                _probe_table(
                    t003, "Table 2: Probability of communication access.", "visible_fraction"
                ),
                _probe_table(t003, "Table 3: Communication rates for each probe", "send_rate_kbps"),
                _networking(t003),
                _delay(t000),
            ),
            strict=True,
        )
    )
    if out_dir is not None:
        for name, df in frames.items():
            df.to_csv(Path(out_dir) / name, index=False)
    return frames


def load(name: str) -> pd.DataFrame:
    """One bundled paper table by file name (see :data:`FILES`).

    Parameters
    ----------
    name : str
        A file name of :data:`FILES`, e.g. ``"seed003_table2_visibility.csv"``.

    Returns
    -------
    pandas.DataFrame
        The table, its unit in each column name.
    """
    with resources.files("relaysim").joinpath("data", name).open("r") as fh:
        return pd.read_csv(fh)


__all__ = ["rebuild", "load", "FILES", "SCENARIO_OF"]
